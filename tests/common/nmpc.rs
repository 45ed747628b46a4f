//! Synthetic NMPC-sized nonconvex NLP: a ring of `R` unicycle robots (state
//! `(px, py, θ, v)`, control `(a, ω)`), explicit Euler dynamics
//! `x_{k+1} = x_k + dt f(x_k, u_k)` over `N` stages, tracking a formation reference that
//! moves through circular obstacles. Path constraints per stage: obstacle avoidance
//! (`r² - ‖p - o‖² <= 0`, every robot/obstacle), ring-formation distance limits
//! (`d_min² <= ‖pᵢ - pᵢ₊₁‖² <= d_max²`) and a lateral-acceleration limit `|v ω| <= c`.
//! Bounds on `v`, `a`, `ω`. The start "all robots at rest at the initial state" is feasible.
//!
//! With `N = 24`, `R = 10`: 1480 variables, 1000 equalities, 1920 inequalities.

use mmr_core::optim::{NlpProblem, PatternEntry};

const NX: usize = 4;
const NU: usize = 2;

pub struct Nmpc {
    pub n_stages: usize,
    pub robots: usize,
    pub dt: f64,
    pub x_init: Vec<f64>,
    /// Reference offset along x per stage (the "shifted reference" of receding horizon).
    pub ref_shift: f64,
    pub speed: f64,
    pub obstacles: Vec<(f64, f64, f64)>,
    pub d_min: f64,
    pub d_max: f64,
    pub lat_max: f64,
}

impl Nmpc {
    pub fn new(n_stages: usize, robots: usize) -> Self {
        let mut x_init = Vec::new();
        let rad = 1.0;
        for i in 0..robots {
            let a = 2.0 * std::f64::consts::PI * i as f64 / robots as f64;
            x_init.extend_from_slice(&[rad * a.cos(), rad * a.sin(), 0.0, 0.0]);
        }
        let chord = 2.0 * rad * (std::f64::consts::PI / robots as f64).sin();
        Self {
            n_stages,
            robots,
            dt: 0.25,
            x_init,
            ref_shift: 0.0,
            speed: 1.0,
            obstacles: vec![
                (2.5, 0.3, 0.35),
                (3.5, -0.8, 0.3),
                (4.5, 1.0, 0.3),
                (5.0, 0.0, 0.25),
            ],
            d_min: 0.6 * chord,
            d_max: 1.6 * chord,
            lat_max: 1.5,
        }
    }

    fn nxs(&self) -> usize {
        NX * self.robots
    }
    fn nus(&self) -> usize {
        NU * self.robots
    }
    fn stage_len(&self) -> usize {
        self.nxs() + self.nus()
    }
    /// Index of state component `c` of robot `r` at stage `k` (k = 0..=N).
    pub fn ix(&self, k: usize, r: usize, c: usize) -> usize {
        k * self.stage_len() + NX * r + c
    }
    /// Index of control component `c` of robot `r` at stage `k` (k = 0..N).
    pub fn iu(&self, k: usize, r: usize, c: usize) -> usize {
        k * self.stage_len() + self.nxs() + NU * r + c
    }
    fn n_ineq_per_stage(&self) -> usize {
        self.robots * self.obstacles.len() + 2 * self.robots + 2 * self.robots
    }

    /// Feasible start: every robot at rest at its initial state, zero controls.
    pub fn start(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.num_variables()];
        for k in 0..=self.n_stages {
            for r in 0..self.robots {
                for c in 0..NX {
                    x[self.ix(k, r, c)] = self.x_init[NX * r + c];
                }
            }
        }
        x
    }

    /// Receding-horizon warm start: stage `k + 1` of the previous solution becomes stage `k`
    /// (the last stage is repeated, its control zeroed); multipliers shifted alike.
    pub fn shift(
        &self,
        x: &[f64],
        m: &mmr_core::optim::Multipliers,
    ) -> (Vec<f64>, mmr_core::optim::Multipliers) {
        let sl = self.stage_len();
        let n = x.len();
        let mut xs = x.to_vec();
        xs.copy_within(sl..n, 0);
        // last state: repeat; last control: zero
        let last = self.n_stages * sl;
        xs[last..].copy_from_slice(&x[last..]);
        for k in [self.n_stages - 1] {
            for r in 0..self.robots {
                for c in 0..NU {
                    xs[self.iu(k, r, c)] = 0.0;
                }
            }
        }
        let mut ms = m.clone();
        let nxs = self.nxs();
        // equalities: block 0 = initial state, blocks 1..=N dynamics
        if ms.eq.len() > 2 * nxs {
            let len = ms.eq.len();
            ms.eq.copy_within(2 * nxs..len, nxs);
        }
        let per = self.n_ineq_per_stage();
        if ms.ineq.len() > per {
            let len = ms.ineq.len();
            ms.ineq.copy_within(per..len, 0);
        }
        for v in [&mut ms.lower, &mut ms.upper] {
            let len = v.len();
            v.copy_within(sl..len, 0);
        }
        (xs, ms)
    }

    fn ref_x(&self, k: usize) -> f64 {
        self.ref_shift + self.speed * self.dt * k as f64
    }

    fn weights(&self, k: usize) -> f64 {
        if k == self.n_stages {
            10.0
        } else {
            1.0
        }
    }
}

impl NlpProblem for Nmpc {
    fn num_variables(&self) -> usize {
        (self.n_stages + 1) * self.nxs() + self.n_stages * self.nus()
    }
    fn num_equalities(&self) -> usize {
        (self.n_stages + 1) * self.nxs()
    }
    fn num_inequalities(&self) -> usize {
        self.n_stages * self.n_ineq_per_stage()
    }
    fn variable_bounds(&self, lo: &mut [f64], up: &mut [f64]) {
        lo.fill(f64::NEG_INFINITY);
        up.fill(f64::INFINITY);
        for k in 0..=self.n_stages {
            for r in 0..self.robots {
                let i = self.ix(k, r, 3);
                lo[i] = -0.5;
                up[i] = 2.0;
            }
        }
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                lo[self.iu(k, r, 0)] = -1.0;
                up[self.iu(k, r, 0)] = 1.0;
                lo[self.iu(k, r, 1)] = -1.5;
                up[self.iu(k, r, 1)] = 1.5;
            }
        }
    }
    fn objective(&self, x: &[f64]) -> f64 {
        let mut f = 0.0;
        for k in 1..=self.n_stages {
            let w = self.weights(k);
            for r in 0..self.robots {
                let ex = x[self.ix(k, r, 0)] - (self.x_init[NX * r] + self.ref_x(k));
                let ey = x[self.ix(k, r, 1)] - self.x_init[NX * r + 1];
                f += 0.5 * w * (ex * ex + ey * ey);
            }
        }
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                let (a, om) = (x[self.iu(k, r, 0)], x[self.iu(k, r, 1)]);
                f += 0.5 * 0.1 * (a * a + om * om);
            }
        }
        f
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        for k in 1..=self.n_stages {
            let w = self.weights(k);
            for r in 0..self.robots {
                g[self.ix(k, r, 0)] =
                    w * (x[self.ix(k, r, 0)] - (self.x_init[NX * r] + self.ref_x(k)));
                g[self.ix(k, r, 1)] = w * (x[self.ix(k, r, 1)] - self.x_init[NX * r + 1]);
            }
        }
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                g[self.iu(k, r, 0)] = 0.1 * x[self.iu(k, r, 0)];
                g[self.iu(k, r, 1)] = 0.1 * x[self.iu(k, r, 1)];
            }
        }
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) {
        let nxs = self.nxs();
        for i in 0..nxs {
            c[i] = x[i] - self.x_init[i];
        }
        let dt = self.dt;
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                let (px, py, th, v) = (
                    x[self.ix(k, r, 0)],
                    x[self.ix(k, r, 1)],
                    x[self.ix(k, r, 2)],
                    x[self.ix(k, r, 3)],
                );
                let (a, om) = (x[self.iu(k, r, 0)], x[self.iu(k, r, 1)]);
                let row = (k + 1) * nxs + NX * r;
                c[row] = x[self.ix(k + 1, r, 0)] - px - dt * v * th.cos();
                c[row + 1] = x[self.ix(k + 1, r, 1)] - py - dt * v * th.sin();
                c[row + 2] = x[self.ix(k + 1, r, 2)] - th - dt * om;
                c[row + 3] = x[self.ix(k + 1, r, 3)] - v - dt * a;
            }
        }
    }
    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let nxs = self.nxs();
        let mut p: Vec<PatternEntry> = (0..nxs).map(|i| (i, i)).collect();
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                let row = (k + 1) * nxs + NX * r;
                // px: next px, px, θ, v
                p.extend_from_slice(&[
                    (row, self.ix(k + 1, r, 0)),
                    (row, self.ix(k, r, 0)),
                    (row, self.ix(k, r, 2)),
                    (row, self.ix(k, r, 3)),
                ]);
                p.extend_from_slice(&[
                    (row + 1, self.ix(k + 1, r, 1)),
                    (row + 1, self.ix(k, r, 1)),
                    (row + 1, self.ix(k, r, 2)),
                    (row + 1, self.ix(k, r, 3)),
                ]);
                p.extend_from_slice(&[
                    (row + 2, self.ix(k + 1, r, 2)),
                    (row + 2, self.ix(k, r, 2)),
                    (row + 2, self.iu(k, r, 1)),
                ]);
                p.extend_from_slice(&[
                    (row + 3, self.ix(k + 1, r, 3)),
                    (row + 3, self.ix(k, r, 3)),
                    (row + 3, self.iu(k, r, 0)),
                ]);
            }
        }
        p
    }
    fn equality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        let nxs = self.nxs();
        v[..nxs].fill(1.0);
        let dt = self.dt;
        let mut i = nxs;
        for k in 0..self.n_stages {
            for r in 0..self.robots {
                let (th, vel) = (x[self.ix(k, r, 2)], x[self.ix(k, r, 3)]);
                let vals = [
                    1.0,
                    -1.0,
                    dt * vel * th.sin(),
                    -dt * th.cos(),
                    1.0,
                    -1.0,
                    -dt * vel * th.cos(),
                    -dt * th.sin(),
                    1.0,
                    -1.0,
                    -dt,
                    1.0,
                    -1.0,
                    -dt,
                ];
                v[i..i + 14].copy_from_slice(&vals);
                i += 14;
            }
        }
    }
    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        let mut i = 0;
        let rr = self.robots;
        for k in 1..=self.n_stages {
            for r in 0..rr {
                let (px, py) = (x[self.ix(k, r, 0)], x[self.ix(k, r, 1)]);
                for &(ox, oy, rad) in &self.obstacles {
                    h[i] = rad * rad - (px - ox).powi(2) - (py - oy).powi(2);
                    i += 1;
                }
            }
            for r in 0..rr {
                let s = (r + 1) % rr;
                let d2 = (x[self.ix(k, r, 0)] - x[self.ix(k, s, 0)]).powi(2)
                    + (x[self.ix(k, r, 1)] - x[self.ix(k, s, 1)]).powi(2);
                h[i] = d2 - self.d_max * self.d_max;
                h[i + 1] = self.d_min * self.d_min - d2;
                i += 2;
            }
            // lateral acceleration at the control of stage k - 1 with the speed of stage k - 1
            for r in 0..rr {
                let vo = x[self.ix(k - 1, r, 3)] * x[self.iu(k - 1, r, 1)];
                h[i] = vo - self.lat_max;
                h[i + 1] = -vo - self.lat_max;
                i += 2;
            }
        }
    }
    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let mut p = Vec::new();
        let mut i = 0;
        let rr = self.robots;
        for k in 1..=self.n_stages {
            for r in 0..rr {
                for _ in &self.obstacles {
                    p.push((i, self.ix(k, r, 0)));
                    p.push((i, self.ix(k, r, 1)));
                    i += 1;
                }
            }
            for r in 0..rr {
                let s = (r + 1) % rr;
                for row in [i, i + 1] {
                    p.extend_from_slice(&[
                        (row, self.ix(k, r, 0)),
                        (row, self.ix(k, s, 0)),
                        (row, self.ix(k, r, 1)),
                        (row, self.ix(k, s, 1)),
                    ]);
                }
                i += 2;
            }
            for r in 0..rr {
                for row in [i, i + 1] {
                    p.push((row, self.ix(k - 1, r, 3)));
                    p.push((row, self.iu(k - 1, r, 1)));
                }
                i += 2;
            }
        }
        p
    }
    fn inequality_jacobian_values(&self, x: &[f64], v: &mut [f64]) {
        let mut i = 0;
        let rr = self.robots;
        for k in 1..=self.n_stages {
            for r in 0..rr {
                let (px, py) = (x[self.ix(k, r, 0)], x[self.ix(k, r, 1)]);
                for &(ox, oy, _) in &self.obstacles {
                    v[i] = -2.0 * (px - ox);
                    v[i + 1] = -2.0 * (py - oy);
                    i += 2;
                }
            }
            for r in 0..rr {
                let s = (r + 1) % rr;
                let dx = x[self.ix(k, r, 0)] - x[self.ix(k, s, 0)];
                let dy = x[self.ix(k, r, 1)] - x[self.ix(k, s, 1)];
                for sign in [1.0, -1.0] {
                    v[i..i + 4].copy_from_slice(&[
                        sign * 2.0 * dx,
                        -sign * 2.0 * dx,
                        sign * 2.0 * dy,
                        -sign * 2.0 * dy,
                    ]);
                    i += 4;
                }
            }
            for r in 0..rr {
                let (vel, om) = (x[self.ix(k - 1, r, 3)], x[self.iu(k - 1, r, 1)]);
                v[i..i + 4].copy_from_slice(&[om, vel, -om, -vel]);
                i += 4;
            }
        }
    }
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let mut p = Vec::new();
        let rr = self.robots;
        for k in 0..=self.n_stages {
            for r in 0..rr {
                for c in 0..NX {
                    p.push((self.ix(k, r, c), self.ix(k, r, c)));
                }
                // ring pair coupling (px_r, px_s), (py_r, py_s)
                let s = (r + 1) % rr;
                p.push((self.ix(k, r, 0), self.ix(k, s, 0)));
                p.push((self.ix(k, r, 1), self.ix(k, s, 1)));
                if k < self.n_stages {
                    p.push((self.ix(k, r, 3), self.ix(k, r, 2))); // v-θ from dynamics
                    p.push((self.ix(k, r, 3), self.iu(k, r, 1))); // v-ω from lateral limit
                    p.push((self.iu(k, r, 0), self.iu(k, r, 0)));
                    p.push((self.iu(k, r, 1), self.iu(k, r, 1)));
                }
            }
        }
        p
    }
    fn hessian_values(&self, x: &[f64], sg: f64, l: &[f64], m: &[f64], v: &mut [f64]) {
        let rr = self.robots;
        let nxs = self.nxs();
        let dt = self.dt;
        let nobs = self.obstacles.len();
        let per = self.n_ineq_per_stage();
        let mut i = 0;
        for k in 0..=self.n_stages {
            for r in 0..rr {
                let w = if k >= 1 { sg * self.weights(k) } else { 0.0 };
                let mut d = [w, w, 0.0, 0.0];
                let (th, vel) = (x[self.ix(k, r, 2)], x[self.ix(k, r, 3)]);
                if k < self.n_stages {
                    let row = (k + 1) * nxs + NX * r;
                    // -dt v cosθ and -dt v sinθ: ∂²/∂θ² = dt v cosθ, dt v sinθ
                    d[2] += l[row] * dt * vel * th.cos() + l[row + 1] * dt * vel * th.sin();
                }
                let (mut cx, mut cy) = (0.0, 0.0);
                if k >= 1 {
                    let base = (k - 1) * per;
                    for o in 0..nobs {
                        let mu = m[base + r * nobs + o];
                        d[0] -= 2.0 * mu;
                        d[1] -= 2.0 * mu;
                    }
                    // ring pairs: pair r couples (r, r+1); pair r-1 couples (r-1, r)
                    let pb = base + rr * nobs;
                    let pr = r;
                    let pl = (r + rr - 1) % rr;
                    for pair in [pr, pl] {
                        let coef = 2.0 * (m[pb + 2 * pair] - m[pb + 2 * pair + 1]);
                        d[0] += coef;
                        d[1] += coef;
                    }
                    let coef = -2.0 * (m[pb + 2 * pr] - m[pb + 2 * pr + 1]);
                    cx = coef;
                    cy = coef;
                }
                for c in 0..NX {
                    v[i] = d[c];
                    i += 1;
                }
                v[i] = cx;
                v[i + 1] = cy;
                i += 2;
                if k < self.n_stages {
                    let row = (k + 1) * nxs + NX * r;
                    // ∂²/∂v∂θ of -dt v cosθ = dt sinθ; of -dt v sinθ = -dt cosθ
                    v[i] = l[row] * dt * th.sin() - l[row + 1] * dt * th.cos();
                    // lateral: ±v ω, stage k + 1 block
                    let lb = k * per + rr * nobs + 2 * rr + 2 * r;
                    v[i + 1] = m[lb] - m[lb + 1];
                    v[i + 2] = sg * 0.1;
                    v[i + 3] = sg * 0.1;
                    i += 4;
                }
            }
        }
    }
}
