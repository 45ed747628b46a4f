//! `mmr world` (one random world as a scenario file) and `mmr campaign` (the whole
//! pipeline on many random worlds, every run re-checked on the real shapes by a distance
//! code of its own, and classified).

use crate::{io_failure, write_json, write_text, Failure};
use mmr_core::global_plan::{self, PlanError};
use mmr_core::nmpc::NmpcMode;
use mmr_core::reference;
use mmr_core::regions;
use mmr_core::scenario::validate::{SENSING_DELAY, SENSING_NOISE_M, SENSING_NOISE_RAD};
use mmr_core::scenario::{Scenario, SensingSettings};
use mmr_core::simulation::{self, Outcome, Step};
use mmr_core::worlds::{self, GeneratedWorld, PathCertificate, WorldClass};
use serde::Serialize;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Sub-steps per `Tc` of the independent check.
pub const CHECK_SUBSTEPS: usize = 5;

/// A clearance below its safety distance by more than this counts as a violation (m).
pub const VIOLATION_TOLERANCE_M: f64 = 1e-3;

/// Which NMPC modes a campaign runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CampaignMode {
    /// `nmpc.mode: converged` (the default of a scenario).
    Converged,
    /// `nmpc.mode: rti`.
    Rti,
    /// Both, one run each per world.
    Both,
}

fn mode_name(m: NmpcMode) -> &'static str {
    match m {
        NmpcMode::Converged => "converged",
        NmpcMode::Rti => "rti",
    }
}

/// Parses `A..B` (A < B, B excluded).
pub fn parse_seeds(text: &str) -> Result<std::ops::Range<u64>, Failure> {
    let bad = |why: &str| Failure {
        code: 2,
        message: format!("--seeds {text}: {why}"),
    };
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad("expected A..B, e.g. 0..24 (B excluded)"))?;
    let a: u64 = a
        .trim()
        .parse()
        .map_err(|_| bad("A is not a non-negative integer"))?;
    let b: u64 = b
        .trim()
        .parse()
        .map_err(|_| bad("B is not a non-negative integer"))?;
    if b <= a {
        return Err(bad("the range is empty, need A < B (B excluded)"));
    }
    Ok(a..b)
}

fn read_class(path: Option<&Path>) -> Result<WorldClass, Failure> {
    let Some(path) = path else {
        return Ok(WorldClass::default());
    };
    let text = std::fs::read_to_string(path).map_err(|e| Failure {
        code: 2,
        message: format!("cannot read {}: {e}", path.display()),
    })?;
    WorldClass::from_yaml_str(&text, &path.display().to_string()).map_err(|e| Failure {
        code: 2,
        message: e.to_string(),
    })
}

fn certificate_line(c: &PathCertificate) -> String {
    match c {
        PathCertificate::Exists { disc_radius_m, path } => {
            format!("exists (a disc of radius {disc_radius_m:.3} m passes, {} path points)", path.len())
        }
        PathCertificate::Blocked { gap_width_m, formation_width_m } => {
            format!("blocked (every route has a gap below {gap_width_m:.3} m, the formation needs {formation_width_m:.3} m)")
        }
        PathCertificate::Unknown { gap_width_m, disc_radius_m, formation_width_m } => format!(
            "unknown (widest route's gap about {gap_width_m:.3} m, between the formation's width {formation_width_m:.3} m and its disc {:.3} m)",
            2.0 * disc_radius_m
        ),
    }
}

/// The scenario as YAML with a comment line naming the seed and the certificate.
fn world_yaml(world: &GeneratedWorld, scenario: &Scenario) -> Result<String, Failure> {
    let yaml = scenario.to_yaml().map_err(|e| Failure {
        code: 1,
        message: e.to_string(),
    })?;
    Ok(format!(
        "# mmr world {}: certificate {}; run it with `mmr run FILE`\n{yaml}",
        world.seed,
        certificate_line(&world.certificate)
    ))
}

/// `mmr world SEED [--out FILE] [--class CLASS.yaml]`.
pub fn run_world(seed: u64, out: Option<&Path>, class: Option<&Path>) -> Result<(), Failure> {
    let class = read_class(class)?;
    let world = worlds::generate(seed, &class).map_err(|e| Failure {
        code: 1,
        message: e.to_string(),
    })?;
    let text = world_yaml(&world, &world.scenario)?;
    match out {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| io_failure(dir, e))?;
            }
            write_text(path, &text)?;
            say!("seed          {seed}");
            say!("robots        {}", world.scenario.team.object.grasps.len());
            say!(
                "obstacles     {} static, {} moving",
                world.scenario.world.obstacles.len(),
                world.scenario.dynamic_obstacles.len()
            );
            say!("certificate   {}", certificate_line(&world.certificate));
            say!("wrote         {}", path.display());
        }
        None => say!("{}", text.trim_end()),
    }
    Ok(())
}

/// `mmr warehouse SIDE [--shuffle SEED] [--out FILE]`: a generated warehouse hall
/// ([`worlds::warehouse`]) as a scenario file.
pub fn run_warehouse(side_m: f64, shuffle: Option<u64>, out: Option<&Path>) -> Result<(), Failure> {
    let scenario = worlds::warehouse(side_m, shuffle).map_err(|e| Failure {
        code: 2,
        message: e.to_string(),
    })?;
    let yaml = scenario.to_yaml().map_err(|e| Failure {
        code: 1,
        message: e.to_string(),
    })?;
    let pattern = match shuffle {
        Some(seed) => format!(" --shuffle {seed}"),
        None => String::new(),
    };
    let text = format!(
        "# mmr warehouse {side_m}{pattern}: {} shelves; run it with `mmr run FILE`\n{yaml}",
        scenario.world.obstacles.len()
    );
    match out {
        Some(path) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| io_failure(dir, e))?;
            }
            write_text(path, &text)?;
            say!("hall          {side_m} m x {side_m} m");
            say!("shelves       {}", scenario.world.obstacles.len());
            say!("wrote         {}", path.display());
        }
        None => say!("{}", text.trim_end()),
    }
    Ok(())
}

// ---- the independent check: exact distances of the real shapes, a code of its own ----

type P2 = [f64; 2];

fn ccw(poly: &[P2]) -> Vec<P2> {
    let n = poly.len();
    let area: f64 = (0..n)
        .map(|k| poly[k][0] * poly[(k + 1) % n][1] - poly[(k + 1) % n][0] * poly[k][1])
        .sum();
    let mut v = poly.to_vec();
    if area < 0.0 {
        v.reverse();
    }
    v
}

fn seg_point(p: P2, a: P2, b: P2) -> f64 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let l2 = e[0] * e[0] + e[1] * e[1];
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * e[0]).hypot(p[1] - a[1] - t * e[1])
}

fn orient(p: P2, q: P2, r: P2) -> f64 {
    (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
}

/// Segment-segment distance (0 when they cross or touch).
fn seg_seg(a: P2, b: P2, c: P2, d: P2) -> f64 {
    let (d1, d2, d3, d4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return 0.0;
    }
    seg_point(a, c, d)
        .min(seg_point(b, c, d))
        .min(seg_point(c, a, b))
        .min(seg_point(d, a, b))
}

/// `p` inside or on a counter-clockwise convex polygon.
fn inside(poly: &[P2], p: P2) -> bool {
    let n = poly.len();
    (0..n).all(|k| orient(poly[k], poly[(k + 1) % n], p) >= 0.0)
}

/// A shape of the formation: a convex polygon (counter-clockwise) or a segment (two points).
fn shape_polygon_distance(shape: &[P2], poly: &[P2]) -> f64 {
    if inside(poly, shape[0]) || (shape.len() > 2 && inside(shape, poly[0])) {
        return 0.0;
    }
    let edges = |v: &[P2]| -> Vec<(P2, P2)> {
        if v.len() == 2 {
            vec![(v[0], v[1])]
        } else {
            (0..v.len()).map(|k| (v[k], v[(k + 1) % v.len()])).collect()
        }
    };
    let mut d = f64::INFINITY;
    for (a, b) in edges(shape) {
        for (c, e) in edges(poly) {
            d = d.min(seg_seg(a, b, c, e));
        }
    }
    d
}

fn shape_point_distance(shape: &[P2], p: P2) -> f64 {
    if shape.len() > 2 && inside(shape, p) {
        return 0.0;
    }
    if shape.len() == 2 {
        return seg_point(p, shape[0], shape[1]);
    }
    (0..shape.len())
        .map(|k| seg_point(p, shape[k], shape[(k + 1) % shape.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// What the independent check found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// Smallest distance of a real shape to a static obstacle or the outside of the
    /// bounds (m; 0 when touching or overlapping).
    pub min_static_m: f64,
    /// Smallest distance to a true dynamic obstacle disc (m; infinite without any).
    pub min_dynamic_m: f64,
}

/// Re-checks a run's trajectory: between consecutive steps the robots' six coordinates
/// and the object pose move linearly; at `CHECK_SUBSTEPS` sub-steps per interval the
/// base footprints, the object polygon and the arm segments are measured against the
/// static obstacles, the bounds and the true dynamic obstacle discs.
pub fn independent_check(scenario: &Scenario, steps: &[Step]) -> Check {
    let footprint = ccw(&scenario.team.robot.footprint);
    let object = ccw(&scenario.team.object.vertices);
    let obstacles: Vec<Vec<P2>> = scenario.world.obstacles.iter().map(|o| ccw(o)).collect();
    let b = scenario.world.bounds;
    let place = |shape: &[P2], x: f64, y: f64, th: f64| -> Vec<P2> {
        let (s, c) = th.sin_cos();
        shape
            .iter()
            .map(|v| [x + c * v[0] - s * v[1], y + s * v[0] + c * v[1]])
            .collect()
    };
    let mut check = Check {
        min_static_m: f64::INFINITY,
        min_dynamic_m: f64::INFINITY,
    };
    let mut sample = |t: f64, obj: [f64; 3], robots: &[[f64; 6]]| {
        let mut shapes: Vec<Vec<P2>> = vec![place(&object, obj[0], obj[1], obj[2])];
        for r in robots {
            shapes.push(place(&footprint, r[0], r[1], r[2]));
            let (s, c) = (r[2] + r[3]).sin_cos();
            shapes.push(vec![[r[0], r[1]], [r[0] + r[4] * c, r[1] + r[4] * s]]);
        }
        for sh in &shapes {
            for v in sh {
                let out = (v[0] - b[0])
                    .min(b[2] - v[0])
                    .min(v[1] - b[1])
                    .min(b[3] - v[1])
                    .max(0.0);
                check.min_static_m = check.min_static_m.min(out);
            }
            for o in &obstacles {
                check.min_static_m = check.min_static_m.min(shape_polygon_distance(sh, o));
            }
            for d in &scenario.dynamic_obstacles {
                let c = d.position_at(t);
                check.min_dynamic_m = check
                    .min_dynamic_m
                    .min((shape_point_distance(sh, c) - d.radius).max(0.0));
            }
        }
    };
    if steps.len() == 1 {
        sample(steps[0].t, steps[0].object, &steps[0].robots);
    }
    for (k, w) in steps.windows(2).enumerate() {
        let (a, z) = (&w[0], &w[1]);
        let last = k + 2 == steps.len();
        for j in 0..=CHECK_SUBSTEPS {
            if j == CHECK_SUBSTEPS && !last {
                continue; // the next interval's first sample
            }
            let f = j as f64 / CHECK_SUBSTEPS as f64;
            let lerp = |p: f64, q: f64| p + f * (q - p);
            let obj = [
                lerp(a.object[0], z.object[0]),
                lerp(a.object[1], z.object[1]),
                lerp(a.object[2], z.object[2]),
            ];
            let robots: Vec<[f64; 6]> = a
                .robots
                .iter()
                .zip(&z.robots)
                .map(|(p, q)| std::array::from_fn(|i| lerp(p[i], q[i])))
                .collect();
            sample(lerp(a.t, z.t), obj, &robots);
        }
    }
    check
}

// ---- the campaign ----

/// The class of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Reached the goal and the independent check found no contact.
    Reached,
    /// The planner found no path and the generator's certificate proves there is none.
    NoPathCertified,
    /// The planner found no path (or no start/goal formation) otherwise: a failure.
    NoPath,
    /// The simulation's time limit passed.
    Timeout,
    /// Too many consecutive horizons without a usable plan.
    Stopped,
    /// mmr's outcome was a collision, or the independent check found a distance <= 0.
    Collision,
    /// A panic or an unexpected error.
    Crash,
}

const VERDICTS: [(Verdict, &str); 7] = [
    (Verdict::Reached, "reached"),
    (Verdict::NoPathCertified, "no_path_certified"),
    (Verdict::NoPath, "no_path"),
    (Verdict::Timeout, "timeout"),
    (Verdict::Stopped, "stopped"),
    (Verdict::Collision, "collision"),
    (Verdict::Crash, "crash"),
];

fn verdict_name(v: Verdict) -> &'static str {
    VERDICTS
        .iter()
        .find(|(w, _)| *w == v)
        .map(|(_, s)| *s)
        .unwrap_or("?")
}

/// One run of a campaign (a row of campaign.json's `runs`).
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    seed: u64,
    mode: &'static str,
    robots: usize,
    certificate: &'static str,
    verdict: Verdict,
    message: String,
    outcome: Option<Outcome>,
    time_to_goal_s: Option<f64>,
    min_static_clearance_m: Option<f64>,
    min_dynamic_clearance_m: Option<f64>,
    static_violation: bool,
    dynamic_violation: bool,
    /// The largest excess of an applied control over its limit, as a fraction of the limit.
    max_control_excess: Option<f64>,
    /// `max_control_excess` above [`CONTROL_TOLERANCE`].
    control_violation: bool,
    /// rti horizons whose single iteration was replaced by a full solve.
    rti_converged: usize,
    /// The largest grasp residual of the run's (true) states (m / rad; Eqn. gpco).
    max_grasp_error: Option<f64>,
    mmr_min_static_margin_m: Option<f64>,
    mmr_min_dynamic_margin_m: Option<f64>,
    horizons: usize,
    solve_median_s: Option<f64>,
    plan_s: Option<f64>,
    wall_s: f64,
}

/// Largest excess of an applied control over its limit that still counts as within it, as
/// a fraction of the limit (0.1 %).
const CONTROL_TOLERANCE: f64 = 1e-3;

/// The largest excess of any applied control (`steps[].controls`, the inputs held over each
/// `Tc`) over the team's input limits, as a fraction of the limit (0 when all are within).
fn control_excess(scenario: &Scenario, steps: &[simulation::Step]) -> f64 {
    let (lo, hi) = scenario.team.robot.input_bounds();
    let mut excess: f64 = 0.0;
    for step in steps {
        for u in &step.controls {
            for k in 0..6 {
                let over = if u[k] > hi[k] {
                    (u[k] - hi[k]) / hi[k].abs().max(1e-12)
                } else if u[k] < lo[k] {
                    (lo[k] - u[k]) / lo[k].abs().max(1e-12)
                } else {
                    0.0
                };
                excess = excess.max(if over.is_nan() { f64::INFINITY } else { over });
            }
        }
    }
    excess
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic without a message".into()
    }
}

struct Job {
    seed: u64,
    mode: NmpcMode,
}

/// The sensing model applied to every generated world (`--noise-m`, `--noise-rad`,
/// `--delay-s`): the scenario fields `sensing.noise_m` (m), `sensing.noise_rad` (rad) and
/// `sensing.delay_s` (s); a world's noise seed is its world seed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Sensing {
    /// Standard deviation of the noise on measured lengths (m).
    pub noise_m: f64,
    /// Standard deviation of the noise on measured angles (rad).
    pub noise_rad: f64,
    /// Command delay (s).
    pub delay_s: f64,
}

impl Sensing {
    /// The scenario settings of world `seed`.
    fn settings(&self, seed: u64) -> SensingSettings {
        SensingSettings {
            noise_m: self.noise_m,
            noise_rad: self.noise_rad,
            delay_s: self.delay_s,
            seed,
        }
    }
}

fn blank(job: &Job, wall: &Instant) -> RunRecord {
    RunRecord {
        seed: job.seed,
        mode: mode_name(job.mode),
        robots: 0,
        certificate: "unknown",
        verdict: Verdict::Crash,
        message: String::new(),
        outcome: None,
        time_to_goal_s: None,
        min_static_clearance_m: None,
        min_dynamic_clearance_m: None,
        static_violation: false,
        dynamic_violation: false,
        max_control_excess: None,
        control_violation: false,
        rti_converged: 0,
        max_grasp_error: None,
        mmr_min_static_margin_m: None,
        mmr_min_dynamic_margin_m: None,
        horizons: 0,
        solve_median_s: None,
        plan_s: None,
        wall_s: wall.elapsed().as_secs_f64(),
    }
}

/// One world, one mode: generate, plan, simulate, check, classify (never panics).
fn run_job(job: &Job, class: &WorldClass, sensing: &Sensing, keep: Option<&Path>) -> RunRecord {
    let wall = Instant::now();
    let mut rec = blank(job, &wall);
    let world = match worlds::generate(job.seed, class) {
        Ok(w) => w,
        Err(e) => {
            rec.message = format!("world generation: {e}");
            return rec;
        }
    };
    let mut scenario = world.scenario.clone();
    scenario.nmpc.mode = job.mode;
    scenario.sensing = sensing.settings(job.seed);
    rec.robots = scenario.team.object.grasps.len();
    rec.certificate = world.certificate.kind();
    let dir = keep.map(|k| k.join(job.seed.to_string()).join(mode_name(job.mode)));
    if let Some(dir) = &dir {
        let written = std::fs::create_dir_all(dir)
            .map_err(|e| io_failure(dir, e))
            .and_then(|()| world_yaml(&world, &scenario))
            .and_then(|text| write_text(&dir.join("scenario.yaml"), &text));
        if let Err(f) = written {
            rec.message = f.message;
            return rec;
        }
    }
    let offline_started = Instant::now();
    let free = match regions::decompose(&scenario) {
        Ok(f) => f,
        Err(e) => {
            rec.message = format!("regions: {e}");
            return rec;
        }
    };
    let plan = match global_plan::plan(&scenario, &free) {
        Ok(p) => p,
        Err(e @ (PlanError::NoPath { .. } | PlanError::EndpointInfeasible { .. })) => {
            rec.plan_s = Some(offline_started.elapsed().as_secs_f64());
            // certified: the planner's own error proves it (a certificate against a world
            // the generator proved passable would be a planner bug: a failure)
            let proven = matches!(
                e,
                PlanError::NoPath {
                    certificate: Some(_),
                    ..
                }
            );
            rec.verdict = if proven && !matches!(world.certificate, PathCertificate::Exists { .. })
            {
                Verdict::NoPathCertified
            } else {
                Verdict::NoPath
            };
            rec.message = e.to_string();
            rec.wall_s = wall.elapsed().as_secs_f64();
            return rec;
        }
        Err(e) => {
            rec.message = format!("global plan: {e}");
            return rec;
        }
    };
    let reference = reference::for_plan(&scenario, &free, &plan);
    rec.plan_s = Some(offline_started.elapsed().as_secs_f64());
    let result = match simulation::simulate(&scenario, &free, &plan, &reference) {
        Ok(r) => r,
        Err(e) => {
            rec.message = format!("simulation: {e}");
            return rec;
        }
    };
    let check = independent_check(&scenario, &result.steps);
    let s = &result.summary;
    rec.outcome = Some(result.outcome);
    rec.time_to_goal_s = s.time_to_goal_s;
    rec.min_static_clearance_m = finite(check.min_static_m);
    rec.min_dynamic_clearance_m = finite(check.min_dynamic_m);
    rec.static_violation = check.min_static_m < scenario.planner.d_safe_m - VIOLATION_TOLERANCE_M;
    rec.dynamic_violation =
        check.min_dynamic_m < scenario.planner.d_safe_dyn_m - VIOLATION_TOLERANCE_M;
    let excess = control_excess(&scenario, &result.steps);
    rec.max_control_excess = Some(excess);
    rec.control_violation = excess > CONTROL_TOLERANCE;
    rec.rti_converged = s.rti_converged;
    rec.max_grasp_error = finite(s.max_grasp_residual);
    rec.mmr_min_static_margin_m = finite(s.min_static_margin_m);
    rec.mmr_min_dynamic_margin_m = finite(s.min_dynamic_margin_m);
    rec.horizons = s.horizons;
    rec.solve_median_s = Some(s.solve_median_s);
    let contact = check.min_static_m <= 0.0 || check.min_dynamic_m <= 0.0;
    rec.verdict = match result.outcome {
        Outcome::Collision => Verdict::Collision,
        _ if contact => Verdict::Collision,
        Outcome::ReachedGoal => Verdict::Reached,
        Outcome::Timeout => Verdict::Timeout,
        Outcome::Stopped => Verdict::Stopped,
    };
    rec.message = match (result.outcome, contact) {
        (Outcome::ReachedGoal, false) => String::new(),
        (o, true) if o != Outcome::Collision => {
            format!("mmr's outcome {o:?}, but the independent check found contact (static {:.4} m, dynamic {:.4} m)", check.min_static_m, check.min_dynamic_m)
        }
        (o, _) => format!(
            "{o:?} at t = {:.2} s, {:.3} m from the goal",
            s.final_time_s, s.final_goal_distance_m
        ),
    };
    if let Some(dir) = &dir {
        let file = mmr_core::io::RunFile::new(&scenario, &free, &plan, &reference, &result);
        if let Err(f) = write_json(&dir.join("run.json"), &file) {
            rec.message = format!("{} (and {})", rec.message, f.message);
        }
    }
    rec.wall_s = wall.elapsed().as_secs_f64();
    rec
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => None,
        k if k % 2 == 1 => Some(v[k / 2]),
        k => Some(0.5 * (v[k / 2 - 1] + v[k / 2])),
    }
}

/// campaign.json's per-mode figures.
#[derive(Debug, Clone, Serialize)]
struct ModeSummary {
    mode: &'static str,
    runs: usize,
    path_certainly_exists: usize,
    path_certainly_blocked: usize,
    reached: usize,
    reached_of_certain: usize,
    reached_of_certain_pct: Option<f64>,
    verdicts: std::collections::BTreeMap<&'static str, usize>,
    clearance_violations: usize,
    control_violations: usize,
    rti_converged: usize,
    max_grasp_error: Option<f64>,
    solve_median_s: Option<f64>,
    plan_median_s: Option<f64>,
    wall_mean_s: Option<f64>,
}

fn summarise(mode: &'static str, runs: &[&RunRecord]) -> ModeSummary {
    let certain: Vec<&&RunRecord> = runs.iter().filter(|r| r.certificate == "exists").collect();
    let reached_of_certain = certain
        .iter()
        .filter(|r| r.verdict == Verdict::Reached)
        .count();
    ModeSummary {
        mode,
        runs: runs.len(),
        path_certainly_exists: certain.len(),
        path_certainly_blocked: runs.iter().filter(|r| r.certificate == "blocked").count(),
        reached: runs
            .iter()
            .filter(|r| r.verdict == Verdict::Reached)
            .count(),
        reached_of_certain,
        reached_of_certain_pct: (!certain.is_empty())
            .then(|| 100.0 * reached_of_certain as f64 / certain.len() as f64),
        verdicts: VERDICTS
            .iter()
            .map(|(v, name)| (*name, runs.iter().filter(|r| r.verdict == *v).count()))
            .collect(),
        clearance_violations: runs
            .iter()
            .filter(|r| r.static_violation || r.dynamic_violation)
            .count(),
        control_violations: runs.iter().filter(|r| r.control_violation).count(),
        rti_converged: runs.iter().map(|r| r.rti_converged).sum(),
        max_grasp_error: runs
            .iter()
            .filter_map(|r| r.max_grasp_error)
            .reduce(f64::max),
        solve_median_s: median(runs.iter().filter_map(|r| r.solve_median_s).collect()),
        plan_median_s: median(runs.iter().filter_map(|r| r.plan_s).collect()),
        wall_mean_s: (!runs.is_empty())
            .then(|| runs.iter().map(|r| r.wall_s).sum::<f64>() / runs.len() as f64),
    }
}

#[derive(Serialize)]
struct CampaignFile<'a> {
    format: &'static str,
    seeds: [u64; 2],
    modes: Vec<&'static str>,
    class: &'a WorldClass,
    sensing: Sensing,
    workers: usize,
    wall_s: f64,
    summary: Vec<ModeSummary>,
    runs: &'a [RunRecord],
}

fn ms(v: Option<f64>) -> String {
    v.map(|s| format!("{:.1} ms", 1e3 * s))
        .unwrap_or_else(|| "-".into())
}

fn table(summary: &[ModeSummary]) -> String {
    let mut t = String::from(
        "| mode | runs | path certainly exists | reached of those | reached (all runs) | no_path_certified | no_path | timeout | stopped | collision | crash | clearance violations | control violations | rti full solves | median solve per horizon | median offline plan |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in summary {
        let v = |k: &str| s.verdicts.get(k).copied().unwrap_or(0);
        let pct = s
            .reached_of_certain_pct
            .map(|p| format!(" ({p:.1} %)"))
            .unwrap_or_default();
        t.push_str(&format!(
            "| {} | {} | {} | {}{} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            s.mode,
            s.runs,
            s.path_certainly_exists,
            s.reached_of_certain,
            pct,
            s.reached,
            v("no_path_certified"),
            v("no_path"),
            v("timeout"),
            v("stopped"),
            v("collision"),
            v("crash"),
            s.clearance_violations,
            s.control_violations,
            s.rti_converged,
            ms(s.solve_median_s),
            ms(s.plan_median_s)
        ));
    }
    t
}

/// `mmr campaign --seeds A..B [--mode converged|rti|both] --out DIR [--keep-runs]`.
pub fn run_campaign(
    seeds: &str,
    mode: CampaignMode,
    out: &Path,
    keep_runs: bool,
    class: Option<&Path>,
    workers: Option<usize>,
    sensing: Sensing,
) -> Result<(), Failure> {
    if workers == Some(0) {
        return Err(Failure {
            code: 2,
            message: "--workers: must be at least 1 (got 0)".into(),
        });
    }
    let range = parse_seeds(seeds)?;
    // every world's sensing model, within the ranges of its scenario fields
    for (flag, range, value) in [
        (
            "--noise-m (sensing.noise_m)",
            &SENSING_NOISE_M,
            sensing.noise_m,
        ),
        (
            "--noise-rad (sensing.noise_rad)",
            &SENSING_NOISE_RAD,
            sensing.noise_rad,
        ),
        (
            "--delay-s (sensing.delay_s)",
            &SENSING_DELAY,
            sensing.delay_s,
        ),
    ] {
        range.check(flag, value).map_err(|e| Failure {
            code: 2,
            message: e.to_string(),
        })?;
    }
    let class = read_class(class)?;
    let modes: Vec<NmpcMode> = match mode {
        CampaignMode::Converged => vec![NmpcMode::Converged],
        CampaignMode::Rti => vec![NmpcMode::Rti],
        CampaignMode::Both => vec![NmpcMode::Converged, NmpcMode::Rti],
    };
    std::fs::create_dir_all(out).map_err(|e| io_failure(out, e))?;
    let jobs: Vec<Job> = range
        .clone()
        .flat_map(|seed| modes.iter().map(move |&mode| Job { seed, mode }))
        .collect();
    let workers = workers
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .clamp(1, jobs.len().max(1));
    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<RunRecord>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let keep: Option<PathBuf> = keep_runs.then(|| out.to_path_buf());
    say!(
        "campaign      seeds {}..{} ({} runs, {} workers) into {}",
        range.start,
        range.end,
        jobs.len(),
        workers,
        out.display()
    );
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let wall = Instant::now();
                let rec = catch_unwind(AssertUnwindSafe(|| {
                    run_job(job, &class, &sensing, keep.as_deref())
                }))
                .unwrap_or_else(|p| {
                    let mut r = blank(job, &wall);
                    r.message = format!("panic: {}", panic_message(p.as_ref()));
                    r
                });
                let ttg = rec
                    .time_to_goal_s
                    .map(|t| format!("{t:.2} s to goal"))
                    .unwrap_or_default();
                let msg: String = rec.message.chars().take(160).collect();
                say!(
                    "seed {:>6} {:<9} n={} {:<7} {:<17} {:>6.1} s wall  {}{}",
                    rec.seed,
                    rec.mode,
                    rec.robots,
                    rec.certificate,
                    verdict_name(rec.verdict),
                    rec.wall_s,
                    ttg,
                    if msg.is_empty() {
                        String::new()
                    } else {
                        format!("  {msg}")
                    }
                );
                if let Ok(mut r) = results.lock() {
                    r[k] = Some(rec);
                }
            });
        }
    });
    let runs: Vec<RunRecord> = results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .zip(&jobs)
        .map(|(r, job)| {
            r.unwrap_or_else(|| {
                let mut b = blank(job, &Instant::now());
                b.message = "the worker thread died".into();
                b
            })
        })
        .collect();
    let summary: Vec<ModeSummary> = modes
        .iter()
        .map(|&m| {
            let name = mode_name(m);
            summarise(
                name,
                &runs.iter().filter(|r| r.mode == name).collect::<Vec<_>>(),
            )
        })
        .collect();
    let wall_s = started.elapsed().as_secs_f64();
    let file = CampaignFile {
        format: "mmr-campaign/1",
        seeds: [range.start, range.end],
        modes: modes.iter().map(|&m| mode_name(m)).collect(),
        class: &class,
        sensing,
        workers,
        wall_s,
        summary: summary.clone(),
        runs: &runs,
    };
    write_json(&out.join("campaign.json"), &file)?;
    let tbl = table(&summary);
    let mut md = format!(
        "# mmr campaign: seeds {}..{}\n\n{tbl}\n",
        range.start, range.end
    );
    let failures: Vec<&RunRecord> = runs
        .iter()
        .filter(|r| !matches!(r.verdict, Verdict::Reached | Verdict::NoPathCertified))
        .collect();
    if !failures.is_empty() {
        md.push_str("\n## Failures\n\n| seed | mode | n | certificate | verdict | message |\n|---|---|---|---|---|---|\n");
        for r in &failures {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} |\n",
                r.seed,
                r.mode,
                r.robots,
                r.certificate,
                verdict_name(r.verdict),
                r.message.replace('|', "\\|").replace('\n', " ")
            ));
        }
    }
    write_text(&out.join("campaign.md"), &md)?;
    say!("");
    say!("{}", tbl.trim_end());
    say!("");
    say!(
        "time          {:.1} s wall, {:.1} s per run on average over {} workers",
        wall_s,
        runs.iter().map(|r| r.wall_s).sum::<f64>() / runs.len().max(1) as f64,
        workers
    );
    say!(
        "wrote         {}, {}",
        out.join("campaign.json").display(),
        out.join("campaign.md").display()
    );
    Ok(())
}
