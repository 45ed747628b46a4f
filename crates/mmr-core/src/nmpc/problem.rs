//! One NMPC horizon (Eqn. lo) as an [`NlpProblem`].
//!
//! # Decision variables
//! `z = [X^1, ..., X^Nh]`, each `X^k = [p_x, p_y, psi, q_1, ..., q_n]` (the formation
//! layout, `D = 3 + 6 n` entries); `X^0` is the measured state (Eqn. lo8), a parameter.
//! The first-order model `q^{k+1} = q^k + Tc u^k` (Eqn. lo2 / stf; RK4 of `q_dot = u` with
//! constant `u` is exactly this) is used to **eliminate the inputs**:
//! `u^k = (q^{k+1} - q^k) / Tc`, so there are no input variables and no dynamics rows.
//!
//! # Cost (Eqns. tcf, tlcf)
//! `f = sum_{k=0}^{Nh-1} u^k' W_u u^k + sum_{k=1}^{Nh-1} e^k' W_e e^k + e^Nh' W_Nh e^Nh`,
//! `e^k = p^k - p_r^k` (object centre minus reference), written as `0.5 ||r(z)||^2` with
//! linear residuals `r`, so the Gauss-Newton Hessian `J_r' J_r` is the exact cost Hessian.
//!
//! # Constraints
//! * equalities: the grasp constraints `g(X^k) = 0` (Eqn. lo7 / gpco), `3 n` per step;
//! * variable bounds: the admissible joint boxes `q_a^k in Q_i` (Eqn. lo5, cone-modified);
//! * inequality block A, control limits `u^k in U_i` (Eqn. lo5) as
//!   `Delta q - Tc u_max <= 0`, `Tc u_min - Delta q <= 0`;
//! * block B, static obstacles (Eqns. lo3 / StaticObstacleConstr): every base circle and
//!   the object circle inside the step's free polygon `{a . c <= b}`:
//!   `a . c - (b - r - d_safe) <= 0`, linear in the circle centres. Each step has
//!   [`HorizonProblem::faces_per_step`] rows per circle; unused rows are inactive (`-1`);
//! * block C, dynamic obstacles (Eqns. lo4 / doa) in squared form
//!   `(r_dyn + r_m + d_safe,dyn)^2 - ||p_dyn^k - p_m^k||^2 <= 0` for every base circle, the
//!   object circle and every arm circle, with exact first and second derivatives; rows of
//!   obstacles not sensed this horizon are inactive (`-1`).
//!
//! The sparsity patterns depend only on `(n, Nh, faces_per_step, n_dyn)`, so one
//! [`SqpSolver`](crate::sqp::SqpSolver) is reused for every horizon; the data (initial
//! state, reference, polygons, predicted obstacles) are replaced through the setters.

use crate::formation::{FormationError, FormationModel, FormationLayout};
use crate::sqp::{NlpProblem, PatternEntry};

/// A face `a . c <= b` of a free polygon (unit outward normal `a`, metres).
pub type Face = ([f64; 2], f64);

/// One dynamic obstacle as predicted for one step: centre and radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedCircle {
    /// Predicted centre `p_dyn^k` (m).
    pub centre: [f64; 2],
    /// Radius `r_dyn` (m).
    pub radius: f64,
}

/// Weights of Eqns. tcf and tlcf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// `W_u` diagonal per robot.
    pub input: [f64; 6],
    /// `W_e` diagonal.
    pub tracking: [f64; 2],
    /// `W_Nh`.
    pub terminal: f64,
}

/// The NLP of one horizon (see the module docs).
#[derive(Debug, Clone)]
pub struct HorizonProblem {
    model: FormationModel,
    n: usize,
    dim: usize,
    nh: usize,
    tc: f64,
    fmax: usize,
    ndyn: usize,
    d_safe: f64,
    d_safe_dyn: f64,
    weights: Weights,
    u_lo: [f64; 6],
    u_hi: [f64; 6],
    x0: Vec<f64>,
    reference: Vec<[f64; 2]>,
    faces: Vec<Option<Face>>,
    dynamic: Vec<Option<PredictedCircle>>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl HorizonProblem {
    /// A horizon of `nh` steps of `tc` seconds for the team of `model` (built at offset 0),
    /// with up to `faces_per_step` polygon faces per step and `n_dynamic` obstacle slots.
    /// Data start neutral: `X^0 = x0`, reference at `x0`'s object centre, no faces, no
    /// obstacles.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: FormationModel,
        nh: usize,
        tc: f64,
        faces_per_step: usize,
        n_dynamic: usize,
        d_safe: f64,
        d_safe_dyn: f64,
        weights: Weights,
        x0: &[f64],
    ) -> Result<Self, FormationError> {
        if model.layout().offset != 0 {
            return Err(FormationError::DimensionMismatch { what: "NMPC model layout offset", expected: 0, got: model.layout().offset });
        }
        let n = model.n_robots();
        let dim = FormationLayout::new(n).len();
        if x0.len() != dim {
            return Err(FormationError::DimensionMismatch { what: "initial formation state X^0", expected: dim, got: x0.len() });
        }
        let (u_lo, u_hi) = model.config().robot.input_bounds();
        let mut lower = vec![f64::NEG_INFINITY; nh * dim];
        let mut upper = vec![f64::INFINITY; nh * dim];
        let l = model.layout();
        for k in 0..nh {
            for (i, b) in model.admissible_boxes().iter().enumerate() {
                let (lo, hi) = b.bounds();
                for (s, col) in [l.q1(i), l.q2(i), l.q3(i)].into_iter().enumerate() {
                    lower[k * dim + col] = lo[s];
                    upper[k * dim + col] = hi[s];
                }
            }
        }
        let c = [x0[0], x0[1]];
        Ok(HorizonProblem {
            model,
            n,
            dim,
            nh,
            tc,
            fmax: faces_per_step,
            ndyn: n_dynamic,
            d_safe,
            d_safe_dyn,
            weights,
            u_lo,
            u_hi,
            x0: x0.to_vec(),
            reference: vec![c; nh],
            faces: vec![None; nh * faces_per_step],
            dynamic: vec![None; n_dynamic * nh],
            lower,
            upper,
        })
    }

    /// The formation model.
    pub fn model(&self) -> &FormationModel {
        &self.model
    }
    /// Steps `N_h`.
    pub fn steps(&self) -> usize {
        self.nh
    }
    /// `Tc` (s).
    pub fn step_s(&self) -> f64 {
        self.tc
    }
    /// Length `D = 3 + 6 n` of one formation state.
    pub fn state_dim(&self) -> usize {
        self.dim
    }
    /// Polygon face rows per circle and step.
    pub fn faces_per_step(&self) -> usize {
        self.fmax
    }
    /// Number of dynamic obstacle slots.
    pub fn dynamic_slots(&self) -> usize {
        self.ndyn
    }
    /// The initial state `X^0`.
    pub fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    /// Cost weights.
    pub fn weights(&self) -> Weights {
        self.weights
    }
    /// Static clearance `d_safe` (m).
    pub fn d_safe(&self) -> f64 {
        self.d_safe
    }
    /// Dynamic clearance `d_safe,dyn` (m).
    pub fn d_safe_dyn(&self) -> f64 {
        self.d_safe_dyn
    }
    /// Reference object centres `p_r^1..p_r^Nh` (m).
    pub fn reference(&self) -> &[[f64; 2]] {
        &self.reference
    }
    /// The faces of step `k`'s polygon (`1..=Nh`; empty outside).
    pub fn polygon(&self, k: usize) -> Vec<Face> {
        if k == 0 || k > self.nh {
            return Vec::new();
        }
        self.faces[(k - 1) * self.fmax..k * self.fmax].iter().flatten().copied().collect()
    }
    /// Obstacle slot `d`'s predicted circles for steps `1..=Nh`, `None` when not sensed.
    pub fn dynamic(&self, d: usize) -> Option<Vec<PredictedCircle>> {
        if d >= self.ndyn {
            return None;
        }
        self.dynamic[d * self.nh..(d + 1) * self.nh].iter().copied().collect()
    }

    /// Index of entry `j` of `X^k` (`k = 1..=Nh`) in `z`.
    pub fn var(&self, k: usize, j: usize) -> usize {
        (k - 1) * self.dim + j
    }

    /// Sets `X^0` (Eqn. lo8). Errors on a wrong length.
    pub fn set_initial_state(&mut self, x0: &[f64]) -> Result<(), FormationError> {
        if x0.len() != self.dim {
            return Err(FormationError::DimensionMismatch { what: "initial formation state X^0", expected: self.dim, got: x0.len() });
        }
        self.x0.copy_from_slice(x0);
        Ok(())
    }

    /// Sets the reference object centres `p_r^k`, `k = 1..=Nh` (length `Nh`).
    pub fn set_reference(&mut self, reference: &[[f64; 2]]) -> Result<(), FormationError> {
        if reference.len() != self.nh {
            return Err(FormationError::DimensionMismatch { what: "reference samples", expected: self.nh, got: reference.len() });
        }
        self.reference.copy_from_slice(reference);
        Ok(())
    }

    /// Sets the free polygon of step `k` (`1..=Nh`); at most `faces_per_step` faces.
    pub fn set_polygon(&mut self, k: usize, faces: &[Face]) -> Result<(), FormationError> {
        if k == 0 || k > self.nh || faces.len() > self.fmax {
            return Err(FormationError::DimensionMismatch { what: "polygon faces of a step", expected: self.fmax, got: faces.len() });
        }
        let base = (k - 1) * self.fmax;
        for f in 0..self.fmax {
            self.faces[base + f] = faces.get(f).copied();
        }
        Ok(())
    }

    /// Sets obstacle slot `d`'s predicted circles for steps `1..=Nh` (`None` = not sensed).
    pub fn set_dynamic(&mut self, d: usize, circles: Option<&[PredictedCircle]>) -> Result<(), FormationError> {
        if d >= self.ndyn {
            return Err(FormationError::DimensionMismatch { what: "dynamic obstacle slot", expected: self.ndyn, got: d });
        }
        for k in 0..self.nh {
            self.dynamic[d * self.nh + k] = match circles {
                Some(c) => Some(*c.get(k).ok_or(FormationError::DimensionMismatch { what: "predicted obstacle circles", expected: self.nh, got: c.len() })?),
                None => None,
            };
        }
        Ok(())
    }

    fn state<'a>(&'a self, z: &'a [f64], k: usize) -> &'a [f64] {
        if k == 0 {
            &self.x0
        } else {
            &z[(k - 1) * self.dim..k * self.dim]
        }
    }

    /// The formation states `[X^0, X^1, ..., X^Nh]` of a decision vector.
    pub fn states(&self, z: &[f64]) -> Vec<Vec<f64>> {
        (0..=self.nh).map(|k| self.state(z, k).to_vec()).collect()
    }

    /// The inputs `u^k = (q^{k+1} - q^k) / Tc`, `k = 0..Nh-1`, each `6 n` long.
    pub fn controls(&self, z: &[f64]) -> Vec<Vec<f64>> {
        (0..self.nh)
            .map(|k| {
                let (a, b) = (self.state(z, k), self.state(z, k + 1));
                (0..6 * self.n).map(|j| (b[3 + j] - a[3 + j]) / self.tc).collect()
            })
            .collect()
    }

    fn rows_rate(&self) -> usize {
        self.nh * 12 * self.n
    }
    fn rows_static(&self) -> usize {
        self.nh * (self.n + 1) * self.fmax
    }
    fn rows_dyn_per(&self) -> usize {
        2 * self.n + 1
    }
    /// Row counts of the inequality blocks `(rate, static, dynamic)`.
    pub fn inequality_blocks(&self) -> (usize, usize, usize) {
        (self.rows_rate(), self.rows_static(), self.ndyn * self.nh * self.rows_dyn_per())
    }

    /// Static circle `m` (`0..n` bases, `n` object): centre columns inside `X` and radius.
    fn static_circle(&self, m: usize) -> (usize, usize, f64) {
        let l = self.model.layout();
        if m < self.n {
            (l.x(m), l.y(m), self.model.r_base())
        } else {
            (l.px(), l.py(), self.model.r_obj())
        }
    }

    fn residual_scale(&self) -> ([f64; 6], [f64; 2], f64) {
        let w = &self.weights;
        let cu = w.input.map(|v| (2.0 * v).sqrt() / self.tc);
        let ce = w.tracking.map(|v| (2.0 * v).sqrt());
        (cu, ce, (2.0 * w.terminal).sqrt())
    }

    /// Dynamic circle `m` (`0..n` base, `n` object, `n+1+i` arm of robot `i`) of state `x`:
    /// centre, radius and the Jacobian `(col in X, [dcx, dcy])`.
    fn dyn_circle(&self, x: &[f64], m: usize) -> Result<([f64; 2], f64, Vec<(usize, [f64; 2])>), FormationError> {
        let n = self.n;
        if m < n {
            let c = self.model.base_circle(x, m)?;
            Ok((c.centre, c.radius, self.model.base_centre_jacobian(m)))
        } else if m == n {
            let c = self.model.object_circle(x)?;
            Ok((c.centre, c.radius, self.model.object_centre_jacobian()))
        } else {
            let i = m - n - 1;
            let c = self.model.arm_circle(x, i)?;
            Ok((c.centre, c.radius, self.model.arm_centre_jacobian(x, i)?))
        }
    }
}

impl NlpProblem for HorizonProblem {
    fn num_variables(&self) -> usize {
        self.nh * self.dim
    }
    fn num_equalities(&self) -> usize {
        self.nh * 3 * self.n
    }
    fn num_inequalities(&self) -> usize {
        let (a, b, c) = self.inequality_blocks();
        a + b + c
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
    }

    fn objective(&self, z: &[f64]) -> f64 {
        // 0.5 |r|^2 of the residuals below, summed in place (no allocation: this runs at
        // every trial point of every line search).
        let (cu, ce, cn) = self.residual_scale();
        let n6 = 6 * self.n;
        let mut f = 0.0;
        for k in 0..self.nh {
            let (a, b) = (self.state(z, k), self.state(z, k + 1));
            for j in 0..n6 {
                f += 0.5 * (cu[j % 6] * (b[3 + j] - a[3 + j])).powi(2);
            }
        }
        for k in 1..=self.nh {
            let x = self.state(z, k);
            for c in 0..2 {
                let w = if k == self.nh { cn } else { ce[c] };
                f += 0.5 * (w * (x[c] - self.reference[k - 1][c])).powi(2);
            }
        }
        f
    }

    fn gradient(&self, z: &[f64], grad: &mut [f64]) {
        // J_r^T r, written out per residual (the same terms as `residuals` and
        // `residual_jacobian_values`), without temporary vectors.
        let (cu, ce, cn) = self.residual_scale();
        let n6 = 6 * self.n;
        grad.fill(0.0);
        for k in 0..self.nh {
            let (a, b) = (self.state(z, k), self.state(z, k + 1));
            for j in 0..n6 {
                let g = cu[j % 6] * cu[j % 6] * (b[3 + j] - a[3 + j]);
                grad[self.var(k + 1, 3 + j)] += g;
                if k >= 1 {
                    grad[self.var(k, 3 + j)] -= g;
                }
            }
        }
        for k in 1..=self.nh {
            let x = self.state(z, k);
            for c in 0..2 {
                let w = if k == self.nh { cn } else { ce[c] };
                grad[self.var(k, c)] += w * w * (x[c] - self.reference[k - 1][c]);
            }
        }
    }

    fn num_residuals(&self) -> usize {
        self.nh * (6 * self.n + 2)
    }

    fn residuals(&self, z: &[f64], r: &mut [f64]) {
        let (cu, ce, cn) = self.residual_scale();
        let n6 = 6 * self.n;
        for k in 0..self.nh {
            let (a, b) = (self.state(z, k), self.state(z, k + 1));
            for j in 0..n6 {
                r[k * n6 + j] = cu[j % 6] * (b[3 + j] - a[3 + j]);
            }
        }
        let base = self.nh * n6;
        for k in 1..=self.nh {
            let x = self.state(z, k);
            for c in 0..2 {
                let w = if k == self.nh { cn } else { ce[c] };
                r[base + 2 * (k - 1) + c] = w * (x[c] - self.reference[k - 1][c]);
            }
        }
    }

    fn residual_jacobian_pattern(&self) -> Vec<PatternEntry> {
        self.residual_pattern_iter()
    }

    fn residual_jacobian_values(&self, _z: &[f64], v: &mut [f64]) {
        let (cu, ce, cn) = self.residual_scale();
        let mut p = 0;
        for k in 0..self.nh {
            for j in 0..6 * self.n {
                v[p] = cu[j % 6];
                p += 1;
                if k >= 1 {
                    v[p] = -cu[j % 6];
                    p += 1;
                }
            }
        }
        for k in 1..=self.nh {
            for c in 0..2 {
                v[p] = if k == self.nh { cn } else { ce[c] };
                p += 1;
            }
        }
    }

    fn equalities(&self, z: &[f64], g: &mut [f64]) {
        let m = 3 * self.n;
        let gc = self.model.grasp_constraints();
        for k in 1..=self.nh {
            // Lengths match by construction; a failure leaves zeros (cannot happen).
            let _ = gc.values_into(self.state(z, k), &mut g[(k - 1) * m..k * m]);
        }
    }

    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let m = 3 * self.n;
        let pat = self.model.grasp_constraints().jacobian_pattern();
        let mut out = Vec::with_capacity(self.nh * pat.len());
        for k in 1..=self.nh {
            out.extend(pat.iter().map(|&(r, c)| ((k - 1) * m + r, self.var(k, c))));
        }
        out
    }

    fn equality_jacobian_values(&self, z: &[f64], v: &mut [f64]) {
        let gc = self.model.grasp_constraints();
        let per = 16 * self.n;
        for k in 1..=self.nh {
            let _ = gc.jacobian_values_into(self.state(z, k), &mut v[(k - 1) * per..k * per]);
        }
    }

    fn inequalities(&self, z: &[f64], h: &mut [f64]) {
        let n = self.n;
        // A: rates
        let mut row = 0;
        for k in 0..self.nh {
            let (a, b) = (self.state(z, k), self.state(z, k + 1));
            for j in 0..6 * n {
                let d = b[3 + j] - a[3 + j];
                h[row] = d - self.tc * self.u_hi[j % 6];
                h[row + 1] = self.tc * self.u_lo[j % 6] - d;
                row += 2;
            }
        }
        // B: static polygon faces
        for k in 1..=self.nh {
            let x = self.state(z, k);
            for m in 0..=n {
                let (cx, cy, r) = self.static_circle(m);
                for f in 0..self.fmax {
                    h[row] = match self.faces[(k - 1) * self.fmax + f] {
                        Some((a, b)) => a[0] * x[cx] + a[1] * x[cy] - (b - r - self.d_safe),
                        None => -1.0,
                    };
                    row += 1;
                }
            }
        }
        // C: dynamic obstacles
        for d in 0..self.ndyn {
            for k in 1..=self.nh {
                let x = self.state(z, k);
                let pred = self.dynamic[d * self.nh + k - 1];
                for m in 0..self.rows_dyn_per() {
                    h[row] = match (pred, self.dyn_circle(x, m)) {
                        (Some(p), Ok((c, r, _))) => {
                            let rs = p.radius + r + self.d_safe_dyn;
                            rs * rs - ((c[0] - p.centre[0]).powi(2) + (c[1] - p.centre[1]).powi(2))
                        }
                        _ => -1.0,
                    };
                    row += 1;
                }
            }
        }
    }

    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let n = self.n;
        let mut out = Vec::new();
        let mut row = 0;
        for k in 0..self.nh {
            for j in 0..6 * n {
                for _ in 0..2 {
                    out.push((row, self.var(k + 1, 3 + j)));
                    if k >= 1 {
                        out.push((row, self.var(k, 3 + j)));
                    }
                    row += 1;
                }
            }
        }
        for k in 1..=self.nh {
            for m in 0..=n {
                let (cx, cy, _) = self.static_circle(m);
                for _ in 0..self.fmax {
                    out.push((row, self.var(k, cx)));
                    out.push((row, self.var(k, cy)));
                    row += 1;
                }
            }
        }
        let l = self.model.layout();
        for _ in 0..self.ndyn {
            for k in 1..=self.nh {
                for m in 0..self.rows_dyn_per() {
                    if m < n {
                        out.extend([(row, self.var(k, l.x(m))), (row, self.var(k, l.y(m)))]);
                    } else if m == n {
                        out.extend([(row, self.var(k, l.px())), (row, self.var(k, l.py()))]);
                    } else {
                        let i = m - n - 1;
                        for c in [l.x(i), l.y(i), l.phi(i), l.q1(i), l.q2(i)] {
                            out.push((row, self.var(k, c)));
                        }
                    }
                    row += 1;
                }
            }
        }
        out
    }

    fn inequality_jacobian_values(&self, z: &[f64], v: &mut [f64]) {
        let n = self.n;
        let mut p = 0;
        for k in 0..self.nh {
            for _ in 0..6 * n {
                for sign in [1.0, -1.0] {
                    v[p] = sign;
                    p += 1;
                    if k >= 1 {
                        v[p] = -sign;
                        p += 1;
                    }
                }
            }
        }
        for k in 1..=self.nh {
            for _ in 0..=n {
                for f in 0..self.fmax {
                    let a = self.faces[(k - 1) * self.fmax + f].map(|(a, _)| a).unwrap_or([0.0, 0.0]);
                    v[p] = a[0];
                    v[p + 1] = a[1];
                    p += 2;
                }
            }
        }
        for d in 0..self.ndyn {
            for k in 1..=self.nh {
                let x = self.state(z, k);
                let pred = self.dynamic[d * self.nh + k - 1];
                for m in 0..self.rows_dyn_per() {
                    let len = if m <= n { 2 } else { 5 };
                    match (pred, self.dyn_circle(x, m)) {
                        (Some(q), Ok((c, _, jac))) => {
                            let e = [c[0] - q.centre[0], c[1] - q.centre[1]];
                            for (t, (_, dc)) in jac.iter().enumerate().take(len) {
                                v[p + t] = -2.0 * (e[0] * dc[0] + e[1] * dc[1]);
                            }
                        }
                        _ => v[p..p + len].fill(0.0),
                    }
                    p += len;
                }
            }
        }
    }

    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let n = self.n;
        let mut out = Vec::new();
        // cost (Gauss-Newton = exact: linear residuals)
        for k in 0..self.nh {
            for j in 0..6 * n {
                let c1 = self.var(k + 1, 3 + j);
                out.push((c1, c1));
                if k >= 1 {
                    let c0 = self.var(k, 3 + j);
                    out.push((c0, c0));
                    out.push((c1, c0));
                }
            }
        }
        for k in 1..=self.nh {
            for c in 0..2 {
                out.push((self.var(k, c), self.var(k, c)));
            }
        }
        // grasp
        let gp = self.model.grasp_constraints().hessian_pattern();
        for k in 1..=self.nh {
            out.extend(gp.iter().map(|&(r, c)| (self.var(k, r), self.var(k, c))));
        }
        // dynamic
        let l = self.model.layout();
        for _ in 0..self.ndyn {
            for k in 1..=self.nh {
                for m in 0..self.rows_dyn_per() {
                    if m < n {
                        out.extend([(self.var(k, l.x(m)), self.var(k, l.x(m))), (self.var(k, l.y(m)), self.var(k, l.y(m)))]);
                    } else if m == n {
                        out.extend([(self.var(k, l.px()), self.var(k, l.px())), (self.var(k, l.py()), self.var(k, l.py()))]);
                    } else {
                        let i = m - n - 1;
                        let cols = [l.x(i), l.y(i), l.phi(i), l.q1(i), l.q2(i)];
                        for a in 0..5 {
                            for b in 0..=a {
                                out.push((self.var(k, cols[a]), self.var(k, cols[b])));
                            }
                        }
                        for (r, c) in [(l.phi(i), l.phi(i)), (l.q1(i), l.phi(i)), (l.q1(i), l.q1(i)), (l.q2(i), l.phi(i)), (l.q2(i), l.q1(i))] {
                            out.push((self.var(k, r), self.var(k, c)));
                        }
                    }
                }
            }
        }
        out
    }

    fn hessian_values(&self, z: &[f64], sigma: f64, lambda: &[f64], mu: &[f64], v: &mut [f64]) {
        let n = self.n;
        let (cu, ce, cn) = self.residual_scale();
        let mut p = 0;
        for k in 0..self.nh {
            for j in 0..6 * n {
                let a2 = sigma * cu[j % 6] * cu[j % 6];
                v[p] = a2;
                p += 1;
                if k >= 1 {
                    v[p] = a2;
                    v[p + 1] = -a2;
                    p += 2;
                }
            }
        }
        for k in 1..=self.nh {
            for c in 0..2 {
                let w = if k == self.nh { cn } else { ce[c] };
                v[p] = sigma * w * w;
                p += 1;
            }
        }
        let gc = self.model.grasp_constraints();
        let per = 1 + 5 * n;
        let m3 = 3 * n;
        for k in 1..=self.nh {
            let _ = gc.hessian_values_into(self.state(z, k), &lambda[(k - 1) * m3..k * m3], &mut v[p..p + per]);
            p += per;
        }
        let (ra, rb, _) = self.inequality_blocks();
        let mut row = ra + rb;
        for d in 0..self.ndyn {
            for k in 1..=self.nh {
                let x = self.state(z, k);
                let pred = self.dynamic[d * self.nh + k - 1];
                for m in 0..self.rows_dyn_per() {
                    let len = if m <= n { 2 } else { 20 };
                    let w = mu[row];
                    match (pred, self.dyn_circle(x, m)) {
                        (Some(q), Ok((c, _, jac))) if w != 0.0 => {
                            if m <= n {
                                v[p] = -2.0 * w;
                                v[p + 1] = -2.0 * w;
                            } else {
                                let i = m - n - 1;
                                let mut t = 0;
                                for a in 0..5 {
                                    for b in 0..=a {
                                        let (ja, jb) = (jac[a].1, jac[b].1);
                                        v[p + t] = -2.0 * w * (ja[0] * jb[0] + ja[1] * jb[1]);
                                        t += 1;
                                    }
                                }
                                let e = [c[0] - q.centre[0], c[1] - q.centre[1]];
                                if let Ok(hh) = self.model.arm_centre_hessian(x, i, [-2.0 * w * e[0], -2.0 * w * e[1]]) {
                                    for (s, (_, _, val)) in hh.iter().enumerate() {
                                        v[p + 15 + s] = *val;
                                    }
                                }
                            }
                        }
                        _ => v[p..p + len].fill(0.0),
                    }
                    p += len;
                    row += 1;
                }
            }
        }
    }
}

impl HorizonProblem {
    fn residual_pattern_iter(&self) -> Vec<PatternEntry> {
        let mut out = Vec::with_capacity(self.residual_jacobian_pattern_len());
        let n6 = 6 * self.n;
        for k in 0..self.nh {
            for j in 0..n6 {
                out.push((k * n6 + j, self.var(k + 1, 3 + j)));
                if k >= 1 {
                    out.push((k * n6 + j, self.var(k, 3 + j)));
                }
            }
        }
        let base = self.nh * n6;
        for k in 1..=self.nh {
            for c in 0..2 {
                out.push((base + 2 * (k - 1) + c, self.var(k, c)));
            }
        }
        out
    }

    fn residual_jacobian_pattern_len(&self) -> usize {
        let n6 = 6 * self.n;
        n6 + (self.nh - 1) * 2 * n6 + 2 * self.nh
    }
}
