//! The hardware twin: equal to the simulator when ideal, reproducible, and with the hidden
//! effects, camera faults, converter slew and stuck DAQ it claims.

use inchworm::effects::{AppliedEffect, EffectStack};
use inchworm::hardware::{
    CameraOptions, InterlockSettings, Interlocked, InterventionKind, Logged, SessionLog, SimulatedRobot, TwinOptions,
};
use inchworm::math::Rng;
use inchworm::plant::{Plant, Ramp};
use inchworm::rl::{tallest_arch, EnvConfig, RoofCrawl, Task};
use inchworm::robot::Robot;
use inchworm::Error;

const ARCH: [f64; 5] = [300.0, 258.0, -1292.0, 258.0, 300.0];

fn twin(options: TwinOptions) -> SimulatedRobot {
    SimulatedRobot::new(Robot::default_robot(), options, 0.0).unwrap()
}

fn paper_step() -> EnvConfig {
    EnvConfig::from_json(r#"{"course": "paper_step"}"#).unwrap()
}

/// Observations of `steps` cycles of arch `ARCH` scaled by the step's index on `task`.
fn rollout(task: &mut dyn Task, steps: usize) -> Vec<Vec<f32>> {
    let mut obs = vec![0.0; task.observation_layout().space().len()];
    task.reset(&mut Rng::seed_from_u64(3), &mut obs).unwrap();
    let mut all = vec![obs.clone()];
    for k in 0..steps {
        let scale = 0.6 + 0.1 * (k % 4) as f64;
        let v: Vec<f64> = ARCH.iter().map(|a| a * scale).collect();
        task.step(&v, &mut obs).unwrap();
        all.push(obs.clone());
    }
    all
}

#[test]
fn replay_on_the_noise_free_twin_equals_the_environment() {
    let robot = Robot::default_robot();
    let mut env = RoofCrawl::new(&paper_step()).unwrap();
    let dir = tempdir();
    let log = SessionLog::create(&dir.join("twin.mcap")).unwrap();
    let robot_stack =
        Interlocked::new(Logged::new(twin(TwinOptions::default()), log.clone()).unwrap(), InterlockSettings::default())
            .unwrap()
            .with_observer(log.observer());
    let mut on_twin = RoofCrawl::with_plant(&paper_step(), robot_stack, tallest_arch(&robot).unwrap()).unwrap();
    let a = rollout(&mut env, 6);
    let b = rollout(&mut on_twin, 6);
    assert_eq!(a, b, "bit-identical observations");
    assert!(a.last().unwrap() != a.first().unwrap());
    assert_eq!(on_twin.plant().total_interventions(), 0);
    assert!(log.records() > 6 * 5 * 8 * 2, "every sample logged: {}", log.records());
}

#[test]
fn the_twin_is_seeded_and_its_camera_has_the_noise_it_claims() {
    let noisy = |seed| {
        let camera = CameraOptions { noise_m: 3e-4, ..CameraOptions::default() };
        let mut t = twin(TwinOptions { seed, camera, ..TwinOptions::default() });
        t.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
        t
    };
    let (a, b, c) = (noisy(1), noisy(1), noisy(2));
    assert_eq!(a.frame(), b.frame(), "same seed, same frames");
    assert_ne!(a.frame(), c.frame());
    // The frame's points scatter around the true shape by the camera's σ.
    let shape = a.truth().shape();
    let residuals: Vec<f64> = a
        .frame()
        .profile
        .points()
        .iter()
        .map(|&(x, y)| y - shape.height(inchworm::diagnose::s_at_x(shape, x)))
        .collect();
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / residuals.len() as f64).sqrt();
    assert!(rms > 1.5e-4 && rms < 6e-4, "rms {rms} for σ = 0.3 mm");
}

#[test]
fn a_hidden_history_effect_changes_what_the_same_commands_do() {
    let hysteresis = EffectStack::new(vec![AppliedEffect::parse("hysteresis:width_v=400,weight=0.5").unwrap()]);
    let mut plain = twin(TwinOptions::default());
    let mut hidden = twin(TwinOptions { effects: hysteresis, ..TwinOptions::default() });
    // Up to the arch and back halfway: the play operator lags on the way down.
    let half: Vec<f64> = ARCH.iter().map(|v| 0.5 * v).collect();
    for p in [&mut plain as &mut dyn Plant, &mut hidden] {
        p.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
        p.ramp(Ramp::to(&half), &mut |_| {}).unwrap();
    }
    let (hp, hh) = (plain.profile().peak().0, hidden.profile().peak().0);
    assert!(hh > hp + 5e-4, "hysteresis keeps the arch higher on the way down: {hh} vs {hp}");
    // The simulator alone, which sees each command as a session's first, cannot tell.
    let mut sim = inchworm::sim::Crawler::new(Robot::default_robot(), Default::default(), 0.0).unwrap();
    sim.command(&half).unwrap();
    assert!((sim.shape().peak().0 - hp).abs() < 2e-5);
}

#[test]
fn the_converter_slew_limit_makes_the_twin_lag_behind_its_commands() {
    let mut t = twin(TwinOptions { slew_v_per_s: Some(2000.0), ..TwinOptions::default() });
    let mut frames = 0;
    t.ramp(Ramp { samples: Some(2), ..Ramp::to(&ARCH) }, &mut |_| frames += 1).unwrap();
    // 1292 V at 2 kV/s is 0.646 s: 13 frames of 50 ms, not 2.
    assert_eq!(frames, 13);
    assert_eq!(t.voltages(), &ARCH);
    assert!((t.clock().unwrap().now_s - 0.65).abs() < 1e-9);
}

#[test]
fn late_and_dropped_frames_leave_the_robot_seeing_the_past() {
    let camera = CameraOptions { latency_s: 0.12, ..CameraOptions::default() };
    let mut t = twin(TwinOptions { camera, ..TwinOptions::default() });
    t.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
    let c = t.clock().unwrap();
    assert!((c.now_s - 0.4).abs() < 1e-9 && (c.frame_s.unwrap() - 0.25).abs() < 1e-9, "{c:?}");
    assert!(t.profile().peak().0 < t.truth().shape().peak().0, "the delivered frame is older");
    let camera = CameraOptions { drop_probability: 0.5, ..CameraOptions::default() };
    let mut t = twin(TwinOptions { camera, seed: 5, ..TwinOptions::default() });
    for _ in 0..5 {
        t.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
        t.ramp(Ramp::to(&[0.0; 5]), &mut |_| {}).unwrap();
    }
    assert!(t.dropped_frames() > 20 && t.dropped_frames() < 60, "{}", t.dropped_frames());
}

#[test]
fn a_vision_blackout_trips_the_watchdog_and_the_robot_ramps_to_zero() {
    let camera = CameraOptions { blackouts: vec![(0.3, 100.0)], ..CameraOptions::default() };
    let mut robot =
        Interlocked::new(twin(TwinOptions { camera, ..TwinOptions::default() }), InterlockSettings::default()).unwrap();
    // 0 … 0.4 s; the last frame that arrives is the one of 0.25 s.
    robot.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
    assert_eq!(robot.clock().unwrap().frame_s, Some(0.25));
    // It is 0.15 s old: the ramp runs. At its end it is 0.55 s old: the next one trips.
    robot.ramp(Ramp::to(&[0.0, 258.0, -1292.0, 258.0, 300.0]), &mut |_| {}).unwrap();
    assert!(robot.counts().is_empty());
    robot.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
    assert_eq!(robot.counts().get(&InterventionKind::Watchdog), Some(&1), "{:?}", robot.counts());
    assert_eq!(robot.voltages(), &[0.0; 5]);
    assert!(robot.inner().truth().shape().peak().0 < 1e-6, "the robot lies flat");
}

#[test]
fn a_stuck_daq_is_a_fault_and_the_interlock_stops() {
    let dir = tempdir();
    let path = dir.join("stuck.mcap");
    let log = SessionLog::create(&path).unwrap();
    let inner = Logged::new(twin(TwinOptions { stuck_after: Some(8), ..TwinOptions::default() }), log.clone()).unwrap();
    let mut robot = Interlocked::new(inner, InterlockSettings::default()).unwrap().with_observer(log.observer());
    robot.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap();
    let e = robot.ramp(Ramp::to(&[0.0; 5]), &mut |_| {}).unwrap_err();
    assert!(matches!(e, Error::Interlock { .. }) && e.to_string().contains("DAQ"), "{e}");
    assert!(robot.fault().is_some());
    let again = robot.ramp(Ramp::to(&ARCH), &mut |_| {}).unwrap_err().to_string();
    assert!(again.contains("latched"), "{again}");
    log.close().unwrap();
    let read = inchworm::hardware::read_log(&path).unwrap();
    let faults = read.records.iter().filter(|r| matches!(r, inchworm::hardware::LogRecord::Fault(_))).count();
    let interventions =
        read.records.iter().filter(|r| matches!(r, inchworm::hardware::LogRecord::Intervention(_))).count();
    assert!(faults >= 1 && interventions == 1, "{faults} faults, {interventions} interventions");
}

/// A fresh directory under the target's temporary directory.
fn tempdir() -> std::path::PathBuf {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("inchworm-twin-{}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One sample as the robot showed it: time, back x, the profile's points.
type Seen = (Option<f64>, f64, Vec<(f64, f64)>);

/// Every sample a plant shows over `ramps` ramps of the arch scaled by the ramp's index.
fn frames_of(plant: &mut dyn Plant, ramps: usize) -> Vec<Seen> {
    let mut frames = Vec::new();
    for k in 0..ramps {
        let v: Vec<f64> = ARCH.iter().map(|a| a * (0.5 + 0.15 * (k % 3) as f64)).collect();
        plant.ramp(Ramp::to(&v), &mut |s| frames.push((s.time_s, s.back_x, s.profile.polyline(0.0, 16)))).unwrap();
    }
    frames
}

#[test]
fn a_twin_snapshot_branches_the_session_and_replays_what_followed_bit_for_bit() {
    // What the snapshot must carry: the history effect's voltage history, the camera's random
    // stream, its late frames in flight, the converters' lag and the clock.
    let options = TwinOptions {
        seed: 5,
        effects: EffectStack::new(vec![AppliedEffect::parse("hysteresis:width_v=250,weight=0.15").unwrap()]),
        camera: CameraOptions {
            noise_m: 1e-4,
            late_probability: 0.3,
            drop_probability: 0.1,
            ..CameraOptions::default()
        },
        slew_v_per_s: Some(4000.0),
        ..TwinOptions::default()
    };
    let mut a = twin(options.clone());
    assert!(a.info().snapshots);
    frames_of(&mut a, 3);
    let branch = a.snapshot().unwrap();
    let first = frames_of(&mut a, 4);
    a.restore(&branch).unwrap();
    let again = frames_of(&mut a, 4);
    assert_eq!(first, again, "the branch replays what followed");
    // And it is what an unbranched twin does.
    let mut b = twin(options);
    frames_of(&mut b, 3);
    assert_eq!(frames_of(&mut b, 4), first);
    // A state of another plant is refused, and the twin's cannot be encoded.
    let mut sim = inchworm::sim::Crawler::new(Robot::default_robot(), Default::default(), 0.0).unwrap();
    assert!(a.restore(&Plant::snapshot(&sim).unwrap()).unwrap_err().to_string().contains("not a twin's"));
    assert!(Plant::restore(&mut sim, &branch).is_err());
    assert!(bincode::serialize(&branch).is_err());
}
