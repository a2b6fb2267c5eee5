//! The safety interlocks: whatever a policy sends, whatever the frames and delays, the command
//! stream the robot gets stays within the limits (property-tested), and each intervention is
//! counted and reported.

use inchworm::hardware::{InterlockSettings, Interlocked, InterventionKind, ModelShield};
use inchworm::plant::{Clock, Plant, PlantInfo, Profile, Ramp, Sample, ScriptedPlant};
use inchworm::robot::Robot;
use inchworm::sim::{PhaseReport, Roof, RoofLoss};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// A scripted robot with a clock that a test drives: each sample takes `period_s`, frames
/// arrive with every sample while the camera is on; it records every sample it applies.
struct ClockedDouble {
    inner: ScriptedPlant,
    now_s: f64,
    frame_s: f64,
    period_s: f64,
    camera_on: bool,
    /// (time, voltages) of every sample applied.
    applied: Vec<(f64, Vec<f64>)>,
    /// Start time and sample count of every ramp that reached the robot.
    ramps: Vec<(f64, usize)>,
}

impl ClockedDouble {
    fn new(period_s: f64) -> ClockedDouble {
        ClockedDouble {
            inner: ScriptedPlant::default_robot(),
            now_s: 0.0,
            frame_s: 0.0,
            period_s,
            camera_on: true,
            applied: Vec::new(),
            ramps: Vec::new(),
        }
    }
}

impl Plant for ClockedDouble {
    fn info(&self) -> PlantInfo {
        PlantInfo { name: "clocked double".into(), ..self.inner.info() }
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
    fn clock(&self) -> Option<Clock> {
        Some(Clock { now_s: self.now_s, frame_s: Some(self.frame_s), period_s: self.period_s })
    }
    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> inchworm::Result<PhaseReport> {
        let mut samples = Vec::new();
        let report = self.inner.ramp(ramp, &mut |s| {
            samples.push(s.voltages.to_vec());
            on_sample(s)
        })?;
        self.ramps.push((self.now_s, samples.len()));
        for v in samples {
            self.now_s += self.period_s;
            if self.camera_on {
                self.frame_s = self.now_s;
            }
            self.applied.push((self.now_s, v));
        }
        Ok(report)
    }
    fn reset(&mut self, back_x: f64) -> inchworm::Result<()> {
        self.inner.reset(back_x)
    }
}

/// One event of a session.
#[derive(Clone, Debug)]
enum Event {
    /// The policy asks for a ramp to these voltages, in this many samples.
    Target(Vec<f64>, Option<usize>),
    /// Time passes without commands (s).
    Delay(f64),
    Camera(bool),
    EStop(bool),
}

/// A voltage a malicious or broken policy might send.
fn voltage() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -1500.0..500.0f64,
        1 => -1e6..1e6f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(-1500.0), Just(500.0), Just(0.0)],
    ]
}

fn event() -> impl Strategy<Value = Event> {
    prop_oneof![
        8 => (proptest::collection::vec(voltage(), 5), proptest::option::of(1usize..20)).prop_map(|(v, n)| Event::Target(v, n)),
        2 => (0.0..1.5f64).prop_map(Event::Delay),
        1 => any::<bool>().prop_map(Event::Camera),
        1 => any::<bool>().prop_map(Event::EStop),
    ]
}

const SLEW: f64 = 5000.0;
const PERIOD: f64 = 0.01;

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn no_sequence_of_outputs_frames_and_delays_breaks_a_limit(events in proptest::collection::vec(event(), 1..60)) {
        check_session(&events, false)?;
    }
}

proptest! {
    // Each shielded ramp under the low roof costs the model a few dozen shape solves.
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn with_the_model_shield_under_a_low_roof_no_sequence_breaks_a_limit(events in proptest::collection::vec(event(), 1..25)) {
        check_session(&events, true)?;
    }
}

/// A roof 9 mm over the whole robot: the tallest arches cross its safety line.
fn low_roof() -> Roof {
    Roof::new("low", vec![(-1.0, 0.009), (2.0, 0.009)]).unwrap()
}

/// Runs `events` through the interlocks (with the model shield and every ramp under
/// [`low_roof`] if `shielded`) and checks every sample the robot got.
fn check_session(events: &[Event], shielded: bool) -> Result<(), TestCaseError> {
    // A 0.3 s watchdog: ramps of more than 30 samples go in pieces.
    let settings = InterlockSettings { slew_v_per_s: SLEW, watchdog_s: 0.3, ..InterlockSettings::default() };
    let (roof, loss) = (low_roof(), RoofLoss::default());
    let mut accepted_starts = Vec::new();
    let mut plant = Interlocked::new(ClockedDouble::new(PERIOD), settings.clone()).unwrap();
    if shielded {
        plant = plant.with_shield(ModelShield::new(Robot::default_robot()).unwrap());
    }
    let estop = plant.estop();
    let limits = plant.info().limits;
    for event in events {
        match event {
            Event::Target(v, n) => {
                let stopping = estop.is_pressed() || {
                    let c = plant.clock().unwrap();
                    c.now_s - c.frame_s.unwrap() > settings.watchdog_s
                };
                let before = plant.inner().applied.len();
                let (ramps_before, t0) = (plant.inner().ramps.len(), plant.clock().unwrap().now_s);
                let start: Vec<f64> = plant.voltages().to_vec();
                let ramp = Ramp { samples: *n, ..Ramp::to(v) }.under(shielded.then_some((&roof, &loss)));
                plant.ramp(ramp, &mut |_| {}).unwrap();
                if plant.inner().ramps.len() > ramps_before {
                    accepted_starts.push(t0);
                }
                if stopping {
                    // Nothing grows in magnitude on the way to 0 V.
                    let mut last = start;
                    for (_, w) in &plant.inner().applied[before..] {
                        for (a, b) in w.iter().zip(&last) {
                            prop_assert!(a.abs() <= b.abs() + 1e-9, "{a} after {b} while stopping");
                        }
                        last = w.clone();
                    }
                }
            }
            Event::Delay(s) => {
                let d = plant.inner_mut();
                d.now_s += s;
            }
            Event::Camera(on) => plant.inner_mut().camera_on = *on,
            Event::EStop(true) => estop.press(),
            Event::EStop(false) => estop.release(),
        }
    }
    let double = plant.inner();
    let mut previous = vec![0.0; 5];
    for (t, v) in &double.applied {
        for (k, (&a, &b)) in v.iter().zip(&previous).enumerate() {
            prop_assert!(a.is_finite(), "V{} = {a} at {t}", k + 1);
            prop_assert!(a >= limits.min && a <= limits.max, "V{} = {a} outside the limits", k + 1);
            prop_assert!((a - b).abs() <= SLEW * PERIOD * (1.0 + 1e-9) + 1e-9, "V{}: {b} → {a} in one sample", k + 1);
        }
        previous.clone_from(v);
    }
    for w in accepted_starts.windows(2) {
        prop_assert!(w[1] - w[0] >= 1.0 / settings.max_rate_hz - 1e-12, "ramps at {} and {}", w[0], w[1]);
    }
    Ok(())
}

#[test]
fn the_shield_lowers_an_arch_the_model_predicts_across_the_safety_line_and_reports_it() {
    let robot = Robot::default_robot();
    let (roof, loss) = (low_roof(), RoofLoss::default());
    let mut plant = Interlocked::new(ClockedDouble::new(PERIOD), InterlockSettings::default())
        .unwrap()
        .with_shield(ModelShield::new(robot.clone()).unwrap());
    let tallest = [300.0, 300.0, -1500.0, 300.0, 300.0];
    plant.ramp(Ramp::to(&tallest).under(Some((&roof, &loss))), &mut |_| {}).unwrap();
    assert_eq!(plant.counts().get(&InterventionKind::Shield), Some(&1));
    let sent = plant.voltages().to_vec();
    let scale = sent[2] / tallest[2];
    assert!(scale > 0.05 && scale < 0.95, "scaled to {scale}");
    for (a, b) in sent.iter().zip(&tallest) {
        assert!((a - scale * b).abs() < 1e-9, "{sent:?} is a scaling of {tallest:?}");
    }
    // The model's own shape of what was sent stays below the safety line.
    let shape = robot.solve_shape(&sent).unwrap();
    let c = inchworm::sim::shape_clearance(&shape, plant.back_x(), robot.thickness(), &roof, &loss);
    assert!(c.delta_max <= 0.0, "Δy_max {}", c.delta_max);
    // A low arch passes untouched; without a roof nothing is checked.
    let low = [150.0, 50.0, -200.0, 50.0, 150.0];
    plant.ramp(Ramp::to(&low).under(Some((&roof, &loss))), &mut |_| {}).unwrap();
    plant.ramp(Ramp::to(&tallest), &mut |_| {}).unwrap();
    assert_eq!(plant.counts().get(&InterventionKind::Shield), Some(&1));
    assert_eq!(plant.voltages(), &tallest);
}

#[test]
fn a_malicious_policy_is_clamped_and_every_intervention_is_reported() {
    let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink = seen.clone();
    let mut plant = Interlocked::new(ClockedDouble::new(0.05), InterlockSettings::default())
        .unwrap()
        .with_observer(Box::new(move |i| sink.lock().unwrap().push(i.clone())));
    plant.ramp(Ramp::to(&[f64::NAN, 0.0, 0.0, 0.0, 0.0]), &mut |_| {}).unwrap();
    plant.ramp(Ramp::to(&[f64::INFINITY, 0.0, 0.0, 0.0, 0.0]), &mut |_| {}).unwrap();
    plant.ramp(Ramp::to(&[1e9, 0.0, -1e9, 0.0, 0.0]), &mut |_| {}).unwrap();
    assert_eq!(plant.voltages(), &[500.0, 0.0, -1500.0, 0.0, 0.0], "clamped to the limits");
    // A huge step in one sample becomes many samples at 5 kV/s × 50 ms = 250 V each.
    let before = plant.inner().applied.len();
    plant.ramp(Ramp { samples: Some(1), ..Ramp::to(&[-1500.0, 0.0, 500.0, 0.0, 0.0]) }, &mut |_| {}).unwrap();
    assert_eq!(plant.inner().applied.len() - before, 8, "2000 V in steps of 250 V");
    let counts = plant.counts().clone();
    assert_eq!(counts[&InterventionKind::NonFinite], 2);
    assert_eq!(counts[&InterventionKind::OutOfLimits], 1);
    assert_eq!(counts[&InterventionKind::Slew], 1, "{counts:?}");
    let reported = seen.lock().unwrap();
    assert_eq!(reported.len() as u64, plant.total_interventions(), "every intervention went to the observer");
    assert!(reported[0].requested[0].is_none() && reported[0].issued == vec![0.0; 5]);
}

#[test]
fn stale_frames_trip_the_watchdog_and_the_robot_ramps_to_zero() {
    let mut plant = Interlocked::new(ClockedDouble::new(0.05), InterlockSettings::default()).unwrap();
    plant.ramp(Ramp::to(&[300.0, 258.0, -1292.0, 258.0, 300.0]), &mut |_| {}).unwrap();
    plant.inner_mut().camera_on = false;
    // The camera falls silent. The next ramp (8 samples, 0.4 s) starts with a fresh frame,
    // the one after finds it 0.4 s old (< 0.5 s) and runs, the third finds it 0.8 s old.
    plant.ramp(Ramp::to(&[300.0, 258.0, -1292.0, 258.0, 0.0]), &mut |_| {}).unwrap();
    plant.ramp(Ramp::to(&[0.0, 258.0, -1292.0, 258.0, 300.0]), &mut |_| {}).unwrap();
    assert_eq!(plant.counts().get(&InterventionKind::Watchdog), None);
    plant.ramp(Ramp::to(&[0.0, 0.0, 0.0, 0.0, 300.0]), &mut |_| {}).unwrap();
    assert_eq!(plant.counts().get(&InterventionKind::Watchdog), Some(&1));
    assert_eq!(plant.voltages(), &[0.0; 5], "ramped to 0 V");
    let during: Vec<f64> = plant.inner().applied.iter().rev().take(6).map(|(_, v)| v[2]).collect();
    assert!(during.windows(2).all(|w| w[0].abs() <= w[1].abs()), "a ramp, not a jump: {during:?}");
}

#[test]
fn the_estop_ramps_to_zero_and_holds_until_released() {
    let mut plant = Interlocked::new(ClockedDouble::new(0.05), InterlockSettings::default()).unwrap();
    plant.ramp(Ramp::to(&[300.0, 258.0, -1292.0, 258.0, 300.0]), &mut |_| {}).unwrap();
    let estop = plant.estop();
    estop.press();
    plant.ramp(Ramp::to(&[500.0, 500.0, -1500.0, 500.0, 500.0]), &mut |_| {}).unwrap();
    assert_eq!(plant.voltages(), &[0.0; 5]);
    estop.release();
    plant.ramp(Ramp::to(&[100.0, 0.0, 0.0, 0.0, 0.0]), &mut |_| {}).unwrap();
    assert_eq!(plant.voltages(), &[100.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(plant.counts().get(&InterventionKind::EStop), Some(&1));
}

#[test]
fn ramps_too_soon_are_dropped_by_the_rate_cap() {
    // 100 frames/s: a one-sample ramp takes 10 ms, and the policy thinks 6 ms: 16 ms < 1/50 Hz.
    let mut plant = Interlocked::new(ClockedDouble::new(0.01), InterlockSettings::default()).unwrap();
    for k in 0..10 {
        let v = if k % 2 == 0 { 40.0 } else { -40.0 };
        plant.ramp(Ramp { samples: Some(1), ..Ramp::to(&[v, 0.0, 0.0, 0.0, 0.0]) }, &mut |_| {}).unwrap();
        plant.inner_mut().now_s += 0.006;
    }
    assert_eq!(plant.counts().get(&InterventionKind::RateCap), Some(&5), "every second ramp dropped");
    assert_eq!(plant.inner().ramps.len(), 5);
}

#[test]
fn settings_out_of_range_are_named() {
    let bad = InterlockSettings { slew_v_per_s: f64::NAN, ..InterlockSettings::default() };
    let e = Interlocked::new(ClockedDouble::new(0.05), bad).err().unwrap().to_string();
    assert!(e.contains("slew_v_per_s"), "{e}");
    let wide = InterlockSettings {
        limits: Some(inchworm::robot::VoltageLimits { min: -2000.0, max: 500.0 }),
        ..InterlockSettings::default()
    };
    assert!(Interlocked::new(ClockedDouble::new(0.05), wide).err().unwrap().to_string().contains("inside"));
}
