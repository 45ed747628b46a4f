//! The exception hierarchy of the `mmr` package and the mapping of the core's error enums
//! onto it, variant by variant (the matches are exhaustive, so a new core variant does not
//! compile until it is mapped here).
//!
//! ```text
//! MmrError                      kind
//! +-- ScenarioError             kind, field, line, column, origin
//! +-- RegionError               kind, point, status
//! +-- FormationError            kind, field, robot
//! +-- PlanningError             kind, reason, certificate
//! +-- SolverError               kind, reason   (NMPC / SQP / simulation plant)
//! +-- InputError (also a ValueError)  kind, argument
//! ```
//!
//! `kind` is the core variant in snake case (`"parse"`, `"not_in_free_space"`, ...).
//! Attributes that a variant does not know are `None`. A scenario whose team is invalid
//! raises `ScenarioError(kind="team")` whose `__cause__` is the `FormationError`.
//! Arguments are checked before the core is called (shapes, dtypes, ranges, counts) and
//! raise `InputError`, which is also a `ValueError` ([`crate::convert`]), naming the
//! argument in `argument`.

use crate::plan::NoPathCertificate;
use mmr_core::formation::FormationError as CoreFormationError;
use mmr_core::global_plan::PlanError as CorePlanError;
use mmr_core::nmpc::NmpcError as CoreNmpcError;
use mmr_core::optim::SqpError as CoreSqpError;
use mmr_core::regions::RegionError as CoreRegionError;
use mmr_core::scenario::ScenarioError as CoreScenarioError;
use mmr_core::simulation::SimulationError as CoreSimulationError;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use pyo3::{create_exception, IntoPyObjectExt, PyTypeInfo};

create_exception!(
    mmr,
    MmrError,
    PyException,
    "Base class of every error raised by the mmr core."
);
create_exception!(
    mmr,
    ScenarioError,
    MmrError,
    "An invalid or unreadable scenario. `field` names the offending field path, `line` and `column` (1-based) locate it in `origin` when known."
);
create_exception!(
    mmr,
    RegionError,
    MmrError,
    "The free-space decomposition failed (`point`: where, `status`: solver status)."
);
create_exception!(
    mmr,
    FormationError,
    MmrError,
    "An invalid team or formation input (`field` and `robot` when known)."
);
create_exception!(
    mmr,
    PlanningError,
    MmrError,
    "The global planner found no plan (`kind`: `no_path`, `endpoint_infeasible`, `solver`; `reason`: why, e.g. which doorway no formation fits through; `certificate`: a `NoPathCertificate` where a `no_path` is proven, else None)."
);
create_exception!(
    mmr,
    SolverError,
    MmrError,
    "The online planner or the simulation rejected its input (`kind`: the SQP error variant, e.g. `dimension_mismatch`, `non_finite_input`, `qp_setup`, or `collision_check`; `reason`: the message). Never raised for a horizon that does not converge, which is a status."
);

/// `mmr.InputError(MmrError, ValueError)`, made at module initialisation (a class with two
/// bases, which `create_exception!` cannot declare).
static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn input_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    INPUT_ERROR
        .get_or_try_init(py, || {
            let bases = PyTuple::new(py, [MmrError::type_object(py).into_any(), PyValueError::type_object(py).into_any()])?;
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "mmr")?;
            namespace.set_item(
                "__doc__",
                "An argument out of its range or of the wrong shape, type or count (`argument`: which one, e.g. `steps` or `obstacles[4].radius`). Also a `ValueError`.",
            )?;
            let class = py.import("builtins")?.getattr("type")?.call1(("InputError", bases, namespace))?;
            Ok::<_, PyErr>(class.downcast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// An `mmr.InputError` for `argument` (kind `invalid_argument`): `argument `name`: message`.
pub fn input_error(argument: &str, message: impl std::fmt::Display) -> PyErr {
    Python::attach(|py| {
        let text = format!("argument `{argument}`: {message}");
        match input_error_type(py) {
            Ok(class) => {
                let err = PyErr::from_type(class.clone(), text);
                let value = err.value(py);
                let _ = value.setattr("kind", "invalid_argument");
                let _ = value.setattr("argument", argument);
                err
            }
            Err(e) => e,
        }
    })
}

/// A count argument (`steps`, ...): a Python int (not a bool) in `[min, max]`, read without
/// overflowing (a `10**30` or `-1` is an `InputError` naming it, not an `OverflowError`).
pub fn count_argument(
    value: &Bound<'_, PyAny>,
    argument: &str,
    min: usize,
    max: usize,
) -> PyResult<usize> {
    use pyo3::types::{PyBool, PyInt};
    if value.is_instance_of::<PyBool>() || !value.is_instance_of::<PyInt>() {
        let type_name = value
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "object".into());
        return Err(input_error(
            argument,
            format!("expected a whole number in [{min}, {max}], got a {type_name}"),
        ));
    }
    if value.lt(min)? || value.gt(max)? {
        return Err(input_error(
            argument,
            format!("{value} is out of range: must be a whole number in [{min}, {max}]"),
        ));
    }
    value.extract::<usize>().map_err(|_| {
        input_error(
            argument,
            format!("{value} is out of range: must be a whole number in [{min}, {max}]"),
        )
    })
}

/// A tolerance argument (m, rad or their rates): finite and `>= 0`.
pub fn tolerance_argument(tolerance: f64, argument: &str) -> PyResult<f64> {
    if tolerance.is_finite() && tolerance >= 0.0 {
        Ok(tolerance)
    } else {
        Err(input_error(
            argument,
            format!("expected a finite tolerance >= 0, got {tolerance}"),
        ))
    }
}

/// A time argument `t` (s): finite.
pub fn time_argument(t: f64, argument: &str) -> PyResult<f64> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(input_error(
            argument,
            format!("expected a finite time (s), got {t}"),
        ))
    }
}

/// Class-level defaults of the attributes (all `None`), so that they exist on every
/// instance and on the classes themselves (what the stubs declare).
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let input = input_error_type(py)?;
    input.setattr("argument", py.None())?;
    m.add("InputError", input)?;
    let classes: [(&str, Bound<'_, pyo3::types::PyType>, &[&str]); 6] = [
        ("MmrError", MmrError::type_object(py), &["kind"]),
        (
            "ScenarioError",
            ScenarioError::type_object(py),
            &["field", "line", "column", "origin"],
        ),
        (
            "RegionError",
            RegionError::type_object(py),
            &["point", "status"],
        ),
        (
            "FormationError",
            FormationError::type_object(py),
            &["field", "robot"],
        ),
        (
            "PlanningError",
            PlanningError::type_object(py),
            &["reason", "certificate"],
        ),
        ("SolverError", SolverError::type_object(py), &["reason"]),
    ];
    for (name, class, attributes) in classes {
        for attribute in attributes {
            class.setattr(*attribute, py.None())?;
        }
        m.add(name, class)?;
    }
    Ok(())
}

/// An exception of class `T` with message `message` and the given instance attributes.
fn raise<T: PyTypeInfo>(
    py: Python<'_>,
    message: String,
    attributes: Vec<(&str, Py<PyAny>)>,
) -> PyErr {
    let err = PyErr::new::<T, _>(message);
    let value = err.value(py);
    for (name, attribute) in attributes {
        // Setting an attribute on a fresh exception instance cannot fail in practice; if
        // it ever did, the message still carries every detail.
        let _ = value.setattr(name, attribute);
    }
    err
}

fn some<'py, T: IntoPyObjectExt<'py>>(py: Python<'py>, value: Option<T>) -> Py<PyAny> {
    match value {
        Some(v) => v.into_py_any(py).unwrap_or_else(|_| py.None()),
        None => py.None(),
    }
}

/// Maps a core `ScenarioError` to `mmr.ScenarioError`.
pub fn scenario_error(py: Python<'_>, e: &CoreScenarioError) -> PyErr {
    let (origin, line, column) = match e {
        CoreScenarioError::Located {
            origin,
            line,
            column,
            ..
        } => (Some(origin.clone()), Some(*line), Some(*column)),
        CoreScenarioError::Parse {
            origin,
            line,
            column,
            ..
        } => (
            Some(origin.clone()),
            (*line > 0).then_some(*line),
            (*column > 0).then_some(*column),
        ),
        CoreScenarioError::Io { path, .. } => (Some(path.clone()), None, None),
        _ => (None, None, None),
    };
    let inner = e.inner();
    let kind = match inner {
        CoreScenarioError::Io { .. } => "io",
        CoreScenarioError::Parse { .. } => "parse",
        CoreScenarioError::Obstacle { .. } => "obstacle",
        CoreScenarioError::InvalidValue { .. } => "invalid_value",
        CoreScenarioError::Team { .. } => "team",
        CoreScenarioError::NotInFreeSpace { .. } => "not_in_free_space",
        CoreScenarioError::Located { .. } => "located",
        CoreScenarioError::Mismatch { .. } => "mismatch",
        CoreScenarioError::Serialize(_) => "serialize",
    };
    let err = raise::<ScenarioError>(
        py,
        e.to_string(),
        vec![
            ("kind", some(py, Some(kind))),
            ("field", some(py, e.field())),
            ("line", some(py, line)),
            ("column", some(py, column)),
            ("origin", some(py, origin)),
        ],
    );
    if let CoreScenarioError::Team { source } = inner {
        err.set_cause(py, Some(formation_error(py, source)));
    }
    err
}

/// Maps a core `RegionError` to `mmr.RegionError` (or `mmr.ScenarioError` for its
/// `Scenario` variant).
pub fn region_error(py: Python<'_>, e: &CoreRegionError) -> PyErr {
    let (kind, point, status) = match e {
        CoreRegionError::Scenario(s) => return scenario_error(py, s),
        CoreRegionError::Formation(f) => return formation_error(py, f),
        CoreRegionError::Solver { origin, status } => ("solver", *origin, Some(status.clone())),
        CoreRegionError::DegenerateEllipse { seed } => ("degenerate_ellipse", *seed, None),
        CoreRegionError::SeedNotFree { seed } => ("seed_not_free", *seed, None),
    };
    let point = (point[0], point[1]);
    raise::<RegionError>(
        py,
        e.to_string(),
        vec![
            ("kind", some(py, Some(kind))),
            ("point", some(py, Some(point))),
            ("status", some(py, status)),
        ],
    )
}

/// Maps a core `PlanError` to `mmr.PlanningError` (or `mmr.FormationError` for an invalid
/// team); a `NoPath` with a certificate sets `certificate` (an `mmr.NoPathCertificate`).
pub fn planning_error(py: Python<'_>, e: &CorePlanError) -> PyErr {
    let (kind, reason, certificate) = match e {
        CorePlanError::Formation(f) => return formation_error(py, f),
        CorePlanError::Scenario(s) => return scenario_error(py, s),
        CorePlanError::Solver(s) => ("solver", s.to_string(), None),
        CorePlanError::EndpointInfeasible { reason, .. } => {
            ("endpoint_infeasible", reason.clone(), None)
        }
        CorePlanError::NoPath {
            reason,
            certificate,
            ..
        } => (
            "no_path",
            reason.clone(),
            certificate.map(|inner| NoPathCertificate { inner }),
        ),
    };
    raise::<PlanningError>(
        py,
        e.to_string(),
        vec![
            ("kind", some(py, Some(kind))),
            ("reason", some(py, Some(reason))),
            ("certificate", some(py, certificate)),
        ],
    )
}

/// Maps a core `FormationError` to `mmr.FormationError`.
pub fn formation_error(py: Python<'_>, e: &CoreFormationError) -> PyErr {
    use CoreFormationError as F;
    let (kind, field, robot): (&str, Option<String>, Option<usize>) = match e {
        F::NonFinite { field, .. } => ("non_finite", Some(field.clone()), None),
        F::InvalidLimits { field, .. } => ("invalid_limits", Some(field.clone()), None),
        F::OutOfRange { field, .. } => ("out_of_range", Some(field.clone()), None),
        F::TooFewVertices { field, .. } => ("too_few_vertices", Some(field.clone()), None),
        F::NonConvex { field, .. } => ("non_convex", Some(field.clone()), None),
        F::Degenerate { field, .. } => ("degenerate", Some(field.clone()), None),
        F::OriginOutside { field, .. } => ("origin_outside", Some(field.clone()), None),
        F::NoRobots => ("no_robots", Some("object.grasps".to_string()), None),
        F::CountMismatch { what, .. } => ("count_mismatch", Some(what.to_string()), None),
        F::DimensionMismatch { what, .. } => ("dimension_mismatch", Some(what.to_string()), None),
        F::GraspOffObject { robot, .. } => (
            "grasp_off_object",
            Some(format!("object.grasps[{robot}].point")),
            Some(*robot),
        ),
        F::GraspOrder { robot, .. } => (
            "grasp_order",
            Some(format!("object.grasps[{robot}]")),
            Some(*robot),
        ),
        F::InfeasibleQ2Range { .. } => ("infeasible_q2_range", Some("robot.q2".to_string()), None),
        F::SelfCollisionInfeasible { robot, .. } => {
            ("self_collision_infeasible", None, Some(*robot))
        }
        F::GraspViolated { robot, .. } => ("grasp_violated", None, Some(*robot)),
        F::JointLimitViolated { robot, joint, .. } => (
            "joint_limit_violated",
            Some(joint.to_string()),
            Some(*robot),
        ),
        F::OutOfReach { .. } => ("out_of_reach", Some("arm".to_string()), None),
        F::YawNotReachable { .. } => ("yaw_not_reachable", Some("arm".to_string()), None),
    };
    raise::<FormationError>(
        py,
        e.to_string(),
        vec![
            ("kind", some(py, Some(kind))),
            ("field", some(py, field)),
            ("robot", some(py, robot)),
        ],
    )
}

/// Maps a core `NmpcError`: `Formation` to `mmr.FormationError`, `Sqp` to
/// `mmr.SolverError` (kind: the SQP variant), `Plan` to `mmr.PlanningError` (kind
/// `unusable_plan`).
pub fn nmpc_error(py: Python<'_>, e: &CoreNmpcError) -> PyErr {
    match e {
        CoreNmpcError::Formation(f) => formation_error(py, f),
        CoreNmpcError::Sqp(s) => sqp_error(py, s),
        CoreNmpcError::Scenario(s) => scenario_error(py, s),
        CoreNmpcError::Input { argument, message } => input_error(argument, message),
        CoreNmpcError::Plan(reason) => raise::<PlanningError>(
            py,
            e.to_string(),
            vec![
                ("kind", some(py, Some("unusable_plan"))),
                ("reason", some(py, Some(reason.clone()))),
            ],
        ),
    }
}

/// Maps a core `SqpError` to `mmr.SolverError`.
pub fn sqp_error(py: Python<'_>, e: &CoreSqpError) -> PyErr {
    use CoreSqpError as S;
    let kind = match e {
        S::DimensionMismatch { .. } => "dimension_mismatch",
        S::NonFiniteInput { .. } => "non_finite_input",
        S::InvalidBounds { .. } => "invalid_bounds",
        S::PatternOutOfRange { .. } => "pattern_out_of_range",
        S::NonFiniteEvaluation { .. } => "non_finite_evaluation",
        S::InvalidSettings { .. } => "invalid_settings",
        S::UnsupportedMode { .. } => "unsupported_mode",
        S::InvalidEliminationOrder { .. } => "invalid_elimination_order",
        S::QpSetup(_) => "qp_setup",
    };
    raise::<SolverError>(
        py,
        format!("SQP: {e}"),
        vec![
            ("kind", some(py, Some(kind))),
            ("reason", some(py, Some(e.to_string()))),
        ],
    )
}

/// Maps a core `SimulationError`: `Nmpc` as [`nmpc_error`], `Formation` to
/// `mmr.FormationError`, `Geometry` to `mmr.SolverError` (kind `collision_check`),
/// `Estimation` as [`estimation_error`], `AlonsoMora` by its cause (a solver failure of
/// the baseline: `mmr.SolverError`, kind `alonso_mora`).
pub fn simulation_error(py: Python<'_>, e: &CoreSimulationError) -> PyErr {
    match e {
        CoreSimulationError::Nmpc(n) => nmpc_error(py, n),
        CoreSimulationError::Formation(f) => formation_error(py, f),
        CoreSimulationError::Scenario(s) => scenario_error(py, s),
        CoreSimulationError::Estimation(e) => estimation_error(py, e),
        CoreSimulationError::AlonsoMora(a) => {
            use mmr_core::baselines::AlonsoMoraError as A;
            match a {
                A::Formation(f) => formation_error(py, f),
                A::Scenario(s) => scenario_error(py, s),
                A::Region(_) | A::Plan(_) => raise::<SolverError>(
                    py,
                    e.to_string(),
                    vec![
                        ("kind", some(py, Some("alonso_mora"))),
                        ("reason", some(py, Some(a.to_string()))),
                    ],
                ),
            }
        }
        CoreSimulationError::Geometry(reason) => raise::<SolverError>(
            py,
            e.to_string(),
            vec![
                ("kind", some(py, Some("collision_check"))),
                ("reason", some(py, Some(reason.clone()))),
            ],
        ),
    }
}

/// Maps a core `EstimationError`: a bad argument (wrong length, not finite, out of range,
/// a time going back) to `mmr.InputError` naming it; a filter without a measurement or a
/// singular projection to `mmr.SolverError` (kind `not_initialised` / `singular`).
pub fn estimation_error(py: Python<'_>, e: &mmr_core::estimation::EstimationError) -> PyErr {
    use mmr_core::estimation::EstimationError as E;
    match e {
        E::DimensionMismatch { what, .. }
        | E::NonFinite { what }
        | E::OutOfRange { what, .. }
        | E::TimeReversed { what, .. } => input_error(what, e),
        E::NotInitialised => raise::<SolverError>(
            py,
            e.to_string(),
            vec![
                ("kind", some(py, Some("not_initialised"))),
                ("reason", some(py, Some(e.to_string()))),
            ],
        ),
        E::Singular => raise::<SolverError>(
            py,
            e.to_string(),
            vec![
                ("kind", some(py, Some("singular"))),
                ("reason", some(py, Some(e.to_string()))),
            ],
        ),
    }
}
