//! Receding-horizon simulation (sections "Online Motion Planning" and "Results"): plan
//! `Th`, execute `Te`, replan, until the object centre is within the goal tolerance, a
//! collision, a stop, or the time limit.
//!
//! * **Plant**: the robots integrate `q_dot = u` (Eqn. stf) under the planned, piecewise
//!   constant inputs with [`NmpcSettings::collision_substeps`] explicit sub-steps per `Tc`
//!   (exact for this model); the carried object follows its planned pose. The grasp
//!   residual (Eqn. gpco) of the integrated state is recorded every `Tc`.
//! * **Dynamic obstacles** move by their true motion
//!   ([`DynamicObstacle::position_at`](crate::scenario::DynamicObstacle::position_at));
//!   the planner receives their exact position and velocity at the start of each horizon
//!   and predicts them at constant velocity.
//! * **Collision checks** use the real shapes (base polygons, object polygon, arm
//!   segments; parry distance queries) against the static obstacles, the world bounds and
//!   the true dynamic obstacle circles at every sub-step. The minimum static and dynamic
//!   distances are the margins; a distance `<= 0` is a collision and ends the run.
//! * **Fallback**: on a horizon without a usable plan the still-valid tail of the previous
//!   plan is executed, or the stop that still avoids: hold still where nothing approaches,
//!   else translate away from the moving obstacles ([`nmpc::fallback`](crate::nmpc::fallback));
//!   after [`NmpcSettings::max_failed_horizons`] replanning periods `Te` of consecutive
//!   failures ([`NmpcSettings::failed_horizons_limit`] horizons) the run ends as `stopped`.
//!
//! [`NmpcSettings::collision_substeps`]: crate::nmpc::NmpcSettings::collision_substeps
//! [`NmpcSettings::max_failed_horizons`]: crate::nmpc::NmpcSettings::max_failed_horizons
//! [`NmpcSettings::failed_horizons_limit`]: crate::nmpc::NmpcSettings::failed_horizons_limit

mod collision;
mod sensed;

pub use collision::{CollisionChecker, Margins};
pub use sensed::{FEEDBACK_DEADBAND, FEEDBACK_TAU_S, MIN_MEASUREMENT_STD, PROCESS_STD, SETTLE_S};

use crate::baselines::{
    AlonsoMoraError, AlonsoMoraStatus, Baseline, BaselineError, BaselineStatus, ZhangError,
    ZhangStatus,
};
use crate::formation::{FormationError, FormationModel};
use crate::global_plan::{self, GlobalPlan};
use crate::nmpc::{
    fallback, HorizonSolution, HorizonStatus, NmpcError, NmpcPlanner, ObstacleEstimate,
};
use crate::reference::ReferenceTrajectory;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use serde::Serialize;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The object centre came within `task.goal_tolerance_m` of the goal.
    ReachedGoal,
    /// A real shape touched a static obstacle, the bounds or a dynamic obstacle.
    Collision,
    /// Too many consecutive horizons without a usable plan.
    Stopped,
    /// The time limit passed.
    Timeout,
}

/// Errors of a simulation (never a planning failure, which is an [`Outcome`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimulationError {
    /// The planner rejected its input.
    #[error(transparent)]
    Nmpc(#[from] NmpcError),
    /// The formation model rejected a vector.
    #[error("formation model: {0}")]
    Formation(#[from] FormationError),
    /// A collision query failed.
    #[error("collision check: {0}")]
    Geometry(String),
    /// The input is bad: regions or a plan of another scenario, or a dynamic obstacle
    /// that overlaps the start formation at `t = 0` (a run that would start in a
    /// collision), naming the obstacle's field.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The state estimator of a `sensing` model rejected its input.
    #[error("state estimation: {0}")]
    Estimation(#[from] crate::estimation::EstimationError),
    /// The Alonso-Mora baseline rejected its input or a subproblem failed.
    #[error("alonso_mora: {0}")]
    AlonsoMora(#[from] AlonsoMoraError),
}

impl From<BaselineError> for SimulationError {
    fn from(e: BaselineError) -> Self {
        match e {
            BaselineError::AlonsoMora(a) => SimulationError::AlonsoMora(a),
            BaselineError::Zhang(ZhangError::Formation(f)) => SimulationError::Formation(f),
            BaselineError::Zhang(ZhangError::Scenario(s)) => SimulationError::Scenario(s),
            BaselineError::Zhang(ZhangError::Plan(p)) => {
                SimulationError::Nmpc(NmpcError::Plan(format!("zhang: {p}")))
            }
        }
    }
}

/// The state at one `Tc` instant and the input applied until the next one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// Time (s).
    pub t: f64,
    /// Object pose `[x, y, psi]`.
    pub object: [f64; 3],
    /// Per robot `[x, y, phi, q1, q2, q3]`.
    pub robots: Vec<[f64; 6]>,
    /// Per robot `[vx, vy, omega, q1dot, q2dot, q3dot]` applied on `[t, t + Tc)` (zero at the last step).
    pub controls: Vec<[f64; 6]>,
    /// True dynamic obstacles `[x, y, r]`.
    pub dynamic_obstacles: Vec<[f64; 3]>,
    /// Smallest real-shape distance to static obstacles and bounds over `[t, t + Tc]` (m).
    pub static_margin_m: f64,
    /// Smallest real-shape distance to dynamic obstacles over `[t, t + Tc]` (m; infinite without obstacles).
    pub dynamic_margin_m: f64,
    /// Max-norm grasp residual at `t` (Eqn. gpco).
    pub grasp_residual: f64,
}

/// What happened in one horizon.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HorizonRecord {
    /// Start time (s).
    pub t: f64,
    /// Wall time of the horizon's solves (s).
    pub solve_s: f64,
    /// The method whose solve gave the plan, `interior_point` or `sqp`
    /// ([`HorizonSolution::method`](crate::nmpc::HorizonSolution::method)).
    pub method: &'static str,
    /// Newton iterations of the interior-point method over the horizon's solves (of all
    /// of them when `switches_held`, as for the counters below).
    pub newton_iterations: usize,
    /// SQP iterations over the horizon's solves.
    pub sqp_iterations: usize,
    /// QP subproblems the SQP solved.
    pub qp_solves: usize,
    /// Interior-point iterations of the QP solver over the SQP's QPs.
    pub qp_iterations: usize,
    /// Factorisations, `newton_iterations + qp_iterations`: what the solve time is made of.
    pub factorisations: usize,
    /// With `nmpc.nlp_solver: interior_point`, the SQP solved the horizon: the
    /// interior-point method did not converge
    /// ([`HorizonSolution::sqp_fallback`](crate::nmpc::HorizonSolution::sqp_fallback)).
    pub sqp_fallback: bool,
    /// With `sqp_fallback`: the SQP started from the interior point's feasible iterate
    /// ([`HorizonSolution::sqp_from_interior_point`](crate::nmpc::HorizonSolution::sqp_from_interior_point)).
    pub sqp_from_interior_point: bool,
    /// Constraints of the horizon's plan at their bound
    /// ([`HorizonSolution::active_constraints`](crate::nmpc::HorizonSolution::active_constraints)).
    pub active_constraints: usize,
    /// Constraints whose activity differs between the warm start and the plan
    /// ([`HorizonSolution::active_set_changes`](crate::nmpc::HorizonSolution::active_set_changes)).
    pub active_set_changes: usize,
    /// The horizon failed where it asked for a new polygon and was solved again with the
    /// previous plan's polygons ([`HorizonSolution::switches_held`](crate::nmpc::HorizonSolution::switches_held)).
    pub switches_held: bool,
    /// A switching step could not hold the formation in the intersection of both
    /// polygons, and the plan solved with every step in its own polygon was kept, its
    /// motion across each switch checked clear
    /// ([`HorizonSolution::switches_straddled`](crate::nmpc::HorizonSolution::switches_straddled)).
    pub switches_straddled: bool,
    /// A switch was kept with `d_safe` at the steps only, no hold-back being possible
    /// ([`HorizonSolution::switches_at_steps_only`](crate::nmpc::HorizonSolution::switches_at_steps_only)).
    pub switches_at_steps_only: bool,
    /// `rti` mode: the single iteration was not executable and the horizon was solved in
    /// full instead ([`HorizonSolution::rti_converged`](crate::nmpc::HorizonSolution::rti_converged)).
    pub rti_converged: bool,
    /// The plan kept clear of the moving obstacles over its first this many steps only
    /// ([`HorizonSolution::dynamic_foresight_steps`](crate::nmpc::HorizonSolution::dynamic_foresight_steps)).
    pub dynamic_foresight_steps: Option<usize>,
    /// The smallest fraction to which an executed step was shortened to keep its inputs
    /// within the limits (of the plan: [`HorizonSolution::executed_fraction`](crate::nmpc::HorizonSolution::executed_fraction);
    /// of a fallback tail likewise); 1 where none was.
    pub executed_fraction: f64,
    /// `converged`, `feasible` or `failed`.
    pub status: HorizonStatus,
    /// The status of the solve whose plan this is, in snake case (`converged`,
    /// `max_iterations`, `locally_infeasible`, ..., [`SqpStatus::as_str`](crate::optim::SqpStatus::as_str)).
    pub solver_status: &'static str,
    /// What was executed: `plan`, `tail`, `evade` (the formation translated away from a
    /// moving obstacle, [`fallback::evade`]) or `stop` (held still: nothing approached).
    pub executed: &'static str,
    /// Path-region index constraining the first and the last step.
    pub regions: [usize; 2],
    /// With `planner.algorithm: alonso_mora`: how the baseline's horizon ended
    /// (`solved`, `no_region`, `no_formation`; [`AlonsoMoraStatus`]); absent for mmr.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alonso_mora: Option<AlonsoMoraStatus>,
    /// With `planner.algorithm: zhang`: how its decentralized layer's horizon ended
    /// (`tracking`, `holding`, `blocked`; [`ZhangStatus`]); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zhang: Option<ZhangStatus>,
    /// With `planner.algorithm: alonso_mora`: the section of its position-time region at
    /// the horizon's start, counter-clockwise vertices (m), the free area it found around
    /// the formation (the paper's Fig. 9, light green); empty where the region is empty.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alonso_mora_region: Option<Vec<crate::geometry::Point2>>,
}

/// Table-3-like figures of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Outcome.
    pub outcome: Outcome,
    /// Simulated time at the end (s).
    pub final_time_s: f64,
    /// Time at which the goal was reached (s).
    pub time_to_goal_s: Option<f64>,
    /// Number of horizons.
    pub horizons: usize,
    /// Horizons per status `[converged, feasible, failed]`.
    pub status_counts: [usize; 3],
    /// Horizons solved again with their new polygon switches held back
    /// ([`HorizonRecord::switches_held`]).
    pub switches_held: usize,
    /// Horizons whose switches were made with the formation straddling both polygons
    /// ([`HorizonRecord::switches_straddled`]).
    pub switches_straddled: usize,
    /// Horizons whose switches kept `d_safe` at the steps only
    /// ([`HorizonRecord::switches_at_steps_only`]).
    pub switches_at_steps_only: usize,
    /// `rti` horizons whose single iteration was replaced by a full solve
    /// ([`HorizonRecord::rti_converged`]).
    pub rti_converged: usize,
    /// The largest solve time of those horizons (s; 0 when there were none): what the
    /// full solve costs against the real-time budget `Tc`.
    pub rti_converged_max_s: f64,
    /// Solve time per horizon: minimum (s).
    pub solve_min_s: f64,
    /// Mean (s).
    pub solve_mean_s: f64,
    /// Median (s).
    pub solve_median_s: f64,
    /// Maximum (s).
    pub solve_max_s: f64,
    /// Standard deviation (s).
    pub solve_sd_s: f64,
    /// Mean interior-point Newton iterations per horizon ([`HorizonRecord::newton_iterations`]).
    pub newton_iterations_mean: f64,
    /// Maximum Newton iterations of a horizon.
    pub newton_iterations_max: usize,
    /// Mean SQP iterations per horizon ([`HorizonRecord::sqp_iterations`]).
    pub sqp_iterations_mean: f64,
    /// Maximum SQP iterations of a horizon.
    pub sqp_iterations_max: usize,
    /// Median factorisations per horizon ([`HorizonRecord::factorisations`]).
    pub factorisations_median: f64,
    /// Median over the horizons of the solve time per factorisation,
    /// `solve_s / factorisations` (s): the cost of one iteration, separated from the
    /// iteration count.
    pub solve_per_factorisation_median_s: f64,
    /// Smallest static margin (m).
    pub min_static_margin_m: f64,
    /// Smallest dynamic margin (m).
    pub min_dynamic_margin_m: f64,
    /// Largest grasp residual (m / rad).
    pub max_grasp_residual: f64,
    /// Distance of the object centre to the goal at the end (m).
    pub final_goal_distance_m: f64,
    /// Replannings from where the team was ([`SimulationResult::replans`]).
    pub replans: usize,
}

/// Why the simulation asked for a new global plan from where the team was.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReplanReason {
    /// The formation lies wholly in none of the online planner's polygons from its
    /// progress on (it left them evading a moving obstacle): the planner cannot go on.
    LeftPolygons,
    /// One more replanning period `Te` of failed horizons would end the run as
    /// `stopped` ([`NmpcSettings::failed_horizons_limit`](crate::nmpc::NmpcSettings::failed_horizons_limit)).
    FailedHorizons,
    /// Every horizon for two horizon lengths has found the team stalled behind its
    /// reference ([`NmpcPlanner::stalled_since`]): the re-timing has not brought it on.
    Stalled,
    /// A static obstacle appeared ([`World::appearing_obstacles`](crate::scenario::World::appearing_obstacles)):
    /// the free regions were decomposed anew in the world that holds it.
    ObstacleAppeared,
}

/// A replanning: at the start of a horizon the global plan is computed anew from the
/// measured formation ([`global_plan::plan_from`]) and the online planner restarts on it,
/// its reference starting then. At most one per horizon length `Th`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Replan {
    /// Time (s).
    pub t: f64,
    /// Why.
    pub reason: ReplanReason,
    /// Length of the new path (m); `None` where planning failed.
    pub path_length_m: Option<f64>,
    /// Why planning failed (the run goes on with the previous plan).
    pub error: Option<String>,
}

/// A whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationResult {
    /// Why it ended.
    pub outcome: Outcome,
    /// States every `Tc`.
    pub steps: Vec<Step>,
    /// One record per horizon.
    pub horizons: Vec<HorizonRecord>,
    /// Every replanning from where the team was, in time order.
    pub replans: Vec<Replan>,
    /// Figures.
    pub summary: Summary,
}

fn to6(v: &[f64]) -> [f64; 6] {
    let mut a = [0.0; 6];
    for (d, s) in a.iter_mut().zip(v) {
        *d = *s;
    }
    a
}

/// Runs the receding-horizon loop of `scenario` from the plan's start formation.
pub fn simulate(
    scenario: &Scenario,
    free: &FreeRegions,
    plan: &GlobalPlan,
    reference: &ReferenceTrajectory,
) -> Result<SimulationResult, SimulationError> {
    simulate_observed(scenario, free, plan, reference, &mut |_, _| {})
}

/// [`simulate`], calling `observer` after every horizon solve with the planner (holding
/// that horizon's data) and the solution, e.g. to [export](NmpcPlanner::export) it.
pub fn simulate_observed(
    scenario: &Scenario,
    free: &FreeRegions,
    plan: &GlobalPlan,
    reference: &ReferenceTrajectory,
    observer: &mut dyn FnMut(&NmpcPlanner, &HorizonSolution),
) -> Result<SimulationResult, SimulationError> {
    let model = FormationModel::new(&scenario.team)?;
    let start = plan
        .nodes
        .first()
        .ok_or_else(|| NmpcError::Plan("the plan has no start node".into()))?
        .configuration();
    let mut planner = NmpcPlanner::new(scenario, free, plan, reference.clone(), &start)?;
    // the static world after each appearing obstacle, in time order (`worlds[k]` holds the
    // first k), each with its collision checker
    let mut appearing: Vec<&crate::scenario::AppearingObstacle> =
        scenario.world.appearing_obstacles.iter().collect();
    appearing.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut worlds = vec![scenario.clone()];
    for a in &appearing {
        let next = worlds[worlds.len() - 1].with_obstacle(&a.vertices)?;
        worlds.push(next);
    }
    let checkers = worlds
        .iter()
        .map(|w| CollisionChecker::new(w, &model))
        .collect::<Result<Vec<_>, _>>()?;
    let mut appeared = 0usize;
    let mut checker = &checkers[0];
    // the regions planned in since the last obstacle appeared (`None`: `free`)
    let mut regions_now: Option<FreeRegions> = None;
    for (d, distance) in checker
        .dynamic_distances(&model, &start, 0.0)?
        .into_iter()
        .enumerate()
    {
        if distance <= 0.0 {
            let o = &scenario.dynamic_obstacles[d];
            return Err(crate::scenario::ScenarioError::InvalidValue {
                field: format!("dynamic_obstacles[{d}]"),
                message: format!(
                    "the circle at [{}, {}] of radius {} m overlaps the start formation at t = 0 (its real shapes, by {:.3} m): the run would start in a collision; move the obstacle or the start",
                    o.position[0], o.position[1], o.radius, -distance
                ),
            }
            .into());
        }
    }
    let mut world = fallback::StaticWorld::of(scenario, free);
    // the baseline of `planner.algorithm`, planning in place of the NMPC
    let mut baseline = Baseline::of(scenario, plan)?;
    // the sensing model (noise, delay): plan from the estimate, move the true team
    let mut sensed = sensed::SensedPlant::new(scenario, &model, &start)?;
    let tc = scenario.planner.step_s;
    let s = &scenario.nmpc;
    let ne = planner.execution_steps();
    // the failure budget in horizons, and the horizons per replanning period `Te`: a
    // new global plan is sought one period before the budget runs out
    let failed_limit = s.failed_horizons_limit(tc);
    // the escape executed last, with the rest of its motion, until a plan is executed
    let mut escape: Option<fallback::Escape> = None;
    let per_period = (s.lookahead_steps(tc) / ne.max(1)).max(1);
    let limit = s.time_limit_s.unwrap_or(2.0 * reference.duration_s + 60.0);
    let goal = scenario.task.goal;
    let n = model.n_robots();
    let l = model.layout();
    let sub = s.collision_substeps;

    let mut x = start;
    let mut t = 0.0;
    let mut k_global = 0usize;
    let mut steps: Vec<Step> = Vec::new();
    let mut horizons = Vec::new();
    let mut failed = 0usize;
    let mut replans: Vec<Replan> = Vec::new();
    let mut last_replan: Option<f64> = None;
    let goal_dist = |x: &[f64]| (x[0] - goal[0]).hypot(x[1] - goal[1]);
    let obstacles_at = |t: f64| -> Vec<[f64; 3]> {
        scenario
            .dynamic_obstacles
            .iter()
            .map(|o| {
                let p = o.position_at(t);
                [p[0], p[1], o.radius]
            })
            .collect()
    };
    let record =
        |t: f64, x: &[f64], u: Vec<[f64; 6]>, m: Margins| -> Result<Step, SimulationError> {
            Ok(Step {
                t,
                object: [x[l.px()], x[l.py()], x[l.psi()]],
                robots: (0..n).filter_map(|i| l.robot_states(x, i)).collect(),
                controls: u,
                dynamic_obstacles: obstacles_at(t),
                static_margin_m: m.static_m,
                dynamic_margin_m: m.dynamic_m,
                grasp_residual: model.grasp_residual(x)?,
            })
        };
    let outcome = 'run: loop {
        if goal_dist(&x) <= scenario.task.goal_tolerance_m {
            break 'run Outcome::ReachedGoal;
        }
        if t >= limit - 1e-9 {
            break 'run Outcome::Timeout;
        }
        let mut estimates: Vec<ObstacleEstimate> = scenario
            .dynamic_obstacles
            .iter()
            .map(|o| ObstacleEstimate {
                position: o.position_at(t),
                velocity: o.velocity_at(t),
                radius: o.radius,
            })
            .collect();
        // the configuration the horizon is planned from: the true one, or with a sensing
        // model the estimate at the time the first command takes effect
        let xp = match sensed.as_mut() {
            Some(p) => {
                p.advance(&mut estimates)?;
                p.observe(&model, t)?
            }
            None => x.clone(),
        };
        // a static obstacle appeared: the world holds it from now on, the regions are
        // decomposed anew from where the team is and the team plans anew in them
        if appeared < appearing.len() && appearing[appeared].t <= t + 1e-9 {
            while appeared < appearing.len() && appearing[appeared].t <= t + 1e-9 {
                appeared += 1;
            }
            checker = &checkers[appeared];
            let changed = &worlds[appeared];
            let mut from = changed.clone();
            from.task.start = [xp[0], xp[1], xp[2]];
            let replanned = crate::regions::decompose(&from)
                .map_err(|e| e.to_string())
                .and_then(|regions| {
                    global_plan::plan_from(&from, &regions, &xp)
                        .map(|plan| (regions, plan))
                        .map_err(|e| e.to_string())
                });
            last_replan = Some(t);
            match replanned {
                Ok((regions, new_plan)) => {
                    let (next, _) = NmpcPlanner::replanned(&from, &regions, &new_plan, &xp, t)?;
                    replans.push(Replan {
                        t,
                        reason: ReplanReason::ObstacleAppeared,
                        path_length_m: Some(new_plan.path_length_m),
                        error: None,
                    });
                    planner = next;
                    if let Some(b) = baseline.as_mut() {
                        b.follow(&new_plan)?;
                    }
                    failed = 0;
                    escape = None;
                    world = fallback::StaticWorld::of(changed, &regions);
                    regions_now = Some(regions);
                }
                Err(error) => {
                    // the previous plan goes on where it can (its regions may overlap the
                    // obstacle: the stop and the replanning triggers take over)
                    world =
                        fallback::StaticWorld::of(changed, regions_now.as_ref().unwrap_or(free));
                    replans.push(Replan {
                        t,
                        reason: ReplanReason::ObstacleAppeared,
                        path_length_m: None,
                        error: Some(error),
                    });
                }
            }
        }
        // the world and regions a replanning plans in
        let (scenario_now, free_now) = (&worlds[appeared], regions_now.as_ref().unwrap_or(free));
        // replanning from where the team is (see `Replan`), at most once per horizon length
        let reason = if !planner.holds(&xp) {
            Some(ReplanReason::LeftPolygons)
        } else if failed + per_period >= failed_limit {
            Some(ReplanReason::FailedHorizons)
        } else if planner
            .stalled_since()
            .is_some_and(|since| t - since >= 2.0 * s.horizon_s)
        {
            Some(ReplanReason::Stalled)
        } else {
            None
        };
        // (a baseline that plans its path once is never given another)
        let reason = reason.filter(|_| baseline.as_ref().is_none_or(Baseline::replans));
        if let Some(reason) =
            reason.filter(|_| last_replan.is_none_or(|t0| t - t0 >= s.horizon_s - 1e-9))
        {
            last_replan = Some(t);
            match global_plan::plan_from(scenario_now, free_now, &xp) {
                Ok(new_plan) => {
                    let (next, _) =
                        NmpcPlanner::replanned(scenario_now, free_now, &new_plan, &xp, t)?;
                    replans.push(Replan {
                        t,
                        reason,
                        path_length_m: Some(new_plan.path_length_m),
                        error: None,
                    });
                    planner = next;
                    if let Some(b) = baseline.as_mut() {
                        b.follow(&new_plan)?;
                    }
                    failed = 0;
                }
                Err(e) => replans.push(Replan {
                    t,
                    reason,
                    path_length_m: None,
                    error: Some(e.to_string()),
                }),
            }
        }
        let (previous, sol, baseline_status, baseline_region) = match baseline.as_mut() {
            Some(b) => {
                let previous = b.previous().cloned();
                let (solution, status, region) = b.plan(t, &xp, &estimates)?;
                (previous, solution, Some(status), region)
            }
            None => {
                let previous = planner.previous().cloned();
                let sol = planner.plan(t, &xp, &estimates)?;
                observer(&planner, &sol);
                (previous, sol, None, None)
            }
        };
        // the polygon the fallback's escapes prefer: the NMPC's current one (none for a
        // baseline, which does not follow the polygons)
        let polygon: Vec<crate::nmpc::Face> = match baseline {
            Some(_) => Vec::new(),
            None => planner.current_polygon().to_vec(),
        };
        let (seq, executed) = if sol.status.usable() {
            failed = 0;
            // a plan kept clear of the moving obstacles over part of the horizon only (no
            // plan in the polygons keeps clear of their prediction over all of it) heads
            // where they will be, and nothing is known of it beyond its foresight; an
            // escape that keeps `d_safe,dyn` until the next replanning and never touches
            // them over the whole look-ahead (its circles, which contain the real shapes,
            // stay apart) is the safer of the two (teams squeezed by two obstacles were
            // driven between them by such plans)
            let d_dyn = scenario.planner.d_safe_dyn_m;
            // a way out after the plan: from the state the plan reaches at the next
            // decision, some escape must keep `d_safe,dyn` from the obstacles predicted at
            // constant velocity for all time (the backup should the next horizons fail;
            // `fallback::Evasion::way_out_slack_m`); where none does but one exists now,
            // it is taken now, while it still exists (recursively, a team that always
            // keeps a way out is never cornered by obstacles moving as predicted)
            let k1 = ne.min(sol.states.len() - 1);
            let cornered = s.dynamic_avoidance
                && way_out_after(
                    &model,
                    &sol.states[k1],
                    k1 as f64 * tc,
                    &estimates,
                    &world,
                    &polygon,
                    d_dyn,
                    s,
                    tc,
                    ne,
                ) < 0.0;
            let shortened = sol.dynamic_foresight_steps.is_some();
            let evasion = (shortened || cornered)
                .then(|| {
                    fallback::evade(
                        &model,
                        &xp,
                        ne,
                        tc,
                        &estimates,
                        &world,
                        &polygon,
                        d_dyn,
                        s.execution_s,
                        s.horizon_s,
                        escape,
                    )
                })
                // (where the plan keeps a way out, an escape replaces it only if it is
                // one too)
                .filter(|e| {
                    (cornered && e.ever_slack_m >= 0.0)
                        || (shortened
                            && (cornered || e.ever_slack_m >= 0.0)
                            && (e.dynamic_slack_m >= 0.0
                                || (e.next_replanning_slack_m >= 0.0
                                    && e.dynamic_slack_m > -d_dyn)))
                });
            match evasion {
                Some(e) => execute_evasion(&mut planner, &mut escape, e, ne as f64 * tc),
                None => {
                    escape = None;
                    (sol.states[..=ne.min(sol.states.len() - 1)].to_vec(), "plan")
                }
            }
        } else {
            failed += 1;
            // where something approaches, evade at once (the tail of a plan that cannot be
            // renewed only spends the time an escape needs); else the tail, else hold
            let evasion = fallback::evade(
                &model,
                &xp,
                ne,
                tc,
                &estimates,
                &world,
                &polygon,
                scenario.planner.d_safe_dyn_m,
                s.execution_s,
                s.horizon_s,
                escape,
            );
            let tail = if evasion.hold_slack_m < 0.0 {
                None
            } else {
                previous.as_ref().and_then(|p| {
                    fallback::tail(
                        &model,
                        p,
                        t,
                        &xp,
                        ne,
                        tc,
                        &estimates,
                        scenario.planner.d_safe_dyn_m,
                    )
                })
            };
            // the tail, as a plan, only where a way out follows it (or none exists now)
            let tail = tail.filter(|tail| {
                !s.dynamic_avoidance
                    || estimates.is_empty()
                    || evasion.ever_slack_m < 0.0
                    || way_out_after(
                        &model,
                        &tail[tail.len() - 1],
                        (tail.len() - 1) as f64 * tc,
                        &estimates,
                        &world,
                        &polygon,
                        scenario.planner.d_safe_dyn_m,
                        s,
                        tc,
                        ne,
                    ) >= 0.0
            });
            match tail {
                Some(tail) => {
                    escape = None;
                    (tail, "tail")
                }
                None => execute_evasion(&mut planner, &mut escape, evasion, ne as f64 * tc),
            }
        };
        if let (Some(b), "evade" | "stop") = (baseline.as_mut(), executed) {
            b.forget_plan();
        }
        // every executed input within its limit (a plan's executed steps already are)
        let (seq, executed_fraction) = planner.limit_inputs(&seq);
        let executed_fraction = if executed == "plan" {
            sol.executed_fraction.min(executed_fraction)
        } else {
            executed_fraction
        };
        horizons.push(HorizonRecord {
            t,
            executed_fraction,
            solve_s: sol.solve_s,
            method: match &baseline {
                Some(b) => b.name(),
                None => sol.method.as_str(),
            },
            newton_iterations: sol.newton_iterations,
            sqp_iterations: sol.sqp_iterations,
            qp_solves: sol.qp_solves,
            qp_iterations: sol.qp_iterations,
            factorisations: sol.factorisations,
            sqp_fallback: sol.sqp_fallback,
            sqp_from_interior_point: sol.sqp_from_interior_point,
            active_constraints: sol.active_constraints,
            active_set_changes: sol.active_set_changes,
            switches_held: sol.switches_held,
            switches_straddled: sol.switches_straddled,
            switches_at_steps_only: sol.switches_at_steps_only,
            rti_converged: sol.rti_converged,
            dynamic_foresight_steps: sol.dynamic_foresight_steps,
            status: sol.status,
            solver_status: match baseline_status {
                Some(status) => status.as_str(),
                None => sol.solver_status.as_str(),
            },
            alonso_mora: match baseline_status {
                Some(BaselineStatus::AlonsoMora(a)) => Some(a),
                _ => None,
            },
            zhang: match baseline_status {
                Some(BaselineStatus::Zhang(z)) => Some(z),
                _ => None,
            },
            alonso_mora_region: baseline_region,
            executed,
            regions: [
                sol.regions.first().copied().unwrap_or(0),
                sol.regions.last().copied().unwrap_or(0),
            ],
        });
        if failed >= failed_limit {
            let m = checker.margins(&model, &x, t)?;
            steps.push(record(t, &x, vec![[0.0; 6]; n], m)?);
            break 'run Outcome::Stopped;
        }
        for w in seq.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if let Some(p) = sensed.as_mut() {
                // the sensing hook: a command with formation feedback, the true team moved
                let (u, xs, m) = p.execute(&model, checker, t, a, b, sub)?;
                steps.push(record(t, &x, u, m)?);
                x = xs;
                k_global += 1;
                t = k_global as f64 * tc;
                if m.collision() {
                    let m2 = checker.margins(&model, &x, t)?;
                    steps.push(record(t, &x, vec![[0.0; 6]; n], m2)?);
                    break 'run Outcome::Collision;
                }
                if goal_dist(&x) <= scenario.task.goal_tolerance_m {
                    break;
                }
                continue;
            }
            let u: Vec<[f64; 6]> = (0..n)
                .map(|i| {
                    to6(&(0..6)
                        .map(|j| (b[l.robot(i) + j] - a[l.robot(i) + j]) / tc)
                        .collect::<Vec<_>>())
                })
                .collect();
            // plant: integrate the robots, check the real shapes at every sub-step
            let mut xs = x.clone();
            let mut m = checker.margins(&model, &xs, t)?;
            let dt = tc / sub as f64;
            for q in 1..=sub {
                for (i, ui) in u.iter().enumerate() {
                    for (j, v) in ui.iter().enumerate() {
                        xs[l.robot(i) + j] += dt * v;
                    }
                }
                let f = q as f64 / sub as f64;
                for c in 0..3 {
                    xs[c] = a[c] + f * (b[c] - a[c]);
                }
                m = m.min(checker.margins(&model, &xs, t + q as f64 * dt)?);
            }
            steps.push(record(t, &x, u, m)?);
            x = xs;
            k_global += 1;
            t = k_global as f64 * tc;
            if m.collision() {
                let m2 = checker.margins(&model, &x, t)?;
                steps.push(record(t, &x, vec![[0.0; 6]; n], m2)?);
                break 'run Outcome::Collision;
            }
            if goal_dist(&x) <= scenario.task.goal_tolerance_m {
                break;
            }
        }
    };
    if !matches!(outcome, Outcome::Collision | Outcome::Stopped) {
        let m = checker.margins(&model, &x, t)?;
        steps.push(record(t, &x, vec![[0.0; 6]; n], m)?);
    }
    let mut summary = summarize(outcome, &steps, &horizons, t, goal_dist(&x));
    summary.replans = replans.len();
    Ok(SimulationResult {
        outcome,
        steps,
        horizons,
        replans,
        summary,
    })
}

/// What executing an evasion for `executed_s` (s) means for the loop: the planner's warm
/// start no longer matches the motion (it is dropped), the escape with the rest of its
/// motion is remembered for the next evasion until a plan is executed, and the states
/// and their `executed` label.
fn execute_evasion(
    planner: &mut NmpcPlanner,
    escape: &mut Option<fallback::Escape>,
    e: fallback::Evasion,
    executed_s: f64,
) -> (Vec<Vec<f64>>, &'static str) {
    planner.forget_plan();
    let moving = e.velocity != [0.0, 0.0];
    *escape = e.continuation(executed_s);
    (e.states, if moving { "evade" } else { "stop" })
}

/// The best slack for ever of any escape from `state`, reached `dt` (s) from now, with
/// the obstacles then where the estimates predict (m; non-negative: a way out exists
/// after the motion that reaches `state`, `fallback::Evasion::way_out_slack_m`).
#[allow(clippy::too_many_arguments)]
fn way_out_after(
    model: &FormationModel,
    state: &[f64],
    dt: f64,
    estimates: &[ObstacleEstimate],
    world: &fallback::StaticWorld,
    polygon: &[crate::nmpc::Face],
    d_safe_dyn: f64,
    s: &crate::nmpc::NmpcSettings,
    tc: f64,
    ne: usize,
) -> f64 {
    if estimates.is_empty() {
        return f64::INFINITY;
    }
    let ahead: Vec<ObstacleEstimate> = estimates.iter().map(|o| o.after(dt)).collect();
    fallback::evade(
        model,
        state,
        ne,
        tc,
        &ahead,
        world,
        polygon,
        d_safe_dyn,
        s.execution_s,
        s.horizon_s,
        None,
    )
    .way_out_slack_m
}

/// Median of `values` (sorted in place; 0 when empty).
fn median_of(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    match values.len() {
        0 => 0.0,
        k if k % 2 == 1 => values[k / 2],
        k => 0.5 * (values[k / 2 - 1] + values[k / 2]),
    }
}

fn summarize(
    outcome: Outcome,
    steps: &[Step],
    horizons: &[HorizonRecord],
    t: f64,
    final_goal_distance_m: f64,
) -> Summary {
    let mut times: Vec<f64> = horizons.iter().map(|h| h.solve_s).collect();
    let count = times.len().max(1) as f64;
    let mean = times.iter().sum::<f64>() / count;
    let sd = (times.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / count).sqrt();
    // sorts `times` too: min and max are its ends
    let median = median_of(&mut times);
    let mut factorisations: Vec<f64> = horizons.iter().map(|h| h.factorisations as f64).collect();
    let mut per_factorisation: Vec<f64> = horizons
        .iter()
        .filter(|h| h.factorisations > 0)
        .map(|h| h.solve_s / h.factorisations as f64)
        .collect();
    let mut counts = [0; 3];
    for h in horizons {
        counts[match h.status {
            HorizonStatus::Converged => 0,
            HorizonStatus::Feasible => 1,
            HorizonStatus::Failed => 2,
        }] += 1;
    }
    Summary {
        outcome,
        final_time_s: t,
        time_to_goal_s: (outcome == Outcome::ReachedGoal).then_some(t),
        horizons: horizons.len(),
        status_counts: counts,
        switches_held: horizons.iter().filter(|h| h.switches_held).count(),
        switches_straddled: horizons.iter().filter(|h| h.switches_straddled).count(),
        switches_at_steps_only: horizons.iter().filter(|h| h.switches_at_steps_only).count(),
        rti_converged: horizons.iter().filter(|h| h.rti_converged).count(),
        rti_converged_max_s: horizons
            .iter()
            .filter(|h| h.rti_converged)
            .map(|h| h.solve_s)
            .fold(0.0, f64::max),
        solve_min_s: times.first().copied().unwrap_or(0.0),
        solve_mean_s: mean,
        solve_median_s: median,
        solve_max_s: times.last().copied().unwrap_or(0.0),
        solve_sd_s: sd,
        newton_iterations_mean: horizons
            .iter()
            .map(|h| h.newton_iterations as f64)
            .sum::<f64>()
            / count,
        newton_iterations_max: horizons
            .iter()
            .map(|h| h.newton_iterations)
            .max()
            .unwrap_or(0),
        sqp_iterations_mean: horizons
            .iter()
            .map(|h| h.sqp_iterations as f64)
            .sum::<f64>()
            / count,
        sqp_iterations_max: horizons.iter().map(|h| h.sqp_iterations).max().unwrap_or(0),
        factorisations_median: median_of(&mut factorisations),
        solve_per_factorisation_median_s: median_of(&mut per_factorisation),
        min_static_margin_m: steps
            .iter()
            .map(|s| s.static_margin_m)
            .fold(f64::INFINITY, f64::min),
        min_dynamic_margin_m: steps
            .iter()
            .map(|s| s.dynamic_margin_m)
            .fold(f64::INFINITY, f64::min),
        max_grasp_residual: steps.iter().map(|s| s.grasp_residual).fold(0.0, f64::max),
        final_goal_distance_m,
        replans: 0,
    }
}
