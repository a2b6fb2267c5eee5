//! The replies of the environment protocol: encoded by the server, decoded by clients, which
//! check that a reply answers the request they sent (kind and request id).

use crate::error::{ErrorCode, WireError, WireResult};
use crate::fields::{self, check_dims, Fields};
use crate::frame::{self, Dtype, FrameBuilder, Header};
use crate::meta::{GroupInfo, ServerSpec};
use crate::protocol::{Kind, Role};

/// What a step reported per environment besides reward and flags (gymnasium's info keys).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcomes {
    /// The episode ended by accomplishing the task.
    pub success: Vec<bool>,
    /// The robot crossed the safety line.
    pub collided: Vec<bool>,
    /// The shape solver failed.
    pub sim_unstable: Vec<bool>,
    /// Forward displacement (cm).
    pub displacement_cm: Vec<f64>,
    /// Clearance to the safety line (cm; NaN without a roof overhead).
    pub clearance_cm: Vec<f64>,
    /// Shape error (cm²; NaN except for TargetShape).
    pub shape_error_cm2: Vec<f64>,
    /// The step's largest slope (rad; NaN after a solver failure).
    pub max_slope_rad: Vec<f64>,
    /// The step's steepest shape came from the exact elastica (else the small-slope model).
    pub exact_model: Vec<bool>,
}

/// A batched step's results.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepReply {
    /// `num_envs × obs_len` observations.
    pub obs: Vec<f32>,
    /// Observation length.
    pub obs_len: u32,
    /// Rewards.
    pub rewards: Vec<f64>,
    /// Terminated flags.
    pub terminated: Vec<bool>,
    /// Truncated flags.
    pub truncated: Vec<bool>,
    /// SameStep: which environments ended, and their final observations (`num_envs × obs_len`).
    pub final_obs: Option<(Vec<bool>, Vec<f32>)>,
    /// The outcomes, when asked for.
    pub outcomes: Option<Outcomes>,
}

/// A decoded successful reply.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    /// The server's spec.
    Spec(Box<ServerSpec>),
    /// The group made.
    Made(Box<GroupInfo>),
    /// Observations (`rows × obs_len`): of a reset (all rows) or a restored snapshot (one row).
    Obs {
        /// The observations.
        obs: Vec<f32>,
        /// Observation length.
        obs_len: u32,
    },
    /// A step.
    Step(Box<StepReply>),
    /// A snapshot.
    State(Vec<u8>),
    /// RGB frames, `count × height × width × 3` bytes.
    Frames {
        /// The pixels.
        data: Vec<u8>,
        /// Number of frames.
        count: u32,
        /// Frame height.
        height: u32,
        /// Frame width.
        width: u32,
    },
    /// Outcomes of the last step.
    Outcomes(Outcomes),
    /// The group is closed.
    Closed,
}

impl Reply {
    /// Encodes the reply to the request with header `request`.
    pub fn encode(&self, request: &Header) -> Vec<u8> {
        let rows = match self {
            Reply::Obs { obs, obs_len } => (obs.len() / (*obs_len).max(1) as usize) as u32,
            Reply::Step(s) => s.rewards.len() as u32,
            Reply::Outcomes(o) => o.success.len() as u32,
            _ => 0,
        };
        let h = request.reply(rows);
        let mut b = FrameBuilder::new(&h, 64);
        match self {
            Reply::Spec(s) => {
                b.json(Role::Meta as u8, &serde_json::to_string(s).expect("a spec serialises"));
            }
            Reply::Made(g) => {
                b.json(Role::Meta as u8, &serde_json::to_string(g).expect("group info serialises"));
            }
            Reply::Obs { obs, obs_len } => {
                b.f32s(Role::Obs as u8, &[rows, *obs_len], obs);
            }
            Reply::Step(s) => encode_step(&mut b, s),
            Reply::State(bytes) => {
                b.bytes(Role::State as u8, &[bytes.len() as u32], bytes);
            }
            Reply::Frames { data, count, height, width } => {
                b.bytes(Role::Frames as u8, &[*count, *height, *width, 3], data);
            }
            Reply::Outcomes(o) => encode_outcomes(&mut b, o),
            Reply::Closed => {}
        }
        b.finish()
    }
}

fn encode_step(b: &mut FrameBuilder, s: &StepReply) {
    let n = s.rewards.len() as u32;
    b.f32s(Role::Obs as u8, &[n, s.obs_len], &s.obs);
    b.f64s(Role::Rewards as u8, &[n], &s.rewards);
    b.bools(Role::Terminated as u8, &[n], &s.terminated);
    b.bools(Role::Truncated as u8, &[n], &s.truncated);
    if let Some((mask, fin)) = &s.final_obs {
        b.bools(Role::FinalMask as u8, &[n], mask);
        b.f32s(Role::FinalObs as u8, &[n, s.obs_len], fin);
    }
    if let Some(o) = &s.outcomes {
        encode_outcomes(b, o);
    }
}

fn encode_outcomes(b: &mut FrameBuilder, o: &Outcomes) {
    let n = [o.success.len() as u32];
    b.bools(Role::Success as u8, &n, &o.success);
    b.bools(Role::Collided as u8, &n, &o.collided);
    b.bools(Role::SimUnstable as u8, &n, &o.sim_unstable);
    b.f64s(Role::DisplacementCm as u8, &n, &o.displacement_cm);
    b.f64s(Role::ClearanceCm as u8, &n, &o.clearance_cm);
    b.f64s(Role::ShapeErrorCm2 as u8, &n, &o.shape_error_cm2);
    b.f64s(Role::MaxSlopeRad as u8, &n, &o.max_slope_rad);
    b.bools(Role::ExactModel as u8, &n, &o.exact_model);
}

/// Encodes an error reply to the request with header `request`.
pub fn encode_error(request: &Header, error: &WireError) -> Vec<u8> {
    let h = Header { flags: frame::FLAG_REPLY | frame::FLAG_ERROR, ..request.reply(0) };
    FrameBuilder::new(&h, 128)
        .json(Role::Meta as u8, &serde_json::to_string(error).expect("an error serialises"))
        .finish()
}

/// Decodes the reply to a request of `kind` with `request_id`. The outer error: the reply
/// is garbled or answers another request; the inner one: the server's typed error.
pub fn decode_reply(bytes: &[u8], kind: Kind, request_id: u64, max_len: usize) -> WireResult<Result<Reply, WireError>> {
    let frame = frame::decode(bytes, max_len)?;
    let h = frame.header;
    if h.flags & frame::FLAG_REPLY == 0 {
        return Err(WireError::new(ErrorCode::BadKind, "header.flags", "the answer is not a reply"));
    }
    if h.kind != kind as u8 || h.request_id != request_id {
        return Err(WireError::new(
            ErrorCode::BadKind,
            "header",
            format!("reply of kind {} to request {}, expected {kind:?} to {request_id}", h.kind, h.request_id),
        ));
    }
    let mut f = Fields::new(frame)?;
    if h.is_error() {
        let e: WireError = fields::json(&f.require(Role::Meta, Dtype::Json)?, Role::Meta)?;
        f.finish()?;
        return Ok(Err(e));
    }
    let reply = decode_body(kind, h.num_envs, &mut f)?;
    f.finish()?;
    Ok(Ok(reply))
}

fn decode_body(kind: Kind, n: u32, f: &mut Fields<'_>) -> WireResult<Reply> {
    Ok(match kind {
        Kind::Spec => Reply::Spec(Box::new(fields::json(&f.require(Role::Meta, Dtype::Json)?, Role::Meta)?)),
        Kind::Make => Reply::Made(Box::new(fields::json(&f.require(Role::Meta, Dtype::Json)?, Role::Meta)?)),
        Kind::Reset | Kind::SetState => {
            let (obs, obs_len) = rows_f32(f, Role::Obs, n)?;
            Reply::Obs { obs, obs_len }
        }
        Kind::Step => Reply::Step(Box::new(decode_step(f, n)?)),
        Kind::GetState => {
            let s = f.require(Role::State, Dtype::U8)?;
            check_dims(&s, Role::State, &[None])?;
            Reply::State(s.data.to_vec())
        }
        Kind::Render => {
            let s = f.require(Role::Frames, Dtype::U8)?;
            check_dims(&s, Role::Frames, &[None, None, None, Some(3)])?;
            Reply::Frames { data: s.data.to_vec(), count: s.dims[0], height: s.dims[1], width: s.dims[2] }
        }
        Kind::Outcomes => Reply::Outcomes(decode_outcomes(f, n)?.ok_or_else(|| {
            WireError::new(ErrorCode::MissingField, "success", "an outcomes reply carries the outcome arrays")
        })?),
        Kind::Close => Reply::Closed,
    })
}

fn rows_f32(f: &mut Fields<'_>, role: Role, n: u32) -> WireResult<(Vec<f32>, u32)> {
    let s = f.require(role, Dtype::F32)?;
    check_dims(&s, role, &[Some(n), None])?;
    Ok((fields::f32s(&s), s.dims[1]))
}

fn vec_of<T>(
    f: &mut Fields<'_>,
    role: Role,
    dtype: Dtype,
    n: u32,
    read: fn(&frame::Section<'_>) -> Vec<T>,
) -> WireResult<Vec<T>> {
    let s = f.require(role, dtype)?;
    check_dims(&s, role, &[Some(n)])?;
    Ok(read(&s))
}

fn decode_step(f: &mut Fields<'_>, n: u32) -> WireResult<StepReply> {
    let (obs, obs_len) = rows_f32(f, Role::Obs, n)?;
    let rewards = vec_of(f, Role::Rewards, Dtype::F64, n, fields::f64s)?;
    let terminated = vec_of(f, Role::Terminated, Dtype::Bool, n, fields::bools)?;
    let truncated = vec_of(f, Role::Truncated, Dtype::Bool, n, fields::bools)?;
    let final_obs = match f.take(Role::FinalMask, Dtype::Bool)? {
        None => None,
        Some(m) => {
            check_dims(&m, Role::FinalMask, &[Some(n)])?;
            let (fin, d) = rows_f32(f, Role::FinalObs, n)?;
            if d != obs_len {
                return Err(WireError::new(ErrorCode::BadShape, "final_obs", "rows differ from obs"));
            }
            Some((fields::bools(&m), fin))
        }
    };
    let outcomes = decode_outcomes(f, n)?;
    Ok(StepReply { obs, obs_len, rewards, terminated, truncated, final_obs, outcomes })
}

fn decode_outcomes(f: &mut Fields<'_>, n: u32) -> WireResult<Option<Outcomes>> {
    let Some(success) = f.take(Role::Success, Dtype::Bool)? else { return Ok(None) };
    check_dims(&success, Role::Success, &[Some(n)])?;
    Ok(Some(Outcomes {
        success: fields::bools(&success),
        collided: vec_of(f, Role::Collided, Dtype::Bool, n, fields::bools)?,
        sim_unstable: vec_of(f, Role::SimUnstable, Dtype::Bool, n, fields::bools)?,
        displacement_cm: vec_of(f, Role::DisplacementCm, Dtype::F64, n, fields::f64s)?,
        clearance_cm: vec_of(f, Role::ClearanceCm, Dtype::F64, n, fields::f64s)?,
        shape_error_cm2: vec_of(f, Role::ShapeErrorCm2, Dtype::F64, n, fields::f64s)?,
        max_slope_rad: vec_of(f, Role::MaxSlopeRad, Dtype::F64, n, fields::f64s)?,
        exact_model: vec_of(f, Role::ExactModel, Dtype::Bool, n, fields::bools)?,
    }))
}
