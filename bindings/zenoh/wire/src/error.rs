//! Typed errors of the protocol: what every failure reply carries (a code a program can
//! match, a message a person can read, and the field it concerns), in the style of
//! dm_env_rpc's status codes. They travel as JSON inside an error frame.

use serde::{Deserialize, Serialize};
use std::fmt;

/// What kind of failure a reply reports. Stable names on the wire (`snake_case`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum ErrorCode {
    /// The bytes are not a frame: too short, inconsistent lengths, bad padding.
    Malformed,
    /// The frame does not start with the protocol's magic bytes.
    BadMagic,
    /// The frame's protocol version is not the one this peer speaks.
    UnsupportedVersion,
    /// The message kind is unknown, or not valid where it was sent.
    BadKind,
    /// An array has the wrong element type.
    BadDtype,
    /// An array has the wrong shape (or disagrees with the header's `num_envs`).
    BadShape,
    /// A float that must be finite is NaN or infinite.
    NonFinite,
    /// A required array or JSON key is missing.
    MissingField,
    /// An array appears twice, or one that the message kind does not take.
    UnexpectedField,
    /// The payload exceeds the configured size limit.
    PayloadTooLarge,
    /// A value is out of its domain (an environment option, a seed, an index).
    InvalidArgument,
    /// The task name is not one the server hosts.
    UnknownTask,
    /// No group with this id exists (never made, closed, reaped, or the server restarted).
    UnknownGroup,
    /// The group belongs to another client.
    NotOwner,
    /// The episode of a sub-environment has ended and autoreset is disabled.
    EpisodeEnded,
    /// A limit of the server was reached (groups per client, environments per server).
    LimitExceeded,
    /// The group is busy with earlier requests; retry later.
    Busy,
    /// The request waited longer than the server's request timeout.
    Timeout,
    /// The server is shutting down.
    ShuttingDown,
    /// The operation is not supported.
    Unsupported,
    /// A failure inside the server (a bug: please report it).
    Internal,
}

impl ErrorCode {
    /// The code's wire name (`"bad_shape"`, …).
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::Malformed => "malformed",
            ErrorCode::BadMagic => "bad_magic",
            ErrorCode::UnsupportedVersion => "unsupported_version",
            ErrorCode::BadKind => "bad_kind",
            ErrorCode::BadDtype => "bad_dtype",
            ErrorCode::BadShape => "bad_shape",
            ErrorCode::NonFinite => "non_finite",
            ErrorCode::MissingField => "missing_field",
            ErrorCode::UnexpectedField => "unexpected_field",
            ErrorCode::PayloadTooLarge => "payload_too_large",
            ErrorCode::InvalidArgument => "invalid_argument",
            ErrorCode::UnknownTask => "unknown_task",
            ErrorCode::UnknownGroup => "unknown_group",
            ErrorCode::NotOwner => "not_owner",
            ErrorCode::EpisodeEnded => "episode_ended",
            ErrorCode::LimitExceeded => "limit_exceeded",
            ErrorCode::Busy => "busy",
            ErrorCode::Timeout => "timeout",
            ErrorCode::ShuttingDown => "shutting_down",
            ErrorCode::Unsupported => "unsupported",
            ErrorCode::Internal => "internal",
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A typed protocol error: the body of every error reply.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("{code}{}: {message}", field.as_ref().map(|f| format!(" ({f})")).unwrap_or_default())]
pub struct WireError {
    /// What kind of failure.
    pub code: ErrorCode,
    /// What went wrong, for a person.
    pub message: String,
    /// The field, array or option concerned (`"actions"`, `"header.version"`, `"option 'substeps'"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

impl WireError {
    /// An error of `code` about `field`.
    pub fn new(code: ErrorCode, field: impl Into<String>, message: impl Into<String>) -> WireError {
        WireError { code, message: message.into(), field: Some(field.into()) }
    }

    /// An error of `code` that concerns no single field.
    pub fn general(code: ErrorCode, message: impl Into<String>) -> WireError {
        WireError { code, message: message.into(), field: None }
    }

    /// A malformed-frame error about `field`.
    pub fn malformed(field: impl Into<String>, message: impl Into<String>) -> WireError {
        WireError::new(ErrorCode::Malformed, field, message)
    }
}

/// The result type of the codec.
pub type WireResult<T> = Result<T, WireError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_serialise_under_their_wire_names() {
        for code in [ErrorCode::BadShape, ErrorCode::NotOwner, ErrorCode::UnsupportedVersion, ErrorCode::Internal] {
            let json = serde_json::to_string(&code).unwrap();
            assert_eq!(json, format!("\"{}\"", code.name()));
            assert_eq!(serde_json::from_str::<ErrorCode>(&json).unwrap(), code);
        }
    }

    #[test]
    fn errors_name_their_field_when_displayed() {
        let e = WireError::new(ErrorCode::NonFinite, "actions[2][0]", "NaN is not a finite number");
        assert_eq!(e.to_string(), "non_finite (actions[2][0]): NaN is not a finite number");
        let json = serde_json::to_string(&e).unwrap();
        assert_eq!(serde_json::from_str::<WireError>(&json).unwrap(), e);
        let g = WireError::general(ErrorCode::ShuttingDown, "bye");
        assert!(!serde_json::to_string(&g).unwrap().contains("field"));
    }
}
