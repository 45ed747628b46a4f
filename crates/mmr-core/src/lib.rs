//! mmr-core: kinodynamic motion planning for a team of mobile manipulator robots (MMRs)
//! that carry one rigid object together (Patra, Sinha, Guha).

/// Formation kinematic model: configuration layout, grasp constraints, Table 1 arm and
/// RPR mapping, collision shapes and convex-cone self-collision limits.
pub mod formation;
