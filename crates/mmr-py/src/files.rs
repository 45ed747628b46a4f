//! `mmr.load_regions` and `mmr.load_plan`: the regions.json and plan.json of the CLI
//! (`mmr_core::io`, formats `mmr-regions/1` and `mmr-plan/1`) read back for a scenario.

use std::path::PathBuf;
use std::sync::Arc;

use mmr_core::io::{PlanFile, RegionsFile};
use mmr_core::pipeline;
use pyo3::prelude::*;

use crate::errors::input_error;
use crate::plan::GlobalPlan;
use crate::regions::FreeRegions;
use crate::scenario::Scenario;

/// The regions of a regions.json written by `mmr regions` for the same scenario (world,
/// team, region and planner settings, seed). Raises `InputError` (argument `path`) for an
/// unreadable file, another format or a file of another scenario.
#[pyfunction]
pub fn load_regions(scenario: &Scenario, path: PathBuf) -> PyResult<FreeRegions> {
    let regions = RegionsFile::read(&path, &scenario.inner).map_err(|e| input_error("path", e))?;
    Ok(FreeRegions {
        inner: Arc::new(regions),
    })
}

/// The regions and the global plan (with its reference) of a plan.json written by
/// `mmr plan` for the same scenario. Raises `InputError` (argument `path`) like
/// `load_regions`.
#[pyfunction]
pub fn load_plan(scenario: &Scenario, path: PathBuf) -> PyResult<(FreeRegions, GlobalPlan)> {
    let (regions, plan) =
        PlanFile::read(&path, &scenario.inner).map_err(|e| input_error("path", e))?;
    let offline = pipeline::with_plan(&scenario.inner, regions, plan);
    Ok((
        FreeRegions {
            inner: Arc::new(offline.regions),
        },
        GlobalPlan {
            inner: Arc::new(offline.plan),
            reference: Arc::new(offline.reference),
        },
    ))
}
