//! mmr-core: kinodynamic motion planning for a team of mobile manipulator robots (MMRs)
//! that carry one rigid object together (Patra, Sinha, Guha, *Kinodynamic Motion Planning
//! for Collaborative Object Transportation by Multiple Mobile Manipulators*).
//!
//! The pipeline, one module per stage, data flowing forward as plain values:
//! [`scenario`] -> [`regions`] (targeted seeding + IRIS) -> global path -> reference ->
//! NMPC -> simulation.

#![deny(missing_docs)]

pub mod geometry;
pub mod regions;
pub mod scenario;
