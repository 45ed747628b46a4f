//! Solver settings. Every field has a documented default (see [`SqpSettings::default`]).

/// How the QP Hessian is obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HessianMode {
    /// Exact Hessian of the Lagrangian from [`NlpProblem::hessian_values`](super::NlpProblem::hessian_values).
    Exact,
    /// Gauss-Newton: `J_rᵀ J_r` from the residual Jacobian. With
    /// `constraint_curvature = true` the curvature of the constraints
    /// (`hessian_values` called with `obj_factor = 0`) is added.
    GaussNewton {
        /// Add `∇²(λᵀg + μᵀh)` from `hessian_values(x, 0.0, λ, μ)`.
        constraint_curvature: bool,
    },
    /// Dense damped (Powell) BFGS approximation of the Lagrangian Hessian, started from the
    /// identity. Meant for small problems (tens of variables) without second derivatives;
    /// the QP Hessian is then dense.
    DampedBfgs,
}

/// Which method solves the NLP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NlpMethod {
    /// Sequential quadratic programming: a QP per iteration, an l1-merit line search with
    /// second-order corrections, elastic mode for inconsistent linearisations.
    #[default]
    Sqp,
    /// A primal-dual interior-point method on the NLP itself: one Newton step of the
    /// barrier KKT conditions per banded factorisation, with the linearisation renewed at
    /// every step (see the `interior_point` docs of [`SqpSolver`](super::SqpSolver)).
    /// Needs [`QpSolver::Banded`] and no equality constraints; `max_iterations` then
    /// counts Newton iterations, and the QP, elastic and second-order-correction settings
    /// do not apply.
    InteriorPoint,
}

impl NlpMethod {
    /// The method's name in scenario files and run.json: `"sqp"` or `"interior_point"`.
    pub fn as_str(self) -> &'static str {
        match self {
            NlpMethod::Sqp => "sqp",
            NlpMethod::InteriorPoint => "interior_point",
        }
    }
}

/// Which solver runs the QP subproblems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum QpSolver {
    /// Clarabel (general sparse interior point on the full KKT system). Handles every
    /// problem.
    #[default]
    Clarabel,
    /// The banded primal-dual interior-point method of this crate: normal equations
    /// `H + Aᵀ D A` factorised by a band Cholesky. For problems without equality
    /// constraints whose variables are ordered so that every Jacobian row and Hessian
    /// entry spans few neighbouring columns (receding-horizon problems ordered stage by
    /// stage). Cost per iteration `O(n b²)` for half-bandwidth `b`.
    Banded,
}

/// Settings of the QP subproblem solver.
///
/// QP accuracy is adaptive: far from a solution the QPs are solved only to the loose
/// tolerances below (looser than the SQP tolerances, which saves interior-point
/// iterations); as the SQP converges the cap is tightened to `0.01 ×` the current KKT
/// error (rounded down to a power of ten), but not below [`QpSettings::tol_min`], so
/// that QP inaccuracy never limits the attainable SQP accuracy.
#[derive(Clone, Debug, PartialEq)]
pub struct QpSettings {
    /// Which QP solver. Default [`QpSolver::Clarabel`]. The Clarabel-specific fields below
    /// (`iterative_refinement_*`, `equilibrate_enable`, `direct_solve_method`, `verbose`)
    /// do not apply to [`QpSolver::Banded`].
    pub solver: QpSolver,
    /// Loosest Clarabel `tol_feas` (relative primal/dual residual). Default `1e-6`.
    pub tol_feas: f64,
    /// Loosest Clarabel `tol_gap_abs`. Default `1e-6`.
    pub tol_gap_abs: f64,
    /// Loosest Clarabel `tol_gap_rel`. Default `1e-6`.
    pub tol_gap_rel: f64,
    /// Tightest tolerance the adaptive rule may ask for. Default `1e-10`.
    pub tol_min: f64,
    /// Adapt the QP tolerance to the SQP progress (see above). When `false` the QPs always
    /// use `tol_feas`/`tol_gap_*`. Default `true`.
    pub adaptive_tolerance: bool,
    /// Clarabel `max_iter`. Default `100`.
    pub max_iter: u32,
    /// Clarabel `iterative_refinement_enable`. Default `true`.
    pub iterative_refinement_enable: bool,
    /// Clarabel `iterative_refinement_reltol`. Default `1e-12`.
    pub iterative_refinement_reltol: f64,
    /// Clarabel `iterative_refinement_abstol`. Default `1e-11`.
    pub iterative_refinement_abstol: f64,
    /// Clarabel `iterative_refinement_max_iter`. Default `10`.
    pub iterative_refinement_max_iter: u32,
    /// Clarabel `equilibrate_enable` (Ruiz scaling, computed when the QP solver is built and
    /// reused by later data updates). Default `true`.
    pub equilibrate_enable: bool,
    /// Clarabel `direct_solve_method` (`"qdldl"` or `"auto"`). Default `"qdldl"`.
    pub direct_solve_method: String,
    /// Print the QP solver's progress (Clarabel's `verbose`; one line per iteration of the
    /// banded solver). Default `false`.
    pub verbose: bool,
    /// Accept Clarabel's `AlmostSolved` (reduced accuracy) as a usable QP solution. Default `true`.
    pub accept_almost_solved: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            solver: QpSolver::Clarabel,
            tol_feas: 1e-6,
            tol_gap_abs: 1e-6,
            tol_gap_rel: 1e-6,
            tol_min: 1e-10,
            adaptive_tolerance: true,
            max_iter: 100,
            iterative_refinement_enable: true,
            iterative_refinement_reltol: 1e-12,
            iterative_refinement_abstol: 1e-11,
            iterative_refinement_max_iter: 10,
            equilibrate_enable: true,
            direct_solve_method: "qdldl".to_string(),
            verbose: false,
            accept_almost_solved: true,
        }
    }
}

/// Settings of [`SqpSolver`](super::SqpSolver).
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Maximum number of SQP iterations (accepted steps). Default `100`.
    pub max_iterations: usize,
    /// Budget of QP subproblems per solve (main, elastic and second-order-correction QPs).
    /// When it is used up the solve ends with [`SqpStatus::MaxIterations`](super::SqpStatus::MaxIterations)
    /// (an elastic penalty loop in progress takes its last step). Bounds the work on
    /// infeasible problems, whose elastic mode may need several QPs per iteration.
    /// Default `usize::MAX` (no budget).
    pub max_qp_solves: usize,
    /// Budget of elastic steps at the start of a solve: when the first this-many
    /// iterations all took their step from the elastic QP (the linearised constraints
    /// stayed infeasible each time), the solve ends with
    /// [`SqpStatus::MaxIterations`](super::SqpStatus::MaxIterations). A caller with a
    /// cheaper fallback (the NMPC's hold-back retry) gives up early on a problem that is
    /// probably infeasible; successful solves rarely start with several elastic steps.
    /// Default `usize::MAX` (no budget).
    pub max_leading_elastic_iterations: usize,
    /// Tolerance on the scaled stationarity residual `‖∇L‖∞ / s_d` (see module docs).
    /// Default `1e-8`.
    pub tol_stationarity: f64,
    /// Tolerance on the constraint violation `max(‖g‖∞, ‖max(h,0)‖∞)` (unscaled).
    /// Default `1e-8`.
    pub tol_feasibility: f64,
    /// Tolerance on the scaled complementarity `max |μᵢ hᵢ|, z(x - bound)` / `s_c`.
    /// Default `1e-8`.
    pub tol_complementarity: f64,
    /// Solution method. Default [`NlpMethod::Sqp`].
    pub method: NlpMethod,
    /// [`NlpMethod::InteriorPoint`] only: the solve also needs the duality gap, the total
    /// complementarity `Σ sᵢ zᵢ` over rows and bounds, at most this times `max(1, |f|)`.
    /// The per-row complementarity test leaves the objective up to the number of rows
    /// times `tol_complementarity` above the optimum, as every row of an interior point
    /// carries about the same product; this bounds the objective error itself. Default
    /// `1e-6`.
    pub tol_interior_point_gap: f64,
    /// [`NlpMethod::InteriorPoint`] only: a warm start (a solve given a dual guess) raises
    /// every row and bound multiplier to at least `μ₀ / slack`, `μ₀` the start's average
    /// complementarity `s z`, so that no product is below the mean the first directions aim
    /// at (the `interior_point` module docs). Made for the NMPC's shifted warm starts: on
    /// the scaling scenarios the median Newton iterations of the horizons the method solved
    /// alone fell from 20.5 to 14 at n = 10 and from 18 to 16 at n = 5 (`benches/scaling.py`
    /// prints them; `tests/simulation_cases.rs` checks n = 10 and, with this off, fails
    /// showing the 20.5). It is no general
    /// gain: a warm start at the solution of the same problem, or from the solution of an
    /// unrelated stage problem (`tests/sqp_banded_qp.rs`), takes more iterations with it, as
    /// the raised multipliers of inactive rows have to fall again. Default `false`.
    pub interior_point_centred_warm_start: bool,
    /// [`NlpMethod::InteriorPoint`] only: a solve that starts infeasible and has not halved
    /// its constraint violation after this many iterations ends with
    /// [`SqpStatus::NoFeasibilityProgress`](super::SqpStatus::NoFeasibilityProgress), for a
    /// caller with a better tool for such starts. Default
    /// `usize::MAX` (never).
    pub interior_point_stall_iterations: usize,
    /// Hessian source. Default [`HessianMode::Exact`].
    pub hessian: HessianMode,
    /// Convexify with `σ Jₐᵀ Jₐ` (equalities and predicted-active inequalities) before
    /// falling back to a diagonal shift. This leaves the QP step unchanged when the
    /// Lagrangian Hessian is positive definite on the constraints' null space (the usual
    /// case at a strict local minimum), so fast local convergence survives. It adds the
    /// pattern of `Jᵀ J` to the QP Hessian. Default `true`.
    pub augmented_convexification: bool,
    /// In [`HessianMode::GaussNewton`] without constraint curvature, pass `J_rᵀ J_r` to the
    /// QP as it is: it is positive semidefinite by construction, which Clarabel accepts,
    /// so the positive-definiteness test (one sparse factorisation per iteration) is
    /// skipped. A QP that turns out unbounded still gets a diagonal shift. Default `false`.
    pub trust_gauss_newton: bool,
    /// Largest `σ` tried for the augmented convexification, relative to the scale
    /// `max|H_ii| / max‖J_row‖²`. Default `1e4`.
    pub augmented_max_factor: f64,
    /// First diagonal shift `δ` tried when the Hessian must be convexified and no shift
    /// was needed at the previous iteration. Default `1e-4`.
    pub reg_first: f64,
    /// Smallest diagonal shift. Default `1e-20`.
    pub reg_min: f64,
    /// Largest diagonal shift before giving up with [`SqpStatus::QpFailed`](super::SqpStatus::QpFailed).
    /// Default `1e20`.
    pub reg_max: f64,
    /// Growth factor of `δ` while the shifted Hessian is not positive definite. Default `8`.
    pub reg_increase: f64,
    /// Factor applied to last iteration's `δ` for the first try. Default `1/3`.
    pub reg_decrease: f64,
    /// Initial l1 penalty parameter `ρ` of the merit function. Default `1.0`.
    pub penalty_init: f64,
    /// The penalty is kept at least `(1 + penalty_margin) ‖(λ, μ)‖∞ + penalty_margin`.
    /// Default `0.1`.
    pub penalty_margin: f64,
    /// Upper limit of the penalty (also the largest elastic penalty). Default `1e10`.
    pub penalty_max: f64,
    /// Armijo constant `η` of the merit decrease test. Default `1e-4`.
    pub armijo: f64,
    /// Backtracking: the new step is chosen by safeguarded quadratic interpolation inside
    /// `[backtrack_min, backtrack_max]` times the old one. Default `0.1`.
    pub backtrack_min: f64,
    /// See [`Self::backtrack_min`]. Default `0.5`.
    pub backtrack_max: f64,
    /// Smallest step size before [`SqpStatus::LineSearchFailed`](super::SqpStatus::LineSearchFailed). Default `1e-10`.
    pub min_step: f64,
    /// Try a second-order correction when the full step is rejected (Maratos effect).
    /// Default `true`.
    pub second_order_correction: bool,
    /// Nonmonotone line search memory `M`: a trial point is compared against the largest
    /// merit value of the last `M` accepted iterates (`1` = monotone). Default `4`.
    pub nonmonotone_memory: usize,
    /// First elastic penalty is `max(ρ, elastic_penalty_init * max(1, ‖∇f‖∞))`. Default `10`.
    pub elastic_penalty_init: f64,
    /// Factor by which the elastic penalty grows while the linearised infeasibility is not
    /// reduced enough. Default `10`.
    pub elastic_penalty_increase: f64,
    /// An infeasible point is declared [`SqpStatus::LocallyInfeasible`](super::SqpStatus::LocallyInfeasible)
    /// when the projected gradient of the l1 infeasibility (or its best linearised
    /// reduction, relative to the infeasibility) is below this. Default `1e-8`.
    pub tol_infeasibility_stationarity: f64,
    /// Settings of the Clarabel QP solver.
    pub qp: QpSettings,
    /// Record one [`IterationRecord`](super::IterationRecord) per iteration in the result
    /// (allocates). Default `false`.
    pub record_history: bool,
    /// Print one line per iteration to stderr. Default `false`.
    pub verbose: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            max_qp_solves: usize::MAX,
            max_leading_elastic_iterations: usize::MAX,
            tol_stationarity: 1e-8,
            tol_feasibility: 1e-8,
            tol_complementarity: 1e-8,
            method: NlpMethod::Sqp,
            tol_interior_point_gap: 1e-6,
            interior_point_centred_warm_start: false,
            interior_point_stall_iterations: usize::MAX,
            hessian: HessianMode::Exact,
            augmented_convexification: true,
            trust_gauss_newton: false,
            augmented_max_factor: 1e4,
            reg_first: 1e-4,
            reg_min: 1e-20,
            reg_max: 1e20,
            reg_increase: 8.0,
            reg_decrease: 1.0 / 3.0,
            penalty_init: 1.0,
            penalty_margin: 0.1,
            penalty_max: 1e10,
            armijo: 1e-4,
            backtrack_min: 0.1,
            backtrack_max: 0.5,
            min_step: 1e-10,
            second_order_correction: true,
            nonmonotone_memory: 4,
            elastic_penalty_init: 10.0,
            elastic_penalty_increase: 10.0,
            tol_infeasibility_stationarity: 1e-8,
            qp: QpSettings::default(),
            record_history: false,
            verbose: false,
        }
    }
}
