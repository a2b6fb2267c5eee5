//! Typed access to the sections of one decoded rig message: each role at most once, with
//! the dtype and shape the message requires, floats finite where they must be, nothing
//! unknown left over. Errors name the message and field (`frame.points[3]`).

use crate::protocol::role_name;
use inchworm_wire::frame::{Dtype, Section};
use inchworm_wire::{ErrorCode, WireError, WireResult};

/// The sections of one decoded message, taken by role with their dtype and shape checked.
pub(crate) struct Sections<'a> {
    message: &'static str,
    list: Vec<Section<'a>>,
}

impl<'a> Sections<'a> {
    pub(crate) fn new(message: &'static str, list: Vec<Section<'a>>) -> WireResult<Sections<'a>> {
        for (k, s) in list.iter().enumerate() {
            if list[..k].iter().any(|o| o.role == s.role) {
                return Err(WireError::new(
                    ErrorCode::UnexpectedField,
                    format!("{message}.{}", role_name(s.role)),
                    "appears twice",
                ));
            }
        }
        Ok(Sections { message, list })
    }

    pub(crate) fn field(&self, role: u8) -> String {
        format!("{}.{}", self.message, role_name(role))
    }

    /// The section of `role` if present, of `dtype` and of shape `dims` (`None`: any ≥ 1).
    pub(crate) fn take(&mut self, role: u8, dtype: Dtype, dims: &[Option<u32>]) -> WireResult<Option<Section<'a>>> {
        let Some(at) = self.list.iter().position(|s| s.role == role) else { return Ok(None) };
        let s = self.list.remove(at);
        if s.dtype != dtype {
            let detail = format!("is {}, expected {}", s.dtype.name(), dtype.name());
            return Err(WireError::new(ErrorCode::BadDtype, self.field(role), detail));
        }
        let fits = s.dims.len() == dims.len() && s.dims.iter().zip(dims).all(|(&d, e)| e.map_or(d >= 1, |x| d == x));
        if !fits {
            let want: Vec<String> = dims.iter().map(|e| e.map_or("k".into(), |x| x.to_string())).collect();
            let detail = format!("has shape {:?}, expected ({})", s.dims, want.join(", "));
            return Err(WireError::new(ErrorCode::BadShape, self.field(role), detail));
        }
        Ok(Some(s))
    }

    pub(crate) fn require(&mut self, role: u8, dtype: Dtype, dims: &[Option<u32>]) -> WireResult<Section<'a>> {
        self.take(role, dtype, dims)?
            .ok_or_else(|| WireError::new(ErrorCode::MissingField, self.field(role), "is required by this message"))
    }

    /// Float values of `role`, every one finite unless `nan_ok` lists its index.
    pub(crate) fn floats(&mut self, role: u8, dims: &[Option<u32>], nan_ok: &[usize]) -> WireResult<Option<Vec<f64>>> {
        let Some(s) = self.take(role, Dtype::F64, dims)? else { return Ok(None) };
        let values: Vec<f64> =
            s.data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        if let Some(k) = values.iter().enumerate().position(|(k, v)| !v.is_finite() && !nan_ok.contains(&k)) {
            let detail = format!("{} is not a finite number", values[k]);
            return Err(WireError::new(ErrorCode::NonFinite, format!("{}[{k}]", self.field(role)), detail));
        }
        Ok(Some(values))
    }

    pub(crate) fn required_floats(&mut self, role: u8, dims: &[Option<u32>]) -> WireResult<Vec<f64>> {
        self.floats(role, dims, &[])?
            .ok_or_else(|| WireError::new(ErrorCode::MissingField, self.field(role), "is required by this message"))
    }

    pub(crate) fn finish(self) -> WireResult<()> {
        match self.list.first() {
            None => Ok(()),
            Some(s) => Err(WireError::new(
                ErrorCode::UnexpectedField,
                format!("{}.{}", self.message, role_name(s.role)),
                "is not part of this message",
            )),
        }
    }
}
