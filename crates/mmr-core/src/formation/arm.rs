//! The 5-joint manipulator of Table 1 ("Simulation Setup") and the Appendix mapping
//! between its full joint vector `q_f` and the reduced revolute-prismatic-revolute
//! (RPR) joints `q_a = [q1, q2, q3]` used by the planar formation model.
//!
//! # Reading of Table 1
//! Table 1 of the paper lists, per joint,
//! `d = [0.070, 0, 0.100, 0.125, 0]`, `a = [0, 0, 0, 0, 0.120]`,
//! `alpha = [0, pi/2, -pi, pi, -pi/2]`. Evaluated *literally* with standard DH
//! ([`DhChain::table1_as_printed`]) this chain is degenerate: joints 1 and 2 are coaxial
//! (alpha_1 = 0), the offsets 0.100 and 0.125 lie along the (parallel) axes of joints 3
//! and 4 and so cancel to a 0.025 m lateral offset, and only the sum
//! `q_f3 - q_f4 + q_f5` moves the end effector. At a constant EE height the horizontal
//! reach is then a single value (about 0.12 m) and the EE yaw is tied to the reach
//! direction, so no prismatic range `q2` and no independent `q3` exist — the Appendix
//! mapping would be impossible. (A test in `tests/formation_arm.rs` demonstrates this.)
//!
//! We therefore use the physically meaningful reading of the same numbers, which is the
//! usual 5-DOF desktop-arm layout: base yaw (J1) at height `d1 = 0.070`, shoulder (J2),
//! elbow (J3) and wrist (J4) pitch joints with link lengths `0.100` and `0.125`, and a
//! wrist roll (J5) followed by the `0.120` gripper. Its standard DH rows
//! (theta, d, a, alpha) are [`ArmModel::dh_chain`]:
//!
//! | joint | d (m) | a (m) | alpha (rad) | theta |
//! |-------|-------|-------|-------------|-------|
//! | 1     | 0.070 | 0     | pi/2        | q_f1  |
//! | 2     | 0     | 0.100 | 0           | q_f2  |
//! | 3     | 0     | 0.125 | 0           | q_f3  |
//! | 4     | 0     | 0     | pi/2        | q_f4  |
//! | 5     | 0.120 | 0     | 0           | q_f5  |
//!
//! The hardware variant ("Hardware Validation", joint 5 fixed, gripper `d = 0.120`) is
//! the same chain with `q_f5` locked at 0 ([`ArmModel::hardware`]).
//!
//! # Appendix mapping (RPR at constant EE height)
//! The gripper points straight down (`q_f2 + q_f3 + q_f4 = 0`), so J5 rolls the gripper
//! about the vertical and the EE yaw is free. With the EE position `(x, y, z)` in the
//! arm base frame (origin on the mount plane at `p_i`, x along the base heading):
//! `q1 = atan2(y, x)`, `q2 = hypot(x, y)`, `q3 = yaw_ee - q1` where `yaw_ee` is the
//! heading of the gripper x axis (for this chain `q3 = -q_f5`). The inverse uses the
//! **elbow-up** branch (`q_f3 <= 0`, elbow above the shoulder-wrist line, away from the
//! base plate).
//!
//! # EE height
//! [`DEFAULT_EE_HEIGHT_M`] `= -0.050` m (EE 5 cm below the mount plane) puts the wrist
//! at shoulder height, which maximises the horizontal reach interval to
//! `[|l2 - l3|, l2 + l3] = [0.025, 0.225]` m. The reach is precious: the brief's
//! 0.30 x 0.24 m footprint already has `r_v = 0.192` m, and the base must stay outside
//! the object, so every centimetre of `q2` is usable formation flexibility. The default
//! `q2` limits keep [`REACH_MARGIN_M`] away from the folded and the stretched
//! (singular) elbow: `[0.030, 0.220]` m.

use parry2d_f64::na::Matrix4;

use super::error::FormationError;

/// Constant end-effector (grasp) height in the arm base frame (m), see module docs.
pub const DEFAULT_EE_HEIGHT_M: f64 = -0.050;
/// Margin (m) kept from the folded / fully stretched elbow when deriving q2 limits.
pub const REACH_MARGIN_M: f64 = 0.005;

/// One standard Denavit–Hartenberg row: `T = Rz(theta) Tz(d) Tx(a) Rx(alpha)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Offset along the previous z axis (m).
    pub d: f64,
    /// Length along the new x axis (m).
    pub a: f64,
    /// Twist about the new x axis (rad).
    pub alpha: f64,
    /// `None` for a revolute joint (theta = joint value), `Some(theta)` for a fixed
    /// row (rad).
    pub fixed_theta: Option<f64>,
}

impl DhRow {
    /// Homogeneous transform of this row for joint value `theta` (rad).
    pub fn transform(&self, theta: f64) -> Matrix4<f64> {
        let th = self.fixed_theta.unwrap_or(theta);
        let (st, ct) = th.sin_cos();
        let (sa, ca) = self.alpha.sin_cos();
        Matrix4::new(
            ct,
            -st * ca,
            st * sa,
            self.a * ct,
            st,
            ct * ca,
            -ct * sa,
            self.a * st,
            0.0,
            sa,
            ca,
            self.d,
            0.0,
            0.0,
            0.0,
            1.0,
        )
    }
}

/// A serial chain of standard DH rows.
#[derive(Debug, Clone, PartialEq)]
pub struct DhChain {
    /// Rows from the base to the gripper.
    pub rows: Vec<DhRow>,
}

impl DhChain {
    /// Table 1 exactly as printed in the paper (5 revolute rows and the identity
    /// gripper row). Kept to document why it cannot be used literally (module docs).
    pub fn table1_as_printed() -> Self {
        use std::f64::consts::PI;
        let r = |d: f64, a: f64, alpha: f64| DhRow {
            d,
            a,
            alpha,
            fixed_theta: None,
        };
        DhChain {
            rows: vec![
                r(0.070, 0.0, 0.0),
                r(0.0, 0.0, 0.5 * PI),
                r(0.100, 0.0, -PI),
                r(0.125, 0.0, PI),
                r(0.0, 0.120, -0.5 * PI),
                DhRow {
                    d: 0.0,
                    a: 0.0,
                    alpha: 0.0,
                    fixed_theta: Some(0.0),
                },
            ],
        }
    }

    /// Number of revolute (non-fixed) rows, i.e. the joint-vector length.
    pub fn dof(&self) -> usize {
        self.rows.iter().filter(|r| r.fixed_theta.is_none()).count()
    }

    /// Forward kinematics: base-to-gripper transform for joint values `q` (rad), one
    /// per revolute row in order. Errors if `q.len() != self.dof()`.
    pub fn forward(&self, q: &[f64]) -> Result<Matrix4<f64>, FormationError> {
        if q.len() != self.dof() {
            return Err(FormationError::DimensionMismatch {
                what: "DH joint vector",
                expected: self.dof(),
                got: q.len(),
            });
        }
        let mut t = Matrix4::identity();
        let mut k = 0;
        for row in &self.rows {
            let th = if row.fixed_theta.is_none() {
                let v = q[k];
                k += 1;
                v
            } else {
                0.0
            };
            t *= row.transform(th);
        }
        Ok(t)
    }
}

/// Reduced RPR joints of the Appendix plus the EE height they were taken at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RprJoints {
    /// Revolute joint at the base: azimuth of the EE from the base heading (rad).
    pub q1: f64,
    /// Prismatic joint: horizontal distance mount-to-EE (m).
    pub q2: f64,
    /// Revolute joint at the EE: EE yaw relative to the arm direction (rad, in (-pi, pi]).
    pub q3: f64,
    /// EE height in the arm base frame (m).
    pub height: f64,
}

/// The paper's 5-joint arm (reinterpreted Table 1, see module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmModel {
    /// Height of the shoulder above the mount plane, DH `d1` (m).
    pub base_height: f64,
    /// Shoulder-to-elbow link length (m).
    pub upper_arm: f64,
    /// Elbow-to-wrist link length (m).
    pub forearm: f64,
    /// Wrist-to-EE (gripper) length (m).
    pub gripper: f64,
    /// `Some(theta)` if the wrist roll joint 5 is fixed at `theta` (hardware), else `None`.
    pub wrist_roll_fixed: Option<f64>,
}

impl ArmModel {
    /// Simulation arm (Table 1, all five joints active).
    pub fn paper_sim() -> Self {
        ArmModel {
            base_height: 0.070,
            upper_arm: 0.100,
            forearm: 0.125,
            gripper: 0.120,
            wrist_roll_fixed: None,
        }
    }

    /// Hardware arm: joint 5 fixed (at 0), gripper `d = 0.120` ("Hardware Validation").
    /// Its RPR `q3` is always 0.
    pub fn hardware() -> Self {
        ArmModel {
            wrist_roll_fixed: Some(0.0),
            ..Self::paper_sim()
        }
    }

    /// Standard DH rows of this arm (table in the module docs). With joint 5 fixed the
    /// J5 row becomes a fixed row (the gripper with `d = 0.120`), so the chain has 4 DOF.
    pub fn dh_chain(&self) -> DhChain {
        use std::f64::consts::FRAC_PI_2;
        let r = |d: f64, a: f64, alpha: f64| DhRow {
            d,
            a,
            alpha,
            fixed_theta: None,
        };
        DhChain {
            rows: vec![
                r(self.base_height, 0.0, FRAC_PI_2),
                r(0.0, self.upper_arm, 0.0),
                r(0.0, self.forearm, 0.0),
                r(0.0, 0.0, FRAC_PI_2),
                DhRow {
                    d: self.gripper,
                    a: 0.0,
                    alpha: 0.0,
                    fixed_theta: self.wrist_roll_fixed,
                },
            ],
        }
    }

    /// Forward kinematics of the full joint vector `q_f` (rad). For the hardware arm
    /// `q_f[4]` is ignored (joint 5 is fixed).
    pub fn forward(&self, qf: &[f64; 5]) -> Matrix4<f64> {
        let chain = self.dh_chain();
        let mut t = Matrix4::identity();
        for (row, &q) in chain.rows.iter().zip(qf.iter()) {
            t *= row.transform(q);
        }
        t
    }

    /// Appendix forward mapping `q_f -> (q1, q2, q3, height)`.
    /// `q1 = atan2(y, x)` (0 when the EE is above the mount), `q2 = hypot(x, y)`,
    /// `q3 = wrap(yaw_ee - q1)` with `yaw_ee` the heading of the gripper x axis.
    pub fn to_rpr(&self, qf: &[f64; 5]) -> RprJoints {
        let t = self.forward(qf);
        let (x, y, z) = (t[(0, 3)], t[(1, 3)], t[(2, 3)]);
        let q1 = if x == 0.0 && y == 0.0 {
            0.0
        } else {
            y.atan2(x)
        };
        let yaw = t[(1, 0)].atan2(t[(0, 0)]);
        RprJoints {
            q1,
            q2: x.hypot(y),
            q3: wrap_pi(yaw - q1),
            height: z,
        }
    }

    /// Height of the wrist centre above the shoulder for a top-down EE at `height` (m).
    fn wrist_dz(&self, height: f64) -> f64 {
        height + self.gripper - self.base_height
    }

    /// Horizontal reach interval `[q2_min, q2_max]` (m) of a top-down EE at the given
    /// height in the arm base frame. Errors if the height is unreachable.
    pub fn reach_at_height(&self, height: f64) -> Result<(f64, f64), FormationError> {
        let dz = self.wrist_dz(height);
        let lmax = self.upper_arm + self.forearm;
        let lmin = (self.upper_arm - self.forearm).abs();
        if !dz.is_finite() || dz.abs() > lmax {
            return Err(FormationError::OutOfReach {
                reach: 0.0,
                height,
                min: 0.0,
                max: 0.0,
            });
        }
        let max = (lmax * lmax - dz * dz).max(0.0).sqrt();
        let min = (lmin * lmin - dz * dz).max(0.0).sqrt();
        Ok((min, max))
    }

    /// Default physical q2 limits (m): the reach at [`DEFAULT_EE_HEIGHT_M`] shrunk by
    /// [`REACH_MARGIN_M`] at both ends (`[0.030, 0.220]` for the paper arm).
    pub fn default_q2_limits(&self) -> Result<(f64, f64), FormationError> {
        let (lo, hi) = self.reach_at_height(DEFAULT_EE_HEIGHT_M)?;
        Ok((lo + REACH_MARGIN_M, hi - REACH_MARGIN_M))
    }

    /// Appendix inverse mapping `(q1, q2, q3, height) -> q_f` with a top-down gripper
    /// and the elbow-up branch (`q_f3 <= 0`). Errors with
    /// [`FormationError::OutOfReach`] if `q2` is outside [`Self::reach_at_height`], or
    /// [`FormationError::YawNotReachable`] for the hardware arm when `q3 != 0`.
    pub fn from_rpr(
        &self,
        q1: f64,
        q2: f64,
        q3: f64,
        height: f64,
    ) -> Result<[f64; 5], FormationError> {
        for (field, v) in [("q1", q1), ("q2", q2), ("q3", q3), ("height", height)] {
            if !v.is_finite() {
                return Err(FormationError::NonFinite {
                    field: format!("arm.{field}"),
                    value: v,
                });
            }
        }
        let (min, max) = self.reach_at_height(height)?;
        const TOL: f64 = 1e-12;
        if q2 < min - TOL || q2 > max + TOL || q2 < 0.0 {
            return Err(FormationError::OutOfReach {
                reach: q2,
                height,
                min,
                max,
            });
        }
        let qf5 = match self.wrist_roll_fixed {
            None => -q3,
            Some(fixed) => {
                if wrap_pi(q3 + fixed).abs() > 1e-9 {
                    return Err(FormationError::YawNotReachable { q3, fixed: -fixed });
                }
                fixed
            }
        };
        let (l1, l2) = (self.upper_arm, self.forearm);
        let dz = self.wrist_dz(height);
        let d2 = q2 * q2 + dz * dz;
        let c3 = ((d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let qf3 = -c3.acos();
        let qf2 = dz.atan2(q2) - (l2 * qf3.sin()).atan2(l1 + l2 * qf3.cos());
        let qf4 = -(qf2 + qf3);
        Ok([q1, qf2, qf3, qf4, qf5])
    }
}

/// Wraps an angle to `(-pi, pi]` (rad).
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut r = a.rem_euclid(TAU);
    if r > PI {
        r -= TAU;
    }
    r
}
