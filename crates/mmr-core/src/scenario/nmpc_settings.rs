//! Settings of the online planner (section "Online Motion Planning") and of the
//! receding-horizon simulation, read from the scenario's `nmpc:` section. Defaults are
//! the paper's "Simulation Setup": `Th = 6 s`, `Te = 2 s`,
//! `W_u = diag(0.05, 0.05, 0.25, 2.5, 2.5, 2.5)` per robot, `W_e = diag(0.01, 0.01)`,
//! `W_Nh = 1e3`.

use super::ScenarioError;
use serde::{Deserialize, Serialize};

/// How each horizon is solved.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum NmpcMode {
    /// `converged`: the SQP (Gauss-Newton) solves Eqn. lo to the KKT tolerance `tol_kkt`
    /// (at most `max_sqp_iterations`) every `Te`, as the paper does. Where a horizon first
    /// asks for the next free polygon, its warm start takes on the formation shape of the
    /// plan's node between the two polygons.
    #[default]
    Converged,
    /// `rti`, real-time iteration: one SQP iteration (one QP and its line search) per
    /// replanning, replanning every `Tc` from the previous plan shifted by one step, so
    /// the iterates converge over time while the plan is always fresh. The first horizon
    /// is solved as in `converged`. A plan is executed when its first
    /// `max_failed_horizons` steps (what a fallback may execute) violate no constraint by
    /// more than `rti_feasibility_tolerance`. The next free polygon enters a horizon at its
    /// last step ([`NmpcSettings::switch_step`]); the horizon where it first enters is
    /// solved as in `converged` (with the transition warm start and the hold-back retry of
    /// [`polygons`](super::polygons)), since single iterations cannot reshape the
    /// formation to pass a door. The clearances are tightened by `rti_backoff_m`.
    Rti,
}

/// Which solver runs the SQP's QP subproblems of a horizon.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum NmpcQpSolver {
    /// `banded`: the banded interior-point method ([`QpSolver::Banded`](crate::optim::QpSolver::Banded)),
    /// which exploits the stage-wise structure of the horizon.
    #[default]
    Banded,
    /// `clarabel`: Clarabel on the full sparse KKT system ([`QpSolver::Clarabel`](crate::optim::QpSolver::Clarabel)).
    Clarabel,
}

/// Which method solves a `converged` horizon.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum NmpcNlpSolver {
    /// `sqp`: the SQP ([`NlpMethod::Sqp`](crate::optim::NlpMethod::Sqp)), a banded QP per
    /// iteration (at most `max_sqp_iterations`).
    Sqp,
    /// `interior_point`: a primal-dual interior-point method on the horizon problem itself
    /// ([`NlpMethod::InteriorPoint`](crate::optim::NlpMethod::InteriorPoint)), one banded
    /// factorisation per Newton iteration (at most `max_interior_point_iterations`). A
    /// horizon it does not solve to convergence is solved again by the SQP, from its last
    /// iterate where that is feasible, else from the same start (`sqp_fallback` and
    /// `sqp_from_interior_point` in run.json). Where a horizon asks for a new polygon it starts
    /// from the plain shifted plan, not from the SQP's start reshaped towards the plan's
    /// transition formation: from those the interior point found worse local minima. Needs
    /// `qp_solver: banded`. `rti` horizons stay single SQP iterations. The default: at
    /// the same closed-loop outcomes its per-horizon medians are below the SQP's (README).
    #[default]
    InteriorPoint,
}

/// NMPC (Eqn. lo) and simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct NmpcSettings {
    /// Prediction horizon `Th` (s); `N_h = Th / Tc` steps (`Tc` = `planner.step_s`).
    pub horizon_s: f64,
    /// Execution time `Te` (s) between replannings, a multiple of `Tc`, `0 < Te <= Th`.
    pub execution_s: f64,
    /// Diagonal of `W_u` per robot, `[vx, vy, omega, q1dot, q2dot, q3dot]` (Eqn. tcf).
    pub weight_input: [f64; 6],
    /// Diagonal of `W_e` on the object-centre tracking error `[ex, ey]` (Eqn. tcf).
    pub weight_tracking: [f64; 2],
    /// Terminal weight `W_Nh` on the tracking error at step `N_h` (Eqn. tlcf).
    pub weight_terminal: f64,
    /// Solution mode.
    pub mode: NmpcMode,
    /// QP solver of the SQP. Default `banded`; both give the same iterates up to the QP
    /// tolerance.
    pub qp_solver: NmpcQpSolver,
    /// Dynamic obstacles farther than this from the object centre at the start of a
    /// horizon are ignored by that horizon (m). Default `1e3` (all sensed).
    pub sensing_range_m: f64,
    /// Impose the dynamic obstacle constraints (Eqn. doa). Default `true`; `false` exists
    /// only to prove that tests detect the collisions avoidance prevents.
    pub dynamic_avoidance: bool,
    /// Method of the `converged` horizons (and of `rti`'s converged ones). Default
    /// `interior_point`.
    pub nlp_solver: NmpcNlpSolver,
    /// SQP iteration cap per horizon.
    pub max_sqp_iterations: usize,
    /// Newton iteration cap per horizon of `nlp_solver: interior_point`.
    pub max_interior_point_iterations: usize,
    /// QP budget per SQP iteration: a horizon may solve at most this many QPs per allowed
    /// SQP iteration (`max_sqp_iterations`, or 1 in `rti` mode). Elastic steps on
    /// infeasible horizons need several QPs each; the budget bounds the time a failing
    /// horizon takes before the fallback. Default `2`.
    pub qp_solves_per_iteration: usize,
    /// In `rti` mode, the largest constraint violation (max-norm over the rows of Eqn. lo:
    /// m for the polygon and rate rows, m^2 for the squared-distance rows) over the first
    /// `max_failed_horizons` steps of an executed plan. Default `1e-3`.
    pub rti_feasibility_tolerance: f64,
    /// In `rti` mode, the tightening of both clearances, `d_safe` and `d_safe,dyn` (m):
    /// a single SQP iteration leaves a linearisation error that a converged solve does
    /// not, and the back-off keeps the executed motion at least as far from obstacles.
    /// Half of it applies at step 1 and all of it from step 2 on, so a formation that
    /// starts (or is caught) closer than the tightened clearance can still plan away. The
    /// static back-off is capped at the goal formation's own slack in its polygon, so the
    /// goal stays reachable. Default `0.01`.
    pub rti_backoff_m: f64,
    /// KKT tolerance of a `converged` horizon: the SQP's scaled stationarity and
    /// complementarity (see [`SqpSettings`](crate::optim::SqpSettings)); the constraint
    /// violation must be below `1e-8`. Default `1e-3`, at which the objective agrees with
    /// IPOPT at `tol = 1e-8` to a median `7e-8` relative on case 1
    /// (`benches/casadi_compare.py`).
    pub tol_kkt: f64,
    /// Loosest accuracy to which the SQP solves a QP subproblem (relative primal and dual
    /// residuals and complementarity gap). The SQP asks for `0.01 x` its current KKT
    /// error (a power of ten) and never for more than this: far from the solution a QP
    /// step needs only a few digits, and as the SQP converges the QPs tighten with it (to
    /// `1e-10` at most), so `tol_kkt` is still met. Default `1e-3`.
    pub qp_tolerance: f64,
    /// Simulation time limit (s); `null` means `2 x` the reference duration plus 60 s.
    pub time_limit_s: Option<f64>,
    /// Collision-check sub-steps per `Tc` in the simulation.
    pub collision_substeps: usize,
    /// The simulation stops (outcome `stopped`) after this many consecutive horizons
    /// without a usable solution, counted in replanning periods `Te` so that both modes
    /// give a team the same time to recover: in `rti` mode, which replans every `Tc`,
    /// after `max_failed_horizons x round(Te / Tc)` failed horizons
    /// ([`Self::failed_horizons_limit`]).
    pub max_failed_horizons: usize,
}

impl Default for NmpcSettings {
    fn default() -> Self {
        Self {
            horizon_s: 6.0,
            execution_s: 2.0,
            weight_input: [0.05, 0.05, 0.25, 2.5, 2.5, 2.5],
            weight_tracking: [0.01, 0.01],
            weight_terminal: 1e3,
            mode: NmpcMode::Converged,
            qp_solver: NmpcQpSolver::Banded,
            sensing_range_m: 1e3,
            dynamic_avoidance: true,
            nlp_solver: NmpcNlpSolver::InteriorPoint,
            max_sqp_iterations: 15,
            max_interior_point_iterations: 60,
            tol_kkt: 1e-3,
            qp_tolerance: 1e-3,
            rti_feasibility_tolerance: 1e-3,
            rti_backoff_m: 0.01,
            qp_solves_per_iteration: 2,
            time_limit_s: None,
            collision_substeps: 5,
            max_failed_horizons: 5,
        }
    }
}

fn invalid(field: &str, message: String) -> ScenarioError {
    ScenarioError::InvalidValue {
        field: format!("nmpc.{field}"),
        message,
    }
}

impl NmpcSettings {
    /// Number of steps `N_h = round(Th / Tc)`.
    pub fn steps(&self, step_s: f64) -> usize {
        (self.horizon_s / step_s).round().max(1.0) as usize
    }

    /// Clearance back-off (m) at step `k = 1..=N_h` of a horizon for a full back-off of
    /// `full` (m): half of it at step 1, all of it after; zero in `converged` mode.
    pub fn backoff_at(&self, k: usize, full: f64) -> f64 {
        match self.mode {
            NmpcMode::Rti => full * if k <= 1 { 0.5 } else { 1.0 },
            NmpcMode::Converged => 0.0,
        }
    }

    /// Steps executed between replannings: `1` in `rti` mode, else
    /// [`Self::lookahead_steps`].
    pub fn execution_steps(&self, step_s: f64) -> usize {
        match self.mode {
            NmpcMode::Rti => 1,
            NmpcMode::Converged => self.lookahead_steps(step_s),
        }
    }

    /// Consecutive failed horizons after which a run stops: `max_failed_horizons`
    /// replanning periods `Te` of them, whatever the mode (`max_failed_horizons` in
    /// `converged` mode, `max_failed_horizons x round(Te / Tc)` in `rti` mode). The
    /// fallback of every failed horizon avoids (the tail, or the stop that still
    /// avoids), so the budget is the time a team is given to get a plan again; counted
    /// in horizons it gave rti teams an eighth of the converged mode's (1.25 s against
    /// 10 s by default).
    pub fn failed_horizons_limit(&self, step_s: f64) -> usize {
        let per_period = self.lookahead_steps(step_s) / self.execution_steps(step_s).max(1);
        self.max_failed_horizons.saturating_mul(per_period.max(1))
    }

    /// `round(Te / Tc)`: the steps executed per horizon in `converged` mode.
    pub fn lookahead_steps(&self, step_s: f64) -> usize {
        (self.execution_s / step_s).round().max(1.0) as usize
    }

    /// `k_switch` of the polygon rule ([`polygons`](super::polygons)): the first step at
    /// which a horizon may ask for the next region because the predicted *object circle*
    /// fits it. `converged`: [`Self::lookahead_steps`], just beyond the executed part.
    /// `rti`: `N_h`, the last step only; the switch then comes closer only where the
    /// predicted formation fits the next region wholly, so the rows of the steps a single
    /// iteration must keep feasible change only in ways the warm start already satisfies.
    /// (With `k_switch = Te / Tc` the next region's rows enter 2 s ahead with a violation
    /// of about 0.25 m on case 1 that single iterations never remove, and the team
    /// stopped at door A.)
    pub fn switch_step(&self, step_s: f64) -> usize {
        match self.mode {
            NmpcMode::Rti => self.steps(step_s),
            NmpcMode::Converged => self.lookahead_steps(step_s),
        }
    }

    /// Checks ranges (`crate::scenario::validate`'s table) and consistency with
    /// `step_s` (`Tc`): `Th` and `Te` multiples of it, `Te <= Th`, `N_h` bounded, the
    /// simulation's steps bounded.
    pub fn validate(&self, step_s: f64) -> Result<(), ScenarioError> {
        use super::validate as r;
        let field = |f: &str| format!("nmpc.{f}");
        r::HORIZON.check(&field("horizon_s"), self.horizon_s)?;
        r::EXECUTION.check(&field("execution_s"), self.execution_s)?;
        if self.execution_s > self.horizon_s + 1e-9 {
            return Err(invalid(
                "execution_s",
                format!(
                    "must not exceed horizon_s ({}), got {}",
                    r::show(self.horizon_s),
                    r::show(self.execution_s)
                ),
            ));
        }
        for (f, v) in [
            ("horizon_s", self.horizon_s),
            ("execution_s", self.execution_s),
        ] {
            let ratio = v / step_s;
            if (ratio - ratio.round()).abs() > 1e-6 || ratio.round() < 1.0 {
                return Err(invalid(
                    f,
                    format!(
                        "must be a multiple of planner.step_s ({step_s}), got {}",
                        r::show(v)
                    ),
                ));
            }
        }
        let steps = (self.horizon_s / step_s).round();
        if steps > r::HORIZON_STEPS.max as f64 {
            return Err(invalid(
                "horizon_s",
                format!("{} s is {steps} steps of planner.step_s = {step_s} s: N_h = horizon_s / step_s {}", self.horizon_s, r::HORIZON_STEPS.describe()),
            ));
        }
        for (k, w) in self.weight_input.iter().enumerate() {
            r::WEIGHT.check(&field(&format!("weight_input[{k}]")), *w)?;
        }
        for (k, w) in self.weight_tracking.iter().enumerate() {
            r::WEIGHT.check(&field(&format!("weight_tracking[{k}]")), *w)?;
        }
        r::WEIGHT.check(&field("weight_terminal"), self.weight_terminal)?;
        r::SENSING_RANGE.check(&field("sensing_range_m"), self.sensing_range_m)?;
        r::TOL_KKT.check(&field("tol_kkt"), self.tol_kkt)?;
        r::QP_TOLERANCE.check(&field("qp_tolerance"), self.qp_tolerance)?;
        r::RTI_FEASIBILITY.check(
            &field("rti_feasibility_tolerance"),
            self.rti_feasibility_tolerance,
        )?;
        r::RTI_BACKOFF.check(&field("rti_backoff_m"), self.rti_backoff_m)?;
        r::QP_SOLVES.check(
            &field("qp_solves_per_iteration"),
            self.qp_solves_per_iteration,
        )?;
        r::ITERATIONS.check(&field("max_sqp_iterations"), self.max_sqp_iterations)?;
        r::ITERATIONS.check(
            &field("max_interior_point_iterations"),
            self.max_interior_point_iterations,
        )?;
        if self.nlp_solver == NmpcNlpSolver::InteriorPoint && self.qp_solver != NmpcQpSolver::Banded
        {
            return Err(invalid("nlp_solver", "interior_point runs on the banded normal equations: needs qp_solver: banded, got clarabel".into()));
        }
        if let Some(t) = self.time_limit_s {
            r::TIME_LIMIT.check(&field("time_limit_s"), t)?;
            let steps = t / step_s;
            if steps > r::SIMULATION_STEPS {
                return Err(invalid(
                    "time_limit_s",
                    format!("{t} s is {steps:.0} steps of planner.step_s = {step_s} s, at most {:.0} (every simulation step is recorded)", r::SIMULATION_STEPS),
                ));
            }
        }
        r::COLLISION_SUBSTEPS.check(&field("collision_substeps"), self.collision_substeps)?;
        r::FAILED_HORIZONS.check(&field("max_failed_horizons"), self.max_failed_horizons)?;
        Ok(())
    }
}
