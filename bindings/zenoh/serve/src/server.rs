//! The server: one Zenoh session with a queryable over `inchworm/v1/<id>/**`, a liveliness
//! token, and a liveliness subscriber on the clients' tokens. The queryable's callback
//! decodes, checks ownership and gives the request to the group's mailbox, which runs a cheap
//! step of an idle group at once and queues everything else for the group's thread (see
//! [`crate::mailbox`]); `make` goes to the control thread; malformed requests are answered at
//! once with a typed error. The control thread makes groups and reaps those of vanished or
//! idle clients.

use crate::catalog;
use crate::config::{Limits, LimitsExt, ServerConfig};
use crate::errors::wire_error;
use crate::group::{answer, CloseReason, Group, GroupShared, Job};
use crate::mailbox::{lock, Mailbox, Schedule};
use inchworm::rl::{AutoresetMode, EnvConfig, TaskKind, VecEnv};
use inchworm_wire::{
    decode_request, BoxSpec, ErrorCode, GroupInfo, Kind, Reply, Request, ServerSpec, WireError, WireResult,
};
use inchworm_zenoh::{keys, RemoteError, RemoteResult, Side};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::query::{Query, Queryable};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

/// How often the control thread looks for groups to reap.
const REAP_PERIOD: Duration = Duration::from_millis(250);

/// A group as the server holds it.
struct Entry {
    shared: Arc<GroupShared>,
    mailbox: Arc<Mailbox>,
    thread: JoinHandle<()>,
}

/// What the control thread is asked to do.
enum Control {
    Make(Box<Job>),
    Stop,
}

/// State shared by the callbacks, the control thread and [`Server`].
struct Inner {
    session: Session,
    server_id: String,
    limits: Limits,
    spec: ServerSpec,
    groups: Mutex<HashMap<u64, Entry>>,
    alive_clients: Mutex<HashSet<u64>>,
    /// Clients whose token disappeared, and when: reaped after the reconnect grace unless
    /// the token came back (a TLS link can drop and be re-established at once; see
    /// [`Inner::on_liveliness`]).
    departed: Mutex<HashMap<u64, Instant>>,
    /// Threads of removed groups, joined when they finish.
    retired: Mutex<Vec<JoinHandle<()>>>,
    shutting_down: AtomicBool,
    control: Sender<Control>,
}

impl Inner {
    fn on_query(&self, query: Query) {
        let arrived = Instant::now();
        // Decoded in place (a contiguous payload is borrowed, not copied).
        let decoded = match query.payload() {
            Some(payload) => decode_request(&payload.to_bytes(), self.limits.max_frame_bytes),
            None => decode_request(&[], self.limits.max_frame_bytes),
        };
        let (header, request) = match decoded {
            Ok(decoded) => decoded,
            Err(rejected) => return answer(&query, &rejected.header, Err(rejected.error)),
        };
        if self.shutting_down.load(Ordering::SeqCst) {
            let e = WireError::general(ErrorCode::ShuttingDown, "the server is shutting down");
            return answer(&query, &header, Err(e));
        }
        let key = query.key_expr().as_str().to_string();
        let Some((kind, group)) = keys::parse_request_key(&self.server_id, &key) else {
            let e = WireError::new(ErrorCode::BadKind, "key", format!("{key} is not an operation of this server"));
            return answer(&query, &header, Err(e));
        };
        if kind != request.kind() {
            let e = WireError::new(
                ErrorCode::BadKind,
                "header.kind",
                format!("the key asks for {}, the header for {}", kind.name(), request.kind().name()),
            );
            return answer(&query, &header, Err(e));
        }
        if let Some(g) = group.filter(|&g| g != header.group_id) {
            let e = WireError::new(
                ErrorCode::InvalidArgument,
                "header.group_id",
                format!("is {}, the key names group {g}", header.group_id),
            );
            return answer(&query, &header, Err(e));
        }
        let job = Job { query, header, request, arrived };
        match kind {
            Kind::Spec => answer(&job.query, &job.header, Ok(Reply::Spec(Box::new(self.spec.clone())))),
            Kind::Make => {
                if let Err(mpsc::SendError(Control::Make(job))) = self.control.send(Control::Make(Box::new(job))) {
                    answer(&job.query, &job.header, Err(WireError::general(ErrorCode::ShuttingDown, "stopping")));
                }
            }
            Kind::Close => {
                let result = self.mailbox_of(job.header.group_id, job.header.client_id).map(|_| {
                    self.remove(job.header.group_id, CloseReason::Closed);
                    Reply::Closed
                });
                answer(&job.query, &job.header, result);
            }
            _ => self.dispatch(job),
        }
    }

    /// The mailbox of `group`, which must exist and belong to `client`.
    fn mailbox_of(&self, group: u64, client: u64) -> WireResult<Arc<Mailbox>> {
        let groups = lock(&self.groups);
        let entry = groups.get(&group).ok_or_else(|| self.unknown_group(group))?;
        if entry.shared.owner != client {
            return Err(WireError::new(
                ErrorCode::NotOwner,
                "header.group_id",
                format!("group {group} belongs to another client"),
            ));
        }
        Ok(entry.mailbox.clone())
    }

    fn unknown_group(&self, group: u64) -> WireError {
        WireError::new(
            ErrorCode::UnknownGroup,
            "header.group_id",
            format!(
                "server {} has no group {group} (never made, closed, reaped, or the server restarted): make a new one",
                self.server_id
            ),
        )
    }

    /// Gives a group operation to its group's mailbox (which runs or queues it).
    fn dispatch(&self, job: Job) {
        match self.mailbox_of(job.header.group_id, job.header.client_id) {
            Ok(mailbox) => mailbox.submit(job),
            Err(e) => answer(&job.query, &job.header, Err(e)),
        }
    }

    /// Removes a group; its thread answers what is queued with `reason`'s error and ends.
    fn remove(&self, group: u64, reason: CloseReason) {
        let entry = lock(&self.groups).remove(&group);
        if let Some(Entry { shared, mailbox, thread }) = entry {
            shared.close(reason);
            mailbox.close();
            tracing::info!(group, owner = format!("{:016x}", shared.owner), ?reason, "group removed");
            lock(&self.retired).push(thread);
        }
    }

    /// A client's token appeared or disappeared. A disappearance is not yet a death: Zenoh
    /// drops a link on a transport error (zenoh-link-tls 1.10 sometimes fails a live TLS
    /// link with "TX task failed: handshake not complete" while other clients handshake)
    /// and re-establishes it within milliseconds, the token with it. So the client is
    /// only marked departed; [`reap`] closes its groups if it stays away for the
    /// reconnect grace.
    fn on_liveliness(&self, sample: &Sample) {
        let Some(client) = keys::client_of_token(sample.key_expr().as_str()) else { return };
        match sample.kind() {
            SampleKind::Put => {
                lock(&self.alive_clients).insert(client);
                if lock(&self.departed).remove(&client).is_some() {
                    tracing::info!(client = format!("{client:016x}"), "client back within the reconnect grace");
                }
            }
            SampleKind::Delete => {
                lock(&self.alive_clients).remove(&client);
                lock(&self.departed).entry(client).or_insert_with(Instant::now);
                tracing::debug!(client = format!("{client:016x}"), "client token gone");
            }
        }
    }
}

/// Makes the group a `make` request asks for.
fn make(inner: &Inner, job: &Job) -> WireResult<Reply> {
    let Request::Make(m) = &job.request else {
        return Err(WireError::new(ErrorCode::BadKind, "header.kind", "not a make request"));
    };
    let owner = job.header.client_id;
    if owner == 0 {
        return Err(WireError::new(ErrorCode::InvalidArgument, "header.client_id", "must not be 0"));
    }
    if job.header.num_envs != m.num_envs {
        return Err(WireError::new(ErrorCode::BadShape, "header.num_envs", "differs from the request's num_envs"));
    }
    let n = m.num_envs as usize;
    check_limits(inner, owner, n)?;
    let kind =
        TaskKind::from_name(&m.task).map_err(|e| WireError { code: ErrorCode::UnknownTask, ..wire_error(&e) })?;
    let text =
        catalog::options_text(&m.options).map_err(|d| WireError::new(ErrorCode::InvalidArgument, "options", d))?;
    let config = EnvConfig::from_json(&text).map_err(|e| wire_error(&e))?;
    config.check_applies_to(kind).map_err(|e| wire_error(&e))?;
    let mode = AutoresetMode::from_name(&m.autoreset_mode).map_err(|e| wire_error(&e))?;
    let venv = VecEnv::new(kind, &config, n, mode, m.max_episode_steps, None).map_err(|e| wire_error(&e))?;
    let space = venv.envs()[0].observation_space();
    let layout = venv.envs()[0].task().observation_layout().to_json();
    let observation_layout = serde_json::from_str(&layout).unwrap_or_default();
    let mut groups = lock(&inner.groups);
    let mut id = inchworm_zenoh::client::random_id();
    while groups.contains_key(&id) {
        id = inchworm_zenoh::client::random_id();
    }
    let info = GroupInfo {
        group_id: id,
        task: kind.name().to_string(),
        num_envs: m.num_envs,
        observation_space: BoxSpec { low: space.low.clone(), high: space.high.clone(), labels: space.labels.clone() },
        observation_layout,
        action_space: catalog::action_box(venv.action_len()),
        autoreset_mode: m.autoreset_mode.clone(),
        max_episode_steps: m.max_episode_steps,
        render_fps: catalog::RENDER_FPS,
    };
    let group = Group::new(venv, info.clone(), m.seed);
    let shared = Arc::new(GroupShared::new(id, owner, n));
    let mailbox = Arc::new(Mailbox::new(group, shared.clone(), schedule(&inner.limits)));
    let served = mailbox.clone();
    let thread = std::thread::Builder::new()
        .name(format!("group-{id:x}"))
        .spawn(move || served.serve())
        .map_err(|e| WireError::general(ErrorCode::Internal, format!("cannot start the group's thread: {e}")))?;
    groups.insert(id, Entry { shared, mailbox, thread });
    tracing::info!(group = id, owner = format!("{owner:016x}"), task = kind.name(), num_envs = n, "group made");
    Ok(Reply::Made(Box::new(info)))
}

/// How the mailboxes of groups schedule under `limits`.
fn schedule(limits: &Limits) -> Schedule {
    Schedule {
        capacity: limits.queue_per_group,
        request_timeout: limits.request_timeout(),
        inline_budget: limits.inline_budget(),
    }
}

fn check_limits(inner: &Inner, owner: u64, n: usize) -> WireResult<()> {
    let l = &inner.limits;
    if n == 0 || n > l.max_envs_per_group {
        return Err(WireError::new(
            ErrorCode::LimitExceeded,
            "num_envs",
            format!("{n} is not in 1..={}", l.max_envs_per_group),
        ));
    }
    let groups = lock(&inner.groups);
    let owned = groups.values().filter(|e| e.shared.owner == owner).count();
    if owned >= l.max_groups_per_client {
        return Err(WireError::new(
            ErrorCode::LimitExceeded,
            "groups",
            format!("this client already holds {owned} groups (the limit)"),
        ));
    }
    let total: usize = groups.values().map(|e| e.shared.num_envs).sum();
    if total + n > l.max_envs_per_server {
        return Err(WireError::new(
            ErrorCode::LimitExceeded,
            "num_envs",
            format!("{n} more environments would exceed the server's {} ({total} in use)", l.max_envs_per_server),
        ));
    }
    Ok(())
}

/// True if `client`'s liveliness token exists now (asked of the network: the subscriber may
/// have missed its appearance); remembers a client found alive.
fn confirm_alive(inner: &Inner, client: u64) -> bool {
    let replies = inner.session.liveliness().get(keys::client_token(client)).timeout(Duration::from_secs(2)).wait();
    let found = replies.is_ok_and(|r| r.iter().any(|reply| reply.result().is_ok()));
    if found {
        lock(&inner.alive_clients).insert(client);
    }
    found
}

/// Clients whose token has been gone for the reconnect grace and has not come back (asked
/// of the network once more): they are gone.
fn gone_for_good(inner: &Inner) -> Vec<u64> {
    let grace = inner.limits.reconnect_grace();
    let due: Vec<u64> =
        lock(&inner.departed).iter().filter(|(_, since)| since.elapsed() >= grace).map(|(c, _)| *c).collect();
    due.into_iter()
        .filter(|&client| {
            let back = confirm_alive(inner, client);
            lock(&inner.departed).remove(&client);
            !back
        })
        .collect()
}

/// Closes groups whose owner is gone (its token away past the reconnect grace, or never
/// seen within the owner grace) or that sat idle too long, and joins the threads of removed
/// groups that have finished.
fn reap(inner: &Inner) {
    for client in gone_for_good(inner) {
        let owned: Vec<u64> =
            lock(&inner.groups).values().filter(|e| e.shared.owner == client).map(|e| e.shared.id).collect();
        if !owned.is_empty() {
            tracing::info!(client = format!("{client:016x}"), groups = owned.len(), "client gone: reaping its groups");
        }
        owned.into_iter().for_each(|g| inner.remove(g, CloseReason::OwnerGone));
    }
    // Owners never seen (a client that died before the server heard of it); a departed one
    // waits for its reconnect grace above.
    let unseen: HashSet<u64> = {
        let alive = lock(&inner.alive_clients);
        let departed = lock(&inner.departed);
        let groups = lock(&inner.groups);
        let grace = inner.limits.owner_grace();
        groups
            .values()
            .filter(|e| e.shared.created.elapsed() > grace)
            .map(|e| e.shared.owner)
            .filter(|o| !alive.contains(o) && !departed.contains_key(o))
            .collect()
    };
    for client in unseen {
        confirm_alive(inner, client);
    }
    let mut spared = lock(&inner.alive_clients).clone();
    spared.extend(lock(&inner.departed).keys());
    let alive = spared;
    let doomed: Vec<(u64, CloseReason)> = lock(&inner.groups)
        .values()
        .filter_map(|e| {
            let s = &e.shared;
            if s.close_reason() == CloseReason::Failed {
                Some((s.id, CloseReason::Failed))
            } else if !alive.contains(&s.owner) && s.created.elapsed() > inner.limits.owner_grace() {
                Some((s.id, CloseReason::OwnerGone))
            } else if s.idle_for() > inner.limits.idle_timeout() {
                Some((s.id, CloseReason::Idle))
            } else {
                None
            }
        })
        .collect();
    for (id, reason) in doomed {
        inner.remove(id, reason);
    }
    let mut retired = lock(&inner.retired);
    let (done, running): (Vec<_>, Vec<_>) = retired.drain(..).partition(|t| t.is_finished());
    *retired = running;
    drop(retired);
    done.into_iter().for_each(|t| drop(t.join()));
}

fn control_loop(inner: Arc<Inner>, rx: Receiver<Control>) {
    let mut next_reap = Instant::now() + REAP_PERIOD;
    loop {
        match rx.recv_timeout(next_reap.saturating_duration_since(Instant::now())) {
            Ok(Control::Make(job)) => {
                let result = make(&inner, &job);
                answer(&job.query, &job.header, result);
            }
            Ok(Control::Stop) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        if Instant::now() >= next_reap {
            reap(&inner);
            next_reap = Instant::now() + REAP_PERIOD;
        }
    }
    // Makes that arrived while stopping.
    for c in rx.try_iter() {
        if let Control::Make(job) = c {
            answer(
                &job.query,
                &job.header,
                Err(WireError::general(ErrorCode::ShuttingDown, "the server is shutting down")),
            );
        }
    }
}

/// A running server.
pub struct Server {
    inner: Arc<Inner>,
    session: Session,
    queryable: Queryable<()>,
    subscriber: Subscriber<()>,
    token: LivelinessToken,
    control: JoinHandle<()>,
    endpoints: Vec<String>,
}

impl Server {
    /// Opens the session and starts serving.
    pub fn start(config: &ServerConfig) -> RemoteResult<Server> {
        config.check()?;
        let server_id = config.resolved_id()?;
        let spec = catalog::server_spec(&server_id, &config.limits).map_err(|e| RemoteError::config("spec", e))?;
        let endpoints = config.network.listen_endpoints(Side::Server);
        let shown =
            if endpoints.is_empty() { config.network.connect_endpoints(Side::Server) } else { endpoints.clone() };
        let fail = |what: &str, e: zenoh::Error| RemoteError::transport(shown.join(", "), format!("{what}: {e}"));
        let session = zenoh::open(config.network.zenoh_config(Side::Server)?)
            .wait()
            .map_err(|e| fail("cannot open the session", e))?;
        let (control, control_rx) = mpsc::channel();
        let inner = Arc::new(Inner {
            session: session.clone(),
            server_id: server_id.clone(),
            limits: config.limits.clone(),
            spec,
            groups: Mutex::new(HashMap::new()),
            alive_clients: Mutex::new(HashSet::new()),
            departed: Mutex::new(HashMap::new()),
            retired: Mutex::new(Vec::new()),
            shutting_down: AtomicBool::new(false),
            control,
        });
        let on_token = inner.clone();
        let subscriber = session
            .liveliness()
            .declare_subscriber(keys::all_client_tokens())
            .history(true)
            .callback(move |sample| on_token.on_liveliness(&sample))
            .wait()
            .map_err(|e| fail("cannot subscribe to the clients' liveliness", e))?;
        let on_query = inner.clone();
        let queryable = session
            .declare_queryable(keys::server_queryable(&server_id))
            .complete(true)
            .callback(move |query| on_query.on_query(query))
            .wait()
            .map_err(|e| fail("cannot declare the queryable", e))?;
        let token = session
            .liveliness()
            .declare_token(keys::server_token(&server_id))
            .wait()
            .map_err(|e| fail("cannot declare the liveliness token", e))?;
        let control_inner = inner.clone();
        let control = std::thread::Builder::new()
            .name("control".into())
            .spawn(move || control_loop(control_inner, control_rx))
            .map_err(|e| RemoteError::config("threads", format!("cannot start the control thread: {e}")))?;
        tracing::info!(server = %server_id, endpoints = ?shown, "serving");
        Ok(Server { inner, session, queryable, subscriber, token, control, endpoints: shown })
    }

    /// The server's id.
    pub fn id(&self) -> &str {
        &self.inner.server_id
    }

    /// The endpoints it listens on (or, with none, those it connects to).
    pub fn endpoints(&self) -> &[String] {
        &self.endpoints
    }

    /// Number of open groups.
    pub fn group_count(&self) -> usize {
        lock(&self.inner.groups).len()
    }

    /// Stops: new requests get a shutting-down error, queued ones too, running ones finish;
    /// then the groups are closed and the session with them.
    pub fn shutdown(self) {
        let inner = &self.inner;
        inner.shutting_down.store(true, Ordering::SeqCst);
        let ids: Vec<u64> = lock(&inner.groups).keys().copied().collect();
        tracing::info!(groups = ids.len(), "shutting down");
        ids.into_iter().for_each(|g| inner.remove(g, CloseReason::Shutdown));
        let _ = inner.control.send(Control::Stop);
        let _ = self.control.join();
        for t in lock(&inner.retired).drain(..) {
            let _ = t.join();
        }
        let _ = self.token.undeclare().wait();
        let _ = self.queryable.undeclare().wait();
        let _ = self.subscriber.undeclare().wait();
        let _ = self.session.close().wait();
        tracing::info!("stopped");
    }
}
