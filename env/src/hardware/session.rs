//! A `RoofCrawl` session on a robot, assembled the one way the CLI and the Python bindings
//! share: the robot (the twin of [`TwinConfig`], a recorded session, a rig behind its helper,
//! chosen by [`open_robot`]), logged, behind the interlocks and the model shield, under the
//! task.

use super::camera::CameraOptions;
use super::file_robot::FileRobot;
use super::interlock::{InterlockSettings, Interlocked};
use super::log::{Logged, SessionLog};
use super::pipe_robot::{find_helper, EStopRelay, PipeRobot, PipeTimeouts};
use super::shield::ModelShield;
use super::twin::{SimulatedRobot, TwinOptions};
use crate::effects::{AppliedEffect, EffectStack};
use crate::error::{Error, Result};
use crate::plant::Plant;
use crate::rl::{tallest_arch, EnvConfig, RoofCrawl};
use crate::robot::Robot;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The twin's settings in user units (JSON keys as the field names; all optional).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TwinConfig {
    /// Seed of the camera's noise and losses.
    pub seed: u64,
    /// Hidden effects, `NAME:param=value[,param=value]` each.
    pub effects: Vec<String>,
    /// Camera noise per point (mm, standard deviation).
    pub camera_noise_mm: f64,
    /// Noise of the measured position (mm, standard deviation).
    pub position_noise_mm: f64,
    /// Camera latency (ms).
    pub latency_ms: f64,
    /// The share of frames that never arrive.
    pub drop_frames: f64,
    /// The share of frames that arrive 0.2 s late.
    pub late_frames: f64,
    /// The converters' slew limit (V/s), none if absent.
    pub converter_slew_v_per_s: Option<f64>,
    /// Samples after which the DAQ stops acknowledging.
    pub stuck_after: Option<u64>,
}

impl TwinConfig {
    /// The twin's options; errors name the bad setting.
    pub fn options(&self) -> Result<TwinOptions> {
        let effects = self.effects.iter().map(|s| AppliedEffect::parse(s)).collect::<Result<Vec<_>>>()?;
        for (name, v) in [
            ("camera_noise_mm", self.camera_noise_mm),
            ("position_noise_mm", self.position_noise_mm),
            ("latency_ms", self.latency_ms),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(format!("twin {name}"), format!("{v} must be ≥ 0")));
            }
        }
        let camera = CameraOptions {
            noise_m: 1e-3 * self.camera_noise_mm,
            position_noise_m: 1e-3 * self.position_noise_mm,
            latency_s: 1e-3 * self.latency_ms,
            drop_probability: self.drop_frames,
            late_probability: self.late_frames,
            ..CameraOptions::default()
        };
        camera.validate()?;
        Ok(TwinOptions {
            seed: self.seed,
            effects: EffectStack::new(effects),
            camera,
            slew_v_per_s: self.converter_slew_v_per_s,
            stuck_after: self.stuck_after,
            ..TwinOptions::default()
        })
    }
}

/// The plant stack of a session on robot `P`: what the task drives.
pub type SessionStack<P> = Interlocked<Logged<P>>;

/// The plant stack of a session on the twin.
pub type TwinStack = SessionStack<SimulatedRobot>;

/// How a session keeps the robot safe: the interlocks' settings and the model of their
/// shield.
#[derive(Clone, Debug, Default)]
pub struct SessionSafety {
    /// The interlocks' limits (their `default_samples` become the environment's sub-steps).
    pub interlocks: InterlockSettings,
    /// The effects the shield's model includes: the controller's model effects (those a
    /// diagnosis named), so that the shield predicts what the controller predicts.
    pub model_effects: EffectStack,
}

impl From<InterlockSettings> for SessionSafety {
    /// The interlocks with `interlocks`, the shield's model the plain robot.
    fn from(interlocks: InterlockSettings) -> SessionSafety {
        SessionSafety { interlocks, model_effects: EffectStack::default() }
    }
}

/// `RoofCrawl` with `config`'s options on the twin of `robot` with `twin`'s settings,
/// logged to `log_path`, behind interlocks with `safety`; returns the task and its log.
pub fn roof_crawl_on_twin(
    config: &EnvConfig,
    robot: &Robot,
    twin: &TwinConfig,
    (log_path, safety): (&Path, SessionSafety),
) -> Result<(RoofCrawl<TwinStack>, SessionLog)> {
    roof_crawl_on_robot(config, robot, twin_for_env(config, robot, twin)?, (log_path, safety))
}

/// The twin of `robot` with `twin`'s settings, its simulator sub-stepping as `config`'s
/// environment does.
pub fn twin_for_env(config: &EnvConfig, robot: &Robot, twin: &TwinConfig) -> Result<SimulatedRobot> {
    let substeps = config.substeps.unwrap_or(crate::sim::CrawlOptions::default().substeps);
    let options = TwinOptions { crawl: crate::sim::CrawlOptions { substeps, ..Default::default() }, ..twin.options()? };
    SimulatedRobot::new(robot.clone(), options, 0.0)
}

/// `RoofCrawl` with `config`'s options on `plant` (the twin of `robot`, e.g. one with a
/// vision [`super::FrameSource`], a recorded session, a rig), logged to `log_path`, behind
/// interlocks with `safety`'s settings and the model shield (`robot` with `safety`'s model
/// effects as the model).
pub fn roof_crawl_on_robot<P: Plant>(
    config: &EnvConfig,
    robot: &Robot,
    plant: P,
    (log_path, safety): (&Path, SessionSafety),
) -> Result<(RoofCrawl<SessionStack<P>>, SessionLog)> {
    let substeps = config.substeps.unwrap_or(crate::sim::CrawlOptions::default().substeps);
    let log = SessionLog::create(log_path)?;
    let logged = Logged::new(plant, log.clone())?;
    let settings = InterlockSettings { default_samples: substeps, ..safety.interlocks };
    let shield = ModelShield::new(robot.clone())?.with_effects(safety.model_effects)?;
    let safe = Interlocked::new(logged, settings)?.with_observer(log.observer()).with_shield(shield);
    Ok((RoofCrawl::with_plant(config, safe, tallest_arch(robot)?)?, log))
}

/// The robot `spec` names, for `what` (the setting, in errors): `file:LOG.mcap` (a recorded
/// session, [`FileRobot`]) or `zenoh:<id>[@ENDPOINT]` (a rig over Zenoh, through the
/// `inchworm-robot-zenoh` helper found beside this executable or on `PATH`, a [`PipeRobot`];
/// without an endpoint the helper connects to `INCHWORM_CONNECT`, else
/// `tcp/127.0.0.1:7448`). Returns it with the relay of its e-stop presses (a rig's `estop`
/// key): connect that to the session's interlocks.
pub fn open_robot(spec: &str, what: &str) -> Result<(Box<dyn Plant>, EStopRelay)> {
    if let Some(path) = spec.strip_prefix("file:") {
        return Ok((Box::new(FileRobot::open(Path::new(path))?), EStopRelay::default()));
    }
    let Some(rig) = spec.strip_prefix("zenoh:") else {
        return Err(Error::invalid(what, format!("'{spec}' is not file:LOG.mcap or zenoh:<id>[@ENDPOINT]")));
    };
    let (id, endpoint) = rig.split_once('@').map_or((rig, None), |(i, e)| (i, Some(e)));
    if id.is_empty() || endpoint == Some("") {
        return Err(Error::invalid(what, format!("'{spec}' must be zenoh:<id> or zenoh:<id>@<endpoint>")));
    }
    let helper = find_helper("inchworm-robot-zenoh")?;
    let mut args = vec![id.to_string()];
    if let Some(e) = endpoint {
        args.extend(["--connect".to_string(), e.to_string()]);
    }
    let robot = PipeRobot::spawn(&helper, &args, PipeTimeouts::default())?;
    let relay = robot.estop_relay();
    Ok((Box::new(robot), relay))
}
