//! `mmr.ArmModel`: the 5-joint manipulator of Table 1 and the Appendix mapping between
//! its joint vector `q_f (5,)` and the planar model's RPR joints `[q1, q2, q3]`
//! ([`mmr_core::formation::ArmModel`]). Hardware adapters use it to turn planned RPR
//! joints into the arm's own joint commands and measured joint states back into RPR.

use crate::convert::{array1, array_nd, vector};
use crate::errors::{formation_error, input_error};
use mmr_core::formation::{self as core, DEFAULT_EE_HEIGHT_M};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;

/// The 5-joint arm (Table 1 read as base yaw, shoulder, elbow, wrist pitch, wrist roll;
/// see the core's `formation::arm` docs) and its Appendix RPR mapping at a constant,
/// top-down end-effector height.
#[pyclass(module = "mmr", name = "ArmModel", frozen, eq)]
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    inner: core::ArmModel,
}

#[pymethods]
impl ArmModel {
    /// An arm with the given link lengths (m); `wrist_roll_fixed` (rad) locks joint 5
    /// (then `q3` must be 0). Defaults are the paper's simulation arm. Raises
    /// `InputError` for a length outside `[0, 5]` m (`upper_arm` and `forearm` `> 0`: a
    /// link of zero length has no elbow) or a non-finite `wrist_roll_fixed`.
    #[new]
    #[pyo3(signature = (base_height = 0.070, upper_arm = 0.100, forearm = 0.125, gripper = 0.120, wrist_roll_fixed = None))]
    fn new(
        base_height: f64,
        upper_arm: f64,
        forearm: f64,
        gripper: f64,
        wrist_roll_fixed: Option<f64>,
    ) -> PyResult<Self> {
        for (name, v, positive) in [
            ("base_height", base_height, false),
            ("upper_arm", upper_arm, true),
            ("forearm", forearm, true),
            ("gripper", gripper, false),
        ] {
            let ok = v.is_finite() && (0.0..=5.0).contains(&v) && !(positive && v == 0.0);
            if !ok {
                let range = if positive { "(0, 5] m" } else { "[0, 5] m" };
                return Err(input_error(name, format!("{v} is out of range: a link length must be in {range} (an arm of up to 5 m)")));
            }
        }
        if let Some(w) = wrist_roll_fixed.filter(|w| !w.is_finite()) {
            return Err(input_error(
                "wrist_roll_fixed",
                format!("expected a finite angle (rad) or None, got {w}"),
            ));
        }
        Ok(ArmModel {
            inner: core::ArmModel {
                base_height,
                upper_arm,
                forearm,
                gripper,
                wrist_roll_fixed,
            },
        })
    }

    /// The simulation arm (Table 1, all five joints active).
    #[staticmethod]
    fn paper_sim() -> Self {
        ArmModel {
            inner: core::ArmModel::paper_sim(),
        }
    }

    /// The hardware arm: joint 5 fixed at 0, so its RPR `q3` is always 0.
    #[staticmethod]
    fn hardware() -> Self {
        ArmModel {
            inner: core::ArmModel::hardware(),
        }
    }

    /// Shoulder height above the mount plane, DH `d1` (m).
    #[getter]
    fn base_height(&self) -> f64 {
        self.inner.base_height
    }

    /// Shoulder-to-elbow length (m).
    #[getter]
    fn upper_arm(&self) -> f64 {
        self.inner.upper_arm
    }

    /// Elbow-to-wrist length (m).
    #[getter]
    fn forearm(&self) -> f64 {
        self.inner.forearm
    }

    /// Wrist-to-EE (gripper) length (m).
    #[getter]
    fn gripper(&self) -> f64 {
        self.inner.gripper
    }

    /// The angle joint 5 is locked at (rad), or `None` when it is active.
    #[getter]
    fn wrist_roll_fixed(&self) -> Option<f64> {
        self.inner.wrist_roll_fixed
    }

    /// Forward kinematics: the base-to-gripper homogeneous transform, shape (4, 4), of
    /// `qf (5,)` (rad; `qf[4]` is ignored when joint 5 is fixed).
    fn forward<'py>(
        &self,
        py: Python<'py>,
        qf: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let t = self.inner.forward(&vector::<5>(qf, "qf")?);
        let values: Vec<f64> = (0..4)
            .flat_map(|r| (0..4).map(move |c| t[(r, c)]))
            .collect();
        array_nd(py, &[4, 4], values)
    }

    /// Appendix forward mapping: `qf (5,)` to `[q1, q2, q3, height]`, shape (4,)
    /// (rad, m, rad, m).
    fn to_rpr<'py>(&self, qf: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let r = self.inner.to_rpr(&vector::<5>(qf, "qf")?);
        Ok(array1(qf.py(), &[r.q1, r.q2, r.q3, r.height]))
    }

    /// Appendix inverse mapping (top-down gripper, elbow-up branch): RPR joints at the EE
    /// height `height` (m, default `DEFAULT_EE_HEIGHT_M`) to `qf (5,)` (rad). Raises
    /// `FormationError` (kind `out_of_reach`, `yaw_not_reachable` or `non_finite`).
    #[pyo3(signature = (q1, q2, q3, height = DEFAULT_EE_HEIGHT_M))]
    // the Python method mirrors `ArmModel::from_rpr`, which reads the arm's lengths
    #[allow(clippy::wrong_self_convention)]
    fn from_rpr<'py>(
        &self,
        py: Python<'py>,
        q1: f64,
        q2: f64,
        q3: f64,
        height: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let qf = self
            .inner
            .from_rpr(q1, q2, q3, height)
            .map_err(|e| formation_error(py, &e))?;
        Ok(array1(py, &qf))
    }

    /// Horizontal reach interval `(q2_min, q2_max)` (m) of a top-down EE at `height`.
    #[pyo3(signature = (height = DEFAULT_EE_HEIGHT_M))]
    fn reach_at_height(&self, py: Python<'_>, height: f64) -> PyResult<(f64, f64)> {
        self.inner
            .reach_at_height(height)
            .map_err(|e| formation_error(py, &e))
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "ArmModel(base_height={}, upper_arm={}, forearm={}, gripper={}, wrist_roll_fixed={})",
            a.base_height,
            a.upper_arm,
            a.forearm,
            a.gripper,
            a.wrist_roll_fixed
                .map_or("None".to_string(), |v| v.to_string())
        )
    }
}
