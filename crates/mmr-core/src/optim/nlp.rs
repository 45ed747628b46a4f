//! What both NLP methods share ([`super::sqp`], [`super::interior_point`]): the problem's
//! dimensions and sparsity patterns, the Hessian model, the step QP's solver, the iterate
//! with its multipliers and derivatives, the input checks and the scaled KKT residuals.

use super::hessian::HessianWorkspace;
use super::merit::max_violation;
use super::problem::{NlpProblem, PatternEntry};
use super::qp::{BoundLayout, QpSubproblem, INF_BOUND};
use super::settings::{HessianMode, SqpSettings};
use super::sparse::{band_positions, first_non_finite, mat_t_vec, norm_inf, validate_pattern};
use super::status::{KktResiduals, Multipliers, SqpError};

/// IPOPT's `s_max` for the multiplier-based scaling of the KKT residuals.
const S_MAX: f64 = 100.0;

/// The shared state of a solver: built once per problem shape, reused by every solve.
pub(crate) struct Nlp {
    pub(crate) n: usize,
    pub(crate) meq: usize,
    pub(crate) mineq: usize,
    pub(crate) jg_pat: Vec<PatternEntry>,
    pub(crate) jh_pat: Vec<PatternEntry>,
    /// Band row of every variable in the banded QP solver (the problem's elimination order).
    pub(crate) band_pos: Vec<usize>,
    pub(crate) jg_vals: Vec<f64>,
    pub(crate) jh_vals: Vec<f64>,
    pub(crate) hess: HessianWorkspace,
    pub(crate) layout: Option<BoundLayout>,
    pub(crate) qp: Option<QpSubproblem>,
    pub(crate) eqp: Option<QpSubproblem>,
    pub(crate) built_qp_settings: super::settings::QpSettings,
    pub(crate) total_rebuilds: usize,
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) xt: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) grad: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) h: Vec<f64>,
    pub(crate) gt: Vec<f64>,
    pub(crate) ht: Vec<f64>,
    pub(crate) lam: Vec<f64>,
    pub(crate) mu: Vec<f64>,
    pub(crate) zl: Vec<f64>,
    pub(crate) zu: Vec<f64>,
    pub(crate) wn: Vec<f64>,
}

impl Nlp {
    /// Reads the problem's dimensions and sparsity patterns, validates them and allocates
    /// the buffers (the QP solver is built by the first solve).
    pub(crate) fn new<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: &SqpSettings,
    ) -> Result<Self, SqpError> {
        let n = problem.num_variables();
        let meq = problem.num_equalities();
        let mineq = problem.num_inequalities();
        let jg_pat = problem.equality_jacobian_pattern();
        let jh_pat = problem.inequality_jacobian_pattern();
        validate_pattern(&jg_pat, meq, n, "equality jacobian")?;
        validate_pattern(&jh_pat, mineq, n, "inequality jacobian")?;
        let band_pos = band_positions(problem.elimination_order(), n)?;
        let needs_hess = match settings.hessian {
            HessianMode::Exact => true,
            HessianMode::GaussNewton {
                constraint_curvature,
            } => constraint_curvature,
            HessianMode::DampedBfgs => false,
        };
        let hess_pat = if needs_hess {
            problem.hessian_pattern()
        } else {
            Vec::new()
        };
        validate_pattern(&hess_pat, n, n, "hessian")?;
        let res_pat = if matches!(settings.hessian, HessianMode::GaussNewton { .. }) {
            let p = problem.residual_jacobian_pattern();
            validate_pattern(&p, problem.num_residuals(), n, "residual jacobian")?;
            p
        } else {
            Vec::new()
        };
        let hess = HessianWorkspace::new(problem, settings, hess_pat, &jg_pat, &jh_pat, res_pat)?;
        let z = |k: usize| vec![0.0; k];
        Ok(Self {
            built_qp_settings: settings.qp.clone(),
            n,
            meq,
            mineq,
            jg_vals: z(jg_pat.len()),
            jh_vals: z(jh_pat.len()),
            jg_pat,
            jh_pat,
            band_pos,
            hess,
            layout: None,
            qp: None,
            eqp: None,
            total_rebuilds: 0,
            lower: z(n),
            upper: z(n),
            x: z(n),
            xt: z(n),
            d: z(n),
            grad: z(n),
            g: z(meq),
            h: z(mineq),
            gt: z(meq),
            ht: z(mineq),
            lam: z(meq),
            mu: z(mineq),
            zl: z(n),
            zu: z(n),
            wn: z(n),
        })
    }

    pub(crate) fn check_input<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x0: &[f64],
        duals: Option<&Multipliers>,
    ) -> Result<(), SqpError> {
        let dims = [
            ("num_variables", self.n, problem.num_variables()),
            ("num_equalities", self.meq, problem.num_equalities()),
            ("num_inequalities", self.mineq, problem.num_inequalities()),
            ("x0", self.n, x0.len()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(SqpError::DimensionMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        if let Some(i) = first_non_finite(x0) {
            return Err(SqpError::NonFiniteInput {
                what: "x0",
                index: i,
            });
        }
        if let Some(m) = duals {
            for (what, v, len) in [
                ("duals.eq", &m.eq, self.meq),
                ("duals.ineq", &m.ineq, self.mineq),
                ("duals.lower", &m.lower, self.n),
                ("duals.upper", &m.upper, self.n),
            ] {
                // empty = "no guess for this block"
                if !v.is_empty() && v.len() != len {
                    return Err(SqpError::DimensionMismatch {
                        what,
                        expected: len,
                        got: v.len(),
                    });
                }
                if let Some(i) = first_non_finite(v) {
                    return Err(SqpError::NonFiniteInput { what, index: i });
                }
            }
        }
        self.lower.fill(f64::NEG_INFINITY);
        self.upper.fill(f64::INFINITY);
        problem.variable_bounds(&mut self.lower, &mut self.upper);
        for j in 0..self.n {
            let (lo, up) = (self.lower[j], self.upper[j]);
            if lo.is_nan() || up.is_nan() || lo > up || lo >= INF_BOUND || up <= -INF_BOUND {
                return Err(SqpError::InvalidBounds {
                    index: j,
                    lower: lo,
                    upper: up,
                });
            }
        }
        Ok(())
    }

    /// Builds the QP subproblem solver unless the one kept from the last solve fits (same
    /// bound classification and QP settings).
    pub(crate) fn prepare_qp(&mut self, s: &SqpSettings) -> Result<(), SqpError> {
        let layout = BoundLayout::classify(&self.lower, &self.upper);
        if self.layout.as_ref() != Some(&layout) || self.built_qp_settings != s.qp {
            self.qp = Some(QpSubproblem::new(
                s.qp.solver,
                self.n,
                self.meq,
                self.mineq,
                &layout,
                &self.jg_pat,
                &self.jh_pat,
                &self.hess.pattern,
                &self.band_pos,
                false,
            )?);
            self.eqp = None;
            self.layout = Some(layout);
            self.built_qp_settings = s.qp.clone();
        }
        Ok(())
    }

    pub(crate) fn eval_derivatives<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
    ) -> Result<(), SqpError> {
        self.grad.fill(0.0);
        problem.gradient(&self.x, &mut self.grad);
        if let Some(i) = first_non_finite(&self.grad) {
            return Err(SqpError::NonFiniteEvaluation {
                callback: "gradient",
                index: i,
            });
        }
        self.jg_vals.fill(0.0);
        problem.equality_jacobian_values(&self.x, &mut self.jg_vals);
        if let Some(i) = first_non_finite(&self.jg_vals) {
            return Err(SqpError::NonFiniteEvaluation {
                callback: "equality_jacobian_values",
                index: i,
            });
        }
        self.jh_vals.fill(0.0);
        problem.inequality_jacobian_values(&self.x, &mut self.jh_vals);
        if let Some(i) = first_non_finite(&self.jh_vals) {
            return Err(SqpError::NonFiniteEvaluation {
                callback: "inequality_jacobian_values",
                index: i,
            });
        }
        Ok(())
    }

    /// `wn = ∇f + J_gᵀλ + J_hᵀμ` (plus `- z_l + z_u` if `bounds`) at the current point.
    pub(crate) fn lagrangian_grad(&mut self, bounds: bool) {
        self.wn.copy_from_slice(&self.grad);
        mat_t_vec(&self.jg_pat, &self.jg_vals, &self.lam, &mut self.wn);
        mat_t_vec(&self.jh_pat, &self.jh_vals, &self.mu, &mut self.wn);
        if bounds {
            for j in 0..self.n {
                self.wn[j] += self.zu[j] - self.zl[j];
            }
        }
    }

    /// [`Self::kkt`] with the Lagrangian gradient (bounds included) already in `wn`.
    pub(crate) fn kkt_from_gradient(&self) -> KktResiduals {
        let stat = norm_inf(&self.wn);
        let mut compl: f64 = 0.0;
        for i in 0..self.mineq {
            compl = compl.max((self.mu[i] * self.h[i]).abs());
        }
        for j in 0..self.n {
            if self.lower[j] > -INF_BOUND {
                compl = compl.max(self.zl[j] * (self.x[j] - self.lower[j]).abs());
            }
            if self.upper[j] < INF_BOUND {
                compl = compl.max(self.zu[j] * (self.upper[j] - self.x[j]).abs());
            }
        }
        let l1 = |v: &[f64]| v.iter().map(|a| a.abs()).sum::<f64>();
        let nm = (self.meq + self.mineq + 2 * self.n).max(1) as f64;
        let s_d =
            (S_MAX.max((l1(&self.lam) + l1(&self.mu) + l1(&self.zl) + l1(&self.zu)) / nm)) / S_MAX;
        let nc = (self.mineq + 2 * self.n).max(1) as f64;
        let s_c = (S_MAX.max((l1(&self.mu) + l1(&self.zl) + l1(&self.zu)) / nc)) / S_MAX;
        KktResiduals {
            stationarity: stat,
            stationarity_scaled: stat / s_d,
            feasibility: max_violation(&self.g, &self.h),
            complementarity: compl,
            complementarity_scaled: compl / s_c,
        }
    }
}

pub(crate) fn converged(k: &KktResiduals, s: &SqpSettings) -> bool {
    k.stationarity_scaled <= s.tol_stationarity
        && k.feasibility <= s.tol_feasibility
        && k.complementarity_scaled <= s.tol_complementarity
}

/// Name of a value callback that returned a non-finite number.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NonFinite {
    callback: &'static str,
    index: usize,
}

impl NonFinite {
    pub(crate) fn at_start(self) -> SqpError {
        SqpError::NonFiniteEvaluation {
            callback: self.callback,
            index: self.index,
        }
    }
}

/// Evaluates `f`, `g`, `h`; reports the first non-finite output.
pub(crate) fn eval_functions<P: NlpProblem + ?Sized>(
    problem: &P,
    x: &[f64],
    g: &mut [f64],
    h: &mut [f64],
) -> Result<f64, NonFinite> {
    let f = problem.objective(x);
    if !f.is_finite() {
        return Err(NonFinite {
            callback: "objective",
            index: 0,
        });
    }
    g.fill(0.0);
    problem.equalities(x, g);
    if let Some(i) = first_non_finite(g) {
        return Err(NonFinite {
            callback: "equalities",
            index: i,
        });
    }
    h.fill(0.0);
    problem.inequalities(x, h);
    if let Some(i) = first_non_finite(h) {
        return Err(NonFinite {
            callback: "inequalities",
            index: i,
        });
    }
    Ok(f)
}
