//! One NMPC horizon (Eqn. lo) as an [`NlpProblem`], in **grasp-reduced coordinates**.
//!
//! # Decision variables
//! The grasp constraints (Eqn. gpco) fix every base pose once the object pose and the
//! robot's arm joints are known:
//!
//! ```text
//! theta_i = psi + gamma_i + pi - q_i3                 (EE-link direction, = phi_i + q_i1)
//! phi_i   = theta_i - q_i1
//! [x_i, y_i] = p + R(psi) r_i - q_i2 [cos theta_i, sin theta_i]
//! ```
//!
//! so the horizon is planned in `z = [Z^1, ..., Z^Nh]`, `Z^k = [p_x, p_y, psi, q_11, q_12,
//! q_13, ..., q_n3]` (`3 + 3 n` entries per step instead of `3 + 6 n`), and the formation
//! state `X^k` is the map above applied to `Z^k` ([`HorizonProblem::expand`]). The grasp
//! constraints then hold exactly at every step and need no rows, and the QP of each SQP
//! iteration is less than half as wide: its KKT factor, the bulk of the solve time, shrinks
//! accordingly. `X^0` is the measured state (Eqn. lo8), a parameter, used as measured.
//!
//! The first-order model `q^{k+1} = q^k + Tc u^k` (Eqn. lo2 / stf; RK4 of `q_dot = u` with
//! constant `u` is exactly this) **eliminates the inputs**: `u^k = (X^{k+1} - X^k) / Tc` on
//! the robot entries, so there are no input variables and no dynamics rows.
//!
//! # Cost (Eqns. tcf, tlcf)
//! `f = sum_{k=0}^{Nh-1} u^k' W_u u^k + sum_{k=1}^{Nh-1} e^k' W_e e^k + e^Nh' W_Nh e^Nh`,
//! `e^k = p^k - p_r^k` (object centre minus reference), written as `0.5 ||r(z)||^2`; the
//! base-velocity residuals are nonlinear in `z`, and the SQP uses the Gauss-Newton
//! Hessian `J_r' J_r` (positive semidefinite, so no convexification is needed).
//!
//! # Constraints (all `h(z) <= 0`)
//! * variable bounds: the admissible joint boxes `q_a^k in Q_i` (Eqn. lo5, cone-modified);
//! * block A, control limits `u^k in U_i` (Eqn. lo5): `Delta s - Tc u_max <= 0`,
//!   `Tc u_min - Delta s <= 0` for the six robot entries `s = [x, y, phi, q1, q2, q3]`
//!   (linear for the arm joints, nonlinear for the base through the map above);
//! * block B, static obstacles (Eqns. lo3 / StaticObstacleConstr): every base circle and
//!   the object circle inside the step's free polygon `{a . c <= b}`:
//!   `a . c - (b - r - d_safe - delta_k) <= 0`, `delta_k` the step's static clearance
//!   back-off ([`HorizonProblem::set_backoff`], zero unless set; `rti` mode sets it). Each step has [`HorizonProblem::faces_per_step`] rows
//!   per circle; unused rows are inactive (`-1`);
//! * block C, dynamic obstacles (Eqns. lo4 / doa) in squared form
//!   `(r_dyn + r_m + d_safe,dyn + epsilon_k)^2 - ||p_dyn^k - p_m^k||^2 <= 0` (`epsilon_k` the
//!   dynamic back-off) for every base circle, the
//!   object circle and every arm circle; rows of obstacles not sensed this horizon are
//!   inactive (`-1`).
//!
//! Every point the constraints use (base centre, arm-circle centre) is a point at fraction
//! `f` of robot `i`'s arm, `P_i(f) = p + R(psi) r_i - (1 - f) q_i2 [cos theta_i, sin
//! theta_i]` (`f = 0` the base, `f = 1` the grasp point), whose Jacobian has five columns
//! `[p_x, p_y, psi, q_i2, q_i3]` of its step.
//!
//! The sparsity patterns depend only on `(n, Nh, faces_per_step, n_dyn)`, so one
//! [`SqpSolver`](crate::optim::SqpSolver) is reused for every horizon; the data (initial
//! state, reference, polygons, predicted obstacles) are replaced through the setters.

use crate::formation::{FormationError, FormationLayout, FormationModel};
use crate::optim::{Multipliers, NlpProblem, PatternEntry};
use std::f64::consts::PI;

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

/// Entries of a robot state `[x, y, phi, q1, q2, q3]` per step that depend on `Z^k`:
/// the number of reduced columns of each (see [`HorizonProblem::entry_columns`]).
const ENTRY_LEN: [usize; 6] = [4, 4, 3, 1, 1, 1];

/// Jacobians of one robot's base centre and arm-circle centre at one step, over the step's
/// columns `[p_x, p_y, psi, q_i2, q_i3]` (the derivative callbacks; the value callbacks
/// compute the points on demand).
#[derive(Debug, Clone, Copy, Default)]
struct RobotKinematics {
    base_jacobian: [[f64; 2]; 5],
    arm_jacobian: [[f64; 2]; 5],
}

/// The NLP of one horizon (see the module docs).
#[derive(Debug, Clone)]
pub struct HorizonProblem {
    model: FormationModel,
    n: usize,
    dim: usize,
    rdim: usize,
    nh: usize,
    tc: f64,
    fmax: usize,
    ndyn: usize,
    d_safe: f64,
    d_safe_dyn: f64,
    /// Clearance back-offs per step `k = 1..=Nh` (m): static `delta_k`, dynamic `epsilon_k`.
    backoff_static: Vec<f64>,
    backoff_dynamic: Vec<f64>,
    weights: Weights,
    u_lo: [f64; 6],
    u_hi: [f64; 6],
    grasps: Vec<([f64; 2], f64)>,
    r_base: f64,
    r_obj: f64,
    r_arm: f64,
    arm_shift: f64,
    x0: Vec<f64>,
    reference: Vec<[f64; 2]>,
    faces: Vec<Option<Face>>,
    dynamic: Vec<Option<PredictedCircle>>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Residual Jacobian pattern as CSR: row pointers and columns.
    residual_rows: Vec<usize>,
    residual_cols: Vec<usize>,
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
            return Err(FormationError::DimensionMismatch {
                what: "NMPC model layout offset",
                expected: 0,
                got: model.layout().offset,
            });
        }
        if nh == 0 {
            return Err(FormationError::DimensionMismatch {
                what: "NMPC horizon steps",
                expected: 1,
                got: 0,
            });
        }
        let n = model.n_robots();
        let dim = FormationLayout::new(n).len();
        if x0.len() != dim {
            return Err(FormationError::DimensionMismatch {
                what: "initial formation state X^0",
                expected: dim,
                got: x0.len(),
            });
        }
        let rdim = 3 + 3 * n;
        let (u_lo, u_hi) = model.config().robot.input_bounds();
        let mut lower = vec![f64::NEG_INFINITY; nh * rdim];
        let mut upper = vec![f64::INFINITY; nh * rdim];
        for k in 0..nh {
            for (i, b) in model.admissible_boxes().iter().enumerate() {
                let (lo, hi) = b.bounds();
                for s in 0..3 {
                    lower[k * rdim + 3 + 3 * i + s] = lo[s];
                    upper[k * rdim + 3 + 3 * i + s] = hi[s];
                }
            }
        }
        let grasps = model
            .config()
            .object
            .grasps
            .iter()
            .map(|g| (g.point, g.angle))
            .collect();
        let c = [x0[0], x0[1]];
        let mut p = HorizonProblem {
            n,
            dim,
            rdim,
            nh,
            tc,
            fmax: faces_per_step,
            ndyn: n_dynamic,
            d_safe,
            d_safe_dyn,
            backoff_static: vec![0.0; nh],
            backoff_dynamic: vec![0.0; nh],
            weights,
            u_lo,
            u_hi,
            grasps,
            r_base: model.r_base(),
            r_obj: model.r_obj(),
            r_arm: model.r_arm(),
            arm_shift: model.arm_shift(),
            model,
            x0: x0.to_vec(),
            reference: vec![c; nh],
            faces: vec![None; nh * faces_per_step],
            dynamic: vec![None; n_dynamic * nh],
            lower,
            upper,
            residual_rows: Vec::new(),
            residual_cols: Vec::new(),
        };
        let (rows, cols) = p.residual_csr();
        p.residual_rows = rows;
        p.residual_cols = cols;
        Ok(p)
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
    /// Length `D = 3 + 6 n` of one formation state `X^k`.
    pub fn state_dim(&self) -> usize {
        self.dim
    }
    /// Length `3 + 3 n` of one reduced step `Z^k` (object pose and arm joints).
    pub fn reduced_dim(&self) -> usize {
        self.rdim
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
        self.faces[(k - 1) * self.fmax..k * self.fmax]
            .iter()
            .flatten()
            .copied()
            .collect()
    }
    /// Obstacle slot `d`'s predicted circles for steps `1..=Nh`, `None` when not sensed.
    pub fn dynamic(&self, d: usize) -> Option<Vec<PredictedCircle>> {
        if d >= self.ndyn {
            return None;
        }
        self.dynamic[d * self.nh..(d + 1) * self.nh]
            .iter()
            .copied()
            .collect()
    }

    /// Index of entry `j` of `Z^k` (`k = 1..=Nh`, `j < 3 + 3 n`) in `z`.
    pub fn var(&self, k: usize, j: usize) -> usize {
        (k - 1) * self.rdim + j
    }

    /// Sets `X^0` (Eqn. lo8). Errors on a wrong length.
    pub fn set_initial_state(&mut self, x0: &[f64]) -> Result<(), FormationError> {
        if x0.len() != self.dim {
            return Err(FormationError::DimensionMismatch {
                what: "initial formation state X^0",
                expected: self.dim,
                got: x0.len(),
            });
        }
        self.x0.copy_from_slice(x0);
        Ok(())
    }

    /// Sets the reference object centres `p_r^k`, `k = 1..=Nh` (length `Nh`).
    pub fn set_reference(&mut self, reference: &[[f64; 2]]) -> Result<(), FormationError> {
        if reference.len() != self.nh {
            return Err(FormationError::DimensionMismatch {
                what: "reference samples",
                expected: self.nh,
                got: reference.len(),
            });
        }
        self.reference.copy_from_slice(reference);
        Ok(())
    }

    /// Sets the clearance back-offs (m, one per step `1..=Nh`, finite and non-negative):
    /// `static_per_step` (`delta_k`) is added to `d_safe` in the polygon rows,
    /// `dynamic_per_step` (`epsilon_k`) to `d_safe,dyn` in the dynamic-obstacle rows.
    pub fn set_backoff(
        &mut self,
        static_per_step: &[f64],
        dynamic_per_step: &[f64],
    ) -> Result<(), FormationError> {
        for (what, v) in [("static", static_per_step), ("dynamic", dynamic_per_step)] {
            if v.len() != self.nh {
                return Err(FormationError::DimensionMismatch {
                    what: "clearance back-off per step",
                    expected: self.nh,
                    got: v.len(),
                });
            }
            if let Some((k, &value)) = v
                .iter()
                .enumerate()
                .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
            {
                return Err(FormationError::OutOfRange {
                    field: format!("{what} clearance back-off of step {}", k + 1),
                    value,
                    expected: "finite and >= 0 m".into(),
                });
            }
        }
        self.backoff_static.copy_from_slice(static_per_step);
        self.backoff_dynamic.copy_from_slice(dynamic_per_step);
        Ok(())
    }

    /// The static and dynamic clearance back-offs of steps `1..=Nh` (m).
    pub fn backoff(&self) -> (&[f64], &[f64]) {
        (&self.backoff_static, &self.backoff_dynamic)
    }

    /// Sets the free polygon of step `k` (`1..=Nh`); at most `faces_per_step` faces.
    pub fn set_polygon(&mut self, k: usize, faces: &[Face]) -> Result<(), FormationError> {
        if k == 0 || k > self.nh {
            return Err(FormationError::DimensionMismatch {
                what: "polygon step (1..=Nh)",
                expected: self.nh,
                got: k,
            });
        }
        if faces.len() > self.fmax {
            return Err(FormationError::DimensionMismatch {
                what: "polygon faces of a step",
                expected: self.fmax,
                got: faces.len(),
            });
        }
        let base = (k - 1) * self.fmax;
        for f in 0..self.fmax {
            self.faces[base + f] = faces.get(f).copied();
        }
        Ok(())
    }

    /// Sets obstacle slot `d`'s predicted circles for steps `1..=Nh` (`None` = not sensed).
    pub fn set_dynamic(
        &mut self,
        d: usize,
        circles: Option<&[PredictedCircle]>,
    ) -> Result<(), FormationError> {
        if d >= self.ndyn {
            return Err(FormationError::DimensionMismatch {
                what: "dynamic obstacle slot",
                expected: self.ndyn,
                got: d,
            });
        }
        if let Some(c) = circles {
            if c.len() < self.nh {
                return Err(FormationError::DimensionMismatch {
                    what: "predicted obstacle circles",
                    expected: self.nh,
                    got: c.len(),
                });
            }
        }
        for k in 0..self.nh {
            self.dynamic[d * self.nh + k] = circles.map(|c| c[k]);
        }
        Ok(())
    }

    /// Keeps the dynamic obstacles' rows of the steps `1..=steps` only (the later ones
    /// inactive until the next [`Self::set_dynamic`]): the planner's shortened foresight
    /// where no plan keeps clear of the full constant-velocity prediction
    /// ([`crate::nmpc::HorizonSolution::dynamic_foresight_steps`]).
    pub fn limit_dynamic_foresight(&mut self, steps: usize) {
        for d in 0..self.ndyn {
            for k in steps.min(self.nh)..self.nh {
                self.dynamic[d * self.nh + k] = None;
            }
        }
    }

    /// Whether some dynamic obstacle slot is active at some step.
    pub fn has_dynamic(&self) -> bool {
        self.dynamic.iter().any(Option::is_some)
    }

    /// The reduced step `Z = [p_x, p_y, psi, q_11, q_12, q_13, ...]` of a formation state.
    pub fn reduce(&self, x: &[f64]) -> Result<Vec<f64>, FormationError> {
        if x.len() != self.dim {
            return Err(FormationError::DimensionMismatch {
                what: "formation state X",
                expected: self.dim,
                got: x.len(),
            });
        }
        let l = self.model.layout();
        let mut z = Vec::with_capacity(self.rdim);
        z.extend_from_slice(&x[..3]);
        for i in 0..self.n {
            z.extend([x[l.q1(i)], x[l.q2(i)], x[l.q3(i)]]);
        }
        Ok(z)
    }

    /// The formation state `X` of a reduced step `Z` (the map in the module docs): the
    /// grasp constraints hold exactly.
    pub fn expand(&self, z: &[f64]) -> Result<Vec<f64>, FormationError> {
        if z.len() != self.rdim {
            return Err(FormationError::DimensionMismatch {
                what: "reduced step Z",
                expected: self.rdim,
                got: z.len(),
            });
        }
        Ok(self.expand_unchecked(z))
    }

    fn expand_unchecked(&self, zk: &[f64]) -> Vec<f64> {
        let l = self.model.layout();
        let mut x = vec![0.0; self.dim];
        x[..3].copy_from_slice(&zk[..3]);
        for i in 0..self.n {
            x[l.robot(i)..l.robot(i) + 6].copy_from_slice(&self.robot_state_of(zk, i));
        }
        x
    }

    /// Point at fraction `f` of robot `i`'s arm for the reduced step `zk`, with its
    /// Jacobian over `[p_x, p_y, psi, q_i2, q_i3]`.
    fn arm_point(&self, zk: &[f64], i: usize, f: f64) -> ([f64; 2], [[f64; 2]; 5]) {
        let (r, gamma) = self.grasps[i];
        let (sp, cp) = zk[2].sin_cos();
        let q2 = zk[4 + 3 * i];
        let theta = zk[2] + gamma + PI - zk[5 + 3 * i];
        let (st, ct) = theta.sin_cos();
        let a = (1.0 - f) * q2;
        let g = [zk[0] + cp * r[0] - sp * r[1], zk[1] + sp * r[0] + cp * r[1]];
        let dg = [-sp * r[0] - cp * r[1], cp * r[0] - sp * r[1]];
        let p = [g[0] - a * ct, g[1] - a * st];
        let j = [
            [1.0, 0.0],
            [0.0, 1.0],
            [dg[0] + a * st, dg[1] - a * ct],
            [-(1.0 - f) * ct, -(1.0 - f) * st],
            [-a * st, a * ct],
        ];
        (p, j)
    }

    fn robot_kinematics(&self, zk: &[f64], i: usize) -> RobotKinematics {
        RobotKinematics {
            base_jacobian: self.arm_point(zk, i, 0.0).1,
            arm_jacobian: self.arm_point(zk, i, self.arm_shift).1,
        }
    }

    /// Kinematics of every robot at every step `1..=Nh`, index `(k - 1) n + i`.
    fn kinematics(&self, z: &[f64]) -> Vec<RobotKinematics> {
        let mut out = Vec::with_capacity(self.nh * self.n);
        for k in 1..=self.nh {
            let zk = &z[(k - 1) * self.rdim..k * self.rdim];
            for i in 0..self.n {
                out.push(self.robot_kinematics(zk, i));
            }
        }
        out
    }

    /// The reduced step `Z^k` (`k >= 1`) of `z`.
    fn step<'z>(&self, z: &'z [f64], k: usize) -> &'z [f64] {
        &z[(k - 1) * self.rdim..k * self.rdim]
    }

    /// Point at fraction `f` of robot `i`'s arm (see [`Self::arm_point`]) without its
    /// Jacobian: the value callbacks, which run at every line-search trial point, need no
    /// allocation and no derivatives.
    fn point(&self, zk: &[f64], i: usize, f: f64) -> [f64; 2] {
        let (r, gamma) = self.grasps[i];
        let (sp, cp) = zk[2].sin_cos();
        let (st, ct) = (zk[2] + gamma + PI - zk[5 + 3 * i]).sin_cos();
        let a = (1.0 - f) * zk[4 + 3 * i];
        [
            zk[0] + cp * r[0] - sp * r[1] - a * ct,
            zk[1] + sp * r[0] + cp * r[1] - a * st,
        ]
    }

    /// Robot `i`'s state `[x, y, phi, q1, q2, q3]` at step `k` (`0` = measured).
    fn robot_state(&self, z: &[f64], k: usize, i: usize) -> [f64; 6] {
        if k == 0 {
            let l = self.model.layout();
            let s = &self.x0[l.robot(i)..l.robot(i) + 6];
            return [s[0], s[1], s[2], s[3], s[4], s[5]];
        }
        self.robot_state_of(self.step(z, k), i)
    }

    /// Robot `i`'s state `[x, y, phi, q1, q2, q3]` of the reduced step `zk` (the map of
    /// the module docs).
    fn robot_state_of(&self, zk: &[f64], i: usize) -> [f64; 6] {
        let b = self.point(zk, i, 0.0);
        let q = &zk[3 + 3 * i..6 + 3 * i];
        let phi = zk[2] + self.grasps[i].1 + PI - q[2] - q[0];
        [b[0], b[1], phi, q[0], q[1], q[2]]
    }

    /// Obstacle-row circle `m` (`0..n` base, `n` object, `n+1+i` arm of robot `i`) at step
    /// `k`: centre and radius (m).
    fn dynamic_circle(&self, z: &[f64], k: usize, m: usize) -> ([f64; 2], f64) {
        let (n, zk) = (self.n, self.step(z, k));
        if m < n {
            (self.point(zk, m, 0.0), self.r_base)
        } else if m == n {
            ([zk[0], zk[1]], self.r_obj)
        } else {
            (self.point(zk, m - n - 1, self.arm_shift), self.r_arm)
        }
    }

    /// Calls `visit(row, value)` for every residual in row order (the rows of
    /// `residual_csr`), without allocating.
    fn for_each_residual(&self, z: &[f64], mut visit: impl FnMut(usize, f64)) {
        let (cu, ce, cn) = self.residual_scale();
        let mut row = 0;
        for k in 1..=self.nh {
            for i in 0..self.n {
                let (a, b) = (self.robot_state(z, k - 1, i), self.robot_state(z, k, i));
                for j in 0..6 {
                    visit(row, cu[j] * (b[j] - a[j]));
                    row += 1;
                }
            }
        }
        for k in 1..=self.nh {
            for (c, &we) in ce.iter().enumerate() {
                let w = if k == self.nh { cn } else { we };
                visit(row, w * (z[self.var(k, c)] - self.reference[k - 1][c]));
                row += 1;
            }
        }
    }

    /// Columns of `z` that entry `j` of robot `i`'s state at step `k >= 1` depends on
    /// (lengths [`ENTRY_LEN`]).
    fn entry_columns(&self, k: usize, i: usize, j: usize) -> Vec<usize> {
        let q = |s: usize| self.var(k, 3 + 3 * i + s);
        match j {
            0 => vec![self.var(k, 0), self.var(k, 2), q(1), q(2)],
            1 => vec![self.var(k, 1), self.var(k, 2), q(1), q(2)],
            2 => vec![self.var(k, 2), q(0), q(2)],
            _ => vec![q(j - 3)],
        }
    }

    /// Derivatives of entry `j` in the order of [`Self::entry_columns`], times `scale`.
    fn entry_derivatives(kin: &RobotKinematics, j: usize, scale: f64, out: &mut [f64]) {
        let jb = &kin.base_jacobian;
        match j {
            0 | 1 => {
                out[0] = scale * jb[j][j];
                out[1] = scale * jb[2][j];
                out[2] = scale * jb[3][j];
                out[3] = scale * jb[4][j];
            }
            2 => {
                out[0] = scale;
                out[1] = -scale;
                out[2] = -scale;
            }
            _ => out[0] = scale,
        }
    }

    /// Columns of a difference `s^k_j - s^{k-1}_j` (step `k` first, then `k - 1` if it is a
    /// variable step).
    fn difference_columns(&self, k: usize, i: usize, j: usize) -> Vec<usize> {
        let mut c = self.entry_columns(k, i, j);
        if k >= 2 {
            c.extend(self.entry_columns(k - 1, i, j));
        }
        c
    }

    /// Writes `scale * d(s^k_j - s^{k-1}_j)/dz` in the order of `difference_columns`;
    /// returns the number written.
    fn difference_derivatives(
        &self,
        kin: &[RobotKinematics],
        k: usize,
        i: usize,
        j: usize,
        scale: f64,
        out: &mut [f64],
    ) -> usize {
        let len = ENTRY_LEN[j];
        Self::entry_derivatives(&kin[(k - 1) * self.n + i], j, scale, &mut out[..len]);
        if k >= 2 {
            Self::entry_derivatives(
                &kin[(k - 2) * self.n + i],
                j,
                -scale,
                &mut out[len..2 * len],
            );
            2 * len
        } else {
            len
        }
    }

    /// Five columns `[p_x, p_y, psi, q_i2, q_i3]` of step `k`.
    fn point_columns(&self, k: usize, i: usize) -> [usize; 5] {
        [
            self.var(k, 0),
            self.var(k, 1),
            self.var(k, 2),
            self.var(k, 4 + 3 * i),
            self.var(k, 5 + 3 * i),
        ]
    }

    /// The formation states `[X^0, X^1, ..., X^Nh]` of a decision vector.
    pub fn states(&self, z: &[f64]) -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(self.nh + 1);
        out.push(self.x0.clone());
        for k in 1..=self.nh {
            out.push(self.expand_unchecked(&z[(k - 1) * self.rdim..k * self.rdim]));
        }
        out
    }

    /// The decision vector of formation states `X^1..X^Nh` (e.g. a warm start).
    pub fn decision_vector(&self, states: &[Vec<f64>]) -> Result<Vec<f64>, FormationError> {
        if states.len() != self.nh {
            return Err(FormationError::DimensionMismatch {
                what: "horizon states X^1..X^Nh",
                expected: self.nh,
                got: states.len(),
            });
        }
        let mut z = Vec::with_capacity(self.nh * self.rdim);
        for x in states {
            z.extend(self.reduce(x)?);
        }
        Ok(z)
    }

    /// The inputs `u^k = (X^{k+1} - X^k) / Tc` on the robot entries, `k = 0..Nh-1`, each
    /// `6 n` long.
    pub fn controls(&self, z: &[f64]) -> Vec<Vec<f64>> {
        let x = self.states(z);
        (0..self.nh)
            .map(|k| {
                (0..6 * self.n)
                    .map(|j| (x[k + 1][3 + j] - x[k][3 + j]) / self.tc)
                    .collect()
            })
            .collect()
    }

    /// The largest excess of the inputs `(b - a) / Tc` of one step from formation state `a`
    /// to `b` over the input limits `U_i` (Eqn. lo5), as a fraction of each limit (0 when
    /// every entry is within; infinite for a non-finite input).
    pub fn step_input_excess(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut excess: f64 = 0.0;
        for i in 0..self.n {
            for j in 0..6 {
                let r = self.model.layout().robot(i) + j;
                let (Some(&xa), Some(&xb)) = (a.get(r), b.get(r)) else {
                    return f64::INFINITY;
                };
                let v = (xb - xa) / self.tc;
                let (lo, hi) = (self.u_lo[j], self.u_hi[j]);
                let over = if v > hi {
                    (v - hi) / hi.abs().max(1e-12)
                } else if v < lo {
                    (lo - v) / lo.abs().max(1e-12)
                } else {
                    0.0
                };
                excess = excess.max(if over.is_nan() { f64::INFINITY } else { over });
            }
        }
        excess
    }

    /// The step from formation state `a` towards `b` shortened to the largest fraction
    /// `lambda in [0, 1]` whose inputs lie within the input limits (Eqn. lo5), and that
    /// fraction (1 when the step already is within them). The step is shortened in the
    /// grasp-reduced coordinates, `Z(lambda) = Z_a + lambda (Z_b - Z_a)`, so the grasp
    /// constraints hold exactly at the shortened state; the arm and base-heading inputs
    /// are linear in `lambda` and the base positions nearly so, and `lambda = 0` (no
    /// motion) is within the limits whenever they contain 0, so the bisection always
    /// ends within them. Where `a` does not hold the grasp exactly (a measured state), no
    /// reduced step from it is without motion: the step is then scaled in the formation
    /// coordinates instead, `a + (b - a) / s` with `s` the largest ratio of an input to
    /// its limit, within the limits exactly. `None` when the limits do not contain 0 or the
    /// states do not have this team's dimension.
    pub fn limit_step(&self, a: &[f64], b: &[f64]) -> Option<(Vec<f64>, f64)> {
        if a.len() != self.dim
            || b.len() != self.dim
            || self
                .u_lo
                .iter()
                .zip(&self.u_hi)
                .any(|(lo, hi)| *lo > 0.0 || *hi < 0.0)
        {
            return None;
        }
        if self.step_input_excess(a, b) <= 0.0 {
            return Some((b.to_vec(), 1.0));
        }
        let (za, zb) = (self.reduce(a).ok()?, self.reduce(b).ok()?);
        let at = |lambda: f64| -> Vec<f64> {
            let z: Vec<f64> = za
                .iter()
                .zip(&zb)
                .map(|(p, q)| p + lambda * (q - p))
                .collect();
            self.expand_unchecked(&z)
        };
        let start = at(0.0);
        if self.step_input_excess(a, &start) <= 0.0 {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..48 {
                let mid = 0.5 * (lo + hi);
                if self.step_input_excess(a, &at(mid)) <= 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some((at(lo), lo));
        }
        // `a` is off the grasp manifold: scale the step itself
        let mut s: f64 = 1.0;
        for i in 0..self.n {
            for j in 0..6 {
                let r = self.model.layout().robot(i) + j;
                let v = (b[r] - a[r]) / self.tc;
                let limit = if v > 0.0 { self.u_hi[j] } else { self.u_lo[j] };
                if v != 0.0 {
                    s = s.max(if limit == 0.0 {
                        f64::INFINITY
                    } else {
                        v / limit
                    });
                }
            }
        }
        if !s.is_finite() {
            return Some((a.to_vec(), 0.0));
        }
        let lambda = 1.0 / s;
        let mut x: Vec<f64> = a.iter().zip(b).map(|(p, q)| p + lambda * (q - p)).collect();
        // the robots' entries are scaled exactly; clip the last rounding error
        for i in 0..self.n {
            for j in 0..6 {
                let r = self.model.layout().robot(i) + j;
                x[r] = x[r].clamp(a[r] + self.tc * self.u_lo[j], a[r] + self.tc * self.u_hi[j]);
            }
        }
        Some((x, lambda))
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
        (
            self.rows_rate(),
            self.rows_static(),
            self.ndyn * self.nh * self.rows_dyn_per(),
        )
    }

    /// The multipliers `m` of a solve of this horizon as a dual guess for the horizon
    /// `s` steps later: every per-step block of rows (rates, polygons, each dynamic slot)
    /// and of the variable bounds moved `s` steps earlier, the last step's held; the
    /// equality multipliers dropped (none: the grasp is eliminated). Polygon rows may then
    /// belong to another polygon: their duals are only a guess. Blocks missing from `m`
    /// (a shorter vector) start at zero.
    pub fn shift_multipliers(&self, m: &Multipliers, s: usize) -> Multipliers {
        let nh = self.nh;
        let shift = |v: &[f64], start: usize, block: usize, out: &mut Vec<f64>| {
            for k in 0..nh {
                let src = start + (k + s).min(nh - 1) * block;
                match v.get(src..src + block) {
                    Some(b) => out.extend_from_slice(b),
                    None => out.resize(out.len() + block, 0.0),
                }
            }
        };
        let (rate, polygons, _) = self.inequality_blocks();
        let mut ineq = Vec::with_capacity(m.ineq.len());
        shift(&m.ineq, 0, rate / nh, &mut ineq);
        shift(&m.ineq, rate, polygons / nh, &mut ineq);
        let per = self.rows_dyn_per();
        for d in 0..self.ndyn {
            shift(&m.ineq, rate + polygons + d * nh * per, per, &mut ineq);
        }
        let dim = self.reduced_dim();
        let mut lower = Vec::with_capacity(m.lower.len());
        shift(&m.lower, 0, dim, &mut lower);
        let mut upper = Vec::with_capacity(m.upper.len());
        shift(&m.upper, 0, dim, &mut upper);
        Multipliers {
            eq: Vec::new(),
            ineq,
            lower,
            upper,
        }
    }

    fn residual_scale(&self) -> ([f64; 6], [f64; 2], f64) {
        let w = &self.weights;
        let cu = w.input.map(|v| (2.0 * v).sqrt() / self.tc);
        let ce = w.tracking.map(|v| (2.0 * v).sqrt());
        (cu, ce, (2.0 * w.terminal).sqrt())
    }

    /// Residual rows: `u` rows `(k, i, j)` for `k = 1..=Nh` (the input `u^{k-1}`), then the
    /// tracking rows `(k, c)`.
    fn residual_csr(&self) -> (Vec<usize>, Vec<usize>) {
        let mut rows = vec![0];
        let mut cols = Vec::new();
        for k in 1..=self.nh {
            for i in 0..self.n {
                for j in 0..6 {
                    cols.extend(self.difference_columns(k, i, j));
                    rows.push(cols.len());
                }
            }
        }
        for k in 1..=self.nh {
            for c in 0..2 {
                cols.push(self.var(k, c));
                rows.push(cols.len());
            }
        }
        (rows, cols)
    }

    fn residual_values(&self, z: &[f64], r: &mut [f64]) {
        self.for_each_residual(z, |row, v| r[row] = v);
    }

    fn residual_jacobian_into(&self, kin: &[RobotKinematics], v: &mut [f64]) {
        let (cu, ce, cn) = self.residual_scale();
        let mut p = 0;
        for k in 1..=self.nh {
            for i in 0..self.n {
                for j in 0..6 {
                    p += self.difference_derivatives(kin, k, i, j, cu[j], &mut v[p..]);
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
}

impl NlpProblem for HorizonProblem {
    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        // sigma J_r' J_r, row by row (repeated entries are summed), then per step and robot
        // the lower triangle over [p_x, p_y, psi, q_i2, q_i3] for the curvature of the
        // point maps and the Gram terms of the squared distances
        let mut out = Vec::new();
        for row in 0..self.residual_rows.len() - 1 {
            let c = &self.residual_cols[self.residual_rows[row]..self.residual_rows[row + 1]];
            for a in 0..c.len() {
                for b in 0..=a {
                    out.push((c[a], c[b]));
                }
            }
        }
        for k in 1..=self.nh {
            for i in 0..self.n {
                let pc = self.point_columns(k, i);
                for a in 0..5 {
                    for b in 0..=a {
                        out.push((pc[a], pc[b]));
                    }
                }
            }
        }
        out
    }

    /// The exact Hessian of `sigma f + mu' h`: `sigma (J_r' J_r + sum r_i grad^2 r_i)` plus
    /// the constraint curvature. The point maps are the only nonlinearity (`phi` and the
    /// object circle are linear in `z`), so every curvature term lives in the per-step,
    /// per-robot block over `[p_x, p_y, psi, q_i2, q_i3]`.
    fn hessian_values(&self, z: &[f64], sigma: f64, _lambda: &[f64], mu: &[f64], v: &mut [f64]) {
        let kin = self.kinematics(z);
        let mut p = 0;
        let mut jv = vec![0.0; self.residual_cols.len()];
        if sigma != 0.0 {
            self.residual_jacobian_into(&kin, &mut jv);
        }
        for row in 0..self.residual_rows.len() - 1 {
            let (lo, hi) = (self.residual_rows[row], self.residual_rows[row + 1]);
            for a in lo..hi {
                for b in lo..=a {
                    v[p] = sigma * jv[a] * jv[b];
                    p += 1;
                }
            }
        }
        let (wb, wa, gb, ga, go) = self.curvature_weights(z, sigma, mu);
        for k in 1..=self.nh {
            let zk = &z[(k - 1) * self.rdim..k * self.rdim];
            for i in 0..self.n {
                let t = (k - 1) * self.n + i;
                let mut h = [[0.0; 5]; 5];
                let hb = self.point_hessian(zk, i, 0.0, wb[t]);
                let ha = self.point_hessian(zk, i, self.arm_shift, wa[t]);
                for a in 0..3 {
                    for b in 0..3 {
                        h[2 + a][2 + b] += hb[a][b] + ha[a][b];
                    }
                }
                let (jb, ja) = (&kin[t].base_jacobian, &kin[t].arm_jacobian);
                for a in 0..5 {
                    for b in 0..5 {
                        h[a][b] += gb[t] * (jb[a][0] * jb[b][0] + jb[a][1] * jb[b][1])
                            + ga[t] * (ja[a][0] * ja[b][0] + ja[a][1] * ja[b][1]);
                    }
                }
                if i == 0 {
                    h[0][0] += go[k - 1];
                    h[1][1] += go[k - 1];
                }
                for (a, ha) in h.iter().enumerate() {
                    for hb in ha.iter().take(a + 1) {
                        v[p] = *hb;
                        p += 1;
                    }
                }
            }
        }
    }

    fn num_variables(&self) -> usize {
        self.nh * self.rdim
    }

    /// Step by step, each step's arm joints first and its object pose last. The robots of
    /// a step couple to each other only through the pose, and each robot's next-step
    /// joints couple to this step's pose (base velocities): with the pose eliminated last,
    /// a row of the next step reaches back over about one step of the band instead of
    /// two, which roughly halves the factorisation work for large teams.
    fn elimination_order(&self) -> Option<Vec<usize>> {
        let mut order = Vec::with_capacity(self.nh * self.rdim);
        for k in 0..self.nh {
            let s = k * self.rdim;
            order.extend(s + 3..s + self.rdim);
            order.extend(s..s + 3);
        }
        Some(order)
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
        let mut f = 0.0;
        self.for_each_residual(z, |_, v| f += 0.5 * v * v);
        f
    }

    fn gradient(&self, z: &[f64], grad: &mut [f64]) {
        // J_r^T r
        let kin = self.kinematics(z);
        let mut r = vec![0.0; self.num_residuals()];
        self.residual_values(z, &mut r);
        let mut v = vec![0.0; self.residual_cols.len()];
        self.residual_jacobian_into(&kin, &mut v);
        grad.fill(0.0);
        for (row, rv) in r.iter().enumerate() {
            for p in self.residual_rows[row]..self.residual_rows[row + 1] {
                grad[self.residual_cols[p]] += rv * v[p];
            }
        }
    }

    fn num_residuals(&self) -> usize {
        self.nh * (6 * self.n + 2)
    }

    fn residuals(&self, z: &[f64], r: &mut [f64]) {
        self.residual_values(z, r);
    }

    fn residual_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let mut out = Vec::with_capacity(self.residual_cols.len());
        for row in 0..self.residual_rows.len() - 1 {
            out.extend(
                self.residual_cols[self.residual_rows[row]..self.residual_rows[row + 1]]
                    .iter()
                    .map(|&c| (row, c)),
            );
        }
        out
    }

    fn residual_jacobian_values(&self, z: &[f64], v: &mut [f64]) {
        let kin = self.kinematics(z);
        self.residual_jacobian_into(&kin, v);
    }

    fn inequalities(&self, z: &[f64], h: &mut [f64]) {
        let n = self.n;
        let mut row = 0;
        // A: rates
        for k in 1..=self.nh {
            for i in 0..n {
                let (a, b) = (self.robot_state(z, k - 1, i), self.robot_state(z, k, i));
                for j in 0..6 {
                    let d = b[j] - a[j];
                    h[row] = d - self.tc * self.u_hi[j];
                    h[row + 1] = self.tc * self.u_lo[j] - d;
                    row += 2;
                }
            }
        }
        // B: static polygon faces
        for k in 1..=self.nh {
            for m in 0..=n {
                // the static circles are the first n + 1 obstacle-row circles
                let (c, r) = self.dynamic_circle(z, k, m);
                for f in 0..self.fmax {
                    h[row] = match self.faces[(k - 1) * self.fmax + f] {
                        Some((a, b)) => {
                            a[0] * c[0] + a[1] * c[1]
                                - (b - r - self.d_safe - self.backoff_static[k - 1])
                        }
                        None => -1.0,
                    };
                    row += 1;
                }
            }
        }
        // C: dynamic obstacles
        for d in 0..self.ndyn {
            for k in 1..=self.nh {
                let pred = self.dynamic[d * self.nh + k - 1];
                for m in 0..self.rows_dyn_per() {
                    h[row] = match pred {
                        Some(p) => {
                            let (c, r) = self.dynamic_circle(z, k, m);
                            let rs = p.radius + r + self.d_safe_dyn + self.backoff_dynamic[k - 1];
                            rs * rs - ((c[0] - p.centre[0]).powi(2) + (c[1] - p.centre[1]).powi(2))
                        }
                        None => -1.0,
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
        for k in 1..=self.nh {
            for i in 0..n {
                for j in 0..6 {
                    let cols = self.difference_columns(k, i, j);
                    for _ in 0..2 {
                        out.extend(cols.iter().map(|&c| (row, c)));
                        row += 1;
                    }
                }
            }
        }
        for k in 1..=self.nh {
            for m in 0..=n {
                for _ in 0..self.fmax {
                    if m < n {
                        out.extend(self.point_columns(k, m).iter().map(|&c| (row, c)));
                    } else {
                        out.extend([(row, self.var(k, 0)), (row, self.var(k, 1))]);
                    }
                    row += 1;
                }
            }
        }
        for _ in 0..self.ndyn {
            for k in 1..=self.nh {
                for m in 0..self.rows_dyn_per() {
                    if m == n {
                        out.extend([(row, self.var(k, 0)), (row, self.var(k, 1))]);
                    } else {
                        let i = if m < n { m } else { m - n - 1 };
                        out.extend(self.point_columns(k, i).iter().map(|&c| (row, c)));
                    }
                    row += 1;
                }
            }
        }
        out
    }

    fn inequality_jacobian_values(&self, z: &[f64], v: &mut [f64]) {
        let n = self.n;
        let kin = self.kinematics(z);
        let mut p = 0;
        for k in 1..=self.nh {
            for i in 0..n {
                for j in 0..6 {
                    let len = self.difference_derivatives(&kin, k, i, j, 1.0, &mut v[p..]);
                    for t in 0..len {
                        v[p + len + t] = -v[p + t];
                    }
                    p += 2 * len;
                }
            }
        }
        for k in 1..=self.nh {
            for m in 0..=n {
                for f in 0..self.fmax {
                    let a = self.faces[(k - 1) * self.fmax + f]
                        .map(|(a, _)| a)
                        .unwrap_or([0.0, 0.0]);
                    if m < n {
                        let jb = &kin[(k - 1) * n + m].base_jacobian;
                        for (t, d) in jb.iter().enumerate() {
                            v[p + t] = a[0] * d[0] + a[1] * d[1];
                        }
                        p += 5;
                    } else {
                        v[p] = a[0];
                        v[p + 1] = a[1];
                        p += 2;
                    }
                }
            }
        }
        for d in 0..self.ndyn {
            for k in 1..=self.nh {
                let pred = self.dynamic[d * self.nh + k - 1];
                for m in 0..self.rows_dyn_per() {
                    let len = if m == n { 2 } else { 5 };
                    match pred {
                        Some(q) => {
                            let (c, _) = self.dynamic_circle(z, k, m);
                            let e = [c[0] - q.centre[0], c[1] - q.centre[1]];
                            if m == n {
                                v[p] = -2.0 * e[0];
                                v[p + 1] = -2.0 * e[1];
                            } else {
                                let r = &kin[(k - 1) * n + if m < n { m } else { m - n - 1 }];
                                let jac = if m < n {
                                    &r.base_jacobian
                                } else {
                                    &r.arm_jacobian
                                };
                                for (t, dc) in jac.iter().enumerate() {
                                    v[p + t] = -2.0 * (e[0] * dc[0] + e[1] * dc[1]);
                                }
                            }
                        }
                        None => v[p..p + len].fill(0.0),
                    }
                    p += len;
                }
            }
        }
    }
}

impl HorizonProblem {
    /// Hessian over `[psi, q_i2, q_i3]` of `w . P_i(f)` at the reduced step `zk` (the
    /// point map of the module docs; `p_x`, `p_y` enter linearly).
    fn point_hessian(&self, zk: &[f64], i: usize, f: f64, w: [f64; 2]) -> [[f64; 3]; 3] {
        let (r, gamma) = self.grasps[i];
        let (sp, cp) = zk[2].sin_cos();
        let q2 = zk[4 + 3 * i];
        let (st, ct) = (zk[2] + gamma + PI - zk[5 + 3 * i]).sin_cos();
        let a = (1.0 - f) * q2;
        let b = 1.0 - f;
        let rr = [cp * r[0] - sp * r[1], sp * r[0] + cp * r[1]];
        let dot = |u: [f64; 2]| w[0] * u[0] + w[1] * u[1];
        let pp = dot([-rr[0] + a * ct, -rr[1] + a * st]);
        let p2 = dot([b * st, -b * ct]);
        let p3 = dot([-a * ct, -a * st]);
        let q23 = dot([-b * st, b * ct]);
        let q33 = dot([a * ct, a * st]);
        [[pp, p2, p3], [p2, 0.0, q23], [p3, q23, q33]]
    }

    /// Curvature weights of the base and arm points of every robot and step (see
    /// `hessian_values`): `(w_base, w_arm, g_base, g_arm, g_object)`, where `w` multiplies
    /// a point's Hessian and `g` the Gram matrix `J' J` of a circle centre.
    #[allow(clippy::type_complexity)]
    fn curvature_weights(
        &self,
        z: &[f64],
        sigma: f64,
        mu: &[f64],
    ) -> (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, nh) = (self.n, self.nh);
        let mut wb = vec![[0.0; 2]; nh * n];
        let mut wa = vec![[0.0; 2]; nh * n];
        let mut gb = vec![0.0; nh * n];
        let mut ga = vec![0.0; nh * n];
        let mut go = vec![0.0; nh];
        let (cu, _, _) = self.residual_scale();
        let mut r = vec![0.0; self.num_residuals()];
        if sigma != 0.0 {
            self.residual_values(z, &mut r);
        }
        let rate = |k: usize, i: usize, j: usize| {
            let row = ((k - 1) * n + i) * 12 + 2 * j;
            mu.get(row).copied().unwrap_or(0.0) - mu.get(row + 1).copied().unwrap_or(0.0)
        };
        for k in 1..=nh {
            for i in 0..n {
                for j in 0..2 {
                    let mut w = sigma * cu[j] * r[((k - 1) * n + i) * 6 + j] + rate(k, i, j);
                    if k < nh {
                        w -= sigma * cu[j] * r[(k * n + i) * 6 + j] + rate(k + 1, i, j);
                    }
                    wb[(k - 1) * n + i][j] += w;
                }
            }
        }
        let (ra, rb, _) = self.inequality_blocks();
        for k in 1..=nh {
            for i in 0..n {
                for f in 0..self.fmax {
                    if let Some((a, _)) = self.faces[(k - 1) * self.fmax + f] {
                        let m = mu
                            .get(ra + ((k - 1) * (n + 1) + i) * self.fmax + f)
                            .copied()
                            .unwrap_or(0.0);
                        wb[(k - 1) * n + i][0] += m * a[0];
                        wb[(k - 1) * n + i][1] += m * a[1];
                    }
                }
            }
        }
        let per = self.rows_dyn_per();
        for d in 0..self.ndyn {
            for k in 1..=nh {
                let Some(q) = self.dynamic[d * nh + k - 1] else {
                    continue;
                };
                for m in 0..per {
                    let w = mu
                        .get(ra + rb + (d * nh + k - 1) * per + m)
                        .copied()
                        .unwrap_or(0.0);
                    if w == 0.0 {
                        continue;
                    }
                    let (c, _) = self.dynamic_circle(z, k, m);
                    let e = [c[0] - q.centre[0], c[1] - q.centre[1]];
                    if m < n {
                        let t = (k - 1) * n + m;
                        wb[t][0] -= 2.0 * w * e[0];
                        wb[t][1] -= 2.0 * w * e[1];
                        gb[t] -= 2.0 * w;
                    } else if m == n {
                        go[k - 1] -= 2.0 * w;
                    } else {
                        let t = (k - 1) * n + m - n - 1;
                        wa[t][0] -= 2.0 * w * e[0];
                        wa[t][1] -= 2.0 * w * e[1];
                        ga[t] -= 2.0 * w;
                    }
                }
            }
        }
        (wb, wa, gb, ga, go)
    }
}

impl HorizonProblem {
    /// Which constraints of the plan `z` are at their bound within `tolerance` (in the
    /// units of each constraint: metres for clearances, radians for joint limits, rad/s or
    /// m/s for rates): the inequality rows with `h_i(z) >= -tolerance`, then the lower
    /// and upper bounds of the free variables (not of the fixed initial state) within
    /// `tolerance` of `z`, in variable order.
    pub fn active_set(&self, z: &[f64], tolerance: f64) -> Vec<bool> {
        let mut h = vec![0.0; self.num_inequalities()];
        self.inequalities(z, &mut h);
        let mut active: Vec<bool> = h.iter().map(|&v| v >= -tolerance).collect();
        for ((&v, &lo), &up) in z.iter().zip(&self.lower).zip(&self.upper) {
            if lo < up {
                active.push(v - lo <= tolerance);
                active.push(up - v <= tolerance);
            }
        }
        active
    }

    /// Largest violation `max(h_i, 0)` over the inequality rows of steps `1..=k_max` (the
    /// rate limits into those steps, their polygons and obstacle distances), e.g. of the
    /// part of a plan that will be executed. Bounds are not counted (the SQP keeps its
    /// iterates inside them).
    pub fn violation_up_to(&self, z: &[f64], k_max: usize) -> f64 {
        let mut h = vec![0.0; self.num_inequalities()];
        self.inequalities(z, &mut h);
        let k_max = k_max.min(self.nh);
        let (ra, rb, _) = self.inequality_blocks();
        let per_static = (self.n + 1) * self.fmax;
        let per_dyn = self.rows_dyn_per();
        let mut worst = 0.0f64;
        let mut take = |rows: std::ops::Range<usize>| {
            for v in &h[rows] {
                worst = worst.max(*v);
            }
        };
        take(0..k_max * 12 * self.n);
        take(ra..ra + k_max * per_static);
        for d in 0..self.ndyn {
            let start = ra + rb + d * self.nh * per_dyn;
            take(start..start + k_max * per_dyn);
        }
        worst
    }
}
