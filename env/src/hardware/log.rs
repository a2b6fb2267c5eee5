//! The session log: every command, frame, ramp, intervention and fault of a session, written
//! to an MCAP file as it happens ([`SessionLog`], [`Logged`]), and read back ([`read_log`]).
//!
//! **Format.** MCAP, unchunked and uncompressed, so that each record is complete in the file
//! the moment it is written. Every channel carries JSON messages (`message_encoding` `json`,
//! a `jsonschema` schema), readable by Foxglove, the `mcap` CLI and Python's `mcap` without
//! this project's code. Topics (see the record types for the fields; lengths in mm, times in
//! s since the session started, voltages in V):
//!
//! | topic | record | when |
//! |---|---|---|
//! | `/inchworm/session` | [`SessionRecord`] | the session starts, the robot is reset |
//! | `/inchworm/ramp` | [`RampRecord`] | a ramp is sent to the robot |
//! | `/inchworm/cmd` | [`CommandRecord`] (`voltages`, `t_s`) | every sample's command |
//! | `/inchworm/frame` | [`FrameRecord`] | every sample's frame (the robot's measured view) |
//! | `/inchworm/intervention` | [`Intervention`] | an interlock acts |
//! | `/inchworm/fault` | [`FaultRecord`] | the robot fails |
//!
//! **What is flushed when.** Each record is handed to the operating system (`write(2)`, via
//! the MCAP writer's flush) before the call that logs it returns: a process killed at any
//! moment, even by SIGKILL, leaves every record it had logged readable; at most the record
//! being written is cut short, and the reader stops at it. `fsync` runs when the log is
//! closed (and at [`SessionLog::sync`]), so a power cut may lose what the OS had not yet put
//! on disk. A log that was not closed has no summary section; [`read_log`] reads it linearly.

use super::interlock::Intervention;
use crate::effects::EffectStack;
use crate::error::{Error, Result};
use crate::plant::{Clock, Plant, PlantInfo, PlantState, Profile, Ramp, Sample};
use crate::sim::crawl::PhaseReport;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The session: what robot, and when it was reset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionRecord {
    /// Seconds since the session started.
    pub t_s: f64,
    /// `"start"` or `"reset"`.
    pub event: String,
    /// The robot's name.
    pub robot: String,
    /// Actuators.
    pub actuators: usize,
    /// Arc length (mm).
    pub length_mm: f64,
    /// Thickness (mm).
    pub thickness_mm: f64,
    /// Command limits (V).
    pub limits_v: [f64; 2],
    /// World x of the back end (mm) after a reset.
    pub back_x_mm: f64,
}

/// A ramp sent to the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RampRecord {
    /// Seconds since the session started.
    pub t_s: f64,
    /// The phase index within the gait cycle.
    pub phase: usize,
    /// The target voltages (V).
    pub target: Vec<f64>,
    /// Samples asked for (`None`: the robot's default).
    pub samples: Option<usize>,
}

/// One sample's command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandRecord {
    /// When it was applied (s).
    pub t_s: f64,
    /// The five (or n) voltages (V).
    pub voltages: Vec<f64>,
    /// Phase index.
    pub phase: usize,
    /// Fraction of the ramp reached.
    pub fraction: f64,
}

/// One sample's frame: what the robot saw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// When it was taken (s).
    pub t_s: f64,
    /// World x of the back end (mm).
    pub back_x_mm: f64,
    /// World x of the front end (mm).
    pub front_x_mm: f64,
    /// The underside, body frame: `[x_mm, y_mm]` from the back end to the front end.
    pub points_mm: Vec<[f64; 2]>,
    /// `Δy_max` against the roof's safety line (mm; positive = collision), if under a roof.
    pub delta_max_mm: Option<f64>,
}

/// A failure of the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultRecord {
    /// Seconds since the session started.
    pub t_s: f64,
    /// What failed.
    pub detail: String,
}

/// One record read back.
#[derive(Clone, Debug, PartialEq)]
pub enum LogRecord {
    /// `/inchworm/session`.
    Session(SessionRecord),
    /// `/inchworm/ramp`.
    Ramp(RampRecord),
    /// `/inchworm/cmd`.
    Command(CommandRecord),
    /// `/inchworm/frame`.
    Frame(FrameRecord),
    /// `/inchworm/intervention`.
    Intervention(Intervention),
    /// `/inchworm/fault`.
    Fault(FaultRecord),
}

/// The topics, in channel order.
const TOPICS: [&str; 6] = [
    "/inchworm/session",
    "/inchworm/ramp",
    "/inchworm/cmd",
    "/inchworm/frame",
    "/inchworm/intervention",
    "/inchworm/fault",
];

/// Points per logged frame.
const FRAME_POINTS: usize = 41;

struct Writer {
    path: PathBuf,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    channels: Vec<u16>,
    sequence: u32,
    /// The first write error: the log refuses everything after it.
    failed: Option<String>,
}

/// An open session log, shared by the [`Logged`] plant and the interlocks' observer
/// (clone it; every clone writes to the same file, in order).
#[derive(Clone)]
pub struct SessionLog(Arc<Mutex<Writer>>);

impl SessionLog {
    /// Creates (truncates) the log at `path`.
    pub fn create(path: &Path) -> Result<SessionLog> {
        let file = File::create(path).map_err(|e| Error::io(path.display(), "create the session log", e))?;
        let fail = |e: mcap::McapError| Error::file(path.display(), format!("cannot write the MCAP log: {e}"));
        let mut mcap = mcap::WriteOptions::new()
            .use_chunks(false)
            .compression(None)
            .profile("")
            .library(format!("inchworm {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(fail)?;
        let mut channels = Vec::new();
        for topic in TOPICS {
            let schema = format!(r#"{{"type":"object","title":"{topic}"}}"#);
            let schema_id = mcap.add_schema(topic, "jsonschema", schema.as_bytes()).map_err(fail)?;
            channels.push(mcap.add_channel(schema_id, topic, "json", &BTreeMap::new()).map_err(fail)?);
        }
        mcap.flush().map_err(fail)?;
        Ok(SessionLog(Arc::new(Mutex::new(Writer {
            path: path.to_path_buf(),
            mcap: Some(mcap),
            channels,
            sequence: 0,
            failed: None,
        }))))
    }

    /// Appends `record` on `topic` (an index of [`TOPICS`]) and flushes it to the OS.
    fn append(&self, topic: usize, t_s: f64, record: &impl Serialize) -> Result<()> {
        let mut w = self.0.lock().map_err(|_| Error::file("session log", "a writer panicked"))?;
        if let Some(f) = &w.failed {
            return Err(Error::file(w.path.display(), format!("the log failed earlier: {f}")));
        }
        let data = serde_json::to_vec(record).map_err(|e| Error::invalid("log record", e))?;
        let header = mcap::records::MessageHeader {
            channel_id: w.channels[topic],
            sequence: w.sequence,
            log_time: (t_s.max(0.0) * 1e9) as u64,
            publish_time: (t_s.max(0.0) * 1e9) as u64,
        };
        let Some(mcap) = w.mcap.as_mut() else {
            return Err(Error::file(w.path.display(), "the log is closed"));
        };
        let result = mcap.write_to_known_channel(&header, &data).and_then(|()| mcap.flush());
        match result {
            Ok(()) => {
                w.sequence += 1;
                Ok(())
            }
            Err(e) => {
                w.failed = Some(e.to_string());
                Err(Error::file(w.path.display(), format!("cannot append to the log: {e}")))
            }
        }
    }

    /// Records written so far (each acknowledged: on its way to disk).
    pub fn records(&self) -> u64 {
        self.0.lock().map_or(0, |w| w.sequence as u64)
    }

    /// Logs an intervention of the interlocks.
    pub fn intervention(&self, intervention: &Intervention) -> Result<()> {
        self.append(4, intervention.t_s, intervention)
    }

    /// An interlock observer writing into this log (a failed write is reported by the next
    /// call of the [`Logged`] plant, which refuses to go on).
    pub fn observer(&self) -> super::interlock::InterventionObserver {
        let log = self.clone();
        Box::new(move |i| {
            if let Err(e) = log.intervention(i) {
                tracing::error!(target: "inchworm::hardware", "lost an intervention record: {e}");
            }
        })
    }

    /// Puts everything written on disk (`fsync`).
    pub fn sync(&self) -> Result<()> {
        let mut w = self.0.lock().map_err(|_| Error::file("session log", "a writer panicked"))?;
        let path = w.path.clone();
        if let Some(mcap) = w.mcap.as_mut() {
            mcap.flush().map_err(|e| Error::file(path.display(), format!("cannot flush: {e}")))?;
        }
        File::open(&path).and_then(|f| f.sync_all()).map_err(|e| Error::io(path.display(), "sync the log", e))
    }

    /// Writes the summary section and closes the file (later appends fail).
    pub fn close(&self) -> Result<()> {
        let mut w = self.0.lock().map_err(|_| Error::file("session log", "a writer panicked"))?;
        let path = w.path.clone();
        if let Some(mut mcap) = w.mcap.take() {
            mcap.finish().map_err(|e| Error::file(path.display(), format!("cannot finish the log: {e}")))?;
            drop(mcap);
        }
        File::open(&path).and_then(|f| f.sync_all()).map_err(|e| Error::io(path.display(), "sync the log", e))
    }
}

/// A plant whose every ramp, command, frame and failure goes to a [`SessionLog`].
pub struct Logged<P: Plant> {
    inner: P,
    log: SessionLog,
    /// Samples so far (the clock of a plant without one: `period_s` each).
    samples: u64,
    period_s: f64,
}

impl<P: Plant> Logged<P> {
    /// `inner`, logging into `log`; writes the session's start record.
    pub fn new(inner: P, log: SessionLog) -> Result<Logged<P>> {
        let logged = Logged { inner, log, samples: 0, period_s: 0.05 };
        logged.log_session("start")?;
        Ok(logged)
    }

    /// The log.
    pub fn log(&self) -> &SessionLog {
        &self.log
    }

    /// The plant behind the log.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    fn now_s(&self) -> f64 {
        self.inner.clock().map_or(self.samples as f64 * self.period_s, |c| c.now_s)
    }

    fn log_session(&self, event: &str) -> Result<()> {
        let info: PlantInfo = self.inner.info();
        let record = SessionRecord {
            t_s: self.now_s(),
            event: event.into(),
            robot: info.name,
            actuators: info.actuators,
            length_mm: 1e3 * info.length,
            thickness_mm: 1e3 * info.thickness,
            limits_v: [info.limits.min, info.limits.max],
            back_x_mm: 1e3 * self.inner.back_x(),
        };
        self.log.append(0, record.t_s, &record)
    }
}

/// The command and frame records of one sample at `t_s`.
fn sample_records(s: &Sample<'_>, t_s: f64) -> (CommandRecord, FrameRecord) {
    let command = CommandRecord { t_s, voltages: s.voltages.to_vec(), phase: s.phase, fraction: s.fraction };
    let points_mm = s.profile.polyline(0.0, FRAME_POINTS).into_iter().map(|(x, y)| [1e3 * x, 1e3 * y]).collect();
    let frame = FrameRecord {
        t_s,
        back_x_mm: 1e3 * s.back_x,
        front_x_mm: 1e3 * s.front_x,
        points_mm,
        delta_max_mm: s.clearance.map(|c| 1e3 * c.delta_max).filter(|d| d.is_finite()),
    };
    (command, frame)
}

impl<P: Plant> Plant for Logged<P> {
    fn info(&self) -> PlantInfo {
        self.inner.info()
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
        let t0 = self.now_s();
        let record = RampRecord { t_s: t0, phase: ramp.phase, target: ramp.target.to_vec(), samples: ramp.samples };
        self.log.append(1, t0, &record)?;
        let (log, period) = (self.log.clone(), self.period_s);
        let mut samples = self.samples;
        let mut failure = None;
        let result = self.inner.ramp(ramp, &mut |s| {
            samples += 1;
            let t = s.time_s.unwrap_or(samples as f64 * period);
            let (command, frame) = sample_records(s, t);
            if failure.is_none() {
                failure = log.append(2, t, &command).and_then(|()| log.append(3, t, &frame)).err();
            }
            on_sample(s)
        });
        self.samples = samples;
        if let Err(e) = &result {
            let t = self.now_s();
            self.log.append(5, t, &FaultRecord { t_s: t, detail: e.to_string() })?;
        }
        match failure {
            Some(e) => Err(e),
            None => result,
        }
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        self.inner.reset(back_x)?;
        self.log_session("reset")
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

/// Every record of the log at `path` that was written completely, in order. A log cut
/// short (a killed process) reads up to its last complete record; `truncated` says so.
pub fn read_log(path: &Path) -> Result<ReadLog> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path.display(), "read the session log", e))?;
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let stream = mcap::MessageStream::new_with_options(&bytes, options)
        .map_err(|e| Error::file(path.display(), format!("is not an MCAP file: {e}")))?;
    let mut out = ReadLog { records: Vec::new(), sequences: Vec::new(), truncated: false };
    for message in stream {
        let message = match message {
            Ok(m) => m,
            Err(_) => {
                out.truncated = true;
                break;
            }
        };
        let Some(topic) = TOPICS.iter().position(|t| *t == message.channel.topic) else { continue };
        let bad = |e: serde_json::Error| {
            Error::file(path.display(), format!("record {} on {}: {e}", message.sequence, TOPICS[topic]))
        };
        let data = &message.data;
        let record = match topic {
            0 => LogRecord::Session(serde_json::from_slice(data).map_err(bad)?),
            1 => LogRecord::Ramp(serde_json::from_slice(data).map_err(bad)?),
            2 => LogRecord::Command(serde_json::from_slice(data).map_err(bad)?),
            3 => LogRecord::Frame(serde_json::from_slice(data).map_err(bad)?),
            4 => LogRecord::Intervention(serde_json::from_slice(data).map_err(bad)?),
            _ => LogRecord::Fault(serde_json::from_slice(data).map_err(bad)?),
        };
        out.records.push(record);
        out.sequences.push(message.sequence);
    }
    Ok(out)
}

/// A session log read back.
#[derive(Clone, Debug, Default)]
pub struct ReadLog {
    /// The records, in the order written.
    pub records: Vec<LogRecord>,
    /// Each record's sequence number (0, 1, 2, … for a log without gaps).
    pub sequences: Vec<u32>,
    /// True if the file ends inside a record or without the MCAP end (not closed).
    pub truncated: bool,
}
