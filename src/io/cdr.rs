//! A small CDR (OMG XCDR1, as ROS 2 writes it) reader and writer for the few message types of
//! [`super::ros`]: primitives aligned to their size relative to the end of the 4-byte
//! encapsulation header, strings as a `u32` length that counts the terminating NUL, sequences
//! as a `u32` count. Little- and big-endian payloads are read; little-endian is written (what
//! every ROS 2 middleware writes on x86 and ARM).
//!
//! Checked against bytes written by an independent encoder (Python `mcap-ros2-support`):
//! `tests/cpu/io/ros.rs` and the fixture script in `tests/fixtures/io/`.

use std::fmt;

/// Where a payload broke: the byte offset (after the encapsulation header) and the field.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CdrError {
    /// Byte offset into the payload, counted after the 4-byte header.
    pub offset: usize,
    /// The field being read, e.g. `name[3]`.
    pub field: String,
    /// What was wrong.
    pub reason: String,
}

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "field '{}' at byte {}: {}",
            self.field, self.offset, self.reason
        )
    }
}

/// Result of a CDR read.
pub type CdrResult<T> = std::result::Result<T, CdrError>;

/// Reads one CDR payload.
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> CdrReader<'a> {
    /// A reader over `bytes`, which start with the encapsulation header: `00 00` (CDR, big
    /// endian) or `00 01` (CDR, little endian), then two option bytes.
    pub fn new(bytes: &'a [u8]) -> CdrResult<Self> {
        let err = |reason: String| CdrError {
            offset: 0,
            field: "encapsulation header".into(),
            reason,
        };
        if bytes.len() < 4 {
            return Err(err(format!(
                "payload of {} bytes is shorter than the 4-byte header",
                bytes.len()
            )));
        }
        let little = match (bytes[0], bytes[1]) {
            (0, 0) => false,
            (0, 1) => true,
            (a, b) => {
                return Err(err(format!(
                    "kind {a:#04x} {b:#04x} is not plain CDR (00 00 or 00 01); \
                     parameter lists and XCDR2 are not supported"
                )))
            }
        };
        Ok(Self {
            body: &bytes[4..],
            pos: 0,
            little,
        })
    }

    fn fail<T>(&self, field: &str, reason: impl Into<String>) -> CdrResult<T> {
        Err(CdrError {
            offset: self.pos,
            field: field.into(),
            reason: reason.into(),
        })
    }

    fn take<const N: usize>(&mut self, field: &str) -> CdrResult<[u8; N]> {
        // Primitives are aligned to their own size (at most 8) from the start of the body.
        let aligned = self.pos.next_multiple_of(N.min(8));
        if aligned + N > self.body.len() {
            return self.fail(
                field,
                format!(
                    "the payload ends ({} bytes) before this {N}-byte value",
                    self.body.len()
                ),
            );
        }
        let mut out = [0u8; N];
        out.copy_from_slice(&self.body[aligned..aligned + N]);
        if !self.little {
            out.reverse();
        }
        self.pos = aligned + N;
        Ok(out)
    }

    /// A `bool` (one byte, 0 or 1).
    pub fn bool(&mut self, field: &str) -> CdrResult<bool> {
        match self.take::<1>(field)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => self.fail(field, format!("byte {b} is not a bool (0 or 1)")),
        }
    }

    /// An `int32`.
    pub fn i32(&mut self, field: &str) -> CdrResult<i32> {
        Ok(i32::from_le_bytes(self.take(field)?))
    }

    /// A `uint32`.
    pub fn u32(&mut self, field: &str) -> CdrResult<u32> {
        Ok(u32::from_le_bytes(self.take(field)?))
    }

    /// A `float32`.
    pub fn f32(&mut self, field: &str) -> CdrResult<f32> {
        Ok(f32::from_le_bytes(self.take(field)?))
    }

    /// A `float64`.
    pub fn f64(&mut self, field: &str) -> CdrResult<f64> {
        Ok(f64::from_le_bytes(self.take(field)?))
    }

    /// A sequence count, checked against the bytes left (`min_size` bytes per element), so
    /// that a corrupt count cannot ask for gigabytes.
    pub fn count(&mut self, field: &str, min_size: usize) -> CdrResult<usize> {
        let n = self.u32(field)? as usize;
        let left = self.body.len() - self.pos;
        if n.saturating_mul(min_size.max(1)) > left {
            return self.fail(
                field,
                format!("a sequence of {n} elements cannot fit the {left} bytes left"),
            );
        }
        Ok(n)
    }

    /// A `string`: length with the NUL, UTF-8 bytes, NUL.
    pub fn string(&mut self, field: &str) -> CdrResult<String> {
        let len = self.count(field, 1)?;
        if len == 0 {
            return self.fail(field, "string length 0 (it must count the terminating NUL)");
        }
        let bytes = &self.body[self.pos..self.pos + len];
        if bytes[len - 1] != 0 {
            return self.fail(field, "string is not NUL-terminated");
        }
        let text = std::str::from_utf8(&bytes[..len - 1])
            .map_err(|e| CdrError {
                offset: self.pos,
                field: field.into(),
                reason: format!("string is not UTF-8: {e}"),
            })?
            .to_owned();
        self.pos += len;
        Ok(text)
    }

    /// A `string[]`.
    pub fn strings(&mut self, field: &str) -> CdrResult<Vec<String>> {
        let n = self.count(field, 5)?;
        (0..n)
            .map(|i| self.string(&format!("{field}[{i}]")))
            .collect()
    }

    /// A `float64[]`.
    pub fn f64s(&mut self, field: &str) -> CdrResult<Vec<f64>> {
        let n = self.count(field, 8)?;
        (0..n).map(|i| self.f64(&format!("{field}[{i}]"))).collect()
    }

    /// Bytes not read (trailing padding of at most 3 bytes is normal).
    pub fn remaining(&self) -> usize {
        self.body.len() - self.pos
    }
}

/// Writes one little-endian CDR payload, header included.
#[derive(Debug, Clone)]
pub struct CdrWriter {
    bytes: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// An empty payload: the header `00 01 00 00`.
    pub fn new() -> Self {
        Self {
            bytes: vec![0, 1, 0, 0],
        }
    }

    fn align(&mut self, n: usize) {
        let body = self.bytes.len() - 4;
        self.bytes.resize(4 + body.next_multiple_of(n), 0);
    }

    /// A `bool`.
    pub fn bool(&mut self, v: bool) {
        self.bytes.push(u8::from(v));
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// A `string` (length with the NUL). Panics only for strings over 4 GiB.
    pub fn string(&mut self, v: &str) {
        self.u32(u32::try_from(v.len() + 1).expect("CDR strings are under 4 GiB"));
        self.bytes.extend_from_slice(v.as_bytes());
        self.bytes.push(0);
    }

    /// A sequence count.
    pub fn count(&mut self, n: usize) {
        self.u32(u32::try_from(n).expect("CDR sequences hold under 2^32 elements"));
    }

    /// A `string[]`.
    pub fn strings<S: AsRef<str>>(&mut self, v: &[S]) {
        self.count(v.len());
        for s in v {
            self.string(s.as_ref());
        }
    }

    /// A `float64[]`.
    pub fn f64s(&mut self, v: &[f64]) {
        self.count(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// The payload.
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}
