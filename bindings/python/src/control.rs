//! The model-based controllers of `inchworm::control` for Python: the target-shape controller
//! and the roof planner as a policy on `RoofCrawl` observations. `inchworm.control` wraps
//! them (`TargetShapeController`, `RoofController`).

use crate::errors::IntoPyResult;
use inchworm::control::BayesOptions;
use inchworm::control::GaussNewtonOptions;
use inchworm::control::{
    ArchFamily, Bounds, Calibration, Method, PlannerMethod, RoofPlannerOptions, RoofPolicy, ShapeModel, Target,
    TargetShapeController,
};
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::rl::EnvConfig;
use inchworm::robot::Robot;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The robot of a robot file (the embedded default robot if `None`).
fn robot_of(path: Option<&str>) -> PyResult<Robot> {
    match path {
        None => Ok(Robot::default_robot()),
        Some(p) => Robot::from_file(std::path::Path::new(p)).py(),
    }
}

/// The BO options of `o`, `defaults` where missing.
fn bayes_options(o: &mut Options, defaults: BayesOptions) -> PyResult<BayesOptions> {
    Ok(BayesOptions {
        evaluations: o.count("evaluations", defaults.evaluations)?,
        initial: o.count("initial", defaults.initial)?,
        candidates: o.count("candidates", defaults.candidates)?,
        seed: o.count("seed", defaults.seed as usize)? as u64,
    })
}

/// Keyword options as a JSON object, taken key by key; keys left over are an error.
struct Options {
    map: serde_json::Map<String, serde_json::Value>,
}

impl Options {
    fn parse(text: &str) -> PyResult<Options> {
        match serde_json::from_str(text) {
            Ok(serde_json::Value::Object(map)) => Ok(Options { map }),
            Ok(_) => Err(PyValueError::new_err("options must be a JSON object")),
            Err(e) => Err(PyValueError::new_err(format!("options are not valid JSON: {e}"))),
        }
    }

    fn take(&mut self, key: &str) -> Option<serde_json::Value> {
        self.map.remove(key).filter(|v| !v.is_null())
    }

    fn number(&mut self, key: &str, default: f64) -> PyResult<f64> {
        match self.take(key) {
            None => Ok(default),
            Some(v) => {
                v.as_f64().ok_or_else(|| PyValueError::new_err(format!("option {key} must be a number, got {v}")))
            }
        }
    }

    fn count(&mut self, key: &str, default: usize) -> PyResult<usize> {
        match self.take(key) {
            None => Ok(default),
            Some(v) => v
                .as_u64()
                .map(|n| n as usize)
                .ok_or_else(|| PyValueError::new_err(format!("option {key} must be a non-negative integer, got {v}"))),
        }
    }

    fn string(&mut self, key: &str) -> PyResult<Option<String>> {
        match self.take(key) {
            None => Ok(None),
            Some(serde_json::Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(PyValueError::new_err(format!("option {key} must be a string, got {v}"))),
        }
    }

    fn numbers(&mut self, key: &str) -> PyResult<Option<Vec<f64>>> {
        let Some(v) = self.take(key) else { return Ok(None) };
        let bad = || PyValueError::new_err(format!("option {key} must be a list of numbers, got {v}"));
        let list = v.as_array().ok_or_else(bad)?;
        list.iter().map(|x| x.as_f64().ok_or_else(bad)).collect::<PyResult<Vec<f64>>>().map(Some)
    }

    fn finish(self) -> PyResult<()> {
        if self.map.is_empty() {
            return Ok(());
        }
        let keys: Vec<&str> = self.map.keys().map(String::as_str).collect();
        Err(PyValueError::new_err(format!("unknown option(s): {}", keys.join(", "))))
    }
}

/// `(volts, theta, predicted clearance m, predicted displacement m, cycles, predicted
/// displacement over the horizon m)` of a plan.
type PlanView = (Vec<f64>, f64, Option<f64>, f64, usize, f64);

/// `(volts, mse m², evaluations, seconds)` of a solve.
type SolveResult<'py> = (Bound<'py, PyArray1<f64>>, f64, usize, f64);

/// The target-shape controller.
#[pyclass(module = "inchworm._native", name = "TargetShapeController")]
pub struct NativeTargetShapeController {
    controller: TargetShapeController,
}

#[pymethods]
impl NativeTargetShapeController {
    /// `TargetShapeController(method, options_json)`: `method` is `"gradient"` (bounded
    /// Gauss–Newton) or `"bo"` (Bayesian optimisation); options (JSON object, all optional):
    /// `robot` (a robot file), `lower_v`, `upper_v` (bounds per actuator, default the command
    /// limits), for the gradient method `max_starts` (6), `max_iterations` (40),
    /// `accept_mse_m2` (1e-12), for BO `evaluations` (100), `initial` (10), `candidates`
    /// (2000), `seed` (0).
    #[new]
    fn new(method: &str, options_json: &str) -> PyResult<Self> {
        let mut o = Options::parse(options_json)?;
        let robot = robot_of(o.string("robot")?.as_deref())?;
        let method = match method {
            "gradient" => {
                let d = GaussNewtonOptions::default();
                Method::Gradient(GaussNewtonOptions {
                    max_starts: o.count("max_starts", d.max_starts)?,
                    max_iterations: o.count("max_iterations", d.max_iterations)?,
                    accept_mse: o.number("accept_mse_m2", d.accept_mse)?,
                    ..d
                })
            }
            "bo" => Method::Bayes(bayes_options(&mut o, BayesOptions::default())?),
            other => return Err(PyValueError::new_err(format!("method must be 'gradient' or 'bo', got {other:?}"))),
        };
        let (lower, upper) = (o.numbers("lower_v")?, o.numbers("upper_v")?);
        o.finish()?;
        let bounds = match (lower, upper) {
            (None, None) => None,
            (lo, hi) => {
                let whole = Bounds::of_robot(&robot);
                let lo = lo.unwrap_or_else(|| whole.lower().to_vec());
                let hi = hi.unwrap_or_else(|| whole.upper().to_vec());
                Some(Bounds::new(&robot, &lo, &hi).py()?)
            }
        };
        Ok(NativeTargetShapeController { controller: TargetShapeController::new(&robot, method, bounds).py()? })
    }

    /// The voltages (V) whose model shape best matches heights `y_m` (m) at `x_m` (m from the
    /// back end), with the model's MSE (m²), the model evaluations and the wall time (s).
    fn solve<'py>(
        &mut self,
        py: Python<'py>,
        x_m: PyReadonlyArray1<'py, f64>,
        y_m: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<SolveResult<'py>> {
        let robot = self.controller.model().robot().clone();
        let target = Target::new(&robot, x_m.as_slice()?, y_m.as_slice()?).py()?;
        let controller = &mut self.controller;
        let s = py.detach(|| controller.solve(&target)).py()?;
        Ok((s.volts.into_pyarray(py), s.mse, s.evaluations, s.seconds))
    }

    /// Prior calibration from reference measurements: `volts` (m × 5, V) and per reference a
    /// measured profile `xs[i]`, `ys[i]` (m); `None` for all three removes the calibration.
    #[pyo3(signature = (volts=None, xs=None, ys=None, bins=25))]
    fn calibrate(
        &mut self,
        volts: Option<PyReadonlyArray2<'_, f64>>,
        xs: Option<Vec<Vec<f64>>>,
        ys: Option<Vec<Vec<f64>>>,
        bins: usize,
    ) -> PyResult<()> {
        let (Some(volts), Some(xs), Some(ys)) = (volts, xs, ys) else {
            return self.controller.set_calibration(None).py();
        };
        let robot = self.controller.model().robot().clone();
        let n = robot.actuator_count();
        let shape = volts.shape();
        if shape[1] != n || shape[0] != xs.len() || shape[0] != ys.len() || !volts.is_c_contiguous() {
            return Err(PyValueError::new_err(format!(
                "volts must be a C-contiguous ({}, {n}) array with one x and one y list per row, got {shape:?}, {} and {}",
                xs.len(),
                xs.len(),
                ys.len()
            )));
        }
        let mut model = ShapeModel::new(&robot).py()?;
        let shots = volts
            .as_slice()?
            .chunks(n)
            .zip(xs.iter().zip(&ys))
            .map(|(v, (x, y))| model.residuals_of(v, x, y))
            .collect::<inchworm::Result<Vec<_>>>()
            .py()?;
        let calibration = Calibration::fit_batch(robot.length(), bins, n, &shots).py()?;
        self.controller.set_calibration(Some(calibration)).py()
    }
}

/// The roof planner as a policy on `RoofCrawl` observations, one planner per environment of
/// a batch.
#[pyclass(module = "inchworm._native", name = "RoofController")]
pub struct NativeRoofController {
    template: RoofPolicy,
    policies: Vec<RoofPolicy>,
    /// Entries of one observation.
    observation_len: usize,
    /// Shield interventions so far, over every environment.
    interventions: usize,
}

/// The environment options of `o` the policy must share with the environment.
fn env_config(o: &mut Options) -> PyResult<EnvConfig> {
    let count = |o: &mut Options, key: &str| -> PyResult<Option<usize>> {
        o.take(key)
            .map(|v| {
                v.as_u64().map(|n| n as usize).ok_or_else(|| {
                    PyValueError::new_err(format!("option {key} must be a non-negative integer, got {v}"))
                })
            })
            .transpose()
    };
    let lookahead = o.take("lookahead").map(|v| {
        v.as_f64().ok_or_else(|| PyValueError::new_err(format!("option lookahead must be a number, got {v}")))
    });
    Ok(EnvConfig {
        robot: o.string("robot")?,
        roof_samples: count(o, "roof_samples")?,
        substeps: count(o, "substeps")?,
        lookahead: lookahead.transpose()?,
        action_mode: o.string("action_mode")?,
        ..EnvConfig::default()
    })
}

/// The effects of the planner's model (`model_effects`: a list of `name:param=value` specs).
fn model_effects(o: &mut Options) -> PyResult<Option<EffectStack>> {
    let Some(v) = o.take("model_effects") else { return Ok(None) };
    let bad = || PyValueError::new_err(format!("option model_effects must be a list of effect specs, got {v}"));
    let specs = v.as_array().ok_or_else(bad)?;
    let effects = specs
        .iter()
        .map(|s| s.as_str().ok_or_else(bad).and_then(|s| AppliedEffect::parse(s).py()))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Some(EffectStack::new(effects)))
}

#[pymethods]
impl NativeRoofController {
    /// `RoofController(method, options_json)`: `method` is `"gradient"` or `"bo"`; options
    /// (JSON object, all optional): the environment's `robot`, `roof_samples` (24),
    /// `lookahead` (0.5), `action_mode` ("voltage") and `substeps` (8), which must match the
    /// environment's; the planner's `tolerance_mm` (0.05), `max_evaluations` (12), the arch
    /// family's `outer_v` (300) and `middle_v` ([300, −1500, 300]), `model_effects` (effect
    /// specs the planner's model includes, default none), `horizon_cycles` (1: one cycle
    /// ahead; more: the receding-horizon planner) and `horizon_branches` (4); for BO
    /// `evaluations` (12 simulated cycles per decision), `initial` (4), `candidates` (500),
    /// `seed` (0).
    #[new]
    fn new(method: &str, options_json: &str) -> PyResult<Self> {
        let mut o = Options::parse(options_json)?;
        let config = env_config(&mut o)?;
        let defaults = RoofPlannerOptions::default();
        let method = match method {
            "gradient" => PlannerMethod::Gradient,
            "bo" => PlannerMethod::Bayes(bayes_options(
                &mut o,
                BayesOptions { evaluations: 12, initial: 4, candidates: 500, seed: 0 },
            )?),
            other => return Err(PyValueError::new_err(format!("method must be 'gradient' or 'bo', got {other:?}"))),
        };
        let family = ArchFamily::default();
        let middle = o.numbers("middle_v")?.unwrap_or(family.middle_v.to_vec());
        let middle_v: [f64; 3] = middle
            .try_into()
            .map_err(|m: Vec<f64>| PyValueError::new_err(format!("middle_v needs 3 voltages, got {}", m.len())))?;
        let options = RoofPlannerOptions {
            family: ArchFamily { outer_v: o.number("outer_v", family.outer_v)?, middle_v },
            tolerance: 1e-3 * o.number("tolerance_mm", 1e3 * defaults.tolerance)?,
            max_evaluations: o.count("max_evaluations", defaults.max_evaluations)?,
            horizon_cycles: o.count("horizon_cycles", defaults.horizon_cycles)?,
            horizon_branches: o.count("horizon_branches", defaults.horizon_branches)?,
            method,
            ..defaults
        };
        let effects = model_effects(&mut o)?;
        o.finish()?;
        let mut template = RoofPolicy::for_env(&config, options).py()?;
        if let Some(effects) = effects {
            template.set_model_effects(effects).py()?;
        }
        let observation_len = template.observation_len();
        Ok(NativeRoofController { template, policies: Vec::new(), observation_len, interventions: 0 })
    }

    /// Entries of one observation.
    #[getter]
    fn observation_len(&self) -> usize {
        self.observation_len
    }

    /// Shield interventions so far (over every environment).
    #[getter]
    fn interventions(&self) -> usize {
        self.interventions
    }

    /// The actions (m × 5, float32) for observations `obs` (m × observation_len, float32),
    /// row `i` planned by environment `i`'s planner.
    fn act<'py>(&mut self, py: Python<'py>, obs: PyReadonlyArray2<'py, f32>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut actions = Array2::<f32>::zeros((obs.shape()[0], 5));
        self.each_row(py, &obs, &mut actions, |policy, row, action| policy.act(row, action).map(|()| false))?;
        Ok(actions.into_pyarray(py))
    }

    /// The safety shield: `actions` (m × 5, another policy's) checked by environment `i`'s
    /// planner over the coming cycle under observation row `i`; a predicted collision
    /// replaces the row by the planner's own action. Returns the checked actions and per row
    /// whether the shield intervened.
    fn shield<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Vec<bool>)> {
        if actions.shape() != [obs.shape()[0], 5] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({}, 5), got {:?}",
                obs.shape()[0],
                actions.shape()
            )));
        }
        let mut checked = actions.as_array().to_owned();
        let replaced = self.each_row(py, &obs, &mut checked, |policy, row, action| policy.shield(row, action))?;
        self.interventions += replaced.iter().filter(|r| **r).count();
        Ok((checked.into_pyarray(py), replaced))
    }

    /// Forgets the last decisions: of every environment (`index=None`) or of one.
    #[pyo3(signature = (index=None))]
    fn reset(&mut self, index: Option<usize>) {
        match index {
            None => self.policies.iter_mut().for_each(RoofPolicy::reset),
            Some(i) => {
                if let Some(p) = self.policies.get_mut(i) {
                    p.reset();
                }
            }
        }
    }

    /// The last plan of environment `index`: `(volts, theta, predicted clearance m or None,
    /// predicted displacement m, simulated cycles, predicted displacement over the planner's
    /// horizon m)`, or `None` before the first action.
    fn last_plan(&self, index: usize) -> Option<PlanView> {
        let p = self.policies.get(index)?.last_plan()?;
        let clearance = p.delta_max.is_finite().then_some(-p.delta_max);
        Some((p.volts.to_vec(), p.theta, clearance, p.displacement, p.evaluations, p.horizon_displacement))
    }
}

impl NativeRoofController {
    /// Runs `f` on every observation row with its environment's policy and action row (the
    /// GIL released); returns what `f` said per row.
    fn each_row(
        &mut self,
        py: Python<'_>,
        obs: &PyReadonlyArray2<'_, f32>,
        actions: &mut Array2<f32>,
        f: impl Fn(&mut RoofPolicy, &[f32], &mut [f32]) -> inchworm::Result<bool> + Send + Sync,
    ) -> PyResult<Vec<bool>> {
        let shape = obs.shape();
        if shape[1] != self.observation_len || !obs.is_c_contiguous() {
            return Err(PyValueError::new_err(format!(
                "observations must be a C-contiguous float32 array of shape (m, {}), got {shape:?}",
                self.observation_len
            )));
        }
        while self.policies.len() < shape[0] {
            self.policies.push(self.template.clone());
        }
        let data = obs.as_slice()?;
        let out = actions.as_slice_mut().ok_or_else(|| PyValueError::new_err("actions must be contiguous"))?;
        let (policies, width) = (&mut self.policies, self.observation_len);
        py.detach(|| {
            data.chunks(width)
                .zip(policies.iter_mut())
                .zip(out.chunks_mut(5))
                .map(|((row, policy), action)| f(policy, row, action))
                .collect::<inchworm::Result<Vec<bool>>>()
        })
        .py()
    }
}

/// Adds the controllers to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeTargetShapeController>()?;
    m.add_class::<NativeRoofController>()
}
