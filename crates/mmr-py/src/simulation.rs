//! `mmr.Simulation`, `mmr.simulate` and `mmr.run`: the receding-horizon simulation
//! ([`mmr_core::simulation::simulate`]) and its log, sampled every `Tc`.

use crate::convert::{array1, array2, array_nd, to_python_data};
use crate::errors::{planning_error, region_error, simulation_error};
use crate::plan::GlobalPlan;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use mmr_core::pipeline::{self, PipelineError};
use mmr_core::simulation::{self as core, Outcome, SimulationResult};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use std::sync::Arc;

/// Runs the closed loop of `scenario` from the plan's start formation (the planner on
/// the plan's regions and reference, the plant integrating `q_dot = u`, real-shape
/// collision checks). A planning failure is an `outcome`, not an exception. Releases the
/// GIL.
#[pyfunction]
pub fn simulate(
    py: Python<'_>,
    scenario: &Scenario,
    regions: &FreeRegions,
    plan: &GlobalPlan,
) -> PyResult<Simulation> {
    Simulation::compute(py, scenario, regions, plan)
}

/// What `mmr run SCENARIO` does: decomposes the free space, plans, and simulates (the
/// same computation as the CLI, so the log equals its run.json). Releases the GIL.
#[pyfunction]
pub fn run(py: Python<'_>, scenario: &Scenario) -> PyResult<Simulation> {
    let s = Arc::clone(&scenario.inner);
    let (_, result) = py.detach(|| pipeline::run(&s)).map_err(|e| match e {
        PipelineError::Regions(e) => region_error(py, &e),
        PipelineError::Plan(e) => planning_error(py, &e),
        PipelineError::Simulation(e) => simulation_error(py, &e),
    })?;
    Ok(Simulation::new(
        result,
        s.team.n_robots(),
        s.dynamic_obstacles.len(),
    ))
}

/// The log of a closed-loop run, one row per `Tc` instant (T rows; the last row is the
/// final state with zero controls).
#[pyclass(module = "mmr", name = "Simulation", frozen)]
#[derive(Debug, Clone)]
pub struct Simulation {
    inner: Arc<SimulationResult>,
    n: usize,
    m: usize,
}

impl Simulation {
    fn new(result: SimulationResult, n: usize, m: usize) -> Self {
        Simulation {
            inner: Arc::new(result),
            n,
            m,
        }
    }

    fn column(&self, f: impl Fn(&core::Step) -> f64) -> Vec<f64> {
        self.inner.steps.iter().map(f).collect()
    }
}

#[pymethods]
impl Simulation {
    /// Same as `mmr.simulate(scenario, regions, plan)`. Releases the GIL while it runs.
    #[staticmethod]
    pub fn compute(
        py: Python<'_>,
        scenario: &Scenario,
        regions: &FreeRegions,
        plan: &GlobalPlan,
    ) -> PyResult<Simulation> {
        let (s, free, p, r) = (
            Arc::clone(&scenario.inner),
            Arc::clone(&regions.inner),
            Arc::clone(&plan.inner),
            Arc::clone(&plan.reference),
        );
        let result = py
            .detach(|| core::simulate(&s, &free, &p, &r))
            .map_err(|e| simulation_error(py, &e))?;
        Ok(Simulation::new(
            result,
            s.team.n_robots(),
            s.dynamic_obstacles.len(),
        ))
    }

    /// Why the run ended: `"reached_goal"`, `"collision"`, `"stopped"` or `"timeout"`.
    #[getter]
    fn outcome(&self) -> &'static str {
        match self.inner.outcome {
            Outcome::ReachedGoal => "reached_goal",
            Outcome::Collision => "collision",
            Outcome::Stopped => "stopped",
            Outcome::Timeout => "timeout",
        }
    }

    /// Times (s), shape (T,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column(|s| s.t))
    }

    /// Object poses `[x, y, psi]`, shape (T, 3).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(
            py,
            &self
                .inner
                .steps
                .iter()
                .map(|s| s.object)
                .collect::<Vec<_>>(),
        )
    }

    /// Robot states, shape (T, n, 6), rows `[x, y, phi, q1, q2, q3]`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let values = self
            .inner
            .steps
            .iter()
            .flat_map(|s| s.robots.iter().flatten().copied())
            .collect();
        array_nd(py, &[self.inner.steps.len(), self.n, 6], values)
    }

    /// Inputs applied on `[t, t + Tc)`, shape (T, n, 6), rows `[vx, vy, omega, q1dot,
    /// q2dot, q3dot]` (world frame; zero in the last row).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let values = self
            .inner
            .steps
            .iter()
            .flat_map(|s| s.controls.iter().flatten().copied())
            .collect();
        array_nd(py, &[self.inner.steps.len(), self.n, 6], values)
    }

    /// True dynamic obstacles `[x, y, r]`, shape (T, m, 3).
    #[getter]
    fn dynamic_obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let values = self
            .inner
            .steps
            .iter()
            .flat_map(|s| s.dynamic_obstacles.iter().flatten().copied())
            .collect();
        array_nd(py, &[self.inner.steps.len(), self.m, 3], values)
    }

    /// Smallest real-shape distance to static obstacles and bounds over `[t, t + Tc]`,
    /// shape (T,) (m).
    #[getter]
    fn static_margins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column(|s| s.static_margin_m))
    }

    /// Smallest real-shape distance to dynamic obstacles over `[t, t + Tc]`, shape (T,)
    /// (m; `inf` without obstacles).
    #[getter]
    fn dynamic_margins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column(|s| s.dynamic_margin_m))
    }

    /// Max-norm grasp residual at each `t`, shape (T,) (m / rad).
    #[getter]
    fn grasp_residuals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.column(|s| s.grasp_residual))
    }

    /// One dict per horizon: `t`, `solve_s`, `method`, `newton_iterations`,
    /// `sqp_iterations`, `qp_solves`, `qp_iterations`, `factorisations`, `sqp_fallback`,
    /// `sqp_from_interior_point`, `active_constraints`, `active_set_changes`,
    /// `switches_held`, `status` (`converged`/`feasible`/`failed`), `solver_status`, `executed`
    /// (`plan`/`tail`/`evade`/`stop`), `regions` (first and last step) — the `horizons` of
    /// run.json.
    #[getter]
    fn horizons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.horizons)
    }

    /// One dict per replanning from where the team was, in time order: `t` (s), `reason`
    /// (`left_polygons`/`failed_horizons`/`stalled`), `path_length_m` (m; None where
    /// planning failed), `error` (why, or None) — the `replans` of run.json.
    #[getter]
    fn replans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.replans)
    }

    /// The figures of the run as a dict (the `summary` of run.json: outcome, times,
    /// status counts, solve-time statistics, margins, grasp residual, goal distance,
    /// replannings).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.summary)
    }

    /// Number of robots n.
    #[getter]
    fn n_robots(&self) -> usize {
        self.n
    }

    /// The whole log as plain Python data (`steps`, `horizons`, `replans`, `outcome`,
    /// `summary` as in run.json).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &*self.inner)
    }

    fn __len__(&self) -> usize {
        self.inner.steps.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(outcome={:?}, {} steps, {} horizons)",
            self.outcome(),
            self.inner.steps.len(),
            self.inner.horizons.len()
        )
    }
}
