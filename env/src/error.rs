//! The one error type of the crate: every bad input names what was wrong and where.
//!
//! The enum is `#[non_exhaustive]`: transports, hardware and interlocks add their kinds of
//! failure here rather than inventing error types of their own, and callers match with a
//! wildcard arm. Errors that wrap a lower-level one (an I/O error, a decoder's error) keep it
//! as their [`std::error::Error::source`], so `anyhow`-style reporters print the whole chain.

use std::fmt;

/// Everything that can go wrong in the model, the simulator, the file readers and the plants.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A value handed to an API is out of its domain (NaN, infinite, negative length, wrong count).
    #[error("invalid {what}: {detail}")]
    InvalidInput {
        /// What the value is, e.g. `voltage V3` or `cell 2 bending stiffness`.
        what: String,
        /// Why it is rejected.
        detail: String,
    },
    /// A file (robot, roof, gait, measurement) is malformed.
    #[error("{path}: {detail}")]
    File {
        /// The file, as given by the user.
        path: String,
        /// What is wrong, naming the key, line or column.
        detail: String,
    },
    /// A file could not be opened, read or written.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The file, as given by the user.
        path: String,
        /// What was attempted (`read`, `write`, `create`).
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The shape solver stopped before it met its tolerances.
    #[error("shape solver did not converge: {0}")]
    NonConvergence(String),
    /// The problem has no static equilibrium (nothing holds the beam, or it is squeezed
    /// between ground and roof with no room).
    #[error("no static equilibrium: {0}")]
    NoEquilibrium(String),
    /// A plant cannot do what was asked of it (a snapshot of real hardware, a phase ramp
    /// on a plant that only takes single commands).
    #[error("{plant} does not support {what}")]
    Unsupported {
        /// The plant, by name.
        plant: String,
        /// The operation.
        what: String,
    },
    /// A message between processes could not be sent, or what arrived is malformed.
    #[error("transport {peer}: {detail}")]
    Transport {
        /// The endpoint, key or peer concerned.
        peer: String,
        /// What went wrong.
        detail: String,
    },
    /// A peer did not answer in time.
    #[error("timeout after {seconds:.3} s waiting for {what}")]
    Timeout {
        /// What was awaited (a reply, a frame, an acknowledgement).
        what: String,
        /// How long was waited (s).
        seconds: f64,
    },
    /// A safety interlock stopped the plant (e-stop, stale vision, an unacknowledged
    /// command); the plant has been driven to its safe state.
    #[error("interlock {interlock}: {detail}")]
    Interlock {
        /// Which interlock tripped.
        interlock: String,
        /// Why.
        detail: String,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(what: impl fmt::Display, detail: impl fmt::Display) -> Self {
        Error::InvalidInput { what: what.to_string(), detail: detail.to_string() }
    }

    /// Shorthand for [`Error::File`].
    pub fn file(path: impl fmt::Display, detail: impl fmt::Display) -> Self {
        Error::File { path: path.to_string(), detail: detail.to_string() }
    }

    /// Shorthand for [`Error::Io`]: `action` (`"read"`, `"write"`, …) on `path` failed.
    pub fn io(path: impl fmt::Display, action: &'static str, source: std::io::Error) -> Self {
        Error::Io { path: path.to_string(), action, source }
    }

    /// Shorthand for [`Error::Transport`].
    pub fn transport(peer: impl fmt::Display, detail: impl fmt::Display) -> Self {
        Error::Transport { peer: peer.to_string(), detail: detail.to_string() }
    }

    /// Shorthand for [`Error::Unsupported`].
    pub fn unsupported(plant: impl fmt::Display, what: impl fmt::Display) -> Self {
        Error::Unsupported { plant: plant.to_string(), what: what.to_string() }
    }

    /// True if the error is the caller's input (bad value, malformed or unreadable file),
    /// not a failure of the model or of a plant.
    pub fn is_input(&self) -> bool {
        matches!(self, Error::InvalidInput { .. } | Error::File { .. } | Error::Io { .. })
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite, naming it in the error.
pub fn finite(what: impl fmt::Display, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(what, format!("{value} is not a finite number")))
    }
}

/// Reads the file at `path` to a string; an error names the file and keeps the OS error.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path.display(), "read", e))
}

/// Writes `contents` to the file at `path`; an error names the file and keeps the OS error.
pub fn write_file(path: &std::path::Path, contents: impl AsRef<[u8]>) -> Result<()> {
    std::fs::write(path, contents).map_err(|e| Error::io(path.display(), "write", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn io_errors_keep_their_source_and_name_the_file() {
        let e = read_text(std::path::Path::new("/nonexistent/robot.toml")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/robot.toml: cannot read: "), "{e}");
        let source = std::error::Error::source(&e).expect("an I/O error has a source");
        let io = source.downcast_ref::<std::io::Error>().expect("the source is the OS error");
        assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
        assert!(e.is_input());
    }
}
