//! Finite-difference check of a problem's derivative callbacks.
//!
//! Central differences with step `hⱼ = step · max(1, |xⱼ|)` compare
//! - the gradient against `objective`,
//! - both constraint Jacobians against `equalities` / `inequalities`,
//! - the Lagrangian Hessian against differences of the *analytic* Lagrangian gradient
//!   `σ∇f + J_gᵀλ + J_hᵀμ` (so it checks `hessian_values` given correct first derivatives),
//! - the residual Jacobian (Gauss-Newton problems) against `residuals`.
//!
//! Entries are compared densely, so entries missing from a declared pattern are found too.
//! Meant for tests and model development (it costs `O(n)` evaluations and dense storage).

use super::problem::{NlpProblem, PatternEntry};
use super::sparse::{first_non_finite, validate_pattern};
use super::status::SqpError;

/// Settings of [`check_derivatives`].
#[derive(Clone, Debug, PartialEq)]
pub struct DerivativeCheckSettings {
    /// Relative finite-difference step. Default `1e-6`.
    pub step: f64,
    /// Objective factor `σ` of the Lagrangian Hessian. Default `1.0`.
    pub obj_factor: f64,
    /// Equality multipliers for the Hessian check (`None` = all ones).
    pub lambda: Option<Vec<f64>>,
    /// Inequality multipliers for the Hessian check (`None` = all ones).
    pub mu: Option<Vec<f64>>,
    /// An entry fails when `|analytic - fd| > tolerance · max(1, |fd|)`. Default `1e-5`.
    pub tolerance: f64,
    /// Check `hessian_values` (skip for problems without exact Hessians). Default `true`.
    pub check_hessian: bool,
}

impl Default for DerivativeCheckSettings {
    fn default() -> Self {
        Self {
            step: 1e-6,
            obj_factor: 1.0,
            lambda: None,
            mu: None,
            tolerance: 1e-5,
            check_hessian: true,
        }
    }
}

/// Comparison result for one derivative (matrix or vector).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MatrixCheck {
    /// Whether this derivative was checked (false when it has no rows or was skipped).
    pub checked: bool,
    /// Largest `|analytic - fd|`.
    pub max_abs_error: f64,
    /// Largest `|analytic - fd| / max(1, |fd|)`.
    pub max_rel_error: f64,
    /// `(row, col)` of the largest relative error (`row = 0` for the gradient).
    pub worst: Option<(usize, usize)>,
    /// Analytic value at `worst`.
    pub worst_analytic: f64,
    /// Finite-difference value at `worst`.
    pub worst_fd: f64,
    /// Entries outside the declared pattern whose finite difference exceeds the tolerance.
    pub missing_from_pattern: usize,
    /// First such entry.
    pub first_missing: Option<(usize, usize)>,
    /// Number of failing entries (see [`DerivativeCheckSettings::tolerance`]).
    pub failures: usize,
}

impl MatrixCheck {
    /// No failing entries.
    pub fn passed(&self) -> bool {
        self.failures == 0
    }
}

/// Report of [`check_derivatives`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DerivativeReport {
    /// Objective gradient.
    pub gradient: MatrixCheck,
    /// Equality Jacobian.
    pub equality_jacobian: MatrixCheck,
    /// Inequality Jacobian.
    pub inequality_jacobian: MatrixCheck,
    /// Lagrangian Hessian (lower and upper triangle compared).
    pub hessian: MatrixCheck,
    /// Residual Jacobian (Gauss-Newton problems).
    pub residual_jacobian: MatrixCheck,
}

impl DerivativeReport {
    /// All checked derivatives passed.
    pub fn passed(&self) -> bool {
        [
            &self.gradient,
            &self.equality_jacobian,
            &self.inequality_jacobian,
            &self.hessian,
            &self.residual_jacobian,
        ]
        .iter()
        .all(|c| c.passed())
    }

    /// Largest relative error over all checked derivatives.
    pub fn max_rel_error(&self) -> f64 {
        [
            &self.gradient,
            &self.equality_jacobian,
            &self.inequality_jacobian,
            &self.hessian,
            &self.residual_jacobian,
        ]
        .iter()
        .fold(0.0, |m, c| m.max(c.max_rel_error))
    }
}

fn dense_from(
    pattern: &[PatternEntry],
    values: &[f64],
    ncols: usize,
    out: &mut [f64],
    present: &mut [bool],
    symmetric: bool,
) {
    out.fill(0.0);
    present.fill(false);
    for (&(r, c), &v) in pattern.iter().zip(values) {
        out[r * ncols + c] += v;
        present[r * ncols + c] = true;
        if symmetric && r != c {
            out[c * ncols + r] += v;
            present[c * ncols + r] = true;
        }
    }
}

fn compare(analytic: &[f64], present: &[bool], fd: &[f64], ncols: usize, tol: f64) -> MatrixCheck {
    let mut c = MatrixCheck {
        checked: true,
        ..Default::default()
    };
    for k in 0..analytic.len() {
        let (a, f) = (analytic[k], fd[k]);
        let abs = (a - f).abs();
        let rel = abs / f.abs().max(1.0);
        let (r, col) = (k / ncols.max(1), k % ncols.max(1));
        if abs > c.max_abs_error {
            c.max_abs_error = abs;
        }
        if rel > c.max_rel_error || (c.worst.is_none() && rel > 0.0) {
            c.max_rel_error = c.max_rel_error.max(rel);
            c.worst = Some((r, col));
            c.worst_analytic = a;
            c.worst_fd = f;
        }
        if rel > tol {
            c.failures += 1;
            if !present[k] {
                c.missing_from_pattern += 1;
                if c.first_missing.is_none() {
                    c.first_missing = Some((r, col));
                }
            }
        }
    }
    c
}

fn finite_or(what: &'static str, v: &[f64]) -> Result<(), SqpError> {
    match first_non_finite(v) {
        Some(i) => Err(SqpError::NonFiniteEvaluation {
            callback: what,
            index: i,
        }),
        None => Ok(()),
    }
}

/// Checks the derivative callbacks of `problem` at `x` by central finite differences.
///
/// Returns an error for bad input (wrong `x` length, non-finite `x` or multipliers,
/// out-of-range patterns, non-finite callback values at `x`).
pub fn check_derivatives<P: NlpProblem + ?Sized>(
    problem: &P,
    x: &[f64],
    settings: &DerivativeCheckSettings,
) -> Result<DerivativeReport, SqpError> {
    let n = problem.num_variables();
    let meq = problem.num_equalities();
    let mineq = problem.num_inequalities();
    let nres = problem.num_residuals();
    if x.len() != n {
        return Err(SqpError::DimensionMismatch {
            what: "x",
            expected: n,
            got: x.len(),
        });
    }
    if let Some(i) = first_non_finite(x) {
        return Err(SqpError::NonFiniteInput {
            what: "x",
            index: i,
        });
    }
    if !(settings.step > 0.0 && settings.step.is_finite()) {
        return Err(SqpError::InvalidSettings {
            name: "step",
            reason: "must be positive and finite",
        });
    }
    let lambda = settings.lambda.clone().unwrap_or_else(|| vec![1.0; meq]);
    let mu = settings.mu.clone().unwrap_or_else(|| vec![1.0; mineq]);
    if lambda.len() != meq {
        return Err(SqpError::DimensionMismatch {
            what: "lambda",
            expected: meq,
            got: lambda.len(),
        });
    }
    if mu.len() != mineq {
        return Err(SqpError::DimensionMismatch {
            what: "mu",
            expected: mineq,
            got: mu.len(),
        });
    }
    if let Some(i) = first_non_finite(&lambda) {
        return Err(SqpError::NonFiniteInput {
            what: "lambda",
            index: i,
        });
    }
    if let Some(i) = first_non_finite(&mu) {
        return Err(SqpError::NonFiniteInput {
            what: "mu",
            index: i,
        });
    }
    let jg_pat = problem.equality_jacobian_pattern();
    let jh_pat = problem.inequality_jacobian_pattern();
    validate_pattern(&jg_pat, meq, n, "equality jacobian")?;
    validate_pattern(&jh_pat, mineq, n, "inequality jacobian")?;
    let hess_pat = if settings.check_hessian {
        problem.hessian_pattern()
    } else {
        Vec::new()
    };
    validate_pattern(&hess_pat, n, n, "hessian")?;
    let res_pat = if nres > 0 {
        problem.residual_jacobian_pattern()
    } else {
        Vec::new()
    };
    validate_pattern(&res_pat, nres, n, "residual jacobian")?;

    let step = |xj: f64| settings.step * xj.abs().max(1.0);
    let mut xp = x.to_vec();
    let mut report = DerivativeReport::default();
    let tol = settings.tolerance;

    // analytic first derivatives at x
    let mut grad = vec![0.0; n];
    problem.gradient(x, &mut grad);
    finite_or("gradient", &grad)?;
    let mut jg_vals = vec![0.0; jg_pat.len()];
    problem.equality_jacobian_values(x, &mut jg_vals);
    finite_or("equality_jacobian_values", &jg_vals)?;
    let mut jh_vals = vec![0.0; jh_pat.len()];
    problem.inequality_jacobian_values(x, &mut jh_vals);
    finite_or("inequality_jacobian_values", &jh_vals)?;

    // gradient
    {
        let mut fd = vec![0.0; n];
        for j in 0..n {
            let hj = step(x[j]);
            xp[j] = x[j] + hj;
            let fp = problem.objective(&xp);
            xp[j] = x[j] - hj;
            let fm = problem.objective(&xp);
            xp[j] = x[j];
            fd[j] = (fp - fm) / (2.0 * hj);
        }
        finite_or("objective", &fd)?;
        report.gradient = compare(&grad, &vec![true; n], &fd, n, tol);
    }

    // generic Jacobian check for (m rows, values fn, pattern)
    let jac_check = |m: usize,
                     pat: &[PatternEntry],
                     vals: &[f64],
                     name: &'static str,
                     eval: &dyn Fn(&[f64], &mut [f64])|
     -> Result<MatrixCheck, SqpError> {
        if m == 0 {
            return Ok(MatrixCheck::default());
        }
        let mut analytic = vec![0.0; m * n];
        let mut present = vec![false; m * n];
        dense_from(pat, vals, n, &mut analytic, &mut present, false);
        let mut fd = vec![0.0; m * n];
        let (mut cp, mut cm) = (vec![0.0; m], vec![0.0; m]);
        let mut xp = x.to_vec();
        for j in 0..n {
            let hj = step(x[j]);
            xp[j] = x[j] + hj;
            cp.fill(0.0);
            eval(&xp, &mut cp);
            xp[j] = x[j] - hj;
            cm.fill(0.0);
            eval(&xp, &mut cm);
            xp[j] = x[j];
            for i in 0..m {
                fd[i * n + j] = (cp[i] - cm[i]) / (2.0 * hj);
            }
        }
        finite_or(name, &fd)?;
        Ok(compare(&analytic, &present, &fd, n, tol))
    };
    report.equality_jacobian = jac_check(meq, &jg_pat, &jg_vals, "equalities", &|z, out| {
        problem.equalities(z, out)
    })?;
    report.inequality_jacobian = jac_check(mineq, &jh_pat, &jh_vals, "inequalities", &|z, out| {
        problem.inequalities(z, out)
    })?;
    if nres > 0 && !res_pat.is_empty() {
        let mut rv = vec![0.0; res_pat.len()];
        problem.residual_jacobian_values(x, &mut rv);
        finite_or("residual_jacobian_values", &rv)?;
        report.residual_jacobian = jac_check(nres, &res_pat, &rv, "residuals", &|z, out| {
            problem.residuals(z, out)
        })?;
    }

    // Hessian of the Lagrangian vs differences of the analytic Lagrangian gradient
    if settings.check_hessian && n > 0 {
        let mut hv = vec![0.0; hess_pat.len()];
        problem.hessian_values(x, settings.obj_factor, &lambda, &mu, &mut hv);
        finite_or("hessian_values", &hv)?;
        let mut analytic = vec![0.0; n * n];
        let mut present = vec![false; n * n];
        dense_from(&hess_pat, &hv, n, &mut analytic, &mut present, true);
        let lag_grad =
            |z: &[f64], out: &mut [f64], gbuf: &mut [f64], jgb: &mut [f64], jhb: &mut [f64]| {
                gbuf.fill(0.0);
                problem.gradient(z, gbuf);
                jgb.fill(0.0);
                problem.equality_jacobian_values(z, jgb);
                jhb.fill(0.0);
                problem.inequality_jacobian_values(z, jhb);
                for j in 0..n {
                    out[j] = settings.obj_factor * gbuf[j];
                }
                for (&(r, c), &v) in jg_pat.iter().zip(jgb.iter()) {
                    out[c] += v * lambda[r];
                }
                for (&(r, c), &v) in jh_pat.iter().zip(jhb.iter()) {
                    out[c] += v * mu[r];
                }
            };
        let mut fd = vec![0.0; n * n];
        let (mut lp, mut lm) = (vec![0.0; n], vec![0.0; n]);
        let mut gbuf = vec![0.0; n];
        let mut jgb = vec![0.0; jg_pat.len()];
        let mut jhb = vec![0.0; jh_pat.len()];
        for j in 0..n {
            let hj = step(x[j]);
            xp[j] = x[j] + hj;
            lag_grad(&xp, &mut lp, &mut gbuf, &mut jgb, &mut jhb);
            xp[j] = x[j] - hj;
            lag_grad(&xp, &mut lm, &mut gbuf, &mut jgb, &mut jhb);
            xp[j] = x[j];
            for i in 0..n {
                fd[i * n + j] = (lp[i] - lm[i]) / (2.0 * hj);
            }
        }
        finite_or("gradient/jacobian (hessian check)", &fd)?;
        report.hessian = compare(&analytic, &present, &fd, n, tol);
    }
    Ok(report)
}
