//! The environment protocol on top of the frame: message kinds, array roles and the typed
//! requests a client sends. Every request decodes into a [`Request`] or a [`WireError`]
//! naming the field at fault; nothing a peer sends can make the decoder panic.
//!
//! | kind | request arrays | reply arrays |
//! |---|---|---|
//! | `spec` | — | `meta` (JSON [`crate::ServerSpec`]) |
//! | `make` | `meta` (JSON [`crate::MakeRequest`]) | `meta` (JSON [`crate::GroupInfo`]) |
//! | `reset` | `seeds` u64 (n), `seed_mask` bool (n), `reset_mask` bool (n), all optional | `obs` f32 (n, d) |
//! | `step` | `actions` f32 (n, a), finite | `obs`, `rewards` f64 (n), `terminated`, `truncated` bool (n), SameStep: `final_mask`, `final_obs`; with `FLAG_OUTCOMES` the outcome arrays |
//! | `get_state` | `index` u64 (1) | `state` u8 (len) |
//! | `set_state` | `index` u64 (1), `state` u8 (len) | `obs` f32 (1, d) |
//! | `render` | `index` u64 (k), `frame_size` u32 (2: width, height) | `frames` u8 (k, h, w, 3) |
//! | `outcomes` | — | the outcome arrays (n each) |
//! | `close` | — | — |
//!
//! Errors come back as a frame with `FLAG_REPLY | FLAG_ERROR` and one `meta` section holding
//! a JSON [`WireError`].

use crate::error::{ErrorCode, WireError, WireResult};
use crate::fields::{self, check_dims, Fields};
use crate::frame::{self, Dtype, FrameBuilder, Header};
use crate::meta::MakeRequest;

/// Largest action row accepted (entries).
pub const MAX_ACTION_LEN: u32 = 64;

/// What a message asks for (or answers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// The server's spec.
    Spec = 1,
    /// A new group.
    Make = 2,
    /// Reset (some of) a group's environments.
    Reset = 3,
    /// One batched step.
    Step = 4,
    /// A snapshot of one environment.
    GetState = 5,
    /// Restore a snapshot into one environment.
    SetState = 6,
    /// RGB frames of some environments.
    Render = 7,
    /// Close a group.
    Close = 8,
    /// What the last step reported per environment.
    Outcomes = 9,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 9] = [
        Kind::Spec,
        Kind::Make,
        Kind::Reset,
        Kind::Step,
        Kind::GetState,
        Kind::SetState,
        Kind::Render,
        Kind::Close,
        Kind::Outcomes,
    ];

    /// The kind of its wire code.
    pub fn from_code(code: u8) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| *k as u8 == code)
    }

    /// The kind's name: also the last chunk of its key expression.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Spec => "spec",
            Kind::Make => "make",
            Kind::Reset => "reset",
            Kind::Step => "step",
            Kind::GetState => "get_state",
            Kind::SetState => "set_state",
            Kind::Render => "render",
            Kind::Close => "close",
            Kind::Outcomes => "outcomes",
        }
    }

    /// The kind of a key-expression chunk.
    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// True for the kinds addressed to a group (all but `spec` and `make`).
    pub fn is_group_op(self) -> bool {
        !matches!(self, Kind::Spec | Kind::Make)
    }
}

/// What an array is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
#[allow(missing_docs)] // the names say it; the table in the module docs gives types and shapes
pub enum Role {
    Meta = 1,
    Actions = 2,
    Obs = 3,
    Rewards = 4,
    Terminated = 5,
    Truncated = 6,
    FinalMask = 7,
    FinalObs = 8,
    Seeds = 9,
    SeedMask = 10,
    ResetMask = 11,
    Index = 12,
    State = 13,
    Frames = 14,
    FrameSize = 15,
    Success = 16,
    Collided = 17,
    SimUnstable = 18,
    DisplacementCm = 19,
    ClearanceCm = 20,
    ShapeErrorCm2 = 21,
    /// Outcome: the step's largest slope (rad; NaN after a solver failure).
    MaxSlopeRad = 22,
    /// Outcome: the step's steepest shape came from the exact elastica.
    ExactModel = 23,
}

impl Role {
    const ALL: [Role; 23] = [
        Role::Meta,
        Role::Actions,
        Role::Obs,
        Role::Rewards,
        Role::Terminated,
        Role::Truncated,
        Role::FinalMask,
        Role::FinalObs,
        Role::Seeds,
        Role::SeedMask,
        Role::ResetMask,
        Role::Index,
        Role::State,
        Role::Frames,
        Role::FrameSize,
        Role::Success,
        Role::Collided,
        Role::SimUnstable,
        Role::DisplacementCm,
        Role::ClearanceCm,
        Role::ShapeErrorCm2,
        Role::MaxSlopeRad,
        Role::ExactModel,
    ];

    /// The role of its wire code.
    pub fn from_code(code: u8) -> Option<Role> {
        Role::ALL.into_iter().find(|r| *r as u8 == code)
    }

    /// The role's name in errors (and the info key of the outcome roles).
    pub fn name(self) -> &'static str {
        match self {
            Role::Meta => "meta",
            Role::Actions => "actions",
            Role::Obs => "obs",
            Role::Rewards => "rewards",
            Role::Terminated => "terminated",
            Role::Truncated => "truncated",
            Role::FinalMask => "final_mask",
            Role::FinalObs => "final_obs",
            Role::Seeds => "seeds",
            Role::SeedMask => "seed_mask",
            Role::ResetMask => "reset_mask",
            Role::Index => "index",
            Role::State => "state",
            Role::Frames => "frames",
            Role::FrameSize => "frame_size",
            Role::Success => "success",
            Role::Collided => "collided",
            Role::SimUnstable => "sim_unstable",
            Role::DisplacementCm => "displacement_cm",
            Role::ClearanceCm => "clearance_cm",
            Role::ShapeErrorCm2 => "shape_error_cm2",
            Role::MaxSlopeRad => "max_slope_rad",
            Role::ExactModel => "exact_model",
        }
    }
}

/// A decoded request.
#[derive(Clone, Debug, PartialEq)]
pub enum Request {
    /// The server's spec.
    Spec,
    /// A new group.
    Make(MakeRequest),
    /// Reset the environments of `mask` (all if None), reseeding those with a seed.
    Reset {
        /// Per-environment seeds (`None`: continue the stream).
        seeds: Option<Vec<Option<u64>>>,
        /// Which environments to reset.
        mask: Option<Vec<bool>>,
    },
    /// One batched step.
    Step {
        /// `num_envs × action_len` finite actions.
        actions: Vec<f32>,
        /// Entries per action row.
        action_len: u32,
        /// Include the outcomes in the reply.
        want_outcomes: bool,
    },
    /// A snapshot of one environment.
    GetState {
        /// Environment index.
        index: u64,
    },
    /// Restore a snapshot.
    SetState {
        /// Environment index.
        index: u64,
        /// The snapshot's bytes.
        state: Vec<u8>,
    },
    /// RGB frames.
    Render {
        /// Environment indices (in the order of the frames).
        indices: Vec<u64>,
        /// Frame width (pixels).
        width: u32,
        /// Frame height (pixels).
        height: u32,
    },
    /// What the last step reported.
    Outcomes,
    /// Close the group.
    Close,
}

impl Request {
    /// The request's kind.
    pub fn kind(&self) -> Kind {
        match self {
            Request::Spec => Kind::Spec,
            Request::Make(_) => Kind::Make,
            Request::Reset { .. } => Kind::Reset,
            Request::Step { .. } => Kind::Step,
            Request::GetState { .. } => Kind::GetState,
            Request::SetState { .. } => Kind::SetState,
            Request::Render { .. } => Kind::Render,
            Request::Outcomes => Kind::Outcomes,
            Request::Close => Kind::Close,
        }
    }

    /// Encodes the request; the header's kind and flags are set from it.
    pub fn encode(&self, header: &Header) -> Vec<u8> {
        let mut h = Header { kind: self.kind() as u8, flags: 0, ..*header };
        if let Request::Step { want_outcomes: true, .. } = self {
            h.flags = frame::FLAG_OUTCOMES;
        }
        let n = h.num_envs;
        let mut b = FrameBuilder::new(&h, 256);
        match self {
            Request::Spec | Request::Outcomes | Request::Close => {}
            Request::Make(m) => {
                b.json(Role::Meta as u8, &serde_json::to_string(m).expect("a make request serialises"));
            }
            Request::Reset { seeds, mask } => {
                if let Some(s) = seeds {
                    let values: Vec<u64> = s.iter().map(|v| v.unwrap_or(0)).collect();
                    let given: Vec<bool> = s.iter().map(Option::is_some).collect();
                    b.u64s(Role::Seeds as u8, &[s.len() as u32], &values);
                    b.bools(Role::SeedMask as u8, &[s.len() as u32], &given);
                }
                if let Some(m) = mask {
                    b.bools(Role::ResetMask as u8, &[m.len() as u32], m);
                }
            }
            Request::Step { actions, action_len, .. } => {
                b.f32s(Role::Actions as u8, &[n, *action_len], actions);
            }
            Request::GetState { index } => {
                b.u64s(Role::Index as u8, &[1], &[*index]);
            }
            Request::SetState { index, state } => {
                b.u64s(Role::Index as u8, &[1], &[*index]);
                b.bytes(Role::State as u8, &[state.len() as u32], state);
            }
            Request::Render { indices, width, height } => {
                b.u64s(Role::Index as u8, &[indices.len() as u32], indices);
                b.u32s(Role::FrameSize as u8, &[2], &[*width, *height]);
            }
        }
        b.finish()
    }
}

/// A request that could not be decoded: the error, and the header if it was readable (so
/// the error reply can echo its request id).
#[derive(Clone, Debug, PartialEq)]
pub struct Rejected {
    /// The request's header, or the default one if it was unreadable.
    pub header: Header,
    /// Why it was rejected.
    pub error: WireError,
}

/// Decodes a request of at most `max_len` bytes.
pub fn decode_request(bytes: &[u8], max_len: usize) -> Result<(Header, Request), Rejected> {
    let frame =
        frame::decode(bytes, max_len).map_err(|error| Rejected { header: frame::salvage_header(bytes), error })?;
    let header = frame.header;
    let reject = |error| Rejected { header, error };
    if header.flags & (frame::FLAG_REPLY | frame::FLAG_ERROR) != 0 {
        return Err(reject(WireError::new(ErrorCode::BadKind, "header.flags", "a reply was sent as a request")));
    }
    let kind = Kind::from_code(header.kind).ok_or_else(|| {
        reject(WireError::new(ErrorCode::BadKind, "header.kind", format!("unknown message kind {}", header.kind)))
    })?;
    if header.flags & frame::FLAG_OUTCOMES != 0 && kind != Kind::Step {
        return Err(reject(WireError::new(ErrorCode::BadKind, "header.flags", "only a step asks for outcomes")));
    }
    let mut f = Fields::new(frame).map_err(reject)?;
    let request = decode_body(kind, &header, &mut f).and_then(|r| f.finish().map(|()| r)).map_err(reject)?;
    Ok((header, request))
}

fn decode_body(kind: Kind, h: &Header, f: &mut Fields<'_>) -> WireResult<Request> {
    let n = h.num_envs;
    Ok(match kind {
        Kind::Spec => Request::Spec,
        Kind::Outcomes => Request::Outcomes,
        Kind::Close => Request::Close,
        Kind::Make => Request::Make(fields::json(&f.require(Role::Meta, Dtype::Json)?, Role::Meta)?),
        Kind::Reset => decode_reset(n, f)?,
        Kind::Step => {
            let s = f.require(Role::Actions, Dtype::F32)?;
            check_rows(n)?;
            check_dims(&s, Role::Actions, &[Some(n), None])?;
            let action_len = s.dims[1];
            if action_len > MAX_ACTION_LEN {
                return Err(WireError::new(ErrorCode::BadShape, "actions", format!("{action_len} entries per row")));
            }
            let actions = fields::f32s(&s);
            fields::check_finite(&actions, action_len as usize, Role::Actions)?;
            Request::Step { actions, action_len, want_outcomes: h.flags & frame::FLAG_OUTCOMES != 0 }
        }
        Kind::GetState => Request::GetState { index: one_index(f)? },
        Kind::SetState => {
            let index = one_index(f)?;
            let s = f.require(Role::State, Dtype::U8)?;
            check_dims(&s, Role::State, &[None])?;
            Request::SetState { index, state: s.data.to_vec() }
        }
        Kind::Render => {
            let s = f.require(Role::Index, Dtype::U64)?;
            check_dims(&s, Role::Index, &[None])?;
            let size = f.require(Role::FrameSize, Dtype::U32)?;
            check_dims(&size, Role::FrameSize, &[Some(2)])?;
            let wh = fields::u32s(&size);
            Request::Render { indices: fields::u64s(&s), width: wh[0], height: wh[1] }
        }
    })
}

fn check_rows(n: u32) -> WireResult<()> {
    if n == 0 {
        return Err(WireError::new(ErrorCode::BadShape, "header.num_envs", "must be at least 1 for this message"));
    }
    Ok(())
}

fn decode_reset(n: u32, f: &mut Fields<'_>) -> WireResult<Request> {
    let seeds = f.take(Role::Seeds, Dtype::U64)?;
    let given = f.take(Role::SeedMask, Dtype::Bool)?;
    let mask = f.take(Role::ResetMask, Dtype::Bool)?;
    let seeds = match (seeds, given) {
        (None, None) => None,
        (Some(s), Some(g)) => {
            check_rows(n)?;
            check_dims(&s, Role::Seeds, &[Some(n)])?;
            check_dims(&g, Role::SeedMask, &[Some(n)])?;
            let values = fields::u64s(&s).into_iter().zip(fields::bools(&g));
            Some(values.map(|(v, given)| given.then_some(v)).collect())
        }
        (Some(_), None) => return Err(WireError::new(ErrorCode::MissingField, "seed_mask", "seeds need their mask")),
        (None, Some(_)) => return Err(WireError::new(ErrorCode::MissingField, "seeds", "a seed mask needs seeds")),
    };
    let mask = match mask {
        None => None,
        Some(m) => {
            check_rows(n)?;
            check_dims(&m, Role::ResetMask, &[Some(n)])?;
            Some(fields::bools(&m))
        }
    };
    Ok(Request::Reset { seeds, mask })
}

fn one_index(f: &mut Fields<'_>) -> WireResult<u64> {
    let s = f.require(Role::Index, Dtype::U64)?;
    check_dims(&s, Role::Index, &[Some(1)])?;
    Ok(fields::u64s(&s)[0])
}
