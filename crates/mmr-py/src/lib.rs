//! `mmr._mmr`: the native module of the `mmr` Python package, a thin layer over
//! [`mmr_core`]. Every class mirrors one core type and holds no logic of its own:
//! arguments are converted and shape-checked ([`convert`]), the core is called, and its
//! errors are mapped onto the Python exception hierarchy ([`errors`]).
//!
//! One file per pipeline stage: [`scenario`], [`regions`], [`formation`] (with the arm
//! mapping in [`arm`]), [`plan`], [`nmpc`] (online planner, horizons, fallback) and
//! [`simulation`] (closed loop), [`worlds`] (random worlds); [`estimation`] for real robots (state estimation,
//! formation feedback, true-state collision margins).

#![deny(missing_docs)]

pub mod arm;
pub mod convert;
pub mod errors;
pub mod estimation;
pub mod files;
pub mod formation;
pub mod nmpc;
pub mod plan;
pub mod regions;
pub mod scenario;
pub mod simulation;
pub mod worlds;

use pyo3::prelude::*;

/// The module initialiser: registers the classes, functions and exceptions.
#[pymodule]
fn _mmr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<scenario::DynamicObstacle>()?;
    m.add_class::<regions::FreeRegions>()?;
    m.add_class::<regions::FreeRegion>()?;
    m.add_class::<regions::Ellipse>()?;
    m.add_class::<regions::TargetedSeed>()?;
    m.add_class::<regions::ObstacleEdge>()?;
    m.add_class::<regions::DiscRoute>()?;
    m.add_function(wrap_pyfunction!(regions::decompose, m)?)?;
    m.add_class::<formation::FormationModel>()?;
    m.add_class::<plan::GlobalPlan>()?;
    m.add_class::<plan::PlanNode>()?;
    m.add_class::<plan::Reference>()?;
    m.add_class::<plan::NoPathCertificate>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_class::<arm::ArmModel>()?;
    m.add(
        "DEFAULT_EE_HEIGHT_M",
        mmr_core::formation::DEFAULT_EE_HEIGHT_M,
    )?;
    m.add_class::<nmpc::Nmpc>()?;
    m.add_class::<nmpc::Horizon>()?;
    m.add_class::<nmpc::Evasion>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::run, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::render, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::write_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(files::load_regions, m)?)?;
    m.add_function(wrap_pyfunction!(files::load_plan, m)?)?;
    m.add_class::<worlds::GeneratedWorld>()?;
    m.add_function(wrap_pyfunction!(worlds::generate_world, m)?)?;
    m.add_function(wrap_pyfunction!(worlds::world_class, m)?)?;
    m.add_class::<estimation::FormationEstimator>()?;
    m.add_class::<estimation::ObstacleFilter>()?;
    m.add_function(wrap_pyfunction!(estimation::feedback_rates, m)?)?;
    m.add_function(wrap_pyfunction!(estimation::collision_margins, m)?)?;
    Ok(())
}
