//! `mmr.FormationModel`: the formation kinematic model of a scenario's team
//! ([`mmr_core::formation::FormationModel`]).
//!
//! A formation configuration `X = [p_x, p_y, psi, q_1, ..., q_n]` is passed as the object
//! pose `pose` (shape (3,)) and the robot states `states` (shape (n, 6), rows
//! `[x, y, phi, q1, q2, q3]`); [`configuration`] joins the two into the core's flat `X`.

use crate::convert::{array1, array2, array_nd, rows, to_python_data, vector, Dim};
use crate::errors::formation_error;
use crate::scenario::Scenario;
use mmr_core::formation::{self as core, FormationLayout};
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;

/// Reads `pose` (3,) and `states` (n, 6) into the core's flat `X` (length `3 + 6 n`).
pub fn configuration(
    pose: &Bound<'_, PyAny>,
    states: &Bound<'_, PyAny>,
    n_robots: usize,
) -> PyResult<Vec<f64>> {
    let pose = vector::<3>(pose, "pose")?;
    let states = rows::<{ FormationLayout::ROBOT_DIM }>(states, "states", Dim::Fixed(n_robots))?;
    let mut x = Vec::with_capacity(FormationLayout::new(n_robots).len());
    x.extend_from_slice(&pose);
    x.extend(states.iter().flatten());
    Ok(x)
}

/// A formation configuration as numpy arrays: `(pose (3,), states (n, 6))`.
pub type Configuration<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Splits the core's flat `X` into `(pose (3,), states (n, 6))` arrays.
pub fn split_configuration<'py>(py: Python<'py>, x: &[f64]) -> PyResult<Configuration<'py>> {
    let (pose, states) = x.split_at(FormationLayout::OBJECT_DIM.min(x.len()));
    let states: Vec<[f64; FormationLayout::ROBOT_DIM]> = states
        .chunks_exact(FormationLayout::ROBOT_DIM)
        .map(|c| {
            let mut row = [0.0; FormationLayout::ROBOT_DIM];
            row.copy_from_slice(c);
            row
        })
        .collect();
    Ok((array1(py, pose), array2(py, &states)?))
}

/// The formation kinematic model of a team: grasp constraints, admissible joint boxes
/// (with the convex-cone self-collision limits), collision circles and footprints.
#[pyclass(module = "mmr", name = "FormationModel", frozen)]
#[derive(Debug, Clone)]
pub struct FormationModel {
    inner: core::FormationModel,
}

impl FormationModel {
    fn x(&self, pose: &Bound<'_, PyAny>, states: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        configuration(pose, states, self.inner.n_robots())
    }

    /// `X` with the given object pose and all robot states zero (for functions of the
    /// pose only).
    fn pose_only(&self, pose: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        let mut x = vec![0.0; self.inner.layout().len()];
        x[..3].copy_from_slice(&vector::<3>(pose, "pose")?);
        Ok(x)
    }

    /// Applies `f` to every robot and stacks the 2D points into an (n, 2) array.
    fn per_robot<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(usize) -> Result<[f64; 2], core::FormationError>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let points = (0..self.inner.n_robots())
            .map(&f)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| formation_error(py, &e))?;
        array2(py, &points)
    }
}

#[pymethods]
impl FormationModel {
    /// Builds the model of `scenario`'s team (validated, self-collision limits derived).
    #[new]
    fn new(py: Python<'_>, scenario: &Scenario) -> PyResult<Self> {
        core::FormationModel::new(&scenario.inner.team)
            .map(|inner| FormationModel { inner })
            .map_err(|e| formation_error(py, &e))
    }

    /// Number of robots n.
    #[getter]
    fn n_robots(&self) -> usize {
        self.inner.n_robots()
    }

    /// The team configuration as plain Python data.
    #[getter]
    fn team<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, self.inner.config())
    }

    /// Base circle radius `r_base` (m).
    #[getter]
    fn r_base(&self) -> f64 {
        self.inner.r_base()
    }

    /// Furthest footprint vertex from the arm mount `r_v` (m).
    #[getter]
    fn r_v(&self) -> f64 {
        self.inner.r_v()
    }

    /// Object circle radius `r_obj` (m).
    #[getter]
    fn r_obj(&self) -> f64 {
        self.inner.r_obj()
    }

    /// Arm circle radius `r_arm` (m).
    #[getter]
    fn r_arm(&self) -> f64 {
        self.inner.r_arm()
    }

    /// Fraction of the arm at which the arm circle sits.
    #[getter]
    fn arm_shift(&self) -> f64 {
        self.inner.arm_shift()
    }

    /// Base footprint in the base frame (CCW), shape (k, 2) (m).
    #[getter]
    fn footprint<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, self.inner.footprint())
    }

    /// Object polygon in the object frame (CCW), shape (k, 2) (m).
    #[getter]
    fn object_polygon<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, self.inner.object_polygon())
    }

    /// Admissible joint boxes (physical limits with the cone modification), shape
    /// (n, 3, 2): `[robot, (q1, q2, q3), (lower, upper)]`.
    #[getter]
    fn admissible_boxes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let boxes = self.inner.admissible_boxes();
        let values = boxes
            .iter()
            .flat_map(|b| [b.q1, b.q2, b.q3])
            .flat_map(|l| [l.lower, l.upper])
            .collect();
        array_nd(py, &[boxes.len(), 3, 2], values)
    }

    /// Physical joint limits of every robot, shape (3, 2): `[(q1, q2, q3), (lower, upper)]`.
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let r = &self.inner.config().robot;
        array2(py, &[r.q1, r.q2, r.q3].map(|l| [l.lower, l.upper]))
    }

    /// Control bounds of every robot, shape (6, 2): rows `vx, vy, omega, q1dot, q2dot,
    /// q3dot`, columns `(lower, upper)` (m/s, rad/s).
    #[getter]
    fn input_bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (lo, hi) = self.inner.config().robot.input_bounds();
        let rows: Vec<[f64; 2]> = lo.iter().zip(hi).map(|(&l, h)| [l, h]).collect();
        array2(py, &rows)
    }

    /// The configuration holding the object at `pose` (3,) with arm joints `joints`
    /// (n, 3) rows `[q1, q2, q3]`, satisfying the grasp constraints exactly. Returns
    /// `(pose (3,), states (n, 6))`.
    // The core's `formation_from_object_pose`; the name says what it is built from.
    #[allow(clippy::wrong_self_convention)]
    fn from_object_pose<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        joints: &Bound<'py, PyAny>,
    ) -> PyResult<Configuration<'py>> {
        let n = self.inner.n_robots();
        let pose = vector::<3>(pose, "pose")?;
        let joints = rows::<3>(joints, "joints", Dim::Fixed(n))?;
        let x = self
            .inner
            .formation_from_object_pose(pose, &joints)
            .map_err(|e| formation_error(py, &e))?;
        split_configuration(py, &x)
    }

    /// Max-norm of the grasp constraint residual (m / rad).
    fn grasp_residual(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
    ) -> PyResult<f64> {
        self.inner
            .grasp_residual(&self.x(pose, states)?)
            .map_err(|e| formation_error(py, &e))
    }

    /// Raises `FormationError` (kind `grasp_violated`) if a robot's grasp residual exceeds
    /// `tolerance`.
    fn check_grasp(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        tolerance: f64,
    ) -> PyResult<()> {
        self.inner
            .check_grasp(
                &self.x(pose, states)?,
                crate::errors::tolerance_argument(tolerance, "tolerance")?,
            )
            .map_err(|e| formation_error(py, &e))
    }

    /// Raises `FormationError` (kind `joint_limit_violated`) if an arm joint leaves its
    /// admissible box by more than `tolerance`.
    #[pyo3(signature = (pose, states, tolerance = 0.0))]
    fn check_joint_limits(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        states: &Bound<'_, PyAny>,
        tolerance: f64,
    ) -> PyResult<()> {
        self.inner
            .check_joint_limits(
                &self.x(pose, states)?,
                crate::errors::tolerance_argument(tolerance, "tolerance")?,
            )
            .map_err(|e| formation_error(py, &e))
    }

    /// Raises `FormationError` (kind `joint_limit_violated`) if a control in `controls`
    /// (n, 6) leaves its bounds by more than `tolerance`.
    #[pyo3(signature = (controls, tolerance = 0.0))]
    fn check_inputs(
        &self,
        py: Python<'_>,
        controls: &Bound<'_, PyAny>,
        tolerance: f64,
    ) -> PyResult<()> {
        let n = self.inner.n_robots();
        let u = rows::<{ FormationLayout::INPUT_DIM }>(controls, "controls", Dim::Fixed(n))?;
        let flat: Vec<f64> = u.iter().flatten().copied().collect();
        self.inner
            .check_inputs(
                &flat,
                crate::errors::tolerance_argument(tolerance, "tolerance")?,
            )
            .map_err(|e| formation_error(py, &e))
    }

    /// End-effector positions, shape (n, 2) (m).
    fn ee_positions<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let x = self.x(pose, states)?;
        self.per_robot(py, |i| self.inner.ee_position(&x, i))
    }

    /// Base footprints in the world frame, shape (n, k, 2) (m).
    fn base_footprints<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let x = self.x(pose, states)?;
        let n = self.inner.n_robots();
        let k = self.inner.footprint().len();
        let mut values = Vec::with_capacity(n * k * 2);
        for i in 0..n {
            let polygon = self
                .inner
                .base_footprint_world(&x, i)
                .map_err(|e| formation_error(py, &e))?;
            values.extend(polygon.iter().flatten());
        }
        array_nd(py, &[n, k, 2], values)
    }

    /// Object polygon in the world frame at `pose` (3,), shape (k, 2) (m).
    fn object_polygon_world<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let polygon = self
            .inner
            .object_polygon_world(&self.pose_only(pose)?)
            .map_err(|e| formation_error(py, &e))?;
        array2(py, &polygon)
    }

    /// Arm segments (mount, EE) of every robot, shape (n, 2, 2) (m).
    fn arm_segments<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let x = self.x(pose, states)?;
        let n = self.inner.n_robots();
        let mut values = Vec::with_capacity(n * 4);
        for i in 0..n {
            let (a, b) = self
                .inner
                .arm_segment(&x, i)
                .map_err(|e| formation_error(py, &e))?;
            values.extend([a[0], a[1], b[0], b[1]]);
        }
        array_nd(py, &[n, 2, 2], values)
    }

    /// Base collision circles: `(centres (n, 2), radius r_base)` (m).
    fn base_circles<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64)> {
        let x = self.x(pose, states)?;
        let centres = self.per_robot(py, |i| self.inner.base_circle(&x, i).map(|c| c.centre))?;
        Ok((centres, self.inner.r_base()))
    }

    /// Arm collision circles: `(centres (n, 2), radius r_arm)` (m).
    fn arm_circles<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64)> {
        let x = self.x(pose, states)?;
        let centres = self.per_robot(py, |i| self.inner.arm_circle(&x, i).map(|c| c.centre))?;
        Ok((centres, self.inner.r_arm()))
    }

    /// Object collision circle at `pose` (3,): `(centre (2,), radius r_obj)` (m).
    fn object_circle<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
        let circle = self
            .inner
            .object_circle(&self.pose_only(pose)?)
            .map_err(|e| formation_error(py, &e))?;
        Ok((array1(py, &circle.centre), circle.radius))
    }

    fn __repr__(&self) -> String {
        format!(
            "FormationModel(n_robots={}, r_base={:.4}, r_obj={:.4})",
            self.inner.n_robots(),
            self.inner.r_base(),
            self.inner.r_obj()
        )
    }
}
