//! Band linear algebra: the Cholesky factorisation `M = L Lᵀ` of a symmetric positive
//! definite band matrix restricted to its envelope, and the half-bandwidth of the normal
//! matrix `H + AᵀA` of given sparsity patterns. The banded QP solver
//! ([`super::qp::banded`]) and, through it, the interior-point method factorise with it:
//! `O(n b²)` flops for `n` rows of half-bandwidth `b`.

use super::problem::PatternEntry;
use super::sparse::CscPattern;

/// Banded Cholesky factorisation `M = L Lᵀ` in row-wise band storage.
#[derive(Clone, Debug)]
pub(crate) struct BandCholesky {
    n: usize,
    bw: usize,
    /// Row `i` holds the columns `i - bw ..= i` at `i * (bw + 1) ..`.
    l: Vec<f64>,
    inv_diag: Vec<f64>,
    first: Vec<usize>,
}

impl BandCholesky {
    /// `first[i]` is the first column of row `i` inside the envelope of the matrix (the
    /// envelope of `L` equals that of `M`, so the products skip the zeros before it).
    pub fn new(n: usize, bw: usize, first: Vec<usize>) -> Self {
        Self {
            n,
            bw,
            l: vec![0.0; n * (bw + 1)],
            inv_diag: vec![0.0; n],
            first,
        }
    }

    /// Factorises `m` (same band storage, lower triangle) plus `shift` on the diagonal.
    /// Returns the index of the first non-positive pivot on failure.
    pub fn factor(&mut self, m: &[f64], shift: f64) -> Result<(), usize> {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        self.l.copy_from_slice(m);
        // column by column: the entries of one column below the diagonal are independent
        // dot products (instruction-level parallelism), unlike a row's serial chain
        for j in 0..n {
            let js = self.first[j];
            let rj = j * w + (js + bw - j);
            let djj =
                self.l[j * w + bw] + shift - dot(&self.l[rj..j * w + bw], &self.l[rj..j * w + bw]);
            if !(djj > 0.0) || !djj.is_finite() {
                return Err(j);
            }
            let ljj = djj.sqrt();
            self.l[j * w + bw] = ljj;
            self.inv_diag[j] = 1.0 / ljj;
            let inv = self.inv_diag[j];
            let iend = (j + bw).min(n - 1);
            for i in j + 1..=iend {
                // columns max(first_i, first_j) .. j of rows i and j
                if self.first[i] > j {
                    continue;
                }
                let ks = self.first[i].max(js);
                let len = j - ks;
                let ri = i * w + (ks + bw - i);
                let rj2 = j * w + (ks + bw - j);
                let (head, tail) = self.l.split_at_mut(ri);
                let s = dot(&tail[..len], &head[rj2..rj2 + len]);
                tail[len] = (tail[len] - s) * inv;
            }
        }
        Ok(())
    }

    /// Solves `L Lᵀ x = r` in place.
    pub fn solve(&self, r: &mut [f64]) {
        let (n, bw) = (self.n, self.bw);
        let w = bw + 1;
        for i in 0..n {
            let js = self.first[i];
            let row = &self.l[i * w + (js + bw - i)..i * w + bw];
            let acc = dot(row, &r[js..i]);
            r[i] = (r[i] - acc) * self.inv_diag[i];
        }
        for i in (0..n).rev() {
            r[i] *= self.inv_diag[i];
            let xi = r[i];
            let js = self.first[i];
            let row = &self.l[i * w + (js + bw - i)..i * w + bw];
            for (rk, &v) in r[js..i].iter_mut().zip(row) {
                *rk -= v * xi;
            }
        }
    }
}

/// `y += M x` for a symmetric band matrix stored as its lower triangle.
pub(crate) fn band_sym_mul(n: usize, bw: usize, m: &[f64], x: &[f64], y: &mut [f64]) {
    let w = bw + 1;
    for i in 0..n {
        let js = i.saturating_sub(bw);
        let mut acc = m[i * w + bw] * x[i];
        for j in js..i {
            let v = m[i * w + (j + bw - i)];
            acc += v * x[j];
            y[j] += v * x[i];
        }
        y[i] += acc;
    }
}

/// Half-bandwidth of the normal matrix `H + AᵀA` for the given patterns with variable `j`
/// in band row `pos[j]` (the largest band distance within one row of `A` or one entry of
/// `H`).
pub(crate) fn bandwidth(
    jh_pattern: &[PatternEntry],
    mineq: usize,
    hess: &CscPattern,
    pos: &[usize],
) -> usize {
    let mut lo = vec![usize::MAX; mineq];
    let mut hi = vec![0usize; mineq];
    for &(r, c) in jh_pattern {
        lo[r] = lo[r].min(pos[c]);
        hi[r] = hi[r].max(pos[c]);
    }
    let mut bw = 0;
    for r in 0..mineq {
        if lo[r] <= hi[r] {
            bw = bw.max(hi[r] - lo[r]);
        }
    }
    for c in 0..hess.ncols {
        for &r in &hess.rowval[hess.colptr[c]..hess.colptr[c + 1]] {
            bw = bw.max(pos[r].abs_diff(pos[c]));
        }
    }
    bw
}

/// Dot product with four independent accumulators (lets the compiler vectorise).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random symmetric positive definite band matrix (diagonally dominant) with an
    /// envelope narrower than the band on some rows.
    fn band_matrix(n: usize, bw: usize, seed: u64) -> (Vec<f64>, Vec<usize>, Vec<f64>) {
        let mut state = seed;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let w = bw + 1;
        let first: Vec<usize> = (0..n)
            .map(|i| i.saturating_sub(if i % 3 == 0 { bw / 2 } else { bw }))
            .collect();
        let mut dense = vec![0.0; n * n];
        for i in 0..n {
            for j in first[i]..i {
                let v = rnd();
                dense[i * n + j] = v;
                dense[j * n + i] = v;
            }
        }
        for i in 0..n {
            let off: f64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| dense[i * n + j].abs())
                .sum();
            dense[i * n + i] = off + 0.5 + rnd().abs();
        }
        let mut band = vec![0.0; n * w];
        for i in 0..n {
            for j in first[i]..=i {
                band[i * w + (j + bw - i)] = dense[i * n + j];
            }
        }
        (band, first, dense)
    }

    #[test]
    fn band_cholesky_solves_to_round_off() {
        for (n, bw) in [(1, 0), (7, 2), (40, 9), (60, 35)] {
            let bw = bw.min(n - 1);
            let (band, first, dense) = band_matrix(n, bw, 7 + n as u64);
            let mut chol = BandCholesky::new(n, bw, first);
            chol.factor(&band, 0.0).expect("positive definite");
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut x = rhs.clone();
            chol.solve(&mut x);
            let mut mx = vec![0.0; n];
            band_sym_mul(n, bw, &band, &x, &mut mx);
            for i in 0..n {
                let direct: f64 = (0..n).map(|j| dense[i * n + j] * x[j]).sum();
                assert!(
                    (mx[i] - rhs[i]).abs() < 1e-12,
                    "n {n} bw {bw}: residual {}",
                    mx[i] - rhs[i]
                );
                assert!(
                    (direct - rhs[i]).abs() < 1e-12,
                    "n {n} bw {bw}: band storage disagrees with the matrix"
                );
            }
        }
    }

    #[test]
    fn band_cholesky_reports_an_indefinite_matrix() {
        let (mut band, first, _) = band_matrix(20, 4, 3);
        band[10 * 5 + 4] = -1.0; // a negative diagonal entry
        let mut chol = BandCholesky::new(20, 4, first);
        assert_eq!(chol.factor(&band, 0.0), Err(10));
    }
}
