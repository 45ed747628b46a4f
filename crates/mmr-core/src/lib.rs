//! mmr-core: kinodynamic motion planning for a team of mobile manipulator robots (MMRs)
//! that carry one rigid object together (Patra, Sinha, Guha, *Kinodynamic Motion Planning
//! for Collaborative Object Transportation by Multiple Mobile Manipulators*).
//!
//! The pipeline, one module per stage, data flowing forward as plain values:
//! [`scenario`] -> [`regions`] (targeted seeding + IRIS) -> [`global_plan`] ->
//! [`mod@reference`] -> [`nmpc`] -> [`simulation`]; [`pipeline`] runs them in that order for
//! every caller. [`optim`] is the optimisation layer (the SQP, the interior-point method,
//! the QP back-ends and the band linear algebra) both optimisations use. [`formation`] is the kinematic model the planners share.
//! [`estimation`] fuses noisy, delayed measurements of real robots into one grasp-consistent
//! formation estimate and holds the grasp between replans.
//! [`worlds`] draws random scenarios with a path certificate, for failure-rate campaigns.

#![deny(missing_docs)]

pub mod baselines;
pub mod estimation;
pub mod formation;
pub mod geometry;
pub mod global_plan;
pub mod io;
pub mod nmpc;
pub mod occupancy;
pub mod optim;
pub mod pipeline;
pub mod reference;
pub mod regions;
pub mod scenario;
pub mod simulation;
pub mod spatial;
/// Random worlds from an integer seed, with a planner-independent path certificate.
pub mod worlds;
