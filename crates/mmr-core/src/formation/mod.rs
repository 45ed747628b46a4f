//! Formation kinematic model of `n` mobile manipulators (MMRs) carrying one rigid object
//! (Patra, Sinha, Guha, *Kinodynamic Motion Planning for Collaborative Object Transportation
//! by Multiple Mobile Manipulators*).
//!
//! * Configuration `X = [p_x, p_y, psi, q_1, ..., q_n]`, `q_i = [x_i, y_i, phi_i, q_i1,
//!   q_i2, q_i3]` ("Collaborative MMRs Formation"), laid out by [`FormationLayout`].
//! * First-order holonomic model `q_dot_i = u_i = [vx, vy, omega, q1dot, q2dot, q3dot]`
//!   (world-frame base velocity, arm joint rates) with the limits of Eqn.
//!   AdmissiableLimits ([`RobotConfig`]).
//! * EE position `p_ee,i = p_i + q_i2 [cos(phi_i + q_i1), sin(phi_i + q_i1)]`; grasp
//!   equalities of Eqn. gpco in [`GraspConstraints`].
//! * Convex-cone self-collision limits (Eqns. convexcone, SCAextremum) in [`cone`].
//! * Table 1 arm and the Appendix RPR mapping in [`arm`].
//!
//! [`FormationModel`] bundles a validated [`TeamConfig`] with the derived radii,
//! admissible joint boxes and the constraint/geometry functions.

pub mod arm;
pub mod cone;
pub mod config;
pub mod error;
pub mod extent;
mod geometry;
pub mod grasp;
pub mod layout;
pub mod shapes;

pub use arm::{ArmModel, DhChain, DhRow, RprJoints, DEFAULT_EE_HEIGHT_M, REACH_MARGIN_M};
pub use cone::{Cone, SelfCollisionLimits};
pub use config::{
    ArmRateLimits, BaseVelocityLimits, GraspConfig, Limits, ObjectConfig, RobotConfig, TeamConfig,
};
pub use error::FormationError;
pub use geometry::rot;
pub use grasp::GraspConstraints;
pub use layout::{FormationLayout, RobotState};
pub use shapes::{Circle, HessianTriplets, PointJacobian};

use parry2d_f64::math::Point;
use parry2d_f64::shape::ConvexPolygon;
use std::f64::consts::PI;

/// Per-robot admissible joint box `Q_i` (Eqn. go3 / lo5) after the cone modification:
/// what optimisers should use as bounds on `q_i1, q_i2, q_i3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointBox {
    /// q1 limits (rad), the physical ones.
    pub q1: Limits,
    /// q2 limits (m): physical upper, lower raised to keep the base off the object.
    pub q2: Limits,
    /// q3 limits (rad): physical limits intersected with the cone limits.
    pub q3: Limits,
}

impl JointBox {
    /// As `(lower, upper)` arrays `[q1, q2, q3]`.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        (
            [self.q1.lower, self.q2.lower, self.q3.lower],
            [self.q1.upper, self.q2.upper, self.q3.upper],
        )
    }
}

/// The formation kinematic model of a validated team (see module docs).
#[derive(Debug, Clone)]
pub struct FormationModel {
    team: TeamConfig,
    layout: FormationLayout,
    footprint: Vec<[f64; 2]>,
    object: Vec<[f64; 2]>,
    footprint_shape: ConvexPolygon,
    object_shape: ConvexPolygon,
    r_base: f64,
    r_v: f64,
    r_obj: f64,
    r_arm: f64,
    arm_shift: f64,
    limits: Vec<SelfCollisionLimits>,
    boxes: Vec<JointBox>,
    grasp: GraspConstraints,
}

/// Teams whose self-collision limits were computed last ([`cached_self_collision_limits`]).
const LIMIT_CACHE_TEAMS: usize = 8;

/// [`cone::self_collision_limits`], remembered for the last few teams: the analysis
/// (the bulk of [`FormationModel::new`], some 15 ms for the default team) is a pure
/// function of the team, and every stage of the pipeline builds the model of the same
/// team (regions, global plan, online planner, simulation).
fn cached_self_collision_limits(
    team: &TeamConfig,
) -> Result<Vec<SelfCollisionLimits>, FormationError> {
    use std::sync::{Mutex, OnceLock};
    /// Teams and their limits, most recent last.
    type Memo = Vec<(TeamConfig, Vec<SelfCollisionLimits>)>;
    static CACHE: OnceLock<Mutex<Memo>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    // a poisoned lock only loses the memo: compute afresh
    if let Ok(entries) = cache.lock() {
        if let Some((_, limits)) = entries.iter().find(|(t, _)| t == team) {
            return Ok(limits.clone());
        }
    }
    let limits = cone::self_collision_limits(team)?;
    if let Ok(mut entries) = cache.lock() {
        if entries.len() >= LIMIT_CACHE_TEAMS {
            entries.remove(0);
        }
        entries.push((team.clone(), limits.clone()));
    }
    Ok(limits)
}

impl FormationModel {
    /// Validates `team`, derives the radii and the self-collision limits, and builds the
    /// model with `X` at offset 0. Errors are those of [`TeamConfig::validate`] and
    /// [`cone::self_collision_limits`].
    pub fn new(team: &TeamConfig) -> Result<Self, FormationError> {
        Self::with_layout_offset(team, 0)
    }

    /// Like [`Self::new`] with `X` placed at `offset` inside a bigger decision vector
    /// (all column indices of Jacobians/Hessians then include the offset).
    pub fn with_layout_offset(team: &TeamConfig, offset: usize) -> Result<Self, FormationError> {
        team.validate()?;
        let limits = cached_self_collision_limits(team)?;
        let n = team.n_robots();
        let layout = FormationLayout::with_offset(n, offset);
        let footprint = geometry::ccw(&team.robot.footprint);
        let object = geometry::ccw(&team.object.vertices);
        let pts = |v: &[[f64; 2]]| v.iter().map(|p| Point::new(p[0], p[1])).collect::<Vec<_>>();
        let footprint_shape = ConvexPolygon::from_convex_polyline(pts(&footprint)).ok_or(
            FormationError::Degenerate {
                field: "robot.footprint".into(),
                area: geometry::signed_area(&footprint),
            },
        )?;
        let object_shape = ConvexPolygon::from_convex_polyline(pts(&object)).ok_or(
            FormationError::Degenerate {
                field: "object.vertices".into(),
                area: geometry::signed_area(&object),
            },
        )?;
        let r_base = geometry::max_norm(&footprint);
        let q2max = team.robot.q2.upper;
        let boxes = limits
            .iter()
            .map(|l| JointBox {
                q1: team.robot.q1,
                q2: l.q2,
                q3: l.q3,
            })
            .collect();
        let grasp = GraspConstraints::new(layout, team.object.grasps.clone())?;
        Ok(FormationModel {
            team: team.clone(),
            layout,
            footprint,
            object: object.clone(),
            footprint_shape,
            object_shape,
            r_base,
            r_v: r_base,
            r_obj: geometry::max_norm(&object),
            r_arm: (0.5 * (q2max - r_base)).max(0.0),
            arm_shift: 0.5 * (1.0 + r_base / q2max),
            limits,
            boxes,
            grasp,
        })
    }

    /// The validated team configuration.
    pub fn config(&self) -> &TeamConfig {
        &self.team
    }
    /// Number of robots n.
    pub fn n_robots(&self) -> usize {
        self.layout.n_robots
    }
    /// Variable layout of `X`.
    pub fn layout(&self) -> FormationLayout {
        self.layout
    }
    /// Base circle radius `r_base` (m): circumscribes the footprint about the mount.
    pub fn r_base(&self) -> f64 {
        self.r_base
    }
    /// `r_v` (m): furthest footprint vertex from the mount (equal to `r_base` for a
    /// polygonal footprint; kept separate to mirror the paper's symbols).
    pub fn r_v(&self) -> f64 {
        self.r_v
    }
    /// Object circle radius `r_obj` (m): circumscribes the object about its CoM.
    pub fn r_obj(&self) -> f64 {
        self.r_obj
    }
    /// Arm circle radius `r_arm = 0.5 (q2max - r_base)` (m). If `q2max <= r_base` the
    /// whole arm segment lies inside the base circle, the arm circle is redundant and we
    /// return 0 (validation already rejects `q2max <= r_v`, so this cannot happen for a
    /// model built by [`Self::new`]). The circle contains the arm segment for every
    /// `q2 in [0, q2max]` together with the base circle.
    pub fn r_arm(&self) -> f64 {
        self.r_arm
    }
    /// Fraction `0.5 (1 + r_base / q2max)` of the arm at which the arm circle sits.
    pub fn arm_shift(&self) -> f64 {
        self.arm_shift
    }
    /// Base footprint (CCW, base frame, m).
    pub fn footprint(&self) -> &[[f64; 2]] {
        &self.footprint
    }
    /// Object polygon (CCW, object frame, m).
    pub fn object_polygon(&self) -> &[[f64; 2]] {
        &self.object
    }
    /// Self-collision analysis of robot `i`.
    pub fn self_collision(&self, i: usize) -> Option<&SelfCollisionLimits> {
        self.limits.get(i)
    }
    /// Admissible joint box of robot `i` (physical limits with cone modification).
    pub fn admissible_box(&self, i: usize) -> Option<JointBox> {
        self.boxes.get(i).copied()
    }
    /// Admissible joint boxes of all robots.
    pub fn admissible_boxes(&self) -> &[JointBox] {
        &self.boxes
    }
    /// Grasp equalities bound to this model's layout.
    pub fn grasp_constraints(&self) -> &GraspConstraints {
        &self.grasp
    }

    pub(crate) fn check_x(&self, x: &[f64]) -> Result<(), FormationError> {
        let need = self.layout.offset + self.layout.len();
        if x.len() < need {
            return Err(FormationError::DimensionMismatch {
                what: "formation configuration X",
                expected: need,
                got: x.len(),
            });
        }
        Ok(())
    }

    /// Builds `X` (at offset 0, length `3 + 6 n`) from the object pose
    /// `[p_x, p_y, psi]` (m, m, rad) and per-robot `[q1, q2, q3]`, satisfying Eqn. gpco
    /// exactly: `p_ee,i = p + R(psi) r_i`, base at
    /// `p_ee,i + q2 [cos(psi + gamma_i - q3), sin(psi + gamma_i - q3)]`,
    /// `phi_i = psi + gamma_i + pi - q1 - q3` (not wrapped). Used for initial guesses.
    pub fn formation_from_object_pose(
        &self,
        pose: [f64; 3],
        arms: &[[f64; 3]],
    ) -> Result<Vec<f64>, FormationError> {
        let n = self.n_robots();
        if arms.len() != n {
            return Err(FormationError::CountMismatch {
                what: "per-robot [q1, q2, q3]",
                expected: n,
                got: arms.len(),
            });
        }
        // (the field name is formatted only for the error: this runs per edge sample)
        for (k, v) in pose.iter().enumerate().filter(|(_, v)| !v.is_finite()) {
            config::finite(&format!("pose[{k}]"), *v)?;
        }
        let mut x = vec![0.0; FormationLayout::new(n).len()];
        x[..3].copy_from_slice(&pose);
        let l = FormationLayout::new(n);
        for (i, (g, q)) in self.team.object.grasps.iter().zip(arms).enumerate() {
            for (k, v) in q.iter().enumerate().filter(|(_, v)| !v.is_finite()) {
                config::finite(&format!("arms[{i}][{k}]"), *v)?;
            }
            let r = rot(pose[2], g.point);
            let ee = [pose[0] + r[0], pose[1] + r[1]];
            let b = pose[2] + g.angle - q[2];
            x[l.x(i)] = ee[0] + q[1] * b.cos();
            x[l.y(i)] = ee[1] + q[1] * b.sin();
            x[l.phi(i)] = pose[2] + g.angle + PI - q[0] - q[2];
            x[l.q1(i)] = q[0];
            x[l.q2(i)] = q[1];
            x[l.q3(i)] = q[2];
        }
        Ok(x)
    }

    /// Max-norm of the grasp residual `g(X)` (Eqn. gpco) over all robots.
    pub fn grasp_residual(&self, x: &[f64]) -> Result<f64, FormationError> {
        self.grasp.residual_max(x)
    }

    /// Errors with [`FormationError::GraspViolated`] (first robot over `tol`) if the grasp
    /// constraints are violated by more than `tol` (max-norm, m / rad).
    pub fn check_grasp(&self, x: &[f64], tol: f64) -> Result<(), FormationError> {
        let g = self.grasp.values(x)?;
        for i in 0..self.n_robots() {
            let r = g[3 * i..3 * i + 3]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            if r.is_nan() || r > tol {
                return Err(FormationError::GraspViolated {
                    robot: i,
                    residual: r,
                    tolerance: tol,
                });
            }
        }
        Ok(())
    }

    fn check_box(
        &self,
        x: &[f64],
        tol: f64,
        boxes: &dyn Fn(usize) -> JointBox,
    ) -> Result<(), FormationError> {
        self.check_x(x)?;
        let l = &self.layout;
        for i in 0..self.n_robots() {
            let b = boxes(i);
            for (name, lim, v) in [
                ("q1", b.q1, x[l.q1(i)]),
                ("q2", b.q2, x[l.q2(i)]),
                ("q3", b.q3, x[l.q3(i)]),
            ] {
                if !lim.contains(v, tol) {
                    return Err(FormationError::JointLimitViolated {
                        robot: i,
                        joint: name,
                        value: v,
                        lower: lim.lower,
                        upper: lim.upper,
                    });
                }
            }
        }
        Ok(())
    }

    /// Checks every robot's arm joints against its admissible box (cone-modified,
    /// Eqn. go3), with absolute tolerance `tol`.
    pub fn check_joint_limits(&self, x: &[f64], tol: f64) -> Result<(), FormationError> {
        self.check_box(x, tol, &|i| self.boxes[i])
    }

    /// Checks every robot's arm joints against the physical limits only (Eqn. jsl).
    pub fn check_physical_joint_limits(&self, x: &[f64], tol: f64) -> Result<(), FormationError> {
        let r = &self.team.robot;
        let b = JointBox {
            q1: r.q1,
            q2: r.q2,
            q3: r.q3,
        };
        self.check_box(x, tol, &|_| b)
    }

    /// Checks the inputs `u` (length `6 n`, [`FormationLayout::input`] order) against
    /// the velocity limits (Eqn. ajrl).
    pub fn check_inputs(&self, u: &[f64], tol: f64) -> Result<(), FormationError> {
        let n = self.n_robots();
        if u.len() != 6 * n {
            return Err(FormationError::DimensionMismatch {
                what: "input vector u",
                expected: 6 * n,
                got: u.len(),
            });
        }
        let (lo, hi) = self.team.robot.input_bounds();
        const NAMES: [&str; 6] = ["u.vx", "u.vy", "u.omega", "u.q1dot", "u.q2dot", "u.q3dot"];
        for i in 0..n {
            for k in 0..6 {
                let v = u[6 * i + k];
                if !Limits::new(lo[k], hi[k]).contains(v, tol) {
                    return Err(FormationError::JointLimitViolated {
                        robot: i,
                        joint: NAMES[k],
                        value: v,
                        lower: lo[k],
                        upper: hi[k],
                    });
                }
            }
        }
        Ok(())
    }
}
