//! `flexlink.Scene` and `flexlink.Model`: a scene resolved as the CLI reads it, and the AD
//! model built from it, whose `matrices(q, qd)` is `flexlink matrices` in one call.

use super::convert::{json, value_error, vector};
use crate::model::Model;
use crate::output::matrices::{State, matrices};
use crate::scene::Scene;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A scene (SPEC §3), read and checked as `flexlink` reads it.
#[pyclass(name = "Scene", module = "flexlink", frozen)]
#[derive(Clone)]
pub struct PyScene {
    pub(super) scene: Scene,
}

#[pymethods]
impl PyScene {
    /// Reads the scene file at `path`; a bad scene raises `ValueError` naming the key and the
    /// file, with the CLI's message.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<PyScene> {
        Scene::from_file(&path)
            .map(|scene| PyScene { scene })
            .map_err(value_error)
    }

    /// Reads a scene from TOML `text`; `source` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_str(text: &str, source: &str) -> PyResult<PyScene> {
        Scene::from_str(text, source)
            .map(|scene| PyScene { scene })
            .map_err(value_error)
    }

    /// The scene file's name (or the `source` given to `from_str`).
    #[getter]
    fn source(&self) -> &str {
        &self.scene.source
    }

    /// `flexlink check --json`: the resolved model (coordinates, terms included and left out).
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let model = Model::from_robot(&self.scene.robot).map_err(value_error)?;
        json(py, &crate::output::check::report(&self.scene, &model))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {}, n = {})",
            self.scene.source,
            self.scene.robot.configuration.name(),
            self.scene.robot.elements()
        )
    }
}

/// The flexible model of a scene: Q = [q1, q2, u1 … u_{2n+2}] (SPEC §1).
#[pyclass(name = "Model", module = "flexlink", frozen)]
pub struct PyModel {
    model: Model,
}

#[pymethods]
impl PyModel {
    #[new]
    fn new(scene: &PyScene) -> PyResult<PyModel> {
        Model::from_robot(&scene.scene.robot)
            .map(|model| PyModel { model })
            .map_err(value_error)
    }

    /// Size of Q, 2n + 4 (2 for the rigid robot).
    #[getter]
    fn dofs(&self) -> usize {
        self.model.dofs()
    }

    /// `flexlink matrices` at the state (q, q̇), each of size 2n + 4: a dict with `M`, `K`,
    /// `D` (float64 arrays (2n+4, 2n+4) [kg, m, s units of each coordinate]), `coriolis`
    /// (C·Q̇, (2n+4,)), `tip` ([x, y] m), `dofs` (names) and `active` (int64 indices into Q
    /// of the free coordinates).
    fn matrices<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let state = State {
            q: vector(q, "q")?,
            qd: vector(qd, "qd")?,
        };
        let m = matrices(&self.model, &state).map_err(value_error)?;
        let d = PyDict::new(py);
        d.set_item("M", PyArray2::from_vec2(py, &m.m).map_err(value_error)?)?;
        d.set_item("K", PyArray2::from_vec2(py, &m.k).map_err(value_error)?)?;
        d.set_item("D", PyArray2::from_vec2(py, &m.d).map_err(value_error)?)?;
        d.set_item("coriolis", PyArray1::from_vec(py, m.coriolis))?;
        d.set_item("tip", PyArray1::from_slice(py, &m.tip))?;
        d.set_item("dofs", m.dofs)?;
        let active: Vec<i64> = m.active.iter().map(|&i| i as i64).collect();
        d.set_item("active", PyArray1::from_vec(py, active))?;
        Ok(d)
    }
}
