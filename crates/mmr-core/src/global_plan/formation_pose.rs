//! Formation pose optimization (Eqn. go) inside a convex free polygon, as an NLP for the SQP.
//!
//! Variables: the formation configuration `X = [p, psi, q_1 .. q_n]` in the layout of
//! [`FormationLayout`](crate::formation::FormationLayout).
//!
//! - cost (go1): `||p_g - p||^2 + ||p_s - p||^2`, plus `w (||q_a - q_a,nominal||^2 +
//!   (psi - psi_ref)^2)` with a small documented weight `w` ([`REGULARISATION_WEIGHT`]).
//!   The paper's cost fixes only the object centre; the arm joints and the object heading
//!   are otherwise free along a manifold of optima, and the small pull towards straight
//!   arms (`q1 = 0`, `q3 = 0`, mid reach) picks the least-contorted formation there;
//! - static obstacles (go2, Eqn. StaticObstacleConstr): every base circle and the object
//!   circle inside the polygon with `d_safe`, linear inequalities
//!   `a_k . c_m - (b_k - r_m - d_safe) <= 0`;
//! - joint limits with the convex-cone limits (go3): variable bounds from
//!   [`FormationModel::admissible_boxes`](crate::formation::FormationModel::admissible_boxes);
//! - grasp constraints (go4, Eqn. gpco): `3 n` equalities with exact derivatives.

pub use crate::formation::extent::{disc_radius, nominal_joints};
use crate::formation::FormationModel;
use crate::geometry::{HalfPlane, Point2};
use crate::optim::{NlpProblem, PatternEntry};

/// Weight of the regularisation towards straight arms and the reference heading (1/m^2,
/// 1/rad^2): small against the path cost, whose Hessian is 4 I on the object centre.
pub const REGULARISATION_WEIGHT: f64 = 1e-3;

/// The formation pose optimization of one convex polygon (an intersection of two regions,
/// or a region around the start or goal).
pub struct FormationPoseProblem<'a> {
    model: &'a FormationModel,
    faces: Vec<HalfPlane>,
    start: Point2,
    goal: Point2,
    psi_ref: f64,
    nominal_joints: Vec<[f64; 3]>,
    fixed_object: Option<[f64; 3]>,
    fixed_heading: Option<f64>,
    object_clearance: f64,
    base_clearance: f64,
    grasp_pattern_len: usize,
}

impl<'a> FormationPoseProblem<'a> {
    /// The problem for the polygon `faces` (unit normals), start and goal object centres,
    /// the heading the regulariser pulls towards, and the safety distance `d_safe` (m).
    /// With `fixed_object` the object pose is held (the start and goal nodes); with
    /// `fixed_heading` only the object heading is (the intersection nodes, one problem per
    /// heading of a grid, so that nodes of neighbouring intersections share headings).
    pub fn new(
        model: &'a FormationModel,
        faces: Vec<HalfPlane>,
        start: Point2,
        goal: Point2,
        psi_ref: f64,
        d_safe: f64,
        fixed_object: Option<[f64; 3]>,
        fixed_heading: Option<f64>,
    ) -> Self {
        let nominal_joints = nominal_joints(model);
        let grasp_pattern_len = model.grasp_constraints().hessian_pattern().len();
        Self {
            model,
            faces,
            start,
            goal,
            psi_ref,
            nominal_joints,
            fixed_object,
            fixed_heading,
            object_clearance: model.r_obj() + d_safe,
            base_clearance: model.r_base() + d_safe,
            grasp_pattern_len,
        }
    }

    /// The straight-arm joints the regulariser pulls towards, per robot `[q1, q2, q3]`.
    pub fn nominal_joints(&self) -> &[[f64; 3]] {
        &self.nominal_joints
    }

    fn n(&self) -> usize {
        self.model.n_robots()
    }

    /// Number of bodies whose circle is constrained (object + every base).
    fn bodies(&self) -> usize {
        self.n() + 1
    }

    /// `(x column, y column, clearance)` of body `m` (0 = object, then the bases).
    fn body(&self, m: usize) -> (usize, usize, f64) {
        let l = self.model.layout();
        if m == 0 {
            (l.px(), l.py(), self.object_clearance)
        } else {
            (l.x(m - 1), l.y(m - 1), self.base_clearance)
        }
    }
}

impl NlpProblem for FormationPoseProblem<'_> {
    fn num_variables(&self) -> usize {
        self.model.layout().len()
    }

    fn num_equalities(&self) -> usize {
        self.model.grasp_constraints().n_constraints()
    }

    fn num_inequalities(&self) -> usize {
        self.faces.len() * self.bodies()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
        let l = self.model.layout();
        for (i, b) in self.model.admissible_boxes().iter().enumerate() {
            for (col, lim) in [(l.q1(i), b.q1), (l.q2(i), b.q2), (l.q3(i), b.q3)] {
                lower[col] = lim.lower;
                upper[col] = lim.upper;
            }
        }
        if let Some(psi) = self.fixed_heading {
            lower[l.psi()] = psi;
            upper[l.psi()] = psi;
        }
        if let Some(pose) = self.fixed_object {
            for (col, v) in [(l.px(), pose[0]), (l.py(), pose[1]), (l.psi(), pose[2])] {
                lower[col] = v;
                upper[col] = v;
            }
        }
    }

    fn objective(&self, x: &[f64]) -> f64 {
        let l = self.model.layout();
        let p = [x[l.px()], x[l.py()]];
        let mut f = (p[0] - self.goal[0]).powi(2)
            + (p[1] - self.goal[1]).powi(2)
            + (p[0] - self.start[0]).powi(2)
            + (p[1] - self.start[1]).powi(2);
        let mut reg = (x[l.psi()] - self.psi_ref).powi(2);
        for (i, q) in self.nominal_joints.iter().enumerate() {
            reg += (x[l.q1(i)] - q[0]).powi(2)
                + (x[l.q2(i)] - q[1]).powi(2)
                + (x[l.q3(i)] - q[2]).powi(2);
        }
        f += REGULARISATION_WEIGHT * reg;
        f
    }

    fn gradient(&self, x: &[f64], grad: &mut [f64]) {
        grad.fill(0.0);
        let l = self.model.layout();
        grad[l.px()] = 2.0 * (x[l.px()] - self.goal[0]) + 2.0 * (x[l.px()] - self.start[0]);
        grad[l.py()] = 2.0 * (x[l.py()] - self.goal[1]) + 2.0 * (x[l.py()] - self.start[1]);
        grad[l.psi()] = 2.0 * REGULARISATION_WEIGHT * (x[l.psi()] - self.psi_ref);
        for (i, q) in self.nominal_joints.iter().enumerate() {
            for (col, v) in [(l.q1(i), q[0]), (l.q2(i), q[1]), (l.q3(i), q[2])] {
                grad[col] = 2.0 * REGULARISATION_WEIGHT * (x[col] - v);
            }
        }
    }

    fn equalities(&self, x: &[f64], g: &mut [f64]) {
        // Lengths are fixed by construction; a failure would leave g zero-filled.
        let _ = self.model.grasp_constraints().values_into(x, g);
    }

    fn inequalities(&self, x: &[f64], h: &mut [f64]) {
        let m = self.bodies();
        for (k, face) in self.faces.iter().enumerate() {
            for b in 0..m {
                let (cx, cy, clearance) = self.body(b);
                h[k * m + b] =
                    face.normal[0] * x[cx] + face.normal[1] * x[cy] - (face.offset - clearance);
            }
        }
    }

    fn equality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        self.model.grasp_constraints().jacobian_pattern()
    }

    fn equality_jacobian_values(&self, x: &[f64], values: &mut [f64]) {
        let _ = self
            .model
            .grasp_constraints()
            .jacobian_values_into(x, values);
    }

    fn inequality_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let m = self.bodies();
        let mut p = Vec::with_capacity(2 * m * self.faces.len());
        for k in 0..self.faces.len() {
            for b in 0..m {
                let (cx, cy, _) = self.body(b);
                p.push((k * m + b, cx));
                p.push((k * m + b, cy));
            }
        }
        p
    }

    fn inequality_jacobian_values(&self, _x: &[f64], values: &mut [f64]) {
        let m = self.bodies();
        let mut idx = 0;
        for face in &self.faces {
            for _ in 0..m {
                values[idx] = face.normal[0];
                values[idx + 1] = face.normal[1];
                idx += 2;
            }
        }
    }

    fn num_residuals(&self) -> usize {
        5 + 3 * self.n()
    }

    /// `f = 0.5 |r|^2` with `r = [sqrt2 (p - p_g), sqrt2 (p - p_s), sqrt(2w) (psi - psi_ref),
    /// sqrt(2w) (q_a - q_a,nominal)]`.
    fn residuals(&self, x: &[f64], r: &mut [f64]) {
        let l = self.model.layout();
        let s2 = std::f64::consts::SQRT_2;
        let sw = (2.0 * REGULARISATION_WEIGHT).sqrt();
        r[0] = s2 * (x[l.px()] - self.goal[0]);
        r[1] = s2 * (x[l.py()] - self.goal[1]);
        r[2] = s2 * (x[l.px()] - self.start[0]);
        r[3] = s2 * (x[l.py()] - self.start[1]);
        r[4] = sw * (x[l.psi()] - self.psi_ref);
        for (i, q) in self.nominal_joints.iter().enumerate() {
            r[5 + 3 * i] = sw * (x[l.q1(i)] - q[0]);
            r[6 + 3 * i] = sw * (x[l.q2(i)] - q[1]);
            r[7 + 3 * i] = sw * (x[l.q3(i)] - q[2]);
        }
    }

    fn residual_jacobian_pattern(&self) -> Vec<PatternEntry> {
        let l = self.model.layout();
        let mut p = vec![
            (0, l.px()),
            (1, l.py()),
            (2, l.px()),
            (3, l.py()),
            (4, l.psi()),
        ];
        for i in 0..self.n() {
            p.extend([
                (5 + 3 * i, l.q1(i)),
                (6 + 3 * i, l.q2(i)),
                (7 + 3 * i, l.q3(i)),
            ]);
        }
        p
    }

    fn residual_jacobian_values(&self, _x: &[f64], values: &mut [f64]) {
        let s2 = std::f64::consts::SQRT_2;
        values[..4].fill(s2);
        values[4..].fill((2.0 * REGULARISATION_WEIGHT).sqrt());
    }

    fn hessian_pattern(&self) -> Vec<PatternEntry> {
        let l = self.model.layout();
        let mut p = vec![(l.px(), l.px()), (l.py(), l.py()), (l.psi(), l.psi())];
        for i in 0..self.n() {
            p.extend([(l.q1(i), l.q1(i)), (l.q2(i), l.q2(i)), (l.q3(i), l.q3(i))]);
        }
        p.extend(self.model.grasp_constraints().hessian_pattern());
        p
    }

    fn hessian_values(
        &self,
        x: &[f64],
        obj_factor: f64,
        lambda: &[f64],
        _mu: &[f64],
        values: &mut [f64],
    ) {
        let head = 3 + 3 * self.n();
        values[0] = 4.0 * obj_factor;
        values[1] = 4.0 * obj_factor;
        for v in &mut values[2..head] {
            *v = 2.0 * REGULARISATION_WEIGHT * obj_factor;
        }
        let tail = &mut values[head..head + self.grasp_pattern_len];
        let _ = self
            .model
            .grasp_constraints()
            .hessian_values_into(x, lambda, tail);
    }
}
