//! Per-step geometry and margins computed from a run (or a replay of a plan): the
//! formation's shapes, the minimum distances to static and dynamic obstacles, the grasp
//! error, and the constant-velocity prediction of the dynamic obstacles.

use crate::data::{PlanFile, PlanRecord, RunFile, Step};
use crate::error::{RenderError, Result};
use mmr_core::formation::{FormationLayout, FormationModel};
use mmr_core::geometry::Point2;
use mmr_core::scenario::Scenario;
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, ConvexPolygon, Segment, Shape};
use std::path::Path;

/// The NMPC horizon `Th` used for the obstacle prediction (s), as in the paper.
pub const DEFAULT_HORIZON_S: f64 = 6.0;

/// What one time step looks like and how safe it is.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// Formation configuration `X = [p_x, p_y, psi, q_1, ..., q_n]`.
    pub x: Vec<f64>,
    /// Object polygon (world).
    pub object: Vec<Point2>,
    /// Base footprints (world).
    pub bases: Vec<Vec<Point2>>,
    /// Arm segments base -> EE (world).
    pub arms: Vec<[Point2; 2]>,
    /// Arm collision circles `[x, y, r]` (dynamic obstacle avoidance).
    pub arm_circles: Vec<[f64; 3]>,
    /// EE positions (world).
    pub ee: Vec<Point2>,
    /// Dynamic obstacles `[x, y, r]`.
    pub dynamic: Vec<[f64; 3]>,
    /// Estimated obstacle velocities (m/s), from consecutive steps.
    pub dynamic_velocity: Vec<Point2>,
    /// Minimum distance of bases, object and arm segments to the static obstacles (m);
    /// infinite without obstacles.
    pub static_margin: f64,
    /// Minimum distance of the same shapes to the dynamic obstacle circles (m);
    /// `None` without dynamic obstacles.
    pub dynamic_margin: Option<f64>,
    /// Per adjacent robot pair `(i, i+1 mod n)`: `|p_ee,i - p_ee,j| - |r_i - r_j|` (m).
    pub grasp_pair_error: Vec<f64>,
    /// Max-norm of the grasp residual `g(X)` (Eqn. gpco).
    pub grasp_residual: f64,
}

impl Frame {
    /// Largest absolute EE-distance error over the pairs (m).
    pub fn grasp_error(&self) -> f64 {
        self.grasp_pair_error
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// Predicted obstacle circles at `t + tau` (constant velocity).
    pub fn predicted(&self, tau: f64) -> Vec<[f64; 3]> {
        self.dynamic
            .iter()
            .zip(&self.dynamic_velocity)
            .map(|(o, v)| [o[0] + v[0] * tau, o[1] + v[1] * tau, o[2]])
            .collect()
    }
}

/// Whether the frames come from a simulation or from a kinematic replay of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// `run.json`: the simulated closed loop.
    Run,
    /// `plan.json`: the reference replayed with interpolated formations (no dynamics, no
    /// NMPC): a preview, not a planner result.
    PlanReplay,
}

/// Everything the figures, the GIF and the viewer draw.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Run or replay.
    pub source: Source,
    /// The scenario.
    pub scenario: Scenario,
    /// The formation model of the scenario's team.
    pub model: FormationModel,
    /// Free regions (vertices, whether the path runs in it).
    pub regions: Vec<(Vec<Point2>, bool)>,
    /// The plan (nodes, path, reference).
    pub plan: PlanRecord,
    /// One frame per step.
    pub frames: Vec<Frame>,
    /// Obstacle prediction horizon (s).
    pub horizon_s: f64,
    /// The Alonso-Mora et al. baseline's free areas: per horizon solve of a baseline run,
    /// `(t, section of its position-time region at t)` (s; counter-clockwise vertices, m),
    /// in time order; empty otherwise.
    pub baseline_regions: Vec<(f64, Vec<Point2>)>,
}

fn model_of(scenario: &Scenario, origin: &Path) -> Result<FormationModel> {
    FormationModel::new(&scenario.team).map_err(|e| RenderError::Invalid {
        path: origin.to_path_buf(),
        message: format!("scenario.team: {e}"),
    })
}

fn parry_polygon(v: &[Point2]) -> Option<ConvexPolygon> {
    ConvexPolygon::from_convex_polyline(v.iter().map(|p| Point::new(p[0], p[1])).collect())
}

fn flatten(object: [f64; 3], robots: &[[f64; 6]]) -> Vec<f64> {
    let mut x = Vec::with_capacity(3 + 6 * robots.len());
    x.extend_from_slice(&object);
    for r in robots {
        x.extend_from_slice(r);
    }
    x
}

struct Obstacles {
    statics: Vec<ConvexPolygon>,
}

fn min_distance(shapes: &[Box<dyn Shape>], other: &dyn Shape, at: &Isometry<f64>) -> f64 {
    let id = Isometry::identity();
    shapes
        .iter()
        .filter_map(|s| query::distance(&id, s.as_ref(), at, other).ok())
        .fold(f64::INFINITY, f64::min)
}

fn frame_of(
    model: &FormationModel,
    obstacles: &Obstacles,
    t: f64,
    x: Vec<f64>,
    dynamic: Vec<[f64; 3]>,
    origin: &Path,
) -> Result<Frame> {
    let bad = |e: mmr_core::formation::FormationError| RenderError::Invalid {
        path: origin.to_path_buf(),
        message: format!("formation at t = {t} s: {e}"),
    };
    let n = model.n_robots();
    let object = model.object_polygon_world(&x).map_err(bad)?;
    let mut bases = Vec::with_capacity(n);
    let mut arms = Vec::with_capacity(n);
    let mut arm_circles = Vec::with_capacity(n);
    let mut ee = Vec::with_capacity(n);
    for i in 0..n {
        bases.push(model.base_footprint_world(&x, i).map_err(bad)?);
        let (a, b) = model.arm_segment(&x, i).map_err(bad)?;
        arms.push([a, b]);
        ee.push(b);
        let c = model.arm_circle(&x, i).map_err(bad)?;
        arm_circles.push([c.centre[0], c.centre[1], c.radius]);
    }
    // Shapes in world coordinates (identity isometry).
    let mut shapes: Vec<Box<dyn Shape>> = Vec::with_capacity(2 * n + 1);
    for poly in bases.iter().chain(std::iter::once(&object)) {
        if let Some(p) = parry_polygon(poly) {
            shapes.push(Box::new(p));
        }
    }
    for [a, b] in &arms {
        shapes.push(Box::new(Segment::new(
            Point::new(a[0], a[1]),
            Point::new(b[0], b[1]),
        )));
    }
    let id = Isometry::identity();
    let static_margin = obstacles
        .statics
        .iter()
        .map(|o| min_distance(&shapes, o, &id))
        .fold(f64::INFINITY, f64::min);
    let dynamic_margin = dynamic
        .iter()
        .map(|o| {
            let ball = Ball::new(o[2].max(0.0));
            min_distance(&shapes, &ball, &Isometry::translation(o[0], o[1]))
        })
        .reduce(f64::min);
    let grasps = &model.config().object.grasps;
    let grasp_pair_error = if n >= 2 {
        (0..if n == 2 { 1 } else { n })
            .map(|i| {
                let j = (i + 1) % n;
                let (gi, gj) = (grasps[i].point, grasps[j].point);
                let design = (gi[0] - gj[0]).hypot(gi[1] - gj[1]);
                (ee[i][0] - ee[j][0]).hypot(ee[i][1] - ee[j][1]) - design
            })
            .collect()
    } else {
        Vec::new()
    };
    let grasp_residual = model.grasp_residual(&x).map_err(bad)?;
    Ok(Frame {
        t,
        x,
        object,
        bases,
        arms,
        arm_circles,
        ee,
        dynamic_velocity: vec![[0.0, 0.0]; dynamic.len()],
        dynamic,
        static_margin,
        dynamic_margin,
        grasp_pair_error,
        grasp_residual,
    })
}

fn obstacles_of(scenario: &Scenario) -> Obstacles {
    Obstacles {
        // the convex obstacles the planner used: split pieces (whose union is the original
        // shape, so distances to it are the same), hulls, the map's pieces
        statics: scenario
            .obstacle_polygons()
            .unwrap_or_default()
            .iter()
            .filter_map(|o| parry_polygon(o.vertices()))
            .collect(),
    }
}

/// Velocities by finite differences of consecutive steps (forward, backward at the end).
fn estimate_velocities(frames: &mut [Frame]) {
    let n = frames.len();
    for k in 0..n {
        let (a, b) = if k + 1 < n {
            (k, k + 1)
        } else if k > 0 {
            (k - 1, k)
        } else {
            continue;
        };
        let dt = frames[b].t - frames[a].t;
        if dt <= 0.0 || frames[a].dynamic.len() != frames[b].dynamic.len() {
            continue;
        }
        let v: Vec<Point2> = frames[a]
            .dynamic
            .iter()
            .zip(&frames[b].dynamic)
            .map(|(p, q)| [(q[0] - p[0]) / dt, (q[1] - p[1]) / dt])
            .collect();
        frames[k].dynamic_velocity = v;
    }
}

fn regions_with_path(
    regions: &[crate::data::RegionRecord],
    plan: &PlanRecord,
) -> Vec<(Vec<Point2>, bool)> {
    regions
        .iter()
        .enumerate()
        .map(|(k, r)| (r.vertices.clone(), plan.path_regions.contains(&k)))
        .collect()
}

impl Scene {
    /// The scene of a run: one frame per step.
    pub fn from_run(run: &RunFile, origin: &Path) -> Result<Self> {
        let model = model_of(&run.scenario, origin)?;
        let obstacles = obstacles_of(&run.scenario);
        let mut frames = run
            .steps
            .iter()
            .map(|s: &Step| {
                frame_of(
                    &model,
                    &obstacles,
                    s.t,
                    flatten(s.object, &s.robots),
                    s.dynamic_obstacles.clone(),
                    origin,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        estimate_velocities(&mut frames);
        Ok(Scene {
            source: Source::Run,
            scenario: run.scenario.clone(),
            model,
            regions: regions_with_path(&run.regions, &run.plan),
            plan: run.plan.clone(),
            frames,
            horizon_s: DEFAULT_HORIZON_S,
            baseline_regions: run
                .horizons
                .iter()
                .filter_map(|h| h.alonso_mora_region.clone().map(|v| (h.t, v)))
                .collect(),
        })
    }

    /// A kinematic replay of a plan (a renderer preview and test fixture, **not** a planner
    /// result): the object follows the reference samples; the arm joints are interpolated
    /// linearly between consecutive path nodes by arc length and the bases placed by
    /// [`FormationModel::formation_from_object_pose`], so every frame satisfies the grasp
    /// constraints; the dynamic obstacles move at their scenario velocity. `stride` keeps
    /// every `stride`-th reference sample (and the last).
    pub fn from_plan_replay(plan: &PlanFile, origin: &Path, stride: usize) -> Result<Self> {
        let model = model_of(&plan.scenario, origin)?;
        let obstacles = obstacles_of(&plan.scenario);
        let p = &plan.plan;
        let nodes: Vec<&crate::data::NodeRecord> = p.path.iter().map(|&k| &p.nodes[k]).collect();
        // Cumulative arc length along the node polyline and along the reference.
        let mut node_s = vec![0.0];
        for w in nodes.windows(2) {
            let d = (w[1].object[0] - w[0].object[0]).hypot(w[1].object[1] - w[0].object[1]);
            node_s.push(node_s.last().copied().unwrap_or(0.0) + d);
        }
        let mut ref_s = vec![0.0];
        for w in p.reference.windows(2) {
            ref_s.push(
                ref_s.last().copied().unwrap_or(0.0) + (w[1][1] - w[0][1]).hypot(w[1][2] - w[0][2]),
            );
        }
        let node_total = node_s.last().copied().unwrap_or(0.0);
        let ref_total = ref_s.last().copied().unwrap_or(0.0);
        let stride = stride.max(1);
        let last = p.reference.len().saturating_sub(1);
        let mut frames = Vec::new();
        for (k, r) in p.reference.iter().enumerate() {
            if k % stride != 0 && k != last {
                continue;
            }
            let s = if ref_total > 0.0 {
                ref_s[k] / ref_total * node_total
            } else {
                0.0
            };
            let seg = node_s
                .windows(2)
                .position(|w| s <= w[1])
                .unwrap_or(node_s.len().saturating_sub(2));
            let arms: Vec<[f64; 3]> = match (nodes.get(seg), nodes.get(seg + 1)) {
                (Some(a), Some(b)) => {
                    let len = node_s[seg + 1] - node_s[seg];
                    let f = if len > 0.0 {
                        ((s - node_s[seg]) / len).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    a.robots
                        .iter()
                        .zip(&b.robots)
                        .map(|(ra, rb)| [0, 1, 2].map(|j| ra[3 + j] + f * (rb[3 + j] - ra[3 + j])))
                        .collect()
                }
                (Some(a), None) => a.robots.iter().map(|q| [q[3], q[4], q[5]]).collect(),
                _ => {
                    return Err(RenderError::Invalid {
                        path: origin.to_path_buf(),
                        message: "the plan has an empty path".into(),
                    })
                }
            };
            let x = model
                .formation_from_object_pose([r[1], r[2], r[3]], &arms)
                .map_err(|e| RenderError::Invalid {
                    path: origin.to_path_buf(),
                    message: format!("replay at t = {} s: {e}", r[0]),
                })?;
            let t = r[0];
            let dynamic = plan
                .scenario
                .dynamic_obstacles
                .iter()
                .map(|o| {
                    [
                        o.position[0] + o.velocity[0] * t,
                        o.position[1] + o.velocity[1] * t,
                        o.radius,
                    ]
                })
                .collect();
            frames.push(frame_of(&model, &obstacles, t, x, dynamic, origin)?);
        }
        estimate_velocities(&mut frames);
        Ok(Scene {
            source: Source::PlanReplay,
            scenario: plan.scenario.clone(),
            model,
            regions: regions_with_path(&plan.regions, p),
            plan: p.clone(),
            frames,
            horizon_s: DEFAULT_HORIZON_S,
            baseline_regions: Vec::new(),
        })
    }

    /// The baseline's free area in force at time `t`: that of the last solve at or before
    /// `t` (`None` before the first, without a baseline, or where that solve found none).
    pub fn baseline_region_at(&self, t: f64) -> Option<&[Point2]> {
        let k = self
            .baseline_regions
            .partition_point(|(s, _)| *s <= t + 1e-9);
        let (_, v) = self.baseline_regions.get(k.checked_sub(1)?)?;
        (v.len() >= 3).then_some(v.as_slice())
    }

    /// Index of the frame closest to time `t`.
    pub fn frame_at(&self, t: f64) -> usize {
        let k = self.frames.partition_point(|f| f.t < t);
        if k == 0 {
            return 0;
        }
        if k >= self.frames.len() {
            return self.frames.len() - 1;
        }
        if (self.frames[k].t - t).abs() < (t - self.frames[k - 1].t).abs() {
            k
        } else {
            k - 1
        }
    }

    /// The reference object pose `[x, y, psi]` at time `t` (linear interpolation of the
    /// samples, held at the ends); `None` without a reference.
    pub fn reference_at(&self, t: f64) -> Option<[f64; 3]> {
        let r = &self.plan.reference;
        let first = r.first()?;
        let k = r.partition_point(|s| s[0] < t);
        if k == 0 {
            return Some([first[1], first[2], first[3]]);
        }
        let Some(b) = r.get(k) else {
            let l = r[r.len() - 1];
            return Some([l[1], l[2], l[3]]);
        };
        let a = r[k - 1];
        let f = if b[0] > a[0] {
            (t - a[0]) / (b[0] - a[0])
        } else {
            0.0
        };
        Some([0, 1, 2].map(|j| a[j + 1] + f * (b[j + 1] - a[j + 1])))
    }

    /// Time of the first and last frame (s).
    pub fn time_span(&self) -> (f64, f64) {
        (
            self.frames.first().map_or(0.0, |f| f.t),
            self.frames.last().map_or(0.0, |f| f.t),
        )
    }

    /// Number of robots.
    pub fn n_robots(&self) -> usize {
        FormationLayout::new(self.model.n_robots()).n_robots
    }
}
