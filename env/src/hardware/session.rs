//! A `RoofCrawl` session on the twin, assembled the one way the CLI and the Python bindings
//! share: the twin of [`TwinConfig`], logged, behind the interlocks, under the task.

use super::camera::CameraOptions;
use super::interlock::{InterlockSettings, Interlocked};
use super::log::{Logged, SessionLog};
use super::shield::ModelShield;
use super::twin::{SimulatedRobot, TwinOptions};
use crate::effects::{AppliedEffect, EffectStack};
use crate::error::{Error, Result};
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

/// The plant stack of a session on the twin: what the task drives.
pub type TwinStack = Interlocked<Logged<SimulatedRobot>>;

/// `RoofCrawl` with `config`'s options on the twin of `robot` with `twin`'s settings,
/// logged to `log_path`, behind interlocks with `settings`; returns the task and its log.
pub fn roof_crawl_on_twin(
    config: &EnvConfig,
    robot: &Robot,
    twin: &TwinConfig,
    (log_path, settings): (&Path, InterlockSettings),
) -> Result<(RoofCrawl<TwinStack>, SessionLog)> {
    roof_crawl_on_robot(config, robot, twin_for_env(config, robot, twin)?, (log_path, settings))
}

/// The twin of `robot` with `twin`'s settings, its simulator sub-stepping as `config`'s
/// environment does.
pub fn twin_for_env(config: &EnvConfig, robot: &Robot, twin: &TwinConfig) -> Result<SimulatedRobot> {
    let substeps = config.substeps.unwrap_or(crate::sim::CrawlOptions::default().substeps);
    let options = TwinOptions { crawl: crate::sim::CrawlOptions { substeps, ..Default::default() }, ..twin.options()? };
    SimulatedRobot::new(robot.clone(), options, 0.0)
}

/// `RoofCrawl` with `config`'s options on `twin` (of `robot`, e.g. one with a vision
/// [`super::FrameSource`]), logged to `log_path`, behind interlocks with `settings` and the
/// model shield (`robot` as the model).
pub fn roof_crawl_on_robot(
    config: &EnvConfig,
    robot: &Robot,
    twin: SimulatedRobot,
    (log_path, settings): (&Path, InterlockSettings),
) -> Result<(RoofCrawl<TwinStack>, SessionLog)> {
    let substeps = config.substeps.unwrap_or(crate::sim::CrawlOptions::default().substeps);
    let log = SessionLog::create(log_path)?;
    let logged = Logged::new(twin, log.clone())?;
    let settings = InterlockSettings { default_samples: substeps, ..settings };
    let safe =
        Interlocked::new(logged, settings)?.with_observer(log.observer()).with_shield(ModelShield::new(robot.clone())?);
    Ok((RoofCrawl::with_plant(config, safe, tallest_arch(robot)?)?, log))
}
