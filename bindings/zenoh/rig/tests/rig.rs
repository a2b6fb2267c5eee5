//! The rig protocol across a real process boundary: `inchworm-rig-sim` runs the twin, the
//! test drives it through [`ZenohRobot`] behind the core's interlocks and log.

mod common;

use common::*;
use inchworm::hardware::{SimulatedRobot, TwinConfig};
use inchworm::plant::{Plant, Ramp};
use inchworm::robot::Robot;
use inchworm_rig::keys::rig_key;
use inchworm_rig::protocol::{decode_message, encode_command, RigCommand, RigMessage, RoofGeometry};
use inchworm_wire::ErrorCode;
use std::time::{Duration, Instant};
use zenoh::Wait;

/// The in-process twin of `config`, as `inchworm-rig-sim` builds it.
fn in_process_twin(config: &TwinConfig) -> SimulatedRobot {
    SimulatedRobot::new(Robot::default_robot(), config.options().unwrap(), 0.0).unwrap()
}

/// `inchworm-rig-sim`'s flags for `config`.
fn flags(config: &TwinConfig) -> Vec<String> {
    let mut args = vec!["--seed".to_string(), config.seed.to_string()];
    for e in &config.effects {
        args.extend(["--twin-effect".to_string(), e.clone()]);
    }
    args.extend(["--camera-noise-mm".into(), config.camera_noise_mm.to_string()]);
    args.extend(["--drop-frames".into(), config.drop_frames.to_string()]);
    args
}

/// Replays on rig-sim and in process are the same: commands, collisions, displacements and
/// clearances bit for bit, rewards within `reward_tolerance`.
fn assert_same_replay(config: TwinConfig, cycles: usize, reward_tolerance: f64) {
    let args = flags(&config);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let rig = RigProcess::start("twin", &args);
    let (remote, remote_result, remote_counts) = replay_steps(rig.robot(), cycles, "remote");
    let (local, local_result, local_counts) = replay_steps(in_process_twin(&config), cycles, "local");
    assert_eq!(remote_result, local_result);
    assert!(local_result.is_ok(), "{local_result:?}");
    assert_eq!(remote_counts, local_counts, "interventions");
    assert_eq!(remote.len(), local.len(), "steps");
    assert!(local.len() >= cycles.min(3), "the replay ran: {local:?}");
    let mut worst_reward = 0.0f64;
    for (r, l) in remote.iter().zip(&local) {
        assert_eq!(r.voltages, l.voltages, "step {}: the policy's commands", l.step);
        assert_eq!(r.collided, l.collided, "step {}", l.step);
        // Displacements and clearances come from the rig bit for bit. The measured profile
        // crosses as 64 points resampled from the camera's (the plant interface shows a
        // profile, not its points), so the reward's shape terms differ slightly (~1e-6 without
        // camera noise, ~1e-5 with 0.05 mm of it).
        assert_eq!(r.displacement, l.displacement, "step {}", l.step);
        let same_delta = (r.delta_max.is_nan() && l.delta_max.is_nan()) || r.delta_max == l.delta_max;
        assert!(same_delta, "step {}: Δy_max {} vs {}", l.step, r.delta_max, l.delta_max);
        worst_reward = worst_reward.max((r.reward - l.reward).abs());
        assert!((r.reward - l.reward).abs() < reward_tolerance, "step {}: reward {} vs {}", l.step, r.reward, l.reward);
    }
    let distance: f64 = local.iter().map(|s| s.displacement).sum();
    let under_roof = local.iter().filter(|s| s.delta_max.is_finite()).count();
    eprintln!(
        "{} cycles on rig-sim and in process ({under_roof} under the roof), {:.3} mm, interventions {local_counts:?}, largest reward difference {worst_reward:.2e}",
        local.len(),
        1e3 * distance
    );
    if cycles >= 100 {
        assert!(under_roof > 50, "the replay reached the step roof: {under_roof} cycles under it");
    }
}

#[test]
fn replay_on_rig_sim_equals_replay_on_the_in_process_twin() {
    // 150 cycles: the robot reaches paper_step's low roof and the planner lowers its arch.
    assert_same_replay(TwinConfig::default(), 150, 1e-5);
}

#[test]
fn replay_on_rig_sim_with_a_hidden_history_effect_equals_the_in_process_twin() {
    // Hysteresis reads the voltage history: the twin runs ramps frame by frame.
    let config = TwinConfig { effects: vec!["hysteresis:width_v=250,weight=0.15".into()], ..TwinConfig::default() };
    assert_same_replay(config, 30, 1e-5);
}

#[test]
fn replay_on_rig_sim_with_camera_noise_and_drops_equals_the_seeded_in_process_twin() {
    // The rig-sim, like `inchworm replay`, gives the position the points' noise.
    let config = TwinConfig {
        seed: 3,
        camera_noise_mm: 0.05,
        position_noise_mm: 0.05,
        drop_frames: 0.1,
        ..TwinConfig::default()
    };
    assert_same_replay(config, 40, 1e-3);
}

#[test]
fn killing_rig_sim_stops_the_replay_with_a_clear_error() {
    let mut rig = RigProcess::start("doomed", &[]);
    let mut robot = rig.robot();
    robot.reset(0.0).unwrap();
    let target = [200.0, 100.0, -300.0, 100.0, 200.0];
    robot.ramp(Ramp::to(&target), &mut |_| {}).unwrap();
    rig.child.kill().unwrap();
    rig.child.wait().unwrap();
    let killed = Instant::now();
    // Behind the interlocks: the failed ramp latches a fault, the ramp to 0 V fails too.
    let mut safe = inchworm::hardware::Interlocked::new(robot, Default::default()).unwrap();
    let e = safe.ramp(Ramp::to(&[0.0; 5]), &mut |_| {}).unwrap_err().to_string();
    let waited = killed.elapsed();
    assert!(e.contains("rig doomed"), "{e}");
    assert!(e.contains("went away") || e.contains("gone") || e.contains("timeout"), "{e}");
    assert!(safe.fault().is_some(), "the interlock latched the fault");
    assert_eq!(safe.counts().get(&inchworm::hardware::InterventionKind::Fault), Some(&1));
    let again = safe.ramp(Ramp::to(&target), &mut |_| {}).unwrap_err().to_string();
    assert!(again.contains("fault") || again.contains("latched") || again.contains("rig doomed"), "{again}");
    eprintln!("error {:.3} s after the kill: {e}", waited.as_secs_f64());
}

#[test]
fn a_stuck_daq_is_a_timeout_and_the_interlock_faults() {
    // 8 samples per ramp: the third ramp is never acknowledged.
    let rig = RigProcess::start("stuck", &["--stuck-after", "16"]);
    let mut options = options(&rig.endpoint);
    options.ack_timeout = Duration::from_millis(500);
    let robot = inchworm_rig::ZenohRobot::connect("stuck", options).unwrap();
    let mut safe = inchworm::hardware::Interlocked::new(robot, Default::default()).unwrap();
    safe.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap();
    safe.ramp(Ramp::to(&[150.0; 5]), &mut |_| {}).unwrap();
    let e = safe.ramp(Ramp::to(&[200.0; 5]), &mut |_| {}).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("acknowledgement of command 3"), "{text}");
    assert!(safe.fault().is_some());
}

/// Publishes `payload` on the rig's command key from a raw session and returns the ack.
fn raw_command(session: &zenoh::Session, id: &str, payload: Vec<u8>) -> RigMessage {
    let acks = session.declare_subscriber(rig_key(id, "ack")).wait().unwrap();
    session.put(rig_key(id, "cmd"), payload).wait().unwrap();
    let sample = acks.recv_timeout(Duration::from_secs(5)).unwrap().expect("an ack in time");
    decode_message(&sample.payload().to_bytes()).unwrap()
}

#[test]
fn malformed_commands_get_typed_refusals_and_the_rig_keeps_serving() {
    let rig = RigProcess::start("strict", &[]);
    let network = inchworm_zenoh::NetworkSettings { connect: Some(vec![rig.endpoint.clone()]), ..Default::default() };
    let session = zenoh::open(network.zenoh_config(inchworm_zenoh::Side::Client).unwrap()).wait().unwrap();
    let mut robot = rig.robot(); // waits for the rig to be reachable
    let good = RigCommand { seq: 7, sender: 1, target: vec![100.0; 5], samples: Some(2), phase: 0, roof: None };
    let mut nan = good.clone();
    nan.target[2] = f64::NAN;
    let mut short = good.clone();
    short.target.truncate(3);
    let mut high = good.clone();
    high.target[0] = 1e6;
    let mut bad_roof = good.clone();
    bad_roof.roof = Some(RoofGeometry { vertices: vec![(0.0, 0.01)], margin: 1e-3, collision_constant: 0.01 });
    let mut wrong_magic = encode_command(&good);
    wrong_magic[0] = b'X';
    let mut truncated = encode_command(&good);
    truncated.truncate(truncated.len() - 5);
    let cases: Vec<(&str, Vec<u8>, ErrorCode, &str)> = vec![
        ("NaN target", encode_command(&nan), ErrorCode::NonFinite, "command.target[2]"),
        ("3 voltages", encode_command(&short), ErrorCode::InvalidArgument, "command.target"),
        ("beyond the limits", encode_command(&high), ErrorCode::InvalidArgument, "command.target"),
        ("one roof vertex", encode_command(&bad_roof), ErrorCode::InvalidArgument, "command.roof"),
        ("wrong magic", wrong_magic, ErrorCode::BadMagic, "header.magic"),
        ("truncated", truncated, ErrorCode::Malformed, ""),
    ];
    for (name, payload, code, field) in cases {
        match raw_command(&session, "strict", payload) {
            RigMessage::Ack { result: Err(e), .. } => {
                assert_eq!(e.code, code, "{name}: {e}");
                assert!(e.field.clone().unwrap_or_default().starts_with(field), "{name}: {e}");
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    // The rig still serves.
    robot.reset(0.0).unwrap();
    robot.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap();
    assert_eq!(robot.voltages(), &[100.0; 5]);
}

#[test]
fn a_put_on_the_estop_key_presses_the_interlocks_estop() {
    let rig = RigProcess::start("button", &[]);
    // The button: its own session, listening; the replay connects to the rig and to it
    // (peers do not forward one another's messages).
    let button_endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let button = inchworm_zenoh::NetworkSettings { listen: Some(vec![button_endpoint.clone()]), ..Default::default() };
    let session = zenoh::open(button.zenoh_config(inchworm_zenoh::Side::Server).unwrap()).wait().unwrap();
    let mut options = options(&rig.endpoint);
    options.network.connect = Some(vec![rig.endpoint.clone(), button_endpoint]);
    let robot = inchworm_rig::ZenohRobot::connect("button", options).unwrap();
    let mut safe = inchworm::hardware::Interlocked::new(robot, Default::default()).unwrap();
    let estop = safe.estop();
    safe.inner_mut().watch_estop(estop.clone()).unwrap();
    safe.ramp(Ramp::to(&[300.0; 5]), &mut |_| {}).unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    while !estop.is_pressed() {
        // Put until the subscription has reached this session (declarations travel too).
        session.put(rig_key("button", "estop"), "pressed by the test").wait().unwrap();
        assert!(Instant::now() < deadline, "the e-stop was never pressed");
        std::thread::sleep(Duration::from_millis(50));
    }
    // The next target is refused: the robot ramps to 0 V instead.
    let mut last = Vec::new();
    let _ = safe.ramp(Ramp::to(&[400.0; 5]), &mut |s| last = s.voltages.to_vec());
    assert_eq!(safe.counts().get(&inchworm::hardware::InterventionKind::EStop), Some(&1), "{:?}", safe.counts());
    assert!(last.iter().all(|v| v.abs() <= 300.0), "no voltage grew after the e-stop: {last:?}");
    assert_eq!(safe.inner().voltages(), &[0.0; 5]);
}
