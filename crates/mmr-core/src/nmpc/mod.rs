//! Online motion planning (section "Online Motion Planning", Eqn. lo): a nonlinear MPC
//! over `N_h = Th / Tc` steps that plans the bases and the arms of all robots jointly,
//! solved by the crate's [`sqp`](crate::optim) solvers with the Gauss-Newton Hessian: the
//! interior-point method on the horizon NLP (default, `nmpc.nlp_solver`), with the SQP
//! taking over a horizon it does not solve, and the SQP's single iterations in `rti` mode.
//!
//! * [`problem`]: the NLP of one horizon (variables, cost Eqns. tcf/tlcf, grasp, joint and
//!   rate limits, static polygons, dynamic obstacles Eqn. doa).
//! * [`polygons`]: which free polygon of the global plan constrains each step.
//! * [`obstacles`]: constant-velocity prediction of the sensed dynamic obstacles.
//! * [`fallback`]: the previous plan's tail or a controlled stop after a failed horizon.
//! * `modes`: how each horizon is solved (one `rti` iteration or to convergence, with the
//!   hold-back retry) and what the planner carries from one horizon to the next.
//! * [`settings`]: the scenario's `nmpc:` section.
//!
//! [`NmpcPlanner`] owns one [`HorizonProblem`] and one [`SqpSolver`] (sparsity patterns and
//! the QP workspace are built once) and warm-starts every horizon from the previous
//! solution shifted by the time elapsed since it was computed, with its multipliers
//! shifted alike. When a horizon solved to convergence (every `converged` horizon, the
//! `rti` horizon where a further polygon first enters) first asks for the next free
//! polygon, a solve that fails there is repeated with the previous plan's polygons
//! ([`polygons`], rule 3); with `nlp_solver: sqp` the warm start's formation shape (object
//! orientation and arm joints) is first blended towards that of the global plan's node
//! between the two polygons (the interior point starts from the plain shifted plan).
//! In `rti` mode the clearances carry the back-off `rti_backoff_m`
//! ([`HorizonProblem::set_backoff`]). Non-convergence is a [`HorizonStatus`], never an
//! error.

pub mod export;
pub mod fallback;
mod modes;
pub mod obstacles;
pub mod polygons;
pub mod problem;
/// The online planner's settings (the scenario's `nmpc:` section). They are defined with
/// the scenario ([`crate::scenario`]), so that reading a scenario needs no planner.
pub mod settings {
    pub use crate::scenario::{NmpcMode, NmpcNlpSolver, NmpcQpSolver, NmpcSettings};
}

pub use obstacles::ObstacleEstimate;
pub use problem::{Face, HorizonProblem, PredictedCircle, Weights};
pub use settings::{NmpcMode, NmpcNlpSolver, NmpcQpSolver, NmpcSettings};

use crate::formation::{FormationError, FormationModel};
use crate::geometry::Point2;
use crate::global_plan::GlobalPlan;
use crate::optim::{
    HessianMode, InteriorPointSolver, Multipliers, NlpMethod, NlpProblem, QpSettings, QpSolver,
    SqpError, SqpResult, SqpSettings, SqpSolver, SqpStatus,
};
use crate::reference::ReferenceTrajectory;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use modes::AfterFailure;
use serde::Serialize;
use std::time::Instant;

/// Constraint violation below which a non-converged SQP iterate still counts as a usable
/// (feasible, suboptimal) plan (m / rad).
pub const FEASIBLE_TOLERANCE: f64 = 1e-6;

/// Errors of the online planner (bad input or model inconsistencies; never
/// non-convergence).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NmpcError {
    /// The formation model rejected the team or a vector.
    #[error("formation model: {0}")]
    Formation(#[from] FormationError),
    /// The SQP solver rejected the problem or the start point.
    #[error("SQP: {0}")]
    Sqp(#[from] SqpError),
    /// The global plan has no path edge, or names a region that does not exist.
    #[error("global plan unusable: {0}")]
    Plan(String),
    /// The regions or the plan belong to another scenario ([`ScenarioError::Mismatch`](crate::scenario::ScenarioError::Mismatch)).
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// An argument of a horizon is out of its range (a NaN or backwards time, more
    /// obstacle estimates than the problem has slots, a negative radius, ...).
    #[error("argument `{argument}`: {message}")]
    Input {
        /// The argument, e.g. `obstacles[4]` or `t`.
        argument: String,
        /// What is wrong, with the value.
        message: String,
    },
}

/// How a horizon ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HorizonStatus {
    /// The solve met every KKT tolerance.
    Converged,
    /// The solve stopped early but the iterate satisfies every constraint within
    /// [`FEASIBLE_TOLERANCE`] (`rti` mode: `nmpc.rti_feasibility_tolerance`): usable,
    /// suboptimal. Every `rti` horizon after the first ends so unless it happens to meet
    /// the KKT tolerance.
    Feasible,
    /// No usable plan (infeasible iterate); the simulation falls back.
    Failed,
}

impl HorizonStatus {
    /// Whether the plan may be executed.
    pub fn usable(&self) -> bool {
        !matches!(self, HorizonStatus::Failed)
    }
}

/// The result of one horizon.
#[derive(Debug, Clone)]
pub struct HorizonSolution {
    /// Start time of the horizon (s).
    pub t: f64,
    /// Outcome class.
    pub status: HorizonStatus,
    /// The method whose solve gave the plan: the interior-point method, or the SQP (the
    /// method of `nmpc.nlp_solver`, every `rti` iteration, and every horizon the SQP took
    /// over, [`Self::sqp_fallback`], with the better plan).
    pub method: NlpMethod,
    /// The status of the solve whose plan this is (of [`Self::method`]).
    pub solver_status: SqpStatus,
    /// Formation states `X^0 .. X^Nh`.
    pub states: Vec<Vec<f64>>,
    /// Inputs `u^0 .. u^{Nh-1}` (`6 n` each, [`FormationLayout::input`](crate::formation::FormationLayout::input) order).
    pub controls: Vec<Vec<f64>>,
    /// Path-region index (into `GlobalPlan::path_regions`) constraining each step `1..=Nh`.
    pub regions: Vec<usize>,
    /// Newton iterations of the interior-point method over the horizon's solves (of all
    /// of them when `switches_held`, `rti_converged` or a foresight retry solved it
    /// again, as for every counter below).
    pub newton_iterations: usize,
    /// SQP iterations over the horizon's solves.
    pub sqp_iterations: usize,
    /// A horizon solved to convergence (every `converged` horizon, an `rti` horizon where
    /// a further polygon first enters) failed where it asked for a new polygon and was
    /// solved again with every step's polygon held at the previous plan's (see
    /// [`polygons`]); `solve_s` and the iteration counts cover both solves.
    pub switches_held: bool,
    /// `converged` mode: a switching step could not hold the whole formation in the
    /// intersection of both polygons, so the horizon was solved again with every step in
    /// its own polygon and kept because every circle's motion across each switch lies in
    /// the two polygons together with `d_safe` ([`polygons::switch_segments_clear`]);
    /// `solve_s` and the counts cover both solves.
    pub switches_straddled: bool,
    /// `converged` mode: as with `switches_straddled` the horizon was solved with every
    /// step in its own polygon, but a circle's motion across a switch leaves the two
    /// polygons (with `d_safe`) and no hold-back was possible (the warm start had already
    /// made the switch): the plan was kept, so the circles keep `d_safe` at the steps and
    /// may come closer between two of them there, instead of the horizon failing. A
    /// measured formation pushed off its plan by noise can leave no plan with the
    /// switching step in the intersection.
    pub switches_at_steps_only: bool,
    /// `rti` mode: the horizon's single iteration was not executable (its first
    /// `max_failed_horizons` steps infeasible after the step shortening, or an executed
    /// input beyond its limit by more than [`RTI_INPUT_TOLERANCE`] of the limit) and the
    /// horizon was solved in full as in `converged` mode instead; `solve_s` and the
    /// counts cover both.
    pub rti_converged: bool,
    /// The horizon kept clear of the moving obstacles over its first this many steps only:
    /// no plan kept clear of their constant-velocity prediction over the whole horizon, and
    /// a shorter foresight (half the horizon, then one step beyond the executed ones) gave
    /// one; `None` where the whole horizon was kept clear (or the retries failed too).
    /// `solve_s` and the counts cover every solve.
    pub dynamic_foresight_steps: Option<usize>,
    /// The smallest fraction to which an executed step of the plan was shortened so that
    /// its inputs lie within the input limits ([`NmpcPlanner::limit_inputs`]); 1 where
    /// every executed input already was within them (a converged plan, to the solver's
    /// tolerance), below 1 where an rti iteration's linearisation left one beyond.
    pub executed_fraction: f64,
    /// With `nlp_solver: interior_point`, the SQP took over this horizon: the
    /// interior-point method did not converge and the SQP solved it again, from the
    /// interior point's iterate where that is feasible, else from the same start (the
    /// counts and `solve_s` then cover both; the plan is the better feasible point of the
    /// two where neither converged). Not set where the interior point ended infeasible
    /// before a first hold-back retry (`switches_held`): that retry follows without the SQP.
    pub sqp_fallback: bool,
    /// With `sqp_fallback`: the SQP started from the interior point's last iterate and
    /// multipliers (that iterate was feasible), not from the warm start.
    pub sqp_from_interior_point: bool,
    /// QP subproblems the SQP solved (main, elastic and second-order-correction QPs).
    pub qp_solves: usize,
    /// Interior-point iterations of the QP solver (banded or Clarabel,
    /// `nmpc.qp_solver`) over every SQP QP.
    pub qp_iterations: usize,
    /// Factorisations, `newton_iterations + qp_iterations`
    /// ([`SqpResult::factorisations`]): what the solve time is made of.
    pub factorisations: usize,
    /// Wall time of the horizon's solves (s).
    pub solve_s: f64,
    /// Final constraint violation (max-norm); in `rti` mode that of the first
    /// `max_failed_horizons` steps (the part a fallback may execute).
    pub infeasibility: f64,
    /// Final objective.
    pub objective: f64,
    /// Constraints of the plan at their bound within [`ACTIVE_TOLERANCE`]
    /// ([`HorizonProblem::active_set`]): the horizon's contacts.
    pub active_constraints: usize,
    /// Constraints at their bound in the plan but not in the warm start, or the other way
    /// round ([`HorizonProblem::active_set`] of both): the change of the active set the
    /// solve had to find. At equal changes the interior-point method's Newton iterations
    /// hardly depend on the team size (`benches/scaling.py`).
    pub active_set_changes: usize,
}

/// Largest excess of an executed input over its limit in `rti` mode, as a fraction of the
/// limit (0.1 %): beyond it the single iteration is not executed
/// ([`HorizonSolution::rti_converged`]).
pub const RTI_INPUT_TOLERANCE: f64 = 1e-3;

/// Distance to its bound within which [`HorizonSolution::active_constraints`] counts a
/// constraint as active (m, rad, m/s or rad/s: the unit of the constraint).
pub const ACTIVE_TOLERANCE: f64 = 1e-4;

/// How much further into the next polygon than ever before (the formation's smallest
/// slack there beyond its largest so far) the team must have got at a horizon to count as
/// progressing (m): a team that lags its reference but moves into the next polygon is
/// left alone ([`NmpcPlanner`]'s re-timing).
pub const STALL_PROGRESS_M: f64 = 1e-3;

/// Elastic steps in a row at the start of a solve after which a horizon that asks for a
/// new polygon gives up and takes the hold-back retry ([`polygons`], rule 3). Such solves
/// that went on mostly ended locally infeasible after several more elastic steps (up to
/// 0.6 s at n = 10), while successful ones rarely start with more than two. Against no
/// budget, `mmr run` on the scaling scenarios gives converged means per horizon a quarter
/// to two fifths lower for n >= 5, every run still reaching the goal.
pub const HOLD_BACK_ELASTIC_BUDGET: usize = 3;

/// Iterations of the solves of one horizon.
#[derive(Default)]
struct SolveCounts {
    sqp_iterations: usize,
    newton_iterations: usize,
    qp_solves: usize,
    qp_iterations: usize,
    sqp_fallback: bool,
    sqp_from_interior_point: bool,
}

impl SolveCounts {
    fn add(&mut self, r: &SqpResult) {
        self.sqp_iterations += r.sqp_iterations;
        self.newton_iterations += r.newton_iterations;
        self.qp_solves += r.qp_solves;
        self.qp_iterations += r.qp_iterations;
    }
}

/// The receding-horizon planner (see the module docs).
pub struct NmpcPlanner {
    problem: HorizonProblem,
    solvers: HorizonSolvers,
    regions: Vec<Vec<Face>>,
    /// Per chain entry `m`, the faces of the intersection of polygons `m` and `m + 1`: the
    /// polygon of a step whose region is `m + 1` while the step before it had `m`
    /// ([`polygons::step_faces`]); empty in `rti` mode.
    joins: Vec<Vec<Face>>,
    progress: usize,
    reference: ReferenceTrajectory,
    settings: NmpcSettings,
    d_safe: f64,
    tc: f64,
    execution_steps: usize,
    switch_step: usize,
    previous: Option<HorizonSolution>,
    previous_multipliers: Option<Multipliers>,
    last_assigned: Vec<usize>,
    last_guess: Vec<Vec<f64>>,
    /// What the polygon switching carries from one horizon to the next (`modes`).
    switching: modes::SwitchMemory,
    /// The polygon chain ([`polygons::chain`]): entry `m` of `regions` is path edge
    /// `chain[m]`. Planner-internal region indices are chain indices; solutions report
    /// path-region indices.
    chain: Vec<usize>,
    /// Chain indices of the previous usable plan's steps (empty before the first).
    previous_regions: Vec<usize>,
    /// Per chain entry `m >= 1`: the object centre of the plan's node between chain
    /// polygons `m - 1` and `m` (it fits both) and the reference time nearest to it (s):
    /// where the team must pass to enter polygon `m`, and when the reference expects it
    /// there.
    transitions: Vec<Option<(Point2, f64)>>,
    /// The reference is read at `t - reference_offset_s` (s): zero until the team falls
    /// behind (see [`Self::prepare`]) or a replanned planner starts later than `t = 0`.
    reference_offset_s: f64,
    /// The largest speed of a base under its velocity box (m/s): what bounds the motion of
    /// the formation's circles between two steps.
    base_speed_max_mps: f64,
    /// The smallest radius among the formation's circles (m).
    smallest_circle_m: f64,
    /// Since the last re-timing the team has not advanced beyond this progress index: the
    /// reference of a step that lies beyond its polygon is the transition node.
    recovering: Option<usize>,
    /// Since when (s) every horizon has found the team stalled behind its reference
    /// ([`Self::retime`]), without a break.
    stalled_since: Option<f64>,
    /// The progress index and the formation's largest slack in the next polygon at that
    /// index so far ([`polygons::slack`], m, negative while it does not fit): whether the
    /// team is getting into it.
    next_slack: Option<(usize, f64)>,
    /// Per chain entry `m >= 1`: `[psi, q_11, ..., q_n3]` of the plan's node between
    /// chain polygons `m - 1` and `m` (a formation that fits both), the shape the warm
    /// start takes on when the horizon first asks for polygon `m`.
    transition_shapes: Vec<Option<Vec<f64>>>,
}

impl NmpcPlanner {
    /// Builds the horizon problem and its solver for `scenario`, the polygons of the
    /// plan's path and the reference. `x0` is the initial formation state.
    pub fn new(
        scenario: &Scenario,
        free: &FreeRegions,
        plan: &GlobalPlan,
        reference: ReferenceTrajectory,
        x0: &[f64],
    ) -> Result<Self, NmpcError> {
        scenario.check_key("regions", free.scenario_key)?;
        scenario.check_key("plan", plan.scenario_key)?;
        let model = FormationModel::new(&scenario.team)?;
        let tc = scenario.planner.step_s;
        let s = scenario.nmpc.clone();
        let nh = s.steps(tc);
        if plan.path_regions.is_empty() {
            return Err(NmpcError::Plan("the path has no edge".into()));
        }
        let chain = polygons::chain(&plan.path_regions);
        let mut regions = Vec::with_capacity(chain.len());
        let mut chain_regions = Vec::with_capacity(chain.len());
        for &j in &chain {
            let r = plan.path_regions[j];
            let region = free
                .regions
                .get(r)
                .ok_or_else(|| NmpcError::Plan(format!("path region {r} does not exist")))?;
            regions.push(
                region
                    .normals
                    .iter()
                    .copied()
                    .zip(region.offsets.iter().copied())
                    .collect::<Vec<Face>>(),
            );
            chain_regions.push(region);
        }
        // converged mode only: rti's single iterations enter a new polygon at the last step
        // and could not bring the formation into the intersection there (see
        // `polygons::step_faces`)
        let joins: Vec<Vec<Face>> = if s.mode == NmpcMode::Converged {
            chain_regions
                .windows(2)
                .map(|w| polygons::join_faces(w[0], w[1]))
                .collect()
        } else {
            Vec::new()
        };
        let fmax = regions
            .iter()
            .chain(&joins)
            .map(Vec::len)
            .max()
            .unwrap_or(0);
        let weights = Weights {
            input: s.weight_input,
            tracking: s.weight_tracking,
            terminal: s.weight_terminal,
        };
        // rti back-off: the static one capped by the goal formation's slack in its polygon
        let goal_slack = match (
            plan.path.last().and_then(|&k| plan.nodes.get(k)),
            regions.last(),
        ) {
            (Some(goal), Some(faces)) => polygons::slack(
                &model,
                &goal.configuration(),
                faces,
                scenario.planner.d_safe_m,
            )
            .max(0.0),
            _ => 0.0,
        };
        let (static_full, dynamic_full) = (s.rti_backoff_m.min(goal_slack), s.rti_backoff_m);
        let mut problem = HorizonProblem::new(
            model,
            nh,
            tc,
            fmax,
            scenario.dynamic_obstacles.len(),
            scenario.planner.d_safe_m,
            scenario.planner.d_safe_dyn_m,
            weights,
            x0,
        )?;
        let ramp = |full: f64| (1..=nh).map(|k| s.backoff_at(k, full)).collect::<Vec<_>>();
        problem.set_backoff(&ramp(static_full), &ramp(dynamic_full))?;
        // the polygon rule tests fits with the full static back-off (the clearance of the
        // steps after the first)
        let d_safe = scenario.planner.d_safe_m + s.backoff_at(nh, static_full);
        // the node between chain entries m - 1 and m ends path edge chain[m - 1]
        let mut transition_shapes = vec![None; regions.len()];
        for (m, shape) in transition_shapes.iter_mut().enumerate().skip(1) {
            if let Some(node) = plan
                .path
                .get(chain[m - 1] + 1)
                .and_then(|&k| plan.nodes.get(k))
            {
                // [psi, q_11, ..., q_n3]: the reduced step without the object position
                *shape = Some(problem.reduce(&node.configuration())?.split_off(2));
            }
        }
        let settings = SqpSettings {
            max_iterations: s.max_sqp_iterations,
            tol_stationarity: s.tol_kkt,
            tol_feasibility: 1e-8,
            tol_complementarity: s.tol_kkt,
            // the interior point's objective as accurate as the SQP's (which solves its QPs
            // to 0.01 x the KKT error): with the per-row test alone case 1's first horizon
            // ends 1.6e-4 above the SQP's cost, with this 7.5e-7, two more iterations
            // (`interior_point_and_sqp_find_the_same_horizon_optimum` fails without it)
            tol_interior_point_gap: 0.01 * s.tol_kkt,
            // the shifted warm start is badly centred (stale multipliers meet large slacks):
            // the interior point centres it (see the setting for the measured effect)
            interior_point_centred_warm_start: true,
            hessian: HessianMode::GaussNewton {
                constraint_curvature: false,
            },
            augmented_convexification: false,
            trust_gauss_newton: true,
            // an infeasible horizon should fail fast (the fallback takes over): fewer
            // elastic QPs per step than the general default of 10x
            elastic_penalty_increase: 100.0,
            penalty_max: 1e6,
            // (Clarabel) iterative refinement costs a third of the QP time and does not
            // change the SQP iterates at the QP tolerances used (measured on case 1)
            qp: QpSettings {
                tol_feas: s.qp_tolerance,
                tol_gap_abs: s.qp_tolerance,
                tol_gap_rel: s.qp_tolerance,
                iterative_refinement_enable: false,
                solver: match s.qp_solver {
                    NmpcQpSolver::Banded => QpSolver::Banded,
                    NmpcQpSolver::Clarabel => QpSolver::Clarabel,
                },
                ..QpSettings::default()
            },
            ..SqpSettings::default()
        };
        let solvers = HorizonSolvers::new(&problem, settings, &s)?;
        let progress = polygons::progress(problem.model(), x0, &regions, 0, d_safe);
        let (lo, hi) = scenario.team.robot.input_bounds();
        let base_speed_max_mps = lo[0]
            .abs()
            .max(hi[0].abs())
            .hypot(lo[1].abs().max(hi[1].abs()));
        let m = problem.model();
        let smallest_circle_m = m.r_base().min(m.r_arm()).min(m.r_obj());
        let mut transitions = vec![None; regions.len()];
        for (m, transition) in transitions.iter_mut().enumerate().skip(1) {
            if let Some(node) = plan
                .path
                .get(chain[m - 1] + 1)
                .and_then(|&k| plan.nodes.get(k))
            {
                let p = [node.object[0], node.object[1]];
                let nearest = reference.samples.iter().min_by(|a, b| {
                    let da = (a.position[0] - p[0]).hypot(a.position[1] - p[1]);
                    let db = (b.position[0] - p[0]).hypot(b.position[1] - p[1]);
                    da.total_cmp(&db)
                });
                *transition = nearest.map(|r| (p, r.t));
            }
        }
        Ok(NmpcPlanner {
            problem,
            solvers,
            regions,
            joins,
            progress,
            reference,
            execution_steps: s.execution_steps(tc),
            switch_step: s.switch_step(tc),
            settings: s,
            d_safe,
            tc,
            previous: None,
            previous_multipliers: None,
            last_assigned: Vec::new(),
            last_guess: Vec::new(),
            switching: modes::SwitchMemory::default(),
            chain,
            previous_regions: Vec::new(),
            transitions,
            reference_offset_s: 0.0,
            base_speed_max_mps,
            smallest_circle_m,
            recovering: None,
            stalled_since: None,
            next_slack: None,
            transition_shapes,
        })
    }

    /// The horizon problem (with the data of the last horizon).
    pub fn problem(&self) -> &HorizonProblem {
        &self.problem
    }
    /// The formation model.
    pub fn model(&self) -> &FormationModel {
        self.problem.model()
    }
    /// The last usable solution.
    pub fn previous(&self) -> Option<&HorizonSolution> {
        self.previous.as_ref()
    }
    /// Steps executed per horizon (`Te / Tc`; `1` in `rti` mode).
    pub fn execution_steps(&self) -> usize {
        self.execution_steps
    }
    /// The last horizon's data and `solution` as an [`export::HorizonExport`].
    pub fn export(&self, solution: &HorizonSolution) -> export::HorizonExport {
        export::HorizonExport::of(&self.problem, &self.last_guess, solution)
    }
    /// Current progress index along the plan's path regions.
    pub fn progress(&self) -> usize {
        self.progress
    }

    /// The faces of the polygon at the current progress index (the one the measured
    /// formation was last wholly inside), as `(unit normal, offset)`.
    pub fn current_polygon(&self) -> &[Face] {
        self.regions
            .get(self.progress)
            .map(Vec::as_slice)
            .unwrap_or(&[])
    }

    /// The planner of a replanning: the reference of the new global `plan` made at time
    /// `t` (s) from the formation `x` in `world`, and the planner built from `x` with that
    /// reference starting at `t` ([`Self::set_reference_offset`]). What the simulation's
    /// replannings and Python's `Nmpc.replan` / `add_static_obstacle` build.
    pub fn replanned(
        world: &Scenario,
        free: &FreeRegions,
        plan: &GlobalPlan,
        x: &[f64],
        t: f64,
    ) -> Result<(Self, ReferenceTrajectory), NmpcError> {
        let reference = crate::reference::for_plan(world, free, plan);
        // the planner starts where the team is
        let mut from = world.clone();
        if let [px, py, psi, ..] = *x {
            from.task.start = [px, py, psi];
        }
        let mut planner = Self::new(&from, free, plan, reference.clone(), x)?;
        planner.set_reference_offset(t);
        Ok((planner, reference))
    }

    /// The reference is read at `t - offset` from now on (s): a planner built for a new
    /// global plan at time `t0` (a replan, [`crate::simulation`]) starts its reference at
    /// `t0`. Also moved forward by the re-timing of a team that fell behind (below).
    pub fn set_reference_offset(&mut self, offset_s: f64) {
        self.reference_offset_s = offset_s;
    }

    /// The current reference offset (s), see [`Self::set_reference_offset`].
    pub fn reference_offset(&self) -> f64 {
        self.reference_offset_s
    }

    /// Whether the planner is recovering from falling behind its reference (see
    /// [`Self::prepare`]): since the last re-timing the team has not yet entered the
    /// polygon after the one it was in.
    pub fn recovering(&self) -> bool {
        self.recovering.is_some()
    }

    /// Since when (s) every horizon has found the team stalled behind its reference: the
    /// reference one horizon past the node into the next polygon, and the formation no
    /// further into that polygon than at the horizon before ([`Self::prepare`]'s
    /// re-timing). `None` while the team progresses.
    pub fn stalled_since(&self) -> Option<f64> {
        self.stalled_since
    }

    /// Whether some polygon of the chain, from the current progress index on, holds the
    /// whole formation `x` (every base circle and the object circle with `d_safe`): false
    /// after the formation has left its polygons (an evasion), when the planner cannot go
    /// on from `x` and a new global plan is due.
    ///
    /// The test is against `d_safe` itself (not the `rti` back-off) within the tolerance
    /// an executed plan may violate its constraints by ([`FEASIBLE_TOLERANCE`], in `rti`
    /// mode `nmpc.rti_feasibility_tolerance`).
    pub fn holds(&self, x: &[f64]) -> bool {
        let tolerance = match self.settings.mode {
            NmpcMode::Rti => self
                .settings
                .rti_feasibility_tolerance
                .max(FEASIBLE_TOLERANCE),
            NmpcMode::Converged => FEASIBLE_TOLERANCE,
        };
        let d_safe = self.problem.d_safe() - tolerance;
        self.regions
            .iter()
            .skip(self.progress)
            .any(|faces| polygons::fits(self.problem.model(), x, faces, d_safe, false))
    }

    /// Drops the last usable plan as a warm start: the executed motion has left it (an
    /// evasion or a stop after failed horizons, [`fallback`]), so its shifted states and
    /// multipliers describe a motion that did not happen. The next horizon starts from the
    /// measured state held, as the first one does (in `rti` mode: solved to convergence);
    /// the progress along the path is kept.
    pub fn forget_plan(&mut self) {
        self.previous = None;
        self.previous_regions.clear();
        self.previous_multipliers = None;
    }

    /// The warm-start states `X^1..X^Nh` for a horizon at `t`: the previous solution
    /// shifted by `(t - t_prev) / Tc` steps (last state held), or `X^0` held.
    fn guess(&self, t: f64, x0: &[f64]) -> (Vec<Vec<f64>>, usize) {
        let nh = self.problem.steps();
        if let Some(p) = &self.previous {
            let r = ((t - p.t) / self.tc).round();
            if r >= 0.0 && (r as usize) < nh {
                let s = r as usize;
                return (
                    (1..=nh)
                        .map(|k| p.states[(k + s).min(nh)].clone())
                        .collect(),
                    s,
                );
            }
        }
        (vec![x0.to_vec(); nh], 0)
    }

    /// Sets the horizon data for time `t` (s) from the measured state `x0` and the sensed
    /// obstacles (`obstacles[d]` is slot `d`; beyond `sensing_range_m` from the object
    /// centre, or with dynamic avoidance off, a slot is inactive) and returns the
    /// warm-start vector, the shift used and how the horizon is to be solved.
    fn prepare(
        &mut self,
        t: f64,
        x0: &[f64],
        obstacles: &[ObstacleEstimate],
    ) -> Result<(Vec<f64>, usize, modes::Solve), NmpcError> {
        self.check_inputs(t, obstacles)?;
        self.problem.set_initial_state(x0)?;
        if let Some(index) = x0.iter().position(|v| !v.is_finite()) {
            return Err(SqpError::NonFiniteInput {
                what: "measured formation state X^0",
                index,
            }
            .into());
        }
        let nh = self.problem.steps();
        let (guess, shift) = self.guess(t, x0);
        self.progress = polygons::progress(
            self.problem.model(),
            x0,
            &self.regions,
            self.progress,
            self.d_safe,
        );
        self.retime(t, x0);
        let mut assigned = polygons::assign(
            self.problem.model(),
            &guess,
            &self.regions,
            self.progress,
            self.switch_step,
            self.d_safe,
        );
        // never below the previous plan's region for the same instant (rule 2): the warm
        // start is that plan's state there, which met it
        if !self.previous_regions.is_empty() {
            let mut floor = 0;
            for (k, j) in assigned.iter_mut().enumerate() {
                floor = floor.max(self.previous_region(k, shift));
                *j = (*j).max(floor);
            }
        }
        // rule 4 (rti): a last step that has stayed behind the reference for more than Te
        if self.settings.mode == NmpcMode::Rti {
            if let Some(last) = assigned.last_mut() {
                let reference_last = self
                    .reference
                    .at(t - self.reference_offset_s + nh as f64 * self.tc)
                    .position;
                let behind = polygons::behind(
                    self.problem.model(),
                    &self.regions,
                    *last,
                    reference_last,
                    self.d_safe,
                );
                // asked once per Te: a failed attempt is held back (rule 3) and tried
                // again only after another Te
                if self
                    .switching
                    .behind_reference(behind, self.settings.lookahead_steps(self.tc))
                {
                    *last += 1;
                }
            }
        }
        // the hold-back retry of a failed full solve caps every step at the previous plan's
        // region
        let held: Vec<usize> = assigned
            .iter()
            .enumerate()
            .map(|(k, &j)| j.min(self.previous_region(k, shift)))
            .collect();
        // rti: after a held-back full solve the next Te of horizons keep the previous plan's
        // regions (one failing full solve per Te, not one per Tc)
        if self.settings.mode == NmpcMode::Rti && self.switching.cooling_down() {
            assigned = held.clone();
        }
        // rti: the horizon that first reaches a further region is solved to convergence
        // (one iteration cannot reshape the formation for a door)
        let furthest_before = self
            .previous_regions
            .last()
            .copied()
            .unwrap_or(self.progress);
        let further = assigned.last().is_some_and(|&j| j > furthest_before);
        let full = self.settings.mode == NmpcMode::Converged || further;
        let hold_back = (full && held != assigned).then(|| modes::HoldBack {
            regions: held,
            guess: guess.clone(),
        });
        let solve = modes::Solve::decide(
            self.settings.mode,
            self.previous.is_some(),
            further,
            hold_back,
            &self.switching,
        );
        // full SQP solves (`nlp_solver: sqp`): a new region gets the plan's transition shape
        // in the warm start (rti iterations keep iterating on the previous plan, which a
        // reshaped start would break). The interior point starts from the plain shifted
        // plan: from reshaped starts it converged to worse local minima (on
        // case 1 at t = 36 s: cost 10.6 where IPOPT finds 0.98, `mmr run --export-horizons`
        // and `benches/casadi_compare.py`), from plain ones to IPOPT's (below, README).
        // A recovering team ([`Self::retime`]) gets the transition
        // shape with either method: it is stalled before the next polygon because its
        // formation's shape does not fit there, which the plain shifted plan keeps
        let reshape =
            full && (self.settings.nlp_solver == NmpcNlpSolver::Sqp || self.recovering.is_some());
        let guess = if reshape {
            self.shape_guess(guess, &assigned, shift)?
        } else {
            guess
        };
        self.set_step_polygons(&assigned, true)?;
        let reference = self.step_references(t, &assigned);
        self.problem.set_reference(&reference)?;
        let centre = [x0[0], x0[1]];
        for d in 0..self.problem.dynamic_slots() {
            match obstacles.get(d) {
                Some(o)
                    if self.settings.dynamic_avoidance
                        && o.sensed_from(centre, self.settings.sensing_range_m) =>
                {
                    // the rows hold at the steps: the radius grows by what the clearance
                    // may lose between two of them ([`obstacles::substep_margin`])
                    let step_m =
                        (self.base_speed_max_mps + o.velocity[0].hypot(o.velocity[1])) * self.tc;
                    let grow = obstacles::substep_margin(
                        o.radius + self.smallest_circle_m + self.problem.d_safe_dyn(),
                        step_m,
                    );
                    let mut circles = o.predict(nh, self.tc);
                    for c in &mut circles {
                        c.radius += grow;
                    }
                    self.problem.set_dynamic(d, Some(&circles))?
                }
                _ => self.problem.set_dynamic(d, None)?,
            }
        }
        self.last_assigned = assigned;
        let z0 = self.problem.decision_vector(&guess)?;
        self.last_guess = guess;
        Ok((z0, shift, solve))
    }

    /// The time and the obstacle estimates of a horizon, checked before anything uses
    /// them: `t` finite and not before the last usable horizon's start; at most
    /// [`HorizonProblem::dynamic_slots`] estimates (one more would be ignored: on a robot a
    /// safety trap, so it is an error); every estimate finite, its position within the
    /// scenario's coordinate range, its speed and radius within the ranges of
    /// `dynamic_obstacles` (`crate::scenario::validate`).
    fn check_inputs(&self, t: f64, obstacles: &[ObstacleEstimate]) -> Result<(), NmpcError> {
        use crate::scenario::validate as ranges;
        let input = |argument: String, message: String| NmpcError::Input { argument, message };
        if !t.is_finite() {
            return Err(input(
                "t".into(),
                format!("expected a finite time (s), got {t}"),
            ));
        }
        if let Some(previous) = &self.previous {
            if t < previous.t - 1e-9 {
                return Err(input("t".into(), format!("{t} s is before the last horizon's start {} s: time does not run backwards", previous.t)));
            }
        }
        let slots = self.problem.dynamic_slots();
        if obstacles.len() > slots {
            return Err(input(
                "obstacles".into(),
                format!(
                    "{} obstacle estimates for {slots} slots (the scenario's dynamic_obstacles fix them): the extra ones would be ignored; give the scenario at least as many dynamic_obstacles as may be sensed at once",
                    obstacles.len()
                ),
            ));
        }
        let range = |argument: String, r: &ranges::Range, v: f64| {
            r.check(&argument, v).map_err(|e| match e {
                crate::scenario::ScenarioError::InvalidValue { field, message } => {
                    input(field, message)
                }
                other => input(argument.clone(), other.to_string()),
            })
        };
        for (d, o) in obstacles.iter().enumerate() {
            for i in 0..2 {
                range(
                    format!("obstacles[{d}].position[{i}]"),
                    &ranges::ESTIMATE_COORDINATE,
                    o.position[i],
                )?;
                range(
                    format!("obstacles[{d}].velocity[{i}]"),
                    &ranges::DYNAMIC_SPEED,
                    o.velocity[i],
                )?;
            }
            range(
                format!("obstacles[{d}].radius"),
                &ranges::DYNAMIC_RADIUS,
                o.radius,
            )?;
        }
        Ok(())
    }

    /// Re-timing of a team that fell behind (the recovery of [`Self::prepare`]). The
    /// reference expects the team at the node into the next polygon of its chain at that
    /// node's reference time; where the reference has passed it by more than one horizon
    /// `Th` while the team is still in the polygon before and has got no further into the
    /// next one than ever before (its formation's smallest slack there,
    /// [`polygons::slack`], has not passed its largest value so far by
    /// [`STALL_PROGRESS_M`]), the reference has gone where the
    /// current polygon does not reach, and the tracking pulls the formation against the
    /// polygon's side nearest the reference, which need not be the way into the next one
    /// (a team then stands still once the reference ends). The reference is re-timed so
    /// that it is one horizon past that node now (it runs on from there at `v_op`, and is
    /// held back so again while the team stays stalled), and until the team
    /// enters the next polygon the reference of a step whose polygon does not hold the
    /// reference object circle is that polygon's transition node
    /// ([`Self::step_references`]): a formation that fits both polygons, where the next
    /// polygon's rows enter by rule 2 of [`polygons`]. Neither acts on a team that keeps
    /// within one horizon of its reference, or on one that is getting into the next polygon.
    fn retime(&mut self, t: f64, x0: &[f64]) {
        if self.recovering.is_some_and(|j| self.progress > j) {
            self.recovering = None;
        }
        let (Some(&Some((_, node_t))), Some(next)) = (
            self.transitions.get(self.progress + 1),
            self.regions.get(self.progress + 1),
        ) else {
            self.stalled_since = None;
            return;
        };
        // not further into the next polygon (by a millimetre) than ever before at this
        // progress index (a formation that swings to and fro gets no further either)
        let slack = polygons::slack(self.problem.model(), x0, next, self.d_safe);
        let best = self
            .next_slack
            .filter(|&(j, _)| j == self.progress)
            .map(|(_, b)| b);
        let stalled = best.is_some_and(|b| slack < b + STALL_PROGRESS_M);
        self.next_slack = Some((self.progress, best.map_or(slack, |b| b.max(slack))));
        let horizon_s = self.problem.steps() as f64 * self.tc;
        if stalled && t - self.reference_offset_s > node_t + horizon_s {
            self.reference_offset_s = t - (node_t + horizon_s);
            self.recovering = Some(self.progress);
            self.stalled_since.get_or_insert(t);
        } else if !stalled {
            self.stalled_since = None;
        }
    }

    /// The reference object centres of steps `1..=Nh` of the horizon at `t` (s), read at
    /// `t - reference_offset_s`; while recovering ([`Self::retime`]) a step whose polygon
    /// `assigned[k]` does not hold the reference object circle with `d_safe` gets that
    /// polygon's transition node instead (which it holds).
    fn step_references(&self, t: f64, assigned: &[usize]) -> Vec<[f64; 2]> {
        let model = self.problem.model();
        (1..=self.problem.steps())
            .map(|k| {
                let p = self
                    .reference
                    .at(t - self.reference_offset_s + k as f64 * self.tc)
                    .position;
                let Some(&j) = assigned.get(k - 1) else {
                    return p;
                };
                match (self.recovering, self.transitions.get(j + 1)) {
                    (Some(_), Some(&Some((node, _))))
                        if !polygons::object_circle_fits(
                            model,
                            p,
                            &self.regions[j],
                            self.d_safe,
                        ) =>
                    {
                        node
                    }
                    _ => p,
                }
            })
            .collect()
    }

    /// Transition warm start (full solves). Where the horizon asks for a region for the
    /// first time (the first step whose region is beyond the previous plan's for the same
    /// instant) and the warm start does not fit it, the warm start takes on the shape
    /// (`psi` and the arm joints) of the plan's node between that region and the one
    /// before, which fits both: fully from that step on, blended linearly over the steps
    /// before it; the object positions stay. Without it the SQP, started from the old
    /// shape, can end in a locally infeasible point (scaling/n6 at door A: one base kept
    /// 3 cm outside the door region).
    fn shape_guess(
        &self,
        mut guess: Vec<Vec<f64>>,
        assigned: &[usize],
        shift: usize,
    ) -> Result<Vec<Vec<f64>>, NmpcError> {
        let Some(k_new) = (0..guess.len()).find(|&k| assigned[k] > self.previous_region(k, shift))
        else {
            return Ok(guess);
        };
        let j = assigned[k_new];
        let Some(Some(shape)) = self.transition_shapes.get(j) else {
            return Ok(guess);
        };
        if polygons::fits(
            self.problem.model(),
            &guess[k_new],
            &self.regions[j],
            self.d_safe,
            false,
        ) {
            return Ok(guess);
        }
        for (k, g) in guess.iter_mut().enumerate() {
            let alpha = if k >= k_new {
                1.0
            } else {
                (k + 1) as f64 / (k_new + 1) as f64
            };
            let mut z = self.problem.reduce(g)?;
            for (v, &target) in z[2..].iter_mut().zip(shape.iter()) {
                *v += alpha * (target - *v);
            }
            *g = self.problem.expand(&z)?;
        }
        Ok(guess)
    }

    /// The region the previous plan had for the instant of step `k + 1` of a horizon
    /// shifted by `shift` steps (the progress index on the first horizon).
    fn previous_region(&self, k: usize, shift: usize) -> usize {
        match self.previous_regions.len() {
            0 => self.progress,
            len => self.previous_regions[(k + shift).min(len - 1)],
        }
    }

    /// Sets the polygon of every step `1..=Nh` from the chain indices `assigned`
    /// ([`polygons::step_faces`]), a switching step held to the intersection of both
    /// polygons where `joined` (and the planner has the joins).
    fn set_step_polygons(&mut self, assigned: &[usize], joined: bool) -> Result<(), NmpcError> {
        let joins: &[Vec<Face>] = if joined { &self.joins } else { &[] };
        for (k, faces) in polygons::step_faces(&self.regions, joins, self.progress, assigned)
            .into_iter()
            .enumerate()
        {
            self.problem.set_polygon(k + 1, faces)?;
        }
        Ok(())
    }

    /// Plans one horizon at time `t` from the measured state `x0` (Eqn. lo). A usable
    /// solution becomes the warm start of the next horizon.
    pub fn plan(
        &mut self,
        t: f64,
        x0: &[f64],
        obstacles: &[ObstacleEstimate],
    ) -> Result<HorizonSolution, NmpcError> {
        let (z0, shift, solve) = self.prepare(t, x0, obstacles)?;
        // RTI iterates from the last usable plan (the one a fallback executes, so the warm
        // start matches the measured motion); the first horizon is solved to convergence
        let rti = solve.is_iteration();
        let feasible_tolerance = if rti {
            self.settings.rti_feasibility_tolerance
        } else {
            FEASIBLE_TOLERANCE
        };
        let started = Instant::now();
        let duals = match &self.previous_multipliers {
            Some(m) if self.previous.is_some() => Some(self.problem.shift_multipliers(m, shift)),
            _ => None,
        };
        let mut counts = SolveCounts::default();
        // a solve that may fall back on the hold-back retry gives up after a few elastic
        // steps in a row at its start (and, the first time, without the SQP: `solve_once`)
        let (mut hold_back, after_failure) = match solve {
            modes::Solve::Iteration => (None, AfterFailure::Nothing),
            modes::Solve::Full {
                hold_back,
                after_failure,
            } => (hold_back, after_failure),
        };
        let mut result = self.solve_once(&z0, duals.as_ref(), rti, after_failure, &mut counts)?;
        // a switching step held to the intersection of both polygons asks the whole
        // formation to be in it at that instant; where no plan can do that, the same
        // switches are solved with every step in its own polygon, and that plan is kept if
        // every circle's motion across each switch is checked clear of the obstacles
        // (`polygons::switch_segments_clear`: the same guarantee, the formation straddling
        // the two polygons at the switch), or where no hold-back is possible (then with
        // d_safe at the steps only)
        let mut switches_straddled = false;
        let mut switches_at_steps_only = false;
        if !rti
            && result.status != SqpStatus::Converged
            && result.residuals.feasibility > FEASIBLE_TOLERANCE
            && polygons::has_join(&self.joins, self.progress, &self.last_assigned)
        {
            let assigned = self.last_assigned.clone();
            self.set_step_polygons(&assigned, false)?;
            // with the first solve's policy: where a hold-back would follow a failure, an
            // interior point that ends infeasible goes on to it without the SQP
            let retry = self.solve_once(&z0, duals.as_ref(), rti, after_failure, &mut counts)?;
            let usable = retry.status == SqpStatus::Converged
                || retry.residuals.feasibility <= FEASIBLE_TOLERANCE;
            let clear = usable
                && polygons::switch_segments_clear(
                    self.problem.model(),
                    &self.regions,
                    self.progress,
                    &assigned,
                    &self.problem.states(&retry.x),
                    self.problem.d_safe(),
                );
            if clear {
                result = retry;
                switches_straddled = true;
            } else if usable && hold_back.is_none() {
                // no hold-back to fall back on: a plan that keeps d_safe at the steps
                // rather than a failed horizon
                result = retry;
                switches_at_steps_only = true;
            } else {
                self.set_step_polygons(&assigned, true)?;
            }
        }
        let mut switches_held = false;
        // a full solve that fails where it asks for a new region is solved again without the
        // new switches (they come back at the next horizon, from a formation further along)
        if !rti
            && result.status != SqpStatus::Converged
            && result.residuals.feasibility > FEASIBLE_TOLERANCE
        {
            if let Some(modes::HoldBack {
                regions: held,
                guess,
            }) = hold_back.take()
            {
                self.set_step_polygons(&held, true)?;
                let z_held = self.problem.decision_vector(&guess)?;
                let retry = self.solve_once(
                    &z_held,
                    duals.as_ref(),
                    rti,
                    AfterFailure::Nothing,
                    &mut counts,
                )?;
                self.last_assigned = held;
                self.last_guess = guess;
                result = retry;
                switches_held = true;
            }
        }
        if !rti {
            self.switching.full_solve_ended(
                switches_held,
                self.settings.mode,
                self.settings.lookahead_steps(self.tc),
            );
        }
        // a full solve that no plan can make keep clear of the moving obstacles over the
        // whole horizon (their constant-velocity prediction sweeps over every way out of
        // the polygons) is solved again keeping clear of them over a shorter foresight:
        // half the horizon, then one step beyond what is executed before the next
        // replanning. The executed part stays clear of the predicted obstacles; what lies
        // further ahead is planned again, from the obstacles as they will then be seen.
        let mut dynamic_foresight_steps = None;
        if !rti
            && result.status != SqpStatus::Converged
            && result.residuals.feasibility > FEASIBLE_TOLERANCE
        {
            if let Some((retry, foresight)) = self.foresight_retry(duals.as_ref(), &mut counts)? {
                result = retry;
                dynamic_foresight_steps = Some(foresight);
            }
        }
        // RTI: the next replanning comes after one step, so only the part of the plan that
        // may be executed before a usable plan replaces it must be feasible now (the
        // executed step, and the fallback tail of up to `max_failed_horizons` steps); the
        // rest converges over the next iterations. A long QP step (a new polygon, a new
        // obstacle) can leave that part infeasible through the linearisation error; the
        // step is then shortened towards the warm start.
        let checked_steps = self.execution_steps * self.settings.max_failed_horizons;
        let mut infeasibility = if rti {
            self.problem.violation_up_to(&result.x, checked_steps)
        } else {
            result.residuals.feasibility
        };
        if rti && (infeasibility.is_nan() || infeasibility > feasible_tolerance) {
            for alpha in [0.5, 0.25, 0.125, 0.0625] {
                let z: Vec<f64> = z0
                    .iter()
                    .zip(&result.x)
                    .map(|(a, b)| a + alpha * (b - a))
                    .collect();
                let v = self.problem.violation_up_to(&z, checked_steps);
                if v <= feasible_tolerance {
                    result.objective = self.problem.objective(&z);
                    result.x = z;
                    infeasibility = v;
                    break;
                }
            }
        }
        // rti: a single iteration whose executable part is still infeasible, or whose
        // executed inputs exceed a limit by more than `RTI_INPUT_TOLERANCE` of it (the
        // linearisation executed as if it were feasible), is replaced by a full solve of the
        // same horizon from the same start (the converged mode's; at most
        // `max_interior_point_iterations` Newton iterations, then the SQP)
        let mut rti_converged = false;
        if rti
            && (infeasibility.is_nan()
                || infeasibility > feasible_tolerance
                || self.input_excess(&result.x) > RTI_INPUT_TOLERANCE)
        {
            let mut full = self.solve_once(
                &z0,
                duals.as_ref(),
                false,
                AfterFailure::Nothing,
                &mut counts,
            )?;
            if full.status != SqpStatus::Converged
                && full.residuals.feasibility > FEASIBLE_TOLERANCE
            {
                if let Some((retry, foresight)) =
                    self.foresight_retry(duals.as_ref(), &mut counts)?
                {
                    full = retry;
                    dynamic_foresight_steps = Some(foresight);
                }
            }
            let v = full.residuals.feasibility;
            if full.status == SqpStatus::Converged
                || (v <= FEASIBLE_TOLERANCE && full.x.iter().all(|c| c.is_finite()))
            {
                result = full;
                infeasibility = v;
                rti_converged = true;
            }
        }
        let solve_s = started.elapsed().as_secs_f64();
        let status = match result.status {
            SqpStatus::Converged => HorizonStatus::Converged,
            _ if infeasibility <= feasible_tolerance && result.x.iter().all(|v| v.is_finite()) => {
                HorizonStatus::Feasible
            }
            _ => HorizonStatus::Failed,
        };
        let active = self.problem.active_set(&result.x, ACTIVE_TOLERANCE);
        let active_start = self.problem.active_set(&z0, ACTIVE_TOLERANCE);
        // the executed steps with their inputs within the limits, whatever the solve left
        let mut states = self.problem.states(&result.x);
        let ne = self.execution_steps.min(states.len().saturating_sub(1));
        let (executed, executed_fraction) = self.limit_inputs(&states[..=ne]);
        states.splice(..=ne, executed);
        let controls = (0..states.len().saturating_sub(1))
            .map(|k| {
                states[k + 1][3..]
                    .iter()
                    .zip(&states[k][3..])
                    .map(|(b, a)| (b - a) / self.tc)
                    .collect()
            })
            .collect();
        let solution = HorizonSolution {
            t,
            status,
            method: result.method,
            solver_status: result.status,
            states,
            controls,
            executed_fraction,
            regions: self.last_assigned.iter().map(|&j| self.chain[j]).collect(),
            newton_iterations: counts.newton_iterations,
            sqp_iterations: counts.sqp_iterations,
            switches_held,
            switches_straddled,
            switches_at_steps_only,
            rti_converged,
            dynamic_foresight_steps,
            sqp_fallback: counts.sqp_fallback,
            sqp_from_interior_point: counts.sqp_from_interior_point,
            qp_solves: counts.qp_solves,
            qp_iterations: counts.qp_iterations,
            factorisations: counts.newton_iterations + counts.qp_iterations,
            solve_s,
            infeasibility,
            objective: result.objective,
            active_constraints: active.iter().filter(|&&a| a).count(),
            active_set_changes: active
                .iter()
                .zip(&active_start)
                .filter(|(a, b)| a != b)
                .count(),
        };
        if status.usable() {
            self.previous = Some(solution.clone());
            self.previous_regions = self.last_assigned.clone();
            self.previous_multipliers = Some(result.multipliers);
        }
        Ok(solution)
    }

    /// The shorter-foresight retries of a full solve that failed ([`Self::plan`]): the
    /// horizon solved again from its warm start with the moving obstacles kept clear of
    /// over half the horizon, then over one step beyond the executed part; the first
    /// converged or feasible result and its foresight (steps), or `None`.
    fn foresight_retry(
        &mut self,
        duals: Option<&Multipliers>,
        counts: &mut SolveCounts,
    ) -> Result<Option<(SqpResult, usize)>, NmpcError> {
        if !self.problem.has_dynamic() {
            return Ok(None);
        }
        let z = self.problem.decision_vector(&self.last_guess)?;
        for foresight in [self.problem.steps() / 2, self.execution_steps + 1] {
            if foresight >= self.problem.steps() {
                continue;
            }
            self.problem.limit_dynamic_foresight(foresight);
            let retry = self.solve_once(&z, duals, false, AfterFailure::Nothing, counts)?;
            if retry.status == SqpStatus::Converged
                || retry.residuals.feasibility <= FEASIBLE_TOLERANCE
            {
                return Ok(Some((retry, foresight)));
            }
        }
        Ok(None)
    }

    /// The formation states `seq` (`X^0` first) with every step's inputs brought within
    /// the input limits (Eqn. lo5): each step, from the state the previous one actually
    /// reached, is shortened to the largest fraction within them
    /// ([`HorizonProblem::limit_step`]: in the grasp-reduced coordinates, so the grasp
    /// holds exactly); and the smallest fraction used (1 where no step needed it). This
    /// is what makes every executed input within its limit by construction, whatever
    /// produced the states (a single rti iteration, a fallback tail).
    pub fn limit_inputs(&self, seq: &[Vec<f64>]) -> (Vec<Vec<f64>>, f64) {
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(seq.len());
        let mut fraction: f64 = 1.0;
        for (k, x) in seq.iter().enumerate() {
            let next = match out.last() {
                Some(a) if k > 0 => match self.problem.limit_step(a, x) {
                    Some((b, lambda)) => {
                        fraction = fraction.min(lambda);
                        b
                    }
                    None => x.clone(),
                },
                _ => x.clone(),
            };
            out.push(next);
        }
        (out, fraction)
    }

    /// The largest excess of the inputs executed before the next replanning (the first
    /// `execution_steps` of the plan `z`) over their limits, as a fraction of each limit
    /// (0 when all are within).
    fn input_excess(&self, z: &[f64]) -> f64 {
        let states = self.problem.states(z);
        states
            .windows(2)
            .take(self.execution_steps)
            .map(|w| self.problem.step_input_excess(&w[0], &w[1]))
            .fold(0.0, f64::max)
    }

    /// One solve of the horizon problem from `z0`: one SQP iteration in `rti` mode, else by
    /// `nlp_solver`. A horizon the interior-point method does not solve to convergence is
    /// solved again by the SQP: from the interior point's last iterate and multipliers where
    /// that iterate is feasible (within [`FEASIBLE_TOLERANCE`]), else from the same start
    /// (an infeasible warm start is what the SQP's elastic mode repairs and the
    /// interior-point method may not); where the horizon asks for a new polygon
    /// (`hold_back_possible`) that SQP gives up after a few elastic steps in a row, for the
    /// hold-back retry. Where that retry follows a failure ([`AfterFailure::HoldBack`]: the
    /// last full solve was not held back) and the interior point ends at an infeasible
    /// point with a status that says the given polygons cannot be met from this start
    /// (`LocallyInfeasible`, `LineSearchFailed`, `NoFeasibilityProgress`), the SQP is
    /// skipped and the retry follows at once; a switch that fails again right after a
    /// hold-back ([`AfterFailure::HoldBackAgain`]) gets the SQP first, whose elastic mode
    /// may repair it. Why: on the 19 scenarios of `scenarios/*.yaml` and
    /// `scenarios/scaling/*.yaml` without the rule, 27 horizons ran the SQP after such an
    /// end, at 76 to 162 QP iterations each, and 26 of those SQP runs failed too. The one
    /// that did not, scaling/n6 at t = 18 s, stopped at a feasible point that made the
    /// switch; skipping the SQP there too kept n6's next polygon back for 5 more horizons.
    /// With the rule the plans of all 19 are the same as without it (statuses, regions,
    /// margins and times to goal in run.json) at 18 % fewer banded factorisations in all.
    /// When the SQP from a feasible interior-point iterate does not converge either, the
    /// better of the two feasible points (lower cost) is returned, or the interior point's
    /// if the SQP's is not feasible: a horizon executed as `feasible`.
    /// Why: where the interior point stops short of convergence at a feasible point, that
    /// point is better than the shifted plan, which may violate a new polygon's rows, and
    /// its multipliers fit it. On case 1's second horizon, with the interior point cut off
    /// after 5 Newton iterations, the SQP from its iterate needs 30 QP iterations instead of
    /// 50 (`tests/simulation_cases.rs`, which prints them). The interior point also stops short on degenerate
    /// horizons it has solved: 6 horizons of `scenarios/*.yaml` and
    /// `scenarios/scaling/*.yaml` end at `MaxIterations` (`sqp_from_interior_point` in
    /// run.json), among them scaling/open_n3 at t = 34 s, executed at cost 1279.0872 with a
    /// violation of 4e-11 (`mmr run --export-horizons`). The SQP from there converges on 2
    /// of them, and the others are executed as `feasible`.
    fn solve_once(
        &mut self,
        z0: &[f64],
        duals: Option<&Multipliers>,
        rti: bool,
        after_failure: AfterFailure,
        counts: &mut SolveCounts,
    ) -> Result<SqpResult, NmpcError> {
        let hold_back_possible = after_failure != AfterFailure::Nothing;
        let interior_point = !rti && self.settings.nlp_solver == NmpcNlpSolver::InteriorPoint;
        if let Some(solver) = self
            .solvers
            .interior_point
            .as_mut()
            .filter(|_| interior_point)
        {
            let result = solver.solve_from(&self.problem, z0, duals)?;
            counts.add(&result);
            if result.status == SqpStatus::Converged {
                return Ok(result);
            }
            if after_failure == AfterFailure::HoldBack
                && result.residuals.feasibility > FEASIBLE_TOLERANCE
                && ends_infeasible(result.status)
            {
                return Ok(result);
            }
            counts.sqp_fallback = true;
            if result.residuals.feasibility <= FEASIBLE_TOLERANCE
                && result.x.iter().all(|v| v.is_finite())
            {
                counts.sqp_from_interior_point = true;
                let sqp = self.sqp_solve(
                    &result.x,
                    Some(&result.multipliers),
                    rti,
                    hold_back_possible,
                    counts,
                )?;
                let sqp_better = sqp.status == SqpStatus::Converged
                    || (sqp.residuals.feasibility <= FEASIBLE_TOLERANCE
                        && sqp.objective <= result.objective
                        && sqp.x.iter().all(|v| v.is_finite()));
                return Ok(if sqp_better { sqp } else { result });
            }
        }
        self.sqp_solve(z0, duals, rti, hold_back_possible, counts)
    }

    /// The SQP solve of [`Self::solve_once`] from `z0` (one iteration in `rti` mode).
    fn sqp_solve(
        &mut self,
        z0: &[f64],
        duals: Option<&Multipliers>,
        rti: bool,
        hold_back_possible: bool,
        counts: &mut SolveCounts,
    ) -> Result<SqpResult, NmpcError> {
        let solver = match (rti, hold_back_possible, self.solvers.iteration.as_mut()) {
            (true, _, Some(iteration)) => iteration,
            (_, true, _) => &mut self.solvers.sqp_hold_back,
            _ => &mut self.solvers.sqp,
        };
        let result = solver.solve_from(&self.problem, z0, duals)?;
        counts.add(&result);
        Ok(result)
    }
}

/// The horizon's NLP solvers, each configured once for its one use (`modes`), so that no
/// solve changes another's settings. They share the problem only; each keeps its own
/// workspace (patterns, factorisations) from one horizon to the next.
struct HorizonSolvers {
    /// Full solves with `nlp_solver: interior_point`: at most
    /// `max_interior_point_iterations` Newton iterations.
    interior_point: Option<InteriorPointSolver>,
    /// Full SQP solves (`nlp_solver: sqp`, and the SQP taking over a horizon the interior
    /// point did not solve): at most `max_sqp_iterations` iterations.
    sqp: SqpSolver,
    /// The same for a horizon that may fall back on the hold-back retry: it gives up
    /// after [`HOLD_BACK_ELASTIC_BUDGET`] elastic steps in a row at its start.
    sqp_hold_back: SqpSolver,
    /// `rti` mode: one SQP iteration.
    iteration: Option<SqpSolver>,
}

impl HorizonSolvers {
    /// The solvers of `problem` from the common `settings` and the scenario's `nmpc:`
    /// section `s`.
    fn new(
        problem: &HorizonProblem,
        settings: SqpSettings,
        s: &NmpcSettings,
    ) -> Result<Self, NmpcError> {
        let sqp_settings = |iterations: usize, elastic: usize| SqpSettings {
            method: NlpMethod::Sqp,
            max_iterations: iterations,
            max_qp_solves: s.qp_solves_per_iteration.saturating_mul(iterations),
            max_leading_elastic_iterations: elastic,
            ..settings.clone()
        };
        let interior_point = (s.nlp_solver == NmpcNlpSolver::InteriorPoint)
            .then(|| {
                let ip = SqpSettings {
                    method: NlpMethod::InteriorPoint,
                    max_iterations: s.max_interior_point_iterations,
                    ..settings.clone()
                };
                InteriorPointSolver::new(problem, ip)
            })
            .transpose()?;
        let iteration = (s.mode == NmpcMode::Rti)
            .then(|| SqpSolver::new(problem, sqp_settings(1, usize::MAX)))
            .transpose()?;
        Ok(HorizonSolvers {
            interior_point,
            sqp: SqpSolver::new(problem, sqp_settings(s.max_sqp_iterations, usize::MAX))?,
            sqp_hold_back: SqpSolver::new(
                problem,
                sqp_settings(s.max_sqp_iterations, HOLD_BACK_ELASTIC_BUDGET),
            )?,
            iteration,
        })
    }
}

/// Interior-point statuses of a solve that ended at an infeasible point because the
/// horizon's constraints could not be met from its start (see [`NmpcPlanner`]'s
/// `solve_once`): row multipliers diverging, no acceptable step, or no progress towards
/// feasibility. `MaxIterations` is not among them: the point may still be on its way.
fn ends_infeasible(status: SqpStatus) -> bool {
    matches!(
        status,
        SqpStatus::LocallyInfeasible
            | SqpStatus::LineSearchFailed
            | SqpStatus::NoFeasibilityProgress
    )
}
