//! The runs of the package, each the CLI command of the same name on the same settings:
//! `rigid`, `simulate`, `inverse`, `modes`, `paper_check`. Long runs release the GIL and call
//! an optional `progress(done, total)` (grid steps, or iterations of the stable or horizon
//! solver).

use super::convert::{columns, float64_array, json, value_error, vector};
use super::scene::PyScene;
use crate::model::Model;
use crate::run::command::{self, Progress};
use crate::run::{Interp, InverseSolver};
use crate::simulate::forces::ForceInput;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// The scene's model, as `flexlink` builds it.
fn model(scene: &PyScene) -> PyResult<Model> {
    Model::from_robot(&scene.scene.robot).map_err(value_error)
}

/// A progress reporter that calls the Python callable, if any, with the GIL taken back for
/// the call (an exception in it is printed and ignored: it does not stop the run).
fn reporter(callback: Option<Py<PyAny>>) -> impl FnMut(Progress) + Send {
    move |p| {
        let Some(cb) = &callback else {
            return;
        };
        let (done, total) = match p {
            Progress::Step { done, total } | Progress::Iteration { done, total, .. } => {
                (done, total)
            }
        };
        Python::attach(|py| {
            if let Err(e) = cb.call1(py, (done, total)) {
                e.print(py);
            }
        });
    }
}

/// `flexlink rigid`: the rigid inverse kinematics and dynamics on the solver grid, a dict of
/// the CSV's columns `t,q1,q2,q1d,q2d,q1dd,q2dd,f1,f2` (float64 arrays).
#[pyfunction]
pub fn rigid<'py>(py: Python<'py>, scene: &PyScene) -> PyResult<Bound<'py, PyDict>> {
    let m = model(scene)?;
    let rows = command::rigid(&scene.scene, &m).map_err(value_error)?;
    columns(py, &rows)
}

/// The joint forces of `simulate(forces=…)`: a CSV path (read as `--forces`), a dict with
/// `t`, `f1`, `f2` arrays (an `inverse` result replays as it is) or an (N, 3) array of rows
/// `t, f1, f2`.
fn force_table(forces: &Bound<'_, PyAny>, interp: Interp) -> PyResult<(ForceInput, String)> {
    let linear = interp.is_linear();
    if let Ok(path) = forces.extract::<PathBuf>() {
        let table = ForceInput::from_csv(&path, linear).map_err(value_error)?;
        return Ok((table, path.display().to_string()));
    }
    let (t, f1, f2) = if let Ok(d) = forces.cast::<PyDict>() {
        let col = |k: &str| -> PyResult<Vec<f64>> {
            let v = d
                .get_item(k)?
                .ok_or_else(|| value_error(format!("forces: no column `{k}` (needs t, f1, f2)")))?;
            vector(&v, &format!("forces[{k:?}]"))
        };
        (col("t")?, col("f1")?, col("f2")?)
    } else if let Some(a) = float64_array(forces).and_then(|a| a.cast_into::<PyArray2<f64>>().ok())
    {
        let a = a.readonly();
        let a = a.as_array();
        if a.ncols() != 3 {
            return Err(value_error(format!(
                "forces: expected an (N, 3) array of t, f1, f2, got {} columns",
                a.ncols()
            )));
        }
        let c = |k: usize| a.column(k).to_vec();
        (c(0), c(1), c(2))
    } else {
        return Err(value_error(
            "forces: expected a CSV path, a dict of t, f1, f2 arrays or an (N, 3) array",
        ));
    };
    if t.is_empty() || t.len() != f1.len() || t.len() != f2.len() {
        return Err(value_error(format!(
            "forces: t, f1, f2 must be non-empty and of one length (got {}, {}, {})",
            t.len(),
            f1.len(),
            f2.len()
        )));
    }
    for (i, (&ti, (&a, &b))) in t.iter().zip(f1.iter().zip(&f2)).enumerate() {
        if !(ti.is_finite() && a.is_finite() && b.is_finite()) {
            return Err(value_error(format!("forces: row {i} is not finite")));
        }
        if i > 0 && ti <= t[i - 1] {
            return Err(value_error(format!(
                "forces: row {i}: t = {} does not increase",
                crate::expr::Short(ti)
            )));
        }
    }
    let f = f1.iter().zip(&f2).map(|(&a, &b)| [a, b]).collect();
    Ok((ForceInput::Table { t, f, linear }, "forces".into()))
}

/// `flexlink simulate`: forward dynamics on the solver grid. `forces` (see the stub) overrides
/// the scene's drive; `interp` is `"hold"` (row i held over (t_{i−1}, t_i]) or `"linear"`;
/// `substeps` overrides the scene's and the automatic choice. Returns the CSV's columns
/// `t,q1,q2,q1d,q2d,f1,f2,tip_x,tip_y,w_tip,slope_tip,energy` (float64 arrays), `summary`
/// (`steps_written`, `steps_total`, `substeps`, and `stopped`, the reason, where the run
/// stopped early, e.g. the hub running out of link) and `warnings`.
#[pyfunction]
#[pyo3(signature = (scene, forces = None, substeps = None, interp = "hold", progress = None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scene: &PyScene,
    forces: Option<&Bound<'py, PyAny>>,
    substeps: Option<usize>,
    interp: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let interp = Interp::from_name(interp)
        .ok_or_else(|| value_error(format!("interp: `{interp}` is not hold or linear")))?;
    if substeps.is_some_and(|k| !(1..=100_000).contains(&k)) {
        return Err(value_error("substeps: must be in 1..=100000"));
    }
    let m = model(scene)?;
    let table = forces.map(|f| force_table(f, interp)).transpose()?;
    let s = &scene.scene;
    let mut report = reporter(progress);
    let r = py
        .detach(|| {
            let forces = table.as_ref().map(|(t, n)| (t.clone(), n.as_str()));
            command::simulate(s, &m, forces, substeps, &mut report)
        })
        .map_err(value_error)?;
    let d = columns(py, &r.records())?;
    let summary = PyDict::new(py);
    summary.set_item("steps_written", r.outcome.rows.len().saturating_sub(1))?;
    summary.set_item("steps_total", r.steps)?;
    summary.set_item("substeps", r.substeps)?;
    if let Some(e) = &r.outcome.failure {
        summary.set_item("stopped", e.to_string())?;
    }
    d.set_item("summary", summary)?;
    d.set_item("warnings", r.outcome.warnings.clone())?;
    Ok(d)
}

/// `flexlink inverse --solver SOLVER` (`"stable"`, the default, `"horizon"` or `"bisection"`):
/// the CSV's columns `t,q1,q2,q1_rigid,q2_rigid,f1,f2,f1_rigid,f2_rigid,tip_x,tip_y,w_tip,
/// slope_tip,delta,tip_error,iterations` (float64 arrays), `summary` (the `--json` dict, with
/// `stopped` where the run stopped or its answer is refused), `warnings` and `pre` (the
/// horizon solver's pre-actuation forces `t, f1, f2`, empty without).
#[pyfunction]
#[pyo3(signature = (scene, solver = None, progress = None))]
pub fn inverse<'py>(
    py: Python<'py>,
    scene: &PyScene,
    solver: Option<&str>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = match solver {
        None => InverseSolver::default(),
        Some(name) => InverseSolver::from_name(name)
            .ok_or_else(|| value_error(format!("solver: unknown solver `{name}`")))?,
    };
    let m = model(scene)?;
    let s = &scene.scene;
    let mut report = reporter(progress);
    let r = py
        .detach(|| command::inverse(s, &m, kind, &mut report))
        .map_err(value_error)?;
    let d = columns(py, &r.records())?;
    d.set_item("summary", json(py, &r.summary)?)?;
    d.set_item("warnings", r.warnings.clone())?;
    d.set_item("pre", columns(py, &r.pre)?)?;
    Ok(d)
}

/// `flexlink modes`: natural frequencies of link 2 with the joints locked at (q1, q2)
/// (default: the trajectory's start), a dict of `omega` \[rad/s\] and `hz`, ascending.
#[pyfunction]
#[pyo3(signature = (scene, q1 = None, q2 = None))]
pub fn modes<'py>(
    py: Python<'py>,
    scene: &PyScene,
    q1: Option<f64>,
    q2: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(scene)?;
    let w = command::modes(&scene.scene, &m, q1, q2).map_err(value_error)?;
    let hz: Vec<f64> = w.iter().map(|w| w / std::f64::consts::TAU).collect();
    let d = PyDict::new(py);
    d.set_item("omega", PyArray1::from_vec(py, w))?;
    d.set_item("hz", PyArray1::from_vec(py, hz))?;
    Ok(d)
}

/// `flexlink paper-check --json`: each printed formula of the paper (eqs. 11–15) against the
/// AD element matrix, a list of dicts with `name`, `status` (`match`, `mismatch`,
/// `not-given`), the paper's and the derived value, and the corrected formula where it differs.
#[pyfunction]
pub fn paper_check<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let entries = py.detach(crate::paper::paper_check).map_err(value_error)?;
    Ok(json(py, &entries)?.cast_into::<PyList>()?)
}
