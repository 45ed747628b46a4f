//! World-frame geometry of a formation configuration: base footprints, object polygon,
//! arm segments (as point lists and as parry shapes), and the collision circles of
//! "Static Obstacle Avoidance" (base, object) and "Dynamic Obstacle Avoidance" (arm),
//! with Jacobians and Hessians of their centres w.r.t. `X`.

use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::shape::{ConvexPolygon, Segment};

use super::error::FormationError;
use super::geometry::rot;
use super::FormationModel;

/// A circle in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre (m, world).
    pub centre: [f64; 2],
    /// Radius (m).
    pub radius: f64,
}

/// Sparse Jacobian of a 2D point w.r.t. `X`: `(column, [d cx / d X_col, d cy / d X_col])`,
/// columns already offset by the layout, fixed order per function.
pub type PointJacobian = Vec<(usize, [f64; 2])>;

/// Lower-triangle Hessian triplets `(row, col, value)`, `row >= col`.
pub type HessianTriplets = Vec<(usize, usize, f64)>;

fn to_pts(v: &[[f64; 2]]) -> Vec<Point<f64>> {
    v.iter().map(|p| Point::new(p[0], p[1])).collect()
}

impl FormationModel {
    fn robot(&self, x: &[f64], i: usize) -> Result<[f64; 6], FormationError> {
        self.check_x(x)?;
        self.layout
            .robot_states(x, i)
            .ok_or(FormationError::CountMismatch {
                what: "robot index (must be below the robot count)",
                expected: self.n_robots(),
                got: i,
            })
    }

    fn pose(&self, x: &[f64]) -> Result<[f64; 3], FormationError> {
        self.check_x(x)?;
        self.layout
            .object_pose(x)
            .ok_or(FormationError::DimensionMismatch {
                what: "formation configuration X",
                expected: self.layout.offset + self.layout.len(),
                got: x.len(),
            })
    }

    /// Base footprint of robot `i` in the world frame (CCW vertices, m).
    pub fn base_footprint_world(
        &self,
        x: &[f64],
        i: usize,
    ) -> Result<Vec<[f64; 2]>, FormationError> {
        let s = self.robot(x, i)?;
        Ok(self
            .footprint
            .iter()
            .map(|v| {
                let w = rot(s[2], *v);
                [s[0] + w[0], s[1] + w[1]]
            })
            .collect())
    }

    /// Object polygon in the world frame (CCW vertices, m).
    pub fn object_polygon_world(&self, x: &[f64]) -> Result<Vec<[f64; 2]>, FormationError> {
        let p = self.pose(x)?;
        Ok(self
            .object
            .iter()
            .map(|v| {
                let w = rot(p[2], *v);
                [p[0] + w[0], p[1] + w[1]]
            })
            .collect())
    }

    /// End-effector position `p_ee,i = p_i + q2 [cos(phi + q1), sin(phi + q1)]` (m).
    pub fn ee_position(&self, x: &[f64], i: usize) -> Result<[f64; 2], FormationError> {
        self.arm_point(x, i, 1.0)
    }

    /// Arm segment `(p_i, p_ee,i)` of robot `i` (m, world).
    pub fn arm_segment(&self, x: &[f64], i: usize) -> Result<([f64; 2], [f64; 2]), FormationError> {
        let s = self.robot(x, i)?;
        Ok(([s[0], s[1]], self.ee_position(x, i)?))
    }

    /// Footprint as a parry convex polygon in the base frame (pair with
    /// [`Self::base_isometry`]).
    pub fn base_shape(&self) -> &ConvexPolygon {
        &self.footprint_shape
    }

    /// Object polygon as a parry convex polygon in the object frame (pair with
    /// [`Self::object_isometry`]).
    pub fn object_shape(&self) -> &ConvexPolygon {
        &self.object_shape
    }

    /// World pose of robot `i`'s base frame.
    pub fn base_isometry(&self, x: &[f64], i: usize) -> Result<Isometry<f64>, FormationError> {
        let s = self.robot(x, i)?;
        Ok(Isometry::new(Vector::new(s[0], s[1]), s[2]))
    }

    /// World pose of the object frame.
    pub fn object_isometry(&self, x: &[f64]) -> Result<Isometry<f64>, FormationError> {
        let p = self.pose(x)?;
        Ok(Isometry::new(Vector::new(p[0], p[1]), p[2]))
    }

    /// World-frame base footprint as a parry polygon (identity pose).
    pub fn base_shape_world(&self, x: &[f64], i: usize) -> Result<ConvexPolygon, FormationError> {
        let v = self.base_footprint_world(x, i)?;
        ConvexPolygon::from_convex_polyline(to_pts(&v)).ok_or(FormationError::Degenerate {
            field: "robot.footprint (world)".into(),
            area: 0.0,
        })
    }

    /// World-frame object polygon as a parry polygon (identity pose).
    pub fn object_shape_world(&self, x: &[f64]) -> Result<ConvexPolygon, FormationError> {
        let v = self.object_polygon_world(x)?;
        ConvexPolygon::from_convex_polyline(to_pts(&v)).ok_or(FormationError::Degenerate {
            field: "object.vertices (world)".into(),
            area: 0.0,
        })
    }

    /// Arm segment of robot `i` as a parry segment (world coordinates, identity pose).
    pub fn arm_segment_shape(&self, x: &[f64], i: usize) -> Result<Segment, FormationError> {
        let (a, b) = self.arm_segment(x, i)?;
        Ok(Segment::new(Point::new(a[0], a[1]), Point::new(b[0], b[1])))
    }

    /// Base circle of robot `i`: centre `p_i`, radius `r_base` (Eqn. StaticObstacleConstr).
    pub fn base_circle(&self, x: &[f64], i: usize) -> Result<Circle, FormationError> {
        let s = self.robot(x, i)?;
        Ok(Circle {
            centre: [s[0], s[1]],
            radius: self.r_base,
        })
    }

    /// Object circle: centre `p` (CoM), radius `r_obj` (Eqn. StaticObstacleConstr).
    pub fn object_circle(&self, x: &[f64]) -> Result<Circle, FormationError> {
        let p = self.pose(x)?;
        Ok(Circle {
            centre: [p[0], p[1]],
            radius: self.r_obj,
        })
    }

    /// Arm circle of robot `i` ("Dynamic Obstacle Avoidance"): centre
    /// `p_arm,i = p_i + 0.5 (1 + r_base / q2max) (p_ee,i - p_i)`, radius
    /// `r_arm = 0.5 (q2max - r_base)` (see [`FormationModel::r_arm`]).
    pub fn arm_circle(&self, x: &[f64], i: usize) -> Result<Circle, FormationError> {
        Ok(Circle {
            centre: self.arm_point(x, i, self.arm_shift)?,
            radius: self.r_arm,
        })
    }

    /// Point `p_i + f (p_ee,i - p_i)` on the arm (m); `f = 1` is the EE,
    /// `f = arm_shift` the arm-circle centre.
    pub fn arm_point(&self, x: &[f64], i: usize, f: f64) -> Result<[f64; 2], FormationError> {
        let s = self.robot(x, i)?;
        let (st, ct) = (s[2] + s[3]).sin_cos();
        Ok([s[0] + f * s[4] * ct, s[1] + f * s[4] * st])
    }

    /// Jacobian of the base centre `p_i` (constant): `[(x_i, [1,0]), (y_i, [0,1])]`.
    pub fn base_centre_jacobian(&self, i: usize) -> PointJacobian {
        let l = &self.layout;
        vec![(l.x(i), [1.0, 0.0]), (l.y(i), [0.0, 1.0])]
    }

    /// Jacobian of the object centre `p` (constant): `[(p_x, [1,0]), (p_y, [0,1])]`.
    pub fn object_centre_jacobian(&self) -> PointJacobian {
        let l = &self.layout;
        vec![(l.px(), [1.0, 0.0]), (l.py(), [0.0, 1.0])]
    }

    /// Jacobian of the arm point with fraction `f` (see [`Self::arm_point`]), fixed
    /// order `x_i, y_i, phi_i, q_i1, q_i2`.
    pub fn arm_point_jacobian(
        &self,
        x: &[f64],
        i: usize,
        f: f64,
    ) -> Result<PointJacobian, FormationError> {
        let s = self.robot(x, i)?;
        let l = &self.layout;
        let (st, ct) = (s[2] + s[3]).sin_cos();
        let dth = [-f * s[4] * st, f * s[4] * ct];
        Ok(vec![
            (l.x(i), [1.0, 0.0]),
            (l.y(i), [0.0, 1.0]),
            (l.phi(i), dth),
            (l.q1(i), dth),
            (l.q2(i), [f * ct, f * st]),
        ])
    }

    /// Jacobian of the arm-circle centre (order `x_i, y_i, phi_i, q_i1, q_i2`).
    pub fn arm_centre_jacobian(
        &self,
        x: &[f64],
        i: usize,
    ) -> Result<PointJacobian, FormationError> {
        self.arm_point_jacobian(x, i, self.arm_shift)
    }

    /// Lower-triangle Hessian of `w . arm_point(f)` (weights `w` per coordinate), fixed
    /// pattern `(phi,phi), (q1,phi), (q1,q1), (q2,phi), (q2,q1)` of robot `i`
    /// (the same pattern as the grasp Hessian's robot block).
    pub fn arm_point_hessian(
        &self,
        x: &[f64],
        i: usize,
        f: f64,
        w: [f64; 2],
    ) -> Result<HessianTriplets, FormationError> {
        let s = self.robot(x, i)?;
        let l = &self.layout;
        let (st, ct) = (s[2] + s[3]).sin_cos();
        let hth = -f * s[4] * (w[0] * ct + w[1] * st);
        let hq2 = f * (-w[0] * st + w[1] * ct);
        Ok(vec![
            (l.phi(i), l.phi(i), hth),
            (l.q1(i), l.phi(i), hth),
            (l.q1(i), l.q1(i), hth),
            (l.q2(i), l.phi(i), hq2),
            (l.q2(i), l.q1(i), hq2),
        ])
    }

    /// Lower-triangle Hessian of `w . p_arm,i` (pattern of [`Self::arm_point_hessian`]).
    pub fn arm_centre_hessian(
        &self,
        x: &[f64],
        i: usize,
        w: [f64; 2],
    ) -> Result<HessianTriplets, FormationError> {
        self.arm_point_hessian(x, i, self.arm_shift, w)
    }
}
