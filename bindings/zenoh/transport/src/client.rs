//! The Rust client: a Zenoh session with a liveliness token (so servers reap its groups if
//! it dies), and [`RemoteGroup`], a group of environments on a server driven by one query
//! per batched operation. Every call has a timeout and ends in a reply or a typed error.

use crate::error::{RemoteError, RemoteResult};
use crate::keys;
use crate::settings::{NetworkSettings, Side};
use inchworm_wire::{
    decode_reply, GroupInfo, Header, Kind, MakeRequest, Outcomes, Reply, Request, ServerSpec, StepReply,
    DEFAULT_MAX_FRAME,
};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use zenoh::bytes::Encoding;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::{ConsolidationMode, Querier, QueryTarget};
use zenoh::{Session, Wait};

/// How a client connects and how long it waits.
#[derive(Clone, Debug)]
pub struct ClientOptions {
    /// Network settings (default: connect to `tcp/127.0.0.1:7447`, listen nowhere).
    pub network: NetworkSettings,
    /// Longest wait for any reply.
    pub timeout: Duration,
    /// Longest wait for a server to appear after connecting.
    pub connect_timeout: Duration,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            network: NetworkSettings::default(),
            timeout: Duration::from_secs(10),
            connect_timeout: Duration::from_secs(10),
        }
    }
}

impl ClientOptions {
    /// The defaults, connecting to `endpoint`.
    pub fn endpoint(endpoint: &str) -> ClientOptions {
        let network = NetworkSettings { connect: Some(vec![endpoint.to_string()]), ..NetworkSettings::default() };
        ClientOptions { network, ..ClientOptions::default() }
    }
}

/// What a client shares with its groups.
struct Shared {
    session: Session,
    client_id: u64,
    next_request: AtomicU64,
    timeout: Duration,
}

impl Shared {
    fn request_id(&self) -> u64 {
        self.next_request.fetch_add(1, Ordering::Relaxed)
    }

    fn querier(&self, key: &str, timeout: Duration) -> RemoteResult<Querier<'static>> {
        self.session
            .declare_querier(key.to_string())
            .consolidation(ConsolidationMode::None)
            .target(QueryTarget::BestMatching)
            .timeout(timeout)
            .wait()
            .map_err(|e| RemoteError::transport(key, format!("cannot declare a querier: {e}")))
    }
}

/// Sends `request` through `querier` and waits for the one reply.
fn call(
    querier: &Querier<'_>,
    server: &str,
    header: Header,
    request: &Request,
    timeout: Duration,
) -> RemoteResult<Reply> {
    let key = || querier.key_expr().to_string();
    let kind = request.kind();
    let start = Instant::now();
    let replies = querier
        .get()
        .payload(request.encode(&header))
        .encoding(Encoding::APPLICATION_OCTET_STREAM)
        .wait()
        .map_err(|e| RemoteError::transport(key(), format!("cannot send the query: {e}")))?;
    let reply = match replies.recv() {
        Ok(reply) => reply,
        Err(_) if start.elapsed() + Duration::from_millis(50) >= timeout => {
            return Err(RemoteError::Timeout {
                what: format!("{} reply on {}", kind.name(), key()),
                seconds: timeout.as_secs_f64(),
            })
        }
        Err(_) => {
            return Err(RemoteError::transport(
                key(),
                "no inchworm server answered: it is not running, not reachable, or refused this client",
            ))
        }
    };
    let bytes = match reply.result() {
        Ok(sample) => sample.payload().to_bytes(),
        Err(e) => e.payload().to_bytes(),
    };
    if reply.result().is_err() && bytes.as_ref() == b"Timeout" {
        return Err(RemoteError::Timeout {
            what: format!("{} reply on {}", kind.name(), key()),
            seconds: timeout.as_secs_f64(),
        });
    }
    match decode_reply(&bytes, kind, header.request_id, DEFAULT_MAX_FRAME) {
        Ok(Ok(reply)) => Ok(reply),
        Ok(Err(error)) => Err(RemoteError::Server { server: server.to_string(), error }),
        Err(garbled) => Err(RemoteError::transport(key(), format!("garbled reply: {garbled}"))),
    }
}

/// A connection to inchworm servers.
pub struct Client {
    shared: Arc<Shared>,
    _token: LivelinessToken,
    connect_timeout: Duration,
}

impl Client {
    /// Opens a session with `options` and declares the client's liveliness token.
    pub fn connect(options: &ClientOptions) -> RemoteResult<Client> {
        let config = options.network.zenoh_config(Side::Client)?;
        let peers = options.network.connect_endpoints(Side::Client).join(", ");
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| RemoteError::transport(&peers, format!("cannot open a session: {e}")))?;
        let client_id = random_id();
        let token = session.liveliness().declare_token(keys::client_token(client_id)).wait().map_err(|e| {
            RemoteError::transport(&peers, format!("cannot declare the client's liveliness token: {e}"))
        })?;
        let shared = Arc::new(Shared { session, client_id, next_request: AtomicU64::new(1), timeout: options.timeout });
        Ok(Client { shared, _token: token, connect_timeout: options.connect_timeout })
    }

    /// The client's id (the owner of its groups).
    pub fn id(&self) -> u64 {
        self.shared.client_id
    }

    /// The ids of the servers alive now (by their liveliness tokens), sorted.
    pub fn servers(&self) -> RemoteResult<Vec<String>> {
        let replies = self
            .shared
            .session
            .liveliness()
            .get(keys::all_server_tokens())
            .timeout(self.shared.timeout)
            .wait()
            .map_err(|e| RemoteError::transport("liveliness", e.to_string()))?;
        let mut ids: Vec<String> = replies
            .iter()
            .filter_map(|r| {
                r.result().ok().and_then(|s| keys::server_of_token(s.key_expr().as_str()).map(String::from))
            })
            .collect();
        ids.sort();
        ids.dedup();
        Ok(ids)
    }

    /// Waits (up to the connect timeout) until at least `count` servers are alive; returns them.
    pub fn wait_for_servers(&self, count: usize) -> RemoteResult<Vec<String>> {
        let deadline = Instant::now() + self.connect_timeout;
        loop {
            let ids = self.servers()?;
            if ids.len() >= count.max(1) {
                return Ok(ids);
            }
            if Instant::now() >= deadline {
                return Err(RemoteError::Timeout {
                    what: format!("{} inchworm server(s) (found {}: {ids:?})", count.max(1), ids.len()),
                    seconds: self.connect_timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits (up to the connect timeout) until `server`'s liveliness token is seen. The server
    /// declares its queryables before its token, so a session that sees the token also routes
    /// queries to it: a request sent right after `connect` does not race the declarations.
    pub fn wait_for_server(&self, server: &str) -> RemoteResult<()> {
        keys::check_server_id(server)?;
        let deadline = Instant::now() + self.connect_timeout;
        loop {
            let ids = self.servers()?;
            if ids.iter().any(|id| id == server) {
                return Ok(());
            }
            if Instant::now() >= deadline {
                return Err(RemoteError::Timeout {
                    what: format!("inchworm server {server} (alive: {ids:?})"),
                    seconds: self.connect_timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The one server alive (an error names them if there are several).
    pub fn only_server(&self) -> RemoteResult<String> {
        let ids = self.wait_for_servers(1)?;
        match ids.as_slice() {
            [one] => Ok(one.clone()),
            _ => Err(RemoteError::config("server", format!("several servers are alive ({ids:?}): name one"))),
        }
    }

    /// The spec of `server`.
    pub fn spec(&self, server: &str) -> RemoteResult<ServerSpec> {
        match self.server_call(server, Kind::Spec, &Request::Spec, 0)? {
            Reply::Spec(spec) => Ok(*spec),
            other => Err(unexpected(server, Kind::Spec, &other)),
        }
    }

    /// Makes a group on `server`; the client owns it until it is closed (or the client goes).
    pub fn make(&self, server: &str, request: &MakeRequest) -> RemoteResult<RemoteGroup> {
        let info = match self.server_call(server, Kind::Make, &Request::Make(request.clone()), request.num_envs)? {
            Reply::Made(info) => *info,
            other => return Err(unexpected(server, Kind::Make, &other)),
        };
        RemoteGroup::new(self.shared.clone(), server, info)
    }

    /// One request to `server` itself (spec, make), once its token is seen.
    fn server_call(&self, server: &str, kind: Kind, request: &Request, num_envs: u32) -> RemoteResult<Reply> {
        self.wait_for_server(server)?;
        let querier = self.shared.querier(&keys::server_key(server, kind), self.shared.timeout)?;
        let header = Header::request(kind as u8, self.shared.request_id(), 0, self.shared.client_id, num_envs);
        call(&querier, server, header, request, self.shared.timeout)
    }
}

/// A random 64-bit id (never 0), from the OS's entropy through std's hasher seeds.
pub fn random_id() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u128(std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos()));
    h.write_u32(std::process::id());
    h.finish().max(1)
}

fn unexpected(server: &str, kind: Kind, reply: &Reply) -> RemoteError {
    RemoteError::transport(server, format!("a {} request got an unexpected reply {reply:?}", kind.name()))
}

/// A group of environments on a server, owned by this client.
pub struct RemoteGroup {
    shared: Arc<Shared>,
    server: String,
    info: GroupInfo,
    queriers: Vec<(Kind, Querier<'static>)>,
    closed: bool,
}

impl RemoteGroup {
    fn new(shared: Arc<Shared>, server: &str, info: GroupInfo) -> RemoteResult<RemoteGroup> {
        let ops = [Kind::Reset, Kind::Step, Kind::GetState, Kind::SetState, Kind::Render, Kind::Outcomes, Kind::Close];
        let mut queriers = Vec::with_capacity(ops.len());
        for kind in ops {
            queriers.push((kind, shared.querier(&keys::group_key(server, info.group_id, kind), shared.timeout)?));
        }
        Ok(RemoteGroup { shared, server: server.to_string(), info, queriers, closed: false })
    }

    /// What the server said about the group (spaces, mode, limits).
    pub fn info(&self) -> &GroupInfo {
        &self.info
    }

    /// The server hosting the group.
    pub fn server(&self) -> &str {
        &self.server
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.info.num_envs as usize
    }

    /// Observation length of one environment.
    pub fn obs_len(&self) -> usize {
        self.info.observation_space.low.len()
    }

    /// Action length of one environment.
    pub fn action_len(&self) -> usize {
        self.info.action_space.low.len()
    }

    fn call(&self, request: &Request) -> RemoteResult<Reply> {
        let kind = request.kind();
        let querier = &self.queriers.iter().find(|(k, _)| *k == kind).expect("a querier per group operation").1;
        let header = Header::request(
            kind as u8,
            self.shared.request_id(),
            self.info.group_id,
            self.shared.client_id,
            self.info.num_envs,
        );
        call(querier, &self.server, header, request, self.shared.timeout)
    }

    /// Resets the environments of `mask` (all if None), reseeding those with a seed;
    /// returns every environment's observation (`num_envs × obs_len`).
    pub fn reset(&self, seeds: Option<&[Option<u64>]>, mask: Option<&[bool]>) -> RemoteResult<Vec<f32>> {
        let n = self.num_envs();
        for (what, len) in [("seeds", seeds.map(<[_]>::len)), ("reset_mask", mask.map(<[_]>::len))] {
            if len.is_some_and(|l| l != n) {
                return Err(RemoteError::invalid(
                    what,
                    format!("has {} entries for {n} environments", len.unwrap_or(0)),
                ));
            }
        }
        let request = Request::Reset { seeds: seeds.map(<[_]>::to_vec), mask: mask.map(<[_]>::to_vec) };
        match self.call(&request)? {
            Reply::Obs { obs, .. } => Ok(obs),
            other => Err(unexpected(&self.server, Kind::Reset, &other)),
        }
    }

    /// One batched step with `num_envs × action_len` actions; `want_outcomes` adds the
    /// per-environment outcomes (gymnasium's info) to the reply.
    pub fn step(&self, actions: &[f32], want_outcomes: bool) -> RemoteResult<StepReply> {
        let (n, a) = (self.num_envs(), self.action_len());
        if actions.len() != n * a {
            return Err(RemoteError::invalid("actions", format!("has {} entries, expected {n} × {a}", actions.len())));
        }
        let request = Request::Step { actions: actions.to_vec(), action_len: a as u32, want_outcomes };
        match self.call(&request)? {
            Reply::Step(step) => Ok(*step),
            other => Err(unexpected(&self.server, Kind::Step, &other)),
        }
    }

    /// What the last step reported per environment.
    pub fn outcomes(&self) -> RemoteResult<Outcomes> {
        match self.call(&Request::Outcomes)? {
            Reply::Outcomes(o) => Ok(o),
            other => Err(unexpected(&self.server, Kind::Outcomes, &other)),
        }
    }

    /// A snapshot of environment `index`.
    pub fn get_state(&self, index: usize) -> RemoteResult<Vec<u8>> {
        match self.call(&Request::GetState { index: index as u64 })? {
            Reply::State(bytes) => Ok(bytes),
            other => Err(unexpected(&self.server, Kind::GetState, &other)),
        }
    }

    /// Restores a snapshot into environment `index`; returns its observation.
    pub fn set_state(&self, index: usize, state: &[u8]) -> RemoteResult<Vec<f32>> {
        match self.call(&Request::SetState { index: index as u64, state: state.to_vec() })? {
            Reply::Obs { obs, .. } => Ok(obs),
            other => Err(unexpected(&self.server, Kind::SetState, &other)),
        }
    }

    /// RGB frames of the environments `indices`: `(pixels, height, width)`, the pixels
    /// `indices.len() × height × width × 3` bytes.
    pub fn render(&self, indices: &[usize], width: u32, height: u32) -> RemoteResult<(Vec<u8>, u32, u32)> {
        let indices = indices.iter().map(|&i| i as u64).collect();
        match self.call(&Request::Render { indices, width, height })? {
            Reply::Frames { data, height, width, .. } => Ok((data, height, width)),
            other => Err(unexpected(&self.server, Kind::Render, &other)),
        }
    }

    /// Closes the group on the server.
    pub fn close(mut self) -> RemoteResult<()> {
        self.closed = true;
        self.call(&Request::Close).map(|_| ())
    }
}

impl Drop for RemoteGroup {
    fn drop(&mut self) {
        if !self.closed {
            // Best effort: a dead server's groups are gone anyway.
            let _ = self.call(&Request::Close);
        }
    }
}
