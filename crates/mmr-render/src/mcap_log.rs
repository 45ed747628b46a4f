//! A run as an MCAP file for Foxglove (and any MCAP reader): the world, the free regions,
//! the plan and the reference once, then every step's formation, moving obstacles and
//! their constant-velocity prediction, the object and base poses, the safety margins and
//! every horizon solve, on their own topics and at their simulated times.
//!
//! Messages are JSON (`message_encoding: json`) with JSON Schemas generated from the types
//! below. The scene and pose topics use Foxglove's well-known schema names
//! (`foxglove.SceneUpdate`, `foxglove.PoseInFrame`, `foxglove.PosesInFrame`), whose field
//! names the types follow, so Foxglove's 3D panel draws them; the figures have schemas of
//! their own (`mmr.Margins`, `mmr.Horizon`) for its plot and table panels. All geometry
//! is in one frame, [`FRAME_ID`], in metres, at `z = 0`; log and publish times are the
//! simulated time from 0 (nanoseconds). No compression, so no C library is needed to
//! write or read the file.
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/mmr/world` | `foxglove.SceneUpdate` | one at t = 0: obstacles, regions, plan, reference |
//! | `/mmr/team` | `foxglove.SceneUpdate` | one per step: object, bases, arms, end effectors |
//! | `/mmr/dynamic_obstacles` | `foxglove.SceneUpdate` | one per step: circles and their predicted paths over the horizon |
//! | `/mmr/object_pose` | `foxglove.PoseInFrame` | one per step |
//! | `/mmr/base_poses` | `foxglove.PosesInFrame` | one per step, robot order |
//! | `/mmr/margins` | `mmr.Margins` | one per step |
//! | `/mmr/horizons` | `mmr.Horizon` | one per horizon solve |

use crate::analysis::Scene;
use crate::data::RunFile;
use crate::error::{RenderError, Result};
use mmr_core::geometry::Point2;
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, Write};
use std::path::Path;

/// The frame every message is in.
pub const FRAME_ID: &str = "map";

/// The topics written, in the order of the module's table.
pub const TOPICS: [&str; 7] = [
    "/mmr/world",
    "/mmr/team",
    "/mmr/dynamic_obstacles",
    "/mmr/object_pose",
    "/mmr/base_poses",
    "/mmr/margins",
    "/mmr/horizons",
];

/// A time since the start of the run (`foxglove` `time`).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Time {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds past `sec`.
    pub nsec: u32,
}

impl Time {
    fn of(t: f64) -> Self {
        let ns = nanos(t);
        Time {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A duration (`foxglove` `duration`); zero keeps an entity until it is replaced.
#[derive(Debug, Clone, Copy, Default, Serialize, JsonSchema)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`.
    pub nsec: u32,
}

/// A point or vector (m).
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Vector3 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// z (m).
    pub z: f64,
}

/// An orientation.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// A position and orientation.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Pose {
    /// Position (m).
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// The pose at `[x, y]` turned by `yaw` (rad) about z.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Self {
        Pose {
            position: Vector3 { x, y, z: 0.0 },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: (0.5 * yaw).sin(),
                w: (0.5 * yaw).cos(),
            },
        }
    }

    fn identity() -> Self {
        Pose::planar(0.0, 0.0, 0.0)
    }
}

/// An RGBA colour, each in `[0, 1]`.
#[derive(Debug, Clone, Copy, Serialize, JsonSchema)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha.
    pub a: f64,
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

/// A polyline (`foxglove.LinePrimitive`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct LinePrimitive {
    /// 0: strip, 1: closed loop, 2: separate segments (pairs of points).
    #[serde(rename = "type")]
    pub kind: u8,
    /// Pose of the points' frame.
    pub pose: Pose,
    /// Line width (m, or pixels when `scale_invariant`).
    pub thickness: f64,
    /// Whether `thickness` is in pixels.
    pub scale_invariant: bool,
    /// The points (m).
    pub points: Vec<Vector3>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours (unused: empty).
    pub colors: Vec<Color>,
    /// Point indices (unused: empty, every point in order).
    pub indices: Vec<u32>,
}

/// A cylinder (`foxglove.CylinderPrimitive`): the circles of moving obstacles.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct CylinderPrimitive {
    /// Centre.
    pub pose: Pose,
    /// Diameters in x and y, height in z (m).
    pub size: Vector3,
    /// Scale of the bottom face.
    pub bottom_scale: f64,
    /// Scale of the top face.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// A sphere (`foxglove.SpherePrimitive`): nodes and end effectors.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SpherePrimitive {
    /// Centre.
    pub pose: Pose,
    /// Diameters (m).
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// One entity of a scene (`foxglove.SceneEntity`); the primitive kinds mmr does not draw
/// are written as empty lists.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Time,
    /// Its frame ([`FRAME_ID`]).
    pub frame_id: String,
    /// Identifier: an entity replaces the earlier one of the same id on its topic.
    pub id: String,
    /// Zero: kept until replaced.
    pub lifetime: Duration,
    /// Whether it follows its frame.
    pub frame_locked: bool,
    /// Key-value pairs (unused: empty).
    pub metadata: Vec<serde_json::Value>,
    /// Arrows (unused: empty).
    pub arrows: Vec<serde_json::Value>,
    /// Cubes (unused: empty).
    pub cubes: Vec<serde_json::Value>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists (unused: empty).
    pub triangles: Vec<serde_json::Value>,
    /// Texts (unused: empty).
    pub texts: Vec<serde_json::Value>,
    /// Models (unused: empty).
    pub models: Vec<serde_json::Value>,
}

impl SceneEntity {
    fn new(t: f64, id: &str) -> Self {
        SceneEntity {
            timestamp: Time::of(t),
            frame_id: FRAME_ID.into(),
            id: id.into(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// Entities to show (`foxglove.SceneUpdate`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct SceneUpdate {
    /// Entities to remove (unused: empty; every entity is replaced by id).
    pub deletions: Vec<serde_json::Value>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// One pose with its time and frame (`foxglove.PoseInFrame`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PoseInFrame {
    /// Time.
    pub timestamp: Time,
    /// Frame ([`FRAME_ID`]).
    pub frame_id: String,
    /// The pose.
    pub pose: Pose,
}

/// Several poses with one time and frame (`foxglove.PosesInFrame`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct PosesInFrame {
    /// Time.
    pub timestamp: Time,
    /// Frame ([`FRAME_ID`]).
    pub frame_id: String,
    /// The poses.
    pub poses: Vec<Pose>,
}

/// One step's safety figures (`mmr.Margins`): the simulation's, as in run.json's steps and
/// summary, and the end effectors' grasp error, as in the grasp-error figure.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Margins {
    /// Simulated time (s).
    pub t_s: f64,
    /// Smallest real-shape distance to the static obstacles and bounds over the step (m);
    /// absent where the run does not give it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_margin_m: Option<f64>,
    /// The same to the moving obstacles (m); absent without any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_margin_m: Option<f64>,
    /// Max-norm of the grasp residual `g(X)` (m / rad); absent where the run does not give it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasp_residual: Option<f64>,
    /// Largest error of the end effectors' pairwise distances against the grasp (m).
    pub grasp_error_m: f64,
}

/// One NMPC horizon solve (`mmr.Horizon`), as in run.json's `horizons`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
pub struct Horizon {
    /// Time of the solve (s).
    pub t_s: f64,
    /// Wall time of the solve (s).
    pub solve_s: f64,
    /// Solver status.
    pub status: String,
    /// The method whose solve gave the plan.
    pub method: String,
    /// Factorisations of the solve.
    pub factorisations: u64,
}

fn nanos(t: f64) -> u64 {
    // simulated times are non-negative and far below u64's range in nanoseconds
    (t.max(0.0) * 1e9).round() as u64
}

fn point(p: Point2) -> Vector3 {
    Vector3 {
        x: p[0],
        y: p[1],
        z: 0.0,
    }
}

fn line(
    kind: u8,
    points: impl IntoIterator<Item = Point2>,
    thickness: f64,
    color: Color,
) -> LinePrimitive {
    LinePrimitive {
        kind,
        pose: Pose::identity(),
        thickness,
        scale_invariant: false,
        points: points.into_iter().map(point).collect(),
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

const LOOP: u8 = 1;
const STRIP: u8 = 0;
const SEGMENTS: u8 = 2;

fn sphere(p: Point2, diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Pose::planar(p[0], p[1], 0.0),
        size: Vector3 {
            x: diameter,
            y: diameter,
            z: diameter,
        },
        color,
    }
}

fn disc(c: [f64; 3], height: f64, color: Color) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Pose::planar(c[0], c[1], 0.0),
        size: Vector3 {
            x: 2.0 * c[2],
            y: 2.0 * c[2],
            z: height,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

/// The world at t = 0: obstacles, regions (those the path runs in stronger), the plan's
/// nodes and path, the reference.
fn world_update(scene: &Scene) -> SceneUpdate {
    let mut obstacles = SceneEntity::new(0.0, "static_obstacles");
    for o in scene.scenario.obstacle_polygons().unwrap_or_default() {
        obstacles.lines.push(line(
            LOOP,
            o.vertices().iter().copied(),
            0.04,
            rgba(0.2, 0.2, 0.2, 1.0),
        ));
    }
    let b = scene.scenario.world.bounds;
    obstacles.lines.push(line(
        LOOP,
        [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]],
        0.04,
        rgba(0.0, 0.0, 0.0, 1.0),
    ));
    let mut regions = SceneEntity::new(0.0, "free_regions");
    for (vertices, on_path) in &scene.regions {
        let color = if *on_path {
            rgba(0.1, 0.5, 0.9, 0.9)
        } else {
            rgba(0.1, 0.5, 0.9, 0.3)
        };
        regions
            .lines
            .push(line(LOOP, vertices.iter().copied(), 0.02, color));
    }
    let mut plan = SceneEntity::new(0.0, "global_plan");
    let nodes = &scene.plan.nodes;
    for n in nodes {
        plan.spheres.push(sphere(
            [n.object[0], n.object[1]],
            0.08,
            rgba(0.6, 0.6, 0.6, 0.8),
        ));
    }
    let path: Vec<Point2> = scene
        .plan
        .path
        .iter()
        .filter_map(|&k| nodes.get(k).map(|n| [n.object[0], n.object[1]]))
        .collect();
    plan.lines
        .push(line(STRIP, path, 0.03, rgba(0.9, 0.5, 0.1, 1.0)));
    let mut reference = SceneEntity::new(0.0, "reference");
    reference.lines.push(line(
        STRIP,
        scene.plan.reference.iter().map(|r| [r[1], r[2]]),
        0.03,
        rgba(0.1, 0.7, 0.2, 1.0),
    ));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![obstacles, regions, plan, reference],
    }
}

/// An MCAP writer of JSON messages on channels with generated JSON Schemas; `out` names
/// the file in errors.
struct Log<'a, W: Write + Seek> {
    writer: mcap::Writer<W>,
    sequence: u32,
    out: &'a Path,
}

impl<W: Write + Seek> Log<'_, W> {
    fn err(&self, e: impl std::fmt::Display) -> RenderError {
        RenderError::write(self.out, e)
    }

    /// A channel on `topic` whose messages are the JSON of `T`, its schema named `name`.
    fn channel<T: JsonSchema>(&mut self, topic: &str, name: &str) -> Result<u16> {
        let schema = serde_json::to_vec(&schemars::schema_for!(T)).map_err(|e| self.err(e))?;
        let id = self
            .writer
            .add_schema(name, "jsonschema", &schema)
            .map_err(|e| self.err(e))?;
        self.writer
            .add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(|e| self.err(e))
    }

    /// Writes `message` on `channel_id` at the simulated time `t` (s).
    fn put<T: Serialize>(&mut self, channel_id: u16, t: f64, message: &T) -> Result<()> {
        let data = serde_json::to_vec(message).map_err(|e| self.err(e))?;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: nanos(t),
            publish_time: nanos(t),
        };
        self.writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| self.err(e))
    }
}

/// Writes the run of `scene` (with the horizon solves of `run`) as MCAP to `sink`. `out`
/// names the file in errors.
pub fn write_run<W: Write + Seek>(scene: &Scene, run: &RunFile, sink: W, out: &Path) -> Result<W> {
    let writer = mcap::Writer::with_options(
        sink,
        mcap::WriteOptions::new()
            .profile("")
            .library(concat!("mmr ", env!("CARGO_PKG_VERSION")))
            .compression(None),
    )
    .map_err(|e| RenderError::write(out, e))?;
    let mut log = Log {
        writer,
        sequence: 0,
        out,
    };
    let world = log.channel::<SceneUpdate>(TOPICS[0], "foxglove.SceneUpdate")?;
    let team = log.channel::<SceneUpdate>(TOPICS[1], "foxglove.SceneUpdate")?;
    let dynamic = log.channel::<SceneUpdate>(TOPICS[2], "foxglove.SceneUpdate")?;
    let object_pose = log.channel::<PoseInFrame>(TOPICS[3], "foxglove.PoseInFrame")?;
    let base_poses = log.channel::<PosesInFrame>(TOPICS[4], "foxglove.PosesInFrame")?;
    let margins = log.channel::<Margins>(TOPICS[5], "mmr.Margins")?;
    let horizons = log.channel::<Horizon>(TOPICS[6], "mmr.Horizon")?;
    let t0 = scene.frames.first().map_or(0.0, |f| f.t);
    log.put(world, t0, &world_update(scene))?;
    let l = scene.model.layout();
    let n = scene.model.n_robots();
    for (k, frame) in scene.frames.iter().enumerate() {
        let t = frame.t;
        let step = run.steps.get(k);
        let mut formation = SceneEntity::new(t, "formation");
        let body = rgba(0.8, 0.2, 0.2, 1.0);
        formation.lines.push(line(
            LOOP,
            frame.object.iter().copied(),
            0.03,
            rgba(0.5, 0.3, 0.1, 1.0),
        ));
        for base in &frame.bases {
            formation
                .lines
                .push(line(LOOP, base.iter().copied(), 0.03, body));
        }
        formation.lines.push(line(
            SEGMENTS,
            frame.arms.iter().flat_map(|a| [a[0], a[1]]),
            0.03,
            rgba(0.3, 0.3, 0.8, 1.0),
        ));
        for &ee in &frame.ee {
            formation
                .spheres
                .push(sphere(ee, 0.06, rgba(0.3, 0.3, 0.8, 1.0)));
        }
        log.put(
            team,
            t,
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![formation],
            },
        )?;
        let mut moving = SceneEntity::new(t, "dynamic_obstacles");
        for &c in &frame.dynamic {
            moving
                .cylinders
                .push(disc(c, 0.5, rgba(0.9, 0.1, 0.1, 0.8)));
        }
        let mut predicted = SceneEntity::new(t, "predicted_obstacles");
        for k in 0..frame.dynamic.len() {
            let samples = 12;
            let points = (0..=samples).filter_map(|j| {
                let tau = scene.horizon_s * f64::from(j) / f64::from(samples);
                frame.predicted(tau).get(k).map(|c| [c[0], c[1]])
            });
            predicted
                .lines
                .push(line(STRIP, points, 0.02, rgba(0.9, 0.1, 0.1, 0.5)));
            if let Some(&end) = frame.predicted(scene.horizon_s).get(k) {
                predicted
                    .cylinders
                    .push(disc(end, 0.05, rgba(0.9, 0.1, 0.1, 0.25)));
            }
        }
        log.put(
            dynamic,
            t,
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![moving, predicted],
            },
        )?;
        let x = &frame.x;
        log.put(
            object_pose,
            t,
            &PoseInFrame {
                timestamp: Time::of(t),
                frame_id: FRAME_ID.into(),
                pose: Pose::planar(x[l.px()], x[l.py()], x[l.psi()]),
            },
        )?;
        log.put(
            base_poses,
            t,
            &PosesInFrame {
                timestamp: Time::of(t),
                frame_id: FRAME_ID.into(),
                poses: (0..n)
                    .map(|i| Pose::planar(x[l.x(i)], x[l.y(i)], x[l.phi(i)]))
                    .collect(),
            },
        )?;
        log.put(
            margins,
            t,
            &Margins {
                t_s: t,
                static_margin_m: step.and_then(|s| s.static_margin_m),
                dynamic_margin_m: step.and_then(|s| s.dynamic_margin_m),
                grasp_residual: step.and_then(|s| s.grasp_residual),
                grasp_error_m: frame.grasp_error(),
            },
        )?;
    }
    for h in &run.horizons {
        log.put(
            horizons,
            h.t,
            &Horizon {
                t_s: h.t,
                solve_s: h.solve_s,
                status: h.status.clone(),
                method: h.method.clone(),
                factorisations: h.factorisations,
            },
        )?;
    }
    let mut metadata = BTreeMap::new();
    metadata.insert("scenario".to_string(), scene.scenario.name.clone());
    metadata.insert(
        "outcome".to_string(),
        run.outcome
            .as_str()
            .map_or_else(|| run.outcome.to_string(), str::to_string),
    );
    log.writer
        .write_metadata(&mcap::records::Metadata {
            name: "mmr".into(),
            metadata,
        })
        .map_err(|e| log.err(e))?;
    log.writer.finish().map_err(|e| log.err(e))?;
    Ok(log.writer.into_inner())
}

/// The MCAP bytes of a parsed run (`origin` names it in errors).
pub fn run_bytes(run: &RunFile, origin: &Path) -> Result<Vec<u8>> {
    let scene = Scene::from_run(run, origin)?;
    Ok(write_run(&scene, run, Cursor::new(Vec::new()), origin)?.into_inner())
}

/// Writes run.json data as MCAP to `out`: a plan is refused (it has no run to log).
/// `origin` names the input in errors.
pub fn write_input(input: crate::data::Input, origin: &Path, out: &Path) -> Result<()> {
    let run = match input {
        crate::data::Input::Run(run) => run,
        crate::data::Input::Plan(_) => {
            return Err(RenderError::Invalid {
                path: origin.to_path_buf(),
                message: "an MCAP log is written from a run, and this is a plan (run the scenario first: `mmr run`)".into(),
            })
        }
    };
    let bytes = run_bytes(&run, origin)?;
    std::fs::write(out, bytes).map_err(|e| RenderError::write(out, e))
}

/// Reads a run.json and writes it as MCAP to `out` (what `mmr run --mcap FILE` does).
pub fn write_file(input: &Path, out: &Path) -> Result<()> {
    write_input(crate::data::Input::from_file(input)?, input, out)
}

/// Writes parsed run.json data (e.g. handed over from Python) as MCAP to `out`, with the
/// same checks as a file; `origin` names it in messages.
pub fn write_value(value: serde_json::Value, origin: &Path, out: &Path) -> Result<()> {
    write_input(crate::data::Input::from_value(value, origin)?, origin, out)
}
