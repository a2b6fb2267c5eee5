//! The rig protocol's messages, on the wire layer's frame (`inchworm_wire::frame`: the 40-byte
//! `IWRP` header, then typed little-endian sections). All lengths in metres, times in seconds,
//! voltages in volts, every float `f64` (so a frame crosses the wire bit for bit).
//!
//! | kind | message | header | sections (role: dtype shape) |
//! |---|---|---|---|
//! | 64 | [`RigCommand`] | `request_id` = command number | 1 target: f64 (n); 2 ramp: u64 (2) = samples (0: the rig's default), phase; optional 3 roof: f64 (k, 2) and 4 roof_loss: f64 (2) = margin, collision constant |
//! | 65 | ack | `request_id` = command number | none; or [`FLAG_ERROR`] and 14 error: json |
//! | 66 | [`VisionFrame`] | `request_id` = frame number, `group_id` = command (0: none) | 5 times: f64 (2) = capture, rig clock; 6 pose: f64 (2) = back x, front x; 7 points: f64 (k, 2) underside, body frame; 8 voltages: f64 (n); 9 progress: f64 (2) = fraction, phase; optional 10 clearance: f64 (4) = Δy_max, x at, collided, loss |
//! | 67 | [`RampDone`] | `request_id` = command number | 11 report: f64 (6) = back, front, worst Δy_max (NaN: none), collided, ambiguous, ambiguity; optional 12 anchors: u8 (k); or [`FLAG_ERROR`] and 14 error |
//! | 68 | [`Heartbeat`] | `request_id` = count | 5 times: f64 (2) = rig clock, newest frame's capture; 13 state: u64 (2) = last command done, faulted |
//! | 69 | fault | — | [`FLAG_ERROR`], 14 error: json |
//! | 70 | reset (query) | — | 15 back_x: f64 (1); the reply is a frame (kind 66) |
//!
//! Booleans travel as 0.0 or 1.0 in float sections. Decoding checks every section's dtype and
//! shape, that floats are finite where they must be, and that nothing unknown is present; a
//! failure is a [`WireError`] naming the message and field.

use crate::sections::Sections;
use inchworm_wire::frame::{decode, Dtype, FrameBuilder, Header, FLAG_ERROR, FLAG_REPLY};
use inchworm_wire::{ErrorCode, WireError, WireResult};
use serde::{Deserialize, Serialize};

/// Largest rig message accepted (bytes).
pub const MAX_RIG_FRAME: usize = 1 << 20;

/// Message kinds of the rig protocol (beside the environment protocol's, which are < 64).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum RigKind {
    /// A phase ramp for the rig.
    Command = 64,
    /// A command's acknowledgement.
    Ack = 65,
    /// A camera frame.
    Frame = 66,
    /// The end of a ramp.
    Done = 67,
    /// The rig's heartbeat.
    Heartbeat = 68,
    /// A fault of the rig.
    Fault = 69,
    /// A reset request.
    Reset = 70,
}

impl RigKind {
    fn from_code(code: u8) -> Option<RigKind> {
        [
            RigKind::Command,
            RigKind::Ack,
            RigKind::Frame,
            RigKind::Done,
            RigKind::Heartbeat,
            RigKind::Fault,
            RigKind::Reset,
        ]
        .into_iter()
        .find(|k| *k as u8 == code)
    }

    fn name(self) -> &'static str {
        match self {
            RigKind::Command => "command",
            RigKind::Ack => "ack",
            RigKind::Frame => "frame",
            RigKind::Done => "done",
            RigKind::Heartbeat => "heartbeat",
            RigKind::Fault => "fault",
            RigKind::Reset => "reset",
        }
    }
}

const TARGET: u8 = 1;
const RAMP: u8 = 2;
const ROOF: u8 = 3;
const ROOF_LOSS: u8 = 4;
const TIMES: u8 = 5;
const POSE: u8 = 6;
const POINTS: u8 = 7;
const VOLTAGES: u8 = 8;
const PROGRESS: u8 = 9;
const CLEARANCE: u8 = 10;
const REPORT: u8 = 11;
const ANCHORS: u8 = 12;
const STATE: u8 = 13;
const ERROR: u8 = 14;
const BACK_X: u8 = 15;

/// The name of a section role (for error messages).
pub(crate) fn role_name(role: u8) -> &'static str {
    const NAMES: [&str; 16] = [
        "?",
        "target",
        "ramp",
        "roof",
        "roof_loss",
        "times",
        "pose",
        "points",
        "voltages",
        "progress",
        "clearance",
        "report",
        "anchors",
        "state",
        "error",
        "back_x",
    ];
    NAMES.get(role as usize).copied().unwrap_or("?")
}

/// The roof a ramp runs under, for a rig that simulates its world (the twin); a real rig's
/// roof is physical and it may ignore this.
#[derive(Clone, Debug, PartialEq)]
pub struct RoofGeometry {
    /// Vertices `(x, y)` (m, world frame, sorted by x).
    pub vertices: Vec<(f64, f64)>,
    /// The safety margin below the roof (m).
    pub margin: f64,
    /// The roof loss's collision constant (m).
    pub collision_constant: f64,
}

/// One phase ramp for the rig: move the voltages linearly to `target` in `samples` frames.
#[derive(Clone, Debug, PartialEq)]
pub struct RigCommand {
    /// Command number (increasing; echoed by the ack, the frames and the done message).
    pub seq: u64,
    /// Who sent it (a random id per replay session).
    pub sender: u64,
    /// The voltages at the ramp's end (V).
    pub target: Vec<f64>,
    /// Frames along the ramp; `None`: the rig's default.
    pub samples: Option<u32>,
    /// The phase's index in its gait cycle.
    pub phase: u32,
    /// The roof, for a rig that simulates its world.
    pub roof: Option<RoofGeometry>,
}

/// One camera frame with the voltages applied when it was taken.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionFrame {
    /// Frame number.
    pub number: u64,
    /// The command it belongs to (0: none, a frame between ramps or after a reset).
    pub command: u64,
    /// Capture time (s, the rig's clock).
    pub capture_s: f64,
    /// The rig's clock when it sent the frame (s).
    pub rig_now_s: f64,
    /// World x of the back end (m).
    pub back_x: f64,
    /// World x of the front end (m).
    pub front_x: f64,
    /// The underside, body frame (x from the back end, height above the floor; m).
    pub points: Vec<(f64, f64)>,
    /// The voltages applied (V).
    pub voltages: Vec<f64>,
    /// Fraction of the ramp reached.
    pub fraction: f64,
    /// The phase of the ramp.
    pub phase: u32,
    /// `(Δy_max, x at, collided, loss)` if the rig knows it (the twin does).
    pub clearance: Option<[f64; 4]>,
}

/// What a finished ramp did.
#[derive(Clone, Debug, PartialEq)]
pub struct RampDone {
    /// The command number.
    pub seq: u64,
    /// Displacement of the back end (m).
    pub back: f64,
    /// Displacement of the front end (m).
    pub front: f64,
    /// Worst `Δy_max` (m), if under a roof.
    pub worst_delta: Option<f64>,
    /// True if a sample collided with the safety line.
    pub collided: bool,
    /// True if an anchor was ambiguous.
    pub ambiguous: bool,
    /// Uncertainty of the displacement (m).
    pub ambiguity: f64,
    /// Anchoring zones in order (0 back film, 1 body, 2 front film).
    pub anchors: Vec<u8>,
}

/// The rig's heartbeat.
#[derive(Clone, Debug, PartialEq)]
pub struct Heartbeat {
    /// Heartbeat number.
    pub count: u64,
    /// The rig's clock (s).
    pub now_s: f64,
    /// Capture time of the newest frame (s).
    pub frame_s: f64,
    /// The last command finished (0: none).
    pub last_done: u64,
    /// True while the rig is in a fault state.
    pub faulted: bool,
}

/// What a rig sends (on `ack`, `vision`, `done`, `heartbeat`, `fault`).
#[derive(Clone, Debug, PartialEq)]
pub enum RigMessage {
    /// A command accepted, or refused.
    Ack {
        /// The command number.
        seq: u64,
        /// `Err`: why it was refused.
        result: Result<(), WireError>,
    },
    /// A camera frame.
    Frame(VisionFrame),
    /// A ramp ended: its report, or the fault that stopped it.
    Done {
        /// The command number.
        seq: u64,
        /// The report, or the fault.
        result: Result<RampDone, WireError>,
    },
    /// The heartbeat.
    Heartbeat(Heartbeat),
    /// A fault.
    Fault(WireError),
}

/// The wire code of an anchoring zone (0 back film, 1 body, 2 front film).
pub fn zone_code(zone: inchworm::robot::FrictionZone) -> u8 {
    use inchworm::robot::FrictionZone::*;
    match zone {
        BackFilm => 0,
        Body => 1,
        FrontFilm => 2,
    }
}

/// The anchoring zone of a wire code (the decoder admits only 0, 1, 2).
pub fn zone_of(code: u8) -> inchworm::robot::FrictionZone {
    use inchworm::robot::FrictionZone::*;
    match code {
        0 => BackFilm,
        1 => Body,
        _ => FrontFilm,
    }
}

/// The capabilities a rig reports on `…/info` (JSON).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigInfo {
    /// The rig protocol's version (this crate's [`inchworm_wire::PROTOCOL_VERSION`]).
    pub protocol: u16,
    /// What the rig runs (`inchworm-rig-sim 0.1.0`, a lab's bridge).
    pub software: String,
    /// The rig's id.
    pub id: String,
    /// Number of actuators.
    pub actuators: usize,
    /// Command limits `[min, max]` (V).
    pub limits_v: [f64; 2],
    /// The strip's arc length (m).
    pub length_m: f64,
    /// The strip's thickness (m).
    pub thickness_m: f64,
    /// Camera frames per second (one frame per ramp sample).
    pub frame_rate_hz: f64,
    /// Samples of a ramp that leaves them to the rig.
    pub default_samples: u32,
    /// The converters' slew limit (V/s), if known.
    pub slew_limit_v_per_s: Option<f64>,
}

fn header(kind: RigKind, flags: u8, id: u64, group: u64, sender: u64) -> Header {
    let mut h = Header::request(kind as u8, id, group, sender, 0);
    h.flags = flags;
    h
}

fn pairs(points: &[(f64, f64)]) -> Vec<f64> {
    points.iter().flat_map(|&(x, y)| [x, y]).collect()
}

fn flag(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// Encodes a command.
pub fn encode_command(c: &RigCommand) -> Vec<u8> {
    let mut b = FrameBuilder::new(&header(RigKind::Command, 0, c.seq, 0, c.sender), 256);
    b.f64s(TARGET, &[c.target.len() as u32], &c.target);
    b.u64s(RAMP, &[2], &[u64::from(c.samples.unwrap_or(0)), u64::from(c.phase)]);
    if let Some(r) = &c.roof {
        b.f64s(ROOF, &[r.vertices.len() as u32, 2], &pairs(&r.vertices));
        b.f64s(ROOF_LOSS, &[2], &[r.margin, r.collision_constant]);
    }
    b.finish()
}

fn error_frame(kind: RigKind, id: u64, e: &WireError) -> Vec<u8> {
    let text = serde_json::to_string(e).unwrap_or_else(|_| "{}".into());
    FrameBuilder::new(&header(kind, FLAG_REPLY | FLAG_ERROR, id, 0, 0), 128).json(ERROR, &text).finish()
}

/// Encodes a rig's message.
pub fn encode_message(m: &RigMessage) -> Vec<u8> {
    match m {
        RigMessage::Ack { seq, result: Ok(()) } => {
            FrameBuilder::new(&header(RigKind::Ack, FLAG_REPLY, *seq, 0, 0), 48).finish()
        }
        RigMessage::Ack { seq, result: Err(e) } => error_frame(RigKind::Ack, *seq, e),
        RigMessage::Frame(f) => encode_frame(f, 0),
        RigMessage::Done { seq, result: Err(e) } => error_frame(RigKind::Done, *seq, e),
        RigMessage::Done { seq, result: Ok(d) } => {
            let mut b = FrameBuilder::new(&header(RigKind::Done, FLAG_REPLY, *seq, 0, 0), 128);
            let worst = d.worst_delta.unwrap_or(f64::NAN);
            b.f64s(REPORT, &[6], &[d.back, d.front, worst, flag(d.collided), flag(d.ambiguous), d.ambiguity]);
            if !d.anchors.is_empty() {
                b.bytes(ANCHORS, &[d.anchors.len() as u32], &d.anchors);
            }
            b.finish()
        }
        RigMessage::Heartbeat(h) => {
            let mut b = FrameBuilder::new(&header(RigKind::Heartbeat, 0, h.count, 0, 0), 96);
            b.f64s(TIMES, &[2], &[h.now_s, h.frame_s]);
            b.u64s(STATE, &[2], &[h.last_done, u64::from(h.faulted)]);
            b.finish()
        }
        RigMessage::Fault(e) => error_frame(RigKind::Fault, 0, e),
    }
}

/// Encodes a frame (`flags`: [`FLAG_REPLY`] when it answers a query).
pub fn encode_frame(f: &VisionFrame, flags: u8) -> Vec<u8> {
    let mut b = FrameBuilder::new(&header(RigKind::Frame, flags, f.number, f.command, 0), 1200);
    b.f64s(TIMES, &[2], &[f.capture_s, f.rig_now_s]);
    b.f64s(POSE, &[2], &[f.back_x, f.front_x]);
    b.f64s(POINTS, &[f.points.len() as u32, 2], &pairs(&f.points));
    b.f64s(VOLTAGES, &[f.voltages.len() as u32], &f.voltages);
    b.f64s(PROGRESS, &[2], &[f.fraction, f64::from(f.phase)]);
    if let Some(c) = &f.clearance {
        b.f64s(CLEARANCE, &[4], c);
    }
    b.finish()
}

/// Encodes a reset request.
pub fn encode_reset(back_x: f64) -> Vec<u8> {
    FrameBuilder::new(&header(RigKind::Reset, 0, 0, 0, 0), 64).f64s(BACK_X, &[1], &[back_x]).finish()
}

fn points_of(v: &[f64]) -> Vec<(f64, f64)> {
    v.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

/// Decodes the frame's header and its kind, which must be one of `allowed`.
fn open<'a>(bytes: &'a [u8], allowed: &[RigKind]) -> WireResult<(Header, RigKind, Sections<'a>)> {
    let frame = decode(bytes, MAX_RIG_FRAME)?;
    let kind = RigKind::from_code(frame.header.kind).filter(|k| allowed.contains(k)).ok_or_else(|| {
        let names: Vec<&str> = allowed.iter().map(|k| k.name()).collect();
        WireError::new(
            ErrorCode::BadKind,
            "header.kind",
            format!("kind {} is not one of {names:?} expected here", frame.header.kind),
        )
    })?;
    Ok((frame.header, kind, Sections::new(kind.name(), frame.sections)?))
}

fn error_of(mut s: Sections<'_>) -> WireResult<WireError> {
    let e = s.require(ERROR, Dtype::Json, &[None])?;
    let text = std::str::from_utf8(e.data)
        .map_err(|_| WireError::new(ErrorCode::Malformed, s.field(ERROR), "is not UTF-8"))?;
    let error =
        serde_json::from_str(text).map_err(|e| WireError::new(ErrorCode::InvalidArgument, "error", e.to_string()))?;
    s.finish()?;
    Ok(error)
}

/// Decodes a command (what a rig receives on `…/cmd`).
pub fn decode_command(bytes: &[u8]) -> WireResult<RigCommand> {
    let (h, _, mut s) = open(bytes, &[RigKind::Command])?;
    let target = s.required_floats(TARGET, &[None])?;
    let ramp = s.require(RAMP, Dtype::U64, &[Some(2)])?;
    let ramp: Vec<u64> = ramp.data.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8"))).collect();
    let samples = u32::try_from(ramp[0]).ok().filter(|&n| n <= 100_000);
    let phase = u32::try_from(ramp[1]).ok();
    let (Some(samples), Some(phase)) = (samples, phase) else {
        return Err(WireError::new(ErrorCode::InvalidArgument, "command.ramp", "samples ≤ 100000 and phase < 2^32"));
    };
    let vertices = s.floats(ROOF, &[None, Some(2)], &[])?;
    let loss = s.floats(ROOF_LOSS, &[Some(2)], &[])?;
    let roof = match (vertices, loss) {
        (Some(v), Some(l)) => Some(RoofGeometry { vertices: points_of(&v), margin: l[0], collision_constant: l[1] }),
        (None, None) => None,
        _ => return Err(WireError::new(ErrorCode::MissingField, "command.roof", "roof and roof_loss come together")),
    };
    s.finish()?;
    Ok(RigCommand {
        seq: h.request_id,
        sender: h.client_id,
        target,
        samples: (samples > 0).then_some(samples),
        phase,
        roof,
    })
}

/// Decodes a frame.
pub fn decode_frame(bytes: &[u8]) -> WireResult<VisionFrame> {
    let (h, _, s) = open(bytes, &[RigKind::Frame, RigKind::Fault])?;
    if h.is_error() {
        return Err(error_of(s)?);
    }
    frame_of(&h, s)
}

fn frame_of(h: &Header, mut s: Sections<'_>) -> WireResult<VisionFrame> {
    let times = s.required_floats(TIMES, &[Some(2)])?;
    let pose = s.required_floats(POSE, &[Some(2)])?;
    let points = points_of(&s.required_floats(POINTS, &[None, Some(2)])?);
    if points.len() < 2 {
        return Err(WireError::new(ErrorCode::BadShape, "frame.points", "needs at least 2 points"));
    }
    let voltages = s.required_floats(VOLTAGES, &[None])?;
    let progress = s.required_floats(PROGRESS, &[Some(2)])?;
    // Δy_max is −∞ and x_at NaN when no point is under the roof.
    let clearance = s.floats(CLEARANCE, &[Some(4)], &[0, 1])?.map(|c| [c[0], c[1], c[2], c[3]]);
    s.finish()?;
    if !(0.0..=1.0).contains(&progress[0]) || progress[1] < 0.0 || progress[1] > f64::from(u32::MAX) {
        return Err(WireError::new(ErrorCode::InvalidArgument, "frame.progress", "fraction in 0…1, phase ≥ 0"));
    }
    Ok(VisionFrame {
        number: h.request_id,
        command: h.group_id,
        capture_s: times[0],
        rig_now_s: times[1],
        back_x: pose[0],
        front_x: pose[1],
        points,
        voltages,
        fraction: progress[0],
        phase: progress[1] as u32,
        clearance,
    })
}

/// Decodes what a rig sends.
pub fn decode_message(bytes: &[u8]) -> WireResult<RigMessage> {
    use RigKind::*;
    let (h, kind, mut s) = open(bytes, &[Ack, Frame, Done, Heartbeat, Fault])?;
    let failed = h.is_error() || kind == Fault;
    Ok(match kind {
        Ack if failed => RigMessage::Ack { seq: h.request_id, result: Err(error_of(s)?) },
        Done if failed => RigMessage::Done { seq: h.request_id, result: Err(error_of(s)?) },
        Fault => RigMessage::Fault(error_of(s)?),
        Ack => {
            s.finish()?;
            RigMessage::Ack { seq: h.request_id, result: Ok(()) }
        }
        Frame => RigMessage::Frame(frame_of(&h, s)?),
        Done => {
            let r = s
                .floats(REPORT, &[Some(6)], &[2])?
                .ok_or_else(|| WireError::new(ErrorCode::MissingField, "done.report", "is required by this message"))?;
            let anchors = s.take(ANCHORS, Dtype::U8, &[None])?.map(|a| a.data.to_vec()).unwrap_or_default();
            if anchors.iter().any(|&z| z > 2) {
                return Err(WireError::new(ErrorCode::InvalidArgument, "done.anchors", "zones are 0, 1 or 2"));
            }
            s.finish()?;
            let worst_delta = (!r[2].is_nan()).then_some(r[2]);
            let done = RampDone {
                seq: h.request_id,
                back: r[0],
                front: r[1],
                worst_delta,
                collided: r[3] != 0.0,
                ambiguous: r[4] != 0.0,
                ambiguity: r[5],
                anchors,
            };
            RigMessage::Done { seq: h.request_id, result: Ok(done) }
        }
        Heartbeat => {
            let t = s.required_floats(TIMES, &[Some(2)])?;
            let st = s.require(STATE, Dtype::U64, &[Some(2)])?;
            let st: Vec<u64> = st.data.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8"))).collect();
            s.finish()?;
            RigMessage::Heartbeat(self::Heartbeat {
                count: h.request_id,
                now_s: t[0],
                frame_s: t[1],
                last_done: st[0],
                faulted: st[1] != 0,
            })
        }
        Command | Reset => {
            return Err(WireError::new(ErrorCode::BadKind, "header.kind", "a request, not a rig's message"))
        }
    })
}

/// Decodes a reset request: the back end's x (m).
pub fn decode_reset(bytes: &[u8]) -> WireResult<f64> {
    let (_, _, mut s) = open(bytes, &[RigKind::Reset])?;
    let x = s.required_floats(BACK_X, &[Some(1)])?;
    s.finish()?;
    Ok(x[0])
}

/// Encodes an error reply to a query (reset, frame).
pub fn encode_query_error(e: &WireError) -> Vec<u8> {
    error_frame(RigKind::Fault, 0, e)
}

#[cfg(test)]
#[path = "protocol_tests.rs"]
mod tests;
