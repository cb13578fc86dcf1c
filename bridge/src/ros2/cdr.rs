//! CDR (Common Data Representation) as ROS 2 serialises messages: a 4-byte encapsulation header
//! (`00 01` little endian, `00 00` big endian, then two option bytes) and primitives aligned to their
//! size relative to the end of that header. Reads are bounds-checked and return [`CdrError`].

/// Why a CDR buffer could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// The buffer is shorter than the 4-byte encapsulation header.
    #[error("buffer of {0} bytes has no encapsulation header")]
    NoHeader(usize),
    /// The encapsulation is not plain CDR (little or big endian).
    #[error("unsupported encapsulation {0:02x} {1:02x}")]
    Encapsulation(u8, u8),
    /// The buffer ends inside a value.
    #[error("truncated: {needed} bytes needed at offset {at}, {len} in the buffer")]
    Truncated {
        /// Offset of the read.
        at: usize,
        /// Bytes the read needs.
        needed: usize,
        /// Buffer length.
        len: usize,
    },
    /// A string without its NUL terminator or not UTF-8.
    #[error("malformed string at offset {0}")]
    BadString(usize),
    /// A length larger than the limit in force.
    #[error("length {len} at offset {at} exceeds the limit of {limit}")]
    TooLong {
        /// Offset of the length.
        at: usize,
        /// The length read.
        len: usize,
        /// The limit.
        limit: usize,
    },
}

/// A CDR reader over a whole serialised message (header included).
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> Reader<'a> {
    /// Start reading after the encapsulation header.
    pub fn new(buf: &'a [u8]) -> Result<Self, CdrError> {
        if buf.len() < 4 {
            return Err(CdrError::NoHeader(buf.len()));
        }
        let big_endian = match (buf[0], buf[1]) {
            (0x00, 0x01) => false,
            (0x00, 0x00) => true,
            (a, b) => return Err(CdrError::Encapsulation(a, b)),
        };
        Ok(Self {
            buf,
            pos: 4,
            big_endian,
        })
    }

    /// Whether the message is big endian.
    pub fn big_endian(&self) -> bool {
        self.big_endian
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn align(&mut self, n: usize) {
        let rel = self.pos - 4;
        self.pos += (n - rel % n) % n;
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or(CdrError::Truncated {
                at: self.pos,
                needed: n,
                len: self.buf.len(),
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    /// Read a `u8`.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take(1)?[0])
    }

    /// Read a `bool` (any non-zero byte is true).
    pub fn bool(&mut self) -> Result<bool, CdrError> {
        Ok(self.u8()? != 0)
    }

    /// Read an aligned `u32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        self.align(4);
        let b = self.take(4)?;
        let a = [b[0], b[1], b[2], b[3]];
        Ok(if self.big_endian {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    /// Read an aligned `i32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(self.u32()? as i32)
    }

    /// Read an 8-byte-aligned `f64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        self.align(8);
        let b = self.take(8)?;
        let a = [b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]];
        Ok(if self.big_endian {
            f64::from_be_bytes(a)
        } else {
            f64::from_le_bytes(a)
        })
    }

    /// Read a sequence or string length, refusing lengths over `limit` or past the buffer's end
    /// (each element takes at least `min_elem` bytes).
    pub fn length(&mut self, limit: usize, min_elem: usize) -> Result<usize, CdrError> {
        let at = self.pos;
        let n = self.u32()? as usize;
        if n > limit {
            return Err(CdrError::TooLong { at, len: n, limit });
        }
        if n.saturating_mul(min_elem) > self.remaining() {
            return Err(CdrError::Truncated {
                at: self.pos,
                needed: n.saturating_mul(min_elem),
                len: self.buf.len(),
            });
        }
        Ok(n)
    }

    /// Read a string (length with terminator, bytes, NUL), at most `limit` bytes.
    pub fn string(&mut self, limit: usize) -> Result<String, CdrError> {
        let at = self.pos;
        let n = self.length(limit, 1)?;
        if n == 0 {
            return Ok(String::new());
        }
        let b = self.take(n)?;
        if b[n - 1] != 0 {
            return Err(CdrError::BadString(at));
        }
        std::str::from_utf8(&b[..n - 1])
            .map(str::to_string)
            .map_err(|_| CdrError::BadString(at))
    }

    /// Read a `uint8[]` sequence, at most `limit` bytes, without copying.
    pub fn bytes(&mut self, limit: usize) -> Result<&'a [u8], CdrError> {
        let n = self.length(limit, 1)?;
        self.take(n)
    }
}

/// A CDR writer; [`Writer::finish`] returns the message with its encapsulation header.
#[derive(Debug, Clone)]
pub struct Writer {
    buf: Vec<u8>,
    big_endian: bool,
}

impl Writer {
    /// A writer in the given byte order.
    pub fn new(big_endian: bool) -> Self {
        let buf = vec![0x00, if big_endian { 0x00 } else { 0x01 }, 0x00, 0x00];
        Self { buf, big_endian }
    }

    fn align(&mut self, n: usize) {
        while (self.buf.len() - 4) % n != 0 {
            self.buf.push(0);
        }
    }

    /// Write a `u8`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// Write a `bool`.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// Write an aligned `u32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        let b = if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
    }

    /// Write an aligned `i32`.
    pub fn i32(&mut self, v: i32) {
        self.u32(v as u32);
    }

    /// Write an aligned `f32`.
    pub fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    /// Write an 8-byte-aligned `f64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        let b = if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
    }

    /// Write a string.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// Write a `uint8[]` sequence.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.buf.extend_from_slice(b);
    }

    /// The serialised message.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_both_byte_orders() {
        for be in [false, true] {
            let mut w = Writer::new(be);
            w.u8(7);
            w.u32(0xdead_beef);
            w.string("camera");
            w.bool(true);
            w.bytes(&[1, 2, 3]);
            w.i32(-5);
            let buf = w.finish();
            let mut r = Reader::new(&buf).unwrap();
            assert_eq!(r.big_endian(), be);
            assert_eq!(r.u8().unwrap(), 7);
            assert_eq!(r.u32().unwrap(), 0xdead_beef);
            assert_eq!(r.string(100).unwrap(), "camera");
            assert!(r.bool().unwrap());
            assert_eq!(r.bytes(10).unwrap(), &[1, 2, 3]);
            assert_eq!(r.i32().unwrap(), -5);
            assert_eq!(r.remaining(), 0);
        }
    }

    #[test]
    fn alignment_is_relative_to_the_header() {
        let mut w = Writer::new(false);
        w.u8(1);
        w.u32(2);
        // header (4) + u8 (1) + 3 padding + u32 (4)
        assert_eq!(w.finish().len(), 12);
    }

    #[test]
    fn hostile_buffers_are_errors() {
        assert_eq!(Reader::new(&[0, 1]).unwrap_err(), CdrError::NoHeader(2));
        assert!(matches!(
            Reader::new(&[0, 2, 0, 0]),
            Err(CdrError::Encapsulation(0, 2))
        ));
        let mut r = Reader::new(&[0, 1, 0, 0, 1, 2]).unwrap();
        assert!(matches!(r.u32(), Err(CdrError::Truncated { .. })));
        // A string claiming 4 GB.
        let mut w = Writer::new(false);
        w.u32(u32::MAX);
        let buf = w.finish();
        assert!(matches!(
            Reader::new(&buf).unwrap().string(1 << 20),
            Err(CdrError::TooLong { .. })
        ));
        assert!(matches!(
            Reader::new(&buf).unwrap().bytes(usize::MAX),
            Err(CdrError::Truncated { .. })
        ));
        // A string without its terminator.
        let mut w = Writer::new(false);
        w.u32(2);
        w.u8(b'a');
        w.u8(b'b');
        assert!(matches!(
            Reader::new(&w.finish()).unwrap().string(10),
            Err(CdrError::BadString(_))
        ));
    }
}
