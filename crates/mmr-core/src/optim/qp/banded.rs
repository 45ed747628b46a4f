//! A primal-dual interior-point QP solver for banded problems (the NMPC's structure).
//!
//! The SQP step QP of a receding-horizon problem has a special shape: with the variables
//! ordered stage by stage, every constraint row and every Hessian entry couples at most
//! two neighbouring stages, so `H + Aᵀ W A` is a band matrix of half-bandwidth
//! `2 · stage size - 1` for every diagonal `W`. This module solves
//!
//! ```text
//!   min ½ dᵀH d + cᵀd (+ ρ 1ᵀt)   s.t.  A d (- t) <= b,  (t >= 0,)  lb <= d <= ub
//! ```
//!
//! (the elastic slacks `t` only in elastic mode) with Mehrotra's predictor-corrector
//! method on the *normal equations*: each iteration eliminates the slacks, the row
//! multipliers and the elastic variables (all diagonal), assembles
//! `M = H + Aᵀ D⁻¹ A + bound terms` in band storage and factorises it with a banded
//! Cholesky (`O(n b²)` flops instead of a general sparse `LDLᵀ` of the full KKT matrix of
//! size `n + rows`). This is the same elimination a Riccati recursion performs on the
//! stage-wise KKT system; the band form needs no knowledge of the stages beyond the
//! variable order. That order is the problem's
//! [`elimination_order`](super::NlpProblem::elimination_order) when it gives one: only
//! the band matrix is permuted, every vector stays in the problem's variable order.
//!
//! A static regularisation `δ I` (`δ = 1e-11 (1 + max H_ii)`, grown by 100 while a pivot
//! fails) keeps the factorisation defined when `H` is only semidefinite; when it had to
//! grow, iterative refinement against the unshifted matrix removes its effect on the
//! direction. The elimination runs only over the matrix envelope (the first structural
//! column of every row), so the zeros at the start of each band row cost nothing.
//!
//! The first QP of an SQP solve starts from Mehrotra's least-squares point; later ones
//! (and every QP of a solve given a dual guess) start from `d = 0` with the current
//! slacks and the SQP's multipliers ([`BandedQp::set_dual_hint`]), which saves a quarter
//! of the iterations on the NMPC. Primal infeasibility is detected by a Farkas
//! certificate read off the diverging row multipliers; it is what makes the SQP switch to
//! its elastic QP. Round-off in the normal equations can stop the residuals short of a
//! very tight tolerance: the solve then ends `AlmostSolved` (1e-6 relative) instead of
//! running to the iteration limit.

use super::{BoundLayout, QpOutcome, QpStatus};
use crate::optim::band::{band_sym_mul, dot, BandCholesky};
use crate::optim::problem::PatternEntry;
use crate::optim::settings::QpSettings;
use crate::optim::sparse::{norm_inf, CscPattern};

/// Smallest slack and multiplier of a warm start (measured on the case-1 NMPC: 1e-2
/// saves a quarter of the interior-point iterations; 1e-1 and 1e-3 to 1e-4 save less).
const WARM_START_MARGIN: f64 = 1e-2;

/// Step-to-boundary ratio `max α in (0, 1]` with `v + α dv >= 0`.
fn max_step(v: &[f64], dv: &[f64], mut alpha: f64) -> f64 {
    for (&a, &b) in v.iter().zip(dv) {
        if a + alpha * b < 0.0 {
            alpha = -a / b;
        }
    }
    alpha
}

/// Largest `α <= alpha` with `v + α dv >= (1 - tau) v` (fraction to the boundary).
fn max_step_fraction(v: &[f64], dv: &[f64], tau: f64, mut alpha: f64) -> f64 {
    for (&a, &b) in v.iter().zip(dv) {
        if b < 0.0 && alpha * b < -tau * a {
            alpha = -tau * a / b;
        }
    }
    alpha
}

/// The banded QP subproblem of the SQP (same data interface as the Clarabel one).
pub(crate) struct BandedQp {
    n: usize,
    m: usize,
    bw: usize,
    elastic: bool,
    layout: BoundLayout,
    free: Vec<bool>,
    // A in CSR, columns sorted within a row
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    jh_slot: Vec<usize>,
    // the rows of A in band coordinates: band rows of the columns, ascending within a row,
    // and the matching values (copied from `vals` by `set_jacobian`)
    band_cols: Vec<usize>,
    band_slot: Vec<usize>,
    band_vals: Vec<f64>,
    // band row of every variable (the problem's elimination order), fixed variables in
    // band order, and a band-order work vector
    pos: Vec<usize>,
    free_band: Vec<bool>,
    band_rhs: Vec<f64>,
    band_work: Vec<f64>,
    // H entries (upper CSC pattern order) as `(row, col)` with `row >= col`
    h_ij: Vec<(usize, usize)>,
    h_vals: Vec<f64>,
    // problem vectors
    c: Vec<f64>,
    rho: f64,
    b: Vec<f64>,
    ub: Vec<f64>,
    lb: Vec<f64>,
    // iterate
    d: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
    w: Vec<f64>,
    su: Vec<f64>,
    zu: Vec<f64>,
    sl: Vec<f64>,
    zl: Vec<f64>,
    // directions (affine and combined)
    dd: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    dt: Vec<f64>,
    dw: Vec<f64>,
    dsu: Vec<f64>,
    dzu: Vec<f64>,
    dsl: Vec<f64>,
    dzl: Vec<f64>,
    // residuals and work
    rd: Vec<f64>,
    rp: Vec<f64>,
    rt: Vec<f64>,
    ru: Vec<f64>,
    rl: Vec<f64>,
    rs: Vec<f64>,
    rtw: Vec<f64>,
    rsu: Vec<f64>,
    rsl: Vec<f64>,
    dr: Vec<f64>,
    winv: Vec<f64>,
    iz: Vec<f64>,
    iw: Vec<f64>,
    isu: Vec<f64>,
    isl: Vec<f64>,
    er: Vec<f64>,
    rhs: Vec<f64>,
    work: Vec<f64>,
    band: Vec<f64>,
    chol: BandCholesky,
    hint_z: Vec<f64>,
    hint_zu: Vec<f64>,
    hint_zl: Vec<f64>,
    use_hint: bool,
    hdiag_max: f64,
    shift: f64,
    base_shift: f64,
}

impl BandedQp {
    /// Builds the solver for fixed patterns. `bw` is the half-bandwidth from [`bandwidth`].
    pub fn new(
        n: usize,
        mineq: usize,
        layout: &BoundLayout,
        jh_pattern: &[PatternEntry],
        hess_pattern: &CscPattern,
        pos: &[usize],
        bw: usize,
        elastic: bool,
    ) -> Self {
        // CSR of A (duplicates merged) = CSC of Aᵀ
        let transposed: Vec<PatternEntry> = jh_pattern.iter().map(|&(r, c)| (c, r)).collect();
        let csr = CscPattern::from_entries(n, mineq, &transposed);
        let jh_slot = csr.positions(&transposed);
        let (row_ptr, cols) = (csr.colptr, csr.rowval);
        let w = bw + 1;
        // the rows of A in band coordinates
        let mut band_cols = Vec::with_capacity(cols.len());
        let mut band_slot = Vec::with_capacity(cols.len());
        for r in 0..mineq {
            let mut row: Vec<(usize, usize)> = (row_ptr[r]..row_ptr[r + 1])
                .map(|q| (pos[cols[q]], q))
                .collect();
            row.sort_unstable();
            band_cols.extend(row.iter().map(|&(b, _)| b));
            band_slot.extend(row.iter().map(|&(_, q)| q));
        }
        // H entries, and the envelope: the first band column of each band row of
        // H + AᵀA (and the diagonal)
        let mut h_ij = Vec::with_capacity(hess_pattern.rowval.len());
        let mut first: Vec<usize> = (0..n).collect();
        for c in 0..hess_pattern.ncols {
            for &r in &hess_pattern.rowval[hess_pattern.colptr[c]..hess_pattern.colptr[c + 1]] {
                h_ij.push((r.max(c), r.min(c)));
                let (i, j) = (pos[r].max(pos[c]), pos[r].min(pos[c]));
                first[i] = first[i].min(j);
            }
        }
        for r in 0..mineq {
            let row = &band_cols[row_ptr[r]..row_ptr[r + 1]];
            if let Some(&cmin) = row.first() {
                for &c in row {
                    first[c] = first[c].min(cmin);
                }
            }
        }
        let mut free = vec![true; n];
        let mut free_band = vec![true; n];
        for &j in &layout.fixed {
            free[j] = false;
            free_band[pos[j]] = false;
        }
        let (nu, nl) = (layout.upper.len(), layout.lower.len());
        let me = if elastic { mineq } else { 0 };
        let z = |k: usize| vec![0.0; k];
        Self {
            n,
            m: mineq,
            bw,
            elastic,
            layout: layout.clone(),
            free,
            vals: z(cols.len()),
            band_vals: z(cols.len()),
            band_cols,
            band_slot,
            pos: pos.to_vec(),
            free_band,
            band_rhs: z(n),
            band_work: z(n),
            row_ptr,
            cols,
            jh_slot,
            h_vals: z(h_ij.len()),
            h_ij,
            c: z(n),
            rho: 0.0,
            b: z(mineq),
            ub: z(nu),
            lb: z(nl),
            d: z(n),
            s: z(mineq),
            z: z(mineq),
            t: z(me),
            w: z(me),
            su: z(nu),
            zu: z(nu),
            sl: z(nl),
            zl: z(nl),
            dd: z(n),
            ds: z(mineq),
            dz: z(mineq),
            dt: z(me),
            dw: z(me),
            dsu: z(nu),
            dzu: z(nu),
            dsl: z(nl),
            dzl: z(nl),
            rd: z(n),
            rp: z(mineq),
            rt: z(me),
            ru: z(nu),
            rl: z(nl),
            rs: z(mineq),
            rtw: z(me),
            rsu: z(nu),
            rsl: z(nl),
            dr: z(mineq),
            winv: z(mineq),
            iz: z(mineq),
            iw: z(me),
            isu: z(nu),
            isl: z(nl),
            er: z(mineq),
            rhs: z(n),
            work: z(n),
            band: z(n * w),
            chol: BandCholesky::new(n, bw, first),
            hint_z: z(mineq),
            hint_zu: z(nu),
            hint_zl: z(nl),
            use_hint: false,
            hdiag_max: 0.0,
            shift: 0.0,
            base_shift: 0.0,
        }
    }

    pub fn set_hessian(&mut self, values: &[f64]) {
        self.h_vals.copy_from_slice(values);
    }

    pub fn set_jacobian(&mut self, jh_vals: &[f64]) {
        self.vals.fill(0.0);
        for (&p, &v) in self.jh_slot.iter().zip(jh_vals) {
            self.vals[p] += v;
        }
        for (bv, &q) in self.band_vals.iter_mut().zip(&self.band_slot) {
            *bv = self.vals[q];
        }
    }

    pub fn set_q(&mut self, grad: &[f64], rho: f64) {
        self.c.copy_from_slice(grad);
        self.rho = rho;
    }

    /// Multiplier guess for the next solves (the SQP's current multipliers, `None` when it
    /// has none): the interior point then starts at `d = 0` with the slacks of the current
    /// point and these multipliers, both kept at least [`WARM_START_MARGIN`] from zero,
    /// instead of Mehrotra's cold start. Successive SQP subproblems share most of their
    /// active set, so this saves iterations.
    pub fn set_dual_hint(&mut self, hint: Option<(&[f64], &[f64], &[f64])>) {
        let Some((mu, zl, zu)) = hint else {
            self.use_hint = false;
            return;
        };
        self.hint_z.copy_from_slice(mu);
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.hint_zu[k] = zu[j];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.hint_zl[k] = zl[j];
        }
        self.use_hint = true;
    }

    /// Warm start from the multiplier hint: `d = 0`, the slacks of the current point and
    /// the hinted multipliers, each at least [`WARM_START_MARGIN`] (elastic slacks absorb
    /// violated rows).
    fn initialise_from_hint(&mut self) {
        let th = WARM_START_MARGIN;
        self.d.fill(0.0);
        for r in 0..self.m {
            let b = self.b[r];
            if self.elastic {
                self.t[r] = (-b).max(0.0) + th;
                self.s[r] = b + self.t[r];
                self.z[r] = self.hint_z[r].clamp(th, 0.5 * self.rho);
                self.w[r] = (self.rho - self.z[r]).max(th);
            } else {
                self.s[r] = b.max(th);
                self.z[r] = self.hint_z[r].max(th);
            }
        }
        for k in 0..self.su.len() {
            self.su[k] = self.ub[k].max(th);
            self.zu[k] = self.hint_zu[k].max(th);
        }
        for k in 0..self.sl.len() {
            self.sl[k] = (-self.lb[k]).max(th);
            self.zl[k] = self.hint_zl[k].max(th);
        }
    }

    /// Row constants `b = -h` and the bound box of the step, `lower - x <= d <= upper - x`.
    pub fn set_b(&mut self, h: &[f64], x: &[f64], lower: &[f64], upper: &[f64]) {
        for (bi, &hi) in self.b.iter_mut().zip(h) {
            *bi = -hi;
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.ub[k] = (upper[j] - x[j]).max(0.0);
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.lb[k] = (lower[j] - x[j]).min(0.0);
        }
    }

    /// `out = A v` (rows).
    fn a_mul(&self, v: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate().take(self.m) {
            let (p0, p1) = (self.row_ptr[r], self.row_ptr[r + 1]);
            let mut acc = 0.0;
            for (&c, &a) in self.cols[p0..p1].iter().zip(&self.vals[p0..p1]) {
                acc += a * v[c];
            }
            *o = acc;
        }
    }

    /// `out += Aᵀ v`.
    fn at_mul_add(&self, v: &[f64], out: &mut [f64]) {
        for r in 0..self.m {
            let vr = v[r];
            if vr == 0.0 {
                continue;
            }
            let (p0, p1) = (self.row_ptr[r], self.row_ptr[r + 1]);
            for (&c, &a) in self.cols[p0..p1].iter().zip(&self.vals[p0..p1]) {
                out[c] += a * vr;
            }
        }
    }

    /// `out += H v` (H symmetric, given by its upper triangle).
    fn h_mul_add(&self, v: &[f64], out: &mut [f64]) {
        for (&(i, j), &hv) in self.h_ij.iter().zip(&self.h_vals) {
            out[i] += hv * v[j];
            if i != j {
                out[j] += hv * v[i];
            }
        }
    }

    /// Assembles `M = H + Aᵀ diag(wr) A + bound weights` into `self.band`.
    fn assemble(&mut self, wr: &[f64]) {
        let bw = self.bw;
        let w = bw + 1;
        self.band.fill(0.0);
        for (&(r, c), &hv) in self.h_ij.iter().zip(&self.h_vals) {
            let (i, j) = (self.pos[r].max(self.pos[c]), self.pos[r].min(self.pos[c]));
            self.band[i * w + (j + bw - i)] += hv;
        }
        self.hdiag_max = (0..self.n).fold(0.0f64, |m, i| m.max(self.band[i * w + bw].abs()));
        for r in 0..self.m {
            let wv = wr[r];
            let (p0, p1) = (self.row_ptr[r], self.row_ptr[r + 1]);
            let (cols, vals) = (&self.band_cols[p0..p1], &self.band_vals[p0..p1]);
            for (a, (&ca, &va)) in cols.iter().zip(vals).enumerate() {
                let va = wv * va;
                let row = &mut self.band[ca * w + bw - ca..ca * w + bw + 1];
                for (&cb, &vb) in cols[..=a].iter().zip(&vals[..=a]) {
                    row[cb] += va * vb;
                }
            }
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            let b = self.pos[j];
            self.band[b * w + bw] += self.zu[k] * self.isu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            let b = self.pos[j];
            self.band[b * w + bw] += self.zl[k] * self.isl[k];
        }
        // fixed variables: identity row and column (their step is zero)
        for j in 0..self.n {
            if !self.free_band[j] {
                let js = j.saturating_sub(bw);
                for i in j..(j + w).min(self.n) {
                    self.band[i * w + (j + bw - i)] = 0.0;
                }
                for jj in js..j {
                    self.band[j * w + (jj + bw - j)] = 0.0;
                }
                self.band[j * w + bw] = 1.0;
            }
        }
    }

    /// Factorises `self.band` plus `δ I`, with `δ` relative to the diagonal of `H` (not of
    /// `M`, whose active rows carry weights up to `1/μ`), grown while a pivot fails.
    fn factor(&mut self) -> Option<f64> {
        let mut delta = 1e-11 * (1.0 + self.hdiag_max);
        self.base_shift = delta;
        for _ in 0..10 {
            if self.chol.factor(&self.band, delta).is_ok() {
                self.shift = delta;
                return Some(delta);
            }
            delta *= 100.0;
        }
        None
    }

    /// Solves `M x = rhs` (in place in `self.rhs`), refining against the unregularised
    /// `M` while the residual shrinks (at most three steps).
    fn solve_normal(&mut self) {
        // into band order
        let x = &mut self.band_rhs;
        for (j, &b) in self.pos.iter().enumerate() {
            x[b] = self.rhs[j];
        }
        self.band_work.copy_from_slice(x);
        let rnorm0 = norm_inf(&self.band_work);
        self.chol.solve(x);
        let mut last = f64::INFINITY;
        // with the base regularisation the factor is exact up to round-off; a larger shift
        // (a nearly singular M) is corrected by refinement against the unshifted M
        let nref = if self.shift > self.base_shift { 3 } else { 0 };
        for _ in 0..nref {
            // residual r = rhs0 - M x
            let mut r = std::mem::take(&mut self.dd);
            r.fill(0.0);
            band_sym_mul(self.n, self.bw, &self.band, x, &mut r);
            for i in 0..self.n {
                r[i] = if self.free_band[i] {
                    self.band_work[i] - r[i]
                } else {
                    0.0
                };
            }
            let rn = norm_inf(&r);
            if rn <= 1e-14 * rnorm0 || rn >= 0.5 * last {
                self.dd = r;
                break;
            }
            last = rn;
            self.chol.solve(&mut r);
            for i in 0..self.n {
                x[i] += r[i];
            }
            self.dd = r;
        }
        // back to variable order
        for (j, &b) in self.pos.iter().enumerate() {
            self.rhs[j] = if self.free[j] { x[b] } else { 0.0 };
        }
    }

    fn residuals(&mut self) {
        // rd = H d + c + Aᵀ z + zu - zl
        self.rd.copy_from_slice(&self.c);
        let d = std::mem::take(&mut self.d);
        let mut rd = std::mem::take(&mut self.rd);
        self.h_mul_add(&d, &mut rd);
        self.at_mul_add(&self.z, &mut rd);
        for (k, &j) in self.layout.upper.iter().enumerate() {
            rd[j] += self.zu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            rd[j] -= self.zl[k];
        }
        for j in 0..self.n {
            if !self.free[j] {
                rd[j] = 0.0;
            }
        }
        self.rd = rd;
        // rp = A d - t + s - b
        let mut rp = std::mem::take(&mut self.rp);
        self.a_mul(&d, &mut rp);
        for r in 0..self.m {
            rp[r] += self.s[r] - self.b[r];
            if self.elastic {
                rp[r] -= self.t[r];
            }
        }
        self.rp = rp;
        if self.elastic {
            for r in 0..self.m {
                self.rt[r] = self.rho - self.z[r] - self.w[r];
            }
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.ru[k] = d[j] + self.su[k] - self.ub[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.rl[k] = -d[j] + self.sl[k] + self.lb[k];
        }
        self.d = d;
    }

    /// Computes the direction for the complementarity residuals in `rs, rtw, rsu, rsl`
    /// (the matrix must be factorised for the current iterate; `dr = D_r` row weights).
    fn direction(&mut self) {
        // e_r = rp - rs / z + (rtw + t rt) / w
        for r in 0..self.m {
            let mut e = self.rp[r] - self.rs[r] * self.iz[r];
            if self.elastic {
                e += (self.rtw[r] + self.t[r] * self.rt[r]) * self.iw[r];
            }
            self.er[r] = e * self.winv[r];
        }
        // rhs = -rd - Aᵀ (e_r / D_r) - (zu ru - rsu) / su + (zl rl - rsl) / sl
        for j in 0..self.n {
            self.rhs[j] = -self.rd[j];
        }
        let er = std::mem::take(&mut self.er);
        let mut rhs = std::mem::take(&mut self.rhs);
        for (r, &e) in er.iter().enumerate() {
            let (p0, p1) = (self.row_ptr[r], self.row_ptr[r + 1]);
            for (&c, &a) in self.cols[p0..p1].iter().zip(&self.vals[p0..p1]) {
                rhs[c] -= a * e;
            }
        }
        for (k, &j) in self.layout.upper.iter().enumerate() {
            rhs[j] -= (self.zu[k] * self.ru[k] - self.rsu[k]) * self.isu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            rhs[j] += (self.zl[k] * self.rl[k] - self.rsl[k]) * self.isl[k];
        }
        self.rhs = rhs;
        self.er = er;
        self.solve_normal();
        self.dd.copy_from_slice(&self.rhs);
        // Δz = (A Δd)/D_r + e_r/D_r ; Δs = (-rs - s Δz)/z
        let mut adz = std::mem::take(&mut self.dz);
        self.a_mul(&self.dd, &mut adz);
        for r in 0..self.m {
            adz[r] = adz[r] * self.winv[r] + self.er[r];
            self.ds[r] = (-self.rs[r] - self.s[r] * adz[r]) * self.iz[r];
            if self.elastic {
                self.dw[r] = self.rt[r] - adz[r];
                self.dt[r] = (-self.rtw[r] - self.t[r] * self.dw[r]) * self.iw[r];
            }
        }
        self.dz = adz;
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.dsu[k] = -self.ru[k] - self.dd[j];
            self.dzu[k] = (-self.rsu[k] - self.zu[k] * self.dsu[k]) * self.isu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.dsl[k] = -self.rl[k] + self.dd[j];
            self.dzl[k] = (-self.rsl[k] - self.zl[k] * self.dsl[k]) * self.isl[k];
        }
    }

    fn step_length(&self) -> f64 {
        let mut a = 1.0;
        a = max_step(&self.s, &self.ds, a);
        a = max_step(&self.z, &self.dz, a);
        a = max_step(&self.t, &self.dt, a);
        a = max_step(&self.w, &self.dw, a);
        a = max_step(&self.su, &self.dsu, a);
        a = max_step(&self.zu, &self.dzu, a);
        a = max_step(&self.sl, &self.dsl, a);
        max_step(&self.zl, &self.dzl, a)
    }

    fn complementarity(&self) -> (f64, usize) {
        let gap = dot(&self.s, &self.z)
            + dot(&self.t, &self.w)
            + dot(&self.su, &self.zu)
            + dot(&self.sl, &self.zl);
        let count = self.m + self.t.len() + self.su.len() + self.sl.len();
        (gap, count)
    }

    /// Starting point: the least-squares point of `min ½dᵀHd + cᵀd + ½‖s‖²` over
    /// `A d + s = b` (rows and bounds), then slacks and multipliers shifted positive.
    fn initialise(&mut self) -> bool {
        self.winv.fill(1.0);
        self.isu.fill(1.0);
        self.isl.fill(1.0);
        for v in self
            .zu
            .iter_mut()
            .chain(self.zl.iter_mut())
            .chain(self.su.iter_mut())
            .chain(self.sl.iter_mut())
        {
            *v = 1.0;
        }
        let winv = std::mem::take(&mut self.winv);
        self.assemble(&winv);
        self.winv = winv;
        if self.factor().is_none() {
            return false;
        }
        // rhs = -c + Aᵀ b + ub + lb (the bounds as rows e_j d <= ub and -e_j d <= -lb)
        for j in 0..self.n {
            self.rhs[j] = -self.c[j];
        }
        let b = std::mem::take(&mut self.b);
        let mut rhs = std::mem::take(&mut self.rhs);
        self.at_mul_add(&b, &mut rhs);
        self.b = b;
        for (k, &j) in self.layout.upper.iter().enumerate() {
            rhs[j] += self.ub[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            rhs[j] += self.lb[k];
        }
        self.rhs = rhs;
        self.solve_normal();
        self.d.copy_from_slice(&self.rhs);
        // s = b - A d (+ t), z = -s, then shift each block to be positive
        let d = std::mem::take(&mut self.d);
        let mut ad = std::mem::take(&mut self.s);
        self.a_mul(&d, &mut ad);
        for r in 0..self.m {
            ad[r] = self.b[r] - ad[r];
        }
        self.s = ad;
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.su[k] = self.ub[k] - d[j];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.sl[k] = d[j] - self.lb[k];
        }
        self.d = d;
        // Mehrotra's heuristic: z = -s, both shifted by 1.5 x the largest violation, then
        // balanced so that no pair starts far from the central path
        let (mut smin, mut smax) = (f64::INFINITY, 0.0f64);
        for &v in self.s.iter().chain(&self.su).chain(&self.sl) {
            smin = smin.min(v);
            smax = smax.max(v);
        }
        let ds = (-1.5 * smin).max(0.0);
        let dz = 1.5 * smax;
        for (sv, zv) in self
            .s
            .iter_mut()
            .zip(self.z.iter_mut())
            .chain(self.su.iter_mut().zip(self.zu.iter_mut()))
            .chain(self.sl.iter_mut().zip(self.zl.iter_mut()))
        {
            let v = *sv;
            *sv = v + ds;
            *zv = -v + dz;
        }
        let sz = dot(&self.s, &self.z) + dot(&self.su, &self.zu) + dot(&self.sl, &self.zl);
        let ssum: f64 = self.s.iter().chain(&self.su).chain(&self.sl).sum();
        let zsum: f64 = self.z.iter().chain(&self.zu).chain(&self.zl).sum();
        let (es, ez) = (
            0.5 * sz / zsum.max(f64::MIN_POSITIVE),
            0.5 * sz / ssum.max(f64::MIN_POSITIVE),
        );
        for v in self
            .s
            .iter_mut()
            .chain(self.su.iter_mut())
            .chain(self.sl.iter_mut())
        {
            *v += es + 1e-8;
        }
        for v in self
            .z
            .iter_mut()
            .chain(self.zu.iter_mut())
            .chain(self.zl.iter_mut())
        {
            *v += ez + 1e-8;
        }
        if self.elastic {
            for r in 0..self.m {
                self.t[r] = 1.0;
                self.z[r] = self.z[r].min(0.5 * self.rho);
                self.w[r] = (self.rho - self.z[r]).max(0.5 * self.rho);
            }
        }
        true
    }

    /// Runs the interior-point method to the relative tolerance `tol`.
    pub fn solve(&mut self, settings: &QpSettings, tol: f64) -> QpOutcome {
        let status = self.run(settings, tol);
        QpOutcome {
            status: status.0,
            iterations: status.1,
            rebuilds: 0,
        }
    }

    fn run(&mut self, settings: &QpSettings, tol: f64) -> (QpStatus, u32) {
        let tol_feas = tol.min(settings.tol_feas);
        let tol_gap = tol.min(settings.tol_gap_abs.max(settings.tol_gap_rel));
        if self.use_hint {
            self.initialise_from_hint();
        } else if !self.initialise() {
            return (QpStatus::NumericalError, 0);
        }
        let bnorm = norm_inf(&self.b)
            .max(norm_inf(&self.ub))
            .max(norm_inf(&self.lb));
        let cnorm = norm_inf(&self.c).max(if self.elastic { self.rho } else { 0.0 });
        // reduced accuracy (Clarabel's AlmostSolved), accepted when the iteration stalls
        let mut almost = false;
        let mut prev_res = f64::INFINITY;
        let mut stalled = 0;
        for iter in 0..settings.max_iter {
            self.residuals();
            let (gap, count) = self.complementarity();
            let mu = gap / count.max(1) as f64;
            let pres = norm_inf(&self.rp)
                .max(norm_inf(&self.ru))
                .max(norm_inf(&self.rl));
            let dres = norm_inf(&self.rd).max(norm_inf(&self.rt));
            let obj =
                0.5 * self.quad_d() + dot(&self.c, &self.d) + self.rho * self.t.iter().sum::<f64>();
            if !(pres.is_finite() && dres.is_finite() && gap.is_finite()) {
                return (QpStatus::NumericalError, iter);
            }
            let dnorm = norm_inf(&self.d);
            let pscale = 1.0 + bnorm.max(dnorm);
            let dscale = 1.0 + cnorm;
            if settings.verbose {
                eprintln!("ipm {iter:3} pres {:.2e} dres {:.2e} gap {gap:.2e} obj {obj:.6e} |d| {dnorm:.2e} tol {tol_feas:.0e}", pres / pscale, dres / dscale);
            }
            if pres <= tol_feas * pscale
                && dres <= tol_feas * dscale
                && (gap <= tol_gap || gap <= tol_gap * obj.abs())
            {
                return (QpStatus::Solved, iter);
            }
            almost = pres <= 1e-6 * pscale
                && dres <= 1e-6 * dscale
                && (gap <= 1e-6 || gap <= 1e-6 * obj.abs());
            // normal-equation round-off can leave the residuals above a very tight tolerance
            // while the gap keeps shrinking: stop once they no longer improve
            let res = (pres / pscale).max(dres / dscale);
            let gap_met = gap <= tol_gap || gap <= tol_gap * obj.abs();
            stalled = if gap_met && res > 0.5 * prev_res {
                stalled + 1
            } else {
                0
            };
            prev_res = prev_res.min(res);
            if almost && stalled >= 2 {
                return (QpStatus::AlmostSolved, iter);
            }
            if !self.elastic && self.infeasibility_certificate(tol_feas.max(1e-9)) {
                return (QpStatus::PrimalInfeasible, iter);
            }
            if dnorm > 1e12 {
                return (QpStatus::DualInfeasible, iter);
            }
            if !self.factor_normal_matrix() {
                let status = if almost {
                    QpStatus::AlmostSolved
                } else {
                    QpStatus::NumericalError
                };
                return (status, iter);
            }
            let (aa, sigma) = self.mehrotra_direction(gap, mu);
            let alpha = (0.99 * self.step_length()).min(1.0);
            if settings.verbose {
                eprintln!("     alpha_aff {aa:.3} sigma {sigma:.2e} alpha {alpha:.3}");
            }
            axpy(alpha, &self.dd, &mut self.d);
            axpy(alpha, &self.ds, &mut self.s);
            axpy(alpha, &self.dz, &mut self.z);
            axpy(alpha, &self.dt, &mut self.t);
            axpy(alpha, &self.dw, &mut self.w);
            axpy(alpha, &self.dsu, &mut self.su);
            axpy(alpha, &self.dzu, &mut self.zu);
            axpy(alpha, &self.dsl, &mut self.sl);
            axpy(alpha, &self.dzl, &mut self.zl);
            for j in 0..self.n {
                if !self.free[j] {
                    self.d[j] = 0.0;
                }
            }
        }
        let status = if almost {
            QpStatus::AlmostSolved
        } else {
            QpStatus::MaxIterations
        };
        (status, settings.max_iter)
    }

    /// Assembles and factorises the normal matrix of the current iterate (the residuals
    /// must be current). `false` if no diagonal shift made it positive definite.
    fn factor_normal_matrix(&mut self) -> bool {
        for r in 0..self.m {
            self.iz[r] = 1.0 / self.z[r];
            let mut v = self.s[r] * self.iz[r];
            if self.elastic {
                self.iw[r] = 1.0 / self.w[r];
                v += self.t[r] * self.iw[r];
            }
            self.dr[r] = v;
            self.winv[r] = 1.0 / v;
        }
        for k in 0..self.su.len() {
            self.isu[k] = 1.0 / self.su[k];
        }
        for k in 0..self.sl.len() {
            self.isl[k] = 1.0 / self.sl[k];
        }
        let winv = std::mem::take(&mut self.winv);
        self.assemble(&winv);
        self.winv = winv;
        self.factor().is_some()
    }

    /// Mehrotra's predictor-corrector direction with the factorised normal matrix: the
    /// affine direction, the centring `σ = (gap_aff / gap)³`, then the corrected and
    /// centred direction (left in `dd, ds, dz, ...`). Returns `(α_aff, σ)`.
    fn mehrotra_direction(&mut self, gap: f64, mu: f64) -> (f64, f64) {
        self.centring_residuals(0.0, false);
        self.direction();
        let aa = self.step_length();
        let mut gap_aff = 0.0;
        for r in 0..self.m {
            gap_aff += (self.s[r] + aa * self.ds[r]) * (self.z[r] + aa * self.dz[r]);
        }
        for r in 0..self.t.len() {
            gap_aff += (self.t[r] + aa * self.dt[r]) * (self.w[r] + aa * self.dw[r]);
        }
        for k in 0..self.su.len() {
            gap_aff += (self.su[k] + aa * self.dsu[k]) * (self.zu[k] + aa * self.dzu[k]);
        }
        for k in 0..self.sl.len() {
            gap_aff += (self.sl[k] + aa * self.dsl[k]) * (self.zl[k] + aa * self.dzl[k]);
        }
        let sigma = (gap_aff / gap).clamp(0.0, 1.0).powi(3);
        self.centring_residuals(sigma * mu, true);
        self.direction();
        (aa, sigma)
    }

    /// Complementarity residuals `s z (+ Δs Δz) - target` of the next direction.
    fn centring_residuals(&mut self, target: f64, second_order: bool) {
        let c = if second_order { 1.0 } else { 0.0 };
        for r in 0..self.m {
            self.rs[r] = self.s[r] * self.z[r] + c * self.ds[r] * self.dz[r] - target;
        }
        for r in 0..self.t.len() {
            self.rtw[r] = self.t[r] * self.w[r] + c * self.dt[r] * self.dw[r] - target;
        }
        for k in 0..self.su.len() {
            self.rsu[k] = self.su[k] * self.zu[k] + c * self.dsu[k] * self.dzu[k] - target;
        }
        for k in 0..self.sl.len() {
            self.rsl[k] = self.sl[k] * self.zl[k] + c * self.dsl[k] * self.dzl[k] - target;
        }
    }

    /// Loads the iterate of the interior-point method on the NLP
    /// ([`super::interior_point`]): step `d = 0`, row slacks `s` and multipliers `z` of
    /// the NLP, bound slacks equal to the distances to the bounds (set by
    /// [`Self::set_b`]) and the bound multipliers `zl, zu` (full length `n`).
    pub fn nlp_load(&mut self, s: &[f64], z: &[f64], zl: &[f64], zu: &[f64]) {
        self.d.fill(0.0);
        self.s.copy_from_slice(s);
        self.z.copy_from_slice(z);
        for (k, &j) in self.layout.upper.iter().enumerate() {
            self.su[k] = self.ub[k];
            self.zu[k] = zu[j];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            self.sl[k] = -self.lb[k];
            self.zl[k] = zl[j];
        }
    }

    /// Residuals and factorised normal matrix of the loaded NLP iterate. Returns the
    /// average complementarity `μ` (`None` if the factorisation failed).
    pub fn nlp_factor(&mut self) -> Option<(f64, f64)> {
        self.residuals();
        let (gap, count) = self.complementarity();
        let mu = gap / count.max(1) as f64;
        self.factor_normal_matrix().then_some((gap, mu))
    }

    /// Mehrotra direction of the loaded and factorised NLP iterate; returns the
    /// complementarity target `σ μ` it aims at.
    pub fn nlp_mehrotra(&mut self, gap: f64, mu: f64) -> f64 {
        let (_, sigma) = self.mehrotra_direction(gap, mu);
        sigma * mu
    }

    /// Pure Newton direction of the barrier problem with parameter `target` (no
    /// second-order term: a descent direction of the barrier merit function).
    pub fn nlp_centring(&mut self, target: f64) {
        self.centring_residuals(target, false);
        self.direction();
    }

    /// Largest primal and dual step sizes in `(0, 1]` that keep every slack and multiplier
    /// above `1 - tau` times its value (fraction to the boundary).
    pub fn nlp_step_bounds(&self, tau: f64) -> (f64, f64) {
        let f = |v: &[f64], dv: &[f64], a: f64| max_step_fraction(v, dv, tau, a);
        let ap = f(
            &self.sl,
            &self.dsl,
            f(&self.su, &self.dsu, f(&self.s, &self.ds, 1.0)),
        );
        let ad = f(
            &self.zl,
            &self.dzl,
            f(&self.zu, &self.dzu, f(&self.z, &self.dz, 1.0)),
        );
        (ap, ad)
    }

    /// The direction: `Δx`, `Δs` and `Δz` of the rows.
    pub fn nlp_direction(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.dd, &self.ds, &self.dz)
    }

    /// Adds `alpha` times the bound-multiplier direction to `zl, zu` (full length `n`).
    pub fn nlp_step_bound_duals(&self, alpha: f64, zl: &mut [f64], zu: &mut [f64]) {
        for (k, &j) in self.layout.upper.iter().enumerate() {
            zu[j] = self.zu[k] + alpha * self.dzu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            zl[j] = self.zl[k] + alpha * self.dzl[k];
        }
    }

    fn quad_d(&mut self) -> f64 {
        let mut hv = std::mem::take(&mut self.work);
        hv.fill(0.0);
        self.h_mul_add(&self.d, &mut hv);
        let q = dot(&self.d, &hv);
        self.work = hv;
        q
    }

    /// Farkas test: `y = (z, zu, zl) >= 0` with `Aᵀz + zu - zl ≈ 0` (free columns) and
    /// `bᵀz + ubᵀzu - lbᵀzl < 0` proves `A d <= b, lb <= d <= ub` empty.
    fn infeasibility_certificate(&mut self, tol: f64) -> bool {
        let tau = -(dot(&self.b, &self.z) + dot(&self.ub, &self.zu) - dot(&self.lb, &self.zl));
        if !(tau > 0.0) {
            return false;
        }
        let mut r = std::mem::take(&mut self.work);
        r.fill(0.0);
        self.at_mul_add(&self.z, &mut r);
        for (k, &j) in self.layout.upper.iter().enumerate() {
            r[j] += self.zu[k];
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            r[j] -= self.zl[k];
        }
        let mut res: f64 = 0.0;
        for j in 0..self.n {
            if self.free[j] {
                res = res.max(r[j].abs());
            }
        }
        self.work = r;
        res <= tol * tau
    }

    /// The step `d`.
    pub fn step(&self) -> &[f64] {
        &self.d
    }

    /// Sum of the elastic slacks.
    pub fn slack_sum(&self) -> f64 {
        self.t.iter().map(|v| v.max(0.0)).sum()
    }

    /// Copies the step and the multipliers (same conventions as the Clarabel QP).
    pub fn extract(
        &self,
        d: &mut [f64],
        mu: &mut [f64],
        slack: &mut [f64],
        zl: &mut [f64],
        zu: &mut [f64],
    ) {
        d.copy_from_slice(&self.d);
        for (m, &z) in mu.iter_mut().zip(&self.z) {
            *m = z.max(0.0);
        }
        slack.copy_from_slice(&self.s);
        zl.fill(0.0);
        zu.fill(0.0);
        for (k, &j) in self.layout.upper.iter().enumerate() {
            zu[j] += self.zu[k].max(0.0);
        }
        for (k, &j) in self.layout.lower.iter().enumerate() {
            zl[j] += self.zl[k].max(0.0);
        }
        // fixed variables: the multiplier that closes stationarity
        if self.layout.fixed.is_empty() {
            return;
        }
        let mut r = self.c.clone();
        self.h_mul_add(&self.d, &mut r);
        self.at_mul_add(&self.z, &mut r);
        for &j in &self.layout.fixed {
            let v = -r[j];
            if v >= 0.0 {
                zu[j] = v;
            } else {
                zl[j] = -v;
            }
        }
    }
}

fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}
