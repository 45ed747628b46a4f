//! `mmr.Scenario` and `mmr.DynamicObstacle`: read-only views of
//! [`mmr_core::scenario::Scenario`].

use crate::convert::{array1, array2, to_python_data};
use crate::errors::scenario_error;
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

    /// Static convex obstacles as written (either winding), each an (m, 2) array (m).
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
