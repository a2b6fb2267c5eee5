//! Safety interlocks between any policy and any plant, always on: [`Interlocked`].
//!
//! Every ramp a policy asks for passes these checks, in this order, before the plant sees it:
//!
//! | interlock | trips when | what the plant gets instead |
//! |---|---|---|
//! | [`InterventionKind::Fault`] | the plant failed earlier (a stuck DAQ, a solver failure) | nothing: latched, every call errors |
//! | [`InterventionKind::RateCap`] | a ramp starts sooner than `1/max_rate_hz` after the last one started (plant clock) | nothing: the command is dropped, the robot holds |
//! | [`InterventionKind::NonFinite`] | a target entry is NaN or ±∞ | a safe ramp to 0 V |
//! | [`InterventionKind::OutOfLimits`] | a target entry lies outside the limits | the entry clamped to them |
//! | [`InterventionKind::Shield`] | with a [`ModelShield`] and a roof: the model predicts the ramp crosses the safety line | the largest scaling of the target toward 0 V predicted clear |
//! | [`InterventionKind::EStop`] | the [`EStop`] is pressed | a safe ramp to 0 V |
//! | [`InterventionKind::Watchdog`] | the newest frame is older than `watchdog_s` (plant clock) | a safe ramp to 0 V |
//! | [`InterventionKind::Slew`] | a sample would move a voltage by more than `slew_v_per_s · period` | the same ramp in more samples |
//!
//! A ramp longer than the watchdog's timeout is cut into pieces, and the e-stop and the
//! watchdog are checked again between them. When the plant errors the interlock records a
//! fault, latches, and tries a safe ramp to 0 V. Every intervention is counted
//! ([`Interlocked::counts`]) and handed to an observer (the session log) as it happens.
//!
//! Guarantee (property-tested in `tests/hardware_interlock.rs`, with and without the shield):
//! whatever the policy sends,
//! every sample the plant applies is finite, inside the limits, and at most
//! `slew_v_per_s · period` from the previous one; after an e-stop or a stale frame, no
//! voltage grows in magnitude.

use super::shield::ModelShield;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::plant::{Clock, Plant, PlantInfo, PlantState, Profile, Ramp, Sample};
use crate::robot::VoltageLimits;
use crate::sim::crawl::PhaseReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The limits an [`Interlocked`] plant enforces.
#[derive(Clone, Debug, PartialEq)]
pub struct InterlockSettings {
    /// Command limits (V); `None`: the plant's own.
    pub limits: Option<VoltageLimits>,
    /// The largest voltage rate (V/s) of any actuator between two samples.
    pub slew_v_per_s: f64,
    /// The most ramps started per second of the plant's clock (Hz).
    pub max_rate_hz: f64,
    /// The oldest a frame may be before the robot is ramped to 0 V (s).
    pub watchdog_s: f64,
    /// Samples of a ramp that leaves its sampling to the plant (the environments' 8 sub-steps).
    pub default_samples: usize,
    /// Time between two samples of a plant without a [`Clock`] (s).
    pub period_s: f64,
}

impl Default for InterlockSettings {
    /// The plant's limits, 5 kV/s (an actuator of ~3 nF then draws 15 µA: well inside any
    /// high-voltage amplifier), 50 ramps/s, a 0.5 s watchdog, 8 samples, 50 ms samples.
    fn default() -> Self {
        InterlockSettings {
            limits: None,
            slew_v_per_s: 5000.0,
            max_rate_hz: 50.0,
            watchdog_s: 0.5,
            default_samples: 8,
            period_s: 0.05,
        }
    }
}

/// Which interlock acted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InterventionKind {
    /// A NaN or infinite target: replaced by a safe ramp to 0 V.
    NonFinite,
    /// A target outside the limits: clamped.
    OutOfLimits,
    /// A ramp too steep for the slew limit: given more samples.
    Slew,
    /// A ramp started too soon after the last: dropped.
    RateCap,
    /// Frames too old: ramped to 0 V.
    Watchdog,
    /// The e-stop: ramped to 0 V.
    EStop,
    /// The plant failed: latched, ramped to 0 V.
    Fault,
    /// The model predicted a crossing of the safety line: the command scaled toward 0 V.
    Shield,
}

/// One intervention, as logged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intervention {
    /// Which interlock.
    pub kind: InterventionKind,
    /// When (s, the plant's clock or the interlock's count of samples).
    pub t_s: f64,
    /// What the policy asked for (V; non-finite entries as JSON null).
    pub requested: Vec<Option<f64>>,
    /// What the plant was sent (V; empty if nothing).
    pub issued: Vec<f64>,
    /// Why, in words.
    pub detail: String,
}

/// An e-stop button: clone it to a key handler or a message subscriber; pressing it makes
/// the interlocked plant ramp to 0 V and refuse every other target until released.
#[derive(Clone, Debug, Default)]
pub struct EStop(Arc<AtomicBool>);

impl EStop {
    /// Presses the button.
    pub fn press(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Releases it.
    pub fn release(&self) {
        self.0.store(false, Ordering::SeqCst);
    }

    /// True while pressed.
    pub fn is_pressed(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// The button's flag (true: pressed), for a handler that can only set a flag (a signal
    /// handler, e.g. `signal_hook::flag::register(SIGINT, estop.flag())`).
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}

/// Receives every intervention as it happens (the session log).
pub type InterventionObserver = Box<dyn FnMut(&Intervention) + Send>;

/// A plant behind the safety interlocks (see the [module documentation](self)).
pub struct Interlocked<P: Plant> {
    inner: P,
    settings: InterlockSettings,
    limits: VoltageLimits,
    estop: EStop,
    counts: BTreeMap<InterventionKind, u64>,
    observer: Option<InterventionObserver>,
    /// The fault that latched the interlock.
    fault: Option<String>,
    /// When the last ramp started (s, the plant's clock).
    last_start_s: Option<f64>,
    /// Samples applied so far (the clock of a plant without one).
    samples: u64,
    /// The model shield, if the interlocks have a model.
    shield: Option<ModelShield>,
}

impl<P: Plant> Interlocked<P> {
    /// `inner` behind interlocks with `settings`; errors if a setting is not positive and
    /// finite or the limits are wider than the plant's.
    pub fn new(inner: P, settings: InterlockSettings) -> Result<Interlocked<P>> {
        let own = inner.info().limits;
        let limits = settings.limits.unwrap_or(own);
        for (name, v) in [
            ("slew_v_per_s", settings.slew_v_per_s),
            ("max_rate_hz", settings.max_rate_hz),
            ("watchdog_s", settings.watchdog_s),
            ("period_s", settings.period_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(format!("interlock setting {name}"), format!("{v} must be positive")));
            }
        }
        if !(limits.min <= 0.0 && limits.max >= 0.0 && limits.min >= own.min && limits.max <= own.max) {
            return Err(Error::invalid(
                "interlock limits",
                format!(
                    "{} … {} V must hold 0 V and lie inside the plant's {} … {} V",
                    limits.min, limits.max, own.min, own.max
                ),
            ));
        }
        if settings.default_samples == 0 {
            return Err(Error::invalid("interlock setting default_samples", "must be at least 1"));
        }
        Ok(Interlocked {
            inner,
            settings,
            limits,
            estop: EStop::default(),
            counts: BTreeMap::new(),
            observer: None,
            fault: None,
            last_start_s: None,
            samples: 0,
            shield: None,
        })
    }

    /// Checks every ramp under a roof with `shield` (the controller's model) first.
    pub fn with_shield(mut self, shield: ModelShield) -> Interlocked<P> {
        self.shield = Some(shield);
        self
    }

    /// Sends every intervention to `observer` as it happens.
    pub fn with_observer(mut self, observer: InterventionObserver) -> Interlocked<P> {
        self.observer = Some(observer);
        self
    }

    /// The e-stop button of this plant (clone it).
    pub fn estop(&self) -> EStop {
        self.estop.clone()
    }

    /// Interventions so far, by kind.
    pub fn counts(&self) -> &BTreeMap<InterventionKind, u64> {
        &self.counts
    }

    /// All interventions so far.
    pub fn total_interventions(&self) -> u64 {
        self.counts.values().sum()
    }

    /// The fault that latched the interlock, if any.
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// The plant behind the interlocks.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    /// The plant behind the interlocks, mutably (for its own settings; commands sent
    /// through it bypass the interlocks).
    pub fn inner_mut(&mut self) -> &mut P {
        &mut self.inner
    }

    /// The settings.
    pub fn settings(&self) -> &InterlockSettings {
        &self.settings
    }

    /// Now on the plant's clock, or the interlock's count of samples for a plant without one.
    fn now_s(&self) -> f64 {
        match self.inner.clock() {
            Some(c) => c.now_s,
            None => self.samples as f64 * self.settings.period_s,
        }
    }

    fn period_s(&self) -> f64 {
        self.inner.clock().map_or(self.settings.period_s, |c| c.period_s)
    }

    fn record(&mut self, kind: InterventionKind, requested: &[f64], issued: &[f64], detail: String) {
        *self.counts.entry(kind).or_insert(0) += 1;
        let intervention = Intervention {
            kind,
            t_s: self.now_s(),
            requested: requested.iter().map(|v| v.is_finite().then_some(*v)).collect(),
            issued: issued.to_vec(),
            detail,
        };
        tracing::info!(target: "inchworm::hardware", ?kind, detail = %intervention.detail, "interlock");
        if let Some(observer) = self.observer.as_mut() {
            observer(&intervention);
        }
    }

    /// Why the robot must go to 0 V now, if it must: the e-stop or stale frames.
    fn stop_reason(&self) -> Option<(InterventionKind, String)> {
        if self.estop.is_pressed() {
            return Some((InterventionKind::EStop, "the e-stop is pressed".into()));
        }
        let clock: Clock = self.inner.clock()?;
        let age = clock.frame_s.map_or(clock.now_s, |f| clock.now_s - f);
        (age > self.settings.watchdog_s).then(|| {
            (
                InterventionKind::Watchdog,
                format!("the newest frame is {age:.3} s old (limit {} s)", self.settings.watchdog_s),
            )
        })
    }

    /// The target the plant may get for `requested`: zeros for a non-finite entry, entries
    /// clamped to the limits.
    fn sanitized(&mut self, requested: &[f64]) -> Vec<f64> {
        if let Some(i) = requested.iter().position(|v| !v.is_finite()) {
            let zeros = vec![0.0; requested.len()];
            let detail = format!("V{} = {} is not finite: ramping to 0 V", i + 1, requested[i]);
            self.record(InterventionKind::NonFinite, requested, &zeros, detail);
            return zeros;
        }
        let clamped: Vec<f64> = requested.iter().map(|v| v.clamp(self.limits.min, self.limits.max)).collect();
        if clamped != requested {
            let detail = format!("clamped to {} … {} V", self.limits.min, self.limits.max);
            self.record(InterventionKind::OutOfLimits, requested, &clamped, detail);
        }
        clamped
    }

    /// Samples a ramp from the present voltages to `target` needs under the slew limit.
    fn slew_samples(&self, target: &[f64]) -> usize {
        let step = self.settings.slew_v_per_s * self.period_s();
        let widest = self.inner.voltages().iter().zip(target).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        // A hair of slack so that an exactly permitted step is not split for round-off.
        ((widest / step) * (1.0 - 1e-12)).ceil().max(1.0) as usize
    }

    /// Drives the plant to 0 V at the slew limit, ignoring further errors (the plant is
    /// already known to be in trouble or stopping).
    fn ramp_to_zero(&mut self, ramp: &Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        let zeros = vec![0.0; self.inner.voltages().len()];
        let samples = self.slew_samples(&zeros);
        self.apply(Ramp { target: &zeros, samples: Some(samples), ..*ramp }, on_sample)
    }

    /// Sends one ramp to the plant, counting its samples; a failure latches the fault.
    fn apply(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        let mut applied = 0u64;
        let result = self.inner.ramp(ramp, &mut |s| {
            applied += 1;
            on_sample(s)
        });
        self.samples += applied;
        result
    }

    /// Latches the fault of `error` and tries to bring the robot to 0 V.
    fn trip(&mut self, error: Error, ramp: &Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Error {
        let detail = format!("the plant failed: {error}");
        self.fault = Some(detail.clone());
        let requested = ramp.target.to_vec();
        self.record(InterventionKind::Fault, &requested, &[], detail.clone());
        if self.ramp_to_zero(ramp, on_sample).is_err() {
            tracing::warn!(target: "inchworm::hardware", "the safe ramp to 0 V after a fault failed too");
        }
        Error::Interlock { interlock: "fault".into(), detail }
    }

    /// The ramp after the checks: the sanitised target, in pieces no longer than the
    /// watchdog's timeout, each checked against the e-stop and the watchdog first.
    fn guarded_ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        let target = self.sanitized(ramp.target);
        let target = self.shielded(target, &ramp);
        let asked = ramp.samples.unwrap_or(self.settings.default_samples).max(1);
        let needed = self.slew_samples(&target);
        if needed > asked {
            let detail = format!("{asked} samples would exceed {} V/s: using {needed}", self.settings.slew_v_per_s);
            self.record(InterventionKind::Slew, ramp.target, &target, detail);
        }
        let samples = asked.max(needed);
        let piece = ((self.settings.watchdog_s / self.period_s()).floor() as usize).max(1);
        let start = self.inner.voltages().to_vec();
        let mut total = PhaseReport::default();
        let mut done = 0;
        let mut v = Vec::with_capacity(target.len());
        while done < samples {
            if let Some((kind, detail)) = self.stop_reason() {
                let report = self.ramp_to_zero(&ramp, on_sample);
                let issued = vec![0.0; target.len()];
                self.record(kind, ramp.target, &issued, detail);
                super::merge_reports(&mut total, &report?);
                return Ok(total);
            }
            let n = piece.min(samples - done);
            done += n;
            crate::plant::ramp_voltages(&start, &target, done as f64 / samples as f64, &mut v);
            let report = self.apply(Ramp { target: &v, samples: Some(n), ..ramp }, on_sample)?;
            super::merge_reports(&mut total, &report);
        }
        Ok(total)
    }

    /// `target`, or what the model shield replaces it with (a model that fails to predict
    /// sends the robot to 0 V).
    fn shielded(&mut self, target: Vec<f64>, ramp: &Ramp<'_>) -> Vec<f64> {
        let (Some(shield), Some(roof)) = (self.shield.as_mut(), ramp.roof) else { return target };
        let ends = (self.inner.back_x(), self.inner.front_x());
        let (issued, detail) = match shield.check(self.inner.voltages(), &target, ends, roof) {
            Ok(None) => return target,
            Ok(Some(v)) => {
                let detail = format!(
                    "the model predicts Δy_max {:+.3} mm at x = {:.1} mm: command scaled to {:.1} %",
                    1e3 * v.predicted_delta_max,
                    1e3 * v.x_at,
                    100.0 * v.scale
                );
                (v.target, detail)
            }
            Err(e) => (vec![0.0; target.len()], format!("the model failed to predict ({e}): ramping to 0 V")),
        };
        self.record(InterventionKind::Shield, ramp.target, &issued, detail);
        issued
    }

    /// A dropped command's answer: the robot holds, one sample of it as it is.
    fn hold(&mut self, ramp: &Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> PhaseReport {
        let clock = self.inner.clock();
        on_sample(&Sample {
            phase: ramp.phase,
            fraction: 1.0,
            voltages: self.inner.voltages(),
            back_x: self.inner.back_x(),
            front_x: self.inner.front_x(),
            clearance: None,
            profile: self.inner.profile(),
            time_s: clock.map(|c| c.now_s),
        });
        PhaseReport::default()
    }
}

impl<P: Plant> Plant for Interlocked<P> {
    fn info(&self) -> PlantInfo {
        let mut info = self.inner.info();
        info.limits = self.limits;
        info.slew_limit =
            Some(info.slew_limit.map_or(self.settings.slew_v_per_s, |s| s.min(self.settings.slew_v_per_s)));
        info
    }

    fn voltages(&self) -> &[f64] {
        self.inner.voltages()
    }

    fn back_x(&self) -> f64 {
        self.inner.back_x()
    }

    fn front_x(&self) -> f64 {
        self.inner.front_x()
    }

    fn profile(&self) -> &dyn Profile {
        self.inner.profile()
    }

    fn model_profile(&self, voltages: &[f64]) -> Option<Box<dyn Profile>> {
        self.inner.model_profile(voltages)
    }

    fn clock(&self) -> Option<Clock> {
        self.inner.clock()
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        if let Some(fault) = &self.fault {
            return Err(Error::Interlock { interlock: "fault".into(), detail: format!("latched: {fault}") });
        }
        let actuators = self.inner.voltages().len();
        if ramp.target.len() != actuators {
            return Err(Error::invalid(
                "interlocked command",
                format!("has {} voltages, the plant has {actuators} actuators", ramp.target.len()),
            ));
        }
        if let Some(clock) = self.inner.clock() {
            if let Some(gap) = self.last_start_s.map(|last| clock.now_s - last) {
                if gap < 1.0 / self.settings.max_rate_hz {
                    let detail = format!(
                        "{gap:.4} s after the last ramp started (cap {} Hz): dropped",
                        self.settings.max_rate_hz
                    );
                    self.record(InterventionKind::RateCap, ramp.target, &[], detail);
                    return Ok(self.hold(&ramp, on_sample));
                }
            }
            self.last_start_s = Some(clock.now_s);
        }
        match self.guarded_ramp(ramp, on_sample) {
            Ok(report) => Ok(report),
            Err(e) => Err(self.trip(e, &ramp, on_sample)),
        }
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        self.inner.reset(back_x)?;
        self.last_start_s = None;
        Ok(())
    }

    fn set_effects(&mut self, effects: EffectStack) -> Result<()> {
        self.inner.set_effects(effects)
    }

    fn snapshot(&self) -> Result<PlantState> {
        self.inner.snapshot()
    }

    fn restore(&mut self, state: &PlantState) -> Result<()> {
        self.inner.restore(state)
    }
}
