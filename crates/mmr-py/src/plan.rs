//! `mmr.GlobalPlan`, `mmr.PlanNode`, `mmr.Reference`, `mmr.NoPathCertificate` and
//! `mmr.plan`: views of [`mmr_core::global_plan`] and [`mmr_core::reference`].

use crate::convert::{array1, array2, to_python_data};
use crate::errors::planning_error;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use mmr_core::global_plan as core;
use mmr_core::reference::{self as core_reference, ReferenceTrajectory};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::Arc;

/// Plans the global path of the scenario's formation through the free regions
/// (formation pose optimization at every polygon intersection, shortest path). Releases the
/// GIL.
#[pyfunction]
pub fn plan(py: Python<'_>, scenario: &Scenario, regions: &FreeRegions) -> PyResult<GlobalPlan> {
    GlobalPlan::compute(py, scenario, regions)
}

/// The global plan: feasible formations (nodes), the shortest path through them, its
/// reference trajectory, and why intersections were dropped.
#[pyclass(module = "mmr", name = "GlobalPlan", frozen)]
#[derive(Debug, Clone)]
pub struct GlobalPlan {
    /// The core plan.
    pub inner: Arc<core::GlobalPlan>,
    /// Its reference trajectory (computed with the plan, as the CLI does).
    pub reference: Arc<ReferenceTrajectory>,
}

#[pymethods]
impl GlobalPlan {
    /// Same as `mmr.plan(scenario, regions)`. Releases the GIL while it runs.
    #[staticmethod]
    pub fn compute(
        py: Python<'_>,
        scenario: &Scenario,
        regions: &FreeRegions,
    ) -> PyResult<GlobalPlan> {
        let (scenario, free) = (Arc::clone(&scenario.inner), Arc::clone(&regions.inner));
        let result = py.detach(move || {
            core::plan(&scenario, &free).map(|p| {
                let reference = core_reference::for_plan(&scenario, &free, &p);
                (p, reference)
            })
        });
        match result {
            Ok((p, r)) => Ok(GlobalPlan {
                inner: Arc::new(p),
                reference: Arc::new(r),
            }),
            Err(e) => Err(planning_error(py, &e)),
        }
    }

    /// Every feasible formation: node 0 is the start, node 1 the goal.
    #[getter]
    fn nodes(&self) -> Vec<PlanNode> {
        self.inner
            .nodes
            .iter()
            .map(|n| PlanNode { inner: n.clone() })
            .collect()
    }

    /// Node indices of the shortest path, start to goal.
    #[getter]
    fn path(&self) -> Vec<usize> {
        self.inner.path.clone()
    }

    /// The region each path edge runs in.
    #[getter]
    fn path_regions(&self) -> Vec<usize> {
        self.inner.path_regions.clone()
    }

    /// Length of the object centre's piecewise-linear path (m).
    #[getter]
    fn path_length_m(&self) -> f64 {
        self.inner.path_length_m
    }

    /// Object centres of the path nodes, shape (P, 2).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pts: Vec<[f64; 2]> = self
            .inner
            .path
            .iter()
            .map(|&k| [self.inner.nodes[k].object[0], self.inner.nodes[k].object[1]])
            .collect();
        array2(py, &pts)
    }

    /// `(regions (i, j), reason)` for every intersection without a node.
    #[getter]
    fn dropped(&self) -> Vec<((usize, usize), String)> {
        self.inner
            .dropped
            .iter()
            .map(|d| ((d.regions[0], d.regions[1]), d.reason.clone()))
            .collect()
    }

    /// Number of overlapping region pairs.
    #[getter]
    fn intersections(&self) -> usize {
        self.inner.intersections
    }

    /// The reference trajectory of the path.
    #[getter]
    fn reference(&self) -> Reference {
        Reference {
            inner: Arc::clone(&self.reference),
        }
    }

    /// The plan as plain Python data (the node, path and timing fields of plan.json).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &*self.inner)
    }

    fn __len__(&self) -> usize {
        self.inner.nodes.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "GlobalPlan({} nodes, path of {} nodes, {:.3} m)",
            self.inner.nodes.len(),
            self.inner.path.len(),
            self.inner.path_length_m
        )
    }
}

/// A feasible formation of the global plan.
#[pyclass(module = "mmr", name = "PlanNode", frozen)]
#[derive(Debug, Clone)]
pub struct PlanNode {
    inner: core::PlanNode,
}

#[pymethods]
impl PlanNode {
    /// Object pose `[x, y, psi]`, shape (3,).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.object)
    }

    /// Robot states, shape (n, 6), rows `[x, y, phi, q1, q2, q3]`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.inner.robots)
    }

    /// The regions it was optimised in (one for start and goal, two otherwise).
    #[getter]
    fn regions(&self) -> Vec<usize> {
        self.inner.regions.clone()
    }

    /// Every region that contains the whole formation with `d_safe`.
    #[getter]
    fn member_of(&self) -> Vec<usize> {
        self.inner.member_of.clone()
    }

    /// SQP iterations of its formation pose optimization.
    #[getter]
    fn sqp_iterations(&self) -> usize {
        self.inner.sqp_iterations
    }
}

/// The reference trajectory `p_r`: the path smoothed with cubic Bezier corners, timed at
/// `v_op`, sampled every `Tc`.
#[pyclass(module = "mmr", name = "Reference", frozen)]
#[derive(Debug, Clone)]
pub struct Reference {
    inner: Arc<ReferenceTrajectory>,
}

#[pymethods]
impl Reference {
    /// Sample times (s), shape (T,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            &self.inner.samples.iter().map(|s| s.t).collect::<Vec<_>>(),
        )
    }

    /// Object centre positions (m), shape (T, 2).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            &self
                .inner
                .samples
                .iter()
                .map(|s| s.position)
                .collect::<Vec<_>>(),
        )
    }

    /// Object headings (rad), shape (T,).
    #[getter]
    fn psi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            &self.inner.samples.iter().map(|s| s.psi).collect::<Vec<_>>(),
        )
    }

    /// Normalised path parameter `c_t` in [0, 1], shape (T,).
    #[getter]
    fn c<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            &self.inner.samples.iter().map(|s| s.c).collect::<Vec<_>>(),
        )
    }

    /// Length of the smoothed path (m).
    #[getter]
    fn length_m(&self) -> f64 {
        self.inner.length_m
    }

    /// Duration at `v_op` (s).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s
    }

    fn __len__(&self) -> usize {
        self.inner.samples.len()
    }
}

/// Why no formation of the team passes from the start to the goal
/// (`PlanningError.certificate` of a `no_path` error): every route between the two
/// object centres comes within `gap_half_width_upper_m` of an obstacle or the bounds, and
/// the formation is at least `formation_width_m` wide in every direction, which is more
/// than twice that.
#[pyclass(module = "mmr", name = "NoPathCertificate", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct NoPathCertificate {
    /// The core certificate.
    pub inner: core::NoPathCertificate,
}

#[pymethods]
impl NoPathCertificate {
    /// Upper bound on the half width of the widest route from the start to the goal (m).
    #[getter]
    fn gap_half_width_upper_m(&self) -> f64 {
        self.inner.gap_half_width_upper_m
    }

    /// Where the widest route is narrowest `[x, y]`, shape (2,) (m).
    #[getter]
    fn at<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.at)
    }

    /// Lower bound on the formation's width in its narrowest direction, `d_safe` included
    /// (m).
    #[getter]
    fn formation_width_m(&self) -> f64 {
        self.inner.formation_width_m
    }

    fn __repr__(&self) -> String {
        let c = &self.inner;
        format!("NoPathCertificate(gap_half_width_upper_m={:.3}, at=[{:.2}, {:.2}], formation_width_m={:.3})", c.gap_half_width_upper_m, c.at[0], c.at[1], c.formation_width_m)
    }
}
