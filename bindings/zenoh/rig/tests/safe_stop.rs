//! The rig's own safe stop across process boundaries: `inchworm-rig-sim` ramps to 0 V and
//! publishes a fault when its controller is killed (SIGKILL of the `inchworm-robot-zenoh`
//! helper mid-ramp) or falls silent, then latches until a new session's reset.

mod common;

use common::*;
use inchworm::hardware::{read_message, write_message, PipeReply, PipeRequest, PIPE_VERSION};
use inchworm::plant::{Plant, Ramp};
use inchworm_rig::keys::rig_key;
use inchworm_rig::protocol::{decode_frame, decode_message, RigMessage};
use inchworm_wire::{ErrorCode, WireError};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// A session watching the rig: its faults, in order.
struct Observer {
    session: zenoh::Session,
    faults: zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
    id: String,
}

impl Observer {
    fn new(rig: &RigProcess) -> Observer {
        let network =
            inchworm_zenoh::NetworkSettings { connect: Some(vec![rig.endpoint.clone()]), ..Default::default() };
        let session = zenoh::open(network.zenoh_config(inchworm_zenoh::Side::Client).unwrap()).wait().unwrap();
        let faults = session.declare_subscriber(rig_key(&rig.id, "fault")).wait().unwrap();
        Observer { session, faults, id: rig.id.clone() }
    }

    /// The next fault within `wait`.
    fn fault(&self, wait: Duration) -> WireError {
        let sample = self.faults.recv_timeout(wait).unwrap().expect("the rig published a fault in time");
        match decode_message(&sample.payload().to_bytes()).unwrap() {
            RigMessage::Fault(e) => e,
            other => panic!("not a fault: {other:?}"),
        }
    }

    /// The voltages of the rig's newest frame.
    fn voltages(&self) -> Vec<f64> {
        let replies = self.session.get(rig_key(&self.id, "frame")).timeout(Duration::from_secs(5)).wait().unwrap();
        let reply = replies.recv().unwrap();
        decode_frame(&reply.result().unwrap().payload().to_bytes()).unwrap().voltages
    }
}

/// After a safe stop the rig refuses the next ramp until a reset, then serves a new controller.
fn assert_latched_then_served(rig: &RigProcess) {
    let mut robot = rig.robot();
    let refused = robot.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap_err().to_string();
    // The refusal's ack, or the heartbeat saying faulted if it comes first.
    let latched = refused.contains("stopped on its own") && refused.contains("reset");
    assert!(latched || refused.contains("heartbeat says faulted"), "{refused}");
    assert_eq!(robot.voltages(), &[0.0; 5], "the refused ramp did not move the rig");
    robot.reset(0.0).unwrap();
    robot.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap();
    assert_eq!(robot.voltages(), &[100.0; 5], "a new session drives the rig");
}

#[test]
fn killing_the_helper_mid_ramp_brings_rig_sim_to_0_v_with_a_fault() {
    let rig = RigProcess::start("orphan", &[]);
    let observer = Observer::new(&rig);
    let mut helper = Command::new(HELPER)
        .args(["orphan", "--connect", &rig.endpoint])
        .env_remove("INCHWORM_CONNECT")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("inchworm-robot-zenoh starts");
    let (mut to_helper, mut from_helper) = (helper.stdin.take().unwrap(), helper.stdout.take().unwrap());
    let mut ask = |request: PipeRequest| {
        write_message(&mut to_helper, &request).unwrap();
        read_message::<PipeReply>(&mut from_helper).unwrap().expect("a reply")
    };
    assert!(matches!(ask(PipeRequest::Hello { version: PIPE_VERSION }), PipeReply::Hello(_)));
    assert!(matches!(ask(PipeRequest::Reset { back_x: 0.0 }), PipeReply::State(_)));
    let target = vec![-900.0, 400.0, -600.0, 400.0, -900.0];
    let first = ask(PipeRequest::Ramp { target: target.clone(), phase: 0, samples: None, roof: None });
    assert!(matches!(first, PipeReply::Sample(_)), "{first:?}");
    helper.kill().unwrap(); // SIGKILL: no goodbye, the rig sees the link drop
    helper.wait().unwrap();
    let killed = Instant::now();
    let fault = observer.fault(Duration::from_secs(10));
    let waited = killed.elapsed();
    assert_eq!(fault.code, ErrorCode::Timeout, "{fault}");
    assert_eq!(fault.field.as_deref(), Some("controller.liveliness"), "{fault}");
    assert!(fault.message.contains("went away") && fault.message.contains("from 900 V to 0 V"), "{fault}");
    assert_eq!(observer.voltages(), vec![0.0; 5], "the rig holds 0 V");
    // The link's drop reaches the rig at once (not after Zenoh's 10 s lease).
    assert!(waited < Duration::from_secs(3), "0 V {:.3} s after the kill", waited.as_secs_f64());
    eprintln!("0 V and the fault {:.3} s after SIGKILL of the helper: {fault}", waited.as_secs_f64());
    assert_latched_then_served(&rig);
}

#[test]
fn a_silent_controller_brings_rig_sim_to_0_v_after_the_timeout() {
    let rig = RigProcess::start("lonely", &["--controller-timeout-s", "0.3"]);
    let observer = Observer::new(&rig);
    let mut robot = rig.robot();
    robot.reset(0.0).unwrap();
    let ramped = Instant::now();
    robot.ramp(Ramp::to(&[-300.0, 500.0, 500.0, 500.0, -300.0]), &mut |_| {}).unwrap();
    // The controller lives (its token stays) but sends nothing.
    let fault = observer.fault(Duration::from_secs(10));
    let waited = ramped.elapsed();
    assert_eq!(fault.field.as_deref(), Some("controller.commands"), "{fault}");
    assert!(fault.message.contains("sent no command") && fault.message.contains("to 0 V"), "{fault}");
    assert!(waited >= Duration::from_millis(300), "not before the timeout: {:.3} s", waited.as_secs_f64());
    assert!(waited < Duration::from_secs(3), "0 V {:.3} s after the last ramp", waited.as_secs_f64());
    assert_eq!(observer.voltages(), vec![0.0; 5]);
    eprintln!("0 V and the fault {:.3} s after the last ramp (timeout 0.3 s): {fault}", waited.as_secs_f64());
    // The silent controller, waking, is refused.
    let e = robot.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("rig lonely") && e.contains("fault"), "{e}");
    drop(robot);
    assert_latched_then_served(&rig);
}

#[test]
fn a_controller_that_keeps_commanding_or_leaves_at_0_v_is_not_stopped() {
    let rig = RigProcess::start("busy", &["--controller-timeout-s", "0.3"]);
    let observer = Observer::new(&rig);
    let mut robot = rig.robot();
    robot.reset(0.0).unwrap();
    // Ramps 0.1 s apart for 1.5 s: never silent beyond 0.3 s.
    for k in 0..15 {
        let v = if k % 2 == 0 { 400.0 } else { 200.0 };
        robot.ramp(Ramp::to(&[v; 5]), &mut |_| {}).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    robot.ramp(Ramp::to(&[0.0; 5]), &mut |_| {}).unwrap();
    drop(robot); // leaves at 0 V: nothing to stop
    assert!(observer.faults.recv_timeout(Duration::from_millis(800)).unwrap().is_none(), "no fault");
    let mut next = rig.robot();
    next.ramp(Ramp::to(&[100.0; 5]), &mut |_| {}).unwrap();
}
