//! Scenario files: the world (bounds, static convex obstacles), the task (start and goal
//! poses of the object), dynamic obstacles, and every planner setting, with defaults equal
//! to the paper's simulation setup ("Simulation Setup" section).
//!
//! A scenario is read from YAML ([`Scenario::from_yaml_str`], [`Scenario::from_file`]);
//! unknown fields are rejected, parse errors name the field path with line and column, and
//! [`Scenario::validate`] rejects geometric nonsense (non-convex obstacles, obstacles outside
//! the bounds, a start inside an obstacle, NaN, negative radii) with a [`ScenarioError`]
//! naming the field. The field reference is `scenarios/README.md`.

mod error;
mod locate;
mod nmpc_settings;
pub mod obstacles;
mod sensing;
mod settings;
pub mod validate;

pub use error::ScenarioError;
pub use nmpc_settings::{NmpcMode, NmpcNlpSolver, NmpcQpSolver, NmpcSettings};
pub use obstacles::{ConvexObstacle, NonConvex, ObstacleSource, StaticObstacles, UnknownCells};
pub use sensing::SensingSettings;
pub use settings::{IrisSettings, PlannerAlgorithm, PlannerSettings, RegionSettings};

use crate::formation::TeamConfig;
use crate::geometry::{ConvexPolygon, Point2};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A full scenario: what the user wrote plus every default filled in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A free-form name shown in reports.
    #[serde(default)]
    pub name: String,
    /// The static environment.
    pub world: World,
    /// Start and goal of the carried object.
    pub task: Task,
    /// Moving obstacles (may be empty).
    #[serde(default)]
    pub dynamic_obstacles: Vec<DynamicObstacle>,
    /// The robots and the carried object (default: the paper's five MMRs around a pentagon).
    #[serde(default)]
    pub team: TeamConfig,
    /// Free-space decomposition settings (Algorithms 1 and 2, IRIS).
    #[serde(default)]
    pub regions: RegionSettings,
    /// Safety distances and operating speed shared by the planners.
    #[serde(default)]
    pub planner: PlannerSettings,
    /// Online planner (NMPC, Eqn. lo) and receding-horizon simulation settings.
    #[serde(default)]
    pub nmpc: NmpcSettings,
    /// Measurement noise and command delay of the simulated robots (default: none, the
    /// ideal loop; omitted from the YAML when ideal).
    #[serde(default, skip_serializing_if = "SensingSettings::is_ideal")]
    pub sensing: SensingSettings,
    /// Seed of every random choice (random obstacle pick of Algorithm 2, random region
    /// seeds), so runs are reproducible.
    #[serde(default = "default_random_seed")]
    pub random_seed: u64,
}

fn default_random_seed() -> u64 {
    7
}

/// The bounded static world `W` with its obstacles `O` (section "Environment"): listed
/// polygons and an occupancy-grid map, both turned into convex obstacles
/// ([`Scenario::static_obstacles`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// `[xmin, ymin, xmax, ymax]` in metres.
    pub bounds: [f64; 4],
    /// Static obstacles, each a simple polygon as a list of `[x, y]` vertices in metres
    /// (either winding; convex or not, see [`World::non_convex`]).
    #[serde(default)]
    pub obstacles: Vec<Vec<Point2>>,
    /// What becomes of a non-convex listed obstacle: `split` (default) or `hull`.
    #[serde(default, skip_serializing_if = "NonConvex::is_default")]
    pub non_convex: NonConvex,
    /// A ROS `map_server` YAML file (path relative to the scenario file), read when the
    /// scenario is loaded into [`World::map_outline`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occupancy_map: Option<String>,
    /// What the map's unknown cells are: `occupied` (default) or `free`.
    #[serde(default, skip_serializing_if = "UnknownCells::is_default")]
    pub map_unknown: UnknownCells,
    /// How far (in cells, `[0, 10]`) the map's outlines may be moved out into free cells
    /// when simplified; default one cell.
    #[serde(
        default = "default_map_tolerance",
        skip_serializing_if = "is_default_map_tolerance"
    )]
    pub map_tolerance_cells: f64,
    /// The outlines of the map's blocked cells (m), filled in when the scenario is loaded
    /// and written out with it, so an output file holds the map it was planned in. Given
    /// with `occupancy_map`, the file is not read again.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub map_outline: Option<crate::occupancy::MapOutline>,
    /// Static convex obstacles that appear during a run (a pallet dropped in an aisle, seen
    /// by the sensors at time `t`): not in `obstacles`, unknown to the offline plan; the
    /// simulation adds each one to the world at the first replanning instant at or after
    /// its `t`, recomputes the free regions and plans anew from where the team is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub appearing_obstacles: Vec<AppearingObstacle>,
}

/// A static convex obstacle that appears at time `t` (see [`World::appearing_obstacles`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AppearingObstacle {
    /// When it appears (s, from the start of the run).
    pub t: f64,
    /// A convex polygon as a list of `[x, y]` vertices (m, either winding).
    pub vertices: Vec<Point2>,
}

fn default_map_tolerance() -> f64 {
    1.0
}

fn is_default_map_tolerance(v: &f64) -> bool {
    *v == default_map_tolerance()
}

impl World {
    /// A world of `bounds` (m) with the convex or simple `obstacles` (m) and every other
    /// field at its default.
    pub fn new(bounds: [f64; 4], obstacles: Vec<Vec<Point2>>) -> Self {
        World {
            bounds,
            obstacles,
            non_convex: NonConvex::default(),
            occupancy_map: None,
            map_unknown: UnknownCells::default(),
            map_tolerance_cells: default_map_tolerance(),
            map_outline: None,
            appearing_obstacles: Vec::new(),
        }
    }

    /// This world with `vertices` (a convex polygon, m) added to its static obstacles.
    pub fn with_obstacle(&self, vertices: &[Point2]) -> World {
        let mut world = self.clone();
        world.obstacles.push(vertices.to_vec());
        world
    }
}

/// What to transport where.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Start pose of the object's centre `[x, y, psi]` (metres, metres, radians).
    pub start: [f64; 3],
    /// Goal pose of the object's centre `[x, y, psi]` (metres, metres, radians).
    pub goal: [f64; 3],
    /// Distance of the object centre to the goal that counts as arrival (metres).
    #[serde(default = "default_goal_tolerance")]
    pub goal_tolerance_m: f64,
}

fn default_goal_tolerance() -> f64 {
    0.1
}

/// A circular moving obstacle (section "Dynamic Obstacle Avoidance").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicObstacle {
    /// Position at t = 0, `[x, y]` metres.
    pub position: Point2,
    /// Velocity at t = 0, `[vx, vy]` metres per second.
    pub velocity: Point2,
    /// Radius of the circle approximating its shape, metres (`r_dyn`).
    pub radius: f64,
    /// Its true motion (what the simulator moves it by; the NMPC only sees a
    /// constant-velocity estimate made at the start of each horizon). Default `linear`.
    #[serde(default)]
    pub motion: ObstacleMotion,
}

/// The true motion of a dynamic obstacle, `{type: linear}` or
/// `{type: circular, angular_rate_radps: w}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleMotion {
    /// Constant velocity: `p(t) = p0 + v0 t`.
    #[default]
    Linear,
    /// The velocity vector turns at a constant rate: `v(t) = R(w t) v0`. The paper's Case 2
    /// motion `v = [0.12 cos(0.02 t), -0.12 sin(0.02 t)]` is `v0 = [0.12, 0]`, `w = -0.02`.
    Circular {
        /// Turn rate `w` of the velocity vector (rad/s, counter-clockwise positive).
        angular_rate_radps: f64,
    },
}

impl DynamicObstacle {
    /// True position at time `t` (s).
    pub fn position_at(&self, t: f64) -> Point2 {
        let [px, py] = self.position;
        let [vx, vy] = self.velocity;
        match self.motion {
            ObstacleMotion::Circular {
                angular_rate_radps: w,
            } if w.abs() > 1e-12 => {
                // p0 + (1/w) [[sin wt, cos wt - 1], [1 - cos wt, sin wt]] v0
                let (s, c) = (w * t).sin_cos();
                [
                    px + (s * vx + (c - 1.0) * vy) / w,
                    py + ((1.0 - c) * vx + s * vy) / w,
                ]
            }
            _ => [px + vx * t, py + vy * t],
        }
    }

    /// True velocity at time `t` (s).
    pub fn velocity_at(&self, t: f64) -> Point2 {
        let [vx, vy] = self.velocity;
        match self.motion {
            ObstacleMotion::Circular {
                angular_rate_radps: w,
            } => {
                let (s, c) = (w * t).sin_cos();
                [c * vx - s * vy, s * vx + c * vy]
            }
            ObstacleMotion::Linear => self.velocity,
        }
    }
}

impl Scenario {
    /// Parses YAML text; `origin` names the source in error messages (a file name), and a
    /// relative `world.occupancy_map` is read from `origin`'s directory. The result is
    /// validated.
    pub fn from_yaml_str(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let de = serde_yaml_ng::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let (line, column) = inner
                .location()
                .map(|l| (l.line(), l.column()))
                .unwrap_or((0, 0));
            ScenarioError::Parse {
                origin: origin.to_string(),
                path,
                line,
                column,
                message: strip_location(&inner.to_string()),
            }
        })?;
        let mut scenario = scenario;
        let dir = Path::new(origin).parent().unwrap_or(Path::new(""));
        scenario
            .load_map(dir)
            .map_err(|e| e.located(origin, text))?;
        scenario.validate().map_err(|e| e.located(origin, text))?;
        scenario.wrap_headings();
        Ok(scenario)
    }

    /// Reads and parses a YAML scenario file (validated).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_yaml_str(&text, &path.display().to_string())
    }

    /// Wraps the start and goal headings to `(-pi, pi]` (the documented rule: a heading is
    /// an angle, `psi + 2 pi k` is the same pose). [`Self::from_yaml_str`] applies it after
    /// [`Self::validate`].
    pub fn wrap_headings(&mut self) {
        for pose in [&mut self.task.start, &mut self.task.goal] {
            pose[2] = crate::formation::arm::wrap_pi(pose[2]);
        }
    }

    /// This scenario with the convex polygon `vertices` (m) added to the static obstacles
    /// of its world ([`World::with_obstacle`]): an obstacle that appeared during a run. The
    /// polygon is checked as an appearing obstacle is (convex, inside the bounds, its area
    /// in range; errors name the field `vertices`); the rest is as validated before.
    pub fn with_obstacle(&self, vertices: &[Point2]) -> Result<Scenario, ScenarioError> {
        validate::check_convex_obstacle("vertices", vertices, self.world.bounds)?;
        validate::OBSTACLE_COUNT.check("world.obstacles", self.world.obstacles.len() + 1)?;
        let mut next = self.clone();
        next.world = self.world.with_obstacle(vertices);
        Ok(next)
    }

    /// The identity of what the free regions and a global plan are computed from: the
    /// world, the team, the region and planner settings and the random seed (not the task,
    /// the dynamic obstacles, the NMPC settings or the name, so a replanning from where the
    /// team is keeps its regions). [`crate::regions::FreeRegions`] and
    /// [`crate::global_plan::GlobalPlan`] carry it; the planners refuse objects of another
    /// scenario ([`ScenarioError::Mismatch`]). A 64-bit FNV-1a hash of their JSON form.
    pub fn world_key(&self) -> u64 {
        #[derive(Serialize)]
        struct Key<'a>(
            &'a World,
            &'a TeamConfig,
            &'a RegionSettings,
            &'a PlannerSettings,
            u64,
        );
        let bytes = serde_json::to_vec(&Key(
            &self.world,
            &self.team,
            &self.regions,
            &self.planner,
            self.random_seed,
        ))
        .unwrap_or_default();
        bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
    }

    /// Errors unless `key` (carried by `what`, `regions` or `plan`) is this scenario's
    /// [`Self::world_key`].
    pub fn check_key(&self, what: &str, key: u64) -> Result<(), ScenarioError> {
        let expected = self.world_key();
        if key == expected {
            Ok(())
        } else {
            Err(ScenarioError::Mismatch {
                what: what.to_string(),
                expected,
                found: key,
            })
        }
    }

    /// The JSON Schema (draft 2020-12) of a scenario file, derived from these types: the
    /// fields, their types and defaults (what editors check while a file is written; the
    /// ranges and the geometry are checked by [`Self::validate`] when it is loaded).
    pub fn json_schema() -> serde_json::Value {
        schemars::schema_for!(Scenario).to_value()
    }

    /// The scenario with every default filled in, as YAML.
    pub fn to_yaml(&self) -> Result<String, ScenarioError> {
        serde_yaml_ng::to_string(self).map_err(|e| ScenarioError::Serialize(e.to_string()))
    }

    /// The convex obstacles the planners use (counter-clockwise): the pieces of
    /// [`Self::static_obstacles`].
    pub fn obstacle_polygons(&self) -> Result<Vec<ConvexPolygon>, ScenarioError> {
        Ok(self.static_obstacles()?.pieces)
    }

    /// Reads `world.occupancy_map` (relative to `dir`) into `world.map_outline`, unless the
    /// outline is there already; a map error names the map file and the field.
    pub fn load_map(&mut self, dir: &Path) -> Result<(), ScenarioError> {
        let Some(file) = self.world.occupancy_map.clone() else {
            return Ok(());
        };
        if self.world.map_outline.is_some() {
            return Ok(());
        }
        validate::MAP_TOLERANCE
            .check("world.map_tolerance_cells", self.world.map_tolerance_cells)?;
        let grid = crate::occupancy::OccupancyGrid::from_yaml_file(&dir.join(&file))
            .map_err(|e| map_error(&e))?;
        self.set_grid(&grid, &file)
    }

    /// Sets `world.map_outline` from `grid` with this world's `map_unknown` and
    /// `map_tolerance_cells`; `source` names the map in the outline.
    pub fn set_grid(
        &mut self,
        grid: &crate::occupancy::OccupancyGrid,
        source: &str,
    ) -> Result<(), ScenarioError> {
        validate::MAP_TOLERANCE
            .check("world.map_tolerance_cells", self.world.map_tolerance_cells)?;
        let mut outline = grid
            .outline(
                self.world.map_unknown == UnknownCells::Occupied,
                self.world.map_tolerance_cells,
            )
            .map_err(|e| map_error(&e))?;
        outline.source = source.to_string();
        self.world.map_outline = Some(outline);
        Ok(())
    }
}

fn map_error(e: &crate::occupancy::MapError) -> ScenarioError {
    ScenarioError::InvalidValue {
        field: "world.occupancy_map".into(),
        message: e.to_string(),
    }
}

/// serde_yaml_ng appends " at line L column C" to messages; we report those separately.
/// Rust type names in its messages (`expected u64`) are said in the scenario's terms.
fn strip_location(message: &str) -> String {
    let message = match message.find(" at line ") {
        Some(i) => &message[..i],
        None => message,
    };
    plain_words(message)
}

/// `expected usize` -> `expected a whole number >= 0`, and so on for every Rust type name
/// serde may print.
pub fn plain_words(message: &str) -> String {
    const WORDS: [(&str, &str); 9] = [
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u8", "expected a whole number >= 0"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
        ("expected a sequence", "expected a list"),
        ("expected struct ", "expected a mapping "),
    ];
    let mut out = message.to_string();
    for (rust, plain) in WORDS {
        out = out.replace(rust, plain);
    }
    out
}
