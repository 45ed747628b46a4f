//! The planners of the paper's comparisons ("Comparative Analysis"), run by the same
//! simulator as mmr's own ([`crate::simulation`], `planner.algorithm` in the scenario).

pub mod alonso_mora;
pub mod position_time;

pub use alonso_mora::{AlonsoMoraError, AlonsoMoraHorizon, AlonsoMoraPlanner, AlonsoMoraStatus};
