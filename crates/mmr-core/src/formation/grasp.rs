//! Grasp constraints (Eqn. gpco, "Grasp Constraints"), three smooth equalities per robot:
//!
//! ```text
//! g_3i   = x_i + q_i2 cos(phi_i + q_i1) - p_x - (cos psi r_ix - sin psi r_iy)   (gpc, x)
//! g_3i+1 = y_i + q_i2 sin(phi_i + q_i1) - p_y - (sin psi r_ix + cos psi r_iy)   (gpc, y)
//! g_3i+2 = phi_i + q_i1 + q_i3 - psi - gamma_i - pi                             (gpo)
//! ```
//!
//! No angle wrapping is applied to `g_3i+2`; it is an exact smooth equality.
//!
//! # Sparse conventions
//! * Rows are 0-based within this constraint block (`3 i + k`, `k = 0, 1, 2`); add your
//!   own row offset. Columns are indices in the enclosing decision vector, i.e. already
//!   include [`FormationLayout::offset`].
//! * The Jacobian pattern is fixed (independent of `X`): 6 + 6 + 4 = 16 entries per
//!   robot, in the order of [`GraspConstraints::jacobian_pattern`]; entries whose value
//!   happens to be 0 are still listed. No duplicates.
//! * The Hessian of `sum_k lambda_k g_k` is given as the **lower triangle** (`row >= col`)
//!   with a fixed pattern: first the single shared `(psi, psi)` entry (summed over all
//!   robots), then per robot `(phi,phi), (q1,phi), (q1,q1), (q2,phi), (q2,q1)`. No
//!   duplicates, so `1 + 5 n` entries.

use super::config::GraspConfig;
use super::error::FormationError;
use super::layout::FormationLayout;

/// The grasp equalities of a team, bound to a variable layout.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspConstraints {
    /// Variable layout (defines the column indices).
    pub layout: FormationLayout,
    /// Grasp points `^o r_i` (m) and angles `gamma_i` (rad) in the object frame.
    pub grasps: Vec<GraspConfig>,
}

/// Number of grasp equalities per robot.
pub const GRASP_ROWS_PER_ROBOT: usize = 3;
/// Jacobian nonzeros per robot.
pub const GRASP_JAC_NNZ_PER_ROBOT: usize = 16;

impl GraspConstraints {
    /// Binds the grasps to a layout with `layout.n_robots == grasps.len()`.
    pub fn new(layout: FormationLayout, grasps: Vec<GraspConfig>) -> Result<Self, FormationError> {
        if layout.n_robots != grasps.len() {
            return Err(FormationError::CountMismatch {
                what: "grasps for the layout",
                expected: layout.n_robots,
                got: grasps.len(),
            });
        }
        Ok(GraspConstraints { layout, grasps })
    }

    /// Number of equalities, `3 n`.
    pub fn n_constraints(&self) -> usize {
        GRASP_ROWS_PER_ROBOT * self.grasps.len()
    }

    fn check_len(&self, v: &[f64]) -> Result<(), FormationError> {
        if v.len() < self.layout.offset + self.layout.len() {
            return Err(FormationError::DimensionMismatch {
                what: "decision vector (too short for the formation layout)",
                expected: self.layout.offset + self.layout.len(),
                got: v.len(),
            });
        }
        Ok(())
    }

    /// Constraint values `g(X)` written to `out` (length `3 n`).
    pub fn values_into(&self, v: &[f64], out: &mut [f64]) -> Result<(), FormationError> {
        self.check_len(v)?;
        if out.len() != self.n_constraints() {
            return Err(FormationError::DimensionMismatch {
                what: "grasp value output",
                expected: self.n_constraints(),
                got: out.len(),
            });
        }
        let l = &self.layout;
        let (px, py, psi) = (v[l.px()], v[l.py()], v[l.psi()]);
        let (sp, cp) = psi.sin_cos();
        for (i, g) in self.grasps.iter().enumerate() {
            let (xi, yi, phi, q1, q2, q3) = (
                v[l.x(i)],
                v[l.y(i)],
                v[l.phi(i)],
                v[l.q1(i)],
                v[l.q2(i)],
                v[l.q3(i)],
            );
            let (st, ct) = (phi + q1).sin_cos();
            let [rx, ry] = g.point;
            out[3 * i] = xi + q2 * ct - px - (cp * rx - sp * ry);
            out[3 * i + 1] = yi + q2 * st - py - (sp * rx + cp * ry);
            out[3 * i + 2] = phi + q1 + q3 - psi - g.angle - std::f64::consts::PI;
        }
        Ok(())
    }

    /// Constraint values `g(X)` (length `3 n`).
    pub fn values(&self, v: &[f64]) -> Result<Vec<f64>, FormationError> {
        let mut out = vec![0.0; self.n_constraints()];
        self.values_into(v, &mut out)?;
        Ok(out)
    }

    /// Max-norm of `g(X)`.
    pub fn residual_max(&self, v: &[f64]) -> Result<f64, FormationError> {
        Ok(self.values(v)?.iter().fold(0.0, |m, x| m.max(x.abs())))
    }

    /// Fixed Jacobian sparsity pattern `(row, col)`, 16 entries per robot: row `3i`:
    /// `px, psi, x_i, phi_i, q_i1, q_i2`; row `3i+1`: `py, psi, y_i, phi_i, q_i1, q_i2`;
    /// row `3i+2`: `psi, phi_i, q_i1, q_i3`.
    pub fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let l = &self.layout;
        let mut p = Vec::with_capacity(GRASP_JAC_NNZ_PER_ROBOT * self.grasps.len());
        for i in 0..self.grasps.len() {
            let (r0, r1, r2) = (3 * i, 3 * i + 1, 3 * i + 2);
            p.extend_from_slice(&[
                (r0, l.px()),
                (r0, l.psi()),
                (r0, l.x(i)),
                (r0, l.phi(i)),
                (r0, l.q1(i)),
                (r0, l.q2(i)),
                (r1, l.py()),
                (r1, l.psi()),
                (r1, l.y(i)),
                (r1, l.phi(i)),
                (r1, l.q1(i)),
                (r1, l.q2(i)),
                (r2, l.psi()),
                (r2, l.phi(i)),
                (r2, l.q1(i)),
                (r2, l.q3(i)),
            ]);
        }
        p
    }

    /// Jacobian values in the order of [`Self::jacobian_pattern`] written to `out`.
    pub fn jacobian_values_into(&self, v: &[f64], out: &mut [f64]) -> Result<(), FormationError> {
        self.check_len(v)?;
        let nnz = GRASP_JAC_NNZ_PER_ROBOT * self.grasps.len();
        if out.len() != nnz {
            return Err(FormationError::DimensionMismatch {
                what: "grasp Jacobian output",
                expected: nnz,
                got: out.len(),
            });
        }
        let l = &self.layout;
        let (sp, cp) = v[l.psi()].sin_cos();
        for (i, g) in self.grasps.iter().enumerate() {
            let (phi, q1, q2) = (v[l.phi(i)], v[l.q1(i)], v[l.q2(i)]);
            let (st, ct) = (phi + q1).sin_cos();
            let [rx, ry] = g.point;
            let o = &mut out[GRASP_JAC_NNZ_PER_ROBOT * i..GRASP_JAC_NNZ_PER_ROBOT * (i + 1)];
            o.copy_from_slice(&[
                -1.0,
                sp * rx + cp * ry,
                1.0,
                -q2 * st,
                -q2 * st,
                ct,
                -1.0,
                -(cp * rx - sp * ry),
                1.0,
                q2 * ct,
                q2 * ct,
                st,
                -1.0,
                1.0,
                1.0,
                1.0,
            ]);
        }
        Ok(())
    }

    /// Jacobian as `(row, col, value)` triplets (pattern of [`Self::jacobian_pattern`]).
    pub fn jacobian_triplets(&self, v: &[f64]) -> Result<Vec<(usize, usize, f64)>, FormationError> {
        let mut vals = vec![0.0; GRASP_JAC_NNZ_PER_ROBOT * self.grasps.len()];
        self.jacobian_values_into(v, &mut vals)?;
        Ok(self
            .jacobian_pattern()
            .into_iter()
            .zip(vals)
            .map(|((r, c), x)| (r, c, x))
            .collect())
    }

    /// Fixed lower-triangle (`row >= col`) pattern of the Hessian of
    /// `sum_k lambda_k g_k`: `(psi, psi)` then per robot `(phi,phi), (q1,phi), (q1,q1),
    /// (q2,phi), (q2,q1)`; `1 + 5 n` entries, no duplicates.
    pub fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        let l = &self.layout;
        let mut p = Vec::with_capacity(1 + 5 * self.grasps.len());
        p.push((l.psi(), l.psi()));
        for i in 0..self.grasps.len() {
            p.extend_from_slice(&[
                (l.phi(i), l.phi(i)),
                (l.q1(i), l.phi(i)),
                (l.q1(i), l.q1(i)),
                (l.q2(i), l.phi(i)),
                (l.q2(i), l.q1(i)),
            ]);
        }
        p
    }

    /// Hessian values of `sum_k lambda_k g_k` (`lambda.len() == 3 n`) in the order of
    /// [`Self::hessian_pattern`], written to `out`.
    pub fn hessian_values_into(
        &self,
        v: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), FormationError> {
        self.check_len(v)?;
        if lambda.len() != self.n_constraints() {
            return Err(FormationError::DimensionMismatch {
                what: "grasp multipliers",
                expected: self.n_constraints(),
                got: lambda.len(),
            });
        }
        let nnz = 1 + 5 * self.grasps.len();
        if out.len() != nnz {
            return Err(FormationError::DimensionMismatch {
                what: "grasp Hessian output",
                expected: nnz,
                got: out.len(),
            });
        }
        let l = &self.layout;
        let (sp, cp) = v[l.psi()].sin_cos();
        let mut hpsi = 0.0;
        for (i, g) in self.grasps.iter().enumerate() {
            let (l0, l1) = (lambda[3 * i], lambda[3 * i + 1]);
            let [rx, ry] = g.point;
            // d2/dpsi2 of -(R r): +R r.
            hpsi += l0 * (cp * rx - sp * ry) + l1 * (sp * rx + cp * ry);
            let (phi, q1, q2) = (v[l.phi(i)], v[l.q1(i)], v[l.q2(i)]);
            let (st, ct) = (phi + q1).sin_cos();
            let hth = -q2 * (l0 * ct + l1 * st);
            let hq2 = -l0 * st + l1 * ct;
            out[1 + 5 * i..1 + 5 * (i + 1)].copy_from_slice(&[hth, hth, hth, hq2, hq2]);
        }
        out[0] = hpsi;
        Ok(())
    }

    /// Hessian of `sum_k lambda_k g_k` as lower-triangle `(row, col, value)` triplets.
    pub fn hessian_triplets(
        &self,
        v: &[f64],
        lambda: &[f64],
    ) -> Result<Vec<(usize, usize, f64)>, FormationError> {
        let mut vals = vec![0.0; 1 + 5 * self.grasps.len()];
        self.hessian_values_into(v, lambda, &mut vals)?;
        Ok(self
            .hessian_pattern()
            .into_iter()
            .zip(vals)
            .map(|((r, c), x)| (r, c, x))
            .collect())
    }
}
