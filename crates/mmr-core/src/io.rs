//! The files the pipeline writes and reads back, one versioned format each:
//!
//! | file | format | content |
//! |---|---|---|
//! | regions.json | [`REGIONS_FORMAT`] | [`RegionsFile`]: the scenario and its free regions |
//! | plan.json | [`PLAN_FORMAT`] | [`PlanFile`]: the scenario, its regions, the global plan and the reference |
//! | run.json | [`RUN_FORMAT`] | [`RunFile`]: the scenario, regions, plan, reference and the closed-loop run (written by `mmr run` and `mmr.Simulation.to_dict`, read by `mmr render`) |
//! | horizons.json | [`HORIZONS_FORMAT`] | every horizon problem of a run ([`crate::nmpc::export`]) |
//!
//! Every file names its format in a `format` field (`"mmr-<file>/<version>"`); the version
//! changes when a field is renamed, removed or changes meaning. regions.json and plan.json
//! also carry the `world_key` of their scenario ([`Scenario::world_key`], hexadecimal), so
//! that reading them back for another scenario fails ([`FileError::OtherScenario`]) instead
//! of planning in the wrong world. `mmr plan --regions FILE` and `mmr run --regions FILE`
//! or `--plan FILE` reuse them.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::global_plan::{DroppedIntersection, GlobalPlan, PlanNode, PlanTimings};
use crate::pipeline::Offline;
use crate::reference::ReferenceTrajectory;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;
use crate::simulation::{self, SimulationResult};

/// Format of regions.json.
pub const REGIONS_FORMAT: &str = "mmr-regions/1";
/// Format of plan.json.
pub const PLAN_FORMAT: &str = "mmr-plan/1";
/// Format of run.json.
pub const RUN_FORMAT: &str = "mmr-run/1";
/// Format of horizons.json ([`crate::nmpc::export::FORMAT`]).
pub const HORIZONS_FORMAT: &str = crate::nmpc::export::FORMAT;

/// Why a file could not be read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FileError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The file is not valid JSON of its format (the message names the field).
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong, and where.
        message: String,
    },
    /// The file has another format or version.
    #[error("{path}: format is {found:?}, expected {expected:?}")]
    Format {
        /// The file.
        path: String,
        /// Its `format` field.
        found: String,
        /// The format this build reads.
        expected: &'static str,
    },
    /// The file was computed for another scenario (world, team, region or planner
    /// settings, or random seed).
    #[error(
        "{path}: computed for another scenario (world key {found}, this scenario's is {expected})"
    )]
    OtherScenario {
        /// The file.
        path: String,
        /// The file's `world_key`.
        found: String,
        /// The scenario's.
        expected: String,
    },
}

/// The world key as written to files (16 hexadecimal digits).
fn key_text(scenario: &Scenario) -> String {
    format!("{:016x}", scenario.world_key())
}

/// regions.json: the scenario (defaults filled in) and its free-space decomposition.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RegionsFile {
    /// [`REGIONS_FORMAT`].
    pub format: String,
    /// [`Scenario::world_key`] of `scenario` (hexadecimal).
    pub world_key: String,
    /// The scenario the regions were computed for.
    pub scenario: Scenario,
    /// The decomposition (its fields at the top level of the file).
    #[serde(flatten)]
    pub regions: FreeRegions,
}

impl RegionsFile {
    /// The file of `regions`, computed for `scenario`.
    pub fn new(scenario: &Scenario, regions: &FreeRegions) -> Self {
        Self {
            format: REGIONS_FORMAT.to_string(),
            world_key: key_text(scenario),
            scenario: scenario.clone(),
            regions: regions.clone(),
        }
    }

    /// Reads a regions.json back for `scenario`: the regions, ready for
    /// [`crate::pipeline::plan_in`].
    pub fn read(path: &Path, scenario: &Scenario) -> Result<FreeRegions, FileError> {
        let file: RegionsFile = parse(path)?;
        check(
            path,
            &file.format,
            REGIONS_FORMAT,
            &file.world_key,
            scenario,
        )?;
        let mut regions = file.regions;
        regions.scenario_key = scenario.world_key();
        Ok(regions)
    }
}

/// run.json: the scenario, its convex obstacles and regions, the plan and reference, and
/// the closed-loop run (the renderer reads it, `mmr_render::RunFile`).
#[derive(Debug, Clone, Serialize)]
pub struct RunFile<'a> {
    /// [`RUN_FORMAT`].
    pub format: &'static str,
    /// The scenario run.
    pub scenario: &'a Scenario,
    /// The convex static obstacles the planners used.
    pub static_obstacles: &'a [crate::scenario::ConvexObstacle],
    /// Free area given up by convex hulls of non-convex obstacles (m^2).
    pub hull_added_area_m2: f64,
    /// The free regions.
    pub regions: &'a [crate::regions::FreeRegion],
    /// The global plan's nodes and path.
    pub plan: RunPlan<'a>,
    /// The reference `[t, x, y, psi]` every `Tc` (s, m, m, rad).
    pub reference: Vec<[f64; 4]>,
    /// Every `Tc` step of the run.
    pub steps: &'a [simulation::Step],
    /// Every horizon solve.
    pub horizons: &'a [simulation::HorizonRecord],
    /// Every replanning.
    pub replans: &'a [simulation::Replan],
    /// Why the run ended.
    pub outcome: simulation::Outcome,
    /// The run's figures.
    pub summary: &'a simulation::Summary,
}

/// The plan part of [`RunFile`].
#[derive(Debug, Clone, Serialize)]
pub struct RunPlan<'a> {
    /// Every feasible formation; node 0 is the start, node 1 the goal.
    pub nodes: &'a [PlanNode],
    /// The shortest path, node indices from start to goal.
    pub path: &'a [usize],
    /// The region each path edge runs through.
    pub path_regions: &'a [usize],
    /// Length of the path (m).
    pub path_length_m: f64,
}

impl<'a> RunFile<'a> {
    /// The run.json of `result`, run on `free`, `plan` and `reference` of `scenario`.
    pub fn new(
        scenario: &'a Scenario,
        free: &'a FreeRegions,
        plan: &'a GlobalPlan,
        reference: &ReferenceTrajectory,
        result: &'a SimulationResult,
    ) -> Self {
        RunFile {
            format: RUN_FORMAT,
            scenario,
            static_obstacles: &free.static_obstacles,
            hull_added_area_m2: free.hull_added_area_m2,
            regions: &free.regions,
            plan: RunPlan {
                nodes: &plan.nodes,
                path: &plan.path,
                path_regions: &plan.path_regions,
                path_length_m: plan.path_length_m,
            },
            reference: reference
                .samples
                .iter()
                .map(|s| [s.t, s.position[0], s.position[1], s.psi])
                .collect(),
            steps: &result.steps,
            horizons: &result.horizons,
            replans: &result.replans,
            outcome: result.outcome,
            summary: &result.summary,
        }
    }
}

/// Wall time of each offline step (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OfflineTimings {
    /// The decomposition.
    pub regions_s: f64,
    /// The formation pose optimizations of the global planner.
    pub formations_s: f64,
    /// The graph search.
    pub graph_s: f64,
    /// The reference trajectory.
    pub reference_s: f64,
    /// Everything, reading the scenario included.
    pub total_s: f64,
}

/// plan.json: the scenario, its decomposition, the global plan and the reference.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanFile {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// [`Scenario::world_key`] of `scenario` (hexadecimal).
    pub world_key: String,
    /// The scenario planned for.
    pub scenario: Scenario,
    /// The decomposition planned in (its fields at the top level: `regions`,
    /// `coverage`, `targeted_seeds`, ...).
    #[serde(flatten)]
    pub regions: FreeRegions,
    /// Every feasible formation; node 0 is the start, node 1 the goal.
    pub nodes: Vec<PlanNode>,
    /// The shortest path, node indices from start to goal.
    pub path: Vec<usize>,
    /// The region each path edge runs through.
    pub path_regions: Vec<usize>,
    /// Length of the path (m).
    pub path_length_m: f64,
    /// Intersections without a node, and why.
    pub dropped: Vec<DroppedIntersection>,
    /// Region pairs that overlap.
    pub intersections: usize,
    /// Intersections at which formations were optimised.
    pub evaluated_intersections: usize,
    /// Node pairs checked for an edge.
    pub edges_checked: usize,
    /// Formation pose optimizations run by the SQP.
    pub sqp_solves: usize,
    /// Radius of the disc about the object centre holding the formation (m).
    pub object_radius_m: f64,
    /// The reference `[t, x, y, psi]` every `Tc` (s, m, m, rad).
    pub reference: Vec<[f64; 4]>,
    /// Length of the smoothed path (m).
    pub reference_length_m: f64,
    /// Duration of the reference at `v_op` (s).
    pub reference_duration_s: f64,
    /// Wall time of each step (s).
    pub timings: OfflineTimings,
}

impl PlanFile {
    /// The file of an offline stage computed for `scenario`; `total_s` is the wall time of
    /// the whole stage (s).
    pub fn new(scenario: &Scenario, offline: &Offline, total_s: f64) -> Self {
        let (free, plan, reference) = (&offline.regions, &offline.plan, &offline.reference);
        Self {
            format: PLAN_FORMAT.to_string(),
            world_key: key_text(scenario),
            scenario: scenario.clone(),
            regions: free.clone(),
            nodes: plan.nodes.clone(),
            path: plan.path.clone(),
            path_regions: plan.path_regions.clone(),
            path_length_m: plan.path_length_m,
            dropped: plan.dropped.clone(),
            intersections: plan.intersections,
            evaluated_intersections: plan.evaluated_intersections,
            edges_checked: plan.edges_checked,
            sqp_solves: plan.sqp_solves,
            object_radius_m: plan.object_radius_m,
            reference: reference
                .samples
                .iter()
                .map(|s| [s.t, s.position[0], s.position[1], s.psi])
                .collect(),
            reference_length_m: reference.length_m,
            reference_duration_s: reference.duration_s,
            timings: OfflineTimings {
                regions_s: free.elapsed_s,
                formations_s: plan.timings.formations_s,
                graph_s: plan.timings.graph_s,
                reference_s: offline.reference_s,
                total_s,
            },
        }
    }

    /// Reads a plan.json back for `scenario`: its regions and global plan, ready for
    /// [`crate::pipeline::with_plan`] (which recomputes the reference, a pure function of
    /// the plan).
    pub fn read(path: &Path, scenario: &Scenario) -> Result<(FreeRegions, GlobalPlan), FileError> {
        let file: PlanFile = parse(path)?;
        check(path, &file.format, PLAN_FORMAT, &file.world_key, scenario)?;
        let key = scenario.world_key();
        let mut regions = file.regions;
        regions.scenario_key = key;
        let plan = GlobalPlan {
            nodes: file.nodes,
            path: file.path,
            path_regions: file.path_regions,
            path_length_m: file.path_length_m,
            dropped: file.dropped,
            intersections: file.intersections,
            evaluated_intersections: file.evaluated_intersections,
            edges_checked: file.edges_checked,
            sqp_solves: file.sqp_solves,
            object_radius_m: file.object_radius_m,
            timings: PlanTimings {
                formations_s: file.timings.formations_s,
                graph_s: file.timings.graph_s,
            },
            scenario_key: key,
        };
        Ok((regions, plan))
    }
}

/// Reads and parses a JSON file, naming the offending field on a parse error.
fn parse<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, FileError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| FileError::Read {
        path: name.clone(),
        message: e.to_string(),
    })?;
    let mut de = serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| FileError::Parse {
        path: name,
        message: e.to_string(),
    })
}

/// Checks a read file's format and world key.
fn check(
    path: &Path,
    format: &str,
    expected: &'static str,
    key: &str,
    scenario: &Scenario,
) -> Result<(), FileError> {
    if format != expected {
        return Err(FileError::Format {
            path: path.display().to_string(),
            found: format.to_string(),
            expected,
        });
    }
    let own = key_text(scenario);
    if key != own {
        return Err(FileError::OtherScenario {
            path: path.display().to_string(),
            found: key.to_string(),
            expected: own,
        });
    }
    Ok(())
}
