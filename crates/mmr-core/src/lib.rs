//! mmr-core: kinodynamic motion planning for a team of mobile manipulator robots (MMRs)
//! that carry one rigid object together (Patra, Sinha, Guha, *Kinodynamic Motion Planning
//! for Collaborative Object Transportation by Multiple Mobile Manipulators*).
//!
//! The pipeline, one module per stage, data flowing forward as plain values:
//! [`scenario`] -> [`regions`] (targeted seeding + IRIS) -> [`global_plan`] ->
//! [`reference`] -> [`nmpc`] -> [`simulation`]. [`sqp`] is the nonlinear-program solver both
//! optimizations use. [`formation`] is the kinematic model the planners share.

#![deny(missing_docs)]

/// Formation kinematic model: configuration layout, grasp constraints, Table 1 arm and
/// RPR mapping, collision shapes and convex-cone self-collision limits.
pub mod formation;
pub mod geometry;
pub mod global_plan;
pub mod nmpc;
pub mod reference;
pub mod regions;
pub mod scenario;
pub mod simulation;
/// Sparse SQP solver for nonlinear programs (formation poses, NMPC), QP subproblems by
/// Clarabel or the banded interior-point QP solver; and an interior-point method on the
/// NLP itself on the same banded normal equations (the NMPC's default).
pub mod sqp;
