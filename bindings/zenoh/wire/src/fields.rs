//! Typed access to a decoded frame's sections: each role at most once, with the dtype and
//! shape its message requires, every float finite where it must be; sections a message does
//! not take are an error, never ignored.

use crate::error::{ErrorCode, WireError, WireResult};
use crate::frame::{Dtype, Frame, Section};
use crate::protocol::Role;

/// The sections of one frame by role, taken one at a time.
pub(crate) struct Fields<'a> {
    sections: Vec<(Role, Section<'a>)>,
}

impl<'a> Fields<'a> {
    /// The frame's sections; unknown or repeated roles are errors.
    pub(crate) fn new(frame: Frame<'a>) -> WireResult<Fields<'a>> {
        let mut sections: Vec<(Role, Section<'a>)> = Vec::with_capacity(frame.sections.len());
        for (k, s) in frame.sections.into_iter().enumerate() {
            let role = Role::from_code(s.role).ok_or_else(|| {
                WireError::new(ErrorCode::UnexpectedField, format!("section {k}"), format!("unknown role {}", s.role))
            })?;
            if sections.iter().any(|(r, _)| *r == role) {
                return Err(WireError::new(ErrorCode::UnexpectedField, role.name(), "appears twice"));
            }
            sections.push((role, s));
        }
        Ok(Fields { sections })
    }

    /// The section of `role` if present, checked to be of `dtype`.
    pub(crate) fn take(&mut self, role: Role, dtype: Dtype) -> WireResult<Option<Section<'a>>> {
        let Some(at) = self.sections.iter().position(|(r, _)| *r == role) else { return Ok(None) };
        let (_, s) = self.sections.remove(at);
        if s.dtype != dtype {
            return Err(WireError::new(
                ErrorCode::BadDtype,
                role.name(),
                format!("is {}, expected {}", s.dtype.name(), dtype.name()),
            ));
        }
        Ok(Some(s))
    }

    /// The section of `role`, which must be present.
    pub(crate) fn require(&mut self, role: Role, dtype: Dtype) -> WireResult<Section<'a>> {
        self.take(role, dtype)?
            .ok_or_else(|| WireError::new(ErrorCode::MissingField, role.name(), "is required by this message"))
    }

    /// Errors if a section was not taken.
    pub(crate) fn finish(self) -> WireResult<()> {
        match self.sections.first() {
            None => Ok(()),
            Some((role, _)) => {
                Err(WireError::new(ErrorCode::UnexpectedField, role.name(), "is not part of this message"))
            }
        }
    }
}

/// Checks `s`'s shape against `expected` (`None` entries: any size ≥ 1).
pub(crate) fn check_dims(s: &Section<'_>, role: Role, expected: &[Option<u32>]) -> WireResult<()> {
    let ok = s.dims.len() == expected.len()
        && s.dims.iter().zip(expected).all(|(&d, e)| match e {
            Some(x) => d == *x,
            None => d >= 1,
        });
    if !ok {
        let want: Vec<String> = expected.iter().map(|e| e.map_or("k".to_string(), |x| x.to_string())).collect();
        return Err(WireError::new(
            ErrorCode::BadShape,
            role.name(),
            format!("has shape {:?}, expected ({})", s.dims, want.join(", ")),
        ));
    }
    Ok(())
}

/// Little-endian float32 values.
pub(crate) fn f32s(s: &Section<'_>) -> Vec<f32> {
    s.data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))).collect()
}

/// Little-endian float64 values.
pub(crate) fn f64s(s: &Section<'_>) -> Vec<f64> {
    s.data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect()
}

/// Little-endian u64 values.
pub(crate) fn u64s(s: &Section<'_>) -> Vec<u64> {
    s.data.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect()
}

/// Little-endian u32 values.
pub(crate) fn u32s(s: &Section<'_>) -> Vec<u32> {
    s.data.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes"))).collect()
}

/// Booleans (the frame decoder has checked they are 0 or 1).
pub(crate) fn bools(s: &Section<'_>) -> Vec<bool> {
    s.data.iter().map(|&b| b == 1).collect()
}

/// Errors naming the first non-finite entry of a `rows × cols` array.
pub(crate) fn check_finite(values: &[f32], cols: usize, role: Role) -> WireResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(WireError::new(
            ErrorCode::NonFinite,
            format!("{}[{}][{}]", role.name(), k / cols.max(1), k % cols.max(1)),
            format!("{} is not a finite number", values[k]),
        )),
    }
}

/// Parses a JSON section into `T`, naming the role on error.
pub(crate) fn json<T: serde::de::DeserializeOwned>(s: &Section<'_>, role: Role) -> WireResult<T> {
    let text = std::str::from_utf8(s.data)
        .map_err(|e| WireError::new(ErrorCode::Malformed, role.name(), format!("is not UTF-8: {e}")))?;
    serde_json::from_str(text).map_err(|e| WireError::new(ErrorCode::InvalidArgument, role.name(), e.to_string()))
}
