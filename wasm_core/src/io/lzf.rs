//! LZF decompression (the codec of PCD `binary_compressed`), bounds-checked: corrupt input is an
//! error, never a panic or an over-long allocation.

/// Why an LZF stream could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LzfError {
    /// The stream ends inside a literal run or a back reference.
    #[error("stream ends early at byte {0}")]
    Truncated(usize),
    /// A back reference points before the start of the output.
    #[error("back reference before the start of the output at byte {0}")]
    BadReference(usize),
    /// The stream decodes to more bytes than declared.
    #[error("output exceeds the declared {0} bytes")]
    Overflow(usize),
    /// The stream decodes to fewer bytes than declared.
    #[error("output is {got} bytes, {expected} declared")]
    Short {
        /// Bytes decoded.
        got: usize,
        /// Bytes declared.
        expected: usize,
    },
}

/// Decompress `input` into exactly `expected_len` bytes.
pub fn decompress(input: &[u8], expected_len: usize) -> Result<Vec<u8>, LzfError> {
    let mut out: Vec<u8> = Vec::with_capacity(expected_len.min(1 << 28));
    let mut ip = 0usize;
    while ip < input.len() {
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            let lit = input.get(ip..ip + len).ok_or(LzfError::Truncated(ip))?;
            if out.len() + len > expected_len {
                return Err(LzfError::Overflow(expected_len));
            }
            out.extend_from_slice(lit);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or(LzfError::Truncated(ip))? as usize;
                ip += 1;
            }
            let low = *input.get(ip).ok_or(LzfError::Truncated(ip))? as usize;
            ip += 1;
            let back = ((ctrl & 0x1f) << 8) + low + 1;
            let start = out
                .len()
                .checked_sub(back)
                .ok_or(LzfError::BadReference(ip))?;
            let len = len + 2;
            if out.len() + len > expected_len {
                return Err(LzfError::Overflow(expected_len));
            }
            for k in 0..len {
                let b = out[start + k];
                out.push(b);
            }
        }
    }
    if out.len() != expected_len {
        return Err(LzfError::Short {
            got: out.len(),
            expected: expected_len,
        });
    }
    Ok(out)
}

/// Encode `data` as an LZF stream of literal runs only: valid LZF that any decoder accepts, used
/// to write PCD `binary_compressed` files without a compressor.
pub fn encode_literals(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + data.len() / 32 + 1);
    for chunk in data.chunks(32) {
        out.push((chunk.len() - 1) as u8);
        out.extend_from_slice(chunk);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip() {
        let data: Vec<u8> = (0..1000u32).map(|i| (i * 7 % 251) as u8).collect();
        assert_eq!(
            decompress(&encode_literals(&data), data.len()).unwrap(),
            data
        );
    }

    #[test]
    fn back_references_expand_overlapping_runs() {
        // "ab" then a reference 2 back of length 6 → "abababab".
        let stream = [1, b'a', b'b', (4 << 5), 1];
        assert_eq!(decompress(&stream, 8).unwrap(), b"abababab");
        // Long form: length 7 + extra byte.
        let stream = [0, b'z', (7 << 5), 3, 0];
        assert_eq!(decompress(&stream, 13).unwrap(), vec![b'z'; 13]);
    }

    #[test]
    fn corrupt_streams_are_errors() {
        assert_eq!(decompress(&[5, 1, 2], 6), Err(LzfError::Truncated(1)));
        assert!(matches!(
            decompress(&[(1 << 5), 9], 3),
            Err(LzfError::BadReference(_))
        ));
        assert!(matches!(
            decompress(&[1, 1, 2], 1),
            Err(LzfError::Overflow(1))
        ));
        assert!(matches!(
            decompress(&[0, 1], 4),
            Err(LzfError::Short { .. })
        ));
    }
}
