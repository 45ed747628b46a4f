//! Random worlds: reproducible scenarios drawn from a [`WorldClass`] by an integer seed,
//! each with a [`PathCertificate`] computed independently of the planner.
//!
//! A world is a square room with static convex obstacles (rotated rectangles and random
//! convex polygons), walls across the room with one door each, moving discs aimed to cross
//! the start-goal line about when the team gets there, and a team of `n` robots around a
//! regular `n`-gon (a plate for two). The start and the goal lie on opposite sides of the
//! room; no obstacle covers the disc the start or goal formation needs.
//!
//! The certificate rasterises the free space (bounds minus static obstacles) on a grid,
//! takes the exact distance of every cell centre to the obstacle polygons and the bounds,
//! and finds the widest grid path between the start and goal object centres (the path whose
//! smallest clearance is largest). Clearance is 1-Lipschitz, so with one grid diagonal `g`
//! of margin the result is a proof either way:
//!
//! * [`PathCertificate::Exists`]: every cell of the path has clearance `>= R + g`, so the
//!   straight segments between its points keep clearance `>= R` everywhere, where `R` is
//!   [`formation_disc_radius`] (the start formation, rotated freely about the object centre,
//!   stays inside that disc);
//! * [`PathCertificate::Blocked`]: every continuous route has a point of clearance below
//!   half the formation's narrowest width
//!   ([`minimum_formation_width`](crate::global_plan::minimum_formation_width), circles
//!   inflated by `d_safe`), so no formation the planner accepts passes;
//! * [`PathCertificate::Unknown`] otherwise.

use crate::formation::{FormationError, FormationModel, ObjectConfig, TeamConfig};
use crate::geometry::Point2;
use crate::global_plan::minimum_formation_width;
use crate::scenario::{DynamicObstacle, ObstacleMotion, Scenario, ScenarioError, Task, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

/// Parameters of a family of random worlds. Ranges are `[min, max]`, inclusive, drawn
/// uniformly. The default is the class of issue 18: 8-14 m rooms, 3-10 obstacles, 0-2
/// walls with 1.6-2.5 m doors, 1-3 moving discs, teams of 2 to 6 robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldClass {
    /// Side of the square room (m).
    pub size_m: [f64; 2],
    /// Number of static convex obstacles (fewer when they do not fit).
    pub obstacles: [usize; 2],
    /// Obstacle extent (m): the sides of a rectangle, the diameter of a random polygon.
    pub obstacle_size_m: [f64; 2],
    /// Fraction of the obstacles that are rotated rectangles (the others random convex
    /// polygons of 5 to 8 vertices), in `[0, 1]`.
    pub rectangle_fraction: f64,
    /// Number of walls across the room, perpendicular to the start-goal direction.
    pub walls: [usize; 2],
    /// Wall thickness (m).
    pub wall_thickness_m: f64,
    /// Width of the one door of every wall (m).
    pub door_width_m: [f64; 2],
    /// Number of moving discs crossing the start-goal line (constant velocity).
    pub dynamic_obstacles: [usize; 2],
    /// Radius of a moving disc (m).
    pub dynamic_radius_m: [f64; 2],
    /// Speed of a moving disc (m/s).
    pub dynamic_speed_mps: [f64; 2],
    /// Add one more disc that starts behind the start and follows the team along the
    /// start-goal direction at `follower_speed_fraction` of the operating speed.
    pub follower: bool,
    /// Speed of the follower as a fraction of `planner.operating_speed_mps`.
    pub follower_speed_fraction: f64,
    /// Team sizes `n` (2 to 10): a plate for 2, regular `n`-gons of circumradius 0.35 m up
    /// to 5, 0.45 m for 6, 0.5 m for 7 and 8, 0.6 m for 9 and 10, grasped at the vertices
    /// (as `scenarios/scaling/`).
    pub robots: [usize; 2],
    /// Free margin kept around the start and goal formation discs, beyond
    /// [`formation_disc_radius`] (m): no static obstacle, wall or bound comes closer to
    /// the start or goal object centre than `R + endpoint_clearance_m`.
    pub endpoint_clearance_m: f64,
    /// Cell size of the path certificate's grid (m), in `[0.01, 0.2]`.
    pub certificate_grid_m: f64,
}

impl Default for WorldClass {
    fn default() -> Self {
        WorldClass {
            size_m: [8.0, 14.0],
            obstacles: [3, 10],
            obstacle_size_m: [0.3, 1.5],
            rectangle_fraction: 0.5,
            walls: [0, 2],
            wall_thickness_m: 0.2,
            door_width_m: [1.6, 2.5],
            dynamic_obstacles: [1, 3],
            dynamic_radius_m: [0.2, 0.35],
            dynamic_speed_mps: [0.03, 0.12],
            follower: false,
            follower_speed_fraction: 0.8,
            robots: [2, 6],
            endpoint_clearance_m: 0.1,
            certificate_grid_m: 0.05,
        }
    }
}

/// Whether a route for the formation exists between the start and goal object centres,
/// proven on the static world (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PathCertificate {
    /// A disc of radius `disc_radius_m` moves from the start to the goal along `path`
    /// (straight segments between the points, start and goal object centres at its ends)
    /// with clearance at least `disc_radius_m` from every static obstacle and the bounds.
    Exists {
        /// `R`: [`formation_disc_radius`] of the scenario's team with `d_safe` (m).
        disc_radius_m: f64,
        /// The route, `[x, y]` points (m).
        path: Vec<[f64; 2]>,
    },
    /// Every route passes a gap narrower than `gap_width_m`, which is narrower than the
    /// formation's narrowest width with `d_safe`: no formation fits through.
    Blocked {
        /// Upper bound on the width of the widest route's narrowest gap (m).
        gap_width_m: f64,
        /// [`minimum_formation_width`](crate::global_plan::minimum_formation_width) (m).
        formation_width_m: f64,
    },
    /// Neither could be shown at this grid size.
    Unknown {
        /// Estimate of the widest route's narrowest gap: twice its smallest cell clearance (m).
        gap_width_m: f64,
        /// `R` (m).
        disc_radius_m: f64,
        /// The formation's narrowest width (m).
        formation_width_m: f64,
    },
}

impl PathCertificate {
    /// `exists`, `blocked` or `unknown`.
    pub fn kind(&self) -> &'static str {
        match self {
            PathCertificate::Exists { .. } => "exists",
            PathCertificate::Blocked { .. } => "blocked",
            PathCertificate::Unknown { .. } => "unknown",
        }
    }
}

/// A generated world: its seed, the validated scenario and its path certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneratedWorld {
    /// The seed it was drawn from.
    pub seed: u64,
    /// The scenario (validated: it went through [`Scenario::to_yaml`] and
    /// [`Scenario::from_yaml_str`]).
    pub scenario: Scenario,
    /// Whether the formation can get from the start to the goal.
    pub certificate: PathCertificate,
}

/// Why no world could be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A [`WorldClass`] parameter is out of range.
    #[error("world class field `{field}`: {message}")]
    InvalidClass {
        /// The field, e.g. `door_width_m`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// The team could not be modelled.
    #[error("team: {0}")]
    Formation(#[from] FormationError),
    /// The room cannot hold the start and goal formations with their margins.
    #[error("world layout: {0}")]
    Layout(String),
    /// A world class file does not match the [`WorldClass`] format.
    #[error("world class {origin}: field `{path}`: {message}")]
    Parse {
        /// The file name (or `<string>`).
        origin: String,
        /// The field path, e.g. `door_width_m`.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The generated scenario did not validate (a generator bug).
    #[error("generated scenario: {0}")]
    Scenario(#[from] ScenarioError),
}

fn bad(field: &str, message: String) -> WorldError {
    WorldError::InvalidClass {
        field: field.to_string(),
        message,
    }
}

fn check_range(field: &str, r: [f64; 2], allow_zero: bool) -> Result<(), WorldError> {
    let ok_lo = if allow_zero { r[0] >= 0.0 } else { r[0] > 0.0 };
    if !(r[0].is_finite() && r[1].is_finite() && ok_lo && r[0] <= r[1]) {
        let need = if allow_zero {
            "0 <= min <= max"
        } else {
            "0 < min <= max"
        };
        return Err(bad(
            field,
            format!("must be [min, max] with {need}, got {r:?}"),
        ));
    }
    Ok(())
}

fn check_count(field: &str, r: [usize; 2]) -> Result<(), WorldError> {
    if r[0] > r[1] {
        return Err(bad(
            field,
            format!("must be [min, max] with min <= max, got {r:?}"),
        ));
    }
    Ok(())
}

impl WorldClass {
    /// Reads a class from YAML (missing fields take their defaults, unknown fields are
    /// rejected) and validates it; `origin` names the source in error messages.
    pub fn from_yaml_str(text: &str, origin: &str) -> Result<Self, WorldError> {
        let de = serde_yaml_ng::Deserializer::from_str(text);
        let class: WorldClass =
            serde_path_to_error::deserialize(de).map_err(|e| WorldError::Parse {
                origin: origin.to_string(),
                path: e.path().to_string(),
                message: e.into_inner().to_string(),
            })?;
        class.validate()?;
        Ok(class)
    }

    /// Checks every field; the first problem names its field.
    pub fn validate(&self) -> Result<(), WorldError> {
        check_range("size_m", self.size_m, false)?;
        check_count("obstacles", self.obstacles)?;
        check_range("obstacle_size_m", self.obstacle_size_m, false)?;
        if !(0.0..=1.0).contains(&self.rectangle_fraction) {
            return Err(bad(
                "rectangle_fraction",
                format!("must be in [0, 1], got {}", self.rectangle_fraction),
            ));
        }
        check_count("walls", self.walls)?;
        if !(self.wall_thickness_m.is_finite() && self.wall_thickness_m > 0.0) {
            return Err(bad(
                "wall_thickness_m",
                format!("must be positive, got {}", self.wall_thickness_m),
            ));
        }
        check_range("door_width_m", self.door_width_m, false)?;
        check_count("dynamic_obstacles", self.dynamic_obstacles)?;
        check_range("dynamic_radius_m", self.dynamic_radius_m, false)?;
        check_range("dynamic_speed_mps", self.dynamic_speed_mps, true)?;
        if !(self.follower_speed_fraction.is_finite() && self.follower_speed_fraction >= 0.0) {
            return Err(bad(
                "follower_speed_fraction",
                format!("must be non-negative, got {}", self.follower_speed_fraction),
            ));
        }
        check_count("robots", self.robots)?;
        if self.robots[0] < 2 || self.robots[1] > 10 {
            return Err(bad(
                "robots",
                format!("team sizes must be within 2..=10, got {:?}", self.robots),
            ));
        }
        if !(self.endpoint_clearance_m.is_finite() && self.endpoint_clearance_m >= 0.0) {
            return Err(bad(
                "endpoint_clearance_m",
                format!("must be non-negative, got {}", self.endpoint_clearance_m),
            ));
        }
        if !(self.certificate_grid_m.is_finite() && (0.01..=0.2).contains(&self.certificate_grid_m))
        {
            return Err(bad(
                "certificate_grid_m",
                format!(
                    "must be within [0.01, 0.2] m, got {}",
                    self.certificate_grid_m
                ),
            ));
        }
        Ok(())
    }
}

/// The team of `n` robots the generator uses (see [`WorldClass::robots`]).
pub fn team_for(n: usize) -> TeamConfig {
    let object = match n {
        0..=2 => ObjectConfig::plate(0.5, 0.3, 0.5),
        3..=5 => ObjectConfig::regular_polygon(n, 0.35),
        6 => ObjectConfig::regular_polygon(n, 0.45),
        7 | 8 => ObjectConfig::regular_polygon(n, 0.5),
        _ => ObjectConfig::regular_polygon(n, 0.6),
    };
    TeamConfig {
        object,
        ..TeamConfig::default()
    }
}

/// `R`: the radius about the object centre of the smallest circle holding the object
/// circle and every base circle of the formation with the arms at the middle of their
/// admissible boxes, plus `d_safe_m` (m). Rotated about the object centre the formation
/// stays inside this disc.
pub fn formation_disc_radius(model: &FormationModel, d_safe_m: f64) -> Result<f64, WorldError> {
    let arms: Vec<[f64; 3]> = model
        .admissible_boxes()
        .iter()
        .map(|b| {
            [
                0.5 * (b.q1.lower + b.q1.upper),
                0.5 * (b.q2.lower + b.q2.upper),
                0.5 * (b.q3.lower + b.q3.upper),
            ]
        })
        .collect();
    let x = model.formation_from_object_pose([0.0, 0.0, 0.0], &arms)?;
    let mut r = model.r_obj();
    for i in 0..model.n_robots() {
        let c = model.base_circle(&x, i)?;
        r = r.max(c.centre[0].hypot(c.centre[1]) + c.radius);
    }
    Ok(r + d_safe_m)
}

// ---- exact planar distances (the certificate's own, not the planner's) ----

fn point_segment_distance(p: Point2, a: Point2, b: Point2) -> f64 {
    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
    let len2 = ex * ex + ey * ey;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * ex).hypot(p[1] - a[1] - t * ey)
}

/// Counter-clockwise convex polygon: is `p` inside or on it?
fn inside_ccw(poly: &[Point2], p: Point2) -> bool {
    let n = poly.len();
    (0..n).all(|k| {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
    })
}

/// Exact distance of `p` to a counter-clockwise convex polygon (0 inside).
fn point_polygon_distance(poly: &[Point2], p: Point2) -> f64 {
    if inside_ccw(poly, p) {
        return 0.0;
    }
    let n = poly.len();
    (0..n)
        .map(|k| point_segment_distance(p, poly[k], poly[(k + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

fn segments_cross(a: Point2, b: Point2, c: Point2, d: Point2) -> bool {
    let orient = |p: Point2, q: Point2, r: Point2| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (d1, d2) = (orient(a, b, c), orient(a, b, d));
    let (d3, d4) = (orient(c, d, a), orient(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Exact distance between two counter-clockwise convex polygons (0 when they overlap).
fn polygon_distance(p: &[Point2], q: &[Point2]) -> f64 {
    if inside_ccw(q, p[0]) || inside_ccw(p, q[0]) {
        return 0.0;
    }
    let (n, m) = (p.len(), q.len());
    let mut d = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        for j in 0..m {
            let (c, e) = (q[j], q[(j + 1) % m]);
            if segments_cross(a, b, c, e) {
                return 0.0;
            }
            d = d
                .min(point_segment_distance(a, c, e))
                .min(point_segment_distance(c, a, b));
        }
    }
    d
}

/// Convex hull, counter-clockwise, collinear points dropped (monotone chain).
fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut pts = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Point2, a: Point2, b: Point2| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 1e-12
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

fn polygon_area(poly: &[Point2]) -> f64 {
    let n = poly.len();
    0.5 * (0..n)
        .map(|k| poly[k][0] * poly[(k + 1) % n][1] - poly[(k + 1) % n][0] * poly[k][1])
        .sum::<f64>()
}

fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

fn count(rng: &mut ChaCha8Rng, r: [usize; 2]) -> usize {
    rng.random_range(r[0]..=r[1])
}

/// Rounds to 1e-6 m so the YAML stays readable; convexity survives (the hull is taken
/// again after rounding).
fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// Draws the world of `seed` from `class` (see the module docs). The same seed and class
/// always give the same world.
pub fn generate(seed: u64, class: &WorldClass) -> Result<GeneratedWorld, WorldError> {
    class.validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = count(&mut rng, class.robots);
    let team = team_for(n);
    let model = FormationModel::new(&team)?;
    let planner = crate::scenario::PlannerSettings::default();
    let disc = formation_disc_radius(&model, planner.d_safe_m)?;
    let keep = disc + class.endpoint_clearance_m;
    let side = round6(uniform(&mut rng, class.size_m));
    if side < 4.0 * keep + 1.0 {
        return Err(WorldError::Layout(format!(
            "a {side:.2} m room cannot hold the start and goal formation discs (radius {keep:.2} m) on opposite sides"
        )));
    }
    // Frame (a, c): a runs from the start side to the goal side, c across.
    let swap = rng.random_bool(0.5);
    let flip = rng.random_bool(0.5);
    let to_world = |a: f64, c: f64| -> Point2 {
        let a = if flip { side - a } else { a };
        if swap {
            [c, a]
        } else {
            [a, c]
        }
    };
    let a_start = keep + rng.random_range(0.0..0.5);
    let a_goal = side - keep - rng.random_range(0.0..0.5);
    let c_start = rng.random_range(keep..side - keep);
    let c_goal = rng.random_range(keep..side - keep);
    let start = to_world(a_start, c_start);
    let goal = to_world(a_goal, c_goal);
    let psi_start = round6(rng.random_range(-PI..PI));
    let psi_goal = round6(rng.random_range(-PI..PI));

    let mut obstacles: Vec<Vec<Point2>> = Vec::new();
    let rectangle = |a0: f64, a1: f64, c0: f64, c1: f64| -> Vec<Point2> {
        let corners = [
            to_world(a0, c0),
            to_world(a1, c0),
            to_world(a1, c1),
            to_world(a0, c1),
        ];
        convex_hull(
            &corners.map(|v| [round6(v[0]).clamp(0.0, side), round6(v[1]).clamp(0.0, side)]),
        )
    };
    // Walls, evenly spread between the start and goal discs, each with one door.
    let t = class.wall_thickness_m;
    let zone = [a_start + keep + 0.5 * t, a_goal - keep - 0.5 * t];
    let mut walls = count(&mut rng, class.walls);
    while walls > 0 && (zone[1] - zone[0]) < walls as f64 * (t + 0.5) {
        walls -= 1;
    }
    let mut doors: Vec<Vec<Point2>> = Vec::new();
    for k in 0..walls {
        let slot = (zone[1] - zone[0]) / walls as f64;
        let jitter = 0.25 * (slot - t).max(0.0);
        let a = zone[0] + slot * (k as f64 + 0.5) + rng.random_range(-jitter..=jitter);
        let w = uniform(&mut rng, class.door_width_m).min(side - 0.2);
        let lo = 0.5 * w + 0.1;
        let c = if side - lo > lo {
            rng.random_range(lo..=side - lo)
        } else {
            0.5 * side
        };
        let (a0, a1) = (a - 0.5 * t, a + 0.5 * t);
        if c - 0.5 * w > 0.05 {
            obstacles.push(rectangle(a0, a1, 0.0, c - 0.5 * w));
        }
        if side - (c + 0.5 * w) > 0.05 {
            obstacles.push(rectangle(a0, a1, c + 0.5 * w, side));
        }
        doors.push(rectangle(a0, a1, c - 0.5 * w, c + 0.5 * w));
    }
    // Static obstacles.
    let wanted = count(&mut rng, class.obstacles);
    let mut placed = 0;
    let mut tries = 0;
    while placed < wanted && tries < 200 * wanted.max(1) {
        tries += 1;
        let centre = [
            rng.random_range(0.2..side - 0.2),
            rng.random_range(0.2..side - 0.2),
        ];
        let raw: Vec<Point2> = if rng.random_bool(class.rectangle_fraction) {
            let (w, h) = (
                uniform(&mut rng, class.obstacle_size_m),
                uniform(&mut rng, class.obstacle_size_m),
            );
            let th = rng.random_range(0.0..PI);
            let (s, c) = th.sin_cos();
            [
                [-0.5 * w, -0.5 * h],
                [0.5 * w, -0.5 * h],
                [0.5 * w, 0.5 * h],
                [-0.5 * w, 0.5 * h],
            ]
            .iter()
            .map(|v| {
                [
                    centre[0] + c * v[0] - s * v[1],
                    centre[1] + s * v[0] + c * v[1],
                ]
            })
            .collect()
        } else {
            let d = uniform(&mut rng, class.obstacle_size_m);
            let k = rng.random_range(5..=8);
            (0..k)
                .map(|_| {
                    let (r, th) = (
                        0.5 * d * rng.random_range(0.4..=1.0),
                        rng.random_range(0.0..2.0 * PI),
                    );
                    [centre[0] + r * th.cos(), centre[1] + r * th.sin()]
                })
                .collect()
        };
        let rounded: Vec<Point2> = raw.iter().map(|v| [round6(v[0]), round6(v[1])]).collect();
        let poly = convex_hull(&rounded);
        if poly.len() < 3 || polygon_area(&poly) < 0.02 {
            continue;
        }
        if poly
            .iter()
            .any(|v| v[0] <= 0.0 || v[1] <= 0.0 || v[0] >= side || v[1] >= side)
        {
            continue;
        }
        if point_polygon_distance(&poly, start) < keep || point_polygon_distance(&poly, goal) < keep
        {
            continue;
        }
        if obstacles
            .iter()
            .chain(doors.iter())
            .any(|o| polygon_distance(o, &poly) < 0.05)
        {
            continue;
        }
        obstacles.push(poly);
        placed += 1;
    }
    // Moving discs aimed at the start-goal line.
    let v_op = planner.operating_speed_mps;
    let (dx, dy) = (goal[0] - start[0], goal[1] - start[1]);
    let dist = dx.hypot(dy);
    let dir = [dx / dist, dy / dist];
    let mut dynamic = Vec::new();
    for _ in 0..count(&mut rng, class.dynamic_obstacles) {
        let mut chosen = None;
        for attempt in 0..30 {
            let lambda = rng.random_range(0.2..=0.8);
            let p = [start[0] + lambda * dx, start[1] + lambda * dy];
            // arrival at about the operating speed, with some slack for detours
            let arrival = 1.15 * lambda * dist / v_op;
            let speed = uniform(&mut rng, class.dynamic_speed_mps);
            let radius = uniform(&mut rng, class.dynamic_radius_m);
            let turn = rng.random_range(PI / 4.0..=3.0 * PI / 4.0)
                * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let (s, c) = turn.sin_cos();
            let v = [
                speed * (c * dir[0] - s * dir[1]),
                speed * (s * dir[0] + c * dir[1]),
            ];
            let p0 = [round6(p[0] - v[0] * arrival), round6(p[1] - v[1] * arrival)];
            let v = [round6(v[0]), round6(v[1])];
            let clear = keep + radius + planner.d_safe_dyn_m + 0.3;
            let away = (p0[0] - start[0]).hypot(p0[1] - start[1]) >= clear
                && (p0[0] - goal[0]).hypot(p0[1] - goal[1]) >= clear;
            let inside = p0[0] > 0.0 && p0[1] > 0.0 && p0[0] < side && p0[1] < side;
            if away && (inside || attempt == 29) {
                chosen = Some(DynamicObstacle {
                    position: p0,
                    velocity: v,
                    radius: round6(radius),
                    motion: ObstacleMotion::Linear,
                });
                break;
            }
        }
        dynamic.extend(chosen);
    }
    if class.follower {
        let radius = round6(0.5 * (class.dynamic_radius_m[0] + class.dynamic_radius_m[1]));
        let back = keep + radius + planner.d_safe_dyn_m + 0.3;
        let speed = class.follower_speed_fraction * v_op;
        dynamic.push(DynamicObstacle {
            position: [
                round6(start[0] - back * dir[0]),
                round6(start[1] - back * dir[1]),
            ],
            velocity: [round6(speed * dir[0]), round6(speed * dir[1])],
            radius,
            motion: ObstacleMotion::Linear,
        });
    }
    let scenario = Scenario {
        name: format!("random_world_{seed}"),
        world: World::new([0.0, 0.0, side, side], obstacles),
        task: Task {
            start: [round6(start[0]), round6(start[1]), psi_start],
            goal: [round6(goal[0]), round6(goal[1]), psi_goal],
            goal_tolerance_m: 0.1,
        },
        dynamic_obstacles: dynamic,
        team,
        regions: Default::default(),
        planner,
        nmpc: Default::default(),
        sensing: Default::default(),
        random_seed: seed,
    };
    let yaml = scenario.to_yaml()?;
    let scenario = Scenario::from_yaml_str(&yaml, &format!("random world {seed}"))?;
    let certificate = certify(&scenario, class.certificate_grid_m)?;
    Ok(GeneratedWorld {
        seed,
        scenario,
        certificate,
    })
}

/// Clearance of every cell centre of a grid over the bounds: exact distance to the
/// nearest static obstacle polygon (0 inside one) or side of the bounds.
struct ClearanceGrid {
    origin: Point2,
    h: f64,
    nx: usize,
    ny: usize,
    clearance: Vec<f64>,
}

impl ClearanceGrid {
    fn new(bounds: [f64; 4], obstacles: &[Vec<Point2>], h: f64) -> Self {
        let nx = (((bounds[2] - bounds[0]) / h).ceil() as usize).max(1);
        let ny = (((bounds[3] - bounds[1]) / h).ceil() as usize).max(1);
        let origin = [bounds[0], bounds[1]];
        let boxes: Vec<[f64; 4]> = obstacles
            .iter()
            .map(|o| {
                o.iter().fold(
                    [
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ],
                    |b, v| {
                        [
                            b[0].min(v[0]),
                            b[1].min(v[1]),
                            b[2].max(v[0]),
                            b[3].max(v[1]),
                        ]
                    },
                )
            })
            .collect();
        let mut clearance = vec![0.0; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let p = [
                    origin[0] + (i as f64 + 0.5) * h,
                    origin[1] + (j as f64 + 0.5) * h,
                ];
                let mut c = (p[0] - bounds[0])
                    .min(bounds[2] - p[0])
                    .min(p[1] - bounds[1])
                    .min(bounds[3] - p[1])
                    .max(0.0);
                for (o, b) in obstacles.iter().zip(&boxes) {
                    // the box distance is a lower bound of the polygon distance
                    let bx = (b[0] - p[0]).max(p[0] - b[2]).max(0.0);
                    let by = (b[1] - p[1]).max(p[1] - b[3]).max(0.0);
                    if bx.hypot(by) < c {
                        c = c.min(point_polygon_distance(o, p));
                    }
                }
                clearance[j * nx + i] = c;
            }
        }
        ClearanceGrid {
            origin,
            h,
            nx,
            ny,
            clearance,
        }
    }

    fn cell_of(&self, p: Point2) -> usize {
        let i = (((p[0] - self.origin[0]) / self.h).floor().max(0.0) as usize).min(self.nx - 1);
        let j = (((p[1] - self.origin[1]) / self.h).floor().max(0.0) as usize).min(self.ny - 1);
        j * self.nx + i
    }

    fn centre(&self, k: usize) -> Point2 {
        let (i, j) = (k % self.nx, k / self.nx);
        [
            self.origin[0] + (i as f64 + 0.5) * self.h,
            self.origin[1] + (j as f64 + 0.5) * self.h,
        ]
    }

    /// The widest 8-connected path from cell `s` to cell `g`: its smallest clearance and
    /// its cells (maximum-bottleneck search, a Dijkstra on `max min`).
    fn widest_path(&self, s: usize, g: usize) -> (f64, Vec<usize>) {
        #[derive(PartialEq)]
        struct Item(f64, usize);
        impl Eq for Item {}
        impl PartialOrd for Item {
            fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Item {
            fn cmp(&self, o: &Self) -> Ordering {
                self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
            }
        }
        let m = self.clearance.len();
        let mut best = vec![f64::NEG_INFINITY; m];
        let mut parent = vec![usize::MAX; m];
        let mut done = vec![false; m];
        let mut heap = BinaryHeap::new();
        best[s] = self.clearance[s];
        heap.push(Item(best[s], s));
        while let Some(Item(b, u)) = heap.pop() {
            if done[u] {
                continue;
            }
            done[u] = true;
            if u == g {
                break;
            }
            let (i, j) = ((u % self.nx) as isize, (u / self.nx) as isize);
            for dj in -1..=1isize {
                for di in -1..=1isize {
                    let (ni, nj) = (i + di, j + dj);
                    if (di == 0 && dj == 0)
                        || ni < 0
                        || nj < 0
                        || ni >= self.nx as isize
                        || nj >= self.ny as isize
                    {
                        continue;
                    }
                    let v = nj as usize * self.nx + ni as usize;
                    let nb = b.min(self.clearance[v]);
                    if !done[v] && nb > best[v] {
                        best[v] = nb;
                        parent[v] = u;
                        heap.push(Item(nb, v));
                    }
                }
            }
        }
        let mut cells = vec![g];
        while let Some(&last) = cells.last() {
            if last == s || parent[last] == usize::MAX {
                break;
            }
            cells.push(parent[last]);
        }
        cells.reverse();
        (best[g], cells)
    }
}

/// The path certificate of `scenario` on a grid of cell size `grid_m` (see the module
/// docs): static obstacles and bounds only, for the scenario's team and `d_safe`.
pub fn certify(scenario: &Scenario, grid_m: f64) -> Result<PathCertificate, WorldError> {
    if !(grid_m.is_finite() && (0.005..=0.5).contains(&grid_m)) {
        return Err(bad(
            "certificate_grid_m",
            format!("must be within [0.005, 0.5] m, got {grid_m}"),
        ));
    }
    let model = FormationModel::new(&scenario.team)?;
    let d_safe = scenario.planner.d_safe_m;
    let disc = formation_disc_radius(&model, d_safe)?;
    let width = minimum_formation_width(&model, d_safe);
    let obstacles: Vec<Vec<Point2>> = scenario
        .obstacle_polygons()?
        .iter()
        .map(|p| p.vertices().to_vec())
        .collect();
    let grid = ClearanceGrid::new(scenario.world.bounds, &obstacles, grid_m);
    let diagonal = grid_m * std::f64::consts::SQRT_2;
    let start = [scenario.task.start[0], scenario.task.start[1]];
    let goal = [scenario.task.goal[0], scenario.task.goal[1]];
    let (bottleneck, cells) = grid.widest_path(grid.cell_of(start), grid.cell_of(goal));
    if bottleneck >= disc + diagonal {
        let mut path = vec![start];
        for (k, &c) in cells.iter().enumerate() {
            // keep only the corners of the cell chain
            if k > 0 && k + 1 < cells.len() {
                let (p, q) = (cells[k - 1] as isize, cells[k + 1] as isize);
                if c as isize - p == q - c as isize {
                    continue;
                }
            }
            path.push(grid.centre(c));
        }
        path.push(goal);
        return Ok(PathCertificate::Exists {
            disc_radius_m: disc,
            path,
        });
    }
    if bottleneck + diagonal < 0.5 * width {
        return Ok(PathCertificate::Blocked {
            gap_width_m: 2.0 * (bottleneck + diagonal),
            formation_width_m: width,
        });
    }
    Ok(PathCertificate::Unknown {
        gap_width_m: 2.0 * bottleneck.max(0.0),
        disc_radius_m: disc,
        formation_width_m: width,
    })
}

/// Length of a warehouse shelf along its row (m).
pub const SHELF_LENGTH_M: f64 = 4.0;
/// Depth of a warehouse shelf across its row (m).
pub const SHELF_DEPTH_M: f64 = 1.0;
/// Width of the aisles between shelf rows and of the cross aisles between the shelves of a
/// row (m).
pub const AISLE_M: f64 = 2.4;
/// Smallest width of the free strip along every wall of a warehouse hall (m).
pub const WALL_STRIP_M: f64 = 2.0;
/// Smallest hall side [`warehouse`] accepts (m): the wall strips and one shelf.
pub const WAREHOUSE_MIN_SIDE_M: f64 = 2.0 * WALL_STRIP_M + SHELF_LENGTH_M;
/// Largest hall side [`warehouse`] accepts (m).
pub const WAREHOUSE_MAX_SIDE_M: f64 = 1000.0;

/// A warehouse hall of `side_m` x `side_m` metres: shelves of [`SHELF_LENGTH_M`] x
/// [`SHELF_DEPTH_M`] in rows along x, [`AISLE_M`] aisles between the rows and cross aisles
/// of the same width between the shelves of a row, the pattern centred so that a free strip
/// at least [`WALL_STRIP_M`] wide runs along every wall. The object starts in the bottom-left
/// corner and goes to the top-right one (heading 0), the default five-robot team.
///
/// With `shuffle = Some(seed)` the pattern is randomized (reproducibly): every shelf slot
/// holds a shelf with probability 0.8, of a length drawn from `[2, 4]` m, at a random
/// place along its slot. The slots stay the same, so the aisles and the wall strips stay
/// free either way.
///
/// A path certainly exists: the wall strips are obstacle-free and [`WALL_STRIP_M`] wide, and
/// the formation's disc (the smallest disc about the object centre holding every circle
/// with `d_safe`, plus the route grid's margin) is narrower for the default team; the start
/// and goal lie in that strip, at its centre line in the corners. `Err` when `side_m` is not within
/// [`WAREHOUSE_MIN_SIDE_M`]..=[`WAREHOUSE_MAX_SIDE_M`].
pub fn warehouse(side_m: f64, shuffle: Option<u64>) -> Result<Scenario, WorldError> {
    if !(side_m.is_finite() && (WAREHOUSE_MIN_SIDE_M..=WAREHOUSE_MAX_SIDE_M).contains(&side_m)) {
        return Err(bad(
            "side_m",
            format!(
                "a warehouse side must be within [{WAREHOUSE_MIN_SIDE_M}, {WAREHOUSE_MAX_SIDE_M}] m, got {side_m}"
            ),
        ));
    }
    let usable = side_m - 2.0 * WALL_STRIP_M;
    let row_pitch = SHELF_DEPTH_M + AISLE_M;
    let column_pitch = SHELF_LENGTH_M + AISLE_M;
    let rows = ((usable + AISLE_M) / row_pitch).floor().max(0.0) as usize;
    let columns = ((usable + AISLE_M) / column_pitch).floor().max(0.0) as usize;
    // the pattern's extent, centred in the hall
    let width = columns as f64 * column_pitch - AISLE_M;
    let height = rows as f64 * row_pitch - AISLE_M;
    let x0 = 0.5 * (side_m - width);
    let y0 = 0.5 * (side_m - height);
    let mut rng = shuffle.map(ChaCha8Rng::seed_from_u64);
    let mut obstacles = Vec::with_capacity(rows * columns);
    for r in 0..rows {
        for c in 0..columns {
            let (mut xa, mut xb) = (
                x0 + c as f64 * column_pitch,
                x0 + c as f64 * column_pitch + SHELF_LENGTH_M,
            );
            if let Some(rng) = rng.as_mut() {
                if !rng.random_bool(0.8) {
                    continue;
                }
                let length = uniform(rng, [2.0, SHELF_LENGTH_M]);
                let shift = uniform(rng, [0.0, SHELF_LENGTH_M - length]);
                xa += shift;
                xb = xa + length;
            }
            let ya = y0 + r as f64 * row_pitch;
            let yb = ya + SHELF_DEPTH_M;
            let (xa, xb, ya, yb) = (round6(xa), round6(xb), round6(ya), round6(yb));
            obstacles.push(vec![[xa, ya], [xb, ya], [xb, yb], [xa, yb]]);
        }
    }
    let corner = 0.5 * WALL_STRIP_M;
    let name = match shuffle {
        Some(seed) => format!("warehouse_{side_m}m_shuffled_{seed}"),
        None => format!("warehouse_{side_m}m"),
    };
    let scenario = Scenario {
        name,
        world: World::new([0.0, 0.0, side_m, side_m], obstacles),
        task: Task {
            start: [corner, corner, 0.0],
            goal: [round6(side_m - corner), round6(side_m - corner), 0.0],
            goal_tolerance_m: 0.1,
        },
        dynamic_obstacles: Vec::new(),
        team: TeamConfig::default(),
        regions: Default::default(),
        planner: Default::default(),
        nmpc: Default::default(),
        sensing: Default::default(),
        random_seed: shuffle.unwrap_or(7),
    };
    let yaml = scenario.to_yaml()?;
    Ok(Scenario::from_yaml_str(&yaml, "warehouse")?)
}
