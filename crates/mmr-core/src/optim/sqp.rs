//! Sequential quadratic programming: [`SqpSolver`].
//!
//! # SQP iteration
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

use std::time::Instant;

use super::interior_point;
use super::merit::{l1_violation, max_violation, MeritHistory};
use super::nlp::{converged, eval_functions, Nlp};
use super::problem::NlpProblem;
use super::qp::{Changed, QpStatus, QpSubproblem};
use super::settings::{HessianMode, NlpMethod, SqpSettings};
use super::sparse::{mat_t_vec, mat_vec, norm_inf};
use super::status::{IterationRecord, KktResiduals, Multipliers, SqpError, SqpResult, SqpStatus};

/// Sparse SQP solver: a QP subproblem per iteration, solved by Clarabel or the banded
/// interior-point QP solver ([`QpSettings::solver`](super::QpSettings::solver)).
/// [`SqpSettings::method`] = [`NlpMethod::InteriorPoint`] runs the iteration of
/// [`InteriorPointSolver`](super::InteriorPointSolver) on the same problem state instead, so that one object (and
/// one workspace) can run either method.
///
/// Create it once per problem *shape* (dimensions and sparsity patterns) with
/// [`SqpSolver::new`]; every buffer, the QP Hessian pattern, its symbolic factorisation and
/// (after the first solve) the Clarabel solver are kept and reused by later
/// [`SqpSolver::solve`] calls, e.g. for each NMPC cycle with a new start point and new
/// problem data of the same structure. The iterations themselves do not allocate.
pub struct SqpSolver {
    settings: SqpSettings,
    /// The problem's patterns, the iterate and its derivatives.
    nlp: Nlp,
    dsoc: Vec<f64>,
    lam_qp: Vec<f64>,
    mu_qp: Vec<f64>,
    zl_qp: Vec<f64>,
    zu_qp: Vec<f64>,
    wo: Vec<f64>,
    sv: Vec<f64>,
    gsoc: Vec<f64>,
    hsoc: Vec<f64>,
    hist: MeritHistory,
    qp_tol: f64,
    slack_qp: Vec<f64>,
    /// The multipliers are a guess worth warm-starting the QP from (a dual guess was
    /// given, or a QP has been solved in this solve).
    duals_known: bool,
    /// The row vectors of the interior-point method, for solves with
    /// [`NlpMethod::InteriorPoint`] (which share `nlp` with the SQP iterations).
    ip_work: interior_point::Workspace,
}

/// Which QP produced the step.
#[derive(Clone, Copy, PartialEq, Eq)]
enum QpKind {
    Normal,
    Elastic,
}

enum StepOutcome {
    Step {
        kind: QpKind,
        lin_viol: f64,
    },
    /// Clarabel found the QP unbounded (model too flat): more regularisation needed.
    Unbounded,
    Stop(SqpStatus),
}

impl SqpSolver {
    /// Reads the problem's dimensions and sparsity patterns, validates them and allocates
    /// the workspace. The Clarabel solver itself is built lazily by the first solve.
    pub fn new<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: SqpSettings,
    ) -> Result<Self, SqpError> {
        validate_settings(&settings)?;
        let nlp = Nlp::new(problem, &settings)?;
        let (n, meq, mineq) = (nlp.n, nlp.meq, nlp.mineq);
        let z = |k: usize| vec![0.0; k];
        Ok(Self {
            hist: MeritHistory::new(settings.nonmonotone_memory.max(1)),
            settings,
            nlp,
            dsoc: z(n),
            lam_qp: z(meq),
            mu_qp: z(mineq),
            zl_qp: z(n),
            zu_qp: z(n),
            wo: z(n),
            sv: z(n),
            gsoc: z(meq),
            hsoc: z(mineq),
            qp_tol: f64::INFINITY,
            slack_qp: z(mineq),
            duals_known: false,
            ip_work: interior_point::Workspace::new(mineq),
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Mutable settings. Changing [`SqpSettings::qp`] makes the next solve rebuild the
    /// Clarabel solver; changing [`SqpSettings::hessian`] or
    /// [`SqpSettings::augmented_convexification`] has no effect (they shape the workspace:
    /// create a new solver instead).
    pub fn settings_mut(&mut self) -> &mut SqpSettings {
        &mut self.settings
    }

    /// Total number of Clarabel solver constructions over the lifetime of this solver.
    pub fn qp_rebuilds_total(&self) -> usize {
        self.nlp.total_rebuilds
    }

    /// Solves from the primal start `x0` (projected onto the bounds) with zero multipliers.
    pub fn solve<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
    ) -> Result<SqpResult, SqpError> {
        self.solve_impl(problem, x0, None)
    }

    /// Solves from `x0` and a dual guess (e.g. the multipliers of the previous NMPC solve,
    /// shifted). With a dual guess the start point is first tested for convergence, so a
    /// solve started at an optimum returns after 0 iterations; the guess also gives the
    /// first QP the curvature of the constraints.
    pub fn solve_warm<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: &Multipliers,
    ) -> Result<SqpResult, SqpError> {
        self.solve_impl(problem, x0, Some(duals))
    }

    /// [`Self::solve_warm`] with a dual guess, [`Self::solve`] without one.
    pub fn solve_from<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
    ) -> Result<SqpResult, SqpError> {
        self.solve_impl(problem, x0, duals)
    }

    fn solve_impl<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
    ) -> Result<SqpResult, SqpError> {
        let t0 = Instant::now();
        validate_settings(&self.settings)?;
        if self.settings.method == NlpMethod::InteriorPoint {
            return self.solve_interior_point(problem, x0, duals, t0);
        }
        self.nlp.check_input(problem, x0, duals)?;
        let s = self.settings.clone();
        let mut rebuilds = 0usize;
        let mut qp_solves = 0usize;
        let mut qp_iters = 0usize;
        let mut history = Vec::new();

        self.nlp.prepare_qp(&s)?;
        self.nlp.hess.reset();
        self.hist.clear();

        for j in 0..self.nlp.n {
            self.nlp.x[j] = x0[j].clamp(self.nlp.lower[j], self.nlp.upper[j]);
        }
        let have_duals = duals.is_some();
        self.nlp.lam.fill(0.0);
        self.nlp.mu.fill(0.0);
        self.nlp.zl.fill(0.0);
        self.nlp.zu.fill(0.0);
        if let Some(m) = duals {
            copy_if(&mut self.nlp.lam, &m.eq);
            copy_if(&mut self.nlp.mu, &m.ineq);
            copy_if(&mut self.nlp.zl, &m.lower);
            copy_if(&mut self.nlp.zu, &m.upper);
            for v in self
                .nlp
                .mu
                .iter_mut()
                .chain(self.nlp.zl.iter_mut())
                .chain(self.nlp.zu.iter_mut())
            {
                *v = v.max(0.0);
            }
        }

        // evaluate at the start
        let mut f = eval_functions(problem, &self.nlp.x, &mut self.nlp.g, &mut self.nlp.h)
            .map_err(|c| c.at_start())?;
        self.nlp.eval_derivatives(problem)?;
        let mut rho = s.penalty_init;
        if have_duals {
            rho = rho.max(required_penalty(&self.nlp.lam, &self.nlp.mu, &s));
        }
        self.hist.push(f, l1_violation(&self.nlp.g, &self.nlp.h));
        let mut kkt = self.kkt();
        let mut iter = 0usize;
        let mut small_steps = 0usize;
        // accepted iterations so far that all took elastic steps (None once one did not)
        let mut leading_elastic = Some(0usize);

        let status = if converged(&kkt, &s) {
            SqpStatus::Converged
        } else {
            loop {
                if iter >= s.max_iterations || qp_solves >= s.max_qp_solves {
                    break SqpStatus::MaxIterations;
                }
                // ---- QP Hessian
                self.nlp
                    .hess
                    .assemble(problem, &self.nlp.x, &self.nlp.lam, &self.nlp.mu)?;
                // predicted-active inequalities: multiplier larger than the distance to the
                // boundary (interior-point QP multipliers of inactive rows are tiny, not 0)
                let (mu_ref, h_ref) = (&self.nlp.mu, &self.nlp.h);
                let Some(mut conv) =
                    self.nlp
                        .hess
                        .convexify(&s, &self.nlp.jg_vals, &self.nlp.jh_vals, |i| {
                            mu_ref[i] > -h_ref[i]
                        })
                else {
                    break SqpStatus::HessianRegularizationFailed;
                };
                let viol0 = l1_violation(&self.nlp.g, &self.nlp.h);
                self.duals_known = have_duals || iter > 0;
                self.qp_tol = qp_tolerance(&kkt, &s, self.duals_known);

                // ---- step (more regularisation while the QP is unbounded)
                let mut bumps = 0;
                let step = loop {
                    match self.compute_step(
                        &s,
                        &mut rho,
                        viol0,
                        &mut rebuilds,
                        &mut qp_solves,
                        &mut qp_iters,
                    )? {
                        StepOutcome::Unbounded if bumps < 6 => {
                            bumps += 1;
                            match self.nlp.hess.bump(&s, conv.sigma) {
                                Some(c) => conv = c,
                                None => {
                                    break StepOutcome::Stop(SqpStatus::HessianRegularizationFailed)
                                }
                            }
                        }
                        StepOutcome::Unbounded => {
                            break StepOutcome::Stop(SqpStatus::QpFailed(QpStatus::DualInfeasible))
                        }
                        other => break other,
                    }
                };
                let (kind, lin_viol) = match step {
                    StepOutcome::Step { kind, lin_viol } => (kind, lin_viol),
                    StepOutcome::Stop(st) => break st,
                    StepOutcome::Unbounded => break SqpStatus::QpFailed(QpStatus::DualInfeasible),
                };
                if conv.sigma > 0.0 {
                    self.correct_multipliers(conv.sigma);
                }
                let gd: f64 = self
                    .nlp
                    .grad
                    .iter()
                    .zip(&self.nlp.d)
                    .map(|(a, b)| a * b)
                    .sum();
                if kind == QpKind::Normal {
                    // ρ >= (1+m)‖(λ, μ)‖∞ + m, and large enough for a positive predicted
                    // reduction of the model with the unconvexified curvature (NW 18.36)
                    let mut req = required_penalty(&self.lam_qp, &self.mu_qp, &s);
                    if max_violation(&self.nlp.g, &self.nlp.h) > s.tol_feasibility {
                        let dhd = self.nlp.hess.base_quad(&self.nlp.d).max(0.0);
                        req = req.max((gd + 0.5 * dhd) / (0.9 * viol0));
                    }
                    if rho < req {
                        rho = req.min(s.penalty_max);
                    }
                }
                let dderiv = gd + rho * (lin_viol - viol0);
                let dnorm = norm_inf(&self.nlp.d);
                let xnorm = norm_inf(&self.nlp.x);

                // ---- line search
                let phi_ref = self.hist.reference(rho);
                let mut alpha = 1.0;
                let mut soc_used = false;
                let negligible = dnorm <= 1e-14 * (1.0 + xnorm)
                    || (dderiv >= 0.0 && dnorm <= 1e-10 * (1.0 + xnorm));
                let dderiv = dderiv.min(0.0);
                let ft;
                if negligible {
                    for j in 0..self.nlp.n {
                        self.nlp.xt[j] = (self.nlp.x[j] + self.nlp.d[j])
                            .clamp(self.nlp.lower[j], self.nlp.upper[j]);
                    }
                    match eval_functions(problem, &self.nlp.xt, &mut self.nlp.gt, &mut self.nlp.ht)
                    {
                        Ok(v) => ft = v,
                        Err(_) => break SqpStatus::StepTooSmall,
                    }
                    small_steps += 1;
                } else {
                    small_steps = 0;
                    let mut accepted: Option<f64> = None;
                    loop {
                        for j in 0..self.nlp.n {
                            self.nlp.xt[j] = (self.nlp.x[j] + alpha * self.nlp.d[j])
                                .clamp(self.nlp.lower[j], self.nlp.upper[j]);
                        }
                        let (phit, fval) = match eval_functions(
                            problem,
                            &self.nlp.xt,
                            &mut self.nlp.gt,
                            &mut self.nlp.ht,
                        ) {
                            Ok(v) => (v + rho * l1_violation(&self.nlp.gt, &self.nlp.ht), v),
                            Err(_) => (f64::INFINITY, f64::NAN),
                        };
                        if phit <= phi_ref + s.armijo * alpha * dderiv {
                            accepted = Some(fval);
                            break;
                        }
                        if alpha == 1.0
                            && s.second_order_correction
                            && self.nlp.meq + self.nlp.mineq > 0
                            && phit.is_finite()
                        {
                            if let Some(fs) = self.try_soc(
                                problem,
                                &s,
                                kind,
                                rho,
                                phi_ref,
                                dderiv,
                                &mut rebuilds,
                                &mut qp_solves,
                                &mut qp_iters,
                            )? {
                                accepted = Some(fs);
                                soc_used = true;
                                break;
                            }
                        }
                        // safeguarded quadratic interpolation of φ(α)
                        let phi0 = f + rho * viol0;
                        let mut anew = s.backtrack_max * alpha;
                        if phit.is_finite() {
                            let denom = 2.0 * (phit - phi0 - dderiv * alpha);
                            if denom > 0.0 {
                                anew = -dderiv * alpha * alpha / denom;
                            }
                        }
                        alpha = anew.clamp(s.backtrack_min * alpha, s.backtrack_max * alpha);
                        if alpha < s.min_step {
                            break;
                        }
                    }
                    match accepted {
                        Some(v) => ft = v,
                        None => {
                            if s.verbose {
                                eprintln!(
                                    "sqp line search failed: D={dderiv:.3e} gᵀd={gd:.3e} rho={rho:.3e} viol0={viol0:.3e} |d|={dnorm:.3e} phi0={:.6e} phi_ref={phi_ref:.6e}",
                                    f + rho * viol0
                                );
                            }
                            break if self.infeasibility_stationary(&s) {
                                SqpStatus::LocallyInfeasible
                            } else {
                                SqpStatus::LineSearchFailed
                            };
                        }
                    }
                }

                // ---- accept
                let bfgs = s.hessian == HessianMode::DampedBfgs;
                if bfgs {
                    self.lagrangian_grad_into_wo();
                    for j in 0..self.nlp.n {
                        self.sv[j] = self.nlp.xt[j] - self.nlp.x[j];
                    }
                }
                std::mem::swap(&mut self.nlp.x, &mut self.nlp.xt);
                std::mem::swap(&mut self.nlp.g, &mut self.nlp.gt);
                std::mem::swap(&mut self.nlp.h, &mut self.nlp.ht);
                f = ft;
                self.nlp.lam.copy_from_slice(&self.lam_qp);
                self.nlp.mu.copy_from_slice(&self.mu_qp);
                self.nlp.zl.copy_from_slice(&self.zl_qp);
                self.nlp.zu.copy_from_slice(&self.zu_qp);
                self.nlp.eval_derivatives(problem)?;
                if bfgs {
                    self.nlp.lagrangian_grad(true);
                    for j in 0..self.nlp.n {
                        self.nlp.wn[j] -= self.wo[j];
                    }
                    self.nlp.hess.bfgs_update(&self.sv, &self.nlp.wn);
                }
                self.hist.push(f, l1_violation(&self.nlp.g, &self.nlp.h));
                iter += 1;
                kkt = self.kkt();
                if s.record_history || s.verbose {
                    let rec = IterationRecord {
                        iter,
                        step: if soc_used || negligible { 1.0 } else { alpha },
                        soc: soc_used,
                        elastic: kind == QpKind::Elastic,
                        objective: f,
                        feasibility: kkt.feasibility,
                        stationarity: kkt.stationarity_scaled,
                        penalty: rho,
                        hessian_shift: conv.delta,
                        step_norm: dnorm,
                    };
                    if s.verbose {
                        eprintln!(
                            "sqp {:4} f={:+.10e} feas={:.2e} stat={:.2e} compl={:.2e} step={:.3e}{}{} |d|={:.2e} rho={:.1e} sigma={:.1e} delta={:.1e}",
                            iter, f, kkt.feasibility, kkt.stationarity_scaled, kkt.complementarity_scaled,
                            rec.step, if soc_used { " soc" } else { "" }, if rec.elastic { " elastic" } else { "" },
                            dnorm, rho, conv.sigma, conv.delta
                        );
                    }
                    if s.record_history {
                        history.push(rec);
                    }
                }
                if converged(&kkt, &s) {
                    break SqpStatus::Converged;
                }
                leading_elastic = leading_elastic
                    .filter(|_| kind == QpKind::Elastic)
                    .map(|k| k + 1);
                if leading_elastic.is_some_and(|k| k >= s.max_leading_elastic_iterations) {
                    break SqpStatus::MaxIterations;
                }
                if small_steps >= 3 {
                    break if self.infeasibility_stationary(&s) {
                        SqpStatus::LocallyInfeasible
                    } else {
                        SqpStatus::StepTooSmall
                    };
                }
                if kkt.feasibility > s.tol_feasibility && self.infeasibility_stationary(&s) {
                    break SqpStatus::LocallyInfeasible;
                }
            }
        };
        self.nlp.total_rebuilds += rebuilds;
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
            method: NlpMethod::Sqp,
            sqp_iterations: iter,
            newton_iterations: 0,
            qp_solves,
            qp_iterations: qp_iters,
            qp_rebuilds: rebuilds,
            residuals: kkt,
            penalty: rho,
            solve_time: t0.elapsed(),
            history,
        })
    }

    /// A solve with [`NlpMethod::InteriorPoint`]: the interior-point method
    /// ([`InteriorPointSolver`](super::InteriorPointSolver)'s iteration) on this solver's problem state, with these
    /// settings.
    fn solve_interior_point<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
        t0: Instant,
    ) -> Result<SqpResult, SqpError> {
        self.nlp.check_input(problem, x0, duals)?;
        interior_point::validate(&self.settings)?;
        interior_point::Run {
            settings: &self.settings,
            nlp: &mut self.nlp,
            work: &mut self.ip_work,
        }
        .solve_checked(problem, x0, duals, t0)
    }

    /// Loads the QP data and solves the (normal, else elastic) step QP. Fills `d` and the
    /// `*_qp` multipliers.
    #[allow(clippy::too_many_arguments)]
    fn compute_step(
        &mut self,
        s: &SqpSettings,
        rho: &mut f64,
        viol0: f64,
        rebuilds: &mut usize,
        qp_solves: &mut usize,
        qp_iters: &mut usize,
    ) -> Result<StepOutcome, SqpError> {
        let Some(qp) = self.nlp.qp.as_mut() else {
            return Ok(StepOutcome::Stop(SqpStatus::QpFailed(QpStatus::Unsolved)));
        };
        qp.set_hessian(&self.nlp.hess.values);
        qp.set_jacobians(&self.nlp.jg_vals, &self.nlp.jh_vals);
        qp.set_q(&self.nlp.grad, 0.0);
        qp.set_b(
            &self.nlp.g,
            &self.nlp.h,
            &self.nlp.x,
            &self.nlp.lower,
            &self.nlp.upper,
        );
        qp.set_dual_hint(self.duals_known.then_some((
            &self.nlp.mu[..],
            &self.nlp.zl[..],
            &self.nlp.zu[..],
        )));
        let out = qp.solve(&s.qp, Changed::ALL, self.qp_tol)?;
        *rebuilds += out.rebuilds;
        *qp_solves += 1;
        *qp_iters += out.iterations as usize;
        match out.status {
            QpStatus::Solved => {}
            QpStatus::AlmostSolved if s.qp.accept_almost_solved => {}
            QpStatus::PrimalInfeasible | QpStatus::AlmostPrimalInfeasible => {
                return self.elastic_step(s, rho, viol0, rebuilds, qp_solves, qp_iters);
            }
            QpStatus::DualInfeasible | QpStatus::AlmostDualInfeasible => {
                return Ok(StepOutcome::Unbounded);
            }
            // an infeasible QP need not end with a certificate (the banded solver's Farkas
            // test may not fire before max_iter): a QP that does not converge gets the
            // elastic QP, which is always feasible
            QpStatus::MaxIterations => {
                return self.elastic_step(s, rho, viol0, rebuilds, qp_solves, qp_iters);
            }
            st => return Ok(StepOutcome::Stop(SqpStatus::QpFailed(st))),
        }
        qp.extract(
            &mut self.nlp.d,
            &mut self.lam_qp,
            &mut self.mu_qp,
            &mut self.slack_qp,
            &mut self.zl_qp,
            &mut self.zu_qp,
        );
        Ok(StepOutcome::Step {
            kind: QpKind::Normal,
            lin_viol: 0.0,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn elastic_step(
        &mut self,
        s: &SqpSettings,
        rho: &mut f64,
        viol0: f64,
        rebuilds: &mut usize,
        qp_solves: &mut usize,
        qp_iters: &mut usize,
    ) -> Result<StepOutcome, SqpError> {
        if self.nlp.eqp.is_none() {
            if let Some(layout) = self.nlp.layout.as_ref() {
                self.nlp.eqp = Some(QpSubproblem::new(
                    s.qp.solver,
                    self.nlp.n,
                    self.nlp.meq,
                    self.nlp.mineq,
                    layout,
                    &self.nlp.jg_pat,
                    &self.nlp.jh_pat,
                    &self.nlp.hess.pattern,
                    &self.nlp.band_pos,
                    true,
                )?);
            }
        }
        let Some(eqp) = self.nlp.eqp.as_mut() else {
            return Ok(StepOutcome::Stop(SqpStatus::QpFailed(QpStatus::Unsolved)));
        };
        eqp.set_hessian(&self.nlp.hess.values);
        eqp.set_jacobians(&self.nlp.jg_vals, &self.nlp.jh_vals);
        eqp.set_b(
            &self.nlp.g,
            &self.nlp.h,
            &self.nlp.x,
            &self.nlp.lower,
            &self.nlp.upper,
        );
        eqp.set_dual_hint(self.duals_known.then_some((
            &self.nlp.mu[..],
            &self.nlp.zl[..],
            &self.nlp.zu[..],
        )));
        let infeasible_stationary = self.infeasibility_stationary(s);
        let Some(eqp) = self.nlp.eqp.as_mut() else {
            return Ok(StepOutcome::Stop(SqpStatus::QpFailed(QpStatus::Unsolved)));
        };
        let mut rho_e = rho
            .max(s.elastic_penalty_init * norm_inf(&self.nlp.grad).max(1.0))
            .min(s.penalty_max);
        let mut changed = Changed::ALL;
        loop {
            eqp.set_q(&self.nlp.grad, rho_e);
            let out = eqp.solve(&s.qp, changed, self.qp_tol)?;
            changed = Changed::Q;
            *rebuilds += out.rebuilds;
            *qp_solves += 1;
            *qp_iters += out.iterations as usize;
            let ok = out.status == QpStatus::Solved
                || (s.qp.accept_almost_solved && out.status == QpStatus::AlmostSolved);
            if matches!(
                out.status,
                QpStatus::DualInfeasible | QpStatus::AlmostDualInfeasible
            ) {
                return Ok(StepOutcome::Unbounded);
            }
            if !ok {
                return Ok(StepOutcome::Stop(SqpStatus::QpFailed(out.status)));
            }
            let lin_viol = eqp.slack_sum();
            let reduction = viol0 - lin_viol;
            let enough = lin_viol <= s.tol_feasibility || reduction >= 0.1 * viol0;
            // out of QP budget: take the most feasible step found so far
            let out_of_budget = *qp_solves >= s.max_qp_solves;
            if enough || rho_e >= s.penalty_max || out_of_budget {
                let no_progress = reduction <= 1e-6 * viol0.max(1.0) || infeasible_stationary;
                if !enough && no_progress && viol0 > s.tol_feasibility && !out_of_budget {
                    return Ok(StepOutcome::Stop(SqpStatus::LocallyInfeasible));
                }
                eqp.extract(
                    &mut self.nlp.d,
                    &mut self.lam_qp,
                    &mut self.mu_qp,
                    &mut self.slack_qp,
                    &mut self.zl_qp,
                    &mut self.zu_qp,
                );
                *rho = rho_e;
                return Ok(StepOutcome::Step {
                    kind: QpKind::Elastic,
                    lin_viol,
                });
            }
            rho_e = (rho_e * s.elastic_penalty_increase).min(s.penalty_max);
        }
    }

    /// Second-order correction: re-solve the QP with the constraint constants
    /// `c(x + d) - J d` (only `b` changes). Returns the objective if `x + d_soc` passes the
    /// Armijo test; on success `xt`, `gt`, `ht` hold the corrected point.
    #[allow(clippy::too_many_arguments)]
    fn try_soc<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        s: &SqpSettings,
        kind: QpKind,
        rho: f64,
        phi_ref: f64,
        dderiv: f64,
        rebuilds: &mut usize,
        qp_solves: &mut usize,
        qp_iters: &mut usize,
    ) -> Result<Option<f64>, SqpError> {
        // constants: c(x+d) - J d  (gt/ht currently hold c at x + d)
        self.gsoc.copy_from_slice(&self.nlp.gt);
        self.hsoc.copy_from_slice(&self.nlp.ht);
        let mut tmp_g = std::mem::take(&mut self.nlp.gt);
        let mut tmp_h = std::mem::take(&mut self.nlp.ht);
        tmp_g.fill(0.0);
        tmp_h.fill(0.0);
        mat_vec(&self.nlp.jg_pat, &self.nlp.jg_vals, &self.nlp.d, &mut tmp_g);
        mat_vec(&self.nlp.jh_pat, &self.nlp.jh_vals, &self.nlp.d, &mut tmp_h);
        for i in 0..self.nlp.meq {
            self.gsoc[i] -= tmp_g[i];
        }
        for i in 0..self.nlp.mineq {
            self.hsoc[i] -= tmp_h[i];
        }
        self.nlp.gt = tmp_g;
        self.nlp.ht = tmp_h;
        let qp = match kind {
            QpKind::Normal => self.nlp.qp.as_mut(),
            QpKind::Elastic => self.nlp.eqp.as_mut(),
        };
        let Some(qp) = qp else {
            return Ok(None);
        };
        qp.set_b(
            &self.gsoc,
            &self.hsoc,
            &self.nlp.x,
            &self.nlp.lower,
            &self.nlp.upper,
        );
        let out = qp.solve(&s.qp, Changed::B, self.qp_tol)?;
        *rebuilds += out.rebuilds;
        *qp_solves += 1;
        *qp_iters += out.iterations as usize;
        let ok = out.status == QpStatus::Solved
            || (s.qp.accept_almost_solved && out.status == QpStatus::AlmostSolved);
        if !ok {
            return Ok(None);
        }
        self.dsoc.copy_from_slice(qp.step());
        for j in 0..self.nlp.n {
            self.nlp.xt[j] =
                (self.nlp.x[j] + self.dsoc[j]).clamp(self.nlp.lower[j], self.nlp.upper[j]);
        }
        match eval_functions(problem, &self.nlp.xt, &mut self.nlp.gt, &mut self.nlp.ht) {
            Ok(fs) => {
                let phis = fs + rho * l1_violation(&self.nlp.gt, &self.nlp.ht);
                if phis <= phi_ref + s.armijo * dderiv {
                    Ok(Some(fs))
                } else {
                    Ok(None)
                }
            }
            Err(_) => Ok(None),
        }
    }

    /// Maps the multipliers of the QP with Hessian `H + σ Jₐᵀ Jₐ` to those of the model with
    /// Hessian `H`: `λ = λ_QP + σ J_g d`, and `μᵢ = max(0, μ_QP,i + σ (J_h d)ᵢ)` for rows of
    /// `Jₐ` that are active in the QP solution. (Without this, at an infeasible iterate the
    /// QP multipliers are inflated by `σ g` and would blow up the penalty and the next
    /// Lagrangian Hessian.)
    fn correct_multipliers(&mut self, sigma: f64) {
        self.gsoc.fill(0.0);
        mat_vec(
            &self.nlp.jg_pat,
            &self.nlp.jg_vals,
            &self.nlp.d,
            &mut self.gsoc,
        );
        for i in 0..self.nlp.meq {
            self.lam_qp[i] += sigma * self.gsoc[i];
        }
        self.hsoc.fill(0.0);
        mat_vec(
            &self.nlp.jh_pat,
            &self.nlp.jh_vals,
            &self.nlp.d,
            &mut self.hsoc,
        );
        for i in 0..self.nlp.mineq {
            let w = self.nlp.hess.active_weight(i);
            if w > 0.0 && self.mu_qp[i] > self.slack_qp[i] {
                self.mu_qp[i] = (self.mu_qp[i] + sigma * w * self.hsoc[i]).max(0.0);
            }
        }
    }

    /// `wo = ∇f + J_gᵀλ_qp + J_hᵀμ_qp - z_l,qp + z_u,qp` at the current (old) point.
    fn lagrangian_grad_into_wo(&mut self) {
        self.wo.copy_from_slice(&self.nlp.grad);
        mat_t_vec(
            &self.nlp.jg_pat,
            &self.nlp.jg_vals,
            &self.lam_qp,
            &mut self.wo,
        );
        mat_t_vec(
            &self.nlp.jh_pat,
            &self.nlp.jh_vals,
            &self.mu_qp,
            &mut self.wo,
        );
        for j in 0..self.nlp.n {
            self.wo[j] += self.zu_qp[j] - self.zl_qp[j];
        }
    }

    fn kkt(&mut self) -> KktResiduals {
        self.nlp.lagrangian_grad(true);
        self.nlp.kkt_from_gradient()
    }

    /// Is the current point (nearly) a stationary point of the l1 infeasibility over the
    /// bounds? Uses the projected gradient of `Σ|gᵢ| + Σ max(hᵢ, 0)`.
    fn infeasibility_stationary(&mut self, s: &SqpSettings) -> bool {
        let viol = l1_violation(&self.nlp.g, &self.nlp.h);
        if max_violation(&self.nlp.g, &self.nlp.h) <= s.tol_feasibility {
            return false;
        }
        // wn = J_gᵀ sign(g) + J_hᵀ [h > 0]
        self.nlp.wn.fill(0.0);
        self.gsoc.iter_mut().zip(&self.nlp.g).for_each(|(w, &v)| {
            *w = if v > 0.0 {
                1.0
            } else if v < 0.0 {
                -1.0
            } else {
                0.0
            }
        });
        self.hsoc
            .iter_mut()
            .zip(&self.nlp.h)
            .for_each(|(w, &v)| *w = if v > 0.0 { 1.0 } else { 0.0 });
        mat_t_vec(
            &self.nlp.jg_pat,
            &self.nlp.jg_vals,
            &self.gsoc,
            &mut self.nlp.wn,
        );
        mat_t_vec(
            &self.nlp.jh_pat,
            &self.nlp.jh_vals,
            &self.hsoc,
            &mut self.nlp.wn,
        );
        let mut pg: f64 = 0.0;
        for j in 0..self.nlp.n {
            let xn = (self.nlp.x[j] - self.nlp.wn[j]).clamp(self.nlp.lower[j], self.nlp.upper[j]);
            pg = pg.max((xn - self.nlp.x[j]).abs());
        }
        pg <= s.tol_infeasibility_stationarity * viol.max(1.0)
    }
}

fn copy_if(dst: &mut [f64], src: &[f64]) {
    if src.len() == dst.len() {
        dst.copy_from_slice(src);
    }
}

/// Adaptive QP accuracy: `0.01 ×` the KKT error, as a power of ten, within
/// `[qp.tol_min, loosest QP tolerance]`.
///
/// Before the first QP of a solve without a dual guess the stationarity is unknown (the
/// multipliers are), so only the feasibility counts then.
fn qp_tolerance(k: &KktResiduals, s: &SqpSettings, multipliers_known: bool) -> f64 {
    let loose = s.qp.tol_feas.max(s.qp.tol_gap_abs).max(s.qp.tol_gap_rel);
    if !s.qp.adaptive_tolerance {
        return loose;
    }
    let err = if multipliers_known {
        k.stationarity_scaled
            .max(k.feasibility)
            .max(k.complementarity_scaled)
    } else {
        k.feasibility
    };
    let t = 0.01 * err;
    if !(t > 0.0) || !t.is_finite() {
        return s.qp.tol_min.min(loose);
    }
    10f64
        .powf(t.log10().floor())
        .clamp(s.qp.tol_min.min(loose), loose)
}

fn required_penalty(lam: &[f64], mu: &[f64], s: &SqpSettings) -> f64 {
    let m = norm_inf(lam).max(norm_inf(mu));
    (1.0 + s.penalty_margin) * m + s.penalty_margin
}

pub(super) fn validate_settings(s: &SqpSettings) -> Result<(), SqpError> {
    let pos = |name: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(SqpError::InvalidSettings {
                name,
                reason: "must be positive and finite",
            })
        }
    };
    pos("tol_stationarity", s.tol_stationarity)?;
    pos("tol_feasibility", s.tol_feasibility)?;
    pos("tol_complementarity", s.tol_complementarity)?;
    pos("tol_interior_point_gap", s.tol_interior_point_gap)?;
    pos("reg_first", s.reg_first)?;
    pos("reg_min", s.reg_min)?;
    pos("reg_max", s.reg_max)?;
    pos("penalty_init", s.penalty_init)?;
    pos("penalty_max", s.penalty_max)?;
    pos("min_step", s.min_step)?;
    pos("augmented_max_factor", s.augmented_max_factor)?;
    if !(s.reg_increase > 1.0) {
        return Err(SqpError::InvalidSettings {
            name: "reg_increase",
            reason: "must be > 1",
        });
    }
    if !(s.elastic_penalty_increase > 1.0) {
        return Err(SqpError::InvalidSettings {
            name: "elastic_penalty_increase",
            reason: "must be > 1",
        });
    }
    if !(s.armijo > 0.0 && s.armijo < 0.5) {
        return Err(SqpError::InvalidSettings {
            name: "armijo",
            reason: "must lie in (0, 0.5)",
        });
    }
    if !(s.backtrack_min > 0.0 && s.backtrack_min <= s.backtrack_max && s.backtrack_max < 1.0) {
        return Err(SqpError::InvalidSettings {
            name: "backtrack_min/backtrack_max",
            reason: "need 0 < backtrack_min <= backtrack_max < 1",
        });
    }
    if s.nonmonotone_memory == 0 {
        return Err(SqpError::InvalidSettings {
            name: "nonmonotone_memory",
            reason: "must be >= 1",
        });
    }
    if s.max_leading_elastic_iterations == 0 {
        return Err(SqpError::InvalidSettings {
            name: "max_leading_elastic_iterations",
            reason: "must be >= 1",
        });
    }
    Ok(())
}
