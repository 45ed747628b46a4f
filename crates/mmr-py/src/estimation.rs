//! `mmr.FormationEstimator`, `mmr.feedback_rates` and `mmr.collision_margins`: the
//! state estimation, formation feedback and true-state collision check of a team on
//! real (or simulated) robots ([`mmr_core::estimation`], the core's collision checker).

use crate::convert::{array1, array2, array_nd, rows, vector, Dim};
use crate::errors::{estimation_error, input_error, simulation_error};
use crate::formation::configuration;
use crate::scenario::Scenario;
use mmr_core::estimation::{
    self as core, FilterSettings, FormationFilter, GraspProjection,
    ObstacleFilter as CoreObstacleFilter,
};
use mmr_core::formation::FormationModel;
use mmr_core::simulation::CollisionChecker;
use numpy::{PyArray1, PyArray2, PyArrayDyn};
use pyo3::prelude::*;

/// `(mean (n, 6), variance (n, 6))` of a prediction.
type PredictionTuple<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// `(pose (3,), states (n, 6), covariance (3 + 3n, 3 + 3n))` of a projection.
type ProjectionTuple<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArrayDyn<f64>>,
);

/// Standard deviations given as one `(6,)` row for every robot or as `(n, 6)` rows.
fn std_rows(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<[f64; 6]>> {
    match vector::<6>(obj, name) {
        Ok(row) => Ok(vec![row; n]),
        Err(_) => rows::<6>(obj, name, Dim::Fixed(n)),
    }
}

/// The state estimator of a team (see `mmr_core::estimation`): a Kalman filter bank of
/// the robots' states over command-delay hypotheses, with the commanded world-frame rates
/// as its process model, and the projection of an estimate onto the grasp constraints.
#[pyclass(module = "mmr", name = "FormationEstimator")]
#[derive(Debug, Clone)]
pub struct FormationEstimator {
    projection: GraspProjection,
    filter: FormationFilter,
}

fn projection_tuple<'py>(py: Python<'py>, p: &core::Projection) -> PyResult<ProjectionTuple<'py>> {
    let m = p.z.len();
    Ok((
        array1(py, &p.pose),
        array2(py, &p.states)?,
        array_nd(py, &[m, m], p.covariance.clone())?,
    ))
}

#[pymethods]
impl FormationEstimator {
    /// An estimator of `scenario`'s team: `measurement_std (6,)` and `process_std (6,)`
    /// (per square-root second) of a robot row `[x, y, phi, q1, q2, q3]` (m, rad; each
    /// `> 0`), the command-delay hypotheses `delays` (s, each `>= 0`; one value fixes
    /// the delay) and the per-measurement discount `forgetting` of their scores.
    #[new]
    #[pyo3(signature = (scenario, measurement_std, process_std, delays = vec![0.0], forgetting = 0.99))]
    fn new(
        py: Python<'_>,
        scenario: &Scenario,
        measurement_std: &Bound<'_, PyAny>,
        process_std: &Bound<'_, PyAny>,
        delays: Vec<f64>,
        forgetting: f64,
    ) -> PyResult<Self> {
        let model = FormationModel::new(&scenario.inner.team)
            .map_err(|e| crate::errors::formation_error(py, &e))?;
        let settings = FilterSettings {
            measurement_std: vector::<6>(measurement_std, "measurement_std")?,
            process_std: vector::<6>(process_std, "process_std")?,
            delays,
            forgetting,
        };
        let filter = FormationFilter::new(model.n_robots(), settings)
            .map_err(|e| estimation_error(py, &e))?;
        Ok(FormationEstimator {
            projection: GraspProjection::new(&model),
            filter,
        })
    }

    /// Number of robots n.
    #[getter]
    fn n_robots(&self) -> usize {
        self.filter.n_robots()
    }

    /// Whether a measurement has been fused.
    #[getter]
    fn initialised(&self) -> bool {
        self.filter.initialised()
    }

    /// The measured command delay (s): the hypothesis whose measurements surprised it
    /// least. Raises `SolverError` (kind `not_initialised`) before the first measurement.
    #[getter]
    fn delay(&self, py: Python<'_>) -> PyResult<f64> {
        self.filter.delay().map_err(|e| estimation_error(py, &e))
    }

    /// The time of the last fused measurement (s).
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        self.filter.time().map_err(|e| estimation_error(py, &e))
    }

    /// Fuses the measured robot states `states (n, 6)` taken at time `t` (s, not earlier
    /// than the last measurement).
    fn measure(&mut self, py: Python<'_>, t: f64, states: &Bound<'_, PyAny>) -> PyResult<()> {
        let x = rows::<6>(states, "states", Dim::Fixed(self.filter.n_robots()))?;
        self.filter
            .measure(t, &x)
            .map_err(|e| estimation_error(py, &e))
    }

    /// Records the world-frame rates `rates (n, 6)` `[vx, vy, omega, q1_dot, q2_dot,
    /// q3_dot]` sent at time `t` (s), held until the next command; `immediate` marks a
    /// stop (effective at once, cancelling the commands in flight).
    #[pyo3(signature = (t, rates, immediate = false))]
    fn command(
        &mut self,
        py: Python<'_>,
        t: f64,
        rates: &Bound<'_, PyAny>,
        immediate: bool,
    ) -> PyResult<()> {
        let u = rows::<6>(rates, "rates", Dim::Fixed(self.filter.n_robots()))?;
        self.filter
            .command(t, &u, immediate)
            .map_err(|e| estimation_error(py, &e))
    }

    /// The variance row `(6,)` (m^2, rad^2) the filter settles to when measured every
    /// `dt` seconds, predicted `ahead` seconds past a measurement (the core's
    /// `FormationFilter::steady_state_variance`): the part of a variance above it is what
    /// more measurements would still resolve.
    fn steady_state_variance<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
        ahead: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = self
            .filter
            .steady_state_variance(dt, ahead)
            .map_err(|e| estimation_error(py, &e))?;
        Ok(array1(py, &v))
    }

    /// The robot states predicted at time `t` (s, not before the last measurement) with
    /// the commands already sent: `(mean (n, 6), variance (n, 6))`.
    fn predict<'py>(&self, py: Python<'py>, t: f64) -> PyResult<PredictionTuple<'py>> {
        let (mean, var) = self
            .filter
            .predict(t)
            .map_err(|e| estimation_error(py, &e))?;
        Ok((array2(py, &mean)?, array2(py, &var)?))
    }

    /// The most likely grasp-consistent formation given robot states `states (n, 6)`
    /// with independent errors of standard deviations `std` ((6,) or (n, 6), each `> 0`),
    /// from `z0` (3 + 3n, default the end-effector fit): `(pose (3,), states (n, 6),
    /// covariance of Z (3 + 3n, 3 + 3n))`; the states hold the grasp exactly.
    #[pyo3(signature = (states, std, z0 = None))]
    fn project<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        std: &Bound<'py, PyAny>,
        z0: Option<Vec<f64>>,
    ) -> PyResult<ProjectionTuple<'py>> {
        let n = self.filter.n_robots();
        let x = rows::<6>(states, "states", Dim::Fixed(n))?;
        let s = std_rows(std, "std", n)?;
        let p = self
            .projection
            .project(&x, &s, z0.as_deref())
            .map_err(|e| estimation_error(py, &e))?;
        projection_tuple(py, &p)
    }

    /// The fused formation at time `t` (s): the prediction at `t` projected onto the
    /// grasp constraints with its own standard deviations; as :meth:`project`.
    fn estimate<'py>(&self, py: Python<'py>, t: f64) -> PyResult<ProjectionTuple<'py>> {
        let (mean, var) = self
            .filter
            .predict(t)
            .map_err(|e| estimation_error(py, &e))?;
        let std: Vec<[f64; 6]> = var.iter().map(|v| v.map(f64::sqrt)).collect();
        let p = self
            .projection
            .project(&mean, &std, None)
            .map_err(|e| estimation_error(py, &e))?;
        projection_tuple(py, &p)
    }

    fn __repr__(&self) -> String {
        format!("FormationEstimator(n_robots={})", self.filter.n_robots())
    }
}

/// The rates of one control period: `feedforward + shrink(target - predicted) / tau`,
/// clipped to `[lower, upper]` per component (`(n, 6)` rows, `lower` and `upper` `(6,)`,
/// e.g. the columns of `FormationModel.input_bounds`; angle differences wrapped), where
/// `shrink(e) = sign(e) max(|e| - deadband, 0)` with `deadband` `(6,)` or `(n, 6)` (each
/// `>= 0`, e.g. twice the estimate's standard deviation). With `tau` no shorter than the
/// control period the correction never overshoots the target; the result is always
/// within the limits.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn feedback_rates<'py>(
    py: Python<'py>,
    feedforward: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    predicted: &Bound<'py, PyAny>,
    deadband: &Bound<'py, PyAny>,
    tau: f64,
    lower: &Bound<'py, PyAny>,
    upper: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let f = rows::<6>(feedforward, "feedforward", Dim::Any("n"))?;
    let g = rows::<6>(target, "target", Dim::Fixed(f.len()))?;
    let p = rows::<6>(predicted, "predicted", Dim::Fixed(f.len()))?;
    let b = std_rows(deadband, "deadband", f.len())?;
    let lo = vector::<6>(lower, "lower")?;
    let hi = vector::<6>(upper, "upper")?;
    let u = core::feedback_rates(&f, &g, &p, &b, tau, &lo, &hi)
        .map_err(|e| estimation_error(py, &e))?;
    array2(py, &u)
}

/// The smallest distances (m) of the real shapes (base footprints, object polygon, arm
/// segments) of the formation `pose (3,)`, `states (n, 6)` of `scenario`'s team at
/// scenario time `t` (s): `(static_m, dynamic_m)`, to the static obstacles and the world
/// bounds, and to the dynamic obstacles (infinite without any); `<= 0` is a collision.
#[pyfunction]
pub fn collision_margins(
    py: Python<'_>,
    scenario: &Scenario,
    pose: &Bound<'_, PyAny>,
    states: &Bound<'_, PyAny>,
    t: f64,
) -> PyResult<(f64, f64)> {
    if !t.is_finite() {
        return Err(input_error(
            "t",
            format!("expected a finite time (s), got {t}"),
        ));
    }
    let model = FormationModel::new(&scenario.inner.team)
        .map_err(|e| crate::errors::formation_error(py, &e))?;
    let x = configuration(pose, states, model.n_robots())?;
    let checker =
        CollisionChecker::new(&scenario.inner, &model).map_err(|e| simulation_error(py, &e))?;
    let m = checker
        .margins(&model, &x, t)
        .map_err(|e| simulation_error(py, &e))?;
    Ok((m.static_m, m.dynamic_m))
}

/// A constant-velocity Kalman filter of moving obstacles from their positions only
/// (`mmr_core::estimation::ObstacleFilter`).
#[pyclass(module = "mmr", name = "ObstacleFilter")]
#[derive(Debug, Clone)]
pub struct ObstacleFilter {
    inner: CoreObstacleFilter,
}

#[pymethods]
impl ObstacleFilter {
    /// Position noise `position_std` (m), acceleration noise `acceleration_std`
    /// (m/s^1.5) and the prior velocity deviation of a new obstacle `initial_speed_std`
    /// (m/s), each `> 0`.
    #[new]
    #[pyo3(signature = (position_std, acceleration_std = 0.05, initial_speed_std = 1.0))]
    fn new(
        py: Python<'_>,
        position_std: f64,
        acceleration_std: f64,
        initial_speed_std: f64,
    ) -> PyResult<Self> {
        CoreObstacleFilter::new(position_std, acceleration_std, initial_speed_std)
            .map(|inner| ObstacleFilter { inner })
            .map_err(|e| estimation_error(py, &e))
    }

    /// Fuses the measured centres `positions (m, 2)` (the same obstacles in the same
    /// order every time) taken at time `t` (s).
    fn measure(&mut self, py: Python<'_>, t: f64, positions: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = rows::<2>(positions, "positions", Dim::Any("m"))?;
        self.inner
            .measure(t, &p)
            .map_err(|e| estimation_error(py, &e))
    }

    /// `(positions (m, 2), velocities (m, 2), position_std (m,), velocity_std (m,))` at
    /// the last measurement (m, m/s; the deviations the larger of the two axes).
    #[allow(clippy::type_complexity)]
    fn estimates<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let tracks = self.inner.tracks();
        let positions: Vec<[f64; 2]> = tracks.iter().map(|t| t.position).collect();
        let velocities: Vec<[f64; 2]> = tracks.iter().map(|t| t.velocity).collect();
        let ps: Vec<f64> = tracks.iter().map(|t| t.position_std).collect();
        let vs: Vec<f64> = tracks.iter().map(|t| t.velocity_std).collect();
        Ok((
            array2(py, &positions)?,
            array2(py, &velocities)?,
            array1(py, &ps),
            array1(py, &vs),
        ))
    }

    fn __repr__(&self) -> String {
        format!("ObstacleFilter(obstacles={})", self.inner.tracks().len())
    }
}
