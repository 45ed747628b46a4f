//! Conversions between numpy arrays and the core's plain Rust values, with shape checks
//! at the boundary.
//!
//! Inputs: anything `numpy.asarray(x, dtype=float64)` accepts (float64 arrays pass through
//! without a copy, lists and integer arrays are converted). A wrong shape, or a value numpy
//! cannot turn into float64, raises `mmr.InputError` (a `ValueError`) naming the argument and the expected
//! shape. Outputs are fresh float64 arrays (copies: changing them never changes the core
//! objects).
//!
//! The helpers are shared by every class; the later stages (trajectories `t (T,)`,
//! `states (T, n, 6)`, `controls (T, n, 6)`) use [`shaped`] with [`Dim::Any`] for `T` and
//! [`array_nd`] for their outputs.

use crate::errors::input_error;
use numpy::ndarray::{Array1, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One expected dimension of an input array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// Exactly this length.
    Fixed(usize),
    /// Any length (named in messages by the letter given).
    Any(&'static str),
}

impl std::fmt::Display for Dim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Dim::Fixed(n) => write!(f, "{n}"),
            Dim::Any(name) => f.write_str(name),
        }
    }
}

/// `(3,)`, `(N, 2)`, `(T, n, 6)` as numpy prints shapes.
fn shape_text(dims: impl IntoIterator<Item = String>) -> String {
    let dims: Vec<String> = dims.into_iter().collect();
    if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    }
}

/// The expected shape as text, e.g. `(N, 2)`.
pub fn expected_text(expected: &[Dim]) -> String {
    shape_text(expected.iter().map(|d| d.to_string()))
}

/// Reads `obj` as a float64 array of the `expected` shape; returns its shape and its
/// values in row-major (C) order. Errors are `ValueError`s naming `name`.
pub fn shaped(
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: &[Dim],
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    let want = expected_text(expected);
    let array: Bound<'_, PyArrayDyn<f64>> = match obj.downcast::<PyArrayDyn<f64>>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", "float64")?;
            let converted = py.import("numpy")?.call_method("asarray", (obj,), Some(&kwargs)).map_err(|e| {
                let type_name = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "object".to_string());
                input_error(name, format!("expected a float64 array of shape {want}, got a {type_name} numpy cannot convert: {}", e.value(py)))
            })?;
            converted.downcast_into::<PyArrayDyn<f64>>().map_err(|_| {
                input_error(name, format!("expected a float64 array of shape {want}"))
            })?
        }
    };
    let shape = array.shape().to_vec();
    let fits = shape.len() == expected.len()
        && shape.iter().zip(expected).all(|(&got, want)| match want {
            Dim::Fixed(n) => got == *n,
            Dim::Any(_) => true,
        });
    if !fits {
        return Err(input_error(
            name,
            format!(
                "expected a float64 array of shape {want}, got shape {}",
                shape_text(shape.iter().map(|d| d.to_string()))
            ),
        ));
    }
    let readonly = array.try_readonly().map_err(|e| input_error(name, e))?;
    let values: Vec<f64> = readonly.as_array().iter().copied().collect();
    Ok((shape, values))
}

/// A vector of exactly `N` values (shape `(N,)`).
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let (_, values) = shaped(obj, name, &[Dim::Fixed(N)])?;
    let mut out = [0.0; N];
    out.copy_from_slice(&values);
    Ok(out)
}

/// Rows of `N` values (shape `(rows, N)`); `rows` is the expected row count if fixed.
pub fn rows<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    rows: Dim,
) -> PyResult<Vec<[f64; N]>> {
    let (_, values) = shaped(obj, name, &[rows, Dim::Fixed(N)])?;
    Ok(values
        .chunks_exact(N)
        .map(|c| {
            let mut row = [0.0; N];
            row.copy_from_slice(c);
            row
        })
        .collect())
}

/// A `(N,)` float64 array.
pub fn array1<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    Array1::from(values.to_vec()).into_pyarray(py)
}

/// A `(len, N)` float64 array from rows (shape `(0, N)` when empty).
pub fn array2<'py, const N: usize>(
    py: Python<'py>,
    rows: &[[f64; N]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    let array = numpy::ndarray::Array2::from_shape_vec((rows.len(), N), flat)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(array.into_pyarray(py))
}

/// A float64 array of any `shape` from row-major `values` (`values.len()` must be the
/// product of `shape`).
pub fn array_nd<'py>(
    py: Python<'py>,
    shape: &[usize],
    values: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let array = ArrayD::from_shape_vec(IxDyn(shape), values)
        .map_err(|e| PyValueError::new_err(format!("internal shape error: {e}")))?;
    Ok(array.into_pyarray(py))
}

/// A serialisable core value as plain Python data (dicts, lists, floats) through JSON.
pub fn to_python_data<'py>(
    py: Python<'py>,
    value: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyValueError::new_err(format!("cannot serialise to JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}
