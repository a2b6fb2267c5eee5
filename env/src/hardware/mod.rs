//! The hardware adapter: replay policies on a robot, safely, and log every session.
//!
//! Everything here sits behind the plant boundary ([`crate::plant::Plant`]) and has no
//! transport: a robot reached over the network is one more [`Plant`](crate::plant::Plant).
//!
//! - [`SimulatedRobot`]: the twin, the crawl simulator with what a rig adds (history and
//!   clock effects, camera noise and delays, dropped frames, converter slew, a stuck DAQ).
//! - [`Interlocked`]: the safety interlocks between any policy and any plant (limits, slew,
//!   NaN, the model shield, watchdog, e-stop, rate cap), every intervention counted and logged.
//! - [`Logged`]: the lossless session log (MCAP), every command, frame, intervention and
//!   fault written as it happens; [`read_log`] reads it back, [`log_to_measurements`] turns it
//!   into the measurement CSV of `FORMAT.md` for `inchworm diagnose`.
//! - [`FileRobot`]: a recorded session played back as a plant (offline re-analysis,
//!   regression tests).
//! - [`replay`]: a policy on a task over a robot, cycle by cycle, with a live summary.
//!
//! The usual stack, policy to robot: `RoofCrawl<Interlocked<Logged<SimulatedRobot>>>` — the
//! task builds the observation from the robot's measured frames by the environment's own
//! code, the interlocks see every target, the log sees what the robot was sent and saw.

mod camera;
mod export;
mod file_robot;
mod interlock;
mod log;
mod pipe_robot;
mod replay;
mod session;
mod shield;
mod twin;

pub use camera::{CameraOptions, Frame, FrameSource, TrueView, VisionMeasurement};
pub use export::{log_to_measurements, ExportOptions};
pub use file_robot::FileRobot;
pub use interlock::{EStop, InterlockSettings, Interlocked, Intervention, InterventionKind, InterventionObserver};
pub use log::{
    read_log, CommandRecord, FaultRecord, FrameRecord, LogRecord, Logged, RampRecord, ReadLog, SessionLog,
    SessionRecord,
};
pub use pipe_robot::{
    find_helper, read_message, write_message, EStopRelay, PipeError, PipeInfo, PipeReply, PipeReport, PipeRequest,
    PipeRobot, PipeRoof, PipeState, PipeTimeouts, PIPE_VERSION,
};
pub use replay::{replay, replay_until, ReplaySummary, StepSummary};
pub use session::{
    open_robot, roof_crawl_on_robot, roof_crawl_on_twin, twin_for_env, SessionSafety, SessionStack, TwinConfig,
    TwinStack,
};
pub use shield::{ModelShield, ShieldVerdict, CHECKPOINTS as SHIELD_CHECKPOINTS};
pub use twin::{SimulatedRobot, TwinOptions};

/// Adds phase report `b` to `a` (displacements summed, worst clearance, collisions).
pub(crate) fn merge_reports(a: &mut crate::sim::PhaseReport, b: &crate::sim::PhaseReport) {
    a.back += b.back;
    a.front += b.front;
    for z in &b.anchors {
        if a.anchors.last() != Some(z) {
            a.anchors.push(*z);
        }
    }
    a.ambiguous |= b.ambiguous;
    a.ambiguity += b.ambiguity;
    a.worst_delta = match (a.worst_delta, b.worst_delta) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, y) => x.or(y),
    };
    a.collided |= b.collided;
    a.note_slope(b.max_slope, b.fidelity);
}
