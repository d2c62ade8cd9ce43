//! Values across the Python boundary: errors as `ValueError` with the CLI's message, tables as
//! dicts of numpy columns, serde values (the summary, the paper check) through `json.loads` of
//! the very JSON the CLI prints.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A `ValueError` with the one-line message of `e`.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `rows` as a dict of float64 columns named by the record's fields (the CSV's header), each
/// of length `rows.len()`; integer fields become float64 too, as the CSV reads back.
pub fn columns<'py, R: serde::Serialize + Default>(
    py: Python<'py>,
    rows: &[R],
) -> PyResult<Bound<'py, PyDict>> {
    // The names in the CSV's order: its header line.
    let header = crate::output::rows::to_csv::<R>(&[]).map_err(value_error)?;
    let names: Vec<String> = String::from_utf8_lossy(&header)
        .trim_end()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); names.len()];
    for r in rows {
        let v = serde_json::to_value(r).map_err(value_error)?;
        for (k, name) in names.iter().enumerate() {
            cols[k].push(v[name].as_f64().unwrap_or(f64::NAN));
        }
    }
    let d = PyDict::new(py);
    for (name, col) in names.iter().zip(cols) {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// A serde value as the Python object `json.loads` makes of its JSON (NaN becomes `None`, as
/// in the CLI's `--json`).
pub fn json<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(value_error)?;
    py.import("json")?.call_method1("loads", (text,))
}

/// `v` as numpy makes any array-like into a C-contiguous float64 array
/// (`numpy.ascontiguousarray(v, dtype="float64")`: slices, strides, int and float32 arrays,
/// lists and lists of lists, copied where needed); `None` where numpy cannot.
pub fn float64_array<'py>(v: &Bound<'py, PyAny>) -> Option<Bound<'py, PyAny>> {
    let np = v.py().import("numpy").ok()?;
    np.call_method1("ascontiguousarray", (v, "float64")).ok()
}

/// A float64 vector from any 1-D array-like of numbers ([`float64_array`]).
pub fn vector(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = float64_array(v).and_then(|a| a.cast_into::<PyArray1<f64>>().ok());
    let a = a.ok_or_else(|| value_error(format!("{name}: expected a 1-D array of numbers")))?;
    Ok(a.readonly().as_slice()?.to_vec())
}
