//! `mmr.FreeRegions`, `mmr.FreeRegion`, `mmr.Ellipse`, `mmr.TargetedSeed`,
//! `mmr.ObstacleEdge`, `mmr.DiscRoute` and `mmr.decompose`: views of
//! [`mmr_core::regions`].

use crate::convert::{array1, array2, to_python_data, vector};
use crate::errors::region_error;
use crate::scenario::Scenario;
use mmr_core::regions::{self as core, iris, route, seeding, SeedKind};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::Arc;

/// Decomposes the scenario's free space into convex regions (targeted seeds of
/// Algorithms 1 and 2, then random seeds, each grown by IRIS). Releases the GIL.
#[pyfunction]
pub fn decompose(py: Python<'_>, scenario: &Scenario) -> PyResult<FreeRegions> {
    FreeRegions::compute(py, scenario)
}

/// The decomposition of the free space into convex obstacle-free regions.
#[pyclass(module = "mmr", name = "FreeRegions", frozen)]
#[derive(Debug, Clone)]
pub struct FreeRegions {
    /// The core result.
    pub inner: Arc<core::FreeRegions>,
}

#[pymethods]
impl FreeRegions {
    /// Same as `mmr.decompose(scenario)`. Releases the GIL while it runs.
    #[staticmethod]
    pub fn compute(py: Python<'_>, scenario: &Scenario) -> PyResult<FreeRegions> {
        let scenario = Arc::clone(&scenario.inner);
        let result = py.detach(move || core::decompose(&scenario));
        result
            .map(|r| FreeRegions { inner: Arc::new(r) })
            .map_err(|e| region_error(py, &e))
    }

    /// The regions: targeted ones first (in seed order), then random ones.
    #[getter]
    fn regions(&self) -> Vec<FreeRegion> {
        self.inner
            .regions
            .iter()
            .map(|r| FreeRegion { inner: r.clone() })
            .collect()
    }

    /// Every targeted seed of Algorithm 1 with its fate.
    #[getter]
    fn targeted_seeds(&self) -> Vec<TargetedSeed> {
        self.inner
            .targeted_seeds
            .iter()
            .map(|s| TargetedSeed { inner: s.clone() })
            .collect()
    }

    /// Estimated fraction of the free area covered by the regions.
    #[getter]
    fn coverage(&self) -> f64 {
        self.inner.coverage
    }

    /// Number of random seeds drawn.
    #[getter]
    fn random_seeds_drawn(&self) -> usize {
        self.inner.random_seeds_drawn
    }

    /// Wall time of the decomposition (s).
    #[getter]
    fn elapsed_s(&self) -> f64 {
        self.inner.elapsed_s
    }

    /// The formation's disc route from the start to the goal object centre and the bounds
    /// on the widest route's clearance (what the `corridor` regions follow and the global
    /// planner's no-path certificate rests on).
    #[getter]
    fn route(&self) -> DiscRoute {
        DiscRoute {
            inner: self.inner.route.clone(),
        }
    }

    /// Indices of the regions containing `point` (shape (2,)) within `tolerance` m.
    #[pyo3(signature = (point, tolerance = 0.0))]
    fn containing(&self, point: &Bound<'_, PyAny>, tolerance: f64) -> PyResult<Vec<usize>> {
        Ok(self.inner.containing(
            vector::<2>(point, "point")?,
            crate::errors::tolerance_argument(tolerance, "tolerance")?,
        ))
    }

    /// The decomposition as plain Python data (the `regions.json` fields of the CLI).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, self.inner.as_ref())
    }

    fn __len__(&self) -> usize {
        self.inner.regions.len()
    }

    fn __getitem__(&self, index: isize) -> PyResult<FreeRegion> {
        let n = self.inner.regions.len() as isize;
        let i = if index < 0 { index + n } else { index };
        if i < 0 || i >= n {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "region index {index} out of range for {n} regions"
            )));
        }
        Ok(FreeRegion {
            inner: self.inner.regions[i as usize].clone(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "FreeRegions(regions={}, coverage={:.3})",
            self.inner.regions.len(),
            self.inner.coverage
        )
    }
}

/// A convex obstacle-free polygon `{x : A x <= b}` with unit rows.
#[pyclass(module = "mmr", name = "FreeRegion", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct FreeRegion {
    inner: core::FreeRegion,
}

#[pymethods]
impl FreeRegion {
    /// Unit outward face normals, shape (m, 2).
    #[getter(A)]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.normals)
    }

    /// Offsets, shape (m,) (m): `A x <= b`.
    #[getter(b)]
    fn offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.offsets)
    }

    /// Counter-clockwise vertices, shape (k, 2) (m).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.vertices)
    }

    /// The seed it was grown from, shape (2,) (m).
    #[getter]
    fn seed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.seed)
    }

    /// `"targeted"`, `"endpoint"` (grown from the start or goal), `"random"` or
    /// `"corridor"` (grown at a point of the formation's disc route that no region held).
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind {
            SeedKind::Targeted => "targeted",
            SeedKind::Endpoint => "endpoint",
            SeedKind::Random => "random",
            SeedKind::Corridor => "corridor",
        }
    }

    /// Area (m^2).
    #[getter]
    fn area_m2(&self) -> f64 {
        self.inner.area_m2
    }

    /// The maximum-area inscribed ellipse found by IRIS.
    #[getter]
    fn ellipse(&self) -> Ellipse {
        Ellipse {
            inner: self.inner.ellipse,
        }
    }

    /// IRIS iterations used.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }

    /// Whether `point` (shape (2,)) satisfies every face within `tolerance` m.
    #[pyo3(signature = (point, tolerance = 0.0))]
    fn contains(&self, point: &Bound<'_, PyAny>, tolerance: f64) -> PyResult<bool> {
        Ok(self.inner.contains(
            vector::<2>(point, "point")?,
            crate::errors::tolerance_argument(tolerance, "tolerance")?,
        ))
    }

    /// Signed clearance of `point` (shape (2,)): the smallest `b_i - a_i . p` (m).
    fn clearance(&self, point: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(self.inner.clearance(vector::<2>(point, "point")?))
    }

    fn __repr__(&self) -> String {
        format!(
            "FreeRegion(kind={:?}, faces={}, area_m2={:.4})",
            self.kind(),
            self.inner.normals.len(),
            self.inner.area_m2
        )
    }
}

/// An ellipse `{C u + d : |u| <= 1}` (m).
#[pyclass(module = "mmr", name = "Ellipse", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipse {
    inner: iris::Ellipse,
}

#[pymethods]
impl Ellipse {
    /// Symmetric positive definite shape matrix `C`, shape (2, 2).
    #[getter(C)]
    fn shape<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.shape)
    }

    /// Centre `d`, shape (2,).
    #[getter(d)]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.center)
    }

    /// Area `pi det C` (m^2).
    #[getter]
    fn area_m2(&self) -> f64 {
        self.inner.area()
    }

    fn __repr__(&self) -> String {
        format!(
            "Ellipse(C={:?}, d={:?})",
            self.inner.shape, self.inner.center
        )
    }
}

/// A targeted seed of Algorithm 1 and what became of it.
#[pyclass(module = "mmr", name = "TargetedSeed", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct TargetedSeed {
    inner: core::TargetedSeed,
}

#[pymethods]
impl TargetedSeed {
    /// Rank in the sorted seed list (1 = shortest connecting edge).
    #[getter]
    fn rank(&self) -> usize {
        self.inner.rank
    }

    /// The seed point, shape (2,) (m).
    #[getter]
    fn point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.point)
    }

    /// The connecting edge it is the midpoint of.
    #[getter]
    fn edge(&self) -> ObstacleEdge {
        ObstacleEdge {
            inner: self.inner.edge,
        }
    }

    /// Index of the region grown from it, or None if it was skipped.
    #[getter]
    fn region(&self) -> Option<usize> {
        self.inner.region
    }

    /// Why it was skipped, or None.
    #[getter]
    fn skipped(&self) -> Option<&str> {
        self.inner.skipped.as_deref()
    }

    fn __repr__(&self) -> String {
        format!(
            "TargetedSeed(rank={}, point={:?}, region={:?})",
            self.inner.rank, self.inner.point, self.inner.region
        )
    }
}

/// The shortest segment between two obstacles (Algorithm 1).
#[pyclass(module = "mmr", name = "ObstacleEdge", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleEdge {
    inner: seeding::ObstacleEdge,
}

#[pymethods]
impl ObstacleEdge {
    /// Indices `(i, j)`, `i < j`, of the two obstacles (indices at or beyond the number of
    /// scenario obstacles are the sides of the bounds: left, bottom, right, top).
    #[getter]
    fn obstacles(&self) -> (usize, usize) {
        (self.inner.obstacles[0], self.inner.obstacles[1])
    }

    /// The closest points on obstacle i and j, shape (2, 2) (m).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.points)
    }

    /// Length of the segment (m).
    #[getter]
    fn length_m(&self) -> f64 {
        self.inner.length_m
    }

    /// Midpoint of the segment (the targeted seed), shape (2,).
    fn midpoint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.midpoint())
    }

    fn __repr__(&self) -> String {
        format!(
            "ObstacleEdge(obstacles={:?}, length_m={})",
            self.inner.obstacles, self.inner.length_m
        )
    }
}

/// The widest and the formation's routes between the start and the goal object centres,
/// on a clearance grid of spacing `grid_m`.
#[pyclass(module = "mmr", name = "DiscRoute", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct DiscRoute {
    inner: route::DiscRoute,
}

#[pymethods]
impl DiscRoute {
    /// Spacing `h` of the clearance grid (m).
    #[getter]
    fn grid_m(&self) -> f64 {
        self.inner.grid_m
    }

    /// Spacing of the coarse grid of the route's roomy middle (m), `None` where the whole
    /// route is on the fine grid.
    #[getter]
    fn coarse_grid_m(&self) -> Option<f64> {
        self.inner.coarse_grid_m
    }

    /// Radius of the smallest disc about the object centre holding every circle of the
    /// formation (object and bases, nominal arms, at the start and the goal) plus
    /// `d_safe` (m).
    #[getter]
    fn formation_radius_m(&self) -> f64 {
        self.inner.formation_radius_m
    }

    /// The least clearance a point of `points` keeps: `formation_radius_m + sqrt(2) h` (m);
    /// each keeps `formation_radius_m` plus the distance to the next point where that is more.
    #[getter]
    fn required_clearance_m(&self) -> f64 {
        self.inner.required_clearance_m
    }

    /// Every continuous route from the start to the goal comes within this distance of an
    /// obstacle or the bounds (m); `inf` where the widest route is wider than the grid
    /// resolves.
    #[getter]
    fn bottleneck_upper_m(&self) -> f64 {
        self.inner.bottleneck_upper_m
    }

    /// Some route keeps at least this clearance from obstacles and bounds (m).
    #[getter]
    fn bottleneck_lower_m(&self) -> f64 {
        self.inner.bottleneck_lower_m
    }

    /// Where the widest route's clearance is smallest, shape (2,) (m).
    #[getter]
    fn bottleneck_point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.bottleneck_point)
    }

    /// The formation's route, start to goal, shape (P, 2) (m): fine-grid points near the
    /// start, the goal and narrow passages, coarse-grid points (`coarse_grid_m` apart)
    /// between; each keeps `formation_radius_m` plus the distance to the next point, at
    /// least `required_clearance_m`; shape (0, 2) where there is none.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.points)
    }

    fn __len__(&self) -> usize {
        self.inner.points.len()
    }

    fn __repr__(&self) -> String {
        let r = &self.inner;
        format!(
            "DiscRoute({} points, formation_radius_m={:.3}, bottleneck_lower_m={:.3}, bottleneck_upper_m={:.3})",
            r.points.len(),
            r.formation_radius_m,
            r.bottleneck_lower_m,
            r.bottleneck_upper_m
        )
    }
}
