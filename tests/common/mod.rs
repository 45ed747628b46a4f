//! Shared test/bench problems for the SQP solver: the Hock–Schittkowski set (dense
//! small-problem wrapper), written in the `h(x) <= 0` convention of `NlpProblem`.
#![allow(dead_code)]

pub mod chain;
pub mod nmpc;

use mmr_core::optim::{NlpProblem, PatternEntry};

const INF: f64 = f64::INFINITY;

type F = fn(&[f64]) -> f64;
type V = fn(&[f64], &mut [f64]);
type H = fn(&[f64], f64, &[f64], &[f64], &mut [f64]);

/// Small problem with dense derivative patterns. Jacobians are row-major `m x n`,
/// the Hessian is a full symmetric row-major `n x n` (its lower triangle is reported).
pub struct Dense {
    pub name: &'static str,
    pub n: usize,
    pub meq: usize,
    pub mineq: usize,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub x0: Vec<f64>,
    pub fstar: f64,
    pub f: F,
    pub grad: V,
    pub eq: V,
    pub jeq: V,
    pub ineq: V,
    pub jineq: V,
    pub hess: H,
}

fn none(_: &[f64], _: &mut [f64]) {}

impl NlpProblem for Dense {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_equalities(&self) -> usize {
        self.meq
    }
    fn num_inequalities(&self) -> usize {
        self.mineq
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
    }
    fn objective(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        (self.grad)(x, g)
    }
    fn equalities(&self, x: &[f64], g: &mut [f64]) {
        (self.eq)(x, g)
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        (self.ineq)(x, h)
    }
    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        dense_pattern(self.meq, self.n)
    }
    fn equality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        (self.jeq)(x, v)
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        dense_pattern(self.mineq, self.n)
    }
    fn inequality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        (self.jineq)(x, v)
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let mut p = Vec::new();
        for i in 0..self.n {
            for j in 0..=i {
                p.push((i, j));
            }
        }
        p
    }
    fn hessian_values(&self, x: &[f64], s: f64, l: &[f64], m: &[f64], v: &mut [f64]) {
        let n = self.n;
        let mut full = vec![0.0; n * n];
        (self.hess)(x, s, l, m, &mut full);
        let mut k = 0;
        for i in 0..n {
            for j in 0..=i {
                v[k] = full[i * n + j];
                k += 1;
            }
        }
    }
}

fn dense_pattern(m: usize, n: usize) -> Vec<PatternEntry> {
    let mut p = Vec::new();
    for i in 0..m {
        for j in 0..n {
            p.push((i, j));
        }
    }
    p
}

fn free(n: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![-INF; n], vec![INF; n])
}

pub fn hs6() -> Dense {
    let (lower, upper) = free(2);
    Dense {
        name: "HS6",
        n: 2,
        meq: 1,
        mineq: 0,
        lower,
        upper,
        x0: vec![-1.2, 1.0],
        fstar: 0.0,
        f: |x| (1.0 - x[0]).powi(2),
        grad: |x, g| {
            g[0] = -2.0 * (1.0 - x[0]);
            g[1] = 0.0;
        },
        eq: |x, c| c[0] = 10.0 * (x[1] - x[0] * x[0]),
        jeq: |x, j| {
            j[0] = -20.0 * x[0];
            j[1] = 10.0;
        },
        ineq: none,
        jineq: none,
        hess: |_x, s, l, _m, h| {
            h[0] = 2.0 * s - 20.0 * l[0];
        },
    }
}

pub fn hs7() -> Dense {
    let (lower, upper) = free(2);
    Dense {
        name: "HS7",
        n: 2,
        meq: 1,
        mineq: 0,
        lower,
        upper,
        x0: vec![2.0, 2.0],
        fstar: -(3f64.sqrt()),
        f: |x| (1.0 + x[0] * x[0]).ln() - x[1],
        grad: |x, g| {
            g[0] = 2.0 * x[0] / (1.0 + x[0] * x[0]);
            g[1] = -1.0;
        },
        eq: |x, c| c[0] = (1.0 + x[0] * x[0]).powi(2) + x[1] * x[1] - 4.0,
        jeq: |x, j| {
            j[0] = 4.0 * x[0] * (1.0 + x[0] * x[0]);
            j[1] = 2.0 * x[1];
        },
        ineq: none,
        jineq: none,
        hess: |x, s, l, _m, h| {
            let a = 1.0 + x[0] * x[0];
            h[0] = s * (2.0 - 2.0 * x[0] * x[0]) / (a * a) + l[0] * (4.0 + 12.0 * x[0] * x[0]);
            h[3] = 2.0 * l[0];
        },
    }
}

pub fn hs14() -> Dense {
    let (lower, upper) = free(2);
    Dense {
        name: "HS14",
        n: 2,
        meq: 1,
        mineq: 1,
        lower,
        upper,
        x0: vec![2.0, 2.0],
        fstar: 9.0 - 2.875 * 7f64.sqrt(),
        f: |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 2.0);
            g[1] = 2.0 * (x[1] - 1.0);
        },
        eq: |x, c| c[0] = x[0] - 2.0 * x[1] + 1.0,
        jeq: |_x, j| {
            j[0] = 1.0;
            j[1] = -2.0;
        },
        ineq: |x, c| c[0] = x[0] * x[0] / 4.0 + x[1] * x[1] - 1.0,
        jineq: |x, j| {
            j[0] = x[0] / 2.0;
            j[1] = 2.0 * x[1];
        },
        hess: |_x, s, _l, m, h| {
            h[0] = 2.0 * s + 0.5 * m[0];
            h[3] = 2.0 * s + 2.0 * m[0];
        },
    }
}

pub fn hs21() -> Dense {
    Dense {
        name: "HS21",
        n: 2,
        meq: 0,
        mineq: 1,
        lower: vec![2.0, -50.0],
        upper: vec![50.0, 50.0],
        x0: vec![-1.0, -1.0],
        fstar: -99.96,
        f: |x| 0.01 * x[0] * x[0] + x[1] * x[1] - 100.0,
        grad: |x, g| {
            g[0] = 0.02 * x[0];
            g[1] = 2.0 * x[1];
        },
        eq: none,
        jeq: none,
        ineq: |x, c| c[0] = -10.0 * x[0] + x[1] + 10.0,
        jineq: |_x, j| {
            j[0] = -10.0;
            j[1] = 1.0;
        },
        hess: |_x, s, _l, _m, h| {
            h[0] = 0.02 * s;
            h[3] = 2.0 * s;
        },
    }
}

pub fn hs35() -> Dense {
    Dense {
        name: "HS35",
        n: 3,
        meq: 0,
        mineq: 1,
        lower: vec![0.0; 3],
        upper: vec![INF; 3],
        x0: vec![0.5; 3],
        fstar: 1.0 / 9.0,
        f: |x| {
            9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                + 2.0 * x[0] * x[0]
                + 2.0 * x[1] * x[1]
                + x[2] * x[2]
                + 2.0 * x[0] * x[1]
                + 2.0 * x[0] * x[2]
        },
        grad: |x, g| {
            g[0] = -8.0 + 4.0 * x[0] + 2.0 * x[1] + 2.0 * x[2];
            g[1] = -6.0 + 4.0 * x[1] + 2.0 * x[0];
            g[2] = -4.0 + 2.0 * x[2] + 2.0 * x[0];
        },
        eq: none,
        jeq: none,
        ineq: |x, c| c[0] = x[0] + x[1] + 2.0 * x[2] - 3.0,
        jineq: |_x, j| {
            j[0] = 1.0;
            j[1] = 1.0;
            j[2] = 2.0;
        },
        hess: |_x, s, _l, _m, h| {
            let m = [4.0, 2.0, 2.0, 2.0, 4.0, 0.0, 2.0, 0.0, 2.0];
            for k in 0..9 {
                h[k] = s * m[k];
            }
        },
    }
}

pub fn hs39() -> Dense {
    let (lower, upper) = free(4);
    Dense {
        name: "HS39",
        n: 4,
        meq: 2,
        mineq: 0,
        lower,
        upper,
        x0: vec![2.0; 4],
        fstar: -1.0,
        f: |x| -x[0],
        grad: |_x, g| {
            g[0] = -1.0;
            g[1] = 0.0;
            g[2] = 0.0;
            g[3] = 0.0;
        },
        eq: |x, c| {
            c[0] = x[1] - x[0].powi(3) - x[2] * x[2];
            c[1] = x[0] * x[0] - x[1] - x[3] * x[3];
        },
        jeq: |x, j| {
            j[0] = -3.0 * x[0] * x[0];
            j[1] = 1.0;
            j[2] = -2.0 * x[2];
            j[3] = 0.0;
            j[4] = 2.0 * x[0];
            j[5] = -1.0;
            j[6] = 0.0;
            j[7] = -2.0 * x[3];
        },
        ineq: none,
        jineq: none,
        hess: |x, _s, l, _m, h| {
            h[0] = -6.0 * x[0] * l[0] + 2.0 * l[1];
            h[10] = -2.0 * l[0];
            h[15] = -2.0 * l[1];
        },
    }
}

pub fn hs43() -> Dense {
    let (lower, upper) = free(4);
    Dense {
        name: "HS43",
        n: 4,
        meq: 0,
        mineq: 3,
        lower,
        upper,
        x0: vec![0.0; 4],
        fstar: -44.0,
        f: |x| {
            x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
                - 5.0 * x[0]
                - 5.0 * x[1]
                - 21.0 * x[2]
                + 7.0 * x[3]
        },
        grad: |x, g| {
            g[0] = 2.0 * x[0] - 5.0;
            g[1] = 2.0 * x[1] - 5.0;
            g[2] = 4.0 * x[2] - 21.0;
            g[3] = 2.0 * x[3] + 7.0;
        },
        eq: none,
        jeq: none,
        ineq: |x, c| {
            let sq = |k: usize| x[k] * x[k];
            c[0] = sq(0) + sq(1) + sq(2) + sq(3) + x[0] - x[1] + x[2] - x[3] - 8.0;
            c[1] = sq(0) + 2.0 * sq(1) + sq(2) + 2.0 * sq(3) - x[0] - x[3] - 10.0;
            c[2] = 2.0 * sq(0) + sq(1) + sq(2) + 2.0 * x[0] - x[1] - x[3] - 5.0;
        },
        jineq: |x, j| {
            let r = [
                [
                    2.0 * x[0] + 1.0,
                    2.0 * x[1] - 1.0,
                    2.0 * x[2] + 1.0,
                    2.0 * x[3] - 1.0,
                ],
                [2.0 * x[0] - 1.0, 4.0 * x[1], 2.0 * x[2], 4.0 * x[3] - 1.0],
                [4.0 * x[0] + 2.0, 2.0 * x[1] - 1.0, 2.0 * x[2], -1.0],
            ];
            for i in 0..3 {
                for k in 0..4 {
                    j[i * 4 + k] = r[i][k];
                }
            }
        },
        hess: |_x, s, _l, m, h| {
            let d = [
                2.0 * s + 2.0 * m[0] + 2.0 * m[1] + 4.0 * m[2],
                2.0 * s + 2.0 * m[0] + 4.0 * m[1] + 2.0 * m[2],
                4.0 * s + 2.0 * m[0] + 2.0 * m[1] + 2.0 * m[2],
                2.0 * s + 2.0 * m[0] + 4.0 * m[1],
            ];
            for k in 0..4 {
                h[k * 4 + k] = d[k];
            }
        },
    }
}

pub fn hs71() -> Dense {
    Dense {
        name: "HS71",
        n: 4,
        meq: 1,
        mineq: 1,
        lower: vec![1.0; 4],
        upper: vec![5.0; 4],
        x0: vec![1.0, 5.0, 5.0, 1.0],
        fstar: 17.0140173,
        f: |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        grad: |x, g| {
            g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
            g[1] = x[0] * x[3];
            g[2] = x[0] * x[3] + 1.0;
            g[3] = x[0] * (x[0] + x[1] + x[2]);
        },
        eq: |x, c| c[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0,
        jeq: |x, j| {
            for k in 0..4 {
                j[k] = 2.0 * x[k];
            }
        },
        ineq: |x, c| c[0] = 25.0 - x[0] * x[1] * x[2] * x[3],
        jineq: |x, j| {
            j[0] = -x[1] * x[2] * x[3];
            j[1] = -x[0] * x[2] * x[3];
            j[2] = -x[0] * x[1] * x[3];
            j[3] = -x[0] * x[1] * x[2];
        },
        hess: |x, s, l, m, h| {
            let mut set = |i: usize, j: usize, v: f64| {
                h[i * 4 + j] += v;
                if i != j {
                    h[j * 4 + i] += v;
                }
            };
            // objective
            set(0, 0, s * 2.0 * x[3]);
            set(0, 1, s * x[3]);
            set(0, 2, s * x[3]);
            set(0, 3, s * (2.0 * x[0] + x[1] + x[2]));
            set(1, 3, s * x[0]);
            set(2, 3, s * x[0]);
            // equality
            for k in 0..4 {
                set(k, k, 2.0 * l[0]);
            }
            // inequality 25 - x1x2x3x4
            set(0, 1, -m[0] * x[2] * x[3]);
            set(0, 2, -m[0] * x[1] * x[3]);
            set(0, 3, -m[0] * x[1] * x[2]);
            set(1, 2, -m[0] * x[0] * x[3]);
            set(1, 3, -m[0] * x[0] * x[2]);
            set(2, 3, -m[0] * x[0] * x[1]);
        },
    }
}

pub fn hs76() -> Dense {
    Dense {
        name: "HS76",
        n: 4,
        meq: 0,
        mineq: 3,
        lower: vec![0.0; 4],
        upper: vec![INF; 4],
        x0: vec![0.5; 4],
        fstar: -4.681818181818182,
        f: |x| {
            x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3] - x[0] * x[2]
                + x[2] * x[3]
                - x[0]
                - 3.0 * x[1]
                + x[2]
                - x[3]
        },
        grad: |x, g| {
            g[0] = 2.0 * x[0] - x[2] - 1.0;
            g[1] = x[1] - 3.0;
            g[2] = 2.0 * x[2] - x[0] + x[3] + 1.0;
            g[3] = x[3] + x[2] - 1.0;
        },
        eq: none,
        jeq: none,
        ineq: |x, c| {
            c[0] = x[0] + 2.0 * x[1] + x[2] + x[3] - 5.0;
            c[1] = 3.0 * x[0] + x[1] + 2.0 * x[2] - x[3] - 4.0;
            c[2] = -x[1] - 4.0 * x[2] + 1.5;
        },
        jineq: |_x, j| {
            let r = [
                1.0, 2.0, 1.0, 1.0, 3.0, 1.0, 2.0, -1.0, 0.0, -1.0, -4.0, 0.0,
            ];
            j[..12].copy_from_slice(&r);
        },
        hess: |_x, s, _l, _m, h| {
            let m = [
                2.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 2.0, 1.0, 0.0, 0.0, 1.0, 1.0,
            ];
            for k in 0..16 {
                h[k] = s * m[k];
            }
        },
    }
}

pub fn hs100() -> Dense {
    let (lower, upper) = free(7);
    Dense {
        name: "HS100",
        n: 7,
        meq: 0,
        mineq: 4,
        lower,
        upper,
        x0: vec![1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
        fstar: 680.630057374402,
        f: |x| {
            (x[0] - 10.0).powi(2)
                + 5.0 * (x[1] - 12.0).powi(2)
                + x[2].powi(4)
                + 3.0 * (x[3] - 11.0).powi(2)
                + 10.0 * x[4].powi(6)
                + 7.0 * x[5] * x[5]
                + x[6].powi(4)
                - 4.0 * x[5] * x[6]
                - 10.0 * x[5]
                - 8.0 * x[6]
        },
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 10.0);
            g[1] = 10.0 * (x[1] - 12.0);
            g[2] = 4.0 * x[2].powi(3);
            g[3] = 6.0 * (x[3] - 11.0);
            g[4] = 60.0 * x[4].powi(5);
            g[5] = 14.0 * x[5] - 4.0 * x[6] - 10.0;
            g[6] = 4.0 * x[6].powi(3) - 4.0 * x[5] - 8.0;
        },
        eq: none,
        jeq: none,
        ineq: |x, c| {
            c[0] = 2.0 * x[0] * x[0] + 3.0 * x[1].powi(4) + x[2] + 4.0 * x[3] * x[3] + 5.0 * x[4]
                - 127.0;
            c[1] = 7.0 * x[0] + 3.0 * x[1] + 10.0 * x[2] * x[2] + x[3] - x[4] - 282.0;
            c[2] = 23.0 * x[0] + x[1] * x[1] + 6.0 * x[5] * x[5] - 8.0 * x[6] - 196.0;
            c[3] = 4.0 * x[0] * x[0] + x[1] * x[1] - 3.0 * x[0] * x[1]
                + 2.0 * x[2] * x[2]
                + 5.0 * x[5]
                - 11.0 * x[6];
        },
        jineq: |x, j| {
            let r = [
                [
                    4.0 * x[0],
                    12.0 * x[1].powi(3),
                    1.0,
                    8.0 * x[3],
                    5.0,
                    0.0,
                    0.0,
                ],
                [7.0, 3.0, 20.0 * x[2], 1.0, -1.0, 0.0, 0.0],
                [23.0, 2.0 * x[1], 0.0, 0.0, 0.0, 12.0 * x[5], -8.0],
                [
                    8.0 * x[0] - 3.0 * x[1],
                    2.0 * x[1] - 3.0 * x[0],
                    4.0 * x[2],
                    0.0,
                    0.0,
                    5.0,
                    -11.0,
                ],
            ];
            for i in 0..4 {
                for k in 0..7 {
                    j[i * 7 + k] = r[i][k];
                }
            }
        },
        hess: |x, s, _l, m, h| {
            let mut set = |i: usize, j: usize, v: f64| {
                h[i * 7 + j] += v;
                if i != j {
                    h[j * 7 + i] += v;
                }
            };
            set(0, 0, 2.0 * s + 4.0 * m[0] + 8.0 * m[3]);
            set(
                1,
                1,
                10.0 * s + 36.0 * x[1] * x[1] * m[0] + 2.0 * m[2] + 2.0 * m[3],
            );
            set(0, 1, -3.0 * m[3]);
            set(2, 2, 12.0 * x[2] * x[2] * s + 20.0 * m[1] + 4.0 * m[3]);
            set(3, 3, 6.0 * s + 8.0 * m[0]);
            set(4, 4, 300.0 * x[4].powi(4) * s);
            set(5, 5, 14.0 * s + 12.0 * m[2]);
            set(6, 6, 12.0 * x[6] * x[6] * s);
            set(5, 6, -4.0 * s);
        },
    }
}

/// The HS test set used by the tests and the benchmark.
pub fn hs_set() -> Vec<Dense> {
    vec![
        hs6(),
        hs7(),
        hs14(),
        hs21(),
        hs35(),
        hs39(),
        hs43(),
        hs71(),
        hs76(),
        hs100(),
    ]
}
