//! The bridge `inchworm-robot-zenoh` runs: the core's pipe protocol
//! ([`inchworm::hardware::PipeRequest`] on stdin, [`inchworm::hardware::PipeReply`] on stdout)
//! to a [`ZenohRobot`]. The first request must be `Hello`; the robot is connected then, so a
//! rig that cannot be reached is a typed `Failed` reply to the core, not a silent exit. A press
//! of the rig's `…/estop` key goes to the core as `EStop` at once.

use crate::protocol::VisionFrame;
use crate::robot::{RobotOptions, ZenohRobot};
use inchworm::hardware::{
    read_message, write_message, EStop, PipeError, PipeInfo, PipeReply, PipeReport, PipeRequest, PipeState,
    PIPE_VERSION,
};
use inchworm::plant::{Plant, Ramp};
use inchworm::sim::{Clearance, PhaseReport, Roof, RoofLoss};
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The helper's output, shared by the request loop and the e-stop watcher.
pub type SharedOutput = Arc<Mutex<dyn Write + Send>>;

fn send(out: &SharedOutput, reply: &PipeReply) -> Result<(), String> {
    let mut out = out.lock().unwrap_or_else(|p| p.into_inner());
    write_message(&mut *out, reply).map_err(|e| format!("cannot write to the core: {e}"))
}

/// The pipe's state of a frame.
pub fn state_of(f: &VisionFrame, clearance: Option<Clearance>) -> PipeState {
    PipeState {
        phase: f.phase,
        fraction: f.fraction,
        voltages: f.voltages.clone(),
        back_x: f.back_x,
        front_x: f.front_x,
        clearance: clearance.map(|c| [c.delta_max, c.x_at, if c.collided { 1.0 } else { 0.0 }, c.loss]),
        points: f.points.clone(),
        now_s: f.rig_now_s,
        frame_s: f.capture_s,
    }
}

fn report_of(r: &PhaseReport) -> PipeReport {
    PipeReport {
        back: r.back,
        front: r.front,
        anchors: r.anchors.iter().map(|&z| crate::protocol::zone_code(z)).collect(),
        ambiguous: r.ambiguous,
        ambiguity: r.ambiguity,
        worst_delta: r.worst_delta,
        collided: r.collided,
    }
}

fn hello_of(robot: &ZenohRobot) -> PipeInfo {
    let info = robot.info();
    PipeInfo {
        version: PIPE_VERSION,
        name: info.name,
        actuators: info.actuators,
        limits_v: [info.limits.min, info.limits.max],
        length: info.length,
        thickness: info.thickness,
        slew_limit: info.slew_limit,
        period_s: 1.0 / robot.rig_info().frame_rate_hz,
        state: state_of(robot.frame(), None),
    }
}

/// Forwards presses of `estop` to the core until `stop` is set.
fn watch(estop: EStop, out: SharedOutput, stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::SeqCst) {
        if estop.is_pressed() {
            estop.release();
            if send(&out, &PipeReply::EStop).is_err() {
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn ramp(robot: &mut ZenohRobot, out: &SharedOutput, request: PipeRequest) -> Result<PipeReply, String> {
    let PipeRequest::Ramp { target, phase, samples, roof } = request else { return Err("not a ramp".into()) };
    let roof = match roof {
        None => None,
        Some(g) => match (Roof::new("course", g.vertices), RoofLoss::new(g.margin, g.collision_constant)) {
            (Ok(r), Ok(l)) => Some((r, l)),
            (Err(e), _) | (_, Err(e)) => return Ok(PipeReply::Failed(PipeError::of(&e))),
        },
    };
    let ramp = Ramp {
        target: &target,
        phase: phase as usize,
        samples: samples.map(|n| n as usize),
        roof: roof.as_ref().map(|(r, l)| (r, l)),
    };
    let mut failed_write = None;
    let result = robot.ramp_frames(ramp, &mut |f, _, clearance| {
        if failed_write.is_none() {
            failed_write = send(out, &PipeReply::Sample(state_of(f, clearance))).err();
        }
    });
    if let Some(e) = failed_write {
        return Err(e);
    }
    Ok(match result {
        Ok(r) => PipeReply::Report(report_of(&r)),
        Err(e) => PipeReply::Failed(PipeError::of(&e)),
    })
}

/// Serves the core on `input`/`out` for rig `id`; returns when the core closes the pipe.
pub fn serve_pipe(id: &str, options: RobotOptions, input: &mut dyn Read, out: SharedOutput) -> Result<(), String> {
    let first: Option<PipeRequest> = read_message(input).map_err(|e| format!("garbled request: {e}"))?;
    match first {
        Some(PipeRequest::Hello { version: PIPE_VERSION }) => {}
        Some(PipeRequest::Hello { version }) => {
            let detail = format!("the core speaks pipe protocol {version}, this helper {PIPE_VERSION}");
            return send(
                &out,
                &PipeReply::Failed(PipeError::Transport { peer: "inchworm-robot-zenoh".into(), detail }),
            );
        }
        Some(other) => return Err(format!("the first request must be Hello, not {other:?}")),
        None => return Ok(()),
    }
    let mut robot = match ZenohRobot::connect(id, options) {
        Ok(r) => r,
        Err(e) => return send(&out, &PipeReply::Failed(PipeError::of(&e))),
    };
    let estop = EStop::default();
    robot.watch_estop(estop.clone()).map_err(|e| e.to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (out, stop) = (out.clone(), stop.clone());
        std::thread::spawn(move || watch(estop, out, stop))
    };
    send(&out, &PipeReply::Hello(hello_of(&robot)))?;
    let result = loop {
        let request: PipeRequest = match read_message(input) {
            Ok(Some(r)) => r,
            Ok(None) => break Ok(()),
            Err(e) => break Err(format!("garbled request: {e}")),
        };
        let reply = match request {
            r @ PipeRequest::Ramp { .. } => match ramp(&mut robot, &out, r) {
                Ok(reply) => reply,
                Err(e) => break Err(e),
            },
            PipeRequest::Reset { back_x } => match robot.reset(back_x) {
                Ok(()) => PipeReply::State(state_of(robot.frame(), None)),
                Err(e) => PipeReply::Failed(PipeError::of(&e)),
            },
            PipeRequest::Hello { .. } => {
                PipeReply::Failed(PipeError::Invalid { what: "pipe request".into(), detail: "Hello twice".into() })
            }
        };
        if let Err(e) = send(&out, &reply) {
            break Err(e);
        }
    };
    stop.store(true, Ordering::SeqCst);
    let _ = watcher.join();
    result
}
