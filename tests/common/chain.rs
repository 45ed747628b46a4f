//! Hanging chain: `K` rigid links of length `L` between fixed end points `(0,0)` and
//! `(span, 0)`; minimise the potential energy `Σ yᵢ` of the joints subject to the
//! nonconvex link-length equalities. The Lagrangian Hessian is indefinite and the
//! constraints curved, which provokes the Maratos effect in a plain l1-merit SQP.

use mmr_core::optim::{NlpProblem, PatternEntry};

pub struct Chain {
    pub links: usize,
    pub length: f64,
    pub span: f64,
}

impl Chain {
    fn point(&self, x: &[f64], k: usize) -> (f64, f64) {
        if k == 0 {
            (0.0, 0.0)
        } else if k == self.links {
            (self.span, 0.0)
        } else {
            (x[2 * (k - 1)], x[2 * (k - 1) + 1])
        }
    }

    /// A parabola-shaped, slightly infeasible start.
    pub fn start(&self) -> Vec<f64> {
        let mut x = Vec::new();
        for i in 1..self.links {
            let t = i as f64 / self.links as f64;
            x.push(self.span * t);
            x.push(-4.0 * 6.0 * t * (1.0 - t));
        }
        x
    }
}

impl NlpProblem for Chain {
    fn num_variables(&self) -> usize {
        2 * (self.links - 1)
    }
    fn num_equalities(&self) -> usize {
        self.links
    }
    fn objective(&self, x: &[f64]) -> f64 {
        (1..self.links).map(|i| x[2 * (i - 1) + 1]).sum()
    }
    fn gradient(&self, _x: &[f64], g: &mut [f64]) {
        for i in 1..self.links {
            g[2 * (i - 1)] = 0.0;
            g[2 * (i - 1) + 1] = 1.0;
        }
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) {
        for k in 0..self.links {
            let (a, b) = (self.point(x, k), self.point(x, k + 1));
            c[k] = (b.0 - a.0).powi(2) + (b.1 - a.1).powi(2) - self.length * self.length;
        }
    }
    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let mut p = Vec::new();
        for k in 0..self.links {
            if k > 0 {
                p.push((k, 2 * (k - 1)));
                p.push((k, 2 * (k - 1) + 1));
            }
            if k + 1 < self.links {
                p.push((k, 2 * k));
                p.push((k, 2 * k + 1));
            }
        }
        p
    }
    fn equality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        let mut i = 0;
        for k in 0..self.links {
            let (a, b) = (self.point(x, k), self.point(x, k + 1));
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            if k > 0 {
                v[i] = -2.0 * dx;
                v[i + 1] = -2.0 * dy;
                i += 2;
            }
            if k + 1 < self.links {
                v[i] = 2.0 * dx;
                v[i + 1] = 2.0 * dy;
                i += 2;
            }
        }
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let nj = self.links - 1;
        let mut p = Vec::new();
        for j in 0..nj {
            p.push((2 * j, 2 * j));
            p.push((2 * j + 1, 2 * j + 1));
        }
        for j in 0..nj.saturating_sub(1) {
            p.push((2 * j + 2, 2 * j));
            p.push((2 * j + 3, 2 * j + 1));
        }
        p
    }
    fn hessian_values(&self, _x: &[f64], _s: f64, l: &[f64], _m: &[f64], v: &mut [f64]) {
        let nj = self.links - 1;
        // joint j (point k = j + 1) appears in links j and j + 1
        for j in 0..nj {
            let d = 2.0 * (l[j] + l[j + 1]);
            v[2 * j] = d;
            v[2 * j + 1] = d;
        }
        for j in 0..nj.saturating_sub(1) {
            // link j + 1 joins joints j and j + 1
            v[2 * nj + 2 * j] = -2.0 * l[j + 1];
            v[2 * nj + 2 * j + 1] = -2.0 * l[j + 1];
        }
    }
}
