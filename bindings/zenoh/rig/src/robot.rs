//! [`ZenohRobot`]: a rig reached over Zenoh, as a [`Plant`] of the core, so the core's
//! interlocks, log and tasks drive it like the in-process twin.
//!
//! A ramp is one command on `…/cmd`; the rig acknowledges it (within `ack_timeout`, or the
//! robot reports a stuck DAQ), then sends one frame per sample on `…/vision` (each within
//! `frame_timeout` of the last, or the robot reports the rig stalled) and a report on
//! `…/done`. The rig's liveliness token going away ends any wait at once with an error naming
//! the rig. While connected it holds a liveliness token on
//! [`crate::controller::controller_key`], so the rig ramps to 0 V on its own when this
//! process dies or its link drops. Errors reach the core as [`inchworm::Error`]: the interlock then latches its
//! fault and ramps to 0 V (which fails in turn if the rig is gone) and the replay stops.

use crate::keys::{check_rig_id, rig_key};
use crate::protocol::{
    decode_frame, decode_message, encode_command, encode_reset, RigCommand, RigInfo, RigMessage, RoofGeometry,
    VisionFrame,
};
use inchworm::hardware::EStop;
use inchworm::plant::{check_command, Clock, MeasuredProfile, Plant, PlantInfo, Profile, Ramp, Sample};
use inchworm::robot::VoltageLimits;
use inchworm::sim::{Clearance, PhaseReport};
use inchworm::{Error, Result};
use inchworm_wire::{WireError, PROTOCOL_VERSION};
use inchworm_zenoh::{NetworkSettings, Side};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// How a [`ZenohRobot`] connects and how long it waits.
#[derive(Clone, Debug)]
pub struct RobotOptions {
    /// Network settings (default: connect to `tcp/127.0.0.1:7447`).
    pub network: NetworkSettings,
    /// Longest wait for the rig to appear and answer `info` (s).
    pub connect_timeout: Duration,
    /// Longest wait for a command's acknowledgement: beyond it the DAQ counts as stuck.
    pub ack_timeout: Duration,
    /// Longest wait between two frames of a ramp: beyond it the rig counts as stalled.
    pub frame_timeout: Duration,
}

impl RobotOptions {
    /// The defaults, connecting to `endpoint`: 10 s to connect, 3 s for an acknowledgement,
    /// 2 s between frames.
    pub fn endpoint(endpoint: &str) -> RobotOptions {
        let network = NetworkSettings { connect: Some(vec![endpoint.to_string()]), ..NetworkSettings::default() };
        RobotOptions {
            network,
            connect_timeout: Duration::from_secs(10),
            ack_timeout: Duration::from_secs(3),
            frame_timeout: Duration::from_secs(2),
        }
    }
}

/// What the subscribers hand to the robot.
enum Inbound {
    Message(RigMessage),
    Garbled { key: String, error: WireError },
    RigGone,
}

/// A rig over Zenoh (see the [module documentation](self)).
pub struct ZenohRobot {
    id: String,
    session: Session,
    rig: RigInfo,
    info: PlantInfo,
    options: RobotOptions,
    commands: Publisher<'static>,
    inbox: Receiver<Inbound>,
    _subscribers: Vec<Subscriber<()>>,
    /// Says to the rig that its controller lives (see [`crate::controller`]).
    _token: LivelinessToken,
    frame: VisionFrame,
    profile: MeasuredProfile,
    sender: u64,
    next_seq: u64,
    gone: bool,
}

fn transport(id: &str, detail: impl std::fmt::Display) -> Error {
    Error::transport(format!("rig {id}"), detail)
}

fn rig_error(id: &str, what: &str, e: &WireError) -> Error {
    Error::transport(format!("rig {id}"), format!("{what}: {e}"))
}

/// Subscribes to the rig's message topics and its liveliness, forwarding everything (and
/// whatever does not decode, named by its key) to `tx`.
fn subscribe_to_rig(session: &Session, id: &str, tx: mpsc::Sender<Inbound>) -> Result<Vec<Subscriber<()>>> {
    let mut subscribers = Vec::new();
    for topic in ["ack", "vision", "done", "heartbeat", "fault"] {
        let (tx, key) = (tx.clone(), rig_key(id, topic));
        let s = session
            .declare_subscriber(key.clone())
            .callback(move |sample| {
                let inbound = match decode_message(&sample.payload().to_bytes()) {
                    Ok(m) => Inbound::Message(m),
                    Err(error) => Inbound::Garbled { key: key.clone(), error },
                };
                let _ = tx.send(inbound);
            })
            .wait()
            .map_err(|e| transport(id, format!("cannot subscribe to {topic}: {e}")))?;
        subscribers.push(s);
    }
    let alive = session
        .liveliness()
        .declare_subscriber(rig_key(id, "alive"))
        .callback(move |s| {
            if s.kind() == SampleKind::Delete {
                let _ = tx.send(Inbound::RigGone);
            }
        })
        .wait()
        .map_err(|e| transport(id, format!("cannot watch the rig's liveliness: {e}")))?;
    subscribers.push(alive);
    Ok(subscribers)
}

/// The rig's capabilities, checked to speak this build's protocol.
fn read_rig_info(session: &Session, id: &str, timeout: Duration) -> Result<RigInfo> {
    let rig: RigInfo = serde_json::from_slice(&query(session, id, "info", None, timeout)?)
        .map_err(|e| transport(id, format!("its info is not the protocol's: {e}")))?;
    if rig.protocol != PROTOCOL_VERSION {
        return Err(transport(
            id,
            format!("speaks rig protocol {}, this build {PROTOCOL_VERSION} ({})", rig.protocol, rig.software),
        ));
    }
    Ok(rig)
}

/// The plant description of rig `id` from its capabilities.
fn plant_info(id: &str, rig: &RigInfo) -> PlantInfo {
    PlantInfo {
        name: format!("zenoh:{id}"),
        actuators: rig.actuators,
        limits: VoltageLimits { min: rig.limits_v[0], max: rig.limits_v[1] },
        length: rig.length_m,
        thickness: rig.thickness_m,
        measured: true,
        snapshots: false,
        slew_limit: rig.slew_limit_v_per_s,
    }
}

impl ZenohRobot {
    /// Connects to rig `id`: waits for its liveliness token, reads its capabilities and its
    /// newest frame. Errors: no such rig within the connect timeout, another protocol version.
    pub fn connect(id: &str, options: RobotOptions) -> Result<ZenohRobot> {
        check_rig_id(id).map_err(|e| Error::invalid("rig id", e))?;
        let config = options.network.zenoh_config(Side::Client).map_err(|e| Error::invalid("rig network", e))?;
        let session = zenoh::open(config).wait().map_err(|e| transport(id, format!("cannot open a session: {e}")))?;
        let (tx, inbox) = mpsc::channel();
        let subscribers = subscribe_to_rig(&session, id, tx)?;
        wait_for_token(&session, id, options.connect_timeout)?;
        let rig = read_rig_info(&session, id, options.connect_timeout)?;
        let frame = decode_frame(&query(&session, id, "frame", None, options.connect_timeout)?)
            .map_err(|e| rig_error(id, "its frame", &e))?;
        let commands = session
            .declare_publisher(rig_key(id, "cmd"))
            .wait()
            .map_err(|e| transport(id, format!("cannot declare the command publisher: {e}")))?;
        let info = plant_info(id, &rig);
        let profile = profile_of(id, &frame, info.length)?;
        let sender = inchworm_zenoh::client::random_id();
        let token = session
            .liveliness()
            .declare_token(crate::controller::controller_key(id, sender))
            .wait()
            .map_err(|e| transport(id, format!("cannot declare the controller's liveliness token: {e}")))?;
        Ok(ZenohRobot {
            id: id.to_string(),
            session,
            rig,
            info,
            options,
            commands,
            inbox,
            _subscribers: subscribers,
            _token: token,
            frame,
            profile,
            sender,
            next_seq: 1,
            gone: false,
        })
    }

    /// What the rig reported of itself.
    pub fn rig_info(&self) -> &RigInfo {
        &self.rig
    }

    /// The newest frame received.
    pub fn frame(&self) -> &VisionFrame {
        &self.frame
    }

    /// Presses `estop` when anything is published on the rig's `…/estop` key (a button
    /// node, a supervisor). The subscription lives as long as the robot.
    pub fn watch_estop(&mut self, estop: EStop) -> Result<()> {
        let s = self
            .session
            .declare_subscriber(rig_key(&self.id, "estop"))
            .callback(move |_| estop.press())
            .wait()
            .map_err(|e| transport(&self.id, format!("cannot subscribe to the e-stop: {e}")))?;
        self._subscribers.push(s);
        Ok(())
    }

    /// The next message, or an error: the rig gone, a garbled message, or nothing in `wait`.
    fn next(&mut self, wait: Duration, awaited: &str) -> Result<RigMessage> {
        if self.gone {
            return Err(transport(&self.id, "is gone (its liveliness token disappeared)"));
        }
        match self.inbox.recv_timeout(wait) {
            Ok(Inbound::Message(m)) => Ok(m),
            Ok(Inbound::Garbled { key, error }) => {
                Err(transport(&self.id, format!("malformed message on {key}: {error}")))
            }
            Ok(Inbound::RigGone) | Err(RecvTimeoutError::Disconnected) => {
                self.gone = true;
                Err(transport(&self.id, format!("went away (liveliness lost) while waiting for {awaited}")))
            }
            Err(RecvTimeoutError::Timeout) => Err(Error::Timeout {
                what: format!("{awaited} from rig {} (a stuck DAQ, a stalled camera, or the rig unreachable)", self.id),
                seconds: wait.as_secs_f64(),
            }),
        }
    }

    /// Waits for the acknowledgement of command `seq`.
    fn await_ack(&mut self, seq: u64) -> Result<()> {
        let deadline = Instant::now() + self.options.ack_timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let awaited = format!("the acknowledgement of command {seq}");
            match self.next(left, &awaited)? {
                RigMessage::Ack { seq: s, result } if s == seq => {
                    return result.map_err(|e| rig_error(&self.id, &format!("refused command {seq}"), &e))
                }
                RigMessage::Fault(e) => return Err(rig_error(&self.id, "fault", &e)),
                RigMessage::Heartbeat(h) if h.faulted => {
                    return Err(transport(&self.id, "reports a fault (its heartbeat says faulted)"))
                }
                _ => {}
            }
        }
    }

    /// A ramp (what [`Plant::ramp`] does), handing each frame as it arrived with its profile
    /// and clearance to `on_frame` (the pipe helper forwards the exact frames).
    pub fn ramp_frames(
        &mut self,
        ramp: Ramp<'_>,
        on_frame: &mut dyn FnMut(&VisionFrame, &MeasuredProfile, Option<Clearance>),
    ) -> Result<PhaseReport> {
        check_command(&self.info, ramp.target)?;
        let seq = self.next_seq;
        self.next_seq += 1;
        let roof = ramp.roof.filter(|(r, _)| !r.is_open()).map(|(r, l)| RoofGeometry {
            vertices: r.vertices().to_vec(),
            margin: l.margin,
            collision_constant: l.collision_constant,
        });
        let command = RigCommand {
            seq,
            sender: self.sender,
            target: ramp.target.to_vec(),
            samples: ramp.samples.map(|n| n.min(u32::MAX as usize) as u32),
            phase: ramp.phase as u32,
            roof,
        };
        self.commands
            .put(encode_command(&command))
            .wait()
            .map_err(|e| transport(&self.id, format!("cannot send command {seq}: {e}")))?;
        self.await_ack(seq)?;
        loop {
            let awaited = format!("a frame of command {seq}");
            match self.next(self.options.frame_timeout, &awaited)? {
                RigMessage::Frame(f) if f.command == seq => {
                    if f.voltages.len() != self.info.actuators {
                        return Err(transport(
                            &self.id,
                            format!("frame {} has {} voltages", f.number, f.voltages.len()),
                        ));
                    }
                    self.profile = profile_of(&self.id, &f, self.info.length)?;
                    let clearance = self.clearance_of(&f, &ramp);
                    self.frame = f;
                    on_frame(&self.frame, &self.profile, clearance);
                }
                RigMessage::Done { seq: s, result } if s == seq => {
                    let d = result.map_err(|e| rig_error(&self.id, &format!("command {seq} failed"), &e))?;
                    return Ok(PhaseReport {
                        back: d.back,
                        front: d.front,
                        anchors: d.anchors.iter().map(|&z| crate::protocol::zone_of(z)).collect(),
                        ambiguous: d.ambiguous,
                        ambiguity: d.ambiguity,
                        worst_delta: d.worst_delta,
                        collided: d.collided,
                        // A rig's camera measures the profile, not a model's slope.
                        ..PhaseReport::default()
                    });
                }
                RigMessage::Fault(e) => return Err(rig_error(&self.id, "fault", &e)),
                _ => {}
            }
        }
    }

    fn clearance_of(&self, f: &VisionFrame, ramp: &Ramp<'_>) -> Option<Clearance> {
        if let Some(c) = f.clearance {
            return Some(Clearance { delta_max: c[0], x_at: c[1], collided: c[2] != 0.0, loss: c[3] });
        }
        // A rig that does not know the roof: the clearance of the measured top surface.
        let (roof, loss) = ramp.roof?;
        let top: Vec<(f64, f64)> = self
            .profile
            .polyline(f.back_x, 4 * f.points.len())
            .into_iter()
            .map(|(x, y)| (x, y + self.info.thickness))
            .collect();
        Some(loss.evaluate(roof, &top))
    }
}

fn wait_for_token(session: &Session, id: &str, timeout: Duration) -> Result<()> {
    let deadline = Instant::now() + timeout;
    loop {
        let replies = session.liveliness().get(rig_key(id, "alive")).timeout(Duration::from_secs(1)).wait();
        if replies.is_ok_and(|r| r.iter().any(|reply| reply.result().is_ok())) {
            return Ok(());
        }
        if Instant::now() >= deadline {
            return Err(Error::Timeout {
                what: format!("rig {id} to appear (is inchworm-rig-sim or the lab's bridge running and reachable?)"),
                seconds: timeout.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// One query to the rig; the reply's payload.
fn query(session: &Session, id: &str, topic: &str, payload: Option<Vec<u8>>, timeout: Duration) -> Result<Vec<u8>> {
    let mut get = session.get(rig_key(id, topic)).timeout(timeout);
    if let Some(p) = payload {
        get = get.payload(p);
    }
    let replies = get.wait().map_err(|e| transport(id, format!("cannot query {topic}: {e}")))?;
    let reply = replies
        .recv()
        .map_err(|_| Error::Timeout { what: format!("rig {id}'s reply to {topic}"), seconds: timeout.as_secs_f64() })?;
    match reply.result() {
        Ok(sample) => Ok(sample.payload().to_bytes().into_owned()),
        Err(e) => Err(transport(id, format!("{topic} failed: {}", String::from_utf8_lossy(&e.payload().to_bytes())))),
    }
}

fn profile_of(id: &str, f: &VisionFrame, length: f64) -> Result<MeasuredProfile> {
    MeasuredProfile::new(f.points.clone(), length).map_err(|e| transport(id, format!("frame {}: {e}", f.number)))
}

impl Plant for ZenohRobot {
    fn info(&self) -> PlantInfo {
        self.info.clone()
    }

    fn voltages(&self) -> &[f64] {
        &self.frame.voltages
    }

    fn back_x(&self) -> f64 {
        self.frame.back_x
    }

    fn front_x(&self) -> f64 {
        self.frame.front_x
    }

    fn profile(&self) -> &dyn Profile {
        &self.profile
    }

    fn clock(&self) -> Option<Clock> {
        let period_s = 1.0 / self.rig.frame_rate_hz;
        Some(Clock { now_s: self.frame.rig_now_s, frame_s: Some(self.frame.capture_s), period_s })
    }

    fn ramp(&mut self, ramp: Ramp<'_>, on_sample: &mut dyn FnMut(&Sample<'_>)) -> Result<PhaseReport> {
        self.ramp_frames(ramp, &mut |f, profile, clearance| {
            on_sample(&Sample {
                phase: f.phase as usize,
                fraction: f.fraction,
                voltages: &f.voltages,
                back_x: f.back_x,
                front_x: f.front_x,
                clearance,
                profile,
                time_s: Some(f.rig_now_s),
            })
        })
    }

    fn reset(&mut self, back_x: f64) -> Result<()> {
        inchworm::error::finite("rig reset back_x", back_x)?;
        let bytes = query(&self.session, &self.id, "reset", Some(encode_reset(back_x)), self.options.connect_timeout)?;
        let frame = decode_frame(&bytes).map_err(|e| rig_error(&self.id, "reset", &e))?;
        self.profile = profile_of(&self.id, &frame, self.info.length)?;
        self.frame = frame;
        // Messages of the last session are stale now (but the rig's death is not).
        while let Ok(m) = self.inbox.try_recv() {
            self.gone |= matches!(m, Inbound::RigGone);
        }
        Ok(())
    }
}

impl Drop for ZenohRobot {
    fn drop(&mut self) {
        let _ = self.session.close().wait();
    }
}
