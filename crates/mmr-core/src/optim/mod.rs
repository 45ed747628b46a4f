//! The optimisation layer: smooth nonlinear programs and the solvers both planners use
//! (the global plan's formation poses and the online planner's horizons).
//!
//! One module per concept:
//! - [`NlpProblem`] (`problem`): the problem as values, gradient, sparse Jacobians and
//!   the sparse Hessian of the Lagrangian on fixed coordinate patterns;
//! - [`sqp`]: sequential quadratic programming, a QP per iteration ([`SqpSolver`]);
//! - [`interior_point`]: a primal-dual interior-point method on the NLP itself, one
//!   Newton step per banded factorisation ([`InteriorPointSolver`]; an [`SqpSolver`] with
//!   [`NlpMethod::InteriorPoint`] hands its solves to one);
//! - `nlp`: what both methods share (patterns, iterate, derivatives, input checks, the
//!   scaled KKT residuals);
//! - [`qp`]: the QP back-ends of the SQP, [Clarabel](clarabel) (`qp::clarabel`) and the
//!   banded interior-point QP solver (`qp::banded`), with their own [`QpStatus`];
//! - [`band`]: the band Cholesky factorisation both interior-point methods run on;
//! - the Hessian model and its convexification (`hessian`), the l1 merit function
//!   (`merit`), sparse patterns (`sparse`), a finite-difference check of a problem's
//!   derivatives ([`check_derivatives`]).
//!
//! # Problem
//! ```text
//!   min f(x)  s.t.  g(x) = 0,  h(x) <= 0,  lower <= x <= upper
//! ```
//! described by an [`NlpProblem`]. [`HessianMode`] selects the exact Hessian,
//! Gauss-Newton (`J_rᵀJ_r` of least-squares residuals, optionally plus constraint
//! curvature) or dense damped BFGS. [`SqpSettings::method`] selects the method that
//! [`SqpSolver`] runs: the SQP or the interior-point method.
//!
//! # Counters
//! A solve ([`SqpResult`]) counts, each under its own name: `sqp_iterations` (accepted
//! SQP steps), `newton_iterations` (interior-point Newton steps), `qp_solves` (QP
//! subproblems), `qp_iterations` (interior-point iterations inside those QPs, Clarabel's
//! or the banded solver's) and `factorisations` (`newton_iterations + qp_iterations`:
//! every one of them factorises a linear system, the banded normal equations or
//! Clarabel's KKT matrix, which is what a solve's time is made of). The online planner
//! reports the same names per horizon ([`crate::nmpc::HorizonSolution`]) and `mmr run`
//! writes them to run.json.
//!
//! # Example
//! ```
//! use mmr_core::optim::{NlpProblem, PatternEntry, SqpSettings, SqpSolver, SqpStatus};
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

pub mod band;
mod derivative_check;
mod hessian;
pub mod interior_point;
mod merit;
mod nlp;
mod problem;
pub mod qp;
mod settings;
mod sparse;
pub mod sqp;
mod status;

pub use derivative_check::{
    check_derivatives, DerivativeCheckSettings, DerivativeReport, MatrixCheck,
};
pub use interior_point::InteriorPointSolver;
pub use problem::{NlpProblem, PatternEntry};
pub use qp::QpStatus;
pub use settings::{HessianMode, NlpMethod, QpSettings, QpSolver, SqpSettings};
pub use sqp::SqpSolver;
pub use status::{IterationRecord, KktResiduals, Multipliers, SqpError, SqpResult, SqpStatus};
