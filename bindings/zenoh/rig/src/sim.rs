//! The simulated rig: the core's twin ([`SimulatedRobot`]) behind the rig protocol, what
//! `inchworm-rig-sim` runs. It speaks exactly what a real rig would: it takes commands on
//! `…/cmd`, acknowledges them, publishes one frame per ramp sample on `…/vision`, a report on
//! `…/done`, heartbeats, and answers `info`, `frame` and `reset` queries.
//!
//! A stuck DAQ (the twin's `stuck_after`) does what a real one does: it stops acknowledging.
//! Zenoh callbacks only decode and queue; the twin runs on its own thread.
//!
//! It stops safely on its own when its controller goes ([`crate::controller`]): it ramps to
//! 0 V at its slew limit, publishes a fault naming the cause on `…/fault` and refuses commands
//! (with that fault) until a `reset` starts a new session, from any controller.

use crate::controller::{sender_of_key, ControllerWatch, StopCause};
use crate::keys::{check_rig_id, rig_key};
use crate::protocol::{
    decode_command, decode_reset, encode_frame, encode_message, encode_query_error, Heartbeat, RampDone, RigCommand,
    RigInfo, RigMessage, VisionFrame,
};
use inchworm::hardware::{InterlockSettings, SimulatedRobot};
use inchworm::plant::{Plant, Ramp, Sample};
use inchworm::sim::{PhaseReport, Roof, RoofLoss};
use inchworm_wire::frame::{salvage_header, FLAG_REPLY};
use inchworm_wire::{ErrorCode, WireError, PROTOCOL_VERSION};
use inchworm_zenoh::{NetworkSettings, RemoteError, RemoteResult, Side};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::query::{Query, Queryable};
use zenoh::sample::SampleKind;
use zenoh::{Session, Wait};

/// How often the heartbeat is published.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(100);

/// How often the rig checks on its controller.
const WATCH_PERIOD: Duration = Duration::from_millis(10);

/// Points per published frame.
const FRAME_POINTS: usize = 64;

/// The twin and what the rig has published of it.
struct World {
    twin: SimulatedRobot,
    /// The newest frame published.
    frame: VisionFrame,
    last_done: u64,
    faulted: bool,
    /// Why the rig stopped on its own (commands are refused until a reset).
    stopped: Option<WireError>,
}

/// What the callbacks, the twin's thread and the heartbeat share.
struct Shared {
    id: String,
    info: RigInfo,
    world: Mutex<World>,
    ack: Publisher<'static>,
    vision: Publisher<'static>,
    done: Publisher<'static>,
    fault: Publisher<'static>,
    watch: ControllerWatch,
    stop: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The protocol's error for a core error.
pub fn wire_error_of(e: &inchworm::Error) -> WireError {
    let code = match e {
        inchworm::Error::InvalidInput { .. } => ErrorCode::InvalidArgument,
        inchworm::Error::Timeout { .. } => ErrorCode::Timeout,
        inchworm::Error::Unsupported { .. } => ErrorCode::Unsupported,
        _ => ErrorCode::Internal,
    };
    WireError::general(code, e.to_string())
}

/// The frame of the twin's newest camera view (after a reset: nothing commanded).
fn current_frame(twin: &SimulatedRobot, number: u64) -> VisionFrame {
    let f = twin.frame();
    let clock = twin.clock();
    VisionFrame {
        number,
        command: 0,
        capture_s: f.t_s,
        rig_now_s: clock.map_or(f.t_s, |c| c.now_s),
        back_x: f.back_x,
        front_x: f.front_x(),
        points: f.profile.points().to_vec(),
        voltages: twin.voltages().to_vec(),
        fraction: 1.0,
        phase: 0,
        clearance: None,
    }
}

/// The frame of one ramp sample.
fn sample_frame(s: &Sample<'_>, number: u64, command: u64) -> VisionFrame {
    let t = s.time_s.unwrap_or(0.0);
    VisionFrame {
        number,
        command,
        capture_s: t,
        rig_now_s: t,
        back_x: s.back_x,
        front_x: s.front_x,
        points: s.profile.polyline(0.0, FRAME_POINTS),
        voltages: s.voltages.to_vec(),
        fraction: s.fraction,
        phase: s.phase as u32,
        clearance: s.clearance.map(|c| [c.delta_max, c.x_at, if c.collided { 1.0 } else { 0.0 }, c.loss]),
    }
}

fn done_of(seq: u64, r: &PhaseReport) -> RampDone {
    RampDone {
        seq,
        back: r.back,
        front: r.front,
        worst_delta: r.worst_delta,
        collided: r.collided,
        ambiguous: r.ambiguous,
        ambiguity: r.ambiguity,
        anchors: r.anchors.iter().map(|&z| crate::protocol::zone_code(z)).collect(),
    }
}

impl Shared {
    fn publish(&self, publisher: &Publisher<'static>, bytes: Vec<u8>) {
        if let Err(e) = publisher.put(bytes).wait() {
            tracing::warn!(rig = %self.id, key = %publisher.key_expr(), "cannot publish: {e}");
        }
    }

    /// Runs `ramp` on the twin: the frames of its samples (numbered on from the newest, the
    /// last one with the twin's clock after the ramp) and its result.
    fn ramp_twin(world: &mut World, ramp: Ramp<'_>, command: u64) -> (Vec<VisionFrame>, inchworm::Result<PhaseReport>) {
        let mut frames = Vec::new();
        let mut number = world.frame.number;
        let result = world.twin.ramp(ramp, &mut |s| {
            number += 1;
            frames.push(sample_frame(s, number, command));
        });
        // The last frame carries the twin's clock after the ramp (the newest frame's capture
        // time differs from the sample time under latency or dropped frames).
        if let (Some(last), Some(clock)) = (frames.last_mut(), world.twin.clock()) {
            last.rig_now_s = clock.now_s;
            last.capture_s = clock.frame_s.unwrap_or(clock.now_s);
        }
        (frames, result)
    }

    /// Publishes `frames` on `…/vision`; the last becomes the newest frame.
    fn publish_frames(&self, world: &mut World, mut frames: Vec<VisionFrame>) {
        for f in &frames {
            self.publish(&self.vision, encode_message(&RigMessage::Frame(f.clone())));
        }
        if let Some(f) = frames.pop() {
            world.frame = f;
        }
    }

    /// Runs one command on the twin and publishes what happened. A stuck DAQ publishes
    /// nothing: its commands are simply not acknowledged.
    fn run(&self, c: RigCommand) {
        let mut world = lock(&self.world);
        if let Some(stopped) = &world.stopped {
            let detail = format!("the rig stopped on its own ({}); reset it to drive it again", stopped.message);
            let error = WireError::new(stopped.code, stopped.field.clone().unwrap_or_default(), detail);
            return self.publish(&self.ack, encode_message(&RigMessage::Ack { seq: c.seq, result: Err(error) }));
        }
        let roof = match &c.roof {
            None => None,
            Some(g) => match (Roof::new("rig", g.vertices.clone()), RoofLoss::new(g.margin, g.collision_constant)) {
                (Ok(roof), Ok(loss)) => Some((roof, loss)),
                (Err(e), _) | (_, Err(e)) => {
                    let error = WireError::new(ErrorCode::InvalidArgument, "command.roof", e.to_string());
                    return self
                        .publish(&self.ack, encode_message(&RigMessage::Ack { seq: c.seq, result: Err(error) }));
                }
            },
        };
        let ramp = Ramp {
            target: &c.target,
            phase: c.phase as usize,
            samples: c.samples.map(|n| n as usize),
            roof: roof.as_ref().map(|(r, l)| (r, l)),
        };
        let (frames, result) = Self::ramp_twin(&mut world, ramp, c.seq);
        if let Err(inchworm::Error::Timeout { .. }) = &result {
            if frames.is_empty() {
                tracing::warn!(rig = %self.id, seq = c.seq, "the DAQ is stuck: command not acknowledged");
                return;
            }
        }
        if let (Err(e @ inchworm::Error::InvalidInput { .. }), true) = (&result, frames.is_empty()) {
            let error = WireError::new(ErrorCode::InvalidArgument, "command.target", e.to_string());
            return self.publish(&self.ack, encode_message(&RigMessage::Ack { seq: c.seq, result: Err(error) }));
        }
        self.publish(&self.ack, encode_message(&RigMessage::Ack { seq: c.seq, result: Ok(()) }));
        self.publish_frames(&mut world, frames);
        let done = match result {
            Ok(report) => {
                world.last_done = c.seq;
                RigMessage::Done { seq: c.seq, result: Ok(done_of(c.seq, &report)) }
            }
            Err(e) => {
                world.faulted = true;
                tracing::warn!(rig = %self.id, seq = c.seq, "ramp failed: {e}");
                RigMessage::Done { seq: c.seq, result: Err(wire_error_of(&e)) }
            }
        };
        self.publish(&self.done, encode_message(&done));
    }

    /// Ramps the twin to 0 V at the slew limit (the converters', else the interlocks'
    /// default), latches the stop and publishes the fault naming `cause`.
    fn safe_stop(&self, cause: StopCause) {
        let mut world = lock(&self.world);
        self.watch.released();
        if world.stopped.is_some() || world.twin.voltages().iter().all(|&v| v == 0.0) {
            return;
        }
        let slew = InterlockSettings::default().slew_v_per_s.min(self.info.slew_limit_v_per_s.unwrap_or(f64::INFINITY));
        let period = 1.0 / self.info.frame_rate_hz;
        let widest = world.twin.voltages().iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let samples = ((widest / (slew * period)) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let zeros = vec![0.0; world.twin.voltages().len()];
        let started = world.twin.clock().map(|c| c.now_s);
        let ramp = Ramp { target: &zeros, phase: 0, samples: Some(samples), roof: None };
        let (frames, result) = Self::ramp_twin(&mut world, ramp, 0);
        self.publish_frames(&mut world, frames);
        let rig_time = started.zip(world.twin.clock()).map_or(f64::NAN, |(t0, c)| c.now_s - t0);
        let detail = match result {
            Ok(_) => format!(
                "{cause}: the rig ramped from {widest:.0} V to 0 V at {slew:.0} V/s in {samples} samples ({rig_time:.2} s of its clock)"
            ),
            Err(e) => format!("{cause}: the ramp to 0 V failed: {e}"),
        };
        tracing::warn!(rig = %self.id, "safe stop: {detail}");
        let error = WireError::new(ErrorCode::Timeout, cause.field(), detail);
        world.faulted = true;
        world.stopped = Some(error.clone());
        self.publish(&self.fault, encode_message(&RigMessage::Fault(error)));
    }

    fn on_command(&self, payload: &[u8], queue: &Sender<RigCommand>) {
        match decode_command(payload) {
            Ok(c) => {
                self.watch.command(c.sender);
                let _ = queue.send(c);
            }
            Err(error) => {
                let seq = salvage_header(payload).request_id;
                tracing::warn!(rig = %self.id, seq, "malformed command: {error}");
                self.publish(&self.ack, encode_message(&RigMessage::Ack { seq, result: Err(error) }));
            }
        }
    }

    fn on_query(&self, query: &Query) {
        let topic = query.key_expr().as_str().rsplit('/').next().unwrap_or_default().to_string();
        let payload = query.payload().map(|p| p.to_bytes().into_owned()).unwrap_or_default();
        let reply = match topic.as_str() {
            "info" => {
                serde_json::to_vec(&self.info).map_err(|e| WireError::general(ErrorCode::Internal, e.to_string()))
            }
            "frame" => Ok(encode_frame(&lock(&self.world).frame, FLAG_REPLY)),
            "reset" => self.reset(&payload),
            other => Err(WireError::new(ErrorCode::BadKind, "key", format!("'{other}' is not a query of the rig"))),
        };
        let key = query.key_expr().clone();
        let sent = match reply {
            Ok(bytes) => query.reply(key, bytes).wait(),
            Err(e) => query.reply(key, encode_query_error(&e)).wait(),
        };
        if let Err(e) = sent {
            tracing::warn!(rig = %self.id, "cannot reply to {topic}: {e}");
        }
    }

    fn reset(&self, payload: &[u8]) -> Result<Vec<u8>, WireError> {
        let back_x = decode_reset(payload)?;
        let mut world = lock(&self.world);
        world
            .twin
            .reset(back_x)
            .map_err(|e| WireError::new(ErrorCode::InvalidArgument, "reset.back_x", e.to_string()))?;
        world.faulted = false;
        world.stopped = None;
        self.watch.released();
        let number = world.frame.number + 1;
        world.frame = current_frame(&world.twin, number);
        Ok(encode_frame(&world.frame, FLAG_REPLY))
    }

    fn heartbeat(&self, count: u64) -> Vec<u8> {
        let world = lock(&self.world);
        let clock = world.twin.clock();
        encode_message(&RigMessage::Heartbeat(Heartbeat {
            count,
            now_s: clock.map_or(0.0, |c| c.now_s),
            frame_s: world.frame.capture_s,
            last_done: world.last_done,
            faulted: world.faulted,
        }))
    }
}

/// A running simulated rig.
pub struct RigSim {
    shared: Arc<Shared>,
    session: Session,
    token: LivelinessToken,
    subscribers: Vec<Subscriber<()>>,
    queryables: Vec<Queryable<()>>,
    threads: Vec<JoinHandle<()>>,
    endpoints: Vec<String>,
}

fn twin_thread(shared: Arc<Shared>, queue: Receiver<RigCommand>) {
    while let Ok(c) = queue.recv() {
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        shared.run(c);
        let driven = lock(&shared.world).twin.voltages().iter().any(|&v| v != 0.0);
        shared.watch.ramp_ended(driven);
    }
}

/// Stops the rig safely when its controller goes (see [`crate::controller`]).
fn watch_thread(shared: Arc<Shared>) {
    while !shared.stop.load(Ordering::SeqCst) {
        if let Some(cause) = shared.watch.check() {
            shared.safe_stop(cause);
        }
        std::thread::sleep(WATCH_PERIOD);
    }
}

fn heartbeat_thread(shared: Arc<Shared>, publisher: Publisher<'static>) {
    let mut count = 0;
    while !shared.stop.load(Ordering::SeqCst) {
        count += 1;
        if let Err(e) = publisher.put(shared.heartbeat(count)).wait() {
            tracing::warn!(rig = %shared.id, "cannot publish the heartbeat: {e}");
        }
        std::thread::sleep(HEARTBEAT_PERIOD);
    }
}

/// The rig's command and liveliness subscribers and its queryables.
type Inputs = (Vec<Subscriber<()>>, Vec<Queryable<()>>);

/// What rig `id` serving `twin` reports of itself.
fn rig_info(id: &str, twin: &SimulatedRobot, default_samples: u32) -> RigInfo {
    let plant = twin.info();
    let period = twin.clock().map_or(0.05, |c| c.period_s);
    RigInfo {
        protocol: PROTOCOL_VERSION,
        software: format!("inchworm-rig-sim {}", env!("CARGO_PKG_VERSION")),
        id: id.to_string(),
        actuators: plant.actuators,
        limits_v: [plant.limits.min, plant.limits.max],
        length_m: plant.length,
        thickness_m: plant.thickness,
        frame_rate_hz: 1.0 / period,
        default_samples,
        slew_limit_v_per_s: plant.slew_limit,
    }
}

/// The rig's inputs: the command subscriber (queueing commands for the twin thread), the
/// watch on its controllers' liveliness tokens, and the `info`, `frame` and `reset`
/// queryables. An error names what could not be declared.
fn declare_inputs(
    session: &Session,
    id: &str,
    shared: &Arc<Shared>,
    queue: Sender<RigCommand>,
) -> Result<Inputs, (&'static str, zenoh::Error)> {
    let on_cmd = shared.clone();
    let commands = session
        .declare_subscriber(rig_key(id, "cmd"))
        .callback(move |s| on_cmd.on_command(&s.payload().to_bytes(), &queue))
        .wait()
        .map_err(|e| ("cannot subscribe to the commands", e))?;
    let on_token = shared.clone();
    let controllers = session
        .liveliness()
        .declare_subscriber(rig_key(id, "controller/*"))
        .callback(move |s| {
            if let (SampleKind::Delete, Some(sender)) = (s.kind(), sender_of_key(s.key_expr().as_str())) {
                on_token.watch.token_gone(sender);
            }
        })
        .wait()
        .map_err(|e| ("cannot watch the controllers' liveliness", e))?;
    let mut queryables = Vec::new();
    for topic in ["info", "frame", "reset"] {
        let on_query = shared.clone();
        let q = session
            .declare_queryable(rig_key(id, topic))
            .complete(true)
            .callback(move |query| on_query.on_query(&query))
            .wait()
            .map_err(|e| ("cannot declare a queryable", e))?;
        queryables.push(q);
    }
    Ok((vec![commands, controllers], queryables))
}

impl RigSim {
    /// Serves `twin` as rig `id` with `network` (listening, like a server), stopping safely
    /// when its controller goes or is silent for `controller_timeout` after a ramp.
    pub fn start(
        id: &str,
        network: &NetworkSettings,
        twin: SimulatedRobot,
        default_samples: u32,
        controller_timeout: Duration,
    ) -> RemoteResult<RigSim> {
        check_rig_id(id)?;
        let endpoints = network.listen_endpoints(Side::Server);
        let fail = |what: &str, e: zenoh::Error| RemoteError::transport(endpoints.join(", "), format!("{what}: {e}"));
        let session =
            zenoh::open(network.zenoh_config(Side::Server)?).wait().map_err(|e| fail("cannot open the session", e))?;
        let info = rig_info(id, &twin, default_samples);
        let publisher = |topic: &str| {
            session.declare_publisher(rig_key(id, topic)).wait().map_err(|e| fail("cannot declare a publisher", e))
        };
        let frame = current_frame(&twin, 0);
        let shared = Arc::new(Shared {
            id: id.to_string(),
            info,
            world: Mutex::new(World { twin, frame, last_done: 0, faulted: false, stopped: None }),
            ack: publisher("ack")?,
            vision: publisher("vision")?,
            done: publisher("done")?,
            fault: publisher("fault")?,
            watch: ControllerWatch::new(controller_timeout),
            stop: AtomicBool::new(false),
        });
        let (queue, commands) = mpsc::channel();
        let (subscribers, queryables) = declare_inputs(&session, id, &shared, queue).map_err(|(w, e)| fail(w, e))?;
        let heartbeat = publisher("heartbeat")?;
        let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(name.into())
                .spawn(f)
                .map_err(|e| RemoteError::config("threads", format!("cannot start the {name} thread: {e}")))
        };
        let (s1, s2, s3) = (shared.clone(), shared.clone(), shared.clone());
        let threads = vec![
            spawn("twin", Box::new(move || twin_thread(s1, commands)))?,
            spawn("heartbeat", Box::new(move || heartbeat_thread(s2, heartbeat)))?,
            spawn("controller-watch", Box::new(move || watch_thread(s3)))?,
        ];
        let token = session
            .liveliness()
            .declare_token(rig_key(id, "alive"))
            .wait()
            .map_err(|e| fail("cannot declare the liveliness token", e))?;
        tracing::info!(rig = id, endpoints = ?endpoints, "rig serving");
        Ok(RigSim { shared, session, token, subscribers, queryables, threads, endpoints })
    }

    /// The endpoints it listens on.
    pub fn endpoints(&self) -> &[String] {
        &self.endpoints
    }

    /// Publishes a fault (a lab bridge would on a DAQ error).
    pub fn publish_fault(&self, error: &WireError) {
        self.shared.publish(&self.shared.fault, encode_message(&RigMessage::Fault(error.clone())));
    }

    /// Stops: no more commands, the token and the session closed.
    pub fn shutdown(self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        let _ = self.token.undeclare().wait();
        for s in self.subscribers {
            let _ = s.undeclare().wait();
        }
        for q in self.queryables {
            let _ = q.undeclare().wait();
        }
        // The twin's thread ends when its queue closes (the subscriber's callback goes with
        // the session).
        let _ = self.session.close().wait();
        for t in self.threads {
            let _ = t.join();
        }
    }
}
