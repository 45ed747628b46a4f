//! Configuration of the formation: the carried object, the (identical) robots and the
//! team. `Default` is the paper's simulation setup (five MMRs at the vertices of a
//! pentagon); numbers the paper does not give are documented choices.

use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use super::arm::ArmModel;
use super::error::FormationError;
use super::geometry;

/// A closed interval `[lower, upper]` (units of the field it bounds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Lower limit.
    pub lower: f64,
    /// Upper limit.
    pub upper: f64,
}

impl Limits {
    /// `[lower, upper]`.
    pub const fn new(lower: f64, upper: f64) -> Self {
        Limits { lower, upper }
    }
    /// Symmetric `[-m, m]`.
    pub const fn symmetric(m: f64) -> Self {
        Limits {
            lower: -m,
            upper: m,
        }
    }
    /// Whether `v` lies in the interval (inclusive, with absolute tolerance `tol`).
    pub fn contains(&self, v: f64, tol: f64) -> bool {
        v >= self.lower - tol && v <= self.upper + tol
    }
    /// `upper - lower`.
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }
    /// Checks finiteness and `lower <= upper`.
    pub fn validate(&self, field: &str) -> Result<(), FormationError> {
        finite(&format!("{field}.lower"), self.lower)?;
        finite(&format!("{field}.upper"), self.upper)?;
        if self.lower > self.upper {
            return Err(FormationError::InvalidLimits {
                field: field.to_string(),
                lower: self.lower,
                upper: self.upper,
            });
        }
        Ok(())
    }
}

/// One grasp on the object, in the object frame `{o}` ("Collaborative MMRs Formation").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GraspConfig {
    /// Grasp point `^o r_i` in the object frame (m).
    pub point: [f64; 2],
    /// Grasp angle `gamma_i` in the object frame (rad). With Eqn. gpco the EE yaw is
    /// `psi + gamma_i + pi`, and the base sits in direction `psi + gamma_i - q3` from
    /// the grasp, so `gamma_i` normally points outward from the object.
    pub angle: f64,
}

/// The carried rigid object ("Collaborative MMRs Formation").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectConfig {
    /// Convex polygon `V_0` bounding the object, vertices in the object frame (m),
    /// whose origin is the object CoM. Either orientation is accepted (stored as given,
    /// normalised to counter-clockwise by the model).
    pub vertices: Vec<[f64; 2]>,
    /// Grasps, one per robot, ordered counter-clockwise around the CoM.
    pub grasps: Vec<GraspConfig>,
}

impl ObjectConfig {
    /// Regular `n`-gon of circumradius `circumradius_m` (m) centred on the CoM with a
    /// vertex on the +x axis, grasped at its vertices with `gamma_i` pointing radially
    /// outward. Needs `n >= 3` (checked by [`TeamConfig::validate`]; for two robots use
    /// [`ObjectConfig::plate`]).
    pub fn regular_polygon(n: usize, circumradius_m: f64) -> Self {
        let verts: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let a = TAU * k as f64 / n as f64;
                [circumradius_m * a.cos(), circumradius_m * a.sin()]
            })
            .collect();
        let grasps = (0..n)
            .map(|k| GraspConfig {
                point: verts[k],
                angle: TAU * k as f64 / n as f64,
            })
            .collect();
        ObjectConfig {
            vertices: verts,
            grasps,
        }
    }

    /// Rectangular plate `length_m x width_m` (m, length along object x) for the two-MMR
    /// hardware experiment. The two grasps sit on the x axis `grasp_separation_m` apart
    /// (symmetric about the CoM) and face opposite sides: grasp 0 at
    /// `(+s/2, 0)` with `gamma = 0`, grasp 1 at `(-s/2, 0)` with `gamma = pi`.
    /// Needs `grasp_separation_m <= length_m` so the grasps are on the plate.
    pub fn plate(length_m: f64, width_m: f64, grasp_separation_m: f64) -> Self {
        let (hl, hw, hs) = (0.5 * length_m, 0.5 * width_m, 0.5 * grasp_separation_m);
        ObjectConfig {
            vertices: vec![[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]],
            grasps: vec![
                GraspConfig {
                    point: [hs, 0.0],
                    angle: 0.0,
                },
                GraspConfig {
                    point: [-hs, 0.0],
                    angle: PI,
                },
            ],
        }
    }

    /// The hardware plate: 0.25 m x 0.20 m, grasps 0.25 m apart (at the short edges).
    /// The paper gives only the 0.25 m EE separation; the width is our choice.
    pub fn hardware_plate() -> Self {
        Self::plate(0.25, 0.20, 0.25)
    }
}

impl Default for ObjectConfig {
    /// The paper's pentagon (five grasps at the vertices), circumradius 0.35 m (chosen:
    /// the paper does not give the size; with it the default formation is too wide for the
    /// 1.5 m door of case 1 unless the arms turn, see scenarios/README.md).
    fn default() -> Self {
        Self::regular_polygon(5, 0.35)
    }
}

/// Mobile base velocity limits `u_m` (Eqn. AdmissiableLimits, ajrl), world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseVelocityLimits {
    /// World-frame x velocity of the base (m/s).
    pub vx: Limits,
    /// World-frame y velocity of the base (m/s).
    pub vy: Limits,
    /// Yaw rate of the base (rad/s).
    pub omega: Limits,
}

/// Arm joint rate limits `u_a` (Eqn. AdmissiableLimits, ajrl).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmRateLimits {
    /// Rate of the base revolute joint q1 (rad/s).
    pub q1: Limits,
    /// Rate of the prismatic reach q2 (m/s).
    pub q2: Limits,
    /// Rate of the EE revolute joint q3 (rad/s).
    pub q3: Limits,
}

/// One mobile manipulator ("Mobile Manipulator's Model"); all robots of a team share it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Convex base footprint `V_i` in the base frame (m): origin at the arm mount `p_i`,
    /// x along the base heading `phi_i`. The mount must be strictly inside.
    pub footprint: Vec<[f64; 2]>,
    /// Physical limits of q1, base revolute joint relative to the heading (rad).
    pub q1: Limits,
    /// Physical limits of q2, horizontal reach mount-to-EE (m). Must be `>= 0`.
    pub q2: Limits,
    /// Physical limits of q3, EE revolute joint (rad). Width must be below `2 pi`.
    pub q3: Limits,
    /// Base velocity limits.
    pub base_velocity: BaseVelocityLimits,
    /// Arm joint rate limits.
    pub arm_rate: ArmRateLimits,
}

impl Default for RobotConfig {
    /// Chosen defaults (the paper gives none): footprint 0.30 m x 0.24 m centred on the
    /// mount; `|vx|, |vy| <= 0.3` m/s, `|omega| <= 0.6` rad/s; `|q1dot|, |q3dot| <= 0.6`
    /// rad/s, `|q2dot| <= 0.1` m/s; `q1 in [-pi, pi]`, `q3 in [-pi/2, pi/2]`; `q2` from
    /// the Table 1 arm at the default EE height ([`ArmModel::default_q2_limits`],
    /// `[0.030, 0.220]` m).
    fn default() -> Self {
        let (q2lo, q2hi) = ArmModel::paper_sim()
            .default_q2_limits()
            .unwrap_or((0.030, 0.220));
        RobotConfig {
            footprint: vec![[-0.15, -0.12], [0.15, -0.12], [0.15, 0.12], [-0.15, 0.12]],
            q1: Limits::symmetric(PI),
            q2: Limits::new(q2lo, q2hi),
            q3: Limits::symmetric(FRAC_PI_2),
            base_velocity: BaseVelocityLimits {
                vx: Limits::symmetric(0.3),
                vy: Limits::symmetric(0.3),
                omega: Limits::symmetric(0.6),
            },
            arm_rate: ArmRateLimits {
                q1: Limits::symmetric(0.6),
                q2: Limits::symmetric(0.1),
                q3: Limits::symmetric(0.6),
            },
        }
    }
}

impl RobotConfig {
    /// Control bounds `u_i = [vx, vy, omega, q1dot, q2dot, q3dot]` as (lower, upper)
    /// arrays (m/s, rad/s), Eqn. AdmissiableLimits (ajrl).
    pub fn input_bounds(&self) -> ([f64; 6], [f64; 6]) {
        let b = &self.base_velocity;
        let a = &self.arm_rate;
        let l = [b.vx, b.vy, b.omega, a.q1, a.q2, a.q3];
        (l.map(|x| x.lower), l.map(|x| x.upper))
    }
}

/// A team: one object and `n = object.grasps.len()` identical robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema, Default)]
#[serde(deny_unknown_fields, default)]
pub struct TeamConfig {
    /// The carried object.
    pub object: ObjectConfig,
    /// The robot model used at every grasp.
    pub robot: RobotConfig,
    /// Extra clearance (m) added to the footprint radius `r_v` when deriving the
    /// self-collision limits (cones and the object-overlap q2 bound). Default 0.
    #[serde(default)]
    pub self_collision_margin_m: f64,
}

impl TeamConfig {
    /// Two MMRs carrying the hardware plate ([`ObjectConfig::hardware_plate`]). The robot
    /// is the default one except `q3 = [0, 0]`: the hardware arm has joint 5 fixed
    /// ([`ArmModel::hardware`]), so its EE yaw relative to the arm is always 0.
    pub fn hardware() -> Self {
        let robot = RobotConfig {
            q3: Limits::new(0.0, 0.0),
            ..RobotConfig::default()
        };
        TeamConfig {
            object: ObjectConfig::hardware_plate(),
            robot,
            self_collision_margin_m: 0.0,
        }
    }

    /// The hardware plate carried by two robots with the *simulation* arm (free q3).
    pub fn plate_with_sim_robots() -> Self {
        TeamConfig {
            object: ObjectConfig::hardware_plate(),
            ..Default::default()
        }
    }

    /// Number of robots (= number of grasps).
    pub fn n_robots(&self) -> usize {
        self.object.grasps.len()
    }

    /// Validates everything that does not need the self-collision computation:
    /// finiteness, limit order, convex non-degenerate polygons containing their
    /// origins, at least one robot, grasps on the object and counter-clockwise ordered
    /// with angular gaps in `(0, pi]` (needed for convex cones), a usable q2 range.
    /// [`super::FormationModel::new`] additionally checks that the self-collision
    /// limits are non-empty.
    pub fn validate(&self) -> Result<(), FormationError> {
        let r = &self.robot;
        geometry::validate_polygon("robot.footprint", &r.footprint, "arm mount")?;
        geometry::validate_polygon("object.vertices", &self.object.vertices, "object CoM")?;
        self.check_ranges()?;
        r.q1.validate("robot.q1")?;
        r.q2.validate("robot.q2")?;
        r.q3.validate("robot.q3")?;
        if r.q3.width() >= TAU {
            return Err(FormationError::OutOfRange {
                field: "robot.q3".into(),
                value: r.q3.width(),
                expected: "width below 2 pi rad".into(),
            });
        }
        if r.q2.lower < 0.0 {
            return Err(FormationError::OutOfRange {
                field: "robot.q2.lower".into(),
                value: r.q2.lower,
                expected: ">= 0 m".into(),
            });
        }
        let b = &r.base_velocity;
        b.vx.validate("robot.base_velocity.vx")?;
        b.vy.validate("robot.base_velocity.vy")?;
        b.omega.validate("robot.base_velocity.omega")?;
        let a = &r.arm_rate;
        a.q1.validate("robot.arm_rate.q1")?;
        a.q2.validate("robot.arm_rate.q2")?;
        a.q3.validate("robot.arm_rate.q3")?;
        finite("self_collision_margin_m", self.self_collision_margin_m)?;
        if self.self_collision_margin_m < 0.0 {
            return Err(FormationError::OutOfRange {
                field: "self_collision_margin_m".into(),
                value: self.self_collision_margin_m,
                expected: ">= 0 m".into(),
            });
        }
        let n = self.n_robots();
        if n == 0 {
            return Err(FormationError::NoRobots);
        }
        let obj = geometry::ccw(&self.object.vertices);
        for (i, g) in self.object.grasps.iter().enumerate() {
            finite(&format!("object.grasps[{i}].point[0]"), g.point[0])?;
            finite(&format!("object.grasps[{i}].point[1]"), g.point[1])?;
            finite(&format!("object.grasps[{i}].angle"), g.angle)?;
            let d = geometry::point_polygon_distance(g.point, &obj);
            if d > 1e-9 {
                return Err(FormationError::GraspOffObject {
                    robot: i,
                    distance: d,
                });
            }
            if g.point[0].hypot(g.point[1]) < 1e-9 {
                return Err(FormationError::GraspOrder {
                    robot: i,
                    reason: "grasp point coincides with the CoM (cone apex)".into(),
                });
            }
        }
        geometry::grasp_gaps(&self.object.grasps)?;
        let r_v = geometry::max_norm(&r.footprint);
        if r.q2.upper <= r_v {
            return Err(FormationError::InfeasibleQ2Range {
                lower: r.q2.lower,
                upper: r.q2.upper,
                reason: format!(
                    "maximum reach must exceed the footprint radius r_v = {r_v} m, \
                     otherwise the base always covers its grasp point"
                ),
            });
        }
        Ok(())
    }
}

/// `[min, max]` with its unit and the reason, for [`TeamConfig::check_ranges`].
struct TeamRange(f64, f64, &'static str);

impl TeamRange {
    fn check(&self, field: &str, v: f64) -> Result<(), FormationError> {
        finite(field, v)?;
        if v >= self.0 && v <= self.1 {
            return Ok(());
        }
        Err(FormationError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: format!("must be in [{}, {}] {}", self.0, self.1, self.2),
        })
    }
}

/// Base footprint coordinates (m): a base up to 10 m across.
const FOOTPRINT: TeamRange = TeamRange(-5.0, 5.0, "m (a base up to 10 m across)");
/// Object vertex coordinates (m): an object up to 20 m across.
const OBJECT: TeamRange = TeamRange(-10.0, 10.0, "m (an object up to 20 m across)");
/// Polygon area (m^2): below a square millimetre a polygon is a point.
const AREA: TeamRange = TeamRange(
    1e-6,
    400.0,
    "m^2 (from a square millimetre to a 20 m square)",
);
/// Revolute joint limits and grasp angles (rad): two turns either way at most.
const ANGLE: TeamRange = TeamRange(-2.0 * TAU, 2.0 * TAU, "rad (two turns either way)");
/// Prismatic reach q2 (m): an arm of up to 5 m.
const REACH: TeamRange = TeamRange(0.0, 5.0, "m (an arm of up to 5 m)");
/// Base speeds and prismatic rates (m/s): a vehicle indoors.
const SPEED: TeamRange = TeamRange(-10.0, 10.0, "m/s (a vehicle indoors)");
/// Turn rates (rad/s): one turn in 0.6 s at most.
const RATE: TeamRange = TeamRange(-10.0, 10.0, "rad/s (a full turn in 0.6 s at most)");
/// `self_collision_margin_m` (m).
const MARGIN: TeamRange = TeamRange(0.0, 1.0, "m (a clearance of up to a metre)");
/// Most robots in a team: the horizon problem grows with n, and convex cones need room.
pub const MAX_ROBOTS: usize = 64;
/// Most vertices of a team polygon.
const MAX_VERTICES: usize = 1_000;

impl TeamConfig {
    /// The physical range of every number of the team (documented in
    /// `scenarios/README.md`), and its counts.
    fn check_ranges(&self) -> Result<(), FormationError> {
        let r = &self.robot;
        for (name, poly, range) in [
            ("robot.footprint", &r.footprint, &FOOTPRINT),
            ("object.vertices", &self.object.vertices, &OBJECT),
        ] {
            if poly.len() > MAX_VERTICES {
                return Err(FormationError::OutOfRange {
                    field: name.into(),
                    value: poly.len() as f64,
                    expected: format!("at most {MAX_VERTICES} vertices"),
                });
            }
            for (k, v) in poly.iter().enumerate() {
                range.check(&format!("{name}[{k}][0]"), v[0])?;
                range.check(&format!("{name}[{k}][1]"), v[1])?;
            }
            AREA.check(&format!("{name} (area)"), geometry::signed_area(poly).abs())?;
        }
        if self.object.grasps.len() > MAX_ROBOTS {
            return Err(FormationError::OutOfRange {
                field: "object.grasps".into(),
                value: self.object.grasps.len() as f64,
                expected: format!("at most {MAX_ROBOTS} grasps (robots)"),
            });
        }
        for (i, g) in self.object.grasps.iter().enumerate() {
            ANGLE.check(&format!("object.grasps[{i}].angle"), g.angle)?;
        }
        for (name, l, range) in [
            ("robot.q1", r.q1, &ANGLE),
            ("robot.q2", r.q2, &REACH),
            ("robot.q3", r.q3, &ANGLE),
        ] {
            range.check(&format!("{name}.lower"), l.lower)?;
            range.check(&format!("{name}.upper"), l.upper)?;
        }
        let b = &r.base_velocity;
        let a = &r.arm_rate;
        for (name, l, range) in [
            ("robot.base_velocity.vx", b.vx, &SPEED),
            ("robot.base_velocity.vy", b.vy, &SPEED),
            ("robot.base_velocity.omega", b.omega, &RATE),
            ("robot.arm_rate.q1", a.q1, &RATE),
            ("robot.arm_rate.q2", a.q2, &SPEED),
            ("robot.arm_rate.q3", a.q3, &RATE),
        ] {
            range.check(&format!("{name}.lower"), l.lower)?;
            range.check(&format!("{name}.upper"), l.upper)?;
        }
        MARGIN.check("self_collision_margin_m", self.self_collision_margin_m)
    }
}

/// Errors if `v` is not finite.
pub(crate) fn finite(field: &str, v: f64) -> Result<(), FormationError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(FormationError::NonFinite {
            field: field.to_string(),
            value: v,
        })
    }
}
