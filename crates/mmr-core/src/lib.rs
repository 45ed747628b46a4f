//! mmr-core: kinodynamic motion planning for a team of mobile manipulator robots (MMRs)
//! that carry one rigid object together (Patra, Sinha, Guha).

/// Sparse SQP solver for nonlinear programs (formation poses, NMPC), QP subproblems by Clarabel.
pub mod sqp;
