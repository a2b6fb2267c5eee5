//! `NativeVecEnv`: N Rust environments stepped in parallel with the GIL released. The Python
//! class `inchworm.vector.InchwormVectorEnv` (a `gymnasium.vector.VectorEnv`) holds one.

use crate::errors::IntoPyResult;
use crate::single::space_of;
use inchworm::rl::{AutoresetMode, Batch, EnvConfig, TaskKind, VecEnv};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `(obs, rewards, terminated, truncated, final_mask, final_obs)` of a batched step.
type StepResult<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Option<Bound<'py, PyArray1<bool>>>,
    Option<Bound<'py, PyArray2<f32>>>,
);

/// N Rust environments of one task.
#[pyclass(module = "inchworm._native")]
pub struct NativeVecEnv {
    venv: VecEnv,
    /// The last observation of every sub-environment (a masked reset returns the full batch).
    last_obs: Vec<f32>,
}

impl NativeVecEnv {
    fn rows<'py, T: numpy::Element>(&self, data: Vec<T>, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<T>>> {
        let (n, d) = (self.venv.num_envs(), self.venv.obs_len());
        let a = Array2::from_shape_vec((n, d), data).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }
}

#[pymethods]
impl NativeVecEnv {
    /// `NativeVecEnv(task, options_json, num_envs, autoreset_mode="NextStep",
    /// max_episode_steps=None, num_threads=None)`.
    #[new]
    #[pyo3(signature = (task, options_json, num_envs, autoreset_mode="NextStep", max_episode_steps=None, num_threads=None))]
    fn new(
        task: &str,
        options_json: &str,
        num_envs: usize,
        autoreset_mode: &str,
        max_episode_steps: Option<u64>,
        num_threads: Option<usize>,
    ) -> PyResult<Self> {
        let kind = TaskKind::from_name(task).py()?;
        let config = EnvConfig::from_json(options_json).py()?;
        let mode = AutoresetMode::from_name(autoreset_mode).py()?;
        let venv = VecEnv::new(kind, &config, num_envs, mode, max_episode_steps, num_threads).py()?;
        let last_obs = vec![0.0; venv.num_envs() * venv.obs_len()];
        Ok(NativeVecEnv { venv, last_obs })
    }

    /// Number of sub-environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.num_envs()
    }

    /// `(low, high, labels)` of one sub-environment's observation box.
    fn observation_space(&self) -> (Vec<f32>, Vec<f32>, Vec<String>) {
        space_of(&self.venv.envs()[0])
    }

    /// The observation's layout as JSON (see `NativeEnv.observation_layout_json`).
    fn observation_layout_json(&self) -> String {
        self.venv.envs()[0].task().observation_layout().to_json()
    }

    /// Number of action entries of one sub-environment.
    fn action_len(&self) -> usize {
        self.venv.action_len()
    }

    /// Resets the sub-environments selected by `mask` (all if None), reseeding those with a
    /// seed in `seeds`; returns the observations of all (stale rows for the others).
    #[pyo3(signature = (seeds=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut obs = self.last_obs.clone();
        let venv = &mut self.venv;
        py.detach(|| venv.reset(seeds.as_deref(), mask.as_deref(), &mut obs)).py()?;
        self.last_obs.copy_from_slice(&obs);
        self.rows(obs, py)
    }

    /// Steps every sub-environment with its row of the float32 `(num_envs, action_len)`
    /// actions. Returns `(obs, rewards, terminated, truncated, final_mask, final_obs)`; the
    /// last two are None except in SameStep mode.
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f32>) -> PyResult<StepResult<'py>> {
        let (n, d) = (self.venv.num_envs(), self.venv.obs_len());
        if !actions.is_c_contiguous() {
            return Err(PyValueError::new_err("actions must be a C-contiguous float32 array"));
        }
        let actions = actions.as_slice()?;
        let mut obs = vec![0.0f32; n * d];
        let (mut rewards, mut terminated, mut truncated) = (vec![0.0f64; n], vec![false; n], vec![false; n]);
        let venv = &mut self.venv;
        let last = &mut self.last_obs;
        py.detach(|| {
            let batch =
                Batch { obs: &mut obs, rewards: &mut rewards, terminated: &mut terminated, truncated: &mut truncated };
            venv.step(actions, batch).map(|()| last.copy_from_slice(&obs))
        })
        .py()?;
        let (final_mask, final_obs) = if self.venv.mode() == AutoresetMode::SameStep {
            let (mask, fin) = self.venv.final_observations();
            (Some(mask.into_pyarray(py)), Some(self.rows(fin.to_vec(), py)?))
        } else {
            (None, None)
        };
        let obs = self.rows(obs, py)?;
        Ok((
            obs,
            rewards.into_pyarray(py),
            terminated.into_pyarray(py),
            truncated.into_pyarray(py),
            final_mask,
            final_obs,
        ))
    }

    /// What the last step reported, as arrays: `success`, `collided`, `sim_unstable`,
    /// `displacement_cm`, `clearance_cm` (NaN where no roof was overhead), `shape_error_cm2`
    /// (NaN except for TargetShape), `max_slope_rad` (the step's largest slope; NaN after a
    /// solver failure) and `fidelity` (a list of `"small_slope"` / `"exact"`: the model of
    /// the step's steepest shape).
    fn last_outcomes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o: Vec<_> = self.venv.outcomes().copied().collect();
        let d = PyDict::new(py);
        d.set_item("success", o.iter().map(|x| x.success).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("collided", o.iter().map(|x| x.collided).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("sim_unstable", o.iter().map(|x| x.sim_unstable).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("displacement_cm", o.iter().map(|x| 100.0 * x.displacement).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("clearance_cm", o.iter().map(|x| -100.0 * x.delta_max).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("shape_error_cm2", o.iter().map(|x| 1e4 * x.shape_error).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("max_slope_rad", o.iter().map(|x| x.max_slope).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("fidelity", o.iter().map(|x| x.fidelity.name()).collect::<Vec<_>>())?;
        Ok(d)
    }

    /// A snapshot of sub-environment `index` as bytes.
    fn get_state<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        Ok(pyo3::types::PyBytes::new(py, &self.venv.snapshot(index).py()?))
    }

    /// Restores a snapshot into sub-environment `index`; returns its observation (also
    /// written into the batch returned by a later masked reset).
    fn set_state<'py>(&mut self, py: Python<'py>, index: usize, state: &[u8]) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let d = self.venv.obs_len();
        let obs = self.venv.restore(index, state).py()?.to_vec();
        self.last_obs[index * d..(index + 1) * d].copy_from_slice(&obs);
        Ok(obs.into_pyarray(py))
    }

    /// An RGB frame `(height, width, 3)` uint8 of sub-environment `index`.
    #[pyo3(signature = (index, width=400, height=240))]
    fn render_rgb<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let env = self.venv.envs().get(index).ok_or_else(|| {
            PyIndexError::new_err(format!("environment {index} does not exist ({} environments)", self.venv.num_envs()))
        })?;
        let mut buf = Vec::new();
        let (w, h) = py.detach(|| env.render_rgb(width, height, &mut buf));
        let frame = Array3::from_shape_vec((h as usize, w as usize, 3), buf)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("frame of the wrong size: {e}")))?;
        Ok(frame.into_pyarray(py))
    }
}
