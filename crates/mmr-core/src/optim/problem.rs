//! The nonlinear-program interface that [`SqpSolver`](super::SqpSolver) solves.

/// One structurally nonzero entry of a sparse matrix, as `(row, col)` (zero based).
///
/// Patterns are plain coordinate (triplet/COO) lists. Values are later written into a
/// slice whose `k`-th element belongs to the `k`-th pattern entry. Repeated entries are
/// allowed and their values are summed.
pub type PatternEntry = (usize, usize);

/// A smooth nonlinear program
///
/// ```text
///   minimise    f(x)
///   subject to  g(x)  = 0          (num_equalities rows)
///               h(x) <= 0          (num_inequalities rows)
///               lower <= x <= upper
/// ```
///
/// The solver calls the `*_pattern` methods **once**, when an
/// [`SqpSolver`](super::SqpSolver) is created, and afterwards only asks for values in pattern
/// order. A problem whose pattern changes needs a new solver; a problem whose *data*
/// changes (a shifted NMPC reference, new obstacles with the same structure) can be
/// solved again with the same solver.
///
/// Sign convention of the multipliers: the Lagrangian is
/// `L(x, λ, μ) = σ f(x) + λᵀ g(x) + μᵀ h(x)` with `μ >= 0`, and stationarity reads
/// `∇f + J_gᵀ λ + J_hᵀ μ - z_lower + z_upper = 0` with bound multipliers
/// `z_lower, z_upper >= 0`.
///
/// Value callbacks receive output slices that the solver has zero-filled; they must write
/// finite numbers. A non-finite value at an accepted iterate is reported as
/// [`SqpError::NonFiniteEvaluation`](super::SqpError::NonFiniteEvaluation); at a trial point
/// of the line search it only makes the solver shorten the step.
///
/// Only `num_variables`, `objective` and `gradient` are mandatory; everything else has a
/// default describing "no constraints / no bounds / no Hessian entries".
pub trait NlpProblem {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;

    /// Number of equality constraints `g(x) = 0`.
    fn num_equalities(&self) -> usize {
        0
    }

    /// Number of inequality constraints `h(x) <= 0`.
    fn num_inequalities(&self) -> usize {
        0
    }

    /// Writes the variable bounds. Use `f64::NEG_INFINITY` / `f64::INFINITY` (or any
    /// magnitude `>= 1e20`) for a missing bound; `lower[i] == upper[i]` fixes a variable.
    /// Read at the start of every solve, so bounds may change between solves.
    /// The default leaves every variable free.
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }

    /// Objective value `f(x)`.
    fn objective(&self, x: &[f64]) -> f64;

    /// Objective gradient `∇f(x)` (dense, length `n`).
    fn gradient(&self, x: &[f64], grad: &mut [f64]);

    /// Equality constraint values `g(x)` (length `num_equalities`).
    fn equalities(&self, _x: &[f64], _g: &mut [f64]) {}

    /// Inequality constraint values `h(x)` (length `num_inequalities`); feasible means `<= 0`.
    fn inequalities(&self, _x: &[f64], _h: &mut [f64]) {}

    /// Pattern of the equality Jacobian `∂g/∂x` (`row < num_equalities`, `col < n`).
    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        Vec::new()
    }

    /// Values of the equality Jacobian in the order of [`Self::equality_jacobian_pattern`].
    fn equality_jacobian_values(&self, _x: &[f64], _values: &mut [f64]) {}

    /// Pattern of the inequality Jacobian `∂h/∂x` (`row < num_inequalities`, `col < n`).
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        Vec::new()
    }

    /// Values of the inequality Jacobian in the order of [`Self::inequality_jacobian_pattern`].
    fn inequality_jacobian_values(&self, _x: &[f64], _values: &mut [f64]) {}

    /// Pattern of the Hessian of the Lagrangian. Give each off-diagonal pair once, in either
    /// triangle (`(i, j)` and `(j, i)` address the same symmetric entry and would be summed).
    /// Required for [`HessianMode::Exact`](super::HessianMode::Exact) and for Gauss-Newton with
    /// constraint curvature.
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        Vec::new()
    }

    /// Values of `∇²ₓₓ [σ f(x) + λᵀ g(x) + μᵀ h(x)]` (`σ = obj_factor`) in the order of
    /// [`Self::hessian_pattern`]. `lambda` has length `num_equalities`, `mu` length
    /// `num_inequalities`.
    fn hessian_values(
        &self,
        _x: &[f64],
        _obj_factor: f64,
        _lambda: &[f64],
        _mu: &[f64],
        _values: &mut [f64],
    ) {
    }

    /// Number of least-squares residuals `r(x)` (Gauss-Newton mode only).
    ///
    /// In [`HessianMode::GaussNewton`](super::HessianMode::GaussNewton) the solver still uses
    /// [`Self::objective`] and [`Self::gradient`] as given (they should equal
    /// `0.5 ||r(x)||²`, plus optionally terms whose curvature you accept to drop, e.g. linear
    /// ones); only the Hessian is replaced by `J_rᵀ J_r`.
    fn num_residuals(&self) -> usize {
        0
    }

    /// Residual values `r(x)` (length `num_residuals`). Only used by the derivative checker
    /// and for reporting; the Gauss-Newton Hessian needs only the Jacobian.
    fn residuals(&self, _x: &[f64], _r: &mut [f64]) {}

    /// Pattern of the residual Jacobian `∂r/∂x`.
    fn residual_jacobian_pattern(&self) -> Vec<PatternEntry> {
        Vec::new()
    }

    /// Values of the residual Jacobian in the order of [`Self::residual_jacobian_pattern`].
    fn residual_jacobian_values(&self, _x: &[f64], _values: &mut [f64]) {}

    /// Preferred elimination order of the variables for the banded QP solver
    /// ([`QpSolver::Banded`](super::QpSolver::Banded)): entry `i` is the variable placed in
    /// row `i` of its band matrix. The order changes only the cost of the factorisation
    /// (the envelope of the band), never the solution. `None`, the default, keeps the
    /// variables' own order; a stage-wise problem does best with each stage's
    /// variables kept together, those shared with the next stage last.
    fn elimination_order(&self) -> Option<Vec<usize>> {
        None
    }
}
