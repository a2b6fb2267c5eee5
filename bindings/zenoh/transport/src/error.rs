//! The client's error: the server's typed error, a timeout, a transport failure or a bad
//! configuration. (The client does not link the physics core, so it cannot use
//! `inchworm::Error`; the variants mirror its `Transport` and `Timeout` kinds, and the server
//! maps the core's errors onto [`WireError`] codes.)

use inchworm_wire::{ErrorCode, WireError};

/// What can go wrong talking to an inchworm server.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RemoteError {
    /// The server answered with a typed error.
    #[error("server {server}: {error}")]
    Server {
        /// The server's id.
        server: String,
        /// Its error.
        error: WireError,
    },
    /// No reply within the timeout.
    #[error("timeout after {seconds:.3} s waiting for {what}")]
    Timeout {
        /// What was awaited.
        what: String,
        /// How long was waited (s).
        seconds: f64,
    },
    /// The network failed, nobody answered, or the answer was garbled.
    #[error("transport {peer}: {detail}")]
    Transport {
        /// The endpoint, key or server concerned.
        peer: String,
        /// What went wrong.
        detail: String,
    },
    /// A value handed to the client is wrong (an action batch of the wrong length).
    #[error("invalid {what}: {detail}")]
    InvalidInput {
        /// What the value is.
        what: String,
        /// Why it is rejected.
        detail: String,
    },
    /// A configuration value or file is wrong.
    #[error("invalid {what}: {detail}")]
    Config {
        /// The setting or file.
        what: String,
        /// Why.
        detail: String,
    },
}

impl RemoteError {
    /// Shorthand for [`RemoteError::Transport`].
    pub fn transport(peer: impl std::fmt::Display, detail: impl std::fmt::Display) -> RemoteError {
        RemoteError::Transport { peer: peer.to_string(), detail: detail.to_string() }
    }

    /// Shorthand for [`RemoteError::Config`].
    pub fn config(what: impl std::fmt::Display, detail: impl std::fmt::Display) -> RemoteError {
        RemoteError::Config { what: what.to_string(), detail: detail.to_string() }
    }

    /// Shorthand for [`RemoteError::InvalidInput`].
    pub fn invalid(what: impl std::fmt::Display, detail: impl std::fmt::Display) -> RemoteError {
        RemoteError::InvalidInput { what: what.to_string(), detail: detail.to_string() }
    }

    /// The server's error code, if the server answered with one.
    pub fn code(&self) -> Option<ErrorCode> {
        match self {
            RemoteError::Server { error, .. } => Some(error.code),
            _ => None,
        }
    }

    /// True if the group is gone on the server's side (the server restarted, reaped it, or
    /// shut down): make a new group to continue.
    pub fn group_lost(&self) -> bool {
        matches!(self.code(), Some(ErrorCode::UnknownGroup | ErrorCode::ShuttingDown))
            || matches!(self, RemoteError::Transport { .. })
    }
}

/// The client's result type.
pub type RemoteResult<T> = Result<T, RemoteError>;
