//! Result, status and error types.

use std::time::Duration;

/// Why the SQP iteration stopped. Non-convergence is a status, not an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SqpStatus {
    /// All KKT tolerances are met.
    Converged,
    /// The iteration cap [`SqpSettings::max_iterations`](super::SqpSettings::max_iterations) was reached.
    MaxIterations,
    /// The current point is infeasible and (to first order) no step reduces the l1
    /// constraint violation: a stationary point of the infeasibility.
    LocallyInfeasible,
    /// No step size above [`SqpSettings::min_step`](super::SqpSettings::min_step) gave
    /// sufficient merit decrease.
    LineSearchFailed,
    /// The search direction became negligible (relative to `x`) before the KKT tolerances
    /// were met; usually the attainable accuracy is limited by the QP accuracy or by
    /// inconsistent derivatives.
    StepTooSmall,
    /// The QP solver did not solve a QP subproblem (Clarabel even after rebuilding it);
    /// its status is attached.
    QpFailed(super::qp::QpStatus),
    /// The interior-point method ([`NlpMethod::InteriorPoint`](super::NlpMethod::InteriorPoint))
    /// started infeasible and had not halved its constraint violation after
    /// [`SqpSettings::interior_point_stall_iterations`](super::SqpSettings::interior_point_stall_iterations)
    /// iterations: a start it is unlikely to repair (the SQP's elastic mode may).
    NoFeasibilityProgress,
    /// The Hessian could not be made positive definite with a diagonal shift up to
    /// [`SqpSettings::reg_max`](super::SqpSettings::reg_max).
    HessianRegularizationFailed,
}

/// Lagrange multipliers, in the sign convention of [`NlpProblem`](super::NlpProblem):
/// `∇f + J_gᵀ eq + J_hᵀ ineq - lower + upper = 0`, `ineq, lower, upper >= 0`.
///
/// Also used as a warm-start dual guess.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Multipliers {
    /// Multipliers of `g(x) = 0` (length `num_equalities`).
    pub eq: Vec<f64>,
    /// Multipliers of `h(x) <= 0` (length `num_inequalities`, nonnegative).
    pub ineq: Vec<f64>,
    /// Multipliers of `x >= lower` (length `n`, nonnegative).
    pub lower: Vec<f64>,
    /// Multipliers of `x <= upper` (length `n`, nonnegative).
    pub upper: Vec<f64>,
}

/// KKT residuals at the returned point (see the module docs for the scaling).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KktResiduals {
    /// Unscaled `‖∇f + J_gᵀλ + J_hᵀμ - z_l + z_u‖∞`.
    pub stationarity: f64,
    /// `stationarity / s_d` (compared with `tol_stationarity`).
    pub stationarity_scaled: f64,
    /// `max(‖g‖∞, ‖max(h, 0)‖∞)` (compared with `tol_feasibility`).
    pub feasibility: f64,
    /// Unscaled `max(|μᵢ hᵢ|, z_lᵢ (xᵢ - lᵢ), z_uᵢ (uᵢ - xᵢ))`.
    pub complementarity: f64,
    /// `complementarity / s_c` (compared with `tol_complementarity`).
    pub complementarity_scaled: f64,
}

/// One line of the optional iteration history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationRecord {
    /// Iteration number (1-based: the record of the step that produced iterate `iter`).
    pub iter: usize,
    /// Accepted step size (1.0 also for an accepted second-order correction).
    pub step: f64,
    /// Whether the accepted point came from the second-order correction.
    pub soc: bool,
    /// Whether the step came from the elastic (l1-relaxed) QP.
    pub elastic: bool,
    /// Objective at the new iterate.
    pub objective: f64,
    /// Constraint violation (∞-norm) at the new iterate.
    pub feasibility: f64,
    /// Scaled stationarity at the new iterate.
    pub stationarity: f64,
    /// Merit penalty parameter used for the step.
    pub penalty: f64,
    /// Diagonal Hessian shift δ used for the step.
    pub hessian_shift: f64,
    /// `‖d‖∞` of the QP step.
    pub step_norm: f64,
}

/// Everything a solve returns.
#[derive(Clone, Debug)]
pub struct SqpResult {
    /// Why the iteration stopped.
    pub status: SqpStatus,
    /// Final iterate (the solution if `status == Converged`).
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Multipliers at `x`.
    pub multipliers: Multipliers,
    /// The method that ran: [`NlpMethod::Sqp`](super::NlpMethod::Sqp) or
    /// [`NlpMethod::InteriorPoint`](super::NlpMethod::InteriorPoint).
    pub method: super::NlpMethod,
    /// SQP iterations (accepted steps); 0 for the interior-point method.
    pub sqp_iterations: usize,
    /// Newton iterations of the interior-point method (one banded factorisation each); 0
    /// for the SQP.
    pub newton_iterations: usize,
    /// QP subproblems solved by the SQP (main, elastic and second-order-correction QPs).
    pub qp_solves: usize,
    /// Interior-point iterations of the QP solver (Clarabel or banded) over all QP
    /// subproblems; 0 for the interior-point method.
    pub qp_iterations: usize,
    /// Number of Clarabel solver constructions during this solve (0 when the solver kept
    /// from an earlier solve could be reused).
    pub qp_rebuilds: usize,
    /// Final KKT residuals.
    pub residuals: KktResiduals,
    /// Final l1 merit penalty.
    pub penalty: f64,
    /// Wall-clock time of the solve.
    pub solve_time: Duration,
    /// Per-iteration records if [`SqpSettings::record_history`](super::SqpSettings::record_history) is set.
    pub history: Vec<IterationRecord>,
}

impl SqpResult {
    /// Linear-system factorisations of the solve, `newton_iterations + qp_iterations`:
    /// every Newton iteration and every QP iteration factorises one system (the banded
    /// normal equations or Clarabel's KKT matrix), the bulk of a solve's time.
    pub fn factorisations(&self) -> usize {
        self.newton_iterations + self.qp_iterations
    }
}

impl SqpStatus {
    /// The status as written to files: snake case (`"converged"`, `"max_iterations"`,
    /// `"qp_failed"`, ...; the QP's status is [`QpStatus::as_str`](super::QpStatus::as_str)).
    pub fn as_str(self) -> &'static str {
        match self {
            SqpStatus::Converged => "converged",
            SqpStatus::MaxIterations => "max_iterations",
            SqpStatus::LocallyInfeasible => "locally_infeasible",
            SqpStatus::LineSearchFailed => "line_search_failed",
            SqpStatus::StepTooSmall => "step_too_small",
            SqpStatus::QpFailed(_) => "qp_failed",
            SqpStatus::NoFeasibilityProgress => "no_feasibility_progress",
            SqpStatus::HessianRegularizationFailed => "hessian_regularization_failed",
        }
    }
}

/// Bad input, reported before (or instead of) iterating. Never used for non-convergence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SqpError {
    /// A vector or the problem has the wrong size.
    #[error("dimension mismatch for {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which vector/quantity.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A user-supplied vector (start point, dual guess) holds NaN or ±inf.
    #[error("non-finite value in {what} at index {index}")]
    NonFiniteInput {
        /// Which vector.
        what: &'static str,
        /// First bad index.
        index: usize,
    },
    /// `lower[index] > upper[index]`, or a bound is NaN.
    #[error("invalid bounds for variable {index}: lower = {lower}, upper = {upper}")]
    InvalidBounds {
        /// Variable index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A sparsity-pattern entry lies outside its matrix.
    #[error(
        "{matrix} pattern entry {entry} = ({row}, {col}) is outside the {nrows} x {ncols} matrix"
    )]
    PatternOutOfRange {
        /// Which matrix (`"equality jacobian"`, `"inequality jacobian"`, `"hessian"`, `"residual jacobian"`).
        matrix: &'static str,
        /// Position in the pattern list.
        entry: usize,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// Matrix rows.
        nrows: usize,
        /// Matrix columns.
        ncols: usize,
    },
    /// A callback returned NaN or ±inf at an accepted iterate (or the start point).
    #[error("callback {callback} returned a non-finite value at index {index}")]
    NonFiniteEvaluation {
        /// Callback name (e.g. `"objective"`, `"gradient"`, `"equalities"`, `"hessian_values"`).
        callback: &'static str,
        /// Index into the callback's output.
        index: usize,
    },
    /// A setting is out of its valid range.
    #[error("invalid setting {name}: {reason}")]
    InvalidSettings {
        /// Setting name.
        name: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// The mode needs a callback the problem does not provide (e.g. Gauss-Newton without residuals).
    #[error("hessian mode {mode} needs {needs}")]
    UnsupportedMode {
        /// The requested mode.
        mode: &'static str,
        /// What is missing.
        needs: &'static str,
    },
    /// [`NlpProblem::elimination_order`](super::NlpProblem::elimination_order) is not a
    /// permutation of the variables.
    #[error("elimination order is not a permutation of the {n} variables: {reason}")]
    InvalidEliminationOrder {
        /// Number of variables.
        n: usize,
        /// What is wrong (length, out-of-range or repeated entry).
        reason: String,
    },
    /// Clarabel refused to build the QP solver (message from Clarabel).
    #[error("QP solver setup failed: {0}")]
    QpSetup(String),
}
