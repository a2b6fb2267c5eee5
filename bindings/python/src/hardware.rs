//! `NativeTwinSession`: `RoofCrawl` on the hardware twin, behind the interlocks, logged to
//! MCAP. The Python function `inchworm.hardware.replay` drives it with an SB3 policy.

use crate::errors::IntoPyResult;
use crate::single::outcome_dict;
use inchworm::hardware::{roof_crawl_on_twin, InterlockSettings, SessionLog, TwinConfig, TwinStack};
use inchworm::math::Rng;
use inchworm::rl::{voltages_of, EnvConfig, RoofCrawl, Task};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `(obs, reward, terminated, info)` of a step.
type StepResult<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>);

/// A `RoofCrawl` session on the twin.
#[pyclass(module = "inchworm._native", unsendable)]
pub struct NativeTwinSession {
    task: RoofCrawl<TwinStack>,
    log: SessionLog,
}

#[pymethods]
impl NativeTwinSession {
    /// `NativeTwinSession(options_json, twin_json, log_path, slew_v_per_s=5000)`: the
    /// environment's options (as for `RoofCrawl`), the twin's settings (see
    /// `inchworm.hardware.SimulatedRobot`), the MCAP log to write, the interlocks' slew limit.
    #[new]
    #[pyo3(signature = (options_json, twin_json, log_path, slew_v_per_s=5000.0))]
    fn new(options_json: &str, twin_json: &str, log_path: &str, slew_v_per_s: f64) -> PyResult<Self> {
        let config = EnvConfig::from_json(options_json).py()?;
        let twin: TwinConfig =
            serde_json::from_str(twin_json).map_err(|e| PyValueError::new_err(format!("twin settings: {e}")))?;
        let robot = config.load_robot().py()?;
        let settings = InterlockSettings { slew_v_per_s, ..InterlockSettings::default() };
        let (task, log) =
            roof_crawl_on_twin(&config, &robot, &twin, (std::path::Path::new(log_path), settings)).py()?;
        Ok(NativeTwinSession { task, log })
    }

    /// Starts the episode (the course drawn with `seed`); returns the observation.
    #[pyo3(signature = (seed=0))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut obs = vec![0.0f32; self.task.observation_layout().space().len()];
        self.task.reset(&mut Rng::seed_from_u64(seed), &mut obs).py()?;
        Ok(obs.into_pyarray(py))
    }

    /// One gait cycle with a float32 action in [-1, 1]; returns `(obs, reward, terminated,
    /// info)`. A non-finite action raises ValueError (nothing moves).
    fn step<'py>(&mut self, py: Python<'py>, action: PyReadonlyArray1<'py, f32>) -> PyResult<StepResult<'py>> {
        let mut voltages = Vec::new();
        voltages_of(&self.task.voltage_limits(), action.as_slice()?, self.task.action_len(), &mut voltages).py()?;
        let mut obs = vec![0.0f32; self.task.observation_layout().space().len()];
        let outcome = self.task.step(&voltages, &mut obs).py()?;
        let info = outcome_dict(py, &outcome)?;
        info.set_item("interventions", self.task.plant().total_interventions())?;
        Ok((obs.into_pyarray(py), outcome.reward, outcome.terminated, info))
    }

    /// Interventions of the interlocks so far, by kind (`{"slew": 3, ...}`).
    fn interventions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (kind, n) in self.task.plant().counts() {
            let name = serde_json::to_value(kind).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
            d.set_item(name, n)?;
        }
        Ok(d)
    }

    /// Log records written (and flushed) so far.
    fn log_records(&self) -> u64 {
        self.log.records()
    }

    /// Closes the log (writes its summary section).
    fn close(&self) -> PyResult<()> {
        self.log.close().py()
    }
}
