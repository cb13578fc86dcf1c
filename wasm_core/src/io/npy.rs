//! NumPy `.npy` reader (format versions 1–3): 2-D arrays `(N, C)` with `C ≥ 3` of `f4` or `f8`,
//! either byte order, C or Fortran order; the first three columns are `x y z`.

use super::{CloudBuilder, CloudError, Format, ParseLimits, ParsedCloud, Scalar};

const F: Format = Format::Npy;

fn header_err(reason: impl Into<String>) -> CloudError {
    CloudError::Header {
        format: F,
        reason: reason.into(),
    }
}

/// The value of `'key': value` in the header dict, as raw text.
fn dict_value<'a>(dict: &'a str, key: &str) -> Option<&'a str> {
    let k = dict
        .find(&format!("'{key}'"))
        .or_else(|| dict.find(&format!("\"{key}\"")))?;
    let rest = &dict[k + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else {
        rest.find([',', '}']).unwrap_or(rest.len())
    };
    Some(rest[..end].trim())
}

/// Parse NPY bytes.
pub fn parse(bytes: &[u8], limits: &ParseLimits) -> Result<ParsedCloud, CloudError> {
    if bytes.len() < 10 || !bytes.starts_with(b"\x93NUMPY") {
        return Err(header_err("missing \\x93NUMPY magic"));
    }
    let (hlen, hstart): (usize, usize) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            let w = bytes.get(8..12).ok_or_else(|| header_err("short header"))?;
            (u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize, 12)
        }
        v => return Err(header_err(format!("unsupported version {v}"))),
    };
    let hend = hstart
        .checked_add(hlen)
        .filter(|&e| e <= bytes.len())
        .ok_or(CloudError::Truncated {
            format: F,
            needed: hstart + hlen,
            available: bytes.len(),
        })?;
    let dict = std::str::from_utf8(&bytes[hstart..hend]).map_err(|_| header_err("not text"))?;
    let descr = dict_value(dict, "descr")
        .ok_or_else(|| header_err("no descr"))?
        .trim_matches(|c| c == '\'' || c == '"');
    let (big_endian, ty) = match descr {
        "<f4" | "=f4" => (false, Scalar::F32),
        ">f4" => (true, Scalar::F32),
        "<f8" | "=f8" => (false, Scalar::F64),
        ">f8" => (true, Scalar::F64),
        other => return Err(header_err(format!("dtype {other} (only f4/f8 are clouds)"))),
    };
    let fortran = match dict_value(dict, "fortran_order") {
        Some("False") => false,
        Some("True") => true,
        _ => return Err(header_err("bad fortran_order")),
    };
    let shape = dict_value(dict, "shape").ok_or_else(|| header_err("no shape"))?;
    let dims: Vec<usize> = shape
        .trim_matches(|c| c == '(' || c == ')')
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| header_err(format!("bad shape {shape}")))?;
    let [n, c] = dims[..] else {
        return Err(header_err(format!("shape {shape} is not (N, 3)")));
    };
    if c < 3 {
        return Err(header_err(format!("shape {shape}: fewer than 3 columns")));
    }
    CloudBuilder::check_declared(F, n, limits)?;
    let data = &bytes[hend..];
    let needed = n.saturating_mul(c).saturating_mul(ty.size());
    if data.len() < needed {
        return Err(CloudError::Truncated {
            format: F,
            needed,
            available: data.len(),
        });
    }
    let mut b = CloudBuilder::new(F, n, false);
    let s = ty.size();
    for i in 0..n {
        let at = |j: usize| {
            let k = if fortran { j * n + i } else { i * c + j };
            ty.read(&data[k * s..], big_endian)
        };
        b.push([at(0), at(1), at(2)], [0; 3], limits)?;
    }
    b.finish()
}

/// Write an `(N, 3)` little-endian `f4` array.
pub fn write(points: &[[f32; 3]]) -> Vec<u8> {
    let mut dict = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, 3), }}",
        points.len()
    );
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((dict.len() as u16).to_le_bytes());
    out.extend(dict.as_bytes());
    for p in points {
        for v in p {
            out.extend(v.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_f4() {
        let pts = vec![[1.0, 2.0, 3.0], [-1.0, 0.5, f32::NAN], [7.0, 8.0, 9.0]];
        let p = parse(&write(&pts), &ParseLimits::default()).unwrap();
        assert_eq!(p.cloud.points, vec![[1.0, 2.0, 3.0], [7.0, 8.0, 9.0]]);
        assert_eq!(p.dropped_non_finite, 1);
    }

    fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let f = if fortran { "True" } else { "False" };
        let dict = format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}\n");
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((dict.len() as u16).to_le_bytes());
        out.extend(dict.as_bytes());
        out.extend(data);
        out
    }

    #[test]
    fn f8_big_endian_fortran_with_extra_column() {
        // 2 points × 4 columns, Fortran order: column 0 for both points, then column 1, …
        let cols = [[1.0f64, 5.0], [2.0, 6.0], [3.0, 7.0], [4.0, 8.0]];
        let data: Vec<u8> = cols
            .iter()
            .flatten()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let p = parse(&npy(">f8", true, "(2, 4)", &data), &ParseLimits::default()).unwrap();
        assert_eq!(p.cloud.points, vec![[1.0, 2.0, 3.0], [5.0, 6.0, 7.0]]);
    }

    #[test]
    fn wrong_shapes_and_types_are_errors() {
        let d = [0u8; 48];
        for bytes in [
            npy("<i4", false, "(4, 3)", &d),
            npy("<f4", false, "(12,)", &d),
            npy("<f4", false, "(6, 2)", &d),
            npy("<f4", false, "(2, 3, 2)", &d),
        ] {
            assert!(matches!(
                parse(&bytes, &ParseLimits::default()),
                Err(CloudError::Header { .. })
            ));
        }
        assert!(matches!(
            parse(&npy("<f4", false, "(5, 3)", &d), &ParseLimits::default()),
            Err(CloudError::Truncated { .. })
        ));
        assert!(parse(b"\x93NUMPY\x01\x00\xff\xff", &ParseLimits::default()).is_err());
    }
}
