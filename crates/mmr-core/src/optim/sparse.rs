//! Small sparse helpers: pattern validation, triplet → CSC assembly maps, and
//! `Jᵀ W J` ("Gram") accumulation on a fixed pattern.

use super::problem::PatternEntry;
use super::status::SqpError;

/// Checks that every pattern entry lies inside an `nrows x ncols` matrix.
pub(crate) fn validate_pattern(
    pattern: &[PatternEntry],
    nrows: usize,
    ncols: usize,
    matrix: &'static str,
) -> Result<(), SqpError> {
    for (entry, &(row, col)) in pattern.iter().enumerate() {
        if row >= nrows || col >= ncols {
            return Err(SqpError::PatternOutOfRange {
                matrix,
                entry,
                row,
                col,
                nrows,
                ncols,
            });
        }
    }
    Ok(())
}

/// Checks a problem's elimination order and returns the band row of every variable (the
/// inverse permutation); the identity when the problem gives no order.
pub(crate) fn band_positions(order: Option<Vec<usize>>, n: usize) -> Result<Vec<usize>, SqpError> {
    let Some(order) = order else {
        return Ok((0..n).collect());
    };
    if order.len() != n {
        return Err(SqpError::InvalidEliminationOrder {
            n,
            reason: format!("it has {} entries", order.len()),
        });
    }
    let mut pos = vec![usize::MAX; n];
    for (row, &var) in order.iter().enumerate() {
        if var >= n {
            return Err(SqpError::InvalidEliminationOrder {
                n,
                reason: format!("entry {row} is variable {var}"),
            });
        }
        if pos[var] != usize::MAX {
            return Err(SqpError::InvalidEliminationOrder {
                n,
                reason: format!("variable {var} appears twice"),
            });
        }
        pos[var] = row;
    }
    Ok(pos)
}

/// A CSC sparsity pattern built from a list of `(row, col)` entries (sorted, unique).
#[derive(Clone, Debug)]
pub(crate) struct CscPattern {
    pub nrows: usize,
    pub ncols: usize,
    pub colptr: Vec<usize>,
    pub rowval: Vec<usize>,
}

impl CscPattern {
    /// Builds the pattern; duplicates are merged.
    pub fn from_entries(nrows: usize, ncols: usize, entries: &[PatternEntry]) -> Self {
        let mut cr: Vec<(usize, usize)> = entries.iter().map(|&(r, c)| (c, r)).collect();
        cr.sort_unstable();
        cr.dedup();
        let mut colptr = vec![0usize; ncols + 1];
        for &(c, _) in &cr {
            colptr[c + 1] += 1;
        }
        for j in 0..ncols {
            colptr[j + 1] += colptr[j];
        }
        let rowval = cr.iter().map(|&(_, r)| r).collect();
        Self {
            nrows,
            ncols,
            colptr,
            rowval,
        }
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }

    /// Position of `(row, col)` in the value array, if present.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        if col >= self.ncols {
            return None;
        }
        let (lo, hi) = (self.colptr[col], self.colptr[col + 1]);
        self.rowval[lo..hi].binary_search(&row).ok().map(|k| lo + k)
    }

    /// Positions of a list of entries (all must be present).
    pub fn positions(&self, entries: &[PatternEntry]) -> Vec<usize> {
        entries
            .iter()
            .map(|&(r, c)| self.position(r, c).unwrap_or(usize::MAX))
            .collect()
    }

    /// A Clarabel matrix with this pattern and zero values.
    pub fn to_clarabel(&self) -> clarabel::algebra::CscMatrix<f64> {
        clarabel::algebra::CscMatrix::new(
            self.nrows,
            self.ncols,
            self.colptr.clone(),
            self.rowval.clone(),
            vec![0.0; self.nnz()],
        )
    }
}

/// Upper-triangle entry for a symmetric matrix.
pub(crate) fn upper(r: usize, c: usize) -> PatternEntry {
    if r <= c {
        (r, c)
    } else {
        (c, r)
    }
}

/// One product term of `Jᵀ W J`: `out[pos] += w[row] * J_a * J_b`.
#[derive(Clone, Copy, Debug)]
struct GramPair {
    a: usize,
    b: usize,
    row: usize,
    pos: usize,
}

/// Accumulates `Jᵀ diag(w) J` (upper triangle) of a triplet matrix into a fixed symmetric pattern.
#[derive(Clone, Debug)]
pub(crate) struct GramMap {
    /// triplet index → merged (row, col) entry index
    merge: Vec<usize>,
    /// merged values scratch
    merged: Vec<f64>,
    pairs: Vec<GramPair>,
}

impl GramMap {
    /// Returns the map (positions still unset) and the upper-triangle entries it needs.
    pub fn new(pattern: &[PatternEntry]) -> (Self, Vec<PatternEntry>) {
        let mut order: Vec<usize> = (0..pattern.len()).collect();
        order.sort_unstable_by_key(|&k| pattern[k]);
        let mut merge = vec![0usize; pattern.len()];
        let mut uniq: Vec<PatternEntry> = Vec::new();
        for &k in &order {
            if uniq.last() != Some(&pattern[k]) {
                uniq.push(pattern[k]);
            }
            merge[k] = uniq.len() - 1;
        }
        // uniq is sorted by (row, col): walk row groups
        let mut pairs = Vec::new();
        let mut entries = Vec::new();
        let mut start = 0;
        while start < uniq.len() {
            let row = uniq[start].0;
            let mut end = start;
            while end < uniq.len() && uniq[end].0 == row {
                end += 1;
            }
            for a in start..end {
                for b in a..end {
                    let e = upper(uniq[a].1, uniq[b].1);
                    entries.push(e);
                    pairs.push(GramPair { a, b, row, pos: 0 });
                }
            }
            start = end;
        }
        let merged = vec![0.0; uniq.len()];
        (
            Self {
                merge,
                merged,
                pairs,
            },
            entries,
        )
    }

    /// Sets the output positions from the final symmetric pattern. The entry order matches
    /// the list returned by [`GramMap::new`].
    pub fn set_positions(&mut self, positions: &[usize]) {
        for (p, &pos) in self.pairs.iter_mut().zip(positions) {
            p.pos = pos;
        }
    }

    /// `out += Jᵀ diag(w) J` (upper triangle); `w = None` means unit weights.
    pub fn accumulate(&mut self, values: &[f64], w: Option<&[f64]>, out: &mut [f64]) {
        self.merged.fill(0.0);
        for (k, &v) in values.iter().enumerate() {
            self.merged[self.merge[k]] += v;
        }
        for p in &self.pairs {
            let wr = match w {
                Some(w) => w[p.row],
                None => 1.0,
            };
            if wr == 0.0 {
                continue;
            }
            let prod = self.merged[p.a] * self.merged[p.b];
            // an off-diagonal pair of the same column (a != b, same col) cannot occur since
            // entries are merged; a == b is the diagonal J_rc²
            out[p.pos] += wr * prod;
        }
    }
}

/// `out += J v` for a triplet matrix.
pub(crate) fn mat_vec(pattern: &[PatternEntry], values: &[f64], v: &[f64], out: &mut [f64]) {
    for (&(r, c), &a) in pattern.iter().zip(values) {
        out[r] += a * v[c];
    }
}

/// `out += Jᵀ v` for a triplet matrix.
pub(crate) fn mat_t_vec(pattern: &[PatternEntry], values: &[f64], v: &[f64], out: &mut [f64]) {
    for (&(r, c), &a) in pattern.iter().zip(values) {
        out[c] += a * v[r];
    }
}

/// Index of the first non-finite value.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// `‖v‖∞`.
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}
