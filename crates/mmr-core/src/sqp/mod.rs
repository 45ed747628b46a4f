//! Sparse SQP (sequential quadratic programming) solver for smooth nonlinear programs,
//! with convex QP subproblems solved by [Clarabel](clarabel) or, for problems without
//! equality constraints whose rows couple only nearby variables (receding-horizon
//! problems ordered stage by stage), by the banded interior-point method of this module
//! ([`QpSolver`]).
//!
//! # Problem
//! ```text
//!   min f(x)  s.t.  g(x) = 0,  h(x) <= 0,  lower <= x <= upper
//! ```
//! described by an [`NlpProblem`]: values, gradient, sparse Jacobians and the sparse
//! Hessian of the Lagrangian `L = σf + λᵀg + μᵀh` on fixed coordinate patterns declared
//! once. [`HessianMode`] selects the exact Hessian, Gauss-Newton (`J_rᵀJ_r` of
//! least-squares residuals, optionally plus constraint curvature) or dense damped BFGS.
//!
//! # Iteration
//! At the iterate `x` with multipliers `(λ, μ, z)` the step `d` solves the convex QP
//! ```text
//!   min ½ dᵀB d + ∇fᵀd  s.t.  g + J_g d = 0,  h + J_h d <= 0,  lower - x <= d <= upper - x
//! ```
//! (bounds are QP rows; only finite bounds get rows; `lower == upper` fixes a variable by a
//! zero-cone row). The QP multipliers become the new multipliers. The QP data live on one
//! fixed CSC pattern; the Clarabel solver is built once and later only receives
//! `update_P/q/A/b` (presolve and zero dropping are off). It is rebuilt only if the bound
//! structure or the QP settings change, or once after a numerical failure (fresh scaling).
//!
//! ## Convexification of `B`
//! Clarabel needs `B ⪰ 0`. Starting from `H` (exact/GN/BFGS), the solver tries, until a
//! sparse `LDLᵀ` factorisation (QDLDL, symbolic analysis once) shows `n` positive pivots:
//! 1. `B = H`;
//! 2. `B = H + σ Jₐᵀ Jₐ` for `σ = σ₀, 100σ₀, …` up to
//!    [`SqpSettings::augmented_max_factor`]`·σ₀`, where `Jₐ` stacks the equality rows and
//!    the predicted-active inequality rows (`μᵢ > 0` or `hᵢ >= -1e-6`). On the
//!    linearised active constraints `½σ dᵀJₐᵀJₐd = ½σ‖cₐ‖²` is constant, so the QP step
//!    is unchanged whenever `H` is positive definite on their null space (second-order
//!    sufficiency) and fast local convergence is kept;
//! 3. `B = H + σ Jₐᵀ Jₐ + δI` with an IPOPT-like `δ` sequence (first `reg_first`, or the
//!    last `δ` times `reg_decrease`, then times `reg_increase`).
//!
//! ## Globalisation
//! The merit function is the l1 exact penalty `φ(x; ρ) = f + ρ(‖g‖₁ + ‖max(h,0)‖₁)`.
//! The penalty grows to `(1 + margin)‖(λ_QP, μ_QP)‖∞ + margin` when it is smaller (it never
//! decreases within a solve), which makes the QP step a descent direction with directional
//! derivative `D = ∇fᵀd - ρ(‖g‖₁ + ‖h⁺‖₁) < 0`. A step `α` is accepted when
//! `φ(x + αd) <= φ_ref + η α D` (Armijo), where `φ_ref` is the largest merit value of the
//! last [`SqpSettings::nonmonotone_memory`] iterates (nonmonotone line search; `1` is the
//! classical monotone rule). When the full step is rejected, a **second-order correction**
//! re-solves the QP with the same matrices and the constraint constants `c(x+d) - J d`
//! (only `b` changes) and accepts `x + d_soc` if it passes the same test. This removes
//! the Maratos effect, so full steps (`α = 1`) and superlinear convergence are obtained
//! near the solution instead of tiny steps. Otherwise the step is backtracked by
//! safeguarded quadratic interpolation. Trial points where a callback returns a
//! non-finite value are treated as having infinite merit.
//!
//! ## Elastic mode and local infeasibility
//! If the QP solver reports the QP primal infeasible (inconsistent linearisation), or ends
//! at its iteration limit (an infeasible QP need not produce a certificate), the elastic
//! QP is solved instead:
//! ```text
//!   min ½ dᵀB d + ∇fᵀd + ρₑ(1ᵀp + 1ᵀn + 1ᵀt)
//!   s.t. g + J_g d = p - n,  h + J_h d <= t,  p, n, t >= 0,  bounds on d
//! ```
//! which is always feasible and is the QP model of the l1 merit function; it returns the
//! least-infeasible step. `ρₑ` starts at `max(ρ, elastic_penalty_init·max(1, ‖∇f‖∞))` and
//! grows by `elastic_penalty_increase` until the linearised infeasibility falls by 10 %
//! (or `penalty_max` is reached); the merit penalty then becomes `ρₑ`. If even at
//! `penalty_max` the linearised infeasibility cannot be reduced, or whenever an infeasible
//! iterate has a vanishing projected gradient of the l1 infeasibility
//! (below [`SqpSettings::tol_infeasibility_stationarity`]), the solve stops with
//! [`SqpStatus::LocallyInfeasible`].
//!
//! ## QP solvers
//! [`QpSettings::solver`] chooses the QP solver. [`QpSolver::Clarabel`] (default) solves
//! every QP above. [`QpSolver::Banded`] is a Mehrotra predictor-corrector interior-point
//! method on the normal equations `H + Jᵀ D J` (slacks, multipliers and elastic
//! variables eliminated row by row), factorised by a band Cholesky restricted to the
//! matrix envelope: `O(n b²)` per iteration for half-bandwidth `b`, the cost of a Riccati
//! recursion on a stage-wise problem. It detects an infeasible QP by a Farkas certificate
//! and reports `AlmostSolved` when round-off in the
//! normal equations stops it short of a very tight tolerance. It rejects equality
//! constraints with [`SqpError::InvalidSettings`] naming `qp.solver`.
//!
//! ## Interior-point method
//! [`SqpSettings::method`] = [`NlpMethod::InteriorPoint`] solves the same problems
//! (inequalities and bounds, no equalities) by a primal-dual interior-point method on the
//! NLP itself: one Mehrotra predictor-corrector Newton step of the barrier KKT conditions
//! per iteration on the banded solver's normal equations (so it needs
//! [`QpSolver::Banded`]), the linearisation renewed at every factorisation, and a line
//! search on a barrier l1 merit function with one penalty weight per row. Its iterations
//! cost one factorisation each, where an SQP iteration costs a QP of several; it returns
//! the same [`SqpResult`] (`iterations` and `qp_iterations` both count Newton
//! iterations). The `interior_point` module of the solver documents the method.
//!
//! ## Termination (IPOPT-like scaling)
//! With `s_max = 100`, `s_d = max(s_max, (‖λ‖₁+‖μ‖₁+‖z_l‖₁+‖z_u‖₁)/(m_eq+m_in+2n))/s_max` and
//! `s_c = max(s_max, (‖μ‖₁+‖z_l‖₁+‖z_u‖₁)/(m_in+2n))/s_max`, the solve has
//! [`SqpStatus::Converged`] when
//! - `‖∇f + J_gᵀλ + J_hᵀμ - z_l + z_u‖∞ / s_d <= tol_stationarity`,
//! - `max(‖g‖∞, ‖max(h,0)‖∞) <= tol_feasibility` (bounds hold by construction),
//! - `max(|μᵢhᵢ|, z_l(x-l), z_u(u-x)) / s_c <= tol_complementarity`.
//!
//! The start point (and, with [`SqpSolver::solve_warm`], the dual guess) is tested first,
//! so a warm start at an optimum costs 0 iterations. Non-convergence is reported through
//! [`SqpStatus`]; bad input through [`SqpError`].
//!
//! # Example
//! ```
//! use mmr_core::sqp::{NlpProblem, PatternEntry, SqpSettings, SqpSolver, SqpStatus};
//!
//! /// min (x0 - 1)² + (x1 - 2)²  s.t.  x0 + x1 = 1
//! struct P;
//! impl NlpProblem for P {
//!     fn num_variables(&self) -> usize { 2 }
//!     fn num_equalities(&self) -> usize { 1 }
//!     fn objective(&self, x: &[f64]) -> f64 { (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) }
//!     fn gradient(&self, x: &[f64], g: &mut [f64]) { g[0] = 2.0 * (x[0] - 1.0); g[1] = 2.0 * (x[1] - 2.0); }
//!     fn equalities(&self, x: &[f64], c: &mut [f64]) { c[0] = x[0] + x[1] - 1.0; }
//!     fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> { vec![(0, 0), (0, 1)] }
//!     fn equality_jacobian_values(&self, _x: &[f64], v: &mut [f64]) { v[0] = 1.0; v[1] = 1.0; }
//!     fn hessian_pattern(&self) -> Vec<PatternEntry> { vec![(0, 0), (1, 1)] }
//!     fn hessian_values(&self, _x: &[f64], s: f64, _l: &[f64], _m: &[f64], v: &mut [f64]) { v[0] = 2.0 * s; v[1] = 2.0 * s; }
//! }
//! let mut solver = SqpSolver::new(&P, SqpSettings::default()).unwrap();
//! let res = solver.solve(&P, &[0.0, 0.0]).unwrap();
//! assert_eq!(res.status, SqpStatus::Converged);
//! assert!((res.x[0] - 0.0).abs() < 1e-6 && (res.x[1] - 1.0).abs() < 1e-6);
//! ```

mod banded;
mod derivative_check;
mod hessian;
mod merit;
mod problem;
mod qp;
mod settings;
mod solver;
mod sparse;
mod status;

pub use derivative_check::{
    check_derivatives, DerivativeCheckSettings, DerivativeReport, MatrixCheck,
};
pub use problem::{NlpProblem, PatternEntry};
pub use settings::{HessianMode, NlpMethod, QpSettings, QpSolver, SqpSettings};
pub use solver::SqpSolver;
pub use status::{IterationRecord, KktResiduals, Multipliers, SqpError, SqpResult, SqpStatus};

/// Re-export of Clarabel's QP status, carried by [`SqpStatus::QpFailed`].
pub use clarabel::solver::SolverStatus as QpStatus;
