//! `mmr.Nmpc`, `mmr.Horizon` and `mmr.Evasion`: the receding-horizon planner
//! ([`mmr_core::nmpc::NmpcPlanner`]), one horizon's solution
//! ([`mmr_core::nmpc::HorizonSolution`]), the planner's fallback
//! ([`mmr_core::nmpc::fallback`]) and the replanning from where the team is
//! ([`mmr_core::global_plan::plan_from`]).
//!
//! The measured state is the full formation configuration: object pose `pose (3,)` and
//! robot states `states (n, 6)` (rows `[x, y, phi, q1, q2, q3]`), as everywhere in the
//! package. Hardware that measures the robots only derives the object pose through the
//! grasp (`mmr.adapters.object_pose_from_robots`). Obstacle estimates are a sequence of
//! `(position (2,), velocity (2,), radius)` tuples or of objects with `position`,
//! `velocity` and `radius` attributes (e.g. `mmr.DynamicObstacle`); entry `d` fills the
//! planner's obstacle slot `d` (the scenario's `dynamic_obstacles` fix the number of
//! slots; more entries than slots raise `mmr.InputError` (argument `obstacles`): an
//! estimate is never dropped; missing ones leave their slot inactive). Counts (`steps`)
//! and times (`t`) are checked before anything is allocated or solved.

use crate::convert::{array1, array2, array_nd, rows, vector, Dim};
use crate::errors::{
    count_argument, formation_error, input_error, nmpc_error, planning_error, region_error,
    sqp_error, time_argument,
};
use crate::formation::configuration;
use crate::plan::GlobalPlan;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use mmr_core::formation::{FormationError, FormationLayout};
use mmr_core::global_plan::{self, PlanError};
use mmr_core::nmpc::{self as core, fallback, HorizonSolution, NmpcPlanner, ObstacleEstimate};
use mmr_core::optim::SqpError;
use mmr_core::regions;
use mmr_core::regions::FreeRegions as CoreFreeRegions;
use mmr_core::scenario::Scenario as CoreScenario;
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PySequence, PyTuple};
use std::sync::Arc;

/// Reads the obstacle estimates (see the module docs).
pub fn obstacle_estimates(obstacles: &Bound<'_, PyAny>) -> PyResult<Vec<ObstacleEstimate>> {
    let seq = obstacles
        .downcast::<PySequence>()
        .map_err(|_| input_error("obstacles", "expected a sequence of (position (2,), velocity (2,), radius) or DynamicObstacle-like objects"))?;
    let mut out = Vec::with_capacity(seq.len()?);
    for (d, item) in seq.try_iter()?.enumerate() {
        let item = item?;
        let (position, velocity, radius) = if item.hasattr("position")? {
            (
                item.getattr("position")?,
                item.getattr("velocity")?,
                item.getattr("radius")?,
            )
        } else {
            let tuple = item.downcast::<PyTuple>().map_err(|_| {
                input_error(&format!("obstacles[{d}]"), "expected (position (2,), velocity (2,), radius) or an object with those attributes")
            })?;
            if tuple.len() != 3 {
                return Err(input_error(
                    &format!("obstacles[{d}]"),
                    format!(
                        "expected 3 items (position, velocity, radius), got {}",
                        tuple.len()
                    ),
                ));
            }
            (tuple.get_item(0)?, tuple.get_item(1)?, tuple.get_item(2)?)
        };
        let radius: f64 = radius
            .extract()
            .map_err(|_| input_error(&format!("obstacles[{d}].radius"), "expected a float"))?;
        out.push(ObstacleEstimate {
            position: vector::<2>(&position, &format!("obstacles[{d}].position"))?,
            velocity: vector::<2>(&velocity, &format!("obstacles[{d}].velocity"))?,
            radius,
        });
    }
    Ok(out)
}

/// A state sequence (flat `X` vectors) as `(poses (K, 3), states (K, n, 6))`.
pub type Trajectory<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArrayDyn<f64>>);

/// Splits flat configurations into `(poses (K, 3), states (K, n, 6))`.
pub fn trajectory<'py>(py: Python<'py>, xs: &[Vec<f64>], n: usize) -> PyResult<Trajectory<'py>> {
    let o = FormationLayout::OBJECT_DIM;
    let poses: Vec<[f64; 3]> = xs.iter().map(|x| [x[0], x[1], x[2]]).collect();
    let states: Vec<f64> = xs
        .iter()
        .flat_map(|x| x[o..o + FormationLayout::ROBOT_DIM * n].iter().copied())
        .collect();
    Ok((
        array2(py, &poses)?,
        array_nd(py, &[xs.len(), n, FormationLayout::ROBOT_DIM], states)?,
    ))
}

/// The first non-finite value of a formation configuration `X`, named as the argument
/// (`pose[i]` or `states[i, j]`), as the core's `FormationError::NonFinite`.
fn non_finite_configuration(x: &[f64]) -> Option<FormationError> {
    let index = x.iter().position(|v| !v.is_finite())?;
    let (o, r) = (FormationLayout::OBJECT_DIM, FormationLayout::ROBOT_DIM);
    let field = if index < o {
        format!("pose[{index}]")
    } else {
        format!("states[{}, {}]", (index - o) / r, (index - o) % r)
    };
    Some(FormationError::NonFinite {
        field,
        value: x[index],
    })
}

/// Why `Nmpc.replan` failed: no new plan, or no planner on it.
enum ReplanError {
    Plan(PlanError),
    Nmpc(core::NmpcError),
    Regions(mmr_core::regions::RegionError),
}

impl ReplanError {
    /// The Python exception of the stage that failed.
    fn into_py_err(self, py: Python<'_>) -> PyErr {
        match self {
            ReplanError::Plan(e) => planning_error(py, &e),
            ReplanError::Nmpc(e) => nmpc_error(py, &e),
            ReplanError::Regions(e) => region_error(py, &e),
        }
    }
}

/// The online planner of one run (stateful: it warm-starts every horizon from the last
/// usable one and tracks the progress along the plan's regions).
#[pyclass(module = "mmr", name = "Nmpc")]
pub struct Nmpc {
    planner: NmpcPlanner,
    /// The scenario and regions it was built with (what a replanning plans in).
    scenario: Arc<CoreScenario>,
    free: Arc<CoreFreeRegions>,
    /// The global plan the planner follows (the last replanned one).
    plan: GlobalPlan,
    /// The static world of the evasive stop.
    world: fallback::StaticWorld,
    n: usize,
    tc: f64,
    te: f64,
    th: f64,
    d_safe_dyn: f64,
}

#[pymethods]
impl Nmpc {
    /// Builds the planner of `scenario` over the plan's path regions, tracking the plan's
    /// reference, from the initial formation `pose (3,)` + `states (n, 6)` (default: the
    /// plan's start node). Raises `PlanningError` (kind `unusable_plan`) for a plan
    /// without a path edge, `FormationError` or `SolverError` for a bad team or state.
    #[new]
    #[pyo3(signature = (scenario, regions, plan, pose = None, states = None))]
    fn new(
        py: Python<'_>,
        scenario: &Scenario,
        regions: &FreeRegions,
        plan: &GlobalPlan,
        pose: Option<&Bound<'_, PyAny>>,
        states: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = scenario.inner.team.n_robots();
        let x0 = match (pose, states) {
            (Some(p), Some(s)) => configuration(p, s, n)?,
            (None, None) => match plan.inner.nodes.first() {
                Some(node) => node.configuration(),
                None => {
                    return Err(nmpc_error(
                        py,
                        &core::NmpcError::Plan("the plan has no start node".into()),
                    ))
                }
            },
            _ => {
                return Err(input_error(
                    "pose",
                    "give both `pose` and `states`, or neither",
                ))
            }
        };
        let (s, free, p, reference) = (
            Arc::clone(&scenario.inner),
            Arc::clone(&regions.inner),
            Arc::clone(&plan.inner),
            (*plan.reference).clone(),
        );
        let planner = py
            .detach(move || NmpcPlanner::new(&s, &free, &p, reference, &x0))
            .map_err(|e| nmpc_error(py, &e))?;
        let settings = &scenario.inner.nmpc;
        let world = fallback::StaticWorld::of(&scenario.inner, &regions.inner);
        Ok(Nmpc {
            planner,
            scenario: Arc::clone(&scenario.inner),
            free: Arc::clone(&regions.inner),
            plan: plan.clone(),
            world,
            n,
            tc: scenario.inner.planner.step_s,
            te: settings.execution_s,
            th: settings.horizon_s,
            d_safe_dyn: scenario.inner.planner.d_safe_dyn_m,
        })
    }

    /// Plans anew from where the team is: the global plan from the measured formation
    /// `pose (3,)` + `states (n, 6)` to the scenario's goal through the regions this
    /// planner was built with (node 0 is that formation where the whole of it lies in a
    /// region with `d_safe`, else the formation optimised at its object pose), and the
    /// planner rebuilt on it, its reference starting at time `t` (s): the new plan's
    /// reference at time `tau` is tracked at `t + tau`. The new plan becomes `plan`, the
    /// warm start and the progress start afresh. Raises `PlanningError` (with
    /// `certificate` where no path is proven), `FormationError` (kind `non_finite` for a
    /// NaN or infinite state, naming the entry) or `SolverError`, and then keeps the
    /// previous plan and planner. Releases the GIL.
    fn replan(
        &mut self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        t: f64,
    ) -> PyResult<GlobalPlan> {
        let x = configuration(pose, states, self.n)?;
        if let Some(e) = non_finite_configuration(&x) {
            return Err(formation_error(py, &e));
        }
        time_argument(t, "t")?;
        let (s, free) = (Arc::clone(&self.scenario), Arc::clone(&self.free));
        let result = py.detach(move || {
            let plan = global_plan::plan_from(&s, &free, &x).map_err(ReplanError::Plan)?;
            // the planner starts where the team is (as the simulation's replanning does)
            let (planner, reference) =
                NmpcPlanner::replanned(&s, &free, &plan, &x, t).map_err(ReplanError::Nmpc)?;
            Ok((plan, reference, planner))
        });
        match result {
            Ok((plan, reference, planner)) => {
                self.planner = planner;
                self.plan = GlobalPlan {
                    inner: Arc::new(plan),
                    reference: Arc::new(reference),
                };
                Ok(self.plan.clone())
            }
            Err(e) => Err(ReplanError::into_py_err(e, py)),
        }
    }

    /// A static convex obstacle appeared (`vertices (k, 2)`, m, either winding; a pallet
    /// dropped in an aisle): it joins the static world, the free regions are decomposed
    /// anew in that world with the start at the measured formation `pose (3,)` +
    /// `states (n, 6)`, and the planner plans anew from that formation as
    /// :meth:`replan` does, its reference starting at `t` (s). Returns the new plan. The
    /// new `regions`, `scenario` (whose world holds the obstacle) and the evasive stop's
    /// static world replace the previous ones. Raises `InputError` (argument `vertices`)
    /// for a polygon that is not convex, leaves the bounds or has a degenerate area,
    /// `RegionError`, `PlanningError` (with `certificate` where no path is proven) or
    /// `SolverError`, and then keeps the previous world, regions, plan and planner.
    /// Releases the GIL.
    fn add_static_obstacle(
        &mut self,
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        t: f64,
    ) -> PyResult<GlobalPlan> {
        let polygon = rows::<2>(vertices, "vertices", Dim::Any("k"))?;
        let x = configuration(pose, states, self.n)?;
        if let Some(e) = non_finite_configuration(&x) {
            return Err(formation_error(py, &e));
        }
        time_argument(t, "t")?;
        let world = self
            .scenario
            .with_obstacle(&polygon)
            .map_err(|e| input_error("vertices", e))?;
        let result = py.detach(move || {
            // the regions of the new world, the start at the team's formation
            let mut from = world.clone();
            from.task.start = [x[0], x[1], x[2]];
            let free = regions::decompose(&from).map_err(ReplanError::Regions)?;
            let plan = global_plan::plan_from(&from, &free, &x).map_err(ReplanError::Plan)?;
            let (planner, reference) =
                NmpcPlanner::replanned(&from, &free, &plan, &x, t).map_err(ReplanError::Nmpc)?;
            Ok((world, free, plan, reference, planner))
        });
        match result {
            Ok((world, free, plan, reference, planner)) => {
                self.world = fallback::StaticWorld::of(&world, &free);
                self.scenario = Arc::new(world);
                self.free = Arc::new(free);
                self.planner = planner;
                self.plan = GlobalPlan {
                    inner: Arc::new(plan),
                    reference: Arc::new(reference),
                };
                Ok(self.plan.clone())
            }
            Err(e) => Err(ReplanError::into_py_err(e, py)),
        }
    }

    /// The free regions the planner plans in (those it was built with, or the last
    /// decomposed by :meth:`add_static_obstacle`).
    #[getter]
    fn regions(&self) -> FreeRegions {
        FreeRegions {
            inner: Arc::clone(&self.free),
        }
    }

    /// The scenario the planner plans in: the one it was built with, its world holding
    /// the obstacles added by :meth:`add_static_obstacle`.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: Arc::clone(&self.scenario),
        }
    }

    /// Plans one horizon at time `t` (s) from the measured formation `pose (3,)` +
    /// `states (n, 6)` and the obstacle estimates. A non-converged horizon is a `status`
    /// (`"feasible"` or `"failed"`), not an exception. Releases the GIL.
    #[pyo3(signature = (pose, states, obstacles = None, t = 0.0))]
    fn step(
        &mut self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        obstacles: Option<&Bound<'_, PyAny>>,
        t: f64,
    ) -> PyResult<Horizon> {
        let x0 = configuration(pose, states, self.n)?;
        time_argument(t, "t")?;
        let estimates = match obstacles {
            Some(o) => obstacle_estimates(o)?,
            None => Vec::new(),
        };
        let planner = &mut self.planner;
        let solution = py
            .detach(move || planner.plan(t, &x0, &estimates))
            .map_err(|e| nmpc_error(py, &e))?;
        Ok(Horizon {
            inner: Arc::new(solution),
            n: self.n,
            tc: self.tc,
        })
    }

    /// The fallback after a failed horizon: the still-valid tail of `previous` (the last
    /// usable horizon) from time `t`, `steps + 1` states (default `steps` =
    /// `execution_steps`), as `(poses (steps+1, 3), states (steps+1, n, 6))`; `None` when
    /// the tail is not valid (off its time grid, too short, the measured state is not its
    /// state at `t`, or a predicted obstacle comes closer than `d_safe,dyn` to it): then
    /// `stop` applies.
    #[pyo3(signature = (previous, t, pose, states, obstacles = None, steps = None))]
    #[allow(clippy::too_many_arguments)]
    fn fallback_tail<'py>(
        &self,
        py: Python<'py>,
        previous: &Horizon,
        t: f64,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
        obstacles: Option<&Bound<'py, PyAny>>,
        steps: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<Trajectory<'py>>> {
        let x0 = configuration(pose, states, self.n)?;
        time_argument(t, "t")?;
        let estimates = match obstacles {
            Some(o) => obstacle_estimates(o)?,
            None => Vec::new(),
        };
        check_estimates(&estimates, self.obstacle_slots())?;
        let steps = self.steps_argument(steps)?;
        match fallback::tail(
            self.planner.model(),
            &previous.inner,
            t,
            &x0,
            steps,
            self.tc,
            &estimates,
            self.d_safe_dyn,
        ) {
            Some(seq) => Ok(Some(trajectory(py, &seq, self.n)?)),
            None => Ok(None),
        }
    }

    /// The controlled stop: the measured formation held for `steps` steps (default
    /// `execution_steps`), `(poses (steps+1, 3), states (steps+1, n, 6))`; its controls
    /// are zero.
    #[pyo3(signature = (pose, states, steps = None))]
    fn stop<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
        steps: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Trajectory<'py>> {
        let x0 = configuration(pose, states, self.n)?;
        let steps = self.steps_argument(steps)?;
        trajectory(py, &fallback::stop(&x0, steps), self.n)
    }

    /// The stop that still avoids, after a failed horizon at time `t` (s): from the
    /// measured formation `pose (3,)` + `states (n, 6)`, hold still where no obstacle
    /// (predicted at constant velocity from the estimates) comes within `d_safe,dyn` over
    /// `Th`; else translate the formation rigidly (grasp, headings and arms held) at one
    /// velocity inside the base velocity box for `steps` steps (default
    /// `execution_steps`), keeping the static clearance `d_safe` (or what it is now, where
    /// less), preferring the planner's current polygon and the free regions. Where a tail
    /// is also valid, the simulation executes the evasion instead when `hold_slack_m < 0`.
    /// After executing it, call `forget_plan`. `previous_velocity (2,)`: the velocity of
    /// the evasion executed last while no plan has been executed since (m/s), kept where it
    /// is better or scores within a centimetre of the best; `previous_move_s`: how long
    /// that escape still moves before it holds (s; its `move_s` less the time executed of
    /// it), scored with that continuation too (default: `max(steps Tc, Te)`, a fresh
    /// escape's). Raises `SolverError` (kind `non_finite_input`) for a non-finite state or
    /// estimate, `InputError` for a non-finite `previous_velocity` or a `previous_move_s`
    /// that is not positive and finite.
    #[pyo3(signature = (t, pose, states, obstacles = None, steps = None, previous_velocity = None, previous_move_s = None))]
    #[allow(clippy::too_many_arguments)]
    fn evade(
        &self,
        py: Python<'_>,
        t: f64,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        obstacles: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
        previous_velocity: Option<[f64; 2]>,
        previous_move_s: Option<f64>,
    ) -> PyResult<Evasion> {
        if let Some(v) = previous_velocity.filter(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(input_error(
                "previous_velocity",
                format!("expected a finite velocity (m/s), got {v:?}"),
            ));
        }
        if let Some(m) = previous_move_s.filter(|m| !(m.is_finite() && *m > 0.0)) {
            return Err(input_error(
                "previous_move_s",
                format!("expected a positive finite duration (s), got {m}"),
            ));
        }
        let x0 = configuration(pose, states, self.n)?;
        if let Some(index) = x0.iter().position(|v| !v.is_finite()) {
            return Err(sqp_error(
                py,
                &SqpError::NonFiniteInput {
                    what: "measured formation state X^0",
                    index,
                },
            ));
        }
        time_argument(t, "t")?;
        let estimates = match obstacles {
            Some(o) => obstacle_estimates(o)?,
            None => Vec::new(),
        };
        let finite = |o: &ObstacleEstimate| {
            o.position
                .iter()
                .chain(&o.velocity)
                .chain([&o.radius])
                .all(|v| v.is_finite())
        };
        if let Some(index) = estimates.iter().position(|o| !finite(o)) {
            let what = "obstacle estimate (position, velocity, radius)";
            return Err(sqp_error(py, &SqpError::NonFiniteInput { what, index }));
        }
        check_estimates(&estimates, self.obstacle_slots())?;
        let steps = self.steps_argument(steps)?;
        let (model, polygon) = (self.planner.model(), self.planner.current_polygon());
        let previous = previous_velocity.map(|velocity| fallback::Escape {
            velocity,
            move_s: previous_move_s.unwrap_or((steps as f64 * self.tc).max(self.te)),
        });
        let evasion = fallback::evade(
            model,
            &x0,
            steps,
            self.tc,
            &estimates,
            &self.world,
            polygon,
            self.d_safe_dyn,
            self.te,
            self.th,
            previous,
        );
        Ok(Evasion {
            inner: Arc::new(evasion),
            t,
            n: self.n,
            tc: self.tc,
        })
    }

    /// Drops the last usable horizon as the warm start (after executing a stop or an
    /// evasion, whose motion left it): the next horizon starts from the measured state
    /// held, as the first one does. The progress along the path is kept.
    fn forget_plan(&mut self) {
        self.planner.forget_plan();
    }

    /// Whether some polygon of the plan's chain, from the current progress on, holds the
    /// whole formation `pose (3,)` + `states (n, 6)` (base and object circles with
    /// `d_safe`): `False` after the formation has left its polygons (an evasion), when a
    /// `replan` is due; `False` for a non-finite state.
    fn holds(&self, pose: &Bound<'_, PyAny>, states: &Bound<'_, PyAny>) -> PyResult<bool> {
        let x = configuration(pose, states, self.n)?;
        Ok(x.iter().all(|v| v.is_finite()) && self.planner.holds(&x))
    }

    /// The global plan the planner follows: the one it was built with, or the last
    /// `replan`'s.
    #[getter]
    fn plan(&self) -> GlobalPlan {
        self.plan.clone()
    }

    /// The reference is read at `t - reference_offset_s` (s): zero at first, the time of
    /// the last `replan` after one, moved forward by the re-timing of a team that fell
    /// behind its reference.
    #[getter]
    fn reference_offset_s(&self) -> f64 {
        self.planner.reference_offset()
    }

    /// Whether the planner is recovering from falling behind its reference: since a
    /// re-timing the team has not yet entered the polygon after the one it was in.
    #[getter]
    fn recovering(&self) -> bool {
        self.planner.recovering()
    }

    /// Since when (s) every horizon has found the team stalled behind its reference, or
    /// `None` while it progresses (the simulation replans after two horizon lengths of it).
    #[getter]
    fn stalled_since(&self) -> Option<f64> {
        self.planner.stalled_since()
    }

    /// The last usable horizon (the warm start of the next one), or `None`.
    #[getter]
    fn previous(&self) -> Option<Horizon> {
        self.planner.previous().map(|p| Horizon {
            inner: Arc::new(p.clone()),
            n: self.n,
            tc: self.tc,
        })
    }

    /// Number of robots n.
    #[getter]
    fn n_robots(&self) -> usize {
        self.n
    }

    /// Horizon steps `N_h = Th / Tc`.
    #[getter]
    fn horizon_steps(&self) -> usize {
        self.planner.problem().steps()
    }

    /// Steps executed per horizon, `Te / Tc`.
    #[getter]
    fn execution_steps(&self) -> usize {
        self.planner.execution_steps()
    }

    /// Control / discretisation step `Tc` (s).
    #[getter]
    fn tc(&self) -> f64 {
        self.tc
    }

    /// Execution time `Te` between replannings (s).
    #[getter]
    fn te(&self) -> f64 {
        self.te
    }

    /// Prediction horizon `Th` (s).
    #[getter]
    fn th(&self) -> f64 {
        self.th
    }

    /// Number of dynamic obstacle slots (the scenario's `dynamic_obstacles`).
    #[getter]
    fn obstacle_slots(&self) -> usize {
        self.planner.problem().dynamic_slots()
    }

    /// Current progress index along the plan's path regions.
    #[getter]
    fn progress(&self) -> usize {
        self.planner.progress()
    }

    /// Max-norm grasp residual of `pose (3,)` + `states (n, 6)` under this planner's
    /// formation model (m / rad).
    fn grasp_residual(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        let x = configuration(pose, states, self.n)?;
        self.planner
            .model()
            .grasp_residual(&x)
            .map_err(|e| formation_error(py, &e))
    }

    fn __repr__(&self) -> String {
        format!(
            "Nmpc(n_robots={}, Tc={}, Te={}, Th={}, N_h={})",
            self.n,
            self.tc,
            self.te,
            self.th,
            self.planner.problem().steps()
        )
    }
}

/// Most steps of a `stop`, `fallback_tail` or `evade` (what the simulation records at
/// most, `crate::scenario::validate::SIMULATION_STEPS`): bounded before the states are
/// allocated.
pub const MAX_STEPS: usize = 100_000;

impl Nmpc {
    /// The `steps` argument: default `execution_steps`, else a whole number in
    /// `[0, MAX_STEPS]`.
    fn steps_argument(&self, steps: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        match steps {
            None => Ok(self.planner.execution_steps()),
            Some(s) if s.is_none() => Ok(self.planner.execution_steps()),
            Some(s) => count_argument(s, "steps", 0, MAX_STEPS),
        }
    }
}

/// The estimates of a fallback: at most `slots` of them (as `Nmpc.step`), each finite with
/// a radius within the scenario's range of `dynamic_obstacles[].radius`.
fn check_estimates(estimates: &[ObstacleEstimate], slots: usize) -> PyResult<()> {
    use mmr_core::scenario::validate::DYNAMIC_RADIUS;
    if estimates.len() > slots {
        return Err(input_error("obstacles", format!("{} obstacle estimates for {slots} slots (the scenario's dynamic_obstacles fix them): the extra ones would be ignored", estimates.len())));
    }
    for (d, o) in estimates.iter().enumerate() {
        if let Err(e) = DYNAMIC_RADIUS.check(&format!("obstacles[{d}].radius"), o.radius) {
            return Err(input_error(
                &format!("obstacles[{d}].radius"),
                e.to_string()
                    .split_once(": ")
                    .map(|(_, m)| m.to_string())
                    .unwrap_or_default(),
            ));
        }
        if !o.position.iter().chain(&o.velocity).all(|v| v.is_finite()) {
            return Err(input_error(
                &format!("obstacles[{d}]"),
                format!(
                    "position {:?} and velocity {:?} must be finite",
                    o.position, o.velocity
                ),
            ));
        }
    }
    Ok(())
}

/// One horizon's solution (`N = N_h` steps of `Tc`).
#[pyclass(module = "mmr", name = "Horizon", frozen)]
#[derive(Debug, Clone)]
pub struct Horizon {
    inner: Arc<HorizonSolution>,
    n: usize,
    tc: f64,
}

#[pymethods]
impl Horizon {
    /// `"converged"`, `"feasible"` (usable, suboptimal) or `"failed"` (not usable: follow
    /// the fallback).
    #[getter]
    fn status(&self) -> &'static str {
        match self.inner.status {
            core::HorizonStatus::Converged => "converged",
            core::HorizonStatus::Feasible => "feasible",
            core::HorizonStatus::Failed => "failed",
        }
    }

    /// Whether the plan may be executed (status is not `"failed"`).
    #[getter]
    fn usable(&self) -> bool {
        self.inner.status.usable()
    }

    /// The status of the solve whose plan this is (of `method`), in snake case:
    /// `"converged"`, `"max_iterations"`, `"locally_infeasible"`, `"line_search_failed"`,
    /// `"step_too_small"`, `"qp_failed"`, `"no_feasibility_progress"` or
    /// `"hessian_regularization_failed"`.
    #[getter]
    fn solver_status(&self) -> &'static str {
        self.inner.solver_status.as_str()
    }

    /// The method whose solve gave the plan: `"interior_point"` or `"sqp"`.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.as_str()
    }

    /// Start time of the horizon (s).
    #[getter]
    fn t0(&self) -> f64 {
        self.inner.t
    }

    /// Times of the states `t0 + k Tc`, shape (N+1,) (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = (0..self.inner.states.len())
            .map(|k| self.inner.t + k as f64 * self.tc)
            .collect();
        array1(py, &t)
    }

    /// Planned object poses, shape (N+1, 3).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(trajectory(py, &self.inner.states, self.n)?.0)
    }

    /// Planned robot states, shape (N+1, n, 6), rows `[x, y, phi, q1, q2, q3]`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        Ok(trajectory(py, &self.inner.states, self.n)?.1)
    }

    /// Planned inputs, shape (N, n, 6), rows `[vx, vy, omega, q1dot, q2dot, q3dot]`
    /// (world-frame base velocities, m/s and rad/s), constant on `[t_k, t_k + Tc)`.
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let values: Vec<f64> = self.inner.controls.iter().flatten().copied().collect();
        array_nd(
            py,
            &[
                self.inner.controls.len(),
                self.n,
                FormationLayout::INPUT_DIM,
            ],
            values,
        )
    }

    /// Path-region index (into `GlobalPlan.path_regions`) constraining each step 1..N.
    #[getter]
    fn regions(&self) -> Vec<usize> {
        self.inner.regions.clone()
    }

    /// Newton iterations of the interior-point method over the horizon's solves.
    #[getter]
    fn newton_iterations(&self) -> usize {
        self.inner.newton_iterations
    }

    /// SQP iterations over the horizon's solves.
    #[getter]
    fn sqp_iterations(&self) -> usize {
        self.inner.sqp_iterations
    }

    /// QP subproblems the SQP solved.
    #[getter]
    fn qp_solves(&self) -> usize {
        self.inner.qp_solves
    }

    /// Interior-point iterations of the QP solver over the SQP's QPs.
    #[getter]
    fn qp_iterations(&self) -> usize {
        self.inner.qp_iterations
    }

    /// Factorisations, `newton_iterations + qp_iterations`: what the solve time is made of.
    #[getter]
    fn factorisations(&self) -> usize {
        self.inner.factorisations
    }

    /// Whether the SQP solved the horizon under `nlp_solver: interior_point`: the
    /// interior-point method did not converge.
    #[getter]
    fn sqp_fallback(&self) -> bool {
        self.inner.sqp_fallback
    }

    /// With `sqp_fallback`: whether the SQP started from the interior point's last iterate
    /// (it was feasible) rather than from the warm start.
    #[getter]
    fn sqp_from_interior_point(&self) -> bool {
        self.inner.sqp_from_interior_point
    }

    /// Whether the horizon failed where it asked for a new polygon and was solved again
    /// with the previous plan's polygons (iterations and solve time cover both solves).
    #[getter]
    fn switches_held(&self) -> bool {
        self.inner.switches_held
    }

    /// Whether a switching step could not hold the formation in the intersection of both
    /// polygons and the plan solved with every step in its own polygon was kept, its
    /// motion across each switch checked clear of the obstacles.
    #[getter]
    fn switches_straddled(&self) -> bool {
        self.inner.switches_straddled
    }

    /// Whether a switch was kept with `d_safe` at the steps only: solved with every step in
    /// its own polygon, a circle's motion across it leaves both polygons, and no hold-back
    /// was possible.
    #[getter]
    fn switches_at_steps_only(&self) -> bool {
        self.inner.switches_at_steps_only
    }

    /// `rti` mode: whether the horizon's single iteration was not executable (infeasible
    /// in its first steps, or an executed input beyond its limit by more than 0.1 %) and
    /// the horizon was solved in full instead.
    #[getter]
    fn rti_converged(&self) -> bool {
        self.inner.rti_converged
    }

    /// The smallest fraction to which an executed step of the plan was shortened so that
    /// its inputs lie within the input limits (1 where none was): the executed inputs
    /// (`controls[:execution_steps]`) are within the limits by construction.
    #[getter]
    fn executed_fraction(&self) -> f64 {
        self.inner.executed_fraction
    }

    /// Constraints of the plan at their bound within 1e-4 (m, rad, m/s or rad/s): the
    /// horizon's contacts.
    #[getter]
    fn active_constraints(&self) -> usize {
        self.inner.active_constraints
    }

    /// Constraints whose activity (within 1e-4) differs between the warm start and the
    /// plan: the change of the active set the solve had to find.
    #[getter]
    fn active_set_changes(&self) -> usize {
        self.inner.active_set_changes
    }

    /// Wall time of the horizon's solves (s).
    #[getter]
    fn solve_s(&self) -> f64 {
        self.inner.solve_s
    }

    /// Final constraint violation (max-norm); in `rti` mode over the first
    /// `max_failed_horizons` steps (what a fallback may execute).
    #[getter]
    fn infeasibility(&self) -> f64 {
        self.inner.infeasibility
    }

    /// Final objective value.
    #[getter]
    fn objective(&self) -> f64 {
        self.inner.objective
    }

    fn __len__(&self) -> usize {
        self.inner.controls.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Horizon(t0={}, status={:?}, method={:?}, {} steps, {} factorisations, {:.1} ms)",
            self.inner.t,
            self.status(),
            self.method(),
            self.inner.controls.len(),
            self.inner.factorisations,
            1e3 * self.inner.solve_s
        )
    }
}

/// The stop that still avoids (`Nmpc.evade`): the formation held still, or translated
/// rigidly away from the moving obstacles, over `len(evasion)` steps of `Tc`.
#[pyclass(module = "mmr", name = "Evasion", frozen)]
#[derive(Debug, Clone)]
pub struct Evasion {
    inner: Arc<fallback::Evasion>,
    t: f64,
    n: usize,
    tc: f64,
}

#[pymethods]
impl Evasion {
    /// Start time (s).
    #[getter]
    fn t0(&self) -> f64 {
        self.t
    }

    /// Times of the states `t0 + k Tc`, shape (K+1,) (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = (0..self.inner.states.len())
            .map(|k| self.t + k as f64 * self.tc)
            .collect();
        array1(py, &t)
    }

    /// Object poses, shape (K+1, 3).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(trajectory(py, &self.inner.states, self.n)?.0)
    }

    /// Robot states, shape (K+1, n, 6), rows `[x, y, phi, q1, q2, q3]`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        Ok(trajectory(py, &self.inner.states, self.n)?.1)
    }

    /// Inputs, shape (K, n, 6), rows `[vx, vy, 0, 0, 0, 0]` (every base at `velocity`,
    /// world frame, m/s), constant on `[t_k, t_k + Tc)`.
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let k = self.inner.states.len().saturating_sub(1);
        let v = self.inner.velocity;
        let row = [v[0], v[1], 0.0, 0.0, 0.0, 0.0];
        let values: Vec<f64> = std::iter::repeat_n(row, k * self.n).flatten().collect();
        array_nd(py, &[k, self.n, FormationLayout::INPUT_DIM], values)
    }

    /// The common velocity of the object and every base `[vx, vy]`, shape (2,) (m/s,
    /// world frame); zero: hold still.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, &self.inner.velocity)
    }

    /// Whether the formation moves (`velocity` is not zero): what the simulation records
    /// as `executed: "evade"` rather than `"stop"`.
    #[getter]
    fn evading(&self) -> bool {
        self.inner.velocity != [0.0, 0.0]
    }

    /// Smallest predicted clearance beyond `d_safe,dyn` of any formation circle to any
    /// obstacle over `Th`, the obstacles at constant velocity and the formation keeping
    /// `velocity` (m; negative: closer than `d_safe,dyn`; `inf` without obstacles).
    #[getter]
    fn dynamic_slack_m(&self) -> f64 {
        self.inner.dynamic_slack_m
    }

    /// The same for holding still (m): negative where something approaches within `Th`.
    #[getter]
    fn hold_slack_m(&self) -> f64 {
        self.inner.hold_slack_m
    }

    /// The largest slack beyond `d_safe,dyn` for ever of any escape, holding still
    /// included (m): non-negative where a way out exists, some translation within the
    /// limits and the static clearances (moving on for up to three `Te`, or until the
    /// static world stops it, then holding) that keeps `d_safe,dyn` from every obstacle
    /// predicted at constant velocity for all time.
    #[getter]
    fn way_out_slack_m(&self) -> f64 {
        self.inner.way_out_slack_m
    }

    /// The same for the chosen motion (m): non-negative where it is a way out.
    #[getter]
    fn ever_slack_m(&self) -> f64 {
        self.inner.ever_slack_m
    }

    /// How long the chosen motion moves before it holds in the continuation that gives
    /// `ever_slack_m` (s; 0 for holding still): after executing part of it, pass the
    /// rest as the next `Nmpc.evade`'s `previous_move_s`.
    #[getter]
    fn move_s(&self) -> f64 {
        self.inner.move_s
    }

    fn __len__(&self) -> usize {
        self.inner.states.len().saturating_sub(1)
    }

    fn __repr__(&self) -> String {
        let (v, e) = (self.inner.velocity, &self.inner);
        format!(
            "Evasion(t0={}, velocity=[{:.3}, {:.3}], {} steps, dynamic_slack_m={:.3}, hold_slack_m={:.3})",
            self.t,
            v[0],
            v[1],
            self.__len__(),
            e.dynamic_slack_m,
            e.hold_slack_m
        )
    }
}
