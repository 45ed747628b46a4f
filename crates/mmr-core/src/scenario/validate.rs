//! Semantic checks of a parsed scenario: every numeric field within a documented physical
//! range ([`Range`]), the fields consistent with each other, the geometry usable.
//!
//! The ranges are the table of `scenarios/README.md`; each one is justified in a phrase in
//! its constant's doc comment. Sizes that decide allocations (horizon steps, sample
//! counts, reference and simulation steps) are bounded here, before anything is built.

use super::{Scenario, ScenarioError};

/// The closed range `[min, max]` (in `unit`) a numeric field must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// Unit as written in messages (`m`, `s`, `m/s`, `` for pure numbers).
    pub unit: &'static str,
    /// Why the range is what it is, in one phrase.
    pub why: &'static str,
}

impl Range {
    /// Checks `value` of `field`: finite, not subnormal (a non-zero value below
    /// `2.2e-308` is an accident, not a setting) and within `[min, max]`.
    pub fn check(&self, field: &str, value: f64) -> Result<(), ScenarioError> {
        let normal = value == 0.0 || value.is_normal();
        if value.is_finite() && normal && value >= self.min && value <= self.max {
            return Ok(());
        }
        Err(ScenarioError::InvalidValue {
            field: field.to_string(),
            message: format!("{} is out of range: {}", show(value), self.describe()),
        })
    }

    /// `must be in [min, max] unit (why)`.
    pub fn describe(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "must be in [{}, {}]{unit} ({})",
            show(self.min),
            show(self.max),
            self.why
        )
    }
}

/// The closed range `[min, max]` a count (a whole number) must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CountRange {
    /// Smallest accepted value.
    pub min: usize,
    /// Largest accepted value.
    pub max: usize,
    /// Why the range is what it is, in one phrase.
    pub why: &'static str,
}

impl CountRange {
    /// Checks `value` of `field`.
    pub fn check(&self, field: &str, value: usize) -> Result<(), ScenarioError> {
        if (self.min..=self.max).contains(&value) {
            return Ok(());
        }
        Err(ScenarioError::InvalidValue {
            field: field.to_string(),
            message: format!("{} is out of range: {}", value, self.describe()),
        })
    }

    /// `must be in [min, max] (why)`.
    pub fn describe(&self) -> String {
        format!(
            "must be a whole number in [{}, {}] ({})",
            self.min, self.max, self.why
        )
    }
}

/// World coordinates (m): a site of 10 km around the origin.
pub const COORDINATE: Range = Range {
    min: -1e4,
    max: 1e4,
    unit: "m",
    why: "a site of 10 km around the origin",
};
/// Positions of obstacle estimates given to the online planner (m): finite, and within
/// 10,000 km (where a double still resolves millimetres); an obstacle moving for a day
/// at the largest speed stays inside.
pub const ESTIMATE_COORDINATE: Range = Range {
    min: -1e7,
    max: 1e7,
    unit: "m",
    why: "within 10,000 km, where a double still resolves millimetres",
};
/// Width and height of `world.bounds` (m): a room of 10 cm to a site of 1 km.
pub const WORLD_EXTENT: Range = Range {
    min: 0.1,
    max: 1e3,
    unit: "m",
    why: "from a 10 cm model to a 1 km site",
};
/// Area of a static obstacle (m^2): below a square millimetre a polygon is a point.
pub const OBSTACLE_AREA: Range = Range {
    min: 1e-6,
    max: 1e6,
    unit: "m^2",
    why: "from a square millimetre to the largest world",
};
/// `world.obstacles` count: every obstacle is a row of every IRIS iteration.
pub const OBSTACLE_COUNT: CountRange = CountRange {
    min: 0,
    max: 10_000,
    why: "every obstacle enters every region inflation",
};
/// Vertices per static obstacle.
pub const OBSTACLE_VERTICES: CountRange = CountRange {
    min: 3,
    max: 1_000,
    why: "a convex polygon; more vertices are a circle's approximation finer than any sensor",
};
/// `world.map_tolerance_cells` (cells): how far a map outline may move out into free
/// cells when simplified.
pub const MAP_TOLERANCE: Range = Range {
    min: 0.0,
    max: 10.0,
    unit: "cells",
    why: "up to ten cells; beyond, doorways of a 5 cm map would close",
};
/// Convex obstacles of a map and the listed obstacles together: each is a row of every
/// region inflation.
pub const PIECE_COUNT: CountRange = CountRange {
    min: 0,
    max: 20_000,
    why: "every convex obstacle enters every region inflation",
};
/// Object headings (rad): any finite angle, wrapped to `(-pi, pi]` at load.
pub const HEADING: Range = Range {
    min: -1e9,
    max: 1e9,
    unit: "rad",
    why: "wrapped to (-pi, pi]; beyond 1e9 rad a float has no digit left for the angle",
};
/// `task.goal_tolerance_m` (m): a millimetre to a metre.
pub const GOAL_TOLERANCE: Range = Range {
    min: 1e-3,
    max: 1.0,
    unit: "m",
    why: "from a millimetre to about the object's size",
};
/// Dynamic obstacle count: each one adds a row per robot and step to every horizon.
pub const DYNAMIC_COUNT: CountRange = CountRange {
    min: 0,
    max: 64,
    why: "each obstacle adds a row per robot and horizon step",
};
/// Dynamic obstacle radius (m): a 1 cm pole to a 5 m vehicle.
pub const DYNAMIC_RADIUS: Range = Range {
    min: 0.01,
    max: 5.0,
    unit: "m",
    why: "from a 1 cm pole to a 5 m vehicle",
};
/// Dynamic obstacle velocity components (m/s): a running person or a fast vehicle indoors.
pub const DYNAMIC_SPEED: Range = Range {
    min: -10.0,
    max: 10.0,
    unit: "m/s",
    why: "a sprinting person or a vehicle indoors",
};
/// Turn rate of a circular motion (rad/s): one turn in 0.6 s at most.
pub const TURN_RATE: Range = Range {
    min: -10.0,
    max: 10.0,
    unit: "rad/s",
    why: "a full turn in 0.6 s at most",
};
/// `regions.max_extent_m` (m): from a metre to a kilometre.
pub const REGION_EXTENT: Range = Range {
    min: 1.0,
    max: 1000.0,
    unit: "m",
    why: "a region from a metre to a kilometre across",
};
/// `regions.coverage_target`: a fraction of the free area.
pub const COVERAGE_TARGET: Range = Range {
    min: 1e-3,
    max: 1.0,
    unit: "",
    why: "a fraction of the free area",
};
/// `regions.max_random_seeds`: each seed is one IRIS inflation (a few ms).
pub const RANDOM_SEEDS: CountRange = CountRange {
    min: 0,
    max: 10_000,
    why: "each seed is one region inflation of a few ms",
};
/// `regions.coverage_samples`: each sample is tested against every region.
pub const COVERAGE_SAMPLES: CountRange = CountRange {
    min: 16,
    max: 1_000_000,
    why: "each sample is tested against every region",
};
/// `regions.iris.max_iterations`: IRIS converges in a handful.
pub const IRIS_ITERATIONS: CountRange = CountRange {
    min: 1,
    max: 100,
    why: "IRIS converges in a handful of iterations",
};
/// `regions.iris.relative_area_tolerance`: a relative change.
pub const IRIS_TOLERANCE: Range = Range {
    min: 1e-6,
    max: 1.0,
    unit: "",
    why: "a relative area change",
};
/// `regions.iris.initial_radius_m` (m): a micrometre to a metre.
pub const IRIS_RADIUS: Range = Range {
    min: 1e-6,
    max: 1.0,
    unit: "m",
    why: "the seed circle, from a micrometre to a metre",
};
/// `planner.d_safe_m` (m): up to a metre of static clearance.
pub const D_SAFE: Range = Range {
    min: 0.0,
    max: 1.0,
    unit: "m",
    why: "a static clearance of up to a metre",
};
/// `planner.d_safe_dyn_m` (m): up to two metres of dynamic clearance.
pub const D_SAFE_DYN: Range = Range {
    min: 0.0,
    max: 2.0,
    unit: "m",
    why: "a dynamic clearance of up to two metres",
};
/// `planner.operating_speed_mps` (m/s): a crawl of 1 cm/s to a brisk walk.
pub const OPERATING_SPEED: Range = Range {
    min: 0.01,
    max: 2.0,
    unit: "m/s",
    why: "from 1 cm/s to a brisk walk for a carried object",
};
/// `planner.step_s` (s): a control period of 10 ms to 2 s.
pub const STEP: Range = Range {
    min: 0.01,
    max: 2.0,
    unit: "s",
    why: "a control period from 10 ms to 2 s",
};
/// Reference steps to cross the world: the world diagonal at `v_op`, in steps of `Tc`.
pub const CROSSING_STEPS: f64 = 1e5;
/// `nmpc.horizon_s` (s): up to a minute of prediction.
pub const HORIZON: Range = Range {
    min: 0.01,
    max: 60.0,
    unit: "s",
    why: "up to a minute of prediction",
};
/// `N_h = Th / Tc`: the horizon problem's size (and a solve's time) grows with it.
pub const HORIZON_STEPS: CountRange = CountRange {
    min: 1,
    max: 400,
    why: "the horizon problem grows with N_h; the paper uses 24",
};
/// `nmpc.execution_s` (s): at most the horizon.
pub const EXECUTION: Range = Range {
    min: 0.01,
    max: 60.0,
    unit: "s",
    why: "at most the horizon",
};
/// NMPC weights: beyond `1e6` the cost's scale leaves too few digits for the constraints.
pub const WEIGHT: Range = Range {
    min: 0.0,
    max: 1e6,
    unit: "",
    why: "beyond 1e6 the cost leaves a double too few digits for the constraints",
};
/// `nmpc.sensing_range_m` (m): up to the largest site.
pub const SENSING_RANGE: Range = Range {
    min: 0.01,
    max: 1e4,
    unit: "m",
    why: "from 1 cm to the largest site",
};
/// `nmpc.tol_kkt`: a relative KKT error a double can reach.
pub const TOL_KKT: Range = Range {
    min: 1e-10,
    max: 1.0,
    unit: "",
    why: "a scaled KKT error a double can reach",
};
/// `nmpc.qp_tolerance`: at least one correct digit, at most what a double resolves.
pub const QP_TOLERANCE: Range = Range {
    min: 1e-10,
    max: 0.1,
    unit: "",
    why: "at least one correct digit of a QP step, at most what a double resolves",
};
/// `nmpc.rti_feasibility_tolerance` (m or m^2): a nanometre to a metre.
pub const RTI_FEASIBILITY: Range = Range {
    min: 1e-9,
    max: 1.0,
    unit: "m",
    why: "a constraint violation from a nanometre to a metre",
};
/// `nmpc.rti_backoff_m` (m): at most half a metre of tightening.
pub const RTI_BACKOFF: Range = Range {
    min: 0.0,
    max: 0.5,
    unit: "m",
    why: "a tightening of the clearances of up to half a metre",
};
/// Iteration caps of a horizon solve.
pub const ITERATIONS: CountRange = CountRange {
    min: 1,
    max: 1_000,
    why: "a horizon solve converges in tens of iterations",
};
/// `nmpc.qp_solves_per_iteration`.
pub const QP_SOLVES: CountRange = CountRange {
    min: 1,
    max: 100,
    why: "elastic steps need a few QPs each",
};
/// `nmpc.time_limit_s` (s): up to a day.
pub const TIME_LIMIT: Range = Range {
    min: 0.01,
    max: 86_400.0,
    unit: "s",
    why: "up to a day",
};
/// `world.appearing_obstacles[].t` (s): within a run's longest time limit.
pub const APPEAR_TIME: Range = Range {
    min: 0.0,
    max: 86_400.0,
    unit: "s",
    why: "within the longest run, a day",
};
/// Simulation steps `time_limit_s / Tc`: every step is recorded.
pub const SIMULATION_STEPS: f64 = 1e5;
/// `nmpc.collision_substeps`.
pub const COLLISION_SUBSTEPS: CountRange = CountRange {
    min: 1,
    max: 100,
    why: "real-shape checks per Tc",
};
/// `nmpc.max_failed_horizons`.
pub const FAILED_HORIZONS: CountRange = CountRange {
    min: 1,
    max: 1_000,
    why: "consecutive failed horizons before the run stops",
};

/// `sensing.noise_m` (m): up to 10 cm, a team localised far worse than by lidar.
pub const SENSING_NOISE_M: Range = Range {
    min: 0.0,
    max: 0.1,
    unit: "m",
    why: "up to 10 cm, far worse than a lidar-localised team",
};
/// `sensing.noise_rad` (rad): up to 0.1 rad (about 6 degrees).
pub const SENSING_NOISE_RAD: Range = Range {
    min: 0.0,
    max: 0.1,
    unit: "rad",
    why: "up to 0.1 rad, about 6 degrees",
};
/// `sensing.delay_s` (s): the delays the estimator tells apart, 0 to 0.3 s.
pub const SENSING_DELAY: Range = Range {
    min: 0.0,
    max: 0.3,
    unit: "s",
    why: "the estimator's delay hypotheses span 0 to 0.3 s in 10 ms steps",
};

pub use crate::formation::error::show;

fn check_each(field: &str, range: &Range, values: &[f64]) -> Result<(), ScenarioError> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| range.check(&format!("{field}[{i}]"), v))
}

impl Scenario {
    /// Checks every field; the first problem found is returned, naming its field, its
    /// value and its range.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let b = self.world.bounds;
        check_each("world.bounds", &COORDINATE, &b)?;
        if b[2] <= b[0] || b[3] <= b[1] {
            return Err(ScenarioError::InvalidValue {
                field: "world.bounds".into(),
                message: format!(
                    "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin, got [{}]",
                    b.map(show).join(", ")
                ),
            });
        }
        WORLD_EXTENT
            .check("world.bounds (width, xmax - xmin)", b[2] - b[0])
            .map_err(|e| rename(e, "world.bounds"))?;
        WORLD_EXTENT
            .check("world.bounds (height, ymax - ymin)", b[3] - b[1])
            .map_err(|e| rename(e, "world.bounds"))?;
        OBSTACLE_COUNT.check("world.obstacles", self.world.obstacles.len())?;
        let set = self.static_obstacles()?;
        for (i, o) in self.world.obstacles.iter().enumerate() {
            OBSTACLE_VERTICES.check(&format!("world.obstacles[{i}]"), o.len())?;
        }
        for (i, ring) in self.world.obstacles.iter().enumerate() {
            // a convex obstacle is checked as stored (collinear vertices dropped), a
            // non-convex one as written
            let convex = set
                .listed_convex
                .get(i)
                .copied()
                .unwrap_or(false)
                .then(|| set.groups.iter().position(|&g| g == i))
                .flatten()
                .map(|k| &set.pieces[k]);
            let (vertices, area) = match convex {
                Some(p) => (p.vertices(), p.area()),
                None => (
                    ring.as_slice(),
                    crate::geometry::polygon::signed_area(ring).abs(),
                ),
            };
            for (k, v) in vertices.iter().enumerate() {
                let tol = 1e-9 * (b[2] - b[0]).max(b[3] - b[1]);
                if v[0] < b[0] - tol || v[0] > b[2] + tol || v[1] < b[1] - tol || v[1] > b[3] + tol
                {
                    return Err(ScenarioError::InvalidValue {
                        field: format!("world.obstacles[{i}]"),
                        message: format!(
                            "vertex {k} = [{}, {}] lies outside world.bounds {b:?}",
                            v[0], v[1]
                        ),
                    });
                }
            }
            if !(OBSTACLE_AREA.min..=OBSTACLE_AREA.max).contains(&area) {
                return Err(ScenarioError::InvalidValue {
                    field: format!("world.obstacles[{i}]"),
                    message: format!(
                        "area {:e} m^2 is out of range: {}",
                        area,
                        OBSTACLE_AREA.describe()
                    ),
                });
            }
        }
        OBSTACLE_COUNT.check(
            "world.appearing_obstacles",
            self.world.appearing_obstacles.len(),
        )?;
        for (i, a) in self.world.appearing_obstacles.iter().enumerate() {
            APPEAR_TIME.check(&format!("world.appearing_obstacles[{i}].t"), a.t)?;
            check_convex_obstacle(
                &format!("world.appearing_obstacles[{i}].vertices"),
                &a.vertices,
                b,
            )?;
        }
        if self.world.occupancy_map.is_some() || self.world.map_outline.is_some() {
            MAP_TOLERANCE.check("world.map_tolerance_cells", self.world.map_tolerance_cells)?;
            PIECE_COUNT
                .check("world.occupancy_map (convex obstacles)", set.pieces.len())
                .map_err(|e| rename(e, "world.occupancy_map"))?;
        }
        for (field, pose) in [
            ("task.start", self.task.start),
            ("task.goal", self.task.goal),
        ] {
            check_each(field, &COORDINATE, &pose[..2])?;
            HEADING.check(&format!("{field}[2]"), pose[2])?;
            check_free(field, [pose[0], pose[1]], b, &set)?;
        }
        GOAL_TOLERANCE.check("task.goal_tolerance_m", self.task.goal_tolerance_m)?;
        DYNAMIC_COUNT.check("dynamic_obstacles", self.dynamic_obstacles.len())?;
        for (i, d) in self.dynamic_obstacles.iter().enumerate() {
            check_each(
                &format!("dynamic_obstacles[{i}].position"),
                &COORDINATE,
                &d.position,
            )?;
            check_each(
                &format!("dynamic_obstacles[{i}].velocity"),
                &DYNAMIC_SPEED,
                &d.velocity,
            )?;
            DYNAMIC_RADIUS.check(&format!("dynamic_obstacles[{i}].radius"), d.radius)?;
            if let super::ObstacleMotion::Circular { angular_rate_radps } = d.motion {
                TURN_RATE.check(
                    &format!("dynamic_obstacles[{i}].motion.angular_rate_radps"),
                    angular_rate_radps,
                )?;
            }
        }
        // the team's own ranges, then the self-collision limits it must leave (a team that
        // cannot exist is bad input, not a planning failure)
        self.team
            .validate()
            .map_err(|source| ScenarioError::Team { source })?;
        crate::formation::FormationModel::new(&self.team)
            .map_err(|source| ScenarioError::Team { source })?;
        let r = &self.regions;
        COVERAGE_TARGET.check("regions.coverage_target", r.coverage_target)?;
        RANDOM_SEEDS.check("regions.max_random_seeds", r.max_random_seeds)?;
        COVERAGE_SAMPLES.check("regions.coverage_samples", r.coverage_samples)?;
        REGION_EXTENT.check("regions.max_extent_m", r.max_extent_m)?;
        IRIS_ITERATIONS.check("regions.iris.max_iterations", r.iris.max_iterations)?;
        IRIS_TOLERANCE.check(
            "regions.iris.relative_area_tolerance",
            r.iris.relative_area_tolerance,
        )?;
        IRIS_RADIUS.check("regions.iris.initial_radius_m", r.iris.initial_radius_m)?;
        let p = &self.planner;
        D_SAFE.check("planner.d_safe_m", p.d_safe_m)?;
        D_SAFE_DYN.check("planner.d_safe_dyn_m", p.d_safe_dyn_m)?;
        OPERATING_SPEED.check("planner.operating_speed_mps", p.operating_speed_mps)?;
        STEP.check("planner.step_s", p.step_s)?;
        let diagonal = (b[2] - b[0]).hypot(b[3] - b[1]);
        let crossing = diagonal / (p.operating_speed_mps * p.step_s);
        if crossing > CROSSING_STEPS {
            return Err(ScenarioError::InvalidValue {
                field: "planner.step_s".into(),
                message: format!(
                    "{} s is too short for this world and speed: crossing its {diagonal:.1} m diagonal at planner.operating_speed_mps = {} takes {crossing:.0} steps, at most {CROSSING_STEPS:.0} (every step of the reference is stored)",
                    p.step_s, p.operating_speed_mps
                ),
            });
        }
        self.nmpc.validate(p.step_s)?;
        self.sensing.validate()?;
        Ok(())
    }
}

/// Checks a static obstacle that must be convex (an appearing one): its vertex count, a
/// convex polygon of finite vertices inside `bounds` with its area in range. Errors name
/// `field`.
pub fn check_convex_obstacle(
    field: &str,
    vertices: &[crate::geometry::Point2],
    bounds: [f64; 4],
) -> Result<crate::geometry::ConvexPolygon, ScenarioError> {
    OBSTACLE_VERTICES.check(field, vertices.len())?;
    let polygon =
        crate::geometry::ConvexPolygon::new(vertices).map_err(|e| ScenarioError::InvalidValue {
            field: field.to_string(),
            message: format!("must be a convex polygon: {e}"),
        })?;
    let b = bounds;
    let tol = 1e-9 * (b[2] - b[0]).max(b[3] - b[1]);
    for (k, v) in vertices.iter().enumerate() {
        if v[0] < b[0] - tol || v[0] > b[2] + tol || v[1] < b[1] - tol || v[1] > b[3] + tol {
            return Err(ScenarioError::InvalidValue {
                field: field.to_string(),
                message: format!(
                    "vertex {k} = [{}, {}] lies outside world.bounds {b:?}",
                    v[0], v[1]
                ),
            });
        }
    }
    if !(OBSTACLE_AREA.min..=OBSTACLE_AREA.max).contains(&polygon.area()) {
        return Err(ScenarioError::InvalidValue {
            field: field.to_string(),
            message: format!(
                "area {:e} m^2 is out of range: {}",
                polygon.area(),
                OBSTACLE_AREA.describe()
            ),
        });
    }
    Ok(polygon)
}

/// The same error reported for `field` (a range check of a derived quantity).
fn rename(e: ScenarioError, field: &str) -> ScenarioError {
    match e {
        ScenarioError::InvalidValue {
            field: derived,
            message,
        } => {
            let what = derived
                .split_once(" (")
                .map(|(_, w)| w.trim_end_matches(')'))
                .unwrap_or("");
            ScenarioError::InvalidValue {
                field: field.to_string(),
                message: format!("{what}: {message}"),
            }
        }
        other => other,
    }
}

/// `, in cell (column C, row R from the top)` for a point in a blocked map cell.
fn cell_text(set: &super::StaticObstacles, source: &super::ObstacleSource, p: [f64; 2]) -> String {
    match (source, &set.map) {
        (super::ObstacleSource::Map { .. }, Some(map)) => match map.cell_of(p) {
            Some((c, r)) => format!(", in cell (column {c}, row {r} from the top)"),
            None => String::new(),
        },
        _ => String::new(),
    }
}

fn check_free(
    field: &str,
    p: [f64; 2],
    b: [f64; 4],
    set: &super::StaticObstacles,
) -> Result<(), ScenarioError> {
    if p[0] <= b[0] || p[0] >= b[2] || p[1] <= b[1] || p[1] >= b[3] {
        return Err(ScenarioError::NotInFreeSpace {
            field: field.into(),
            message: format!(
                "[{}, {}] is outside world.bounds {b:?}",
                show(p[0]),
                show(p[1])
            ),
        });
    }
    for (o, source) in set.pieces.iter().zip(&set.sources) {
        if o.contains(p, 0.0) {
            return Err(ScenarioError::NotInFreeSpace {
                field: field.into(),
                message: format!(
                    "[{}, {}] lies inside {}{}",
                    p[0],
                    p[1],
                    source.describe(),
                    cell_text(set, source, p)
                ),
            });
        }
    }
    Ok(())
}
