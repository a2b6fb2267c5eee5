//! The diagnostics from Python: `diagnose`, `synthesize`, the effect library's description,
//! and user-defined effects written in Python that join the ranking and the refit.

use crate::errors::{to_py, IntoPyResult};
use inchworm::beam::ShapeProblem;
use inchworm::diagnose::{diagnose as run_diagnose, DiagnoseOptions};
use inchworm::diagnose::{synthesize as synth, SynthOptions};
use inchworm::effects::{
    by_name, library, Channel, Effect, EffectInfo, EffectSpec, EffectStack, ParamInfo, ShotContext,
};
use inchworm::robot::Robot;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;
use std::sync::Arc;

fn robot_of(robot: Option<&str>) -> PyResult<Robot> {
    match robot {
        None => Ok(Robot::default_robot()),
        Some(p) => Robot::from_file(Path::new(p)).py(),
    }
}

/// A physical effect written in Python (see `inchworm.diagnostics.Effect`): its `voltages`
/// and `cells` hooks are called with numpy arrays.
#[derive(Debug)]
struct PyEffect {
    object: Py<PyAny>,
    info: EffectInfo,
    has_voltages: bool,
    has_cells: bool,
}

impl PyEffect {
    fn new(py: Python<'_>, object: Py<PyAny>) -> PyResult<PyEffect> {
        let o = object.bind(py);
        let name: String =
            o.getattr("name")?.extract().map_err(|_| PyTypeError::new_err("an effect needs a str `name`"))?;
        let mut params = Vec::new();
        for p in o.getattr("params")?.try_iter()? {
            let p = p?;
            let pname: String = p.getattr("name")?.extract()?;
            let unit: String = p.getattr("unit")?.extract()?;
            let prior: (f64, f64) = p.getattr("prior")?.extract()?;
            let plausible: f64 = p.getattr("plausible")?.extract()?;
            let grid: Vec<f64> = p.getattr("grid")?.extract()?;
            if !(prior.0 < prior.1 && plausible.is_finite() && plausible != 0.0) {
                return Err(PyValueError::new_err(format!(
                    "effect '{name}' parameter '{pname}': needs prior lo < hi and a nonzero finite plausible value"
                )));
            }
            params.push(ParamInfo { name: pname, unit, prior, plausible, grid });
        }
        if params.is_empty() {
            return Err(PyValueError::new_err(format!("effect '{name}' declares no parameters")));
        }
        let flag = |attr: &str| -> PyResult<bool> { o.getattr(attr)?.extract::<bool>().or(Ok(false)) };
        let has_voltages = flag("_defines_voltages")?;
        let has_cells = flag("_defines_cells")?;
        let mut changes = Vec::new();
        if has_voltages {
            changes.push(Channel::Voltage);
        }
        if has_cells {
            changes.extend([Channel::Curvature, Channel::Stiffness, Channel::Load]);
        }
        let text = |attr: &str| -> String { o.getattr(attr).and_then(|v| v.extract()).unwrap_or_default() };
        let confusable: Vec<String> = o.getattr("confusable_with").and_then(|v| v.extract()).unwrap_or_default();
        let info = EffectInfo {
            name,
            summary: text("summary"),
            params,
            needs: Vec::new(),
            changes,
            confusable_with: confusable,
            separating_experiment: text("separating_experiment"),
        };
        Ok(PyEffect { object, info, has_voltages, has_cells })
    }
}

impl Effect for PyEffect {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn voltages(&self, params: &[f64], times: &[f64], volts: &mut [Vec<f64>]) -> inchworm::Result<()> {
        if !self.has_voltages || volts.is_empty() {
            return Ok(());
        }
        let n = volts[0].len();
        let name = &self.info.name;
        let fail = |e: String| inchworm::Error::invalid(format!("effect '{name}' voltages()"), e);
        Python::attach(|py| {
            let flat: Vec<f64> = volts.iter().flatten().copied().collect();
            let array = Array2::from_shape_vec((volts.len(), n), flat).map_err(|e| fail(e.to_string()))?;
            let result = self
                .object
                .call_method1(
                    py,
                    "voltages",
                    (params.to_vec(), times.to_vec().into_pyarray(py), array.into_pyarray(py)),
                )
                .map_err(|e| fail(e.to_string()))?;
            let out = result
                .bind(py)
                .cast::<PyArray2<f64>>()
                .map_err(|_| fail("must return a float64 array".into()))?
                .to_owned_array();
            if out.shape() != [volts.len(), n] {
                return Err(fail(format!("returned shape {:?}, expected ({}, {n})", out.shape(), volts.len())));
            }
            for (row, v) in out.rows().into_iter().zip(volts.iter_mut()) {
                v.iter_mut().zip(row.iter()).for_each(|(a, b)| *a = *b);
            }
            Ok(())
        })
    }

    fn problem(
        &self,
        params: &[f64],
        _robot: &Robot,
        _shot: &ShotContext,
        problem: &mut ShapeProblem,
    ) -> inchworm::Result<()> {
        if !self.has_cells {
            return Ok(());
        }
        let name = self.info.name.clone();
        Python::attach(|py| -> inchworm::Result<()> {
            let s_mid: Vec<f64> = problem.cells.iter().map(|c| 0.5 * (c.start + c.end)).collect();
            let col = |f: fn(&inchworm::beam::Cell) -> f64| {
                problem.cells.iter().map(f).collect::<Vec<f64>>().into_pyarray(py)
            };
            let args =
                (params.to_vec(), s_mid.into_pyarray(py), col(|c| c.curvature), col(|c| c.stiffness), col(|c| c.load));
            let out = self
                .object
                .call_method1(py, "cells", args)
                .and_then(|r| r.extract::<(Vec<f64>, Vec<f64>, Vec<f64>)>(py))
                .map_err(|e| inchworm::Error::invalid(format!("effect '{name}' cells()"), e.to_string()))?;
            let n = problem.cells.len();
            if out.0.len() != n || out.1.len() != n || out.2.len() != n {
                return Err(inchworm::Error::invalid(
                    format!("effect '{name}' cells()"),
                    format!("must return three arrays of {n} values"),
                ));
            }
            for (k, c) in problem.cells.iter_mut().enumerate() {
                c.curvature = out.0[k];
                c.stiffness = out.1[k];
                c.load = out.2[k];
            }
            Ok(())
        })
    }
}

/// The user's Python effects, then the library: the candidates specs are resolved against.
fn user_effects(py: Python<'_>, extra: Vec<Py<PyAny>>) -> PyResult<Vec<Arc<dyn Effect>>> {
    extra.into_iter().map(|object| Ok(Arc::new(PyEffect::new(py, object)?) as Arc<dyn Effect>)).collect()
}

/// Resolves effect specs (`name:param=value,..`, the core's one grammar and default rule)
/// against the user's Python effects first, then the library.
fn effects_of(specs: &[String], user: &[Arc<dyn Effect>]) -> PyResult<EffectStack> {
    let candidates: Vec<Arc<dyn Effect>> = user.iter().cloned().chain(library()).collect();
    let applied = specs
        .iter()
        .map(|s| s.parse::<EffectSpec>().and_then(|spec| spec.applied(&candidates)))
        .collect::<inchworm::Result<Vec<_>>>()
        .py()?;
    Ok(EffectStack::new(applied))
}

/// The keyword arguments of a native function, taken by name; one left over is an error.
struct Keywords<'py> {
    function: &'static str,
    dict: Option<Bound<'py, PyDict>>,
}

impl<'py> Keywords<'py> {
    fn new(function: &'static str, dict: Option<&Bound<'py, PyDict>>) -> Keywords<'py> {
        Keywords { function, dict: dict.cloned() }
    }

    /// The argument `name` if given (`None` if not), converted to `T`.
    fn take<T: FromPyObjectOwned<'py>>(&self, name: &str) -> PyResult<Option<T>> {
        let Some(value) = self.dict.as_ref().map(|d| d.get_item(name)).transpose()?.flatten() else {
            return Ok(None);
        };
        if let Some(d) = &self.dict {
            d.del_item(name)?;
        }
        value.extract::<T>().map(Some).map_err(|e| {
            let e: PyErr = e.into();
            PyTypeError::new_err(format!("{}() argument '{name}': {e}", self.function))
        })
    }

    /// Errors on a keyword argument that was not taken.
    fn finish(self) -> PyResult<()> {
        match self.dict.as_ref().and_then(|d| d.keys().iter().next()) {
            Some(key) => {
                Err(PyTypeError::new_err(format!("{}() got an unexpected keyword argument '{key}'", self.function)))
            }
            None => Ok(()),
        }
    }
}

/// The keyword arguments of [`diagnose_json`].
struct DiagnoseRequest {
    test: Option<String>,
    robot: Option<String>,
    add: Vec<String>,
    effects: Option<Vec<String>>,
    extra: Vec<Py<PyAny>>,
    report: Option<String>,
}

impl DiagnoseRequest {
    fn from_keywords(k: Keywords<'_>) -> PyResult<DiagnoseRequest> {
        let request = DiagnoseRequest {
            test: k.take::<Option<String>>("test")?.flatten(),
            robot: k.take::<Option<String>>("robot")?.flatten(),
            add: k.take("add")?.unwrap_or_default(),
            effects: k.take::<Option<Vec<String>>>("effects")?.flatten(),
            extra: k.take("extra")?.unwrap_or_default(),
            report: k.take::<Option<String>>("report")?.flatten(),
        };
        k.finish()?;
        Ok(request)
    }
}

/// Diagnoses the measurement file `train` (keywords: held-out `test`, `robot`, forced `add`,
/// candidate `effects`, Python effect objects `extra` joining the candidates, `report`
/// directory); returns the diagnosis as JSON.
#[pyfunction]
#[pyo3(
    signature = (train, **keywords),
    text_signature = "(train, *, test=None, robot=None, add=..., effects=None, extra=..., report=None)"
)]
pub fn diagnose_json(py: Python<'_>, train: &str, keywords: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let r = DiagnoseRequest::from_keywords(Keywords::new("diagnose_json", keywords))?;
    let robot = robot_of(r.robot.as_deref())?;
    let train_m = inchworm::measure::read_file(Path::new(train)).py()?;
    let test_m = r.test.as_deref().map(|t| inchworm::measure::read_file(Path::new(t))).transpose().py()?;
    let mut candidates: Vec<Arc<dyn Effect>> = match &r.effects {
        None => library(),
        Some(names) => names.iter().map(|n| by_name(n)).collect::<inchworm::Result<_>>().py()?,
    };
    let user = user_effects(py, r.extra)?;
    let forced = effects_of(&r.add, &user)?.effects;
    candidates.extend(user.iter().cloned());
    let options = DiagnoseOptions { library: Some(candidates), forced, ..DiagnoseOptions::default() };
    let d = py.detach(|| run_diagnose(&robot, &train_m, test_m.as_ref(), &options, |_| {})).py()?;
    if let Some(dir) = &r.report {
        inchworm::diagnose::write_report(Path::new(dir), &robot, &train_m, &d, &user).py()?;
    }
    serde_json::to_string(&d).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The keyword arguments of [`synthesize`].
struct SynthRequest {
    effects: Vec<String>,
    options: SynthOptions,
    robot: Option<String>,
    extra: Vec<Py<PyAny>>,
}

impl SynthRequest {
    fn from_keywords(k: Keywords<'_>) -> PyResult<SynthRequest> {
        let defaults = SynthOptions::default();
        let noise_mm: f64 = k.take("noise_mm")?.unwrap_or(0.3);
        let request = SynthRequest {
            effects: k.take("effects")?.unwrap_or_default(),
            options: SynthOptions {
                shots: k.take("shots")?.unwrap_or(defaults.shots),
                points: k.take("points")?.unwrap_or(defaults.points),
                noise: noise_mm * 1e-3,
                seed: k.take("seed")?.unwrap_or(defaults.seed),
                ..defaults
            },
            robot: k.take::<Option<String>>("robot")?.flatten(),
            extra: k.take("extra")?.unwrap_or_default(),
        };
        k.finish()?;
        Ok(request)
    }
}

/// Writes synthetic `train.csv`, `test.csv` and `truth.json` into `out` (keywords: effect
/// specs `effects`, `noise_mm`, `shots`, `points` per shot, `seed`, `robot`, Python effect
/// objects `extra`); returns the two CSV paths.
#[pyfunction]
#[pyo3(
    signature = (out, **keywords),
    text_signature = "(out, *, effects=..., noise_mm=0.3, shots=60, points=100, seed=7, robot=None, extra=...)"
)]
pub fn synthesize(py: Python<'_>, out: &str, keywords: Option<&Bound<'_, PyDict>>) -> PyResult<(String, String)> {
    let r = SynthRequest::from_keywords(Keywords::new("synthesize", keywords))?;
    let robot = robot_of(r.robot.as_deref())?;
    let user = user_effects(py, r.extra)?;
    let stack = effects_of(&r.effects, &user)?;
    let (train, test) = py.detach(|| synth(&robot, &stack, &r.options)).py()?;
    let dir = Path::new(out);
    std::fs::create_dir_all(dir).map_err(|e| to_py(inchworm::Error::io(out, "create", e)))?;
    let (a, b) = (dir.join("train.csv"), dir.join("test.csv"));
    for (path, m) in [(&a, &train), (&b, &test)] {
        inchworm::error::write_file(path, inchworm::measure::write_csv(m)).py()?;
    }
    Ok((a.display().to_string(), b.display().to_string()))
}

/// The library's effects and their parameters, as JSON.
#[pyfunction]
pub fn library_json() -> String {
    let list: Vec<serde_json::Value> = library()
        .iter()
        .map(|e| {
            let i = e.info();
            serde_json::json!({
                "name": i.name, "summary": i.summary, "confusable_with": i.confusable_with,
                "separating_experiment": i.separating_experiment,
                "params": i.params.iter().map(|p| serde_json::json!({
                    "name": p.name, "unit": p.unit, "prior": [p.prior.0, p.prior.1], "plausible": p.plausible, "grid": p.grid
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// Model predictions of every point of a measurement file under `effects` (specs):
/// `(x, y_measured, y_model, shot)` arrays (m).
#[pyfunction]
#[pyo3(signature = (path, effects=Vec::new(), robot=None))]
#[allow(clippy::type_complexity)]
pub fn predict<'py>(
    py: Python<'py>,
    path: &str,
    effects: Vec<String>,
    robot: Option<&str>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<usize>>,
)> {
    let robot = robot_of(robot)?;
    let m = inchworm::measure::read_file(Path::new(path)).py()?;
    let stack = effects_of(&effects, &[])?;
    let p = py.detach(|| inchworm::diagnose::predict_measurements(&robot, &m, &stack)).py()?;
    Ok((p.x.into_pyarray(py), p.measured.into_pyarray(py), p.model.into_pyarray(py), p.shot.into_pyarray(py)))
}
