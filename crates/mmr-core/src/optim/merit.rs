//! The l1 exact-penalty merit function `φ(x; ρ) = f(x) + ρ (‖g(x)‖₁ + ‖max(h(x), 0)‖₁)`
//! and the memory of the nonmonotone line search.

/// `‖g‖₁ + ‖max(h, 0)‖₁`.
pub(crate) fn l1_violation(g: &[f64], h: &[f64]) -> f64 {
    g.iter().map(|v| v.abs()).sum::<f64>() + h.iter().map(|v| v.max(0.0)).sum::<f64>()
}

/// `max(‖g‖∞, ‖max(h, 0)‖∞)`.
pub(crate) fn max_violation(g: &[f64], h: &[f64]) -> f64 {
    let a = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    h.iter().fold(a, |m, v| m.max(*v))
}

/// Ring buffer of `(f, l1 violation)` at the last `M` accepted iterates. The reference
/// merit value is recomputed with the current penalty, so a penalty increase is applied
/// consistently to old entries.
pub(crate) struct MeritHistory {
    buf: Vec<(f64, f64)>,
    cap: usize,
    next: usize,
}

impl MeritHistory {
    pub fn new(cap: usize) -> Self {
        Self {
            buf: Vec::with_capacity(cap),
            cap,
            next: 0,
        }
    }

    pub fn clear(&mut self) {
        self.buf.clear();
        self.next = 0;
    }

    pub fn push(&mut self, f: f64, viol: f64) {
        if self.buf.len() < self.cap {
            self.buf.push((f, viol));
        } else {
            self.buf[self.next] = (f, viol);
        }
        self.next = (self.next + 1) % self.cap;
    }

    /// `max_j f_j + ρ viol_j` over the memory.
    pub fn reference(&self, rho: f64) -> f64 {
        self.buf
            .iter()
            .fold(f64::NEG_INFINITY, |m, &(f, v)| m.max(f + rho * v))
    }
}
