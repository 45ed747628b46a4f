//! `mmr.generate_world` and `mmr.GeneratedWorld`: the random worlds of `mmr world` and
//! `mmr campaign` ([`mmr_core::worlds::generate`]), reproducible from an integer seed.

use crate::convert::to_python_data;
use crate::errors::{count_argument, formation_error, input_error, scenario_error};
use crate::scenario::Scenario;
use mmr_core::worlds::{self as core, WorldClass, WorldError};
use pyo3::prelude::*;
use std::sync::Arc;

/// Maps a core `WorldError`: a bad class (a field out of range, an unknown field, a room
/// too small for the team) is an `InputError` naming `world_class` and the field.
fn world_error(py: Python<'_>, e: &WorldError) -> PyErr {
    match e {
        WorldError::InvalidClass { field, .. } => {
            input_error(&format!("world_class.{field}"), e.to_string())
        }
        WorldError::Parse { path, .. } => {
            input_error(&format!("world_class.{path}"), e.to_string())
        }
        WorldError::Layout(_) => input_error("world_class", e.to_string()),
        WorldError::Formation(f) => formation_error(py, f),
        WorldError::Scenario(s) => scenario_error(py, s),
    }
}

/// The class from a dict of [`WorldClass`] fields (missing ones take their defaults;
/// anything but such a dict is an `InputError` naming `world_class`).
fn read_world_class(class: Option<&Bound<'_, PyAny>>) -> PyResult<WorldClass> {
    let Some(class) = class else {
        return Ok(WorldClass::default());
    };
    let py = class.py();
    // JSON is YAML: the dict goes through the class's own reader, which names the field.
    let text: String = py
        .import("json")?
        .call_method1("dumps", (class,))
        .map_err(|e| {
            input_error(
                "world_class",
                format!("not JSON-serialisable: {}", e.value(py)),
            )
        })?
        .extract()?;
    WorldClass::from_yaml_str(&text, "world_class").map_err(|e| world_error(py, &e))
}

/// Draws the random world of `seed` from a class of worlds (`world_class`: a dict of the
/// `WorldClass` fields of `mmr campaign --class`, missing ones at their defaults; `None`:
/// the default class). The same seed and class always give the same world. Releases the
/// GIL.
#[pyfunction]
#[pyo3(signature = (seed, world_class = None))]
pub fn generate_world(
    py: Python<'_>,
    seed: &Bound<'_, PyAny>,
    world_class: Option<&Bound<'_, PyAny>>,
) -> PyResult<GeneratedWorld> {
    let seed = count_argument(seed, "seed", 0, usize::MAX)? as u64;
    let class = read_world_class(world_class)?;
    let world = py
        .detach(|| core::generate(seed, &class))
        .map_err(|e| world_error(py, &e))?;
    Ok(GeneratedWorld {
        seed: world.seed,
        scenario: Scenario {
            inner: Arc::new(world.scenario),
        },
        certificate: world.certificate,
    })
}

/// The class of worlds `world_class` (a dict of the `WorldClass` fields, see
/// [`generate_world`]) with every default filled in, validated: an `InputError` naming the
/// field of a bad one.
#[pyfunction]
#[pyo3(signature = (world_class = None))]
pub fn world_class<'py>(
    py: Python<'py>,
    world_class: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    to_python_data(py, &read_world_class(world_class)?)
}

/// A random world: its seed, its scenario and whether a route for the team provably
/// exists (the path certificate, computed independently of the planner).
#[pyclass(module = "mmr", name = "GeneratedWorld", frozen)]
#[derive(Debug, Clone)]
pub struct GeneratedWorld {
    seed: u64,
    scenario: Scenario,
    certificate: core::PathCertificate,
}

#[pymethods]
impl GeneratedWorld {
    /// The seed it was drawn from.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The scenario (validated).
    #[getter]
    fn scenario(&self) -> Scenario {
        self.scenario.clone()
    }

    /// `"exists"`, `"blocked"` or `"unknown"`.
    #[getter]
    fn certificate_kind(&self) -> &'static str {
        self.certificate.kind()
    }

    /// The certificate as a dict: `kind` and its figures (`disc_radius_m` and `path` for
    /// `exists`; `gap_width_m`, `formation_width_m` for `blocked`; and `disc_radius_m`
    /// too for `unknown`).
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python_data(py, &self.certificate)
    }

    fn __repr__(&self) -> String {
        format!(
            "GeneratedWorld(seed={}, robots={}, obstacles={}, certificate={:?})",
            self.seed,
            self.scenario.inner.team.n_robots(),
            self.scenario.inner.world.obstacles.len(),
            self.certificate.kind()
        )
    }
}
