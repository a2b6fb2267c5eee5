//! `NativeReplaySession`: `RoofCrawl` on a robot (the hardware twin, a recorded session, a
//! rig behind its helper process), behind the interlocks, logged to MCAP. The Python
//! function `inchworm.hardware.replay` drives it with an SB3 policy.

use crate::errors::IntoPyResult;
use crate::single::outcome_dict;
use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::hardware::{
    open_robot, roof_crawl_on_robot, twin_for_env, EStopRelay, FrameSource, InterlockSettings, SessionLog,
    SessionSafety, SessionStack, TrueView, TwinConfig, VisionMeasurement,
};
use inchworm::math::Rng;
use inchworm::plant::Plant;
use inchworm::render::camera::{render_camera_frame as render_frame, CameraScene, CameraSetup};
use inchworm::rl::{voltages_of, EnvConfig, RoofCrawl, Task};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `(obs, reward, terminated, info)` of a step.
type StepResult<'py> = (Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>);

/// A `RoofCrawl` session on a robot.
#[pyclass(module = "inchworm._native", unsendable)]
pub struct NativeReplaySession {
    task: RoofCrawl<SessionStack<Box<dyn Plant>>>,
    log: SessionLog,
}

/// The session of `config` on `plant` (a model of `robot`), its e-stop presses (a rig's)
/// relayed to the interlocks.
fn session_on(
    config: &EnvConfig,
    robot: &inchworm::robot::Robot,
    (plant, relay): (Box<dyn Plant>, EStopRelay),
    log_path: &str,
    (slew_v_per_s, model_effects): (f64, Vec<String>),
) -> PyResult<NativeReplaySession> {
    let effects = model_effects.iter().map(|s| AppliedEffect::parse(s)).collect::<inchworm::Result<Vec<_>>>().py()?;
    let safety = SessionSafety {
        interlocks: InterlockSettings { slew_v_per_s, ..InterlockSettings::default() },
        model_effects: EffectStack::new(effects),
    };
    let (task, log) = roof_crawl_on_robot(config, robot, plant, (std::path::Path::new(log_path), safety)).py()?;
    relay.connect(task.plant().estop());
    Ok(NativeReplaySession { task, log })
}

#[pymethods]
impl NativeReplaySession {
    /// `NativeReplaySession(options_json, twin_json, log_path, slew_v_per_s=5000,
    /// frame_source=None, model_effects=[])`: a session on the twin. The environment's
    /// options (as for `RoofCrawl`), the twin's settings (see
    /// `inchworm.hardware.SimulatedRobot`), the MCAP log to write, the interlocks' slew limit,
    /// the effects the shield's model includes.
    /// `frame_source`, if given, is a camera of Python's: called as
    /// `frame_source(underside_m, thickness_m, t_s)` with the true underside (world, an
    /// (n, 2) float64 array) of every frame, it returns `(back_x_m, points_m)` — the measured
    /// back end and underside (body frame, (k, 2)) — e.g. a renderer and `inchworm.vision`.
    #[new]
    #[pyo3(signature = (options_json, twin_json, log_path, slew_v_per_s=5000.0, frame_source=None, model_effects=Vec::new()))]
    fn new(
        options_json: &str,
        twin_json: &str,
        log_path: &str,
        slew_v_per_s: f64,
        frame_source: Option<Py<PyAny>>,
        model_effects: Vec<String>,
    ) -> PyResult<Self> {
        let config = EnvConfig::from_json(options_json).py()?;
        let twin: TwinConfig =
            serde_json::from_str(twin_json).map_err(|e| PyValueError::new_err(format!("twin settings: {e}")))?;
        let robot = config.load_robot().py()?;
        let mut robot_twin = twin_for_env(&config, &robot, &twin).py()?;
        if let Some(source) = frame_source {
            robot_twin.set_frame_source(std::sync::Arc::new(PythonCamera(source)));
        }
        let plant: Box<dyn Plant> = Box::new(robot_twin);
        session_on(&config, &robot, (plant, EStopRelay::default()), log_path, (slew_v_per_s, model_effects))
    }

    /// `NativeReplaySession.on_robot(options_json, robot, log_path, slew_v_per_s=5000,
    /// model_effects=[])`: a session on the robot `robot` names: `zenoh:<id>[@ENDPOINT]` (a
    /// rig, through the `inchworm-robot-zenoh` helper on `PATH`: this extension links no
    /// Zenoh) or `file:LOG.mcap` (a recorded session). A rig's `estop` key presses the
    /// interlocks' e-stop.
    #[staticmethod]
    #[pyo3(signature = (options_json, robot, log_path, slew_v_per_s=5000.0, model_effects=Vec::new()))]
    fn on_robot(
        options_json: &str,
        robot: &str,
        log_path: &str,
        slew_v_per_s: f64,
        model_effects: Vec<String>,
    ) -> PyResult<Self> {
        let config = EnvConfig::from_json(options_json).py()?;
        let model = config.load_robot().py()?;
        let plant = open_robot(robot, "robot").py()?;
        session_on(&config, &model, plant, log_path, (slew_v_per_s, model_effects))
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

/// A Python callable as the twin's camera (see `NativeReplaySession`'s `frame_source`).
struct PythonCamera(Py<PyAny>);

impl FrameSource for PythonCamera {
    fn measure(&self, view: &TrueView<'_>) -> inchworm::Result<VisionMeasurement> {
        let failed = |e: PyErr| inchworm::Error::invalid("the Python frame source", e.to_string());
        Python::attach(|py| {
            let underside = points_array(py, view.underside).map_err(failed)?;
            let out = self.0.bind(py).call1((underside, view.thickness, view.t_s)).map_err(failed)?;
            let (back_x, points): (f64, PyReadonlyArray2<'_, f64>) = out.extract().map_err(|e: PyErr| failed(e))?;
            let points = points_of(&points).map_err(failed)?;
            Ok(VisionMeasurement { back_x, points })
        })
    }
}

/// `points` as an (n, 2) float64 array.
fn points_array<'py>(py: Python<'py>, points: &[(f64, f64)]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.0, p.1]).collect();
    let a = Array2::from_shape_vec((points.len(), 2), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// The rows of an (n, 2) array as points.
fn points_of(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<(f64, f64)>> {
    let view = a.as_array();
    if view.ncols() != 2 {
        return Err(PyValueError::new_err(format!("points must have shape (n, 2), got {:?}", view.shape())));
    }
    Ok(view.rows().into_iter().map(|r| (r[0], r[1])).collect())
}

/// `camera_setup_json(setup_json="{}")`: the camera setup with every default filled in
/// (see `inchworm::render::camera::CameraSetup`), as JSON.
#[pyfunction]
#[pyo3(signature = (setup_json="{}"))]
pub fn camera_setup_json(setup_json: &str) -> PyResult<String> {
    let setup = CameraSetup::from_json(setup_json).py()?;
    serde_json::to_string(&setup).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `render_camera_frame(underside_m, thickness_m, roof_m=None, setup_json="{}")`: the
/// frame a bench camera takes of the strip (world underside, an (n, 2) array in m), the
/// floor, the roof line ((k, 2), m) and the calibration marks: an (H, W, 3) uint8 array.
#[pyfunction]
#[pyo3(signature = (underside_m, thickness_m, roof_m=None, setup_json="{}"))]
pub fn render_camera_frame<'py>(
    py: Python<'py>,
    underside_m: PyReadonlyArray2<'py, f64>,
    thickness_m: f64,
    roof_m: Option<PyReadonlyArray2<'py, f64>>,
    setup_json: &str,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let setup = CameraSetup::from_json(setup_json).py()?;
    let scene = CameraScene {
        underside: points_of(&underside_m)?,
        thickness: thickness_m,
        roof: roof_m.as_ref().map(points_of).transpose()?,
    };
    let mut rgb = Vec::new();
    py.detach(|| render_frame(&scene, &setup, &mut rgb)).py()?;
    let a = Array3::from_shape_vec((setup.height_px as usize, setup.width_px as usize, 3), rgb)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}
