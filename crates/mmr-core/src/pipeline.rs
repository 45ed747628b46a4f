//! The pipeline as one function per use: the offline stage (free-space decomposition,
//! global plan, reference trajectory) and the closed-loop run after it. The CLI, the
//! Python module, the tests and the benches call these instead of chaining the stages
//! themselves, so every caller runs the same sequence.
//!
//! Data flow forward only: this module imports the stages, no stage imports it.

use std::time::Instant;

use crate::global_plan::{self, GlobalPlan, PlanError};
use crate::nmpc::{HorizonSolution, NmpcPlanner};
use crate::reference::{self, ReferenceTrajectory};
use crate::regions::{self, FreeRegions, RegionError};
use crate::scenario::{PlannerAlgorithm, Scenario};
use crate::simulation::{self, SimulationError, SimulationResult};

/// What the offline stage produces for a scenario: the convex free regions, the global
/// plan through them and the reference trajectory the online planner tracks.
#[derive(Debug, Clone)]
pub struct Offline {
    /// The free-space decomposition (targeted seeds + IRIS).
    pub regions: FreeRegions,
    /// The global plan: formations at region intersections, shortest path.
    pub plan: GlobalPlan,
    /// The reference trajectory `p_r` (Bezier-smoothed path timed at `v_op`, one sample
    /// every `Tc`).
    pub reference: ReferenceTrajectory,
    /// Wall time of computing the reference (s); the regions and the plan carry their own.
    pub reference_s: f64,
}

/// Why a pipeline stage failed, by stage.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The free-space decomposition failed.
    #[error(transparent)]
    Regions(#[from] RegionError),
    /// The global plan failed (no path, infeasible formations, bad input).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The closed-loop simulation could not run (a planning outcome such as a collision
    /// is a [`SimulationResult`], not an error).
    #[error(transparent)]
    Simulation(#[from] SimulationError),
}

/// The offline stage of `scenario`: decompose, plan, reference.
pub fn offline(scenario: &Scenario) -> Result<Offline, PipelineError> {
    let regions = regions::decompose(scenario)?;
    plan_in(scenario, regions)
}

/// The offline stage after the decomposition: plan in the given regions (computed
/// earlier, e.g. read back from a regions.json), then the reference. With
/// `planner.algorithm: zhang` the plan is the Zhang et al. centralized layer's object path
/// ([`crate::baselines::zhang_path::plan`]), else mmr's global plan.
pub fn plan_in(scenario: &Scenario, regions: FreeRegions) -> Result<Offline, PipelineError> {
    let plan = match scenario.planner.algorithm {
        PlannerAlgorithm::Zhang => crate::baselines::zhang_path::plan(scenario, &regions)?,
        PlannerAlgorithm::Mmr | PlannerAlgorithm::AlonsoMora => {
            global_plan::plan(scenario, &regions)?
        }
    };
    Ok(with_plan(scenario, regions, plan))
}

/// The reference of a plan computed earlier: the last offline step alone.
pub fn with_plan(scenario: &Scenario, regions: FreeRegions, plan: GlobalPlan) -> Offline {
    let started = Instant::now();
    let reference = reference::for_plan(scenario, &regions, &plan);
    Offline {
        regions,
        plan,
        reference,
        reference_s: started.elapsed().as_secs_f64(),
    }
}

/// The closed-loop run of `scenario` after its offline stage
/// ([`simulation::simulate`]).
pub fn simulate(scenario: &Scenario, offline: &Offline) -> Result<SimulationResult, PipelineError> {
    simulate_observed(scenario, offline, &mut |_, _| {})
}

/// [`simulate`], calling `observer` after every horizon solve
/// ([`simulation::simulate_observed`], e.g. to export the horizon problems).
pub fn simulate_observed(
    scenario: &Scenario,
    offline: &Offline,
    observer: &mut dyn FnMut(&NmpcPlanner, &HorizonSolution),
) -> Result<SimulationResult, PipelineError> {
    Ok(simulation::simulate_observed(
        scenario,
        &offline.regions,
        &offline.plan,
        &offline.reference,
        observer,
    )?)
}

/// The whole pipeline, what `mmr run` does: [`offline`], then [`simulate`].
pub fn run(scenario: &Scenario) -> Result<(Offline, SimulationResult), PipelineError> {
    let offline = offline(scenario)?;
    let result = simulate(scenario, &offline)?;
    Ok((offline, result))
}
