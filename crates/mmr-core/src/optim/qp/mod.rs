//! The QP subproblems: the Clarabel wrapper, and the dispatch to it or to the banded
//! solver ([`super::banded`]).
//!
//! Clarabel solves `min ½ yᵀPy + qᵀy  s.t.  A y + s = b, s ∈ K`. The SQP step QP in the
//! variable `d` has the rows (top to bottom)
//!
//! | rows | cone | meaning |
//! |---|---|---|
//! | equalities | zero | `J_g d = -g` (elastic: `J_g d - p + n = -g`) |
//! | fixed variables | zero | `d_j = 0` when `lower_j == upper_j` |
//! | inequalities | nonneg | `J_h d <= -h` (elastic: `J_h d - t <= -h`) |
//! | finite upper bounds | nonneg | `d_j <= upper_j - x_j` |
//! | finite lower bounds | nonneg | `-d_j <= x_j - lower_j` |
//! | elastic only | nonneg | `p, n, t >= 0` |
//!
//! The elastic QP adds `ρ (1ᵀp + 1ᵀn + 1ᵀt)` to the objective. The pattern of `P` and `A`
//! is fixed, so a built Clarabel solver is reused through `update_P/q/A/b` (presolve and
//! structural-zero dropping are off, which these updates require).

pub(crate) mod banded;
pub(crate) mod clarabel;

use self::banded::BandedQp;
use self::clarabel::ClarabelQp;
use super::band::bandwidth;
use super::problem::PatternEntry;
use super::settings::{QpSettings, QpSolver};
use super::sparse::CscPattern;
use super::status::SqpError;

/// Largest band matrix (`n x (bandwidth + 1)` entries, 400 MB) the banded QP solver builds.
const MAX_BAND_ENTRIES: usize = 50_000_000;

/// Magnitude from which a bound counts as infinite.
pub(crate) const INF_BOUND: f64 = 1e20;

/// Which variables carry which bound rows.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct BoundLayout {
    pub fixed: Vec<usize>,
    pub upper: Vec<usize>,
    pub lower: Vec<usize>,
}

impl BoundLayout {
    pub fn classify(lower: &[f64], upper: &[f64]) -> Self {
        let mut l = BoundLayout::default();
        for (j, (&lo, &up)) in lower.iter().zip(upper).enumerate() {
            if lo == up {
                l.fixed.push(j);
                continue;
            }
            if up < INF_BOUND {
                l.upper.push(j);
            }
            if lo > -INF_BOUND {
                l.lower.push(j);
            }
        }
        l
    }
}

/// What changed since the last QP solve (decides which `update_*` calls are made).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Changed {
    pub p: bool,
    pub a: bool,
    pub q: bool,
    pub b: bool,
}

impl Changed {
    pub const ALL: Changed = Changed {
        p: true,
        a: true,
        q: true,
        b: true,
    };
    pub const B: Changed = Changed {
        p: false,
        a: false,
        q: false,
        b: true,
    };
    pub const Q: Changed = Changed {
        p: false,
        a: false,
        q: true,
        b: false,
    };
}

/// Why a QP solve stopped: the status of either back-end (Clarabel's statuses map one to
/// one, [`clarabel`]; the banded solver reports the subset it can reach,
/// [`banded`]). Carried by [`SqpStatus::QpFailed`](crate::optim::SqpStatus::QpFailed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// The solver has not run (or no solver could be built).
    Unsolved,
    /// Solved to the requested tolerance.
    Solved,
    /// Solved to a reduced accuracy (relative `1e-6`).
    AlmostSolved,
    /// The QP is infeasible (certificate found): the linearised constraints are
    /// inconsistent.
    PrimalInfeasible,
    /// [`Self::PrimalInfeasible`] at reduced accuracy.
    AlmostPrimalInfeasible,
    /// The QP is unbounded below (its Hessian model is too flat).
    DualInfeasible,
    /// [`Self::DualInfeasible`] at reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit [`QpSettings::max_iter`] was reached.
    MaxIterations,
    /// Clarabel's time limit was reached.
    MaxTime,
    /// A factorisation or an iterate broke down numerically.
    NumericalError,
    /// Clarabel stopped for lack of progress.
    InsufficientProgress,
    /// Clarabel's user callback stopped it (not used by mmr).
    CallbackTerminated,
}

impl QpStatus {
    /// The status as written to files: snake case (`"solved"`, `"primal_infeasible"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            QpStatus::Unsolved => "unsolved",
            QpStatus::Solved => "solved",
            QpStatus::AlmostSolved => "almost_solved",
            QpStatus::PrimalInfeasible => "primal_infeasible",
            QpStatus::AlmostPrimalInfeasible => "almost_primal_infeasible",
            QpStatus::DualInfeasible => "dual_infeasible",
            QpStatus::AlmostDualInfeasible => "almost_dual_infeasible",
            QpStatus::MaxIterations => "max_iterations",
            QpStatus::MaxTime => "max_time",
            QpStatus::NumericalError => "numerical_error",
            QpStatus::InsufficientProgress => "insufficient_progress",
            QpStatus::CallbackTerminated => "callback_terminated",
        }
    }
}

/// Outcome of one QP solve.
#[derive(Clone, Copy, Debug)]
pub(crate) struct QpOutcome {
    pub status: QpStatus,
    pub iterations: u32,
    pub rebuilds: usize,
}

/// The step QP, solved by Clarabel or by the banded interior-point method
/// ([`QpSolver`](super::QpSolver)).
pub(crate) enum QpSubproblem {
    Clarabel(Box<ClarabelQp>),
    Banded(Box<BandedQp>),
}

impl QpSubproblem {
    /// Builds the QP for the chosen solver. The banded solver needs a problem without
    /// equality constraints.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        solver: QpSolver,
        n: usize,
        meq: usize,
        mineq: usize,
        layout: &BoundLayout,
        jg_pattern: &[PatternEntry],
        jh_pattern: &[PatternEntry],
        hess_pattern: &CscPattern,
        band_pos: &[usize],
        elastic: bool,
    ) -> Result<Self, SqpError> {
        match solver {
            QpSolver::Clarabel => Ok(Self::Clarabel(Box::new(ClarabelQp::new(
                n,
                meq,
                mineq,
                layout,
                jg_pattern,
                jh_pattern,
                hess_pattern,
                elastic,
            )))),
            QpSolver::Banded => {
                if meq > 0 {
                    return Err(SqpError::InvalidSettings {
                        name: "qp.solver",
                        reason: "the banded QP solver handles inequality constraints only; use QpSolver::Clarabel",
                    });
                }
                let bw =
                    bandwidth(jh_pattern, mineq, hess_pattern, band_pos).min(n.saturating_sub(1));
                if n.saturating_mul(bw + 1) > MAX_BAND_ENTRIES {
                    return Err(SqpError::InvalidSettings {
                        name: "qp.solver",
                        reason: "the banded QP solver's band matrix (variables x bandwidth) would exceed 5e7 entries: order the variables stage by stage (NlpProblem::elimination_order) or use QpSolver::Clarabel",
                    });
                }
                Ok(Self::Banded(Box::new(BandedQp::new(
                    n,
                    mineq,
                    layout,
                    jh_pattern,
                    hess_pattern,
                    band_pos,
                    bw,
                    elastic,
                ))))
            }
        }
    }

    pub fn set_hessian(&mut self, values: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_hessian(values),
            Self::Banded(q) => q.set_hessian(values),
        }
    }

    pub fn set_jacobians(&mut self, jg_vals: &[f64], jh_vals: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_jacobians(jg_vals, jh_vals),
            Self::Banded(q) => q.set_jacobian(jh_vals),
        }
    }

    pub fn set_q(&mut self, grad: &[f64], rho: f64) {
        match self {
            Self::Clarabel(q) => q.set_q(grad, rho),
            Self::Banded(q) => q.set_q(grad, rho),
        }
    }

    pub fn set_b(&mut self, g: &[f64], h: &[f64], x: &[f64], lower: &[f64], upper: &[f64]) {
        match self {
            Self::Clarabel(q) => q.set_b(g, h, x, lower, upper),
            Self::Banded(q) => q.set_b(h, x, lower, upper),
        }
    }

    pub fn solve(
        &mut self,
        settings: &QpSettings,
        changed: Changed,
        tol: f64,
    ) -> Result<QpOutcome, SqpError> {
        match self {
            Self::Clarabel(q) => q.solve(settings, changed, tol),
            Self::Banded(q) => Ok(q.solve(settings, tol)),
        }
    }

    /// The step `d` of the last solution (length `n`).
    pub fn step(&self) -> &[f64] {
        match self {
            Self::Clarabel(q) => {
                let y = q.y();
                &y[..q.n.min(y.len())]
            }
            Self::Banded(q) => q.step(),
        }
    }

    /// Multiplier guess `(μ, z_lower, z_upper)` for the next solves, used by the banded
    /// solver's start point (Clarabel, a homogeneous embedding, takes no warm start).
    pub fn set_dual_hint(&mut self, hint: Option<(&[f64], &[f64], &[f64])>) {
        if let Self::Banded(q) = self {
            q.set_dual_hint(hint);
        }
    }

    pub fn slack_sum(&self) -> f64 {
        match self {
            Self::Clarabel(q) => q.slack_sum(),
            Self::Banded(q) => q.slack_sum(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn extract(
        &self,
        d: &mut [f64],
        lam: &mut [f64],
        mu: &mut [f64],
        slack: &mut [f64],
        zl: &mut [f64],
        zu: &mut [f64],
    ) {
        match self {
            Self::Clarabel(q) => q.extract(d, lam, mu, slack, zl, zu),
            Self::Banded(q) => q.extract(d, mu, slack, zl, zu),
        }
    }
}
