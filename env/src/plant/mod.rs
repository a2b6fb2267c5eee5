//! The plant boundary: what a task, a controller, an interlock or a logger drives.
//!
//! A *plant* takes voltage commands and shows a shape. Behind this one trait sit the crawl
//! simulator ([`crate::sim::Crawler`]), a kinematic test double ([`ScriptedPlant`]), and —
//! outside this module, because they need a transport or a clock — a remote environment, the
//! hardware twin and a real rig. Everything above the boundary (the RL tasks of
//! [`crate::rl`], the controllers of `control/`, safety interlocks `Interlocked<P>` and session
//! logging `Logged<P>` of the hardware side) is written against [`Plant`], never against the
//! simulator's internals, so the same task code builds the observation a policy saw in
//! training from a real robot's measured frames.
//!
//! The primitive is the **phase ramp** ([`Plant::ramp`]): the voltages move linearly from their
//! current values to a target, as in one phase of a gait, and the plant reports every sample
//! it took on the way ([`Sample`]: voltages, position, the profile, the clearance to the
//! roof's safety line) and a summary ([`PhaseReport`]). A simulator samples at its sub-steps,
//! a rig at its camera frames. A single command is a ramp of one sample ([`Plant::command`]).
//!
//! | what | [`crate::sim::Crawler`] | [`ScriptedPlant`] | a rig (hardware side) |
//! |---|---|---|---|
//! | profile | the solved shape (exact) | a closed-form arch | the camera's measured points |
//! | clearance | exact, per sub-step | from its polyline | from the measured polyline |
//! | snapshots | bit-exact | bit-exact | [`crate::Error::Unsupported`] |
//! | physical effects | yes (domain randomisation) | no | they are real |

mod profile;
mod scripted;
mod simulator;

pub use profile::{MeasuredProfile, Profile};
pub use scripted::ScriptedPlant;

use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::robot::VoltageLimits;
use crate::sim::crawl::{CrawlerState, PhaseReport};
use crate::sim::roof::{Clearance, Roof, RoofLoss};

/// What a plant is and what it can do.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantInfo {
    /// A name for messages and logs (`"simulator"`, `"scripted"`, a rig's id).
    pub name: String,
    /// Number of actuators (voltages per command).
    pub actuators: usize,
    /// The command limits (V).
    pub limits: VoltageLimits,
    /// The robot's arc length (m).
    pub length: f64,
    /// Thickness of the strip (m): the top surface lies this far above the profile.
    pub thickness: f64,
    /// True if the profile is measured (a camera), false if it is a model's exact shape.
    pub measured: bool,
    /// True if [`Plant::snapshot`] and [`Plant::restore`] work.
    pub snapshots: bool,
    /// The largest voltage rate the drivers follow (V/s), if the plant has one.
    pub slew_limit: Option<f64>,
}

/// One sample of a phase ramp, as the plant saw it.
#[derive(Clone, Copy)]
pub struct Sample<'a> {
    /// Index of the phase within the caller's gait cycle (as passed to [`Plant::ramp`]).
    pub phase: usize,
    /// Fraction of the ramp reached (1 at its end).
    pub fraction: f64,
    /// The voltages applied (V).
    pub voltages: &'a [f64],
    /// World x of the back end (m).
    pub back_x: f64,
    /// World x of the front end (m).
    pub front_x: f64,
    /// The clearance to the roof's safety line, if a roof was given.
    pub clearance: Option<Clearance>,
    /// The shape at this sample (body frame: x from the back end, height above the floor).
    pub profile: &'a dyn Profile,
    /// When the sample was taken (s on the plant's [`Clock`]), for a plant that lives in time
    /// (the twin, a rig); `None` for a model.
    pub time_s: Option<f64>,
}

/// The clock of a plant that lives in time (the hardware twin, a rig): what a watchdog on
/// stale frames and a command-rate cap read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    /// Seconds since the session started, now.
    pub now_s: f64,
    /// Capture time of the newest frame received (s), `None` before the first.
    pub frame_s: Option<f64>,
    /// The time between two samples of a ramp (the camera's frame period, s).
    pub period_s: f64,
}

/// One phase ramp: from the current voltages to `target`.
#[derive(Clone, Copy, Debug)]
pub struct Ramp<'a> {
    /// The voltages at the ramp's end (V, one per actuator).
    pub target: &'a [f64],
    /// The phase's index within a repeating gait cycle: a simulator remembers the last
    /// cycle's solves by it, so a repeated gait is solved warm. Any value for a single move.
    pub phase: usize,
    /// Samples along the ramp (a simulator's sub-steps); `None` for the plant's own default.
    pub samples: Option<usize>,
    /// The roof to check the clearance against, with its loss parameters (margin).
    pub roof: Option<(&'a Roof, &'a RoofLoss)>,
}

impl<'a> Ramp<'a> {
    /// A ramp to `target` as phase 0, with the plant's default sampling and no roof.
    pub fn to(target: &'a [f64]) -> Ramp<'a> {
        Ramp { target, phase: 0, samples: None, roof: None }
    }

    /// The same ramp as phase `phase` of a cycle.
    pub fn phase(self, phase: usize) -> Ramp<'a> {
        Ramp { phase, ..self }
    }

    /// The same ramp, checked against `roof`.
    pub fn under(self, roof: Option<(&'a Roof, &'a RoofLoss)>) -> Ramp<'a> {
        Ramp { roof, ..self }
    }
}

/// The saved state of a plant that can be branched (see [`Plant::snapshot`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum PlantState {
    /// The crawl simulator's state.
    Simulator(Box<CrawlerState>),
    /// The scripted test double's state: voltages and back-end x.
    Scripted {
        /// The voltages (V).
        voltages: Vec<f64>,
        /// World x of the back end (m).
        back_x: f64,
    },
    /// The state of a plant kept whole in memory (the hardware twin: its simulator, camera
    /// stream and voltage history), to branch a run within the process; it cannot be
    /// encoded (serialising it is an error).
    #[serde(skip)]
    InMemory {
        /// Which plant took it (its [`PlantInfo::name`]).
        plant: String,
        /// The plant's own copy of itself.
        state: std::sync::Arc<dyn std::any::Any + Send + Sync>,
    },
}

/// Something that takes voltage commands and shows a shape: the simulator, a test double, a
/// remote environment, a twin, a real rig. See the [module documentation](self).
pub trait Plant: Send {
    /// What the plant is and can do.
    fn info(&self) -> PlantInfo;

    /// The voltages applied now (V).
    fn voltages(&self) -> &[f64];

    /// World x of the back end (m).
    fn back_x(&self) -> f64;

    /// World x of the front end (m).
    fn front_x(&self) -> f64;

    /// The shape now (body frame), exact or measured as [`PlantInfo::measured`] says.
    fn profile(&self) -> &dyn Profile;

    /// The plant's model of its shape at `voltages` on flat ground, if it has one (for
    /// pictures of moments it did not keep); `None` for a plant without a model (a rig).
    fn model_profile(&self, voltages: &[f64]) -> Option<Box<dyn Profile>> {
        let _ = voltages;
        None
    }

    /// Ramps the voltages linearly to `ramp.target`, calling `on_sample` at every sample
    /// taken on the way (at least one, at the end). Errors: a target of the wrong length,
    /// outside the limits or not finite (nothing moves), or a failure of the plant (the
    /// state is then the last good sample's).
    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport>;

    /// Applies `voltages` as one move (a ramp of a single sample).
    fn command(&mut self, voltages: &[f64]) -> Result<PhaseReport> {
        self.ramp(Ramp { samples: Some(1), ..Ramp::to(voltages) }, &mut |_| {})
    }

    /// The plant's clock, if it lives in time (the hardware twin, a rig); `None` (the
    /// default) for a model, whose ramps take no time.
    fn clock(&self) -> Option<Clock> {
        None
    }

    /// Starts over with the robot flat (0 V) with its back end at `back_x` (m). A simulator
    /// puts it there; a rig that cannot move the robot by hand errors unless `back_x` is
    /// where the robot already lies.
    fn reset(&mut self, back_x: f64) -> Result<()>;

    /// Lets physical effects act from the next move on (domain randomisation). Only a
    /// simulator can: the default refuses.
    fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        let _ = effects;
        Err(Error::unsupported(self.info().name, "physical effects (it is not a simulator)"))
    }

    /// Everything that determines the plant's future, to branch and come back. The default
    /// refuses (real hardware cannot be rewound).
    fn snapshot(&self) -> Result<PlantState> {
        Err(Error::unsupported(self.info().name, "snapshots"))
    }

    /// Restores a state of [`Plant::snapshot`]; errors if it belongs to another plant.
    fn restore(&mut self, state: &PlantState) -> Result<()> {
        let _ = state;
        Err(Error::unsupported(self.info().name, "snapshots"))
    }
}

/// A boxed plant is a plant (a session whose robot is chosen at run time: the twin, a
/// recorded session, a rig behind a helper).
impl<P: Plant + ?Sized> Plant for Box<P> {
    fn info(&self) -> PlantInfo {
        (**self).info()
    }

    fn voltages(&self) -> &[f64] {
        (**self).voltages()
    }

    fn back_x(&self) -> f64 {
        (**self).back_x()
    }

    fn front_x(&self) -> f64 {
        (**self).front_x()
    }

    fn profile(&self) -> &dyn Profile {
        (**self).profile()
    }

    fn model_profile(&self, voltages: &[f64]) -> Option<Box<dyn Profile>> {
        (**self).model_profile(voltages)
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        (**self).ramp(ramp, on_sample)
    }

    fn command(&mut self, voltages: &[f64]) -> Result<PhaseReport> {
        (**self).command(voltages)
    }

    fn clock(&self) -> Option<Clock> {
        (**self).clock()
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        (**self).reset(back_x)
    }

    fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        (**self).set_effects(effects)
    }

    fn snapshot(&self) -> Result<PlantState> {
        (**self).snapshot()
    }

    fn restore(&mut self, state: &PlantState) -> Result<()> {
        (**self).restore(state)
    }
}

/// The checks every plant applies to a command: one finite voltage per actuator, within the
/// limits. Errors name the entry.
pub fn check_command(info: &PlantInfo, voltages: &[f64]) -> Result<()> {
    if voltages.len() != info.actuators {
        return Err(Error::invalid(
            format!("{} command", info.name),
            format!("has {} voltages, the plant has {} actuators", voltages.len(), info.actuators),
        ));
    }
    for (i, &v) in voltages.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(format!("{} command V{}", info.name, i + 1), format!("{v} is not finite")));
        }
        if v < info.limits.min || v > info.limits.max {
            return Err(Error::invalid(
                format!("{} command V{}", info.name, i + 1),
                format!("{v} V is outside the limits {} … {} V", info.limits.min, info.limits.max),
            ));
        }
    }
    Ok(())
}

/// The straight ramp's voltages at `fraction` into `out`: `start + fraction·(target − start)`,
/// exactly the target at 1.
pub fn ramp_voltages(start: &[f64], target: &[f64], fraction: f64, out: &mut Vec<f64>) {
    out.clear();
    if fraction >= 1.0 {
        out.extend_from_slice(target);
    } else {
        out.extend(start.iter().zip(target).map(|(s, t)| s + fraction * (t - s)));
    }
}
