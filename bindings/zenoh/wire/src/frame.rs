//! The frame: a fixed 40-byte little-endian header followed by typed array sections. Generic
//! over what the message kinds and array roles mean (those are the protocol's, see
//! [`crate::env`]); this module only guarantees that a decoded frame is well formed: every
//! length consistent, every section inside the payload, padding zero, nothing left over.
//!
//! ```text
//! header (40 bytes)
//!   0  magic        4 bytes  "IWRP"
//!   4  version      u16      PROTOCOL_VERSION
//!   6  kind         u8       message kind
//!   7  flags        u8       FLAG_REPLY | FLAG_ERROR | FLAG_OUTCOMES
//!   8  request_id   u64      echoed by the reply
//!  16  group_id     u64      0 when no group is concerned
//!  24  client_id    u64      the caller (owner of its groups)
//!  32  num_envs     u32      rows of the per-environment arrays (0 if none)
//!  36  sections     u16      number of sections that follow (≤ MAX_SECTIONS)
//!  38  reserved     u16      0
//! section (repeated)
//!   0  role u8, dtype u8, ndim u8 (≤ 4), reserved u8 (0)
//!   4  dims         ndim × u32, then zero padding to a multiple of 8 bytes
//!      data         prod(dims) × itemsize bytes, then zero padding to a multiple of 8
//! ```
//! Every section's data starts 8-byte aligned relative to the payload.

use crate::error::{WireError, WireResult};

/// The first four bytes of every frame.
pub const MAGIC: [u8; 4] = *b"IWRP";
/// The protocol version this crate speaks.
pub const PROTOCOL_VERSION: u16 = 1;
/// Length of the fixed header.
pub const HEADER_LEN: usize = 40;
/// Most sections in one frame.
pub const MAX_SECTIONS: usize = 24;
/// Most dimensions of one array.
pub const MAX_NDIM: usize = 4;
/// Default limit on a frame's size (bytes).
pub const DEFAULT_MAX_FRAME: usize = 64 << 20;

/// Header flag: the frame is a reply.
pub const FLAG_REPLY: u8 = 1;
/// Header flag: the frame is an error reply (one JSON section holding a [`WireError`]).
pub const FLAG_ERROR: u8 = 2;
/// Header flag of a step request: include the step's outcomes in the reply.
pub const FLAG_OUTCOMES: u8 = 4;
const KNOWN_FLAGS: u8 = FLAG_REPLY | FLAG_ERROR | FLAG_OUTCOMES;

/// Element type of an array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Dtype {
    /// Bytes (snapshots, frames).
    U8 = 1,
    /// Booleans, one byte each, 0 or 1.
    Bool = 2,
    /// Unsigned 32-bit integers.
    U32 = 3,
    /// Unsigned 64-bit integers (seeds, indices).
    U64 = 4,
    /// IEEE 754 single precision.
    F32 = 5,
    /// IEEE 754 double precision.
    F64 = 6,
    /// UTF-8 JSON text (one dimension: its length in bytes).
    Json = 7,
}

impl Dtype {
    /// The dtype of its wire code.
    pub fn from_code(code: u8) -> Option<Dtype> {
        Some(match code {
            1 => Dtype::U8,
            2 => Dtype::Bool,
            3 => Dtype::U32,
            4 => Dtype::U64,
            5 => Dtype::F32,
            6 => Dtype::F64,
            7 => Dtype::Json,
            _ => return None,
        })
    }

    /// Bytes per element.
    pub fn item_size(self) -> usize {
        match self {
            Dtype::U8 | Dtype::Bool | Dtype::Json => 1,
            Dtype::U32 | Dtype::F32 => 4,
            Dtype::U64 | Dtype::F64 => 8,
        }
    }

    /// numpy's name of the type (for messages).
    pub fn name(self) -> &'static str {
        match self {
            Dtype::U8 => "uint8",
            Dtype::Bool => "bool",
            Dtype::U32 => "uint32",
            Dtype::U64 => "uint64",
            Dtype::F32 => "float32",
            Dtype::F64 => "float64",
            Dtype::Json => "json",
        }
    }
}

/// The fixed header of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Header {
    /// Protocol version (always [`PROTOCOL_VERSION`] when encoding).
    pub version: u16,
    /// Message kind (its meaning is the protocol's).
    pub kind: u8,
    /// [`FLAG_REPLY`], [`FLAG_ERROR`], [`FLAG_OUTCOMES`].
    pub flags: u8,
    /// Chosen by the requester, echoed by the reply.
    pub request_id: u64,
    /// The group concerned (0: none).
    pub group_id: u64,
    /// The requesting client.
    pub client_id: u64,
    /// Rows of the per-environment arrays.
    pub num_envs: u32,
}

impl Header {
    /// A request header of `kind`.
    pub fn request(kind: u8, request_id: u64, group_id: u64, client_id: u64, num_envs: u32) -> Header {
        Header { version: PROTOCOL_VERSION, kind, flags: 0, request_id, group_id, client_id, num_envs }
    }

    /// The header of the reply to this request.
    pub fn reply(&self, num_envs: u32) -> Header {
        Header { version: PROTOCOL_VERSION, flags: FLAG_REPLY, num_envs, ..*self }
    }

    /// True for an error reply.
    pub fn is_error(&self) -> bool {
        self.flags & FLAG_ERROR != 0
    }
}

/// One decoded array: its role, type, shape and raw little-endian bytes (borrowed).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Section<'a> {
    /// What the array is (the protocol's role code).
    pub role: u8,
    /// Element type.
    pub dtype: Dtype,
    /// Shape (empty for a scalar).
    pub dims: Vec<u32>,
    /// `prod(dims) × item_size` bytes.
    pub data: &'a [u8],
}

impl Section<'_> {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.data.len() / self.dtype.item_size()
    }

    /// True if the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// A decoded frame, borrowing the payload.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The header.
    pub header: Header,
    /// The sections, in order.
    pub sections: Vec<Section<'a>>,
}

/// Bytes to the next multiple of 8.
fn padding(len: usize) -> usize {
    (8 - len % 8) % 8
}

/// A little-endian reader over a payload that names what it was reading when it ran out.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> WireResult<&'a [u8]> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or_else(|| {
            WireError::malformed(
                what,
                format!("truncated: needs {n} bytes at offset {}, the frame has {}", self.pos, self.bytes.len()),
            )
        })?;
        let out = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(out)
    }

    fn u8(&mut self, what: &str) -> WireResult<u8> {
        Ok(self.take(1, what)?[0])
    }

    fn u16(&mut self, what: &str) -> WireResult<u16> {
        Ok(u16::from_le_bytes(self.take(2, what)?.try_into().expect("2 bytes")))
    }

    fn u32(&mut self, what: &str) -> WireResult<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes")))
    }

    fn u64(&mut self, what: &str) -> WireResult<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().expect("8 bytes")))
    }

    fn zeros(&mut self, n: usize, what: &str) -> WireResult<()> {
        if self.take(n, what)?.iter().any(|&b| b != 0) {
            return Err(WireError::malformed(what, "padding bytes must be zero"));
        }
        Ok(())
    }
}

/// Decodes the header alone (what a router needs to dispatch a frame).
pub fn decode_header(bytes: &[u8]) -> WireResult<(Header, u16)> {
    use crate::error::ErrorCode;
    if bytes.len() < HEADER_LEN {
        return Err(WireError::malformed(
            "header",
            format!("truncated: a frame has at least {HEADER_LEN} bytes, got {}", bytes.len()),
        ));
    }
    let mut r = Reader { bytes, pos: 0 };
    if r.take(4, "header.magic")? != MAGIC {
        return Err(WireError::new(ErrorCode::BadMagic, "header.magic", "not an inchworm frame (magic is not IWRP)"));
    }
    let version = r.u16("header.version")?;
    if version != PROTOCOL_VERSION {
        return Err(WireError::new(
            ErrorCode::UnsupportedVersion,
            "header.version",
            format!("protocol version {version}; this peer speaks {PROTOCOL_VERSION}"),
        ));
    }
    let kind = r.u8("header.kind")?;
    let flags = r.u8("header.flags")?;
    if flags & !KNOWN_FLAGS != 0 {
        return Err(WireError::malformed("header.flags", format!("unknown flag bits {:#04x}", flags & !KNOWN_FLAGS)));
    }
    let (request_id, group_id, client_id) = (r.u64("header")?, r.u64("header")?, r.u64("header")?);
    let num_envs = r.u32("header.num_envs")?;
    let sections = r.u16("header.sections")?;
    if sections as usize > MAX_SECTIONS {
        return Err(WireError::malformed("header.sections", format!("{sections} sections, at most {MAX_SECTIONS}")));
    }
    r.zeros(2, "header.reserved")?;
    Ok((Header { version, kind, flags, request_id, group_id, client_id, num_envs }, sections))
}

/// The header fields of a frame that failed to decode, as far as they can be read (so an
/// error reply can echo the request's kind and id): the fields at their offsets when the frame
/// has the magic and a full header, else all zero.
pub fn salvage_header(bytes: &[u8]) -> Header {
    if bytes.len() < HEADER_LEN || bytes[..4] != MAGIC {
        return Header::default();
    }
    let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
    Header {
        version: u16::from_le_bytes([bytes[4], bytes[5]]),
        kind: bytes[6],
        flags: 0,
        request_id: u64_at(8),
        group_id: u64_at(16),
        client_id: u64_at(24),
        num_envs: u32::from_le_bytes(bytes[32..36].try_into().expect("4 bytes")),
    }
}

/// Decodes a whole frame of at most `max_len` bytes.
pub fn decode(bytes: &[u8], max_len: usize) -> WireResult<Frame<'_>> {
    if bytes.len() > max_len {
        return Err(WireError::new(
            crate::error::ErrorCode::PayloadTooLarge,
            "payload",
            format!("{} bytes, the limit is {max_len}", bytes.len()),
        ));
    }
    let (header, count) = decode_header(bytes)?;
    let mut r = Reader { bytes, pos: HEADER_LEN };
    let mut sections = Vec::with_capacity(count as usize);
    for k in 0..count {
        sections.push(decode_section(&mut r, k)?);
    }
    if r.pos != bytes.len() {
        return Err(WireError::malformed("payload", format!("{} bytes after the last section", bytes.len() - r.pos)));
    }
    Ok(Frame { header, sections })
}

fn decode_section<'a>(r: &mut Reader<'a>, k: u16) -> WireResult<Section<'a>> {
    use crate::error::ErrorCode;
    let what = format!("section {k}");
    let role = r.u8(&what)?;
    let code = r.u8(&what)?;
    let dtype = Dtype::from_code(code)
        .ok_or_else(|| WireError::new(ErrorCode::BadDtype, what.clone(), format!("unknown dtype code {code}")))?;
    let ndim = r.u8(&what)? as usize;
    if ndim > MAX_NDIM {
        return Err(WireError::new(ErrorCode::BadShape, what, format!("{ndim} dimensions, at most {MAX_NDIM}")));
    }
    r.zeros(1, &what)?;
    let mut dims = Vec::with_capacity(ndim);
    let mut count: u64 = 1;
    for _ in 0..ndim {
        let d = r.u32(&what)?;
        count = count.saturating_mul(u64::from(d));
        dims.push(d);
    }
    if dtype == Dtype::Json && ndim != 1 {
        return Err(WireError::new(ErrorCode::BadShape, what, "JSON text is one-dimensional"));
    }
    r.zeros(padding(4 + 4 * ndim), &what)?;
    let len = count.saturating_mul(dtype.item_size() as u64);
    let remaining = (r.bytes.len() - r.pos) as u64;
    if len > remaining {
        return Err(WireError::malformed(what, format!("truncated: {len} data bytes declared, {remaining} remain")));
    }
    let data = r.take(len as usize, &what)?;
    r.zeros(padding(data.len()), &what)?;
    if dtype == Dtype::Bool && data.iter().any(|&b| b > 1) {
        return Err(WireError::new(ErrorCode::BadDtype, what, "booleans must be 0 or 1"));
    }
    Ok(Section { role, dtype, dims, data })
}

/// Builds a frame section by section.
#[derive(Clone, Debug)]
pub struct FrameBuilder {
    bytes: Vec<u8>,
    sections: u16,
}

impl FrameBuilder {
    /// A frame with `header` and no sections yet; `capacity` is a hint (bytes).
    pub fn new(header: &Header, capacity: usize) -> FrameBuilder {
        let mut bytes = Vec::with_capacity(HEADER_LEN + capacity);
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
        bytes.push(header.kind);
        bytes.push(header.flags);
        bytes.extend_from_slice(&header.request_id.to_le_bytes());
        bytes.extend_from_slice(&header.group_id.to_le_bytes());
        bytes.extend_from_slice(&header.client_id.to_le_bytes());
        bytes.extend_from_slice(&header.num_envs.to_le_bytes());
        bytes.extend_from_slice(&[0; 4]); // section count (patched by `finish`) and reserved
        FrameBuilder { bytes, sections: 0 }
    }

    /// Appends a section whose data the closure writes (`len` bytes exactly).
    fn section(&mut self, role: u8, dtype: Dtype, dims: &[u32], write: impl FnOnce(&mut Vec<u8>)) -> &mut Self {
        assert!(dims.len() <= MAX_NDIM, "at most {MAX_NDIM} dimensions");
        assert!((self.sections as usize) < MAX_SECTIONS, "at most {MAX_SECTIONS} sections");
        self.bytes.extend_from_slice(&[role, dtype as u8, dims.len() as u8, 0]);
        for d in dims {
            self.bytes.extend_from_slice(&d.to_le_bytes());
        }
        self.bytes.resize(self.bytes.len() + padding(4 + 4 * dims.len()), 0);
        let start = self.bytes.len();
        write(&mut self.bytes);
        let len = self.bytes.len() - start;
        let expected = dims.iter().map(|&d| d as usize).product::<usize>() * dtype.item_size();
        assert_eq!(len, expected, "section data does not match its shape");
        self.bytes.resize(self.bytes.len() + padding(len), 0);
        self.sections += 1;
        self
    }

    /// Appends a float32 array.
    pub fn f32s(&mut self, role: u8, dims: &[u32], values: &[f32]) -> &mut Self {
        self.section(role, Dtype::F32, dims, |b| values.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes())))
    }

    /// Appends a float64 array.
    pub fn f64s(&mut self, role: u8, dims: &[u32], values: &[f64]) -> &mut Self {
        self.section(role, Dtype::F64, dims, |b| values.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes())))
    }

    /// Appends a u64 array.
    pub fn u64s(&mut self, role: u8, dims: &[u32], values: &[u64]) -> &mut Self {
        self.section(role, Dtype::U64, dims, |b| values.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes())))
    }

    /// Appends a u32 array.
    pub fn u32s(&mut self, role: u8, dims: &[u32], values: &[u32]) -> &mut Self {
        self.section(role, Dtype::U32, dims, |b| values.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes())))
    }

    /// Appends a boolean array.
    pub fn bools(&mut self, role: u8, dims: &[u32], values: &[bool]) -> &mut Self {
        self.section(role, Dtype::Bool, dims, |b| b.extend(values.iter().map(|&v| u8::from(v))))
    }

    /// Appends a byte array.
    pub fn bytes(&mut self, role: u8, dims: &[u32], values: &[u8]) -> &mut Self {
        self.section(role, Dtype::U8, dims, |b| b.extend_from_slice(values))
    }

    /// Appends JSON text.
    pub fn json(&mut self, role: u8, text: &str) -> &mut Self {
        self.section(role, Dtype::Json, &[text.len() as u32], |b| b.extend_from_slice(text.as_bytes()))
    }

    /// The encoded frame.
    pub fn finish(&mut self) -> Vec<u8> {
        self.bytes[36..38].copy_from_slice(&self.sections.to_le_bytes());
        std::mem::take(&mut self.bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorCode;

    fn sample() -> Vec<u8> {
        let h = Header::request(4, 7, 9, 11, 2);
        FrameBuilder::new(&h, 64)
            .f32s(2, &[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, f32::MIN_POSITIVE])
            .bools(5, &[2], &[true, false])
            .json(1, "{\"a\":1}")
            .finish()
    }

    #[test]
    fn frames_round_trip_with_aligned_sections() {
        let bytes = sample();
        assert_eq!(bytes.len() % 8, 0);
        let f = decode(&bytes, DEFAULT_MAX_FRAME).unwrap();
        assert_eq!(f.header, Header::request(4, 7, 9, 11, 2));
        assert_eq!(f.sections.len(), 3);
        assert_eq!((f.sections[0].role, f.sections[0].dtype, f.sections[0].dims.clone()), (2, Dtype::F32, vec![2, 3]));
        assert_eq!(f.sections[0].data.len(), 24);
        assert_eq!(f.sections[1].data, &[1, 0]);
        assert_eq!(f.sections[2].data, b"{\"a\":1}");
        let offset = f.sections[0].data.as_ptr() as usize - bytes.as_ptr() as usize;
        assert_eq!(offset % 8, 0);
    }

    #[test]
    fn every_truncation_is_a_typed_error() {
        let bytes = sample();
        for len in 0..bytes.len() {
            let e = decode(&bytes[..len], DEFAULT_MAX_FRAME).unwrap_err();
            assert_eq!(e.code, ErrorCode::Malformed, "length {len}: {e}");
        }
    }

    #[test]
    fn header_fields_are_checked() {
        let good = sample();
        let mut b = good.clone();
        b[0] = b'X';
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::BadMagic);
        let mut b = good.clone();
        b[4] = 2;
        let e = decode(&b, DEFAULT_MAX_FRAME).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::UnsupportedVersion, Some("header.version")));
        let mut b = good.clone();
        b[7] = 0x80;
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().field.as_deref(), Some("header.flags"));
        let mut b = good.clone();
        b[38] = 1;
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().field.as_deref(), Some("header.reserved"));
        let mut b = good.clone();
        b.extend_from_slice(&[0; 8]);
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().field.as_deref(), Some("payload"));
        assert_eq!(decode(&good, 16).unwrap_err().code, ErrorCode::PayloadTooLarge);
    }

    #[test]
    fn sections_are_checked() {
        let good = sample();
        let mut b = good.clone();
        b[HEADER_LEN + 1] = 99; // dtype of section 0
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::BadDtype);
        let mut b = good.clone();
        b[HEADER_LEN + 2] = 5; // ndim
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::BadShape);
        let mut b = good.clone();
        b[HEADER_LEN + 4..HEADER_LEN + 8].copy_from_slice(&u32::MAX.to_le_bytes()); // huge dim
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::Malformed);
        let bool_data = HEADER_LEN + 16 + 24 + 8;
        let mut b = good.clone();
        b[bool_data] = 2;
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::BadDtype);
        let mut b = good;
        b[bool_data + 3] = 1; // padding after the two booleans
        assert_eq!(decode(&b, DEFAULT_MAX_FRAME).unwrap_err().code, ErrorCode::Malformed);
    }
}
