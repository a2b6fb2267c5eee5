//! `NativeEnv`: one Rust environment. The Python class `inchworm.envs.InchwormEnv` (a
//! `gymnasium.Env`) holds one and adds gymnasium's seeding, spaces and info.

use crate::errors::IntoPyResult;
use inchworm::rl::rollouts;
use inchworm::rl::{Env, EnvConfig, StepOutcome, TaskKind};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// `(obs, reward, terminated, info)` of a step.
type StepResult<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>);

/// `(obs, rewards, terminated, steps)` of `rollouts`.
type RolloutResult<'py> =
    (Bound<'py, PyArray3<f32>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<bool>>, Bound<'py, PyArray1<usize>>);

/// `(roof vertices, start x, finish x, back x, front x)` of `course`.
type CourseView = (Vec<(f64, f64)>, f64, f64, f64, f64);

/// One step's scalar results, as a Python dict of plain floats and bools.
pub fn outcome_dict<'py>(py: Python<'py>, o: &StepOutcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("success", o.success)?;
    d.set_item("collided", o.collided)?;
    d.set_item("sim_unstable", o.sim_unstable)?;
    if o.displacement.is_finite() {
        d.set_item("displacement_cm", 100.0 * o.displacement)?;
    }
    if o.delta_max.is_finite() {
        d.set_item("clearance_cm", -100.0 * o.delta_max)?;
    }
    if o.shape_error.is_finite() {
        d.set_item("shape_error_cm2", 1e4 * o.shape_error)?;
    }
    if o.max_slope.is_finite() {
        d.set_item("max_slope_rad", o.max_slope)?;
        d.set_item("fidelity", o.fidelity.name())?;
    }
    Ok(d)
}

/// The observation space of an environment: `(low, high, labels)`.
pub fn space_of(env: &Env) -> (Vec<f32>, Vec<f32>, Vec<String>) {
    let s = env.observation_space();
    (s.low.clone(), s.high.clone(), s.labels.clone())
}

/// One Rust environment of a task.
#[pyclass(module = "inchworm._native")]
pub struct NativeEnv {
    env: Env,
    task: String,
    options: String,
}

#[pymethods]
impl NativeEnv {
    /// `NativeEnv(task, options_json)`: `task` is `"RoofCrawl"`, `"Gait"` or `"TargetShape"`;
    /// `options_json` a JSON object of options (see the task's documentation).
    #[new]
    fn new(task: &str, options_json: &str) -> PyResult<Self> {
        let kind = TaskKind::from_name(task).py()?;
        let config = EnvConfig::from_json(options_json).py()?;
        Ok(NativeEnv { env: Env::new(kind, &config).py()?, task: task.to_string(), options: options_json.to_string() })
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &str {
        &self.task
    }

    /// The options as given.
    #[getter]
    fn options(&self) -> &str {
        &self.options
    }

    /// `(low, high, labels)` of the observation box.
    fn observation_space(&self) -> (Vec<f32>, Vec<f32>, Vec<String>) {
        space_of(&self.env)
    }

    /// The observation's layout as JSON: a list of fields (name, start, len, unit, low, high,
    /// description, positions).
    fn observation_layout_json(&self) -> String {
        self.env.task().observation_layout().to_json()
    }

    /// Number of action entries.
    fn action_len(&self) -> usize {
        self.env.action_len()
    }

    /// `(min, max)` command voltages (V) that actions −1 and +1 map to.
    fn voltage_limits(&self) -> (f64, f64) {
        let l = self.env.task().voltage_limits();
        (l.min, l.max)
    }

    /// Starts an episode (reseeded with `seed` if given); returns the observation.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut obs = vec![0.0f32; self.env.observation_space().len()];
        let env = &mut self.env;
        py.detach(|| env.reset(seed, &mut obs)).py()?;
        Ok(obs.into_pyarray(py))
    }

    /// One step with a float32 action; returns `(obs, reward, terminated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: PyReadonlyArray1<'py, f32>) -> PyResult<StepResult<'py>> {
        let action = action.as_slice()?.to_vec();
        let mut obs = vec![0.0f32; self.env.observation_space().len()];
        let env = &mut self.env;
        let outcome = py.detach(|| env.step(&action, &mut obs)).py()?;
        Ok((obs.into_pyarray(py), outcome.reward, outcome.terminated, outcome_dict(py, &outcome)?))
    }

    /// An RGB frame `(height, width, 3)` uint8 of the current state.
    #[pyo3(signature = (width=400, height=240))]
    fn render_rgb<'py>(&self, py: Python<'py>, width: u32, height: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let mut buf = Vec::new();
        let env = &self.env;
        let (w, h) = py.detach(|| env.render_rgb(width, height, &mut buf));
        let frame = Array3::from_shape_vec((h as usize, w as usize, 3), buf)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("frame of the wrong size: {e}")))?;
        Ok(frame.into_pyarray(py))
    }

    /// A snapshot of the environment's state as bytes (see `set_state`).
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(py, &self.env.snapshot().py()?))
    }

    /// Restores a snapshot of an environment of the same task and options; returns the
    /// observation it had. Foreign or damaged bytes raise ValueError and change nothing.
    fn set_state<'py>(&mut self, py: Python<'py>, state: &[u8]) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.env.restore(state).py()?;
        Ok(self.env.last_observation().to_vec().into_pyarray(py))
    }

    /// Rolls out `actions` (float32, `(branches, horizon, action_len)`) from the snapshot
    /// `state` in parallel without touching this environment; returns `(obs (branches,
    /// horizon, obs_len), rewards (branches, horizon), terminated (branches, horizon),
    /// steps (branches,))`. A branch stops at termination (later rows repeat its last
    /// observation with reward 0).
    fn rollouts<'py>(
        &self,
        py: Python<'py>,
        state: &[u8],
        actions: PyReadonlyArray3<'py, f32>,
    ) -> PyResult<RolloutResult<'py>> {
        let shape = actions.shape().to_vec();
        if !actions.is_c_contiguous() {
            return Err(PyValueError::new_err("actions must be a C-contiguous float32 array"));
        }
        let (k, t) = (shape[0], shape[1]);
        let acts = actions.as_slice()?;
        let env = &self.env;
        let out = py.detach(|| rollouts(env, state, acts, k, t)).py()?;
        let d = self.env.observation_space().len();
        let obs = Array3::from_shape_vec((k, t, d), out.obs).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let rewards = Array2::from_shape_vec((k, t), out.rewards).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let term = Array2::from_shape_vec((k, t), out.terminated).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((obs.into_pyarray(py), rewards.into_pyarray(py), term.into_pyarray(py), out.steps.into_pyarray(py)))
    }

    /// The current course of a crawling task: `(roof vertices [(x, y)] in m (empty: no
    /// roof), start x, finish x, back-end x, front-end x)` in world metres; `None` for
    /// `TargetShape`.
    fn course(&self) -> Option<CourseView> {
        let (course, back_x, front_x) = self.env.task().course()?;
        Some((course.roof.vertices().to_vec(), course.start_x, course.finish_x, back_x, front_x))
    }

    /// A copy of this environment, its state included (for branching the simulation).
    fn copy(&self) -> NativeEnv {
        NativeEnv { env: self.env.clone(), task: self.task.clone(), options: self.options.clone() }
    }
}
