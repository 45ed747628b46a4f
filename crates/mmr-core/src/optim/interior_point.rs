//! A primal-dual interior-point method on the NLP itself ([`NlpMethod::InteriorPoint`](crate::optim::NlpMethod::InteriorPoint)).
//!
//! The SQP solves a QP per iteration, each by several interior-point iterations (one
//! banded factorisation each). This method takes one Newton step of the barrier KKT
//! conditions of the *nonlinear* problem per factorisation instead, as IPOPT does:
//!
//! ```text
//!   min f(x)  s.t.  h(x) + s = 0,  s >= 0,  lower <= x <= upper
//! ```
//!
//! At the iterate `(x, s, z, z_l, z_u)` the derivatives are evaluated, the QP data of the
//! banded solver are loaded with the step `d = 0` and the NLP's own slacks and
//! multipliers, and one Mehrotra predictor-corrector direction is computed on the same
//! normal equations `B + J_hᵀ S⁻¹Z J_h + bound terms` the banded QP solver factorises
//! (`B` the SQP's convexified Hessian model, Gauss-Newton for the NMPC). So the cost of an
//! iteration is one banded factorisation plus one derivative evaluation, and the
//! linearisation is renewed at every factorisation.
//!
//! # Globalisation
//! A backtracking line search on the barrier merit function with one l1 penalty weight
//! per row,
//!
//! ```text
//!   φ(x, s) = f(x) - μₜ (Σ ln sᵢ + Σ ln(uⱼ - xⱼ) + Σ ln(xⱼ - lⱼ)) + Σ νᵢ |hᵢ(x) + sᵢ|
//! ```
//!
//! with the direction's complementarity target `μₜ = σ μ`. The weights follow Powell's
//! rule, `νᵢ = max(1.1 |zᵢ + Δzᵢ|, (ν_old,i + 1.1 |zᵢ + Δzᵢ|) / 2)`: each is above its new
//! multiplier, which makes the direction a descent direction, and an inactive row (a tiny
//! multiplier) barely counts. With a single weight `ν >= ‖z + Δz‖∞` instead, the
//! curvature of the thousands of inactive rows of an NMPC horizon made `‖h + s‖₁` grow
//! quadratically along every step: the line search cut the steps to 1/64 and case 1's
//! second horizon ran out of iterations (measured while building the method; no
//! committed code reproduces it). The primal step starts at the largest size that
//! keeps every slack above `1 - τ` of its value (`τ = max(0.99, 1 - μ)`, fraction to the
//! boundary) and halves until `φ(α) <= φ(0) + η α D` (Armijo with
//! [`SqpSettings::armijo`](crate::optim::SqpSettings::armijo)). When the corrected Mehrotra
//! direction is not a descent direction of `φ`, the pure Newton direction of the barrier
//! problem with parameter `μₜ` (which is, for a positive semidefinite `B`) replaces it; the
//! factorisation is reused. The multipliers take the dual fraction-to-boundary step. After
//! a step a slack below `-hᵢ(x)` is raised to it (the merit can only fall). The bound
//! multipliers of fixed variables (`lower == upper`, no barrier term) are the values that
//! close stationarity, as for the SQP's QP solutions.
//!
//! # Start and termination
//! The start point is projected into the bounds and pushed inside them by
//! `min(1e-3 max(1, |bound|), (u - l) / 3)`; the slacks start at `max(-h(x), 1e-2)` (the
//! warm-start margin of the banded QP solver) and the multipliers at the dual guess (or
//! 1), at least `min(1e-2, 1e-5 / slack)`: a row or bound far from active starts near the
//! complementarity `1e-5`, so the duality gap of a warm start is small. With
//! [`SqpSettings::interior_point_centred_warm_start`](crate::optim::SqpSettings::interior_point_centred_warm_start)
//! a warm start (a dual guess) is then centred: every multiplier is raised to at least
//! `μ₀ / slack`, `μ₀` the start's average complementarity. A shifted NMPC warm start holds
//! a few rows whose multiplier of the previous plan meets a large slack (the held tail, a
//! moved obstacle), with products up to 1e3 among thousands near 1e-5; Mehrotra's first
//! directions aim every product at a fraction of their mean, and the steps towards it were
//! cut to 1e-4 by the fraction to the boundary (seen with `SqpSettings::verbose` in a
//! development build; no scenario setting prints it). Centred, the first steps are long
//! (the iteration counts are at the setting). The solve ends
//! [`SqpStatus::Converged`](crate::optim::SqpStatus::Converged) on the SQP's scaled KKT test
//! (module docs of [`crate::optim`]), evaluated with the row multipliers `z`, so a converged
//! point is a KKT point of the NLP whatever its slacks, once also the duality gap
//! `Σ sᵢ zᵢ` (rows and bounds) is at most
//! [`SqpSettings::tol_interior_point_gap`](crate::optim::SqpSettings::tol_interior_point_gap)
//! `· max(1, |f|)`. `LineSearchFailed` reports a step below `SqpSettings::min_step`,
//! `LocallyInfeasible` row multipliers above `1e10` at an infeasible point (the signature
//! of an empty feasible set), `NoFeasibilityProgress` an infeasible start whose violation
//! has not halved after `SqpSettings::interior_point_stall_iterations` iterations, and
//! `MaxIterations` more than `SqpSettings::max_iterations` Newton iterations.
//!
//! The slack, weight and direction vectors are allocated once, with the solver; a solve
//! does not allocate beyond its result.

use std::time::Instant;

use super::nlp::{converged, eval_functions, Nlp};
use super::sqp::validate_settings;
use crate::optim::merit::max_violation;
use crate::optim::problem::NlpProblem;
use crate::optim::qp::{QpStatus, QpSubproblem, INF_BOUND};
use crate::optim::settings::{HessianMode, NlpMethod, QpSolver, SqpSettings};
use crate::optim::sparse::norm_inf;
use crate::optim::status::{
    IterationRecord, KktResiduals, Multipliers, SqpError, SqpResult, SqpStatus,
};

/// Smallest start slack and multiplier (the banded QP solver's warm-start margin).
const START_MARGIN: f64 = 1e-2;
/// Complementarity `s z` a start gives the rows and bounds far from active (`mmr run` on
/// the open-floor scenarios: median Newton iterations per horizon 9
/// with a fixed floor of `START_MARGIN` on the multipliers, and 3 to 4 with this; 1e-4
/// and 1e-6 cost more iterations in the case-1 map in scratch runs).
const START_PRODUCT: f64 = 1e-5;
/// Relative push of a start point into its bounds.
const BOUND_PUSH: f64 = 1e-3;
/// Row multipliers beyond this at an infeasible point: the feasible set is empty.
const DIVERGED_MULTIPLIER: f64 = 1e10;

/// The row vectors of the interior-point iteration (length `num_inequalities`), allocated
/// once with the solver.
pub(crate) struct Workspace {
    slack: Vec<f64>,
    trial_slack: Vec<f64>,
    ds: Vec<f64>,
    weights: Vec<f64>,
    previous_weights: Vec<f64>,
}

impl Workspace {
    pub(crate) fn new(m: usize) -> Self {
        let z = || vec![0.0; m];
        Self {
            slack: z(),
            trial_slack: z(),
            ds: z(),
            weights: z(),
            previous_weights: z(),
        }
    }
}

/// The primal-dual interior-point method on the NLP (module docs).
///
/// Create it once per problem shape with [`InteriorPointSolver::new`]; the buffers and
/// the banded normal-equation solver are kept and reused by later solves. The settings
/// are [`SqpSettings`]: the tolerances, the Hessian model, `max_iterations` (Newton
/// iterations), `armijo`, `min_step`, `penalty_max`, the `interior_point_*` fields and
/// `qp` (which must select [`QpSolver::Banded`]); the SQP's own fields do not apply.
pub struct InteriorPointSolver {
    settings: SqpSettings,
    nlp: Nlp,
    work: Workspace,
}

/// Checks that the settings allow the interior-point method: the banded QP solver's
/// normal equations and a Hessian without BFGS updates.
pub(crate) fn validate(s: &SqpSettings) -> Result<(), SqpError> {
    if s.qp.solver != QpSolver::Banded {
        return Err(SqpError::InvalidSettings {
            name: "method",
            reason: "the interior-point method runs on the banded solver's normal equations: set qp.solver = QpSolver::Banded",
        });
    }
    if s.hessian == HessianMode::DampedBfgs {
        return Err(SqpError::InvalidSettings {
            name: "method",
            reason: "the interior-point method needs HessianMode::Exact or HessianMode::GaussNewton (no BFGS updates)",
        });
    }
    Ok(())
}

impl InteriorPointSolver {
    /// Reads the problem's dimensions and sparsity patterns, validates them and the
    /// settings and allocates the workspace.
    pub fn new<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: SqpSettings,
    ) -> Result<Self, SqpError> {
        validate_settings(&settings)?;
        let nlp = Nlp::new(problem, &settings)?;
        let work = Workspace::new(nlp.mineq);
        Ok(Self {
            settings,
            nlp,
            work,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Mutable settings (the Hessian mode shapes the workspace: changing it has no effect).
    pub fn settings_mut(&mut self) -> &mut SqpSettings {
        &mut self.settings
    }

    /// Solves from the primal start `x0` (projected into the bounds).
    pub fn solve<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
    ) -> Result<SqpResult, SqpError> {
        self.solve_from(problem, x0, None)
    }

    /// Solves from `x0` and a dual guess (the multipliers of the previous NMPC solve,
    /// shifted); without a guess the multipliers start at 1 (module docs).
    pub fn solve_from<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
    ) -> Result<SqpResult, SqpError> {
        let t0 = Instant::now();
        validate_settings(&self.settings)?;
        self.nlp.check_input(problem, x0, duals)?;
        validate(&self.settings)?;
        Run {
            settings: &self.settings,
            nlp: &mut self.nlp,
            work: &mut self.work,
        }
        .solve_checked(problem, x0, duals, t0)
    }
}

/// One solve: the settings, the shared state of the problem and the row vectors. The
/// [`InteriorPointSolver`] runs it on its own state, an
/// [`SqpSolver`](super::SqpSolver) with `method: InteriorPoint` on the state it shares
/// with its SQP iterations (one workspace for both methods).
pub(crate) struct Run<'a> {
    pub(crate) settings: &'a SqpSettings,
    pub(crate) nlp: &'a mut Nlp,
    pub(crate) work: &'a mut Workspace,
}

impl Run<'_> {
    /// The interior-point iteration (module docs). Inputs are checked and the bounds read.
    pub(crate) fn solve_checked<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
        t0: Instant,
    ) -> Result<SqpResult, SqpError> {
        let s = self.settings.clone();
        self.nlp.prepare_qp(&s)?;
        self.nlp.hess.reset();
        let (n, m) = (self.nlp.n, self.nlp.mineq);
        // start point strictly inside the bounds
        for j in 0..n {
            let (lo, up) = (self.nlp.lower[j], self.nlp.upper[j]);
            let mut v = x0[j].clamp(lo, up);
            if lo < up {
                let room = if lo > -INF_BOUND && up < INF_BOUND {
                    (up - lo) / 3.0
                } else {
                    f64::INFINITY
                };
                if lo > -INF_BOUND {
                    v = v.max(lo + (BOUND_PUSH * lo.abs().max(1.0)).min(room));
                }
                if up < INF_BOUND {
                    v = v.min(up - (BOUND_PUSH * up.abs().max(1.0)).min(room));
                }
            }
            self.nlp.x[j] = v;
        }
        let mut f = eval_functions(problem, &self.nlp.x, &mut self.nlp.g, &mut self.nlp.h)
            .map_err(|c| c.at_start())?;
        self.nlp.eval_derivatives(problem)?;
        // a multiplier of a row or bound far from active starts near the complementarity
        // START_PRODUCT, not at START_MARGIN times its slack
        let floor = |slack: f64| START_MARGIN.min(START_PRODUCT / slack);
        let guess = |v: Option<&Vec<f64>>, k: usize, slack: f64| {
            v.and_then(|v| v.get(k).copied())
                .unwrap_or(1.0)
                .max(floor(slack))
        };
        // the row vectors, taken out of the workspace for the solve (no allocation)
        let mut work = std::mem::replace(self.work, Workspace::new(0));
        let Workspace {
            slack,
            trial_slack,
            ds,
            weights,
            previous_weights,
        } = &mut work;
        for (s, &h) in slack.iter_mut().zip(&self.nlp.h) {
            *s = (-h).max(START_MARGIN);
        }
        for i in 0..m {
            self.nlp.mu[i] = guess(duals.map(|d| &d.ineq).filter(|v| v.len() == m), i, slack[i]);
        }
        for j in 0..n {
            let (lo, up) = (self.nlp.lower[j], self.nlp.upper[j]);
            let free = lo < up;
            self.nlp.zl[j] = if free && lo > -INF_BOUND {
                guess(
                    duals.map(|d| &d.lower).filter(|v| v.len() == n),
                    j,
                    self.nlp.x[j] - lo,
                )
            } else {
                0.0
            };
            self.nlp.zu[j] = if free && up < INF_BOUND {
                guess(
                    duals.map(|d| &d.upper).filter(|v| v.len() == n),
                    j,
                    up - self.nlp.x[j],
                )
            } else {
                0.0
            };
        }
        if s.interior_point_centred_warm_start && duals.is_some() {
            self.centre_start(slack);
        }
        self.nlp.lam.fill(0.0);
        // per-row l1 penalty weights (Powell's rule)
        weights.fill(0.0);
        let mut history = Vec::new();
        let mut iter = 0usize;
        let mut kkt;
        let mut start_violation = 0.0;
        let status = loop {
            kkt = self.kkt_closing_fixed();
            if converged(&kkt, &s)
                && self.duality_gap(slack) <= s.tol_interior_point_gap * f.abs().max(1.0)
            {
                break SqpStatus::Converged;
            }
            if kkt.feasibility > s.tol_feasibility && norm_inf(&self.nlp.mu) > DIVERGED_MULTIPLIER {
                break SqpStatus::LocallyInfeasible;
            }
            if iter == 0 {
                start_violation = kkt.feasibility;
            }
            if iter == s.interior_point_stall_iterations
                && start_violation > s.tol_feasibility
                && kkt.feasibility > 0.5 * start_violation
            {
                break SqpStatus::NoFeasibilityProgress;
            }
            if iter >= s.max_iterations {
                break SqpStatus::MaxIterations;
            }
            // ---- Newton system of the barrier KKT conditions
            previous_weights.copy_from_slice(weights);
            self.nlp
                .hess
                .assemble(problem, &self.nlp.x, &self.nlp.lam, &self.nlp.mu)?;
            let Some(conv) =
                self.nlp
                    .hess
                    .convexify(&s, &self.nlp.jg_vals, &self.nlp.jh_vals, |_| false)
            else {
                break SqpStatus::HessianRegularizationFailed;
            };
            let Some(QpSubproblem::Banded(qp)) = self.nlp.qp.as_mut() else {
                break SqpStatus::QpFailed(QpStatus::Unsolved);
            };
            qp.set_hessian(&self.nlp.hess.values);
            qp.set_jacobian(&self.nlp.jh_vals);
            qp.set_q(&self.nlp.grad, 0.0);
            qp.set_b(&self.nlp.h, &self.nlp.x, &self.nlp.lower, &self.nlp.upper);
            qp.nlp_load(slack, &self.nlp.mu, &self.nlp.zl, &self.nlp.zu);
            let Some((gap, mu_avg)) = qp.nlp_factor() else {
                break SqpStatus::QpFailed(QpStatus::NumericalError);
            };
            let mut target = qp.nlp_mehrotra(gap, mu_avg);
            let mut deriv = merit_derivative(
                qp.nlp_direction(),
                &self.nlp.grad,
                slack,
                &self.nlp.x,
                &self.nlp.lower,
                &self.nlp.upper,
                target,
            );
            update_weights(
                weights,
                qp.nlp_direction().2,
                &self.nlp.mu,
                previous_weights,
                s.penalty_max,
            );
            let residual = weighted_residual(weights, &self.nlp.h, slack);
            if deriv - residual >= 0.0 {
                // the corrector spoilt descent: the Newton direction of the barrier problem
                target = target.max(0.1 * mu_avg);
                qp.nlp_centring(target);
                deriv = merit_derivative(
                    qp.nlp_direction(),
                    &self.nlp.grad,
                    slack,
                    &self.nlp.x,
                    &self.nlp.lower,
                    &self.nlp.upper,
                    target,
                );
                update_weights(
                    weights,
                    qp.nlp_direction().2,
                    &self.nlp.mu,
                    previous_weights,
                    s.penalty_max,
                );
            }
            let residual = weighted_residual(weights, &self.nlp.h, slack);
            let dphi = (deriv - residual).min(0.0);
            let tau = (1.0 - mu_avg).max(0.99);
            let (alpha_max, alpha_dual) = qp.nlp_step_bounds(tau);
            let (dx, dsl, _) = qp.nlp_direction();
            self.nlp.d.copy_from_slice(dx);
            ds.copy_from_slice(dsl);
            // ---- line search on the barrier merit function
            let phi0 = f - target * self.log_barrier(&self.nlp.x, slack) + residual;
            let mut alpha = alpha_max;
            let accepted = loop {
                for j in 0..n {
                    self.nlp.xt[j] = self.nlp.x[j] + alpha * self.nlp.d[j];
                }
                for i in 0..m {
                    trial_slack[i] = slack[i] + alpha * ds[i];
                }
                if let Ok(ft) =
                    eval_functions(problem, &self.nlp.xt, &mut self.nlp.gt, &mut self.nlp.ht)
                {
                    let viol = weighted_residual(weights, &self.nlp.ht, trial_slack);
                    let phit = ft - target * self.log_barrier(&self.nlp.xt, trial_slack) + viol;
                    if phit.is_finite() && phit <= phi0 + s.armijo * alpha * dphi {
                        break Some(ft);
                    }
                }
                alpha *= 0.5;
                if alpha < s.min_step {
                    break None;
                }
            };
            let Some(ft) = accepted else {
                break SqpStatus::LineSearchFailed;
            };
            // ---- accept: primal step, dual fraction-to-boundary step, slack reset
            let Some(QpSubproblem::Banded(qp)) = self.nlp.qp.as_ref() else {
                break SqpStatus::QpFailed(QpStatus::Unsolved);
            };
            let dz = qp.nlp_direction().2;
            for i in 0..m {
                self.nlp.mu[i] += alpha_dual * dz[i];
            }
            qp.nlp_step_bound_duals(alpha_dual, &mut self.nlp.zl, &mut self.nlp.zu);
            std::mem::swap(&mut self.nlp.x, &mut self.nlp.xt);
            std::mem::swap(&mut self.nlp.h, &mut self.nlp.ht);
            for i in 0..m {
                slack[i] = trial_slack[i].max(-self.nlp.h[i]);
            }
            f = ft;
            self.nlp.eval_derivatives(problem)?;
            iter += 1;
            if s.record_history || s.verbose {
                let rec = IterationRecord {
                    iter,
                    step: alpha,
                    soc: false,
                    elastic: false,
                    objective: f,
                    feasibility: max_violation(&self.nlp.g, &self.nlp.h),
                    stationarity: kkt.stationarity_scaled,
                    penalty: norm_inf(weights),
                    hessian_shift: conv.delta,
                    step_norm: norm_inf(&self.nlp.d),
                };
                if s.verbose {
                    eprintln!(
                        "ipm {:4} gap={:.2e} f={:+.10e} feas={:.2e} stat={:.2e} compl={:.2e} mu={mu_avg:.2e} target={target:.2e} step={alpha:.3e} amax={alpha_max:.3e} dual={alpha_dual:.3e} |d|={:.2e} nu={:.1e}",
                        iter, self.duality_gap(slack), f, rec.feasibility, kkt.stationarity_scaled, kkt.complementarity_scaled, rec.step_norm, rec.penalty
                    );
                }
                if s.record_history {
                    history.push(rec);
                }
            }
        };
        let penalty = norm_inf(&work.weights);
        *self.work = work;
        Ok(SqpResult {
            status,
            x: self.nlp.x.clone(),
            objective: f,
            multipliers: Multipliers {
                eq: self.nlp.lam.clone(),
                ineq: self.nlp.mu.clone(),
                lower: self.nlp.zl.clone(),
                upper: self.nlp.zu.clone(),
            },
            method: NlpMethod::InteriorPoint,
            sqp_iterations: 0,
            newton_iterations: iter,
            qp_solves: 0,
            qp_iterations: 0,
            qp_rebuilds: 0,
            residuals: kkt,
            penalty,
            solve_time: t0.elapsed(),
            history,
        })
    }

    /// The KKT residuals, after giving the fixed variables (`lower == upper`, no barrier
    /// term) the bound multipliers that close stationarity, as for the SQP's QP solution.
    /// One Lagrangian gradient: the fixed variables' multipliers are zeroed before it and
    /// their entries then closed in place.
    fn kkt_closing_fixed(&mut self) -> KktResiduals {
        for j in 0..self.nlp.n {
            if self.nlp.lower[j] >= self.nlp.upper[j] {
                self.nlp.zl[j] = 0.0;
                self.nlp.zu[j] = 0.0;
            }
        }
        self.nlp.lagrangian_grad(true);
        for j in 0..self.nlp.n {
            if self.nlp.lower[j] >= self.nlp.upper[j] {
                let v = -self.nlp.wn[j];
                self.nlp.zu[j] = v.max(0.0);
                self.nlp.zl[j] = (-v).max(0.0);
                self.nlp.wn[j] = 0.0;
            }
        }
        self.nlp.kkt_from_gradient()
    }

    /// Centres the start: every row and bound multiplier is raised to at least `μ₀ / s`,
    /// `μ₀` the start's average complementarity, so no product `s z` is below the mean the
    /// first direction aims at (the multipliers of a warm start are kept where larger).
    fn centre_start(&mut self, slack: &[f64]) {
        let (gap, pairs) = self.complementarity_total(slack);
        let mu0 = gap / pairs.max(1) as f64;
        if !(mu0 > 0.0 && mu0.is_finite()) {
            return;
        }
        for (z, &s) in self.nlp.mu.iter_mut().zip(slack) {
            *z = z.max(mu0 / s);
        }
        for j in 0..self.nlp.n {
            let (lo, up) = (self.nlp.lower[j], self.nlp.upper[j]);
            if lo >= up {
                continue;
            }
            if lo > -INF_BOUND {
                self.nlp.zl[j] = self.nlp.zl[j].max(mu0 / (self.nlp.x[j] - lo));
            }
            if up < INF_BOUND {
                self.nlp.zu[j] = self.nlp.zu[j].max(mu0 / (up - self.nlp.x[j]));
            }
        }
    }

    /// Total complementarity `Σ sᵢ zᵢ` over the rows and the finite bounds of free
    /// variables.
    fn duality_gap(&self, slack: &[f64]) -> f64 {
        self.complementarity_total(slack).0
    }

    /// [`Self::duality_gap`] and the number of its pairs (rows and finite bounds of free
    /// variables).
    fn complementarity_total(&self, slack: &[f64]) -> (f64, usize) {
        let mut gap: f64 = slack.iter().zip(&self.nlp.mu).map(|(s, z)| s * z).sum();
        let mut pairs = slack.len();
        for j in 0..self.nlp.n {
            let (lo, up) = (self.nlp.lower[j], self.nlp.upper[j]);
            if lo >= up {
                continue;
            }
            if lo > -INF_BOUND {
                gap += self.nlp.zl[j] * (self.nlp.x[j] - lo);
                pairs += 1;
            }
            if up < INF_BOUND {
                gap += self.nlp.zu[j] * (up - self.nlp.x[j]);
                pairs += 1;
            }
        }
        (gap, pairs)
    }

    /// `Σ ln sᵢ + Σ ln(uⱼ - xⱼ) + Σ ln(xⱼ - lⱼ)` over the finite bounds of free variables
    /// (`-∞` outside them).
    fn log_barrier(&self, x: &[f64], slack: &[f64]) -> f64 {
        let mut sum = LogSum::default();
        for &si in slack {
            sum.add(si);
        }
        for j in 0..self.nlp.n {
            let (lo, up) = (self.nlp.lower[j], self.nlp.upper[j]);
            if lo >= up {
                continue;
            }
            if lo > -INF_BOUND {
                sum.add(x[j] - lo);
            }
            if up < INF_BOUND {
                sum.add(up - x[j]);
            }
        }
        sum.value()
    }
}

/// `Σ ln vᵢ` with one logarithm per run of factors (the line search evaluates the barrier
/// of every row at every trial point): the product is flushed into the sum before it
/// could leave `[1e-150, 1e150]`. A non-positive value makes the sum `-∞`.
#[derive(Default)]
struct LogSum {
    sum: f64,
    product: Option<f64>,
}

impl LogSum {
    fn add(&mut self, v: f64) {
        if !(v > 0.0) {
            self.sum = f64::NEG_INFINITY;
            return;
        }
        if !(1e-100..=1e100).contains(&v) {
            self.sum += v.ln();
            return;
        }
        let p = self.product.unwrap_or(1.0) * v;
        if (1e-50..=1e50).contains(&p) {
            self.product = Some(p);
        } else {
            self.sum += p.ln();
            self.product = None;
        }
    }

    fn value(&self) -> f64 {
        self.sum + self.product.map_or(0.0, f64::ln)
    }
}

/// Powell's penalty weights: `νᵢ = max(w |zᵢ + Δzᵢ|, (ν_old,i + w |zᵢ + Δzᵢ|) / 2)` with
/// `w = 1.1` (a weight above the new multiplier makes the direction a descent direction of
/// the merit function; the average lets a weight fall slowly where a row turns inactive).
fn update_weights(weights: &mut [f64], dz: &[f64], z: &[f64], previous: &[f64], max: f64) {
    for ((w, &old), (&d, &zi)) in weights.iter_mut().zip(previous).zip(dz.iter().zip(z)) {
        let need = 1.1 * (zi + d).abs();
        *w = need.max(0.5 * (old + need)).min(max);
    }
}

/// `Σ νᵢ |hᵢ + sᵢ|`.
fn weighted_residual(weights: &[f64], h: &[f64], slack: &[f64]) -> f64 {
    weights
        .iter()
        .zip(h.iter().zip(slack))
        .map(|(w, (h, s))| w * (h + s).abs())
        .sum()
}

/// Directional derivative of `f - μₜ (log barrier)` along `(Δx, Δs)` (the penalty term,
/// `-ν ‖h + s‖₁` for a direction that meets the linearised rows, is added by the caller).
fn merit_derivative(
    dir: (&[f64], &[f64], &[f64]),
    grad: &[f64],
    slack: &[f64],
    x: &[f64],
    lower: &[f64],
    upper: &[f64],
    target: f64,
) -> f64 {
    let (dx, ds, _) = dir;
    let mut gd: f64 = grad.iter().zip(dx).map(|(g, d)| g * d).sum();
    let mut bar: f64 = ds.iter().zip(slack).map(|(d, s)| d / s).sum();
    for j in 0..x.len() {
        let (lo, up) = (lower[j], upper[j]);
        if lo >= up {
            continue;
        }
        if lo > -INF_BOUND {
            bar += dx[j] / (x[j] - lo);
        }
        if up < INF_BOUND {
            bar -= dx[j] / (up - x[j]);
        }
    }
    gd -= target * bar;
    gd
}

#[cfg(test)]
mod tests {
    use super::LogSum;

    #[test]
    fn log_sum_matches_the_sum_of_logarithms() {
        let mut state = 12345u64;
        let mut values = Vec::new();
        for k in 0..2000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            // magnitudes from 1e-130 to 1e130, so that products are flushed and the
            // extremes take the direct path
            values.push(10f64.powf(260.0 * u - 130.0) * (1.0 + (k % 7) as f64));
        }
        let mut sum = LogSum::default();
        for &v in &values {
            sum.add(v);
        }
        let exact: f64 = values.iter().map(|v| v.ln()).sum();
        assert!(
            (sum.value() - exact).abs() <= 1e-9 * exact.abs().max(1.0),
            "{} vs {exact}",
            sum.value()
        );
        sum.add(0.0);
        assert_eq!(sum.value(), f64::NEG_INFINITY);
        sum.add(2.0);
        assert_eq!(
            sum.value(),
            f64::NEG_INFINITY,
            "a non-positive value stays -inf"
        );
    }
}
