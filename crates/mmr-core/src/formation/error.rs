//! Typed errors of the formation kinematic model.

use thiserror::Error;

/// Every failure of the formation module: configuration validation, dimension
/// mismatches of configuration vectors, arm inverse kinematics and infeasible
/// self-collision limits. Each variant names the offending field (or robot) and
/// the bad value so that a configuration file can be fixed without a debugger.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FormationError {
    /// A number is NaN or infinite.
    #[error("{field}: value {value} is not finite")]
    NonFinite {
        /// Dotted path of the field, e.g. `robot.q2.lower`.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A limit pair with `lower > upper`.
    #[error("{field}: lower limit {lower} exceeds upper limit {upper}")]
    InvalidLimits {
        /// Dotted path of the limit pair.
        field: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A value outside the range its field allows (e.g. a negative length).
    #[error("{field}: value {} is out of range ({expected})", show(*value))]
    OutOfRange {
        /// Dotted path of the field.
        field: String,
        /// The offending value.
        value: f64,
        /// Human readable description of the allowed range.
        expected: String,
    },
    /// A polygon with fewer than three vertices.
    #[error("{field}: polygon needs at least 3 vertices, got {count}")]
    TooFewVertices {
        /// Dotted path of the polygon.
        field: String,
        /// Number of vertices given.
        count: usize,
    },
    /// A polygon that is not strictly convex (a reflex or collinear vertex, or a
    /// self-intersecting vertex order).
    #[error("{field}: polygon is not strictly convex at vertex {vertex}")]
    NonConvex {
        /// Dotted path of the polygon.
        field: String,
        /// Index of the first offending vertex.
        vertex: usize,
    },
    /// A polygon with (near) zero area or repeated vertices.
    #[error("{field}: polygon is degenerate (area {area} m^2)")]
    Degenerate {
        /// Dotted path of the polygon.
        field: String,
        /// Signed area of the polygon in m^2.
        area: f64,
    },
    /// A reference point (the arm mount for a footprint, the CoM for the object)
    /// that does not lie strictly inside its polygon.
    #[error("{field}: the frame origin ({what}) must lie strictly inside the polygon")]
    OriginOutside {
        /// Dotted path of the polygon.
        field: String,
        /// What the origin represents.
        what: &'static str,
    },
    /// The object has no grasps, so the team has no robots.
    #[error("object.grasps: the team needs at least one robot (zero grasps given)")]
    NoRobots,
    /// A per-robot input whose length differs from the robot (grasp) count.
    #[error("{what}: expected {expected} entries (one per robot/grasp), got {got}")]
    CountMismatch {
        /// What was passed.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Count received.
        got: usize,
    },
    /// A flat vector with the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What was passed.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length received.
        got: usize,
    },
    /// A grasp point that is not on (or inside) the object polygon.
    #[error(
        "object.grasps[{robot}].point: grasp point is {distance} m outside the object polygon"
    )]
    GraspOffObject {
        /// Robot / grasp index.
        robot: usize,
        /// Distance to the polygon (m).
        distance: f64,
    },
    /// Grasp points whose directions from the CoM are not strictly
    /// counter-clockwise ordered with gaps in (0, pi], so the convex cones of the
    /// "Self Collision Avoidance" section cannot be built.
    #[error("object.grasps[{robot}]: {reason}")]
    GraspOrder {
        /// Robot / grasp index.
        robot: usize,
        /// Explanation.
        reason: String,
    },
    /// The physical q2 range of the robot cannot host a grasp (e.g. the maximum
    /// reach does not leave the footprint).
    #[error("robot.q2: infeasible reach range [{lower}, {upper}] m: {reason}")]
    InfeasibleQ2Range {
        /// Lower end of the range (m).
        lower: f64,
        /// Upper end of the range (m).
        upper: f64,
        /// Explanation.
        reason: String,
    },
    /// The convex-cone self-collision limits (Eqns. convexcone, SCAextremum)
    /// together with the object-overlap q2 bound leave no admissible joint box.
    #[error(
        "self-collision limits empty for robot {robot} of {n_robots} \
         (object circumradius {object_radius} m, footprint radius r_v {r_v} m, \
         q2 in [{q2_min}, {q2_max}] m): {reason}"
    )]
    SelfCollisionInfeasible {
        /// Robot index.
        robot: usize,
        /// Number of robots in the team.
        n_robots: usize,
        /// Object circumradius r_obj (m).
        object_radius: f64,
        /// Furthest footprint vertex from the mount, r_v (m).
        r_v: f64,
        /// Physical q2 lower limit (m).
        q2_min: f64,
        /// Physical q2 upper limit (m).
        q2_max: f64,
        /// Explanation.
        reason: String,
    },
    /// The grasp constraint (Eqn. gpco) residual exceeds the tolerance.
    #[error("robot {robot}: grasp residual {residual} exceeds tolerance {tolerance}")]
    GraspViolated {
        /// Robot index.
        robot: usize,
        /// Max-norm residual of the 3 grasp equalities.
        residual: f64,
        /// Tolerance used.
        tolerance: f64,
    },
    /// A joint value outside its (admissible) limits.
    #[error("robot {robot}: {joint} = {value} outside [{lower}, {upper}]")]
    JointLimitViolated {
        /// Robot index.
        robot: usize,
        /// Joint name (`q1`, `q2`, `q3`, `u.vx`, ...).
        joint: &'static str,
        /// Value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The requested end-effector position is out of reach of the 5-joint arm.
    #[error("arm: horizontal reach {reach} m at EE height {height} m is outside [{min}, {max}] m")]
    OutOfReach {
        /// Requested horizontal distance q2 (m).
        reach: f64,
        /// Requested EE height in the arm base frame (m).
        height: f64,
        /// Minimum reach at this height (m).
        min: f64,
        /// Maximum reach at this height (m).
        max: f64,
    },
    /// The arm has its wrist-roll joint 5 fixed (hardware variant), so an EE yaw
    /// q3 other than the fixed one is not reachable.
    #[error("arm: joint 5 is fixed, EE yaw q3 = {q3} rad is not reachable (only {fixed})")]
    YawNotReachable {
        /// Requested q3 (rad).
        q3: f64,
        /// The only reachable q3 (rad).
        fixed: f64,
    },
}

/// A number as a user writes it: `1e308`, `1e-320`, `0.25` (not 309 digits).
pub fn show(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
