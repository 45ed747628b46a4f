//! QP Hessian assembly and convexification ("inertia by trying").
//!
//! The QP Hessian lives on one fixed upper-triangular pattern made of the union of
//! the Lagrangian-Hessian pattern, the full diagonal, the pattern of `J_gᵀ J_g + J_hᵀ J_h`
//! (augmented convexification), `J_rᵀ J_r` (Gauss-Newton) or the dense triangle (BFGS).
//! Positive definiteness of a candidate `B = H + σ Jₐᵀ Jₐ + δ I` is tested with a sparse
//! `LDLᵀ` factorisation (Clarabel's QDLDL, AMD ordering, symbolic analysis done once):
//! `B ≻ 0` iff the factorisation succeeds with `n` positive pivots.

use clarabel::algebra::CscMatrix;
use clarabel::qdldl::{QDLDLFactorisation, QDLDLSettings};

use super::problem::{NlpProblem, PatternEntry};
use super::settings::{HessianMode, SqpSettings};
use super::sparse::{first_non_finite, upper, CscPattern, GramMap};
use super::status::SqpError;

/// Outcome of the convexification.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Convexification {
    /// Weight of `Jₐᵀ Jₐ`.
    pub sigma: f64,
    /// Diagonal shift.
    pub delta: f64,
}

pub(crate) struct HessianWorkspace {
    n: usize,
    mode: HessianMode,
    /// Upper-triangular n x n pattern of the QP Hessian.
    pub pattern: CscPattern,
    diag_pos: Vec<usize>,
    hess_map: Vec<usize>,
    hess_vals: Vec<f64>,
    gn: Option<(GramMap, Vec<f64>)>,
    aug_eq: Option<GramMap>,
    aug_ineq: Option<GramMap>,
    active: Vec<f64>,
    bfgs: Option<Bfgs>,
    /// H (mode dependent), before convexification.
    base: Vec<f64>,
    /// Jₐᵀ Jₐ values.
    aug: Vec<f64>,
    /// Final QP Hessian values (upper CSC order).
    pub values: Vec<f64>,
    ldl: Option<QDLDLFactorisation<f64>>,
    all_idx: Vec<usize>,
    last_delta: f64,
}

pub(crate) struct Bfgs {
    /// Dense symmetric B (row major).
    b: Vec<f64>,
    pos: Vec<usize>,
    bs: Vec<f64>,
    r: Vec<f64>,
    first: bool,
}

impl HessianWorkspace {
    pub fn new<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: &SqpSettings,
        hess_pattern: Vec<PatternEntry>,
        jg_pattern: &[PatternEntry],
        jh_pattern: &[PatternEntry],
        res_pattern: Vec<PatternEntry>,
    ) -> Result<Self, SqpError> {
        let n = problem.num_variables();
        let mode = settings.hessian;
        let mut entries: Vec<PatternEntry> = (0..n).map(|i| (i, i)).collect();
        let use_hess = match mode {
            HessianMode::Exact => true,
            HessianMode::GaussNewton {
                constraint_curvature,
            } => constraint_curvature,
            HessianMode::DampedBfgs => false,
        };
        let hess_pattern = if use_hess { hess_pattern } else { Vec::new() };
        entries.extend(hess_pattern.iter().map(|&(r, c)| upper(r, c)));
        let mut gn = None;
        let mut gn_entries = Vec::new();
        if let HessianMode::GaussNewton { .. } = mode {
            if problem.num_residuals() == 0 || res_pattern.is_empty() {
                return Err(SqpError::UnsupportedMode {
                    mode: "GaussNewton",
                    needs: "num_residuals() > 0 and a residual Jacobian pattern",
                });
            }
            let (map, e) = GramMap::new(&res_pattern);
            gn_entries = e;
            entries.extend_from_slice(&gn_entries);
            gn = Some((map, vec![0.0; res_pattern.len()]));
        }
        let (mut aug_eq, mut aug_ineq) = (None, None);
        let (mut eq_entries, mut ineq_entries) = (Vec::new(), Vec::new());
        if settings.augmented_convexification {
            if !jg_pattern.is_empty() {
                let (map, e) = GramMap::new(jg_pattern);
                eq_entries = e;
                entries.extend_from_slice(&eq_entries);
                aug_eq = Some(map);
            }
            if !jh_pattern.is_empty() {
                let (map, e) = GramMap::new(jh_pattern);
                ineq_entries = e;
                entries.extend_from_slice(&ineq_entries);
                aug_ineq = Some(map);
            }
        }
        if mode == HessianMode::DampedBfgs {
            for j in 0..n {
                for i in 0..=j {
                    entries.push((i, j));
                }
            }
        }
        let pattern = CscPattern::from_entries(n, n, &entries);
        let diag_pos = pattern.positions(&(0..n).map(|i| (i, i)).collect::<Vec<_>>());
        let hess_map = pattern.positions(
            &hess_pattern
                .iter()
                .map(|&(r, c)| upper(r, c))
                .collect::<Vec<_>>(),
        );
        if let Some((map, _)) = gn.as_mut() {
            map.set_positions(&pattern.positions(&gn_entries));
        }
        if let Some(map) = aug_eq.as_mut() {
            map.set_positions(&pattern.positions(&eq_entries));
        }
        if let Some(map) = aug_ineq.as_mut() {
            map.set_positions(&pattern.positions(&ineq_entries));
        }
        let bfgs = if mode == HessianMode::DampedBfgs {
            let mut b = vec![0.0; n * n];
            let mut pos = vec![0usize; n * n];
            for i in 0..n {
                b[i * n + i] = 1.0;
                for j in i..n {
                    pos[i * n + j] = pattern.position(i, j).unwrap_or(0);
                }
            }
            Some(Bfgs {
                b,
                pos,
                bs: vec![0.0; n],
                r: vec![0.0; n],
                first: true,
            })
        } else {
            None
        };
        let nnz = pattern.nnz();
        let nh = hess_pattern.len();
        // symbolic LDL of the pattern (numerically: identity on the diagonal)
        let ldl = if n > 0 {
            let mut m: CscMatrix<f64> = pattern.to_clarabel();
            for &p in &diag_pos {
                m.nzval[p] = 1.0;
            }
            let opts = QDLDLSettings::<f64> {
                regularize_enable: false,
                logical: true,
                ..QDLDLSettings::default()
            };
            QDLDLFactorisation::new(&m, Some(opts)).ok()
        } else {
            None
        };
        Ok(Self {
            n,
            mode,
            pattern,
            diag_pos,
            hess_map,
            hess_vals: vec![0.0; nh],
            gn,
            aug_eq,
            aug_ineq,
            active: vec![0.0; problem.num_inequalities()],
            bfgs,
            base: vec![0.0; nnz],
            aug: vec![0.0; nnz],
            values: vec![0.0; nnz],
            ldl,
            all_idx: (0..nnz).collect(),
            last_delta: 0.0,
        })
    }

    /// Forget the shift memory (new solve).
    pub fn reset(&mut self) {
        self.last_delta = 0.0;
        if let Some(b) = self.bfgs.as_mut() {
            b.reset(self.n);
        }
    }

    /// Assembles the unconvexified Hessian `base` at `x` with multipliers `lambda`, `mu`.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x: &[f64],
        lambda: &[f64],
        mu: &[f64],
    ) -> Result<(), SqpError> {
        self.base.fill(0.0);
        match self.mode {
            HessianMode::Exact => {
                self.eval_hess(problem, x, 1.0, lambda, mu)?;
            }
            HessianMode::GaussNewton {
                constraint_curvature,
            } => {
                if constraint_curvature {
                    self.eval_hess(problem, x, 0.0, lambda, mu)?;
                }
                if let Some((map, vals)) = self.gn.as_mut() {
                    vals.fill(0.0);
                    problem.residual_jacobian_values(x, vals);
                    if let Some(i) = first_non_finite(vals) {
                        return Err(SqpError::NonFiniteEvaluation {
                            callback: "residual_jacobian_values",
                            index: i,
                        });
                    }
                    map.accumulate(vals, None, &mut self.base);
                }
            }
            HessianMode::DampedBfgs => {
                if let Some(b) = self.bfgs.as_ref() {
                    let n = self.n;
                    for i in 0..n {
                        for j in i..n {
                            self.base[b.pos[i * n + j]] = b.b[i * n + j];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn eval_hess<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &P,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        mu: &[f64],
    ) -> Result<(), SqpError> {
        self.hess_vals.fill(0.0);
        problem.hessian_values(x, obj_factor, lambda, mu, &mut self.hess_vals);
        if let Some(i) = first_non_finite(&self.hess_vals) {
            return Err(SqpError::NonFiniteEvaluation {
                callback: "hessian_values",
                index: i,
            });
        }
        for (k, &v) in self.hess_vals.iter().enumerate() {
            self.base[self.hess_map[k]] += v;
        }
        Ok(())
    }

    /// Makes the QP Hessian positive definite; writes it to `values`.
    ///
    /// Tries, in order: `H`; `H + σ Jₐᵀ Jₐ` for growing `σ` (if enabled and constraints
    /// exist); `H + σ Jₐᵀ Jₐ + δ I` for growing `δ` (IPOPT-like `δ` memory).
    /// `active[i] != 0` marks inequality rows counted in `Jₐ`.
    #[allow(clippy::too_many_arguments)]
    pub fn convexify(
        &mut self,
        settings: &SqpSettings,
        jg_vals: &[f64],
        jh_vals: &[f64],
        active_ineq: impl Fn(usize) -> bool,
    ) -> Option<Convexification> {
        if self.n == 0 {
            return Some(Convexification {
                sigma: 0.0,
                delta: 0.0,
            });
        }
        if settings.trust_gauss_newton
            && self.mode
                == (HessianMode::GaussNewton {
                    constraint_curvature: false,
                })
        {
            // J_rᵀ J_r is positive semidefinite by construction: no factorisation needed
            self.values.copy_from_slice(&self.base);
            if self.values.iter().all(|v| v.is_finite()) {
                self.last_delta = 0.0;
                return Some(Convexification {
                    sigma: 0.0,
                    delta: 0.0,
                });
            }
        }
        if self.try_pd(0.0, 0.0) {
            self.last_delta = 0.0;
            return Some(Convexification {
                sigma: 0.0,
                delta: 0.0,
            });
        }
        // augmented Lagrangian-type convexification
        let mut sigma = 0.0;
        let have_aug = self.aug_eq.is_some() || self.aug_ineq.is_some();
        if have_aug {
            self.aug.fill(0.0);
            if let Some(m) = self.aug_eq.as_mut() {
                m.accumulate(jg_vals, None, &mut self.aug);
            }
            if let Some(m) = self.aug_ineq.as_mut() {
                for (i, a) in self.active.iter_mut().enumerate() {
                    *a = if active_ineq(i) { 1.0 } else { 0.0 };
                }
                m.accumulate(jh_vals, Some(&self.active), &mut self.aug);
            }
            let hmax = self
                .diag_pos
                .iter()
                .fold(0.0f64, |m, &p| m.max(self.base[p].abs()));
            let amax = self
                .diag_pos
                .iter()
                .fold(0.0f64, |m, &p| m.max(self.aug[p]));
            if amax > 0.0 {
                let sigma0 = hmax.max(1e-2) / amax;
                let mut s = sigma0;
                while s <= sigma0 * settings.augmented_max_factor * (1.0 + 1e-12) {
                    if self.try_pd(s, 0.0) {
                        self.last_delta = 0.0;
                        return Some(Convexification {
                            sigma: s,
                            delta: 0.0,
                        });
                    }
                    sigma = s;
                    s *= 100.0;
                }
            }
        }
        let mut delta = if self.last_delta == 0.0 {
            settings.reg_first
        } else {
            (self.last_delta * settings.reg_decrease).max(settings.reg_min)
        };
        while delta <= settings.reg_max {
            if self.try_pd(sigma, delta) {
                self.last_delta = delta;
                return Some(Convexification { sigma, delta });
            }
            delta *= settings.reg_increase;
        }
        None
    }

    /// More diagonal shift after the QP turned out unbounded (numerically flat model).
    pub fn bump(&mut self, settings: &SqpSettings, sigma: f64) -> Option<Convexification> {
        let mut delta = self.last_delta.max(settings.reg_first) * 100.0;
        while delta <= settings.reg_max {
            if self.try_pd(sigma, delta) {
                self.last_delta = delta;
                return Some(Convexification { sigma, delta });
            }
            delta *= settings.reg_increase;
        }
        None
    }

    /// Weight (0 or 1) of inequality row `i` in the last augmented convexification.
    pub fn active_weight(&self, i: usize) -> f64 {
        self.active.get(i).copied().unwrap_or(0.0)
    }

    /// `dᵀ H d` with the unconvexified Hessian `H`.
    pub fn base_quad(&self, d: &[f64]) -> f64 {
        let mut q = 0.0;
        for j in 0..self.n {
            for k in self.pattern.colptr[j]..self.pattern.colptr[j + 1] {
                let i = self.pattern.rowval[k];
                let t = self.base[k] * d[i] * d[j];
                q += if i == j { t } else { 2.0 * t };
            }
        }
        q
    }

    fn try_pd(&mut self, sigma: f64, delta: f64) -> bool {
        for k in 0..self.values.len() {
            self.values[k] = self.base[k]
                + if sigma != 0.0 {
                    sigma * self.aug[k]
                } else {
                    0.0
                };
        }
        for &p in &self.diag_pos {
            self.values[p] += delta;
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            return false;
        }
        match self.ldl.as_mut() {
            Some(ldl) => {
                ldl.update_values(&self.all_idx, &self.values);
                ldl.refactor().is_ok() && ldl.positive_inertia() == self.n
            }
            None => false,
        }
    }

    /// Damped BFGS update with `s = x⁺ - x`, `y = ∇L(x⁺) - ∇L(x)` (same multipliers).
    pub fn bfgs_update(&mut self, s: &[f64], y: &[f64]) {
        if let Some(b) = self.bfgs.as_mut() {
            b.update(self.n, s, y);
        }
    }
}

impl Bfgs {
    fn reset(&mut self, n: usize) {
        self.b.fill(0.0);
        for i in 0..n {
            self.b[i * n + i] = 1.0;
        }
        self.first = true;
    }

    fn update(&mut self, n: usize, s: &[f64], y: &[f64]) {
        let ss: f64 = s.iter().map(|v| v * v).sum();
        if ss <= 1e-300 {
            return;
        }
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        if self.first {
            self.first = false;
            let yy: f64 = y.iter().map(|v| v * v).sum();
            if sy > 0.0 && yy > 0.0 {
                let scale = yy / sy;
                self.b.fill(0.0);
                for i in 0..n {
                    self.b[i * n + i] = scale;
                }
            }
        }
        for i in 0..n {
            self.bs[i] = (0..n).map(|j| self.b[i * n + j] * s[j]).sum();
        }
        let sbs: f64 = s.iter().zip(&self.bs).map(|(a, b)| a * b).sum();
        if sbs <= 0.0 || !sbs.is_finite() {
            return;
        }
        // Powell damping
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        for i in 0..n {
            self.r[i] = theta * y[i] + (1.0 - theta) * self.bs[i];
        }
        let sr: f64 = s.iter().zip(&self.r).map(|(a, b)| a * b).sum();
        if sr <= 0.0 || !sr.is_finite() {
            return;
        }
        for i in 0..n {
            for j in 0..n {
                self.b[i * n + j] += -self.bs[i] * self.bs[j] / sbs + self.r[i] * self.r[j] / sr;
            }
        }
    }
}
