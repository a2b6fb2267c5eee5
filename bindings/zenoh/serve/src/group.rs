//! One group of environments: a native vector env owned by one client, and the answer to each
//! of its requests (who runs them, and when, is the group's [`crate::mailbox`]).

use crate::errors::wire_error;
use inchworm::rl::{AutoresetMode, Batch, VecEnv};
use inchworm_wire::{ErrorCode, GroupInfo, Header, Outcomes, Reply, Request, StepReply, WireError, WireResult};
use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::time::{Duration, Instant};
use zenoh::query::Query;

/// Most bytes of frames one render request may ask for.
pub const MAX_RENDER_BYTES: u64 = 48 << 20;

/// A request waiting for its group's thread.
pub struct Job {
    /// The Zenoh query to answer.
    pub query: Query,
    /// Its decoded header.
    pub header: Header,
    /// Its decoded request.
    pub request: Request,
    /// When it arrived.
    pub arrived: Instant,
}

/// Why a group stopped serving (stored in [`GroupShared::closed`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum CloseReason {
    /// Still open.
    Open = 0,
    /// Its owner closed it.
    Closed = 1,
    /// Unused for the idle timeout.
    Idle = 2,
    /// Its owner's liveliness token went away (or never appeared).
    OwnerGone = 3,
    /// The server is shutting down.
    Shutdown = 4,
    /// A request made the simulator fail inside (a bug); the group's state is not trusted.
    Failed = 5,
}

impl CloseReason {
    fn from_code(c: u8) -> CloseReason {
        match c {
            0 => CloseReason::Open,
            1 => CloseReason::Closed,
            2 => CloseReason::Idle,
            3 => CloseReason::OwnerGone,
            4 => CloseReason::Shutdown,
            _ => CloseReason::Failed,
        }
    }

    /// The error a request to a group closed for this reason gets.
    pub fn error(self, group: u64) -> WireError {
        let (code, why) = match self {
            CloseReason::Open | CloseReason::Closed => (ErrorCode::UnknownGroup, "was closed"),
            CloseReason::Idle => (ErrorCode::UnknownGroup, "was closed after the idle timeout"),
            CloseReason::OwnerGone => (ErrorCode::UnknownGroup, "was reaped: its owner's liveliness token is gone"),
            CloseReason::Shutdown => (ErrorCode::ShuttingDown, "is closed: the server is shutting down"),
            CloseReason::Failed => (ErrorCode::Internal, "was closed after an internal failure (see the server's log)"),
        };
        WireError::new(code, "header.group_id", format!("group {group} {why}"))
    }
}

/// What the server and a group's thread share.
#[derive(Debug)]
pub struct GroupShared {
    /// The group id.
    pub id: u64,
    /// The owning client.
    pub owner: u64,
    /// Number of environments.
    pub num_envs: usize,
    /// When it was made.
    pub created: Instant,
    /// Milliseconds after `created` of the last request.
    last_used_ms: AtomicU64,
    closed: AtomicU8,
}

impl GroupShared {
    /// A new open group.
    pub fn new(id: u64, owner: u64, num_envs: usize) -> GroupShared {
        GroupShared {
            id,
            owner,
            num_envs,
            created: Instant::now(),
            last_used_ms: AtomicU64::new(0),
            closed: AtomicU8::new(0),
        }
    }

    /// Records a request now.
    pub fn touch(&self) {
        self.last_used_ms.store(self.created.elapsed().as_millis() as u64, Ordering::Relaxed);
    }

    /// Time since the last request (or since it was made).
    pub fn idle_for(&self) -> Duration {
        self.created.elapsed().saturating_sub(Duration::from_millis(self.last_used_ms.load(Ordering::Relaxed)))
    }

    /// Marks the group closed (the first reason wins).
    pub fn close(&self, reason: CloseReason) {
        let _ = self.closed.compare_exchange(0, reason as u8, Ordering::SeqCst, Ordering::SeqCst);
    }

    /// Why it closed ([`CloseReason::Open`] while open).
    pub fn close_reason(&self) -> CloseReason {
        CloseReason::from_code(self.closed.load(Ordering::SeqCst))
    }
}

/// Sends an encoded reply (or error reply) to `query`; a failure to send is only logged (the
/// client is gone or will time out).
pub fn answer(query: &Query, header: &Header, result: WireResult<Reply>) {
    use zenoh::bytes::Encoding;
    use zenoh::Wait;
    let sent = match result {
        Ok(reply) => query
            .reply(query.key_expr().clone(), reply.encode(header))
            .encoding(Encoding::APPLICATION_OCTET_STREAM)
            .wait(),
        Err(error) => {
            tracing::debug!(key = %query.key_expr(), %error, "error reply");
            query
                .reply_err(inchworm_wire::encode_error(header, &error))
                .encoding(Encoding::APPLICATION_OCTET_STREAM)
                .wait()
        }
    };
    if let Err(e) = sent {
        tracing::warn!(key = %query.key_expr(), "cannot send a reply: {e}");
    }
}

/// The state of a group besides the vector env.
pub struct Group {
    venv: VecEnv,
    info: GroupInfo,
    /// Every environment's last observation (a masked reset returns the whole batch).
    last_obs: Vec<f32>,
    /// Seeds (`seed + i`) of the first reset that brings none.
    pending_seed: Option<u64>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

impl Group {
    /// A group over `venv`, described by `info`.
    pub fn new(venv: VecEnv, info: GroupInfo, seed: Option<u64>) -> Group {
        let n = venv.num_envs();
        Group {
            last_obs: vec![0.0; n * venv.obs_len()],
            venv,
            info,
            pending_seed: seed,
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
        }
    }

    /// The group's description.
    pub fn info(&self) -> &GroupInfo {
        &self.info
    }

    /// [`Group::handle`], with a panic inside the simulator turned into an internal error
    /// (and the group closed) instead of a silent end of the group's thread.
    pub fn handle_guarded(&mut self, shared: &GroupShared, header: &Header, request: &Request) -> WireResult<Reply> {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.handle(header, request)));
        outcome.unwrap_or_else(|panic| {
            let what =
                panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned());
            tracing::error!(
                group = shared.id,
                panic = what.as_deref().unwrap_or("?"),
                "the simulator panicked: closing the group"
            );
            shared.close(CloseReason::Failed);
            Err(WireError::general(
                ErrorCode::Internal,
                format!("the simulator failed inside: {}", what.unwrap_or_default()),
            ))
        })
    }

    /// Answers one request.
    pub fn handle(&mut self, header: &Header, request: &Request) -> WireResult<Reply> {
        let n = self.venv.num_envs();
        if header.num_envs as usize != n {
            return Err(WireError::new(
                ErrorCode::BadShape,
                "header.num_envs",
                format!("is {}, the group has {n} environments", header.num_envs),
            ));
        }
        match request {
            Request::Reset { seeds, mask } => self.reset(seeds.clone(), mask.as_deref()),
            Request::Step { actions, action_len, want_outcomes } => self.step(actions, *action_len, *want_outcomes),
            Request::Outcomes => Ok(Reply::Outcomes(self.outcomes())),
            Request::GetState { index } => {
                self.venv.snapshot(self.index(*index)?).map(Reply::State).map_err(|e| wire_error(&e))
            }
            Request::SetState { index, state } => {
                let i = self.index(*index)?;
                let d = self.venv.obs_len();
                let obs = self.venv.restore(i, state).map_err(|e| wire_error(&e))?.to_vec();
                self.last_obs[i * d..(i + 1) * d].copy_from_slice(&obs);
                Ok(Reply::Obs { obs, obs_len: d as u32 })
            }
            Request::Render { indices, width, height } => self.render(indices, *width, *height),
            Request::Spec | Request::Make(_) | Request::Close => {
                Err(WireError::new(ErrorCode::BadKind, "header.kind", "not a group operation"))
            }
        }
    }

    fn index(&self, index: u64) -> WireResult<usize> {
        let n = self.venv.num_envs();
        usize::try_from(index).ok().filter(|&i| i < n).ok_or_else(|| {
            WireError::new(ErrorCode::InvalidArgument, "index", format!("{index} is out of range ({n} environments)"))
        })
    }

    fn reset(&mut self, seeds: Option<Vec<Option<u64>>>, mask: Option<&[bool]>) -> WireResult<Reply> {
        let n = self.venv.num_envs() as u64;
        let seeds = match (seeds, self.pending_seed.take()) {
            (Some(s), _) => Some(s),
            (None, Some(base)) => Some((0..n).map(|i| Some(base.wrapping_add(i))).collect()),
            (None, None) => None,
        };
        let mut obs = self.last_obs.clone();
        self.venv.reset(seeds.as_deref(), mask, &mut obs).map_err(|e| wire_error(&e))?;
        self.last_obs.copy_from_slice(&obs);
        Ok(Reply::Obs { obs, obs_len: self.venv.obs_len() as u32 })
    }

    fn step(&mut self, actions: &[f32], action_len: u32, want_outcomes: bool) -> WireResult<Reply> {
        if action_len as usize != self.venv.action_len() {
            return Err(WireError::new(
                ErrorCode::BadShape,
                "actions",
                format!("rows have {action_len} entries, the action space has {}", self.venv.action_len()),
            ));
        }
        let mut obs = vec![0.0f32; self.last_obs.len()];
        let batch = Batch {
            obs: &mut obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
        };
        self.venv.step(actions, batch).map_err(|e| wire_error(&e))?;
        self.last_obs.copy_from_slice(&obs);
        let final_obs = (self.venv.mode() == AutoresetMode::SameStep).then(|| {
            let (mask, fin) = self.venv.final_observations();
            (mask, fin.to_vec())
        });
        Ok(Reply::Step(Box::new(StepReply {
            obs,
            obs_len: self.venv.obs_len() as u32,
            rewards: self.rewards.clone(),
            terminated: self.terminated.clone(),
            truncated: self.truncated.clone(),
            final_obs,
            outcomes: want_outcomes.then(|| self.outcomes()),
        })))
    }

    fn outcomes(&self) -> Outcomes {
        let o: Vec<_> = self.venv.outcomes().copied().collect();
        Outcomes {
            success: o.iter().map(|x| x.success).collect(),
            collided: o.iter().map(|x| x.collided).collect(),
            sim_unstable: o.iter().map(|x| x.sim_unstable).collect(),
            displacement_cm: o.iter().map(|x| 100.0 * x.displacement).collect(),
            clearance_cm: o.iter().map(|x| -100.0 * x.delta_max).collect(),
            shape_error_cm2: o.iter().map(|x| 1e4 * x.shape_error).collect(),
            max_slope_rad: o.iter().map(|x| x.max_slope).collect(),
            exact_model: o.iter().map(|x| x.fidelity == inchworm::sim::Fidelity::Exact).collect(),
        }
    }

    fn render(&self, indices: &[u64], width: u32, height: u32) -> WireResult<Reply> {
        if !(1..=4096).contains(&width) || !(1..=4096).contains(&height) {
            return Err(WireError::new(
                ErrorCode::InvalidArgument,
                "frame_size",
                format!("{width}×{height} is not in 1..=4096"),
            ));
        }
        let bytes = indices.len() as u64 * u64::from(width) * u64::from(height) * 3;
        if bytes > MAX_RENDER_BYTES {
            return Err(WireError::new(
                ErrorCode::InvalidArgument,
                "index",
                format!("{} frames of {width}×{height} are {bytes} bytes, more than {MAX_RENDER_BYTES}", indices.len()),
            ));
        }
        let mut data = Vec::new();
        let (mut w, mut h) = (width, height);
        for &index in indices {
            let env = &self.venv.envs()[self.index(index)?];
            let mut frame = Vec::new();
            (w, h) = env.render_rgb(width, height, &mut frame);
            data.extend_from_slice(&frame);
        }
        Ok(Reply::Frames { data, count: indices.len() as u32, height: h, width: w })
    }
}
