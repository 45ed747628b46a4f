//! Reader types for `plan.json` (written by `mmr plan`) and `run.json` (written by
//! `mmr run`). Unknown fields are ignored, so the renderer keeps working while the writers
//! grow new fields; the fields it reads are checked as strictly as the scenario loader
//! checks a scenario: the embedded scenario is validated, every coordinate lies in the
//! scenario's coordinate range, a run has its `reference`, `horizons`, `summary` and an
//! `outcome` the simulation can write, and its dynamic obstacles are the scenario's in
//! number and radius at every step.

use crate::error::{RenderError, Result};
use mmr_core::geometry::Point2;
use mmr_core::scenario::validate as ranges;
use mmr_core::scenario::Scenario;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One convex free region, as far as drawing needs it.
#[derive(Debug, Clone, Deserialize)]
pub struct RegionRecord {
    /// Counter-clockwise vertices (m).
    pub vertices: Vec<Point2>,
    /// `"targeted"`, `"random"` or `"endpoint"` (empty when absent).
    #[serde(default)]
    pub kind: String,
}

/// One formation node of the global plan.
#[derive(Debug, Clone, Deserialize)]
pub struct NodeRecord {
    /// Object pose `[x, y, psi]`.
    pub object: [f64; 3],
    /// Per robot `[x, y, phi, q1, q2, q3]`.
    pub robots: Vec<[f64; 6]>,
}

/// The global plan: what `plan.json` holds (and what `run.json` embeds as `plan`).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct PlanRecord {
    /// Every feasible formation node.
    #[serde(default)]
    pub nodes: Vec<NodeRecord>,
    /// Node indices from start to goal.
    #[serde(default)]
    pub path: Vec<usize>,
    /// The region each path edge runs in.
    #[serde(default)]
    pub path_regions: Vec<usize>,
    /// `[t, x, y, psi]` samples of the reference every `Tc`.
    #[serde(default)]
    pub reference: Vec<[f64; 4]>,
    /// Duration of the reference (s).
    #[serde(default)]
    pub reference_duration_s: f64,
}

/// A parsed `plan.json`.
#[derive(Debug, Clone)]
pub struct PlanFile {
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The free regions.
    pub regions: Vec<RegionRecord>,
    /// The plan.
    pub plan: PlanRecord,
}

/// One simulation step of `run.json` (every `Tc`).
#[derive(Debug, Clone, Deserialize)]
pub struct Step {
    /// Time (s).
    pub t: f64,
    /// Object pose `[x, y, psi]`.
    pub object: [f64; 3],
    /// Per robot `[x, y, phi, q1, q2, q3]`.
    pub robots: Vec<[f64; 6]>,
    /// Per robot inputs `[vx, vy, omega, q1dot, q2dot, q3dot]` (may be absent).
    #[serde(default)]
    pub controls: Vec<Vec<f64>>,
    /// Dynamic obstacles `[x, y, r]` at this time.
    #[serde(default)]
    pub dynamic_obstacles: Vec<[f64; 3]>,
    /// The simulation's smallest real-shape distance to the static obstacles and bounds
    /// over the step (m), where the writer gave it.
    #[serde(default)]
    pub static_margin_m: Option<f64>,
    /// The same to the moving obstacles (m); `null` or absent without any.
    #[serde(default)]
    pub dynamic_margin_m: Option<f64>,
    /// Max-norm of the grasp residual (m / rad), where the writer gave it.
    #[serde(default)]
    pub grasp_residual: Option<f64>,
}

/// One NMPC horizon solve.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Horizon {
    /// Time of the solve (s).
    #[serde(default)]
    pub t: f64,
    /// Wall time of the solve (s).
    #[serde(default)]
    pub solve_s: f64,
    /// The method whose solve gave the plan (`interior_point` or `sqp`).
    #[serde(default)]
    pub method: String,
    /// Newton iterations of the interior-point method.
    #[serde(default)]
    pub newton_iterations: u64,
    /// SQP iterations.
    #[serde(default)]
    pub sqp_iterations: u64,
    /// Factorisations (`newton_iterations + qp_iterations`).
    #[serde(default)]
    pub factorisations: u64,
    /// Solver status.
    #[serde(default)]
    pub status: String,
    /// The Alonso-Mora et al. baseline's free area around the formation at the solve
    /// (its position-time region's section; counter-clockwise vertices, m).
    #[serde(default)]
    pub alonso_mora_region: Option<Vec<Point2>>,
}

/// A parsed `run.json`.
#[derive(Debug, Clone)]
pub struct RunFile {
    /// The resolved scenario.
    pub scenario: Scenario,
    /// The free regions (empty if the file has none).
    pub regions: Vec<RegionRecord>,
    /// The plan (default if the file has none).
    pub plan: PlanRecord,
    /// The simulation steps, in time order.
    pub steps: Vec<Step>,
    /// The horizon solves.
    pub horizons: Vec<Horizon>,
    /// The outcome as written (string or object), `null` if absent.
    pub outcome: Value,
    /// The summary as written, `null` if absent.
    pub summary: Value,
}

/// What a file given to `mmr render` turned out to be.
#[derive(Debug, Clone)]
pub enum Input {
    /// A `plan.json`.
    Plan(PlanFile),
    /// A `run.json`.
    Run(RunFile),
}

fn typed<T: DeserializeOwned>(path: &Path, value: Value, field: &str) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let at = e.path().to_string();
        let at = if at == "." {
            field.to_string()
        } else if field.is_empty() || at.starts_with('[') {
            format!("{field}{at}")
        } else {
            format!("{field}.{at}")
        };
        RenderError::Parse {
            path: path.to_path_buf(),
            message: format!("field `{at}`: {}", e.into_inner()),
        }
    })
}

/// The regions, given either as an array of regions or as an object with a `regions`
/// array (the `regions.json` layout).
fn regions_of(path: &Path, v: Option<Value>) -> Result<Vec<RegionRecord>> {
    match v {
        None | Some(Value::Null) => Ok(Vec::new()),
        Some(Value::Object(mut m)) => match m.remove("regions") {
            Some(r) => typed(path, r, "regions.regions"),
            None => Ok(Vec::new()),
        },
        Some(other) => typed(path, other, "regions"),
    }
}

fn scenario_of(path: &Path, v: Option<Value>) -> Result<Scenario> {
    let v = v.ok_or_else(|| RenderError::Parse {
        path: path.to_path_buf(),
        message: "missing field `scenario`".into(),
    })?;
    let s: Scenario = typed(path, v, "scenario")?;
    s.validate().map_err(|e| RenderError::Invalid {
        path: path.to_path_buf(),
        message: format!("scenario: {e}"),
    })?;
    Ok(s)
}

impl Input {
    /// Reads and classifies `path`: a file with `steps` is a run, one with `reference`
    /// or `nodes` a plan.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| RenderError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json_str(&text, path)
    }

    /// Parses JSON text; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &Path) -> Result<Self> {
        let value: Value = serde_json::from_str(text).map_err(|e| RenderError::Parse {
            path: origin.to_path_buf(),
            message: format!("not valid JSON: {e}"),
        })?;
        Self::from_value(value, origin)
    }

    /// Classifies and converts an already parsed JSON value.
    pub fn from_value(value: Value, origin: &Path) -> Result<Self> {
        let path = origin;
        let Value::Object(mut m) = value else {
            return Err(RenderError::Parse {
                path: path.to_path_buf(),
                message: "expected a JSON object (a plan.json or run.json)".into(),
            });
        };
        // the versioned formats of mmr_core::io; a file without `format` is read as the
        // current one
        if let Some(format) = m.get("format") {
            let expected = if m.contains_key("steps") {
                mmr_core::io::RUN_FORMAT
            } else {
                mmr_core::io::PLAN_FORMAT
            };
            if format.as_str() != Some(expected) {
                return Err(RenderError::Parse {
                    path: path.to_path_buf(),
                    message: format!("format is {format}, expected \"{expected}\""),
                });
            }
        }
        if m.contains_key("steps") {
            let scenario = scenario_of(path, m.remove("scenario"))?;
            let mut plan_value = m.remove("plan");
            // Regions may sit at the top level or inside `plan`.
            let regions_value = m.remove("regions").or_else(|| {
                plan_value
                    .as_mut()
                    .and_then(|p| p.as_object_mut())
                    .and_then(|p| p.remove("regions"))
            });
            let regions = regions_of(path, regions_value)?;
            let plan: PlanRecord = match plan_value {
                None | Some(Value::Null) => PlanRecord::default(),
                Some(p) => typed(path, p, "plan")?,
            };
            let steps: Vec<Step> = typed(path, m.remove("steps").unwrap_or(Value::Null), "steps")?;
            let horizons: Vec<Horizon> = match m.remove("horizons") {
                None | Some(Value::Null) => {
                    return Err(invalid(
                        path,
                        "missing field `horizons` (the run's horizon solves)".into(),
                    ))
                }
                Some(h) => typed(path, h, "horizons")?,
            };
            let reference: Vec<[f64; 4]> =
                match m.remove("reference") {
                    None | Some(Value::Null) => return Err(invalid(
                        path,
                        "missing field `reference` (the run's reference samples [t, x, y, psi])"
                            .into(),
                    )),
                    Some(r) => typed(path, r, "reference")?,
                };
            if reference.is_empty() {
                return Err(invalid(
                    path,
                    "field `reference`: the run has no reference samples".into(),
                ));
            }
            check_reference(path, "reference", &reference)?;
            // the reference the run tracked is run.json's top-level `reference` (its `plan`
            // holds the nodes and the path): the figures draw it from the plan record
            let mut plan = plan;
            plan.reference_duration_s = reference.last().map_or(0.0, |r| r[0]);
            plan.reference = reference;
            let run = RunFile {
                scenario,
                regions,
                plan,
                steps,
                horizons,
                outcome: m.remove("outcome").unwrap_or(Value::Null),
                summary: m.remove("summary").unwrap_or(Value::Null),
            };
            run.check(path)?;
            Ok(Input::Run(run))
        } else if m.contains_key("reference") || m.contains_key("nodes") {
            let scenario = scenario_of(path, m.remove("scenario"))?;
            let regions = regions_of(path, m.remove("regions"))?;
            let plan: PlanRecord = typed(path, Value::Object(m), "")?;
            let file = PlanFile {
                scenario,
                regions,
                plan,
            };
            file.check(path)?;
            Ok(Input::Plan(file))
        } else {
            Err(RenderError::Parse {
                path: path.to_path_buf(),
                message: "neither a run.json (no field `steps`) nor a plan.json (no field `reference` or `nodes`)".into(),
            })
        }
    }
}

fn invalid(path: &Path, message: String) -> RenderError {
    RenderError::Invalid {
        path: PathBuf::from(path),
        message,
    }
}

/// The outcomes a run.json can hold: those `mmr run` writes
/// (`mmr_core::simulation::Outcome`), then the safety stops of the Python adapters' runner
/// (`mmr.adapters.RunLog.outcome`, written by `RunLog.to_run_dict`).
pub const OUTCOMES: [&str; 7] = [
    "reached_goal",
    "collision",
    "stopped",
    "timeout",
    "stale_measurement",
    "robot_lost",
    "watchdog",
];

/// `values` (x, y pairs at `xy`) of `field`: finite, coordinates within `range`.
fn check_numbers(
    path: &Path,
    field: &str,
    values: &[f64],
    xy: &[usize],
    range: &ranges::Range,
) -> Result<()> {
    for (i, &v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(
                path,
                format!("field `{field}[{i}]`: {v} is not a finite number"),
            ));
        }
        if xy.contains(&i) {
            range
                .check(&format!("{field}[{i}]"), v)
                .map_err(|e| invalid(path, e.to_string()))?;
        }
    }
    Ok(())
}

/// Reference samples `[t, x, y, psi]`: finite, in the coordinate range, time not going back.
fn check_reference(path: &Path, field: &str, reference: &[[f64; 4]]) -> Result<()> {
    for (k, r) in reference.iter().enumerate() {
        check_numbers(
            path,
            &format!("{field}[{k}]"),
            r,
            &[1, 2],
            &ranges::COORDINATE,
        )?;
        if k > 0 && r[0] < reference[k - 1][0] {
            return Err(invalid(
                path,
                format!(
                    "field `{field}[{k}][0]`: t = {} goes back in time (previous {})",
                    r[0],
                    reference[k - 1][0]
                ),
            ));
        }
    }
    Ok(())
}

fn check_plan(path: &Path, n: usize, plan: &PlanRecord, n_regions: usize) -> Result<()> {
    for (k, node) in plan.nodes.iter().enumerate() {
        if node.robots.len() != n {
            return Err(invalid(
                path,
                format!(
                    "plan node {k} has {} robots, the scenario's team has {n}",
                    node.robots.len()
                ),
            ));
        }
        check_numbers(
            path,
            &format!("plan.nodes[{k}].object"),
            &node.object,
            &[0, 1],
            &ranges::COORDINATE,
        )?;
        for (i, r) in node.robots.iter().enumerate() {
            check_numbers(
                path,
                &format!("plan.nodes[{k}].robots[{i}]"),
                r,
                &[0, 1],
                &ranges::COORDINATE,
            )?;
        }
    }
    if let Some(&k) = plan.path.iter().find(|&&k| k >= plan.nodes.len()) {
        return Err(invalid(
            path,
            format!(
                "path names node {k}, but there are only {} nodes",
                plan.nodes.len()
            ),
        ));
    }
    if n_regions > 0 {
        if let Some(&k) = plan.path_regions.iter().find(|&&k| k >= n_regions) {
            return Err(invalid(
                path,
                format!("path_regions names region {k}, but there are only {n_regions} regions"),
            ));
        }
    }
    check_reference(path, "reference", &plan.reference)?;
    Ok(())
}

impl PlanFile {
    fn check(&self, path: &Path) -> Result<()> {
        check_plan(
            path,
            self.scenario.team.n_robots(),
            &self.plan,
            self.regions.len(),
        )?;
        if self.plan.reference.is_empty() {
            return Err(invalid(path, "the plan has no reference samples".into()));
        }
        if self.plan.path.is_empty() {
            return Err(invalid(path, "the plan has an empty path".into()));
        }
        Ok(())
    }
}

impl RunFile {
    fn check(&self, path: &Path) -> Result<()> {
        let n = self.scenario.team.n_robots();
        check_plan(path, n, &self.plan, self.regions.len())?;
        if self.steps.is_empty() {
            return Err(invalid(path, "the run has no steps".into()));
        }
        match self.outcome.as_str() {
            Some(o) if OUTCOMES.contains(&o) => {}
            _ => {
                return Err(invalid(
                    path,
                    format!(
                        "field `outcome`: {} is not an outcome (one of {})",
                        self.outcome,
                        OUTCOMES.join(", ")
                    ),
                ))
            }
        }
        if !self.summary.is_object() {
            return Err(invalid(
                path,
                format!(
                    "field `summary`: expected the run's summary (an object), got {}",
                    if self.summary.is_null() {
                        "nothing".to_string()
                    } else {
                        self.summary.to_string()
                    }
                ),
            ));
        }
        let dynamic = &self.scenario.dynamic_obstacles;
        for (k, s) in self.steps.iter().enumerate() {
            if s.robots.len() != n {
                return Err(invalid(
                    path,
                    format!(
                        "steps[{k}] has {} robots, the scenario's team has {n}",
                        s.robots.len()
                    ),
                ));
            }
            if !s.t.is_finite() {
                return Err(invalid(
                    path,
                    format!("field `steps[{k}].t`: {} is not a finite time", s.t),
                ));
            }
            check_numbers(
                path,
                &format!("steps[{k}].object"),
                &s.object,
                &[0, 1],
                &ranges::COORDINATE,
            )?;
            for (i, r) in s.robots.iter().enumerate() {
                check_numbers(
                    path,
                    &format!("steps[{k}].robots[{i}]"),
                    r,
                    &[0, 1],
                    &ranges::COORDINATE,
                )?;
            }
            if s.dynamic_obstacles.len() != dynamic.len() {
                return Err(invalid(
                    path,
                    format!("field `steps[{k}].dynamic_obstacles`: {} obstacles, the scenario has {} (the count cannot change during a run)", s.dynamic_obstacles.len(), dynamic.len()),
                ));
            }
            for (d, o) in s.dynamic_obstacles.iter().enumerate() {
                let field = format!("steps[{k}].dynamic_obstacles[{d}]");
                check_numbers(path, &field, o, &[0, 1], &ranges::ESTIMATE_COORDINATE)?;
                if (o[2] - dynamic[d].radius).abs() > 1e-9 * dynamic[d].radius.max(1.0) {
                    return Err(invalid(path, format!("field `{field}[2]`: radius {} m, the scenario's dynamic_obstacles[{d}].radius is {} m", o[2], dynamic[d].radius)));
                }
            }
            if k > 0 && s.t < self.steps[k - 1].t {
                return Err(invalid(
                    path,
                    format!(
                        "steps[{k}].t = {} goes back in time (previous {})",
                        s.t,
                        self.steps[k - 1].t
                    ),
                ));
            }
        }
        Ok(())
    }
}
