//! `mmr.Simulation`, `mmr.simulate` and `mmr.run`: the receding-horizon simulation
//! ([`mmr_core::simulation::simulate`]) and its log, sampled every `Tc`.

use crate::convert::{array1, array2, array_nd, to_python_data};
use crate::errors::{input_error, planning_error, region_error, simulation_error};
use crate::plan::GlobalPlan;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use mmr_core::global_plan::GlobalPlan as CorePlan;
use mmr_core::io::RunFile;
use mmr_core::pipeline::{self, PipelineError};
use mmr_core::reference::ReferenceTrajectory;
use mmr_core::regions::FreeRegions as CoreRegions;
use mmr_core::scenario::Scenario as CoreScenario;
use mmr_core::simulation::{self as core, Outcome, SimulationResult};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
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
    let (offline, result) = py.detach(|| pipeline::run(&s)).map_err(|e| match e {
        PipelineError::Regions(e) => region_error(py, &e),
        PipelineError::Plan(e) => planning_error(py, &e),
        PipelineError::Simulation(e) => simulation_error(py, &e),
    })?;
    Ok(Simulation::new(
        result,
        Inputs {
            scenario: s,
            regions: Arc::new(offline.regions),
            plan: Arc::new(offline.plan),
            reference: Arc::new(offline.reference),
        },
    ))
}

/// What a run was computed from (run.json holds them next to the run).
#[derive(Debug, Clone)]
struct Inputs {
    scenario: Arc<CoreScenario>,
    regions: Arc<CoreRegions>,
    plan: Arc<CorePlan>,
    reference: Arc<ReferenceTrajectory>,
}

/// The log of a closed-loop run, one row per `Tc` instant (T rows; the last row is the
/// final state with zero controls).
#[pyclass(module = "mmr", name = "Simulation", frozen)]
#[derive(Debug, Clone)]
pub struct Simulation {
    inner: Arc<SimulationResult>,
    inputs: Inputs,
    n: usize,
    m: usize,
}

impl Simulation {
    fn new(result: SimulationResult, inputs: Inputs) -> Self {
        Simulation {
            inner: Arc::new(result),
            n: inputs.scenario.team.n_robots(),
            m: inputs.scenario.dynamic_obstacles.len(),
            inputs,
        }
    }

    /// The run.json of this run.
    fn run_file(&self) -> RunFile<'_> {
        let i = &self.inputs;
        RunFile::new(&i.scenario, &i.regions, &i.plan, &i.reference, &self.inner)
    }

    /// The run.json of this run as JSON data.
    fn run_json(&self) -> PyResult<serde_json::Value> {
        serde_json::to_value(self.run_file()).map_err(|e| PyOSError::new_err(e.to_string()))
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
            Inputs {
                scenario: s,
                regions: free,
                plan: p,
                reference: r,
            },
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

    /// One dict per horizon, the `horizons` of run.json with the same fields (`t`,
    /// `solve_s`, the iteration counts, the switch flags, `status`, `executed`, `regions`
    /// and the others: docs/reference.md, run.json).
    #[getter]
    fn horizons<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.inner.horizons)
    }

    /// One dict per replanning from where the team was, in time order: `t` (s), `reason`
    /// (`left_polygons`/`failed_horizons`/`stalled`/`obstacle_appeared`), `path_length_m` (m; None where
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

    /// The run as plain Python data: what the CLI's run.json holds (`format`, `scenario`,
    /// `static_obstacles`, `regions`, `plan`, `reference`, `steps`, `horizons`, `replans`,
    /// `outcome`, `summary`), so `mmr render` reads it as JSON.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.run_file())
    }

    /// Writes the run as run.json at `path` (what `mmr run` writes; `mmr render` and
    /// `mmr.render` read it).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let text = serde_json::to_string_pretty(&self.run_file())
            .map_err(|e| PyOSError::new_err(e.to_string()))?;
        std::fs::write(&path, text)
            .map_err(|e| PyOSError::new_err(format!("cannot write {}: {e}", path.display())))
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

/// `mmr.render(run, out_dir)`: the figures of `mmr render` (snapshots, plots, GIF,
/// viewer.html) of a `Simulation`, of run.json / plan.json data (a dict) or of such a file, written into
/// `out_dir` (created if missing). Returns the files written. Raises `InputError`
/// (argument `run`) for a file that is not a valid run or plan, `OSError` when a file
/// cannot be written. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (run, out_dir, *, gif = true))]
pub fn render(
    py: Python<'_>,
    run: &Bound<'_, PyAny>,
    out_dir: PathBuf,
    gif: bool,
) -> PyResult<Vec<PathBuf>> {
    let opts = mmr_render::RenderOptions {
        gif,
        ..Default::default()
    };
    let rendered = match run_input(py, run)? {
        RunInput::Data(value, origin) => {
            py.detach(|| mmr_render::render_value(value, Path::new(origin), &out_dir, &opts))
        }
        RunInput::File(path) => py.detach(|| mmr_render::render_file(&path, &out_dir, &opts)),
    };
    match rendered {
        Ok(done) => Ok(done.files),
        Err(e) if e.exit_code() == 2 => Err(input_error("run", e)),
        Err(e) => Err(PyOSError::new_err(e.to_string())),
    }
}

/// What `mmr.render` and `mmr.write_mcap` were given: run data (with its name for
/// messages) or a file.
enum RunInput {
    Data(serde_json::Value, &'static str),
    File(PathBuf),
}

fn run_input(py: Python<'_>, run: &Bound<'_, PyAny>) -> PyResult<RunInput> {
    if let Ok(sim) = run.extract::<PyRef<'_, Simulation>>() {
        return Ok(RunInput::Data(sim.run_json()?, "<Simulation>"));
    }
    if run.is_instance_of::<pyo3::types::PyDict>() {
        // run.json or plan.json data (e.g. `mmr.adapters.RunLog.to_run_dict`), read by the
        // same checks as a file
        let text: String = py
            .import("json")?
            .call_method1("dumps", (run,))
            .and_then(|t| t.extract())
            .map_err(|e| input_error("run", format!("not JSON data: {e}")))?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| input_error("run", format!("not JSON data: {e}")))?;
        return Ok(RunInput::Data(value, "<dict>"));
    }
    let path: PathBuf = run.extract().map_err(|_| {
        input_error(
            "run",
            "expected a Simulation, run.json or plan.json data (a dict) or the path of a run.json or plan.json",
        )
    })?;
    Ok(RunInput::File(path))
}

/// `mmr.write_mcap(run, path)`: the run as an MCAP file for Foxglove (topics and schemas
/// in `mmr_render::mcap_log`: the world, regions, plan and reference, then every step's
/// formation, moving obstacles with their prediction, poses, margins and every horizon
/// solve) from a `Simulation`, run.json data (a dict, e.g. `RunLog.to_run_dict`) or a
/// run.json file. Raises `InputError` (argument `run`) for input that is not a valid run
/// (a plan included), `OSError` when the file cannot be written. Releases the GIL.
#[pyfunction]
pub fn write_mcap(py: Python<'_>, run: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let written = match run_input(py, run)? {
        RunInput::Data(value, origin) => {
            py.detach(|| mmr_render::mcap_log::write_value(value, Path::new(origin), &path))
        }
        RunInput::File(input) => py.detach(|| mmr_render::mcap_log::write_file(&input, &path)),
    };
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.exit_code() == 2 => Err(input_error("run", e)),
        Err(e) => Err(PyOSError::new_err(e.to_string())),
    }
}
