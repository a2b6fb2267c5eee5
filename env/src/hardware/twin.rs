//! The hardware twin, [`SimulatedRobot`]: the crawl simulator dressed as a rig.
//!
//! It adds what a real robot has and the RL simulator leaves out, each off by default:
//! - **History and clock effects** of the library (`hysteresis`, `creep`, `drift`'s gain):
//!   the voltages the actuators feel are computed from the whole session's command history
//!   with its times (the simulator alone sees each command as the first of a session). Effects
//!   without history go to the simulator as they are; `camera` maps what the camera reports.
//!   (`drift`'s curvature part, which reads the time in the shape problem, is not modelled.)
//! - **A clock**: one camera frame per ramp sample, `1/frame_rate_hz` apart.
//! - **The converters' slew limit**: the voltage the actuators get follows the command at
//!   most `slew_v_per_s` fast; a ramp whose end the converters have not reached gets extra
//!   frames until they do.
//! - **The camera** ([`CameraOptions`]): noise on every point and on the position, latency,
//!   dropped and late frames, blackouts. What the robot reports (`back_x`, `profile`) is the
//!   newest delivered frame.
//! - **A stuck DAQ**: after `stuck_after` samples commands are no longer acknowledged (every
//!   ramp then fails with a timeout).
//!
//! The clearance to the roof and collisions are the simulator's (a collision is a physical
//! event). Seeded: the same options and seed give the same session, bit for bit; a
//! [`Plant::snapshot`] (in memory) branches a session, restoring it replays what followed. With no
//! effects, no slew limit and a perfect camera, a ramp is the simulator's own ramp, so a
//! task on the twin is the task on the simulator.

use super::camera::{Camera, CameraOptions, Frame};
use crate::effects::{EffectStack, Need};
use crate::error::{Error, Result};
use crate::math::rng::Rng;
use crate::plant::{Clock, Plant, PlantInfo, PlantState, Profile, Ramp, Sample};
use crate::robot::Robot;
use crate::sim::crawl::{CrawlOptions, Crawler, PhaseReport};

/// Settings of the twin.
#[derive(Clone, Debug)]
pub struct TwinOptions {
    /// Seed of the camera's noise and losses.
    pub seed: u64,
    /// Hidden physical effects (any of the library).
    pub effects: EffectStack,
    /// The camera.
    pub camera: CameraOptions,
    /// The converters' slew limit (V/s), `None` for converters that follow at once.
    pub slew_v_per_s: Option<f64>,
    /// Samples after which the DAQ stops acknowledging commands (a stuck DAQ).
    pub stuck_after: Option<u64>,
    /// The simulator's settings (sub-steps of a ramp without its own sampling).
    pub crawl: CrawlOptions,
}

impl Default for TwinOptions {
    /// Seed 0, no effects, a perfect 20 frames/s camera, ideal converters, a working DAQ.
    fn default() -> Self {
        TwinOptions {
            seed: 0,
            effects: EffectStack::default(),
            camera: CameraOptions::default(),
            slew_v_per_s: None,
            stuck_after: None,
            crawl: CrawlOptions::default(),
        }
    }
}

/// The hardware twin (see the [module documentation](self)).
#[derive(Clone, Debug)]
pub struct SimulatedRobot {
    crawler: Crawler,
    camera: Camera,
    /// The effects that read the session's history, applied by the twin.
    history_effects: EffectStack,
    slew_v_per_s: Option<f64>,
    stuck_after: Option<u64>,
    /// The commanded voltages now (V).
    commanded: Vec<f64>,
    /// What the converters deliver now (V).
    applied: Vec<f64>,
    /// Times (s) and delivered voltages of every sample of the session.
    history_t: Vec<f64>,
    history_v: Vec<Vec<f64>>,
    now_s: f64,
    samples: u64,
}

/// True for an effect the twin applies itself: it reads the voltage history or the time.
fn reads_history(e: &crate::effects::AppliedEffect) -> bool {
    e.effect.info().needs.iter().any(|n| matches!(n, Need::VoltageHistory | Need::Time))
}

impl SimulatedRobot {
    /// The twin of `robot` with `options`, lying flat with its back end at `back_x` (m).
    pub fn new(robot: Robot, options: TwinOptions, back_x: f64) -> Result<SimulatedRobot> {
        if let Some(s) = options.slew_v_per_s {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::invalid("twin slew_v_per_s", format!("{s} must be positive")));
            }
        }
        let crawler = Crawler::new(robot, options.crawl, back_x)?;
        let n = crawler.voltages().len();
        let camera = Camera::new(
            options.camera.clone(),
            options.effects.clone(),
            Rng::seed_from_u64(options.seed),
            crawler.shape(),
            back_x,
        )?;
        let mut twin = SimulatedRobot {
            crawler,
            camera,
            history_effects: EffectStack::default(),
            slew_v_per_s: options.slew_v_per_s,
            stuck_after: options.stuck_after,
            commanded: vec![0.0; n],
            applied: vec![0.0; n],
            history_t: Vec::new(),
            history_v: Vec::new(),
            now_s: 0.0,
            samples: 0,
        };
        twin.install_effects(options.effects);
        Ok(twin)
    }

    /// Splits `effects` between the simulator and the twin's history.
    fn install_effects(&mut self, effects: EffectStack) {
        let (history, plain): (Vec<_>, Vec<_>) = effects.effects.iter().cloned().partition(reads_history);
        self.crawler.set_effects(EffectStack::new(plain));
        self.history_effects = EffectStack::new(history);
        self.camera.set_effects(effects);
    }

    /// The newest delivered camera frame.
    pub fn frame(&self) -> &Frame {
        self.camera.current()
    }

    /// Frames the camera lost so far.
    pub fn dropped_frames(&self) -> u64 {
        self.camera.dropped()
    }

    /// Measures every later frame with `source` (a renderer and a vision pipeline) instead
    /// of sampling the shape directly; takes effect from the next frame (call before a
    /// reset to have the reset's frame measured too).
    pub fn set_frame_source(&mut self, source: std::sync::Arc<dyn super::camera::FrameSource>) {
        let thickness = self.crawler.robot().thickness();
        self.camera.set_source(source, thickness);
    }

    /// The simulator behind the twin (its true state, for tests).
    pub fn truth(&self) -> &Crawler {
        &self.crawler
    }

    /// True when a ramp can go to the simulator whole: no history effects and converters
    /// that keep up with `samples` steps to `target`.
    fn passes_through(&self, target: &[f64], samples: usize) -> bool {
        let keeps_up = self.slew_v_per_s.is_none_or(|slew| {
            let widest = self.applied.iter().zip(target).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            widest / samples as f64 <= slew * self.camera.period_s()
        });
        self.history_effects.is_empty() && keeps_up
    }

    /// The converters' output one frame after `applied` when commanded `command`.
    fn converter_step(&mut self, command: &[f64]) {
        let max_step = self.slew_v_per_s.map_or(f64::INFINITY, |s| s * self.camera.period_s());
        for (a, &c) in self.applied.iter_mut().zip(command) {
            // Within one step the output arrives exactly (no round-off short of the target).
            *a = if (c - *a).abs() <= max_step { c } else { *a + (c - *a).clamp(-max_step, max_step) };
        }
    }

    /// The voltages the actuators feel now: the history effects over the session, clamped
    /// to the robot's limits.
    fn felt_voltages(&mut self) -> Result<Vec<f64>> {
        self.history_t.push(self.now_s);
        self.history_v.push(self.applied.clone());
        let mut felt = self.history_v.clone();
        self.history_effects.voltages(&self.history_t, &mut felt)?;
        let limits = self.crawler.robot().limits;
        let mut v = felt.pop().expect("one sample at least");
        v.iter_mut().for_each(|x| *x = x.clamp(limits.min, limits.max));
        Ok(v)
    }

    fn check_acknowledged(&self) -> Result<()> {
        match self.stuck_after {
            Some(k) if self.samples >= k => Err(Error::Timeout {
                what: format!("the DAQ's acknowledgement of command {} (stuck after {k})", self.samples + 1),
                seconds: 2.0 * self.camera.period_s(),
            }),
            _ => Ok(()),
        }
    }

    /// Reports one sample to `on_sample` as the robot sees it (the newest frame).
    fn report(&self, phase: usize, fraction: f64, clearance: Option<crate::sim::roof::Clearance>) -> SampleView {
        let f = self.camera.current();
        SampleView { phase, fraction, back_x: f.back_x, front_x: f.front_x(), clearance, time_s: self.now_s }
    }

    /// The whole ramp by the simulator, one frame per record.
    fn ramp_through(
        &mut self,
        ramp: Ramp<'_>,
        samples: usize,
        on_sample: &mut dyn FnMut(&Sample<'_>),
    ) -> Result<PhaseReport> {
        let t0 = self.now_s;
        let period = self.camera.period_s();
        let mut views = Vec::new();
        let mut failure = None;
        let crawler = &mut self.crawler;
        let camera = &mut self.camera;
        let report = crawler.move_to(ramp.target, Some(samples), ramp.roof, ramp.phase, |record, shape| {
            let t = t0 + record.fraction * samples as f64 * period;
            // The camera shoots at the frame rate: at the sub-steps' ends, not at the
            // simulator's bisection points between them.
            let at = record.fraction * samples as f64;
            if (at - at.round()).abs() < 1e-9 {
                if let Err(e) = camera.shoot(shape, record.back_x, t) {
                    failure.get_or_insert(e);
                }
            }
            camera.deliver(t);
            let f = camera.current();
            views.push((
                SampleView {
                    phase: record.phase,
                    fraction: record.fraction,
                    back_x: f.back_x,
                    front_x: f.front_x(),
                    clearance: record.clearance,
                    time_s: t,
                },
                record.voltages.clone(),
                f.clone(),
            ));
        })?;
        if let Some(e) = failure {
            return Err(e);
        }
        self.now_s = t0 + samples as f64 * period;
        self.samples += samples as u64;
        self.commanded.copy_from_slice(ramp.target);
        self.applied.copy_from_slice(ramp.target);
        for (view, v, frame) in &views {
            self.history_t.push(view.time_s);
            self.history_v.push(v.clone());
            view.emit(v, &frame.profile, on_sample);
        }
        Ok(report)
    }

    /// The ramp frame by frame: commands, converters, history effects, then the simulator.
    fn ramp_by_frames(
        &mut self,
        ramp: Ramp<'_>,
        samples: usize,
        on_sample: &mut dyn FnMut(&Sample<'_>),
    ) -> Result<PhaseReport> {
        let start = self.commanded.clone();
        let (back0, front0) = (self.crawler.back_x(), self.crawler.front_x());
        let mut total = PhaseReport::default();
        let mut command = Vec::with_capacity(start.len());
        let mut k = 0;
        // The commanded ramp, then frames holding its end until the converters arrive.
        while k < samples || self.applied != ramp.target {
            self.check_acknowledged()?;
            k += 1;
            let fraction = (k as f64 / samples as f64).min(1.0);
            crate::plant::ramp_voltages(&start, ramp.target, fraction, &mut command);
            self.converter_step(&command);
            self.now_s += self.camera.period_s();
            self.samples += 1;
            self.commanded.clone_from(&command);
            let felt = self.felt_voltages()?;
            let mut clearance = None;
            let report = self.crawler.move_to(&felt, Some(1), ramp.roof, ramp.phase, |r, _| {
                clearance = r.clearance.or(clearance);
            })?;
            super::merge_reports(&mut total, &report);
            self.camera.shoot(self.crawler.shape(), self.crawler.back_x(), self.now_s)?;
            self.camera.deliver(self.now_s);
            let view = self.report(ramp.phase, fraction, clearance);
            let profile = self.camera.current().profile.clone();
            view.emit(&command, &profile, on_sample);
        }
        total.back = self.crawler.back_x() - back0;
        total.front = self.crawler.front_x() - front0;
        Ok(total)
    }
}

/// One sample's scalars, emitted with its voltages and profile.
struct SampleView {
    phase: usize,
    fraction: f64,
    back_x: f64,
    front_x: f64,
    clearance: Option<crate::sim::roof::Clearance>,
    time_s: f64,
}

impl SampleView {
    fn emit(&self, voltages: &[f64], profile: &dyn Profile, on_sample: &mut dyn FnMut(&Sample<'_>)) {
        on_sample(&Sample {
            phase: self.phase,
            fraction: self.fraction,
            voltages,
            back_x: self.back_x,
            front_x: self.front_x,
            clearance: self.clearance,
            profile,
            time_s: Some(self.time_s),
        });
    }
}

impl Plant for SimulatedRobot {
    fn info(&self) -> PlantInfo {
        let robot = self.crawler.robot();
        PlantInfo {
            name: "twin".into(),
            actuators: robot.actuator_count(),
            limits: robot.limits,
            length: robot.length(),
            thickness: robot.thickness(),
            measured: true,
            snapshots: true,
            slew_limit: self.slew_v_per_s,
        }
    }

    fn voltages(&self) -> &[f64] {
        &self.commanded
    }

    fn back_x(&self) -> f64 {
        self.camera.current().back_x
    }

    fn front_x(&self) -> f64 {
        self.camera.current().front_x()
    }

    fn profile(&self) -> &dyn Profile {
        &self.camera.current().profile
    }

    fn clock(&self) -> Option<Clock> {
        Some(Clock { now_s: self.now_s, frame_s: Some(self.camera.current().t_s), period_s: self.camera.period_s() })
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        crate::plant::check_command(&self.info(), ramp.target)?;
        self.check_acknowledged()?;
        let samples = ramp.samples.unwrap_or(self.crawler.options().substeps).max(1);
        if self.passes_through(ramp.target, samples) {
            self.ramp_through(ramp, samples, on_sample)
        } else {
            self.ramp_by_frames(ramp, samples, on_sample)
        }
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        self.crawler.reset(back_x, None)?;
        self.commanded.iter_mut().for_each(|v| *v = 0.0);
        self.applied.iter_mut().for_each(|v| *v = 0.0);
        self.history_t.clear();
        self.history_v.clear();
        self.now_s = 0.0;
        self.camera.restart(self.crawler.shape(), back_x)
    }

    fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        self.install_effects(effects);
        Ok(())
    }

    /// The whole twin (simulator, camera with its random stream and pending frames, the
    /// converters, the voltage history, the clock), in memory: restoring it replays what
    /// followed bit for bit.
    fn snapshot(&self) -> Result<PlantState> {
        Ok(PlantState::InMemory { plant: "twin".into(), state: std::sync::Arc::new(self.clone()) })
    }

    fn restore(&mut self, state: &PlantState) -> Result<()> {
        let twin = match state {
            PlantState::InMemory { state, .. } => state.downcast_ref::<SimulatedRobot>(),
            _ => None,
        };
        let twin = twin.ok_or_else(|| Error::invalid("twin restore", "the state is not a twin's snapshot"))?;
        *self = twin.clone();
        Ok(())
    }
}
