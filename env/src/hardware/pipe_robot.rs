//! A robot behind a helper process, over its standard input and output: [`PipeRobot`].
//!
//! Like git's remote helpers: the core knows no transport. For `--robot zenoh:<id>` the CLI
//! starts `inchworm-robot-zenoh` (beside the `inchworm` binary or on `PATH`), which bridges
//! this pipe protocol to the rig's Zenoh protocol; another transport needs only another
//! helper. The protocol is defined here, once, and the helpers use these types.
//!
//! Every message is a little-endian `u32` length followed by that many bytes of bincode
//! ([`PipeRequest`] to the helper, [`PipeReply`] from it). The session: `Hello` →
//! `Hello(info)`; then any number of `Ramp` → `Sample`… → `Report` (or `Failed`) and
//! `Reset` → `State` (or `Failed`); the helper may send `EStop` at any time (its rig's e-stop
//! topic was pressed). Closing the helper's input ends it. Every reply has a deadline: a
//! helper that hangs or dies is a typed error, never a hang.

use super::interlock::EStop;
use crate::error::{Error, Result};
use crate::plant::{check_command, Clock, MeasuredProfile, Plant, PlantInfo, Profile, Ramp, Sample};
use crate::robot::{FrictionZone, VoltageLimits};
use crate::sim::crawl::PhaseReport;
use crate::sim::roof::Clearance;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// The pipe protocol's version (sent in `Hello`).
pub const PIPE_VERSION: u32 = 1;

/// Largest message accepted (bytes).
const MAX_MESSAGE: usize = 16 << 20;

/// What the core asks of a helper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PipeRequest {
    /// Opens the session; the helper answers `Hello` with the robot's info.
    Hello {
        /// The protocol version the core speaks.
        version: u32,
    },
    /// A phase ramp (see [`Ramp`]).
    Ramp {
        /// Voltages at the end (V).
        target: Vec<f64>,
        /// The phase in its cycle.
        phase: u32,
        /// Samples along the ramp; `None`: the robot's default.
        samples: Option<u32>,
        /// The roof, if any.
        roof: Option<PipeRoof>,
    },
    /// Starts over at `back_x` (m).
    Reset {
        /// World x of the back end (m).
        back_x: f64,
    },
}

/// The roof a ramp runs under (for a robot that simulates its world).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipeRoof {
    /// Vertices `(x, y)` (m).
    pub vertices: Vec<(f64, f64)>,
    /// Safety margin (m).
    pub margin: f64,
    /// The roof loss's collision constant (m).
    pub collision_constant: f64,
}

/// The robot's state at one sample (every field the plant interface reads).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipeState {
    /// Phase of the ramp.
    pub phase: u32,
    /// Fraction of the ramp reached.
    pub fraction: f64,
    /// Voltages applied (V).
    pub voltages: Vec<f64>,
    /// World x of the back end (m).
    pub back_x: f64,
    /// World x of the front end (m).
    pub front_x: f64,
    /// `(Δy_max, x at, collided, loss)` if known.
    pub clearance: Option<[f64; 4]>,
    /// The underside, body frame (m).
    pub points: Vec<(f64, f64)>,
    /// The robot's clock (s).
    pub now_s: f64,
    /// Capture time of the newest frame (s).
    pub frame_s: f64,
}

/// The robot a helper bridges to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipeInfo {
    /// The protocol version the helper speaks.
    pub version: u32,
    /// The robot's name (`zenoh:<id>`).
    pub name: String,
    /// Actuators.
    pub actuators: usize,
    /// Command limits `[min, max]` (V).
    pub limits_v: [f64; 2],
    /// Arc length (m).
    pub length: f64,
    /// Thickness (m).
    pub thickness: f64,
    /// The converters' slew limit (V/s), if known.
    pub slew_limit: Option<f64>,
    /// Frame period (s).
    pub period_s: f64,
    /// The robot's state now.
    pub state: PipeState,
}

/// What a finished ramp did (a [`PhaseReport`]; zones 0 back film, 1 body, 2 front film).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PipeReport {
    /// Back-end displacement (m).
    pub back: f64,
    /// Front-end displacement (m).
    pub front: f64,
    /// Anchoring zones in order.
    pub anchors: Vec<u8>,
    /// An anchor was ambiguous.
    pub ambiguous: bool,
    /// Uncertainty of the displacement (m).
    pub ambiguity: f64,
    /// Worst `Δy_max` (m).
    pub worst_delta: Option<f64>,
    /// A sample collided.
    pub collided: bool,
}

/// A failure the helper reports, kept typed across the pipe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PipeError {
    /// Nothing came in time (a stuck DAQ, a stalled rig).
    Timeout {
        /// What was awaited.
        what: String,
        /// How long (s).
        seconds: f64,
    },
    /// A bad command (limits, length).
    Invalid {
        /// What.
        what: String,
        /// Why.
        detail: String,
    },
    /// The link to the robot failed (gone, malformed messages, refused).
    Transport {
        /// The peer.
        peer: String,
        /// What went wrong.
        detail: String,
    },
}

/// What a helper answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PipeReply {
    /// The session is open.
    Hello(PipeInfo),
    /// One sample of a ramp.
    Sample(PipeState),
    /// The ramp's end.
    Report(PipeReport),
    /// The state after a reset.
    State(PipeState),
    /// The request failed.
    Failed(PipeError),
    /// The robot's e-stop was pressed.
    EStop,
}

impl PipeError {
    /// The core error it stands for.
    pub fn into_error(self) -> Error {
        match self {
            PipeError::Timeout { what, seconds } => Error::Timeout { what, seconds },
            PipeError::Invalid { what, detail } => Error::InvalidInput { what, detail },
            PipeError::Transport { peer, detail } => Error::Transport { peer, detail },
        }
    }

    /// The pipe's form of a core error.
    pub fn of(e: &Error) -> PipeError {
        match e {
            Error::Timeout { what, seconds } => PipeError::Timeout { what: what.clone(), seconds: *seconds },
            Error::InvalidInput { what, detail } => PipeError::Invalid { what: what.clone(), detail: detail.clone() },
            Error::Transport { peer, detail } => PipeError::Transport { peer: peer.clone(), detail: detail.clone() },
            other => PipeError::Transport { peer: "robot".into(), detail: other.to_string() },
        }
    }
}

/// Writes one framed message.
pub fn write_message<T: Serialize>(out: &mut dyn Write, message: &T) -> std::io::Result<()> {
    let bytes = bincode::serialize(message).map_err(std::io::Error::other)?;
    out.write_all(&(bytes.len() as u32).to_le_bytes())?;
    out.write_all(&bytes)?;
    out.flush()
}

/// Reads one framed message; `Ok(None)` at a clean end of input.
pub fn read_message<T: for<'de> Deserialize<'de>>(input: &mut dyn Read) -> std::io::Result<Option<T>> {
    let mut len = [0u8; 4];
    match input.read_exact(&mut len) {
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(None),
        other => other?,
    }
    let len = u32::from_le_bytes(len) as usize;
    if len > MAX_MESSAGE {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("a {len}-byte message")));
    }
    let mut bytes = vec![0u8; len];
    input.read_exact(&mut bytes)?;
    bincode::deserialize(&bytes).map(Some).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Finds helper `name`: beside the running executable, then on `PATH`.
pub fn find_helper(name: &str) -> Result<PathBuf> {
    let beside = std::env::current_exe().ok().and_then(|exe| exe.parent().map(|d| d.join(name)));
    let on_path = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).map(|d| d.join(name)).collect::<Vec<_>>())
        .unwrap_or_default();
    beside.into_iter().chain(on_path).find(|p| p.is_file()).ok_or_else(|| {
        Error::unsupported(
            name,
            "robots of this kind: the helper is neither beside this executable nor on PATH (build it with `cargo build -p inchworm-rig`)",
        )
    })
}

/// How long a [`PipeRobot`] waits for its helper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipeTimeouts {
    /// For `Hello` (the helper connects to its robot meanwhile).
    pub hello: Duration,
    /// Between two replies of a ramp or for a reset.
    pub reply: Duration,
}

impl Default for PipeTimeouts {
    /// 20 s to connect, 10 s per reply (the helper's own timeouts are shorter, so its typed
    /// error arrives first).
    fn default() -> Self {
        PipeTimeouts { hello: Duration::from_secs(20), reply: Duration::from_secs(10) }
    }
}

/// Forwards a helper's e-stop presses to an [`EStop`] (see [`PipeRobot::estop_relay`]).
#[derive(Clone, Debug, Default)]
pub struct EStopRelay(Arc<Mutex<Option<EStop>>>);

impl EStopRelay {
    /// Presses `estop` whenever the helper reports its robot's e-stop.
    pub fn connect(&self, estop: EStop) {
        *self.0.lock().unwrap_or_else(|p| p.into_inner()) = Some(estop);
    }
}

/// A robot behind a helper process (see the [module documentation](self)).
pub struct PipeRobot {
    child: Child,
    input: Option<ChildStdin>,
    replies: Receiver<std::io::Result<PipeReply>>,
    estop: Arc<Mutex<Option<EStop>>>,
    info: PlantInfo,
    period_s: f64,
    state: PipeState,
    profile: MeasuredProfile,
    timeouts: PipeTimeouts,
}

fn profile_of(name: &str, s: &PipeState, length: f64) -> Result<MeasuredProfile> {
    MeasuredProfile::new(s.points.clone(), length).map_err(|e| Error::transport(name, format!("its frame: {e}")))
}

fn zone(code: u8) -> FrictionZone {
    match code {
        0 => FrictionZone::BackFilm,
        1 => FrictionZone::Body,
        _ => FrictionZone::FrontFilm,
    }
}

impl PipeRobot {
    /// Starts `helper` with `args` and opens the session.
    pub fn spawn(helper: &Path, args: &[String], timeouts: PipeTimeouts) -> Result<PipeRobot> {
        let name = helper.display().to_string();
        let mut child = Command::new(helper)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| Error::io(&name, "start the robot helper", e))?;
        let (Some(input), Some(mut output)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(Error::transport(&name, "its pipes could not be opened"));
        };
        let (tx, replies) = mpsc::channel();
        let estop: Arc<Mutex<Option<EStop>>> = Arc::default();
        let pressed = estop.clone();
        std::thread::spawn(move || loop {
            match read_message::<PipeReply>(&mut output) {
                Ok(Some(PipeReply::EStop)) => {
                    if let Some(e) = pressed.lock().unwrap_or_else(|p| p.into_inner()).as_ref() {
                        e.press();
                    }
                }
                Ok(Some(reply)) => {
                    if tx.send(Ok(reply)).is_err() {
                        break;
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    let _ = tx.send(Err(e));
                    break;
                }
            }
        });
        let placeholder = PlantInfo {
            name: name.clone(),
            actuators: 0,
            limits: VoltageLimits { min: 0.0, max: 0.0 },
            length: 1.0,
            thickness: 0.0,
            measured: true,
            snapshots: false,
            slew_limit: None,
        };
        let flat = MeasuredProfile::new(vec![(0.0, 0.0), (1.0, 0.0)], 1.0)?;
        let state = PipeState {
            phase: 0,
            fraction: 1.0,
            voltages: Vec::new(),
            back_x: 0.0,
            front_x: 0.0,
            clearance: None,
            points: Vec::new(),
            now_s: 0.0,
            frame_s: 0.0,
        };
        let mut robot = PipeRobot {
            child,
            input: Some(input),
            replies,
            estop,
            info: placeholder,
            period_s: 0.05,
            state,
            profile: flat,
            timeouts,
        };
        robot.hello()?;
        Ok(robot)
    }

    fn hello(&mut self) -> Result<()> {
        self.send(&PipeRequest::Hello { version: PIPE_VERSION })?;
        let info = match self.receive(self.timeouts.hello, "the helper's hello")? {
            PipeReply::Hello(info) => info,
            other => return Err(self.unexpected("hello", &other)),
        };
        if info.version != PIPE_VERSION {
            return Err(Error::transport(
                &self.info.name,
                format!("speaks pipe protocol {}, this build {PIPE_VERSION}", info.version),
            ));
        }
        self.info = PlantInfo {
            name: info.name.clone(),
            actuators: info.actuators,
            limits: VoltageLimits { min: info.limits_v[0], max: info.limits_v[1] },
            length: info.length,
            thickness: info.thickness,
            measured: true,
            snapshots: false,
            slew_limit: info.slew_limit,
        };
        self.period_s = info.period_s;
        self.set_state(info.state)
    }

    /// Where the helper's e-stop presses go: connect it to the interlock's [`EStop`] once
    /// the robot sits behind one.
    pub fn estop_relay(&self) -> EStopRelay {
        EStopRelay(self.estop.clone())
    }

    fn send(&mut self, request: &PipeRequest) -> Result<()> {
        let name = &self.info.name;
        let input = self.input.as_mut().ok_or_else(|| Error::transport(name, "the helper's input is closed"))?;
        write_message(input, request)
            .map_err(|e| Error::transport(name, format!("the helper does not take requests ({e}): has it exited?")))
    }

    fn receive(&mut self, wait: Duration, awaited: &str) -> Result<PipeReply> {
        match self.replies.recv_timeout(wait) {
            Ok(Ok(reply)) => Ok(reply),
            Ok(Err(e)) => Err(Error::transport(&self.info.name, format!("garbled reply from the helper: {e}"))),
            Err(RecvTimeoutError::Timeout) => {
                Err(Error::Timeout { what: format!("{awaited} (robot helper)"), seconds: wait.as_secs_f64() })
            }
            Err(RecvTimeoutError::Disconnected) => {
                let status = self.child.try_wait().ok().flatten().map_or("still running".into(), |s| s.to_string());
                Err(Error::transport(
                    &self.info.name,
                    format!("the helper closed its output ({status}) while we waited for {awaited}"),
                ))
            }
        }
    }

    fn unexpected(&self, what: &str, reply: &PipeReply) -> Error {
        Error::transport(&self.info.name, format!("answered {what} with {reply:?}"))
    }

    fn set_state(&mut self, state: PipeState) -> Result<()> {
        if state.voltages.len() != self.info.actuators {
            return Err(Error::transport(&self.info.name, format!("sent {} voltages", state.voltages.len())));
        }
        self.profile = profile_of(&self.info.name, &state, self.info.length)?;
        self.state = state;
        Ok(())
    }
}

impl Plant for PipeRobot {
    fn info(&self) -> PlantInfo {
        self.info.clone()
    }

    fn voltages(&self) -> &[f64] {
        &self.state.voltages
    }

    fn back_x(&self) -> f64 {
        self.state.back_x
    }

    fn front_x(&self) -> f64 {
        self.state.front_x
    }

    fn profile(&self) -> &dyn Profile {
        &self.profile
    }

    fn clock(&self) -> Option<Clock> {
        Some(Clock { now_s: self.state.now_s, frame_s: Some(self.state.frame_s), period_s: self.period_s })
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        check_command(&self.info, ramp.target)?;
        let roof = ramp.roof.filter(|(r, _)| !r.is_open()).map(|(r, l)| PipeRoof {
            vertices: r.vertices().to_vec(),
            margin: l.margin,
            collision_constant: l.collision_constant,
        });
        self.send(&PipeRequest::Ramp {
            target: ramp.target.to_vec(),
            phase: ramp.phase as u32,
            samples: ramp.samples.map(|n| n.min(u32::MAX as usize) as u32),
            roof,
        })?;
        loop {
            match self.receive(self.timeouts.reply, "a sample of the ramp")? {
                PipeReply::Sample(s) => {
                    self.set_state(s)?;
                    let s = &self.state;
                    let clearance = s.clearance.map(|c| Clearance {
                        delta_max: c[0],
                        x_at: c[1],
                        collided: c[2] != 0.0,
                        loss: c[3],
                    });
                    on_sample(&Sample {
                        phase: s.phase as usize,
                        fraction: s.fraction,
                        voltages: &s.voltages,
                        back_x: s.back_x,
                        front_x: s.front_x,
                        clearance,
                        profile: &self.profile,
                        time_s: Some(s.now_s),
                    });
                }
                PipeReply::Report(r) => {
                    return Ok(PhaseReport {
                        back: r.back,
                        front: r.front,
                        anchors: r.anchors.iter().map(|&z| zone(z)).collect(),
                        ambiguous: r.ambiguous,
                        ambiguity: r.ambiguity,
                        worst_delta: r.worst_delta,
                        collided: r.collided,
                        // A rig's camera measures the profile, not a model's slope.
                        ..PhaseReport::default()
                    });
                }
                PipeReply::Failed(e) => return Err(e.into_error()),
                other => return Err(self.unexpected("a ramp", &other)),
            }
        }
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        crate::error::finite("robot reset back_x", back_x)?;
        self.send(&PipeRequest::Reset { back_x })?;
        match self.receive(self.timeouts.reply, "the reset")? {
            PipeReply::State(s) => self.set_state(s),
            PipeReply::Failed(e) => Err(e.into_error()),
            other => Err(self.unexpected("a reset", &other)),
        }
    }
}

impl Drop for PipeRobot {
    fn drop(&mut self) {
        // Closing its input ends the helper; one that has not stopped within a second is killed.
        drop(self.input.take());
        for _ in 0..100 {
            if matches!(self.child.try_wait(), Ok(Some(_))) {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
