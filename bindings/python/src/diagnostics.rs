//! The diagnostics from Python: `diagnose`, `synthesize`, the effect library's description,
//! and user-defined effects written in Python that join the ranking and the refit.

use crate::errors::IntoPyResult;
use inchworm::beam::ShapeProblem;
use inchworm::diagnose::synth::{synthesize as synth, SynthOptions};
use inchworm::diagnose::{diagnose as run_diagnose, DiagnoseOptions};
use inchworm::effects::{
    by_name, library, AppliedEffect, Channel, Effect, EffectInfo, EffectStack, ParamInfo, ShotContext,
};
use inchworm::robot::Robot;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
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

/// Parses effect specs (`name:param=value,..`) against the user's Python effects first, then
/// the library.
fn effects_of(
    py: Python<'_>,
    specs: &[String],
    extra: Vec<Py<PyAny>>,
) -> PyResult<(EffectStack, Vec<Arc<dyn Effect>>)> {
    let mut user: Vec<Arc<dyn Effect>> = Vec::new();
    for object in extra {
        user.push(Arc::new(PyEffect::new(py, object)?));
    }
    let mut out = Vec::new();
    for spec in specs {
        let (name, rest) = spec.split_once(':').unwrap_or((spec.as_str(), ""));
        let applied =
            match user.iter().find(|u| u.info().name == name.trim()) {
                Some(u) => {
                    let mut params: Vec<f64> =
                        u.info().params.iter().map(|p| if p.is_magnitude() { 0.0 } else { p.plausible }).collect();
                    for item in rest.split(',').map(str::trim).filter(|x| !x.is_empty()) {
                        let (k, v) = item.split_once('=').ok_or_else(|| {
                            PyValueError::new_err(format!("effect '{name}': '{item}' is not param=value"))
                        })?;
                        let i =
                            u.info().params.iter().position(|p| p.name == k.trim()).ok_or_else(|| {
                                PyValueError::new_err(format!("effect '{name}' has no parameter '{k}'"))
                            })?;
                        params[i] = v.trim().parse().map_err(|_| {
                            PyValueError::new_err(format!("effect '{name}' parameter {k}: '{v}' is not a number"))
                        })?;
                    }
                    AppliedEffect::new(u.clone(), params).py()?
                }
                None => AppliedEffect::parse(spec).py()?,
            };
        out.push(applied);
    }
    Ok((EffectStack::new(out), user))
}

/// Diagnoses the measurement file `train` (and held-out `test`); returns the diagnosis as
/// JSON. `extra` are Python effect objects joining the candidates.
#[pyfunction]
#[pyo3(signature = (train, test=None, robot=None, add=Vec::new(), effects=None, extra=Vec::new(), report=None))]
#[allow(clippy::too_many_arguments)]
pub fn diagnose_json(
    py: Python<'_>,
    train: &str,
    test: Option<&str>,
    robot: Option<&str>,
    add: Vec<String>,
    effects: Option<Vec<String>>,
    extra: Vec<Py<PyAny>>,
    report: Option<&str>,
) -> PyResult<String> {
    let robot = robot_of(robot)?;
    let train_m = inchworm::measure::csv::read_file(Path::new(train)).py()?;
    let test_m = test.map(|t| inchworm::measure::csv::read_file(Path::new(t))).transpose().py()?;
    let mut candidates: Vec<Arc<dyn Effect>> = match effects {
        None => library(),
        Some(names) => names.iter().map(|n| by_name(n)).collect::<inchworm::Result<_>>().py()?,
    };
    let (forced, user) = effects_of(py, &add, extra)?;
    candidates.extend(user.iter().cloned());
    let mut forced = forced.effects;
    for e in forced.iter_mut() {
        // A bare name starts its location parameters at their plausible values.
        for (k, p) in e.effect.info().params.iter().enumerate() {
            if !p.is_magnitude() && e.params[k] == 0.0 {
                e.params[k] = p.plausible;
            }
        }
    }
    let options = DiagnoseOptions { library: Some(candidates), forced, ..DiagnoseOptions::default() };
    let d = py.detach(|| run_diagnose(&robot, &train_m, test_m.as_ref(), &options, |_| {})).py()?;
    if let Some(dir) = report {
        inchworm::diagnose::html::write_report(Path::new(dir), &robot, &train_m, test_m.as_ref(), &d).py()?;
    }
    serde_json::to_string(&d).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Writes synthetic `train.csv`, `test.csv` and `truth.json` into `out`; returns the two
/// CSV paths.
#[pyfunction]
#[pyo3(signature = (out, effects=Vec::new(), noise_mm=0.3, shots=60, points=100, seed=7, robot=None, extra=Vec::new()))]
#[allow(clippy::too_many_arguments)]
pub fn synthesize(
    py: Python<'_>,
    out: &str,
    effects: Vec<String>,
    noise_mm: f64,
    shots: usize,
    points: usize,
    seed: u64,
    robot: Option<&str>,
    extra: Vec<Py<PyAny>>,
) -> PyResult<(String, String)> {
    let robot = robot_of(robot)?;
    let (stack, _) = effects_of(py, &effects, extra)?;
    let options = SynthOptions { shots, points, noise: noise_mm * 1e-3, seed };
    let (train, test) = py.detach(|| synth(&robot, &stack, &options)).py()?;
    let dir = Path::new(out);
    std::fs::create_dir_all(dir).map_err(|e| PyValueError::new_err(format!("{out}: cannot create: {e}")))?;
    let (a, b) = (dir.join("train.csv"), dir.join("test.csv"));
    for (path, m) in [(&a, &train), (&b, &test)] {
        std::fs::write(path, inchworm::measure::csv::write(m))
            .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?;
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
    let m = inchworm::measure::csv::read_file(Path::new(path)).py()?;
    let data = inchworm::diagnose::dataset::Dataset::new(&m, robot.actuator_count()).py()?;
    let (stack, _) = effects_of(py, &effects, Vec::new())?;
    let mut pred = inchworm::diagnose::predict::Predictor::new(&robot).py()?;
    let mut y = Vec::new();
    py.detach(|| pred.predict(&data, &stack, &mut y)).py()?;
    Ok((
        data.x.clone().into_pyarray(py),
        data.y.clone().into_pyarray(py),
        y.into_pyarray(py),
        data.shot_of.clone().into_pyarray(py),
    ))
}
