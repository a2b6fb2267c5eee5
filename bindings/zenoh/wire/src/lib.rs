//! # inchworm-wire
//!
//! The messages of inchworm's remote protocol, with no transport and no physics: a versioned
//! 40-byte binary header followed by raw little-endian arrays ([`frame`]), the environment
//! protocol's requests and replies on top ([`protocol`], [`reply`]), the JSON of the spec and
//! of `make` ([`meta`]) and typed errors ([`error`]). The Zenoh server and client
//! (`inchworm-serve`, `inchworm-zenoh`) and the hardware adapter share it; a client in another
//! language needs only the layout documented in [`frame`] and [`protocol`].
//!
//! ```
//! use inchworm_wire::{decode_request, Header, Request, DEFAULT_MAX_FRAME};
//! let header = Header::request(0, 1, 42, 7, 2);
//! let step = Request::Step { actions: vec![0.5; 10], action_len: 5, want_outcomes: false };
//! let bytes = step.encode(&header);
//! let (h, decoded) = decode_request(&bytes, DEFAULT_MAX_FRAME).unwrap();
//! assert_eq!((h.group_id, decoded), (42, step));
//! ```

pub mod error;
mod fields;
pub mod frame;
pub mod meta;
pub mod protocol;
pub mod reply;

pub use error::{ErrorCode, WireError, WireResult};
pub use frame::{Header, DEFAULT_MAX_FRAME, PROTOCOL_VERSION};
pub use meta::{BoxSpec, BuildSpec, GroupInfo, LimitsSpec, MakeRequest, OptionSpec, ServerSpec, TaskSpec};
pub use protocol::{decode_request, Kind, Rejected, Request, Role};
pub use reply::{decode_reply, encode_error, Outcomes, Reply, StepReply};
