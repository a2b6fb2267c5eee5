//! Core errors as Python exceptions: bad inputs and malformed files are `ValueError`, a file
//! that cannot be opened `FileNotFoundError`/`PermissionError`/`OSError` (as `open()` raises),
//! an operation a plant cannot do `NotImplementedError`, a timeout `TimeoutError`, a transport
//! failure `ConnectionError`, model failures and interlocks `RuntimeError`.

use inchworm::Error;
use pyo3::exceptions::{
    PyConnectionError, PyFileNotFoundError, PyNotImplementedError, PyOSError, PyPermissionError, PyRuntimeError,
    PyTimeoutError, PyValueError,
};
use pyo3::PyErr;

/// The Python exception of a core error.
pub fn to_py(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::InvalidInput { .. } | Error::File { .. } => PyValueError::new_err(message),
        Error::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
            _ => PyOSError::new_err(message),
        },
        Error::Unsupported { .. } => PyNotImplementedError::new_err(message),
        Error::Timeout { .. } => PyTimeoutError::new_err(message),
        Error::Transport { .. } => PyConnectionError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// Shorthand: `result.map_err(to_py)`.
pub trait IntoPyResult<T> {
    /// Converts the error.
    fn py(self) -> pyo3::PyResult<T>;
}

impl<T> IntoPyResult<T> for inchworm::Result<T> {
    fn py(self) -> pyo3::PyResult<T> {
        self.map_err(to_py)
    }
}
