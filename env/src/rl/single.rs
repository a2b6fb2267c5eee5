//! One environment: a task, its random stream and the episode bookkeeping, with gymnasium's
//! `reset`/`step` contract. Bad actions are errors (nothing is stepped); a model failure
//! inside a step ends the episode with `sim_unstable` and the last good observation.

use super::action::voltages_of;
use super::config::EnvConfig;
use super::registry::{BoxedTask, TaskKind};
use super::snapshot::{fingerprint, EnvSnapshot};
use super::spaces::BoxSpace;
use super::task::{StepOutcome, Task};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::render::raster::{render_rgb, RasterOptions};
use crate::render::scene::Scene;

/// The height window of environment frames (m): the ground, with room for the tallest arch
/// and roof of the training courses.
pub const FRAME_Y_RANGE_M: (f64, f64) = (-0.002, 0.025);

/// A random seed for an environment nobody seeded (as gymnasium seeds from entropy).
pub(crate) fn entropy_seed() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64));
    h.finish()
}

/// One environment.
#[derive(Clone, Debug)]
pub struct Env {
    task: BoxedTask,
    /// The task and options, to refuse snapshots of other environments.
    fingerprint: String,
    rng: Rng,
    episode_steps: u64,
    voltages: Vec<f64>,
    last_obs: Vec<f32>,
    started: bool,
    ended: bool,
}

impl Env {
    /// The environment of task `kind` with `config`'s options; unseeded until the first
    /// `reset(Some(seed))` (an unseeded reset draws from entropy).
    pub fn new(kind: TaskKind, config: &EnvConfig) -> Result<Env> {
        let task = kind.build(config)?;
        let d = task.observation_space().len();
        Ok(Env {
            task,
            fingerprint: fingerprint(kind, config),
            rng: Rng::seed_from_u64(entropy_seed()),
            episode_steps: 0,
            voltages: Vec::new(),
            last_obs: vec![0.0; d],
            started: false,
            ended: false,
        })
    }

    /// Reseeds the random stream (the next `reset(None)` draws from it).
    pub fn seed(&mut self, seed: u64) {
        self.rng = Rng::seed_from_u64(seed);
    }

    /// The task.
    pub fn task(&self) -> &dyn Task {
        &*self.task
    }

    /// The observation space.
    pub fn observation_space(&self) -> &BoxSpace {
        self.task.observation_space()
    }

    /// Number of action entries.
    pub fn action_len(&self) -> usize {
        self.task.action_len()
    }

    /// Steps taken in the current episode.
    pub fn episode_steps(&self) -> u64 {
        self.episode_steps
    }

    /// A snapshot of everything that determines this environment's future (see
    /// [`super::snapshot`]).
    pub fn snapshot(&self) -> Result<Vec<u8>> {
        Ok(EnvSnapshot {
            fingerprint: self.fingerprint.clone(),
            rng: self.rng.state(),
            started: self.started,
            ended: self.ended,
            episode_steps: self.episode_steps,
            last_obs: self.last_obs.clone(),
            task: self.task.state()?,
        }
        .to_bytes())
    }

    /// Restores a snapshot of an environment of the same task and options; on any error the
    /// environment is left as it was.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<()> {
        let snap = EnvSnapshot::from_bytes(bytes)?;
        if snap.fingerprint != self.fingerprint {
            return Err(Error::invalid(
                "snapshot",
                "was taken from an environment of another task or with other options",
            ));
        }
        if snap.last_obs.len() != self.last_obs.len() {
            return Err(Error::invalid("snapshot", "has an observation of the wrong length"));
        }
        let mut task = self.task.clone();
        task.restore(&snap.task)?;
        self.task = task;
        self.rng = Rng::from_state(snap.rng);
        self.started = snap.started;
        self.ended = snap.ended;
        self.episode_steps = snap.episode_steps;
        self.last_obs = snap.last_obs;
        Ok(())
    }

    /// The last observation (after the last reset or step).
    pub fn last_observation(&self) -> &[f32] {
        &self.last_obs
    }

    /// True once the episode has terminated (a new `reset` is needed).
    pub fn ended(&self) -> bool {
        self.ended
    }

    /// Starts an episode, reseeding the random stream with `seed` if given (else continuing
    /// it); writes the first observation into `obs`.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        self.check_obs_len(obs)?;
        if let Some(s) = seed {
            self.rng = Rng::seed_from_u64(s);
        }
        self.task.reset(&mut self.rng, obs)?;
        self.last_obs.copy_from_slice(obs);
        self.started = true;
        self.ended = false;
        self.episode_steps = 0;
        Ok(())
    }

    /// Checks `action` (length, finite entries) without stepping.
    pub fn check_action(&self, action: &[f32]) -> Result<()> {
        let mut v = Vec::with_capacity(action.len());
        voltages_of(&self.task.voltage_limits(), action, self.action_len(), &mut v)
    }

    /// One step. Errors (nothing stepped) for a bad action or when the episode has not been
    /// reset or has terminated; a model failure ends the episode with `sim_unstable`, reward
    /// 0 and the previous observation.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome> {
        self.check_obs_len(obs)?;
        if !self.started {
            return Err(Error::invalid("step", "the environment has not been reset; call reset() first"));
        }
        if self.ended {
            return Err(Error::invalid("step", "the episode has terminated; call reset() first"));
        }
        let limits = self.task.voltage_limits();
        let mut voltages = std::mem::take(&mut self.voltages);
        let checked = voltages_of(&limits, action, self.action_len(), &mut voltages);
        let result = checked.map(|()| self.task.step(&voltages, obs));
        self.voltages = voltages;
        let outcome = match result? {
            Ok(outcome) => {
                self.last_obs.copy_from_slice(obs);
                outcome
            }
            Err(_) => {
                obs.copy_from_slice(&self.last_obs);
                StepOutcome {
                    terminated: true,
                    sim_unstable: true,
                    delta_max: f64::NAN,
                    shape_error: f64::NAN,
                    max_slope: f64::NAN,
                    ..StepOutcome::default()
                }
            }
        };
        self.ended = outcome.terminated;
        self.episode_steps += 1;
        Ok(outcome)
    }

    /// A picture of the current state.
    pub fn scene(&self) -> Scene {
        self.task.scene()
    }

    /// An RGB frame (`height × width × 3` bytes, top row first) of the current state, with
    /// a fixed height window ([`FRAME_Y_RANGE_M`]) so frames of an episode line up. Returns
    /// the frame's `(width, height)` (the requested size, clamped to the rasteriser's range).
    pub fn render_rgb(&self, width: u32, height: u32, out: &mut Vec<u8>) -> (u32, u32) {
        let options = RasterOptions { width, height, y_range: Some(FRAME_Y_RANGE_M), ..RasterOptions::default() };
        let view = render_rgb(&self.scene(), &options, out);
        (view.width, view.height)
    }

    fn check_obs_len(&self, obs: &[f32]) -> Result<()> {
        if obs.len() != self.last_obs.len() {
            return Err(Error::invalid(
                "observation buffer",
                format!("has {} entries, the observation space has {}", obs.len(), self.last_obs.len()),
            ));
        }
        Ok(())
    }
}
