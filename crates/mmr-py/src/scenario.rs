//! `mmr.Scenario` and `mmr.DynamicObstacle`: read-only views of
//! [`mmr_core::scenario::Scenario`].

use crate::convert::{array1, array2, rows, shaped, to_python_data, vector, Dim};
use crate::errors::{input_error, scenario_error};
use mmr_core::occupancy::{Cell, OccupancyGrid};
use mmr_core::scenario as core;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyList;
use std::path::PathBuf;
use std::sync::Arc;

/// A validated scenario with every default filled in (immutable).
#[pyclass(module = "mmr", name = "Scenario", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The core scenario, shared with the objects computed from it.
    pub inner: Arc<core::Scenario>,
}

#[pymethods]
impl Scenario {
    /// Reads and validates a YAML scenario file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let scenario = core::Scenario::from_file(&path).map_err(|e| scenario_error(py, &e))?;
        Ok(Scenario {
            inner: Arc::new(scenario),
        })
    }

    /// The JSON Schema of scenario files (derived from the scenario types; what `mmr schema`
    /// prints), as a dict.
    #[staticmethod]
    fn json_schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
        to_python_data(py, &core::Scenario::json_schema())
    }

    /// Parses and validates YAML text; `origin` names the source in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_yaml(py: Python<'_>, text: &str, origin: &str) -> PyResult<Self> {
        let scenario =
            core::Scenario::from_yaml_str(text, origin).map_err(|e| scenario_error(py, &e))?;
        Ok(Scenario {
            inner: Arc::new(scenario),
        })
    }

    /// A copy with another static world: `obstacles` (a list of (m, 2) arrays of simple
    /// polygons, m; replaces the listed obstacles), `grid` (a 2-D array of occupancy in
    /// percent as in a ROS `nav_msgs/OccupancyGrid`: row 0 at `origin`, y up; above 65
    /// occupied, below 19.6 free, negative or NaN unknown, anything else unknown) with its
    /// `resolution_m` (m per cell) and `origin` `[x, y, yaw]` (m, m, rad), and the
    /// `non_convex` (`split`, `hull`), `map_unknown` (`occupied`, `free`) and
    /// `map_tolerance_cells` settings of the world. The result is validated.
    #[pyo3(signature = (*, obstacles = None, grid = None, resolution_m = 0.05, origin = None, non_convex = None, map_unknown = None, map_tolerance_cells = None))]
    #[allow(clippy::too_many_arguments)]
    fn with_world(
        &self,
        py: Python<'_>,
        obstacles: Option<Vec<Bound<'_, PyAny>>>,
        grid: Option<Bound<'_, PyAny>>,
        resolution_m: f64,
        origin: Option<Bound<'_, PyAny>>,
        non_convex: Option<&str>,
        map_unknown: Option<&str>,
        map_tolerance_cells: Option<f64>,
    ) -> PyResult<Self> {
        let mut s = (*self.inner).clone();
        if let Some(obstacles) = obstacles {
            s.world.obstacles = obstacles
                .iter()
                .enumerate()
                .map(|(i, o)| rows::<2>(o, &format!("obstacles[{i}]"), Dim::Any("m")))
                .collect::<PyResult<_>>()?;
        }
        if let Some(mode) = non_convex {
            s.world.non_convex = match mode {
                "split" => core::NonConvex::Split,
                "hull" => core::NonConvex::Hull,
                other => {
                    return Err(input_error(
                        "non_convex",
                        format!("{other:?}: expected \"split\" or \"hull\""),
                    ))
                }
            };
        }
        let map_settings = map_unknown.is_some() || map_tolerance_cells.is_some();
        if let Some(unknown) = map_unknown {
            s.world.map_unknown = match unknown {
                "occupied" => core::UnknownCells::Occupied,
                "free" => core::UnknownCells::Free,
                other => {
                    return Err(input_error(
                        "map_unknown",
                        format!("{other:?}: expected \"occupied\" or \"free\""),
                    ))
                }
            };
        }
        if let Some(t) = map_tolerance_cells {
            s.world.map_tolerance_cells = t;
        }
        match grid {
            Some(grid) => {
                let (shape, values) = shaped(&grid, "grid", &[Dim::Any("h"), Dim::Any("w")])?;
                let origin = match origin {
                    Some(o) => vector::<3>(&o, "origin")?,
                    None => [0.0; 3],
                };
                let (h, w) = (shape[0], shape[1]);
                // nav_msgs row 0 is at the origin; the core grid's row 0 is the top
                let cells = (0..h)
                    .rev()
                    .flat_map(|r| values[r * w..(r + 1) * w].to_vec())
                    .map(|v| {
                        if v.is_nan() || v < 0.0 {
                            Cell::Unknown
                        } else if v > 65.0 {
                            Cell::Occupied
                        } else if v < 19.6 {
                            Cell::Free
                        } else {
                            Cell::Unknown
                        }
                    })
                    .collect();
                let g = OccupancyGrid::from_cells(w, h, resolution_m, origin, cells, "<array>")
                    .map_err(|e| input_error("grid", e))?;
                s.world.occupancy_map = None;
                s.set_grid(&g, "<array>")
                    .map_err(|e| scenario_error(py, &e))?;
            }
            None if map_settings && s.world.map_outline.is_some() => {
                return Err(input_error(
                    "map_unknown",
                    "the map settings change the map's outline: pass the grid again",
                ));
            }
            None => {}
        }
        s.validate().map_err(|e| scenario_error(py, &e))?;
        Ok(Scenario { inner: Arc::new(s) })
    }

    /// The convex obstacles the planners use, as plain Python data: a list of
    /// `{"vertices": [[x, y], ...] (m), "source": {"kind": "listed", "index": i} or
    /// {"kind": "map", "source": name, "component": c}, "group": g}`.
    #[getter]
    fn static_obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let set = self
            .inner
            .static_obstacles()
            .map_err(|e| scenario_error(py, &e))?;
        to_python_data(py, &set.records())
    }

    /// Free area the hulls of non-convex obstacles give up (m^2; zero with `split`).
    #[getter]
    fn hull_added_area_m2(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self
            .inner
            .static_obstacles()
            .map_err(|e| scenario_error(py, &e))?
            .hull_added_area_m2)
    }

    /// The resolved scenario (defaults filled in) as YAML text.
    fn to_yaml(&self, py: Python<'_>) -> PyResult<String> {
        self.inner.to_yaml().map_err(|e| scenario_error(py, &e))
    }

    /// The resolved scenario as plain Python data (the JSON form of the YAML fields).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, self.inner.as_ref())
    }

    /// Free-form name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// World bounds `[xmin, ymin, xmax, ymax]` (m), shape (4,).
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.world.bounds)
    }

    /// Static obstacles as written (simple polygons, either winding), each an (m, 2)
    /// array (m); the convex ones the planners use are :attr:`static_obstacles`.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let arrays = self
            .inner
            .world
            .obstacles
            .iter()
            .map(|o| array2(py, o))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, arrays)
    }

    /// Start pose of the object `[x, y, psi]` (m, m, rad), shape (3,).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.task.start)
    }

    /// Goal pose of the object `[x, y, psi]` (m, m, rad), shape (3,).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.task.goal)
    }

    /// Arrival tolerance of the object centre (m).
    #[getter]
    fn goal_tolerance_m(&self) -> f64 {
        self.inner.task.goal_tolerance_m
    }

    /// Moving obstacles (possibly empty).
    #[getter]
    fn dynamic_obstacles(&self) -> Vec<DynamicObstacle> {
        self.inner
            .dynamic_obstacles
            .iter()
            .map(|d| DynamicObstacle { inner: d.clone() })
            .collect()
    }

    /// Number of robots (= grasps of the object).
    #[getter]
    fn n_robots(&self) -> usize {
        self.inner.team.n_robots()
    }

    /// Static safety distance `d_safe` (m).
    #[getter]
    fn d_safe_m(&self) -> f64 {
        self.inner.planner.d_safe_m
    }

    /// Dynamic safety distance `d_safe,dyn` (m).
    #[getter]
    fn d_safe_dyn_m(&self) -> f64 {
        self.inner.planner.d_safe_dyn_m
    }

    /// Operating speed of the formation `v_op` (m/s).
    #[getter]
    fn operating_speed_mps(&self) -> f64 {
        self.inner.planner.operating_speed_mps
    }

    /// Seed of every random choice.
    #[getter]
    fn random_seed(&self) -> u64 {
        self.inner.random_seed
    }

    /// The team (object, robot, margins) as plain Python data.
    #[getter]
    fn team<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.team)
    }

    /// Free-space decomposition settings as plain Python data.
    #[getter]
    fn region_settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.regions)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, obstacles={}, dynamic_obstacles={}, n_robots={})",
            self.inner.name,
            self.inner.world.obstacles.len(),
            self.inner.dynamic_obstacles.len(),
            self.inner.team.n_robots()
        )
    }
}

/// A circular moving obstacle with constant velocity.
#[pyclass(module = "mmr", name = "DynamicObstacle", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicObstacle {
    inner: core::DynamicObstacle,
}

#[pymethods]
impl DynamicObstacle {
    /// Position at t = 0 `[x, y]` (m), shape (2,).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.position)
    }

    /// Velocity `[vx, vy]` (m/s), shape (2,).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.velocity)
    }

    /// Radius `r_dyn` (m).
    #[getter]
    fn radius(&self) -> f64 {
        self.inner.radius
    }

    /// True position at time `t` (s) under the scenario's obstacle motion, shape (2,) (m).
    fn position_at<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.position_at(t))
    }

    /// True velocity at time `t` (s), shape (2,) (m/s).
    fn velocity_at<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.velocity_at(t))
    }

    fn __repr__(&self) -> String {
        let d = &self.inner;
        format!(
            "DynamicObstacle(position={:?}, velocity={:?}, radius={})",
            d.position, d.velocity, d.radius
        )
    }
}
