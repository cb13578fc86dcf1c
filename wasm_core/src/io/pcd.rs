//! Point Cloud Library PCD reader: `DATA ascii`, `binary` and `binary_compressed` (LZF).
//!
//! Needs fields `x y z` (float or integer of any size); `rgb`/`rgba` (packed into a 4-byte float or
//! unsigned int, as PCL writes it) becomes the point colour; other fields are ignored. Organised
//! clouds (HEIGHT > 1) are read as a flat list.

use super::lzf;
use super::{CloudBuilder, CloudError, Format, ParseLimits, ParsedCloud, Scalar};

const F: Format = Format::Pcd;

fn header_err(reason: impl Into<String>) -> CloudError {
    CloudError::Header {
        format: F,
        reason: reason.into(),
    }
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    ty: Scalar,
    count: usize,
}

impl Field {
    fn bytes(&self) -> usize {
        self.ty.size() * self.count
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Data {
    Ascii,
    Binary,
    BinaryCompressed,
}

struct Header {
    fields: Vec<Field>,
    points: usize,
    data: Data,
    data_start: usize,
}

fn field_type(ty: &str, size: &str) -> Result<Scalar, CloudError> {
    let size: usize = size
        .parse()
        .map_err(|_| header_err(format!("bad SIZE '{size}'")))?;
    Ok(match (ty, size) {
        ("I", 1) => Scalar::I8,
        ("U", 1) => Scalar::U8,
        ("I", 2) => Scalar::I16,
        ("U", 2) => Scalar::U16,
        ("I", 4) => Scalar::I32,
        ("U", 4) => Scalar::U32,
        ("F", 4) => Scalar::F32,
        ("F", 8) => Scalar::F64,
        _ => {
            return Err(header_err(format!(
                "unsupported TYPE {ty} with SIZE {size}"
            )))
        }
    })
}

fn parse_header(bytes: &[u8], limits: &ParseLimits) -> Result<Header, CloudError> {
    let mut pos = 0usize;
    let (mut names, mut sizes, mut types, mut counts) = (vec![], vec![], vec![], vec![]);
    let (mut width, mut height, mut points): (Option<usize>, usize, Option<usize>) =
        (None, 1, None);
    let num = |key: &str, v: Option<&&str>| -> Result<usize, CloudError> {
        v.and_then(|s| s.parse().ok())
            .ok_or_else(|| header_err(format!("bad {key}")))
    };
    loop {
        if pos >= bytes.len() || pos > 1 << 16 {
            return Err(header_err("no DATA line"));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let line = std::str::from_utf8(&bytes[pos..end])
            .map_err(|_| header_err("header is not text"))?
            .trim();
        pos = (end + 1).min(bytes.len());
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        let rest = || toks[1..].iter().map(|s| s.to_string()).collect::<Vec<_>>();
        match toks[0] {
            "VERSION" | "VIEWPOINT" => {}
            "FIELDS" => names = rest(),
            "SIZE" => sizes = rest(),
            "TYPE" => types = rest(),
            "COUNT" => counts = rest(),
            "WIDTH" => width = Some(num("WIDTH", toks.get(1))?),
            "HEIGHT" => height = num("HEIGHT", toks.get(1))?,
            "POINTS" => points = Some(num("POINTS", toks.get(1))?),
            "DATA" => {
                let data = match toks.get(1).copied() {
                    Some("ascii") => Data::Ascii,
                    Some("binary") => Data::Binary,
                    Some("binary_compressed") => Data::BinaryCompressed,
                    other => return Err(header_err(format!("unknown DATA {other:?}"))),
                };
                if names.is_empty() || sizes.len() != names.len() || types.len() != names.len() {
                    return Err(header_err("FIELDS, SIZE and TYPE disagree in length"));
                }
                if !counts.is_empty() && counts.len() != names.len() {
                    return Err(header_err("COUNT and FIELDS disagree in length"));
                }
                let mut fields = Vec::with_capacity(names.len());
                for (i, name) in names.iter().enumerate() {
                    let count = match counts.get(i) {
                        Some(c) => c
                            .parse::<usize>()
                            .ok()
                            .filter(|&c| (1..=4096).contains(&c))
                            .ok_or_else(|| header_err(format!("bad COUNT '{c}'")))?,
                        None => 1,
                    };
                    fields.push(Field {
                        name: name.clone(),
                        ty: field_type(&types[i], &sizes[i])?,
                        count,
                    });
                }
                let by_dims = width.map(|w| w.saturating_mul(height));
                let points = points
                    .or(by_dims)
                    .ok_or_else(|| header_err("neither POINTS nor WIDTH"))?;
                CloudBuilder::check_declared(F, points, limits)?;
                return Ok(Header {
                    fields,
                    points,
                    data,
                    data_start: pos,
                });
            }
            other => return Err(header_err(format!("unknown header key '{other}'"))),
        }
    }
}

/// Byte offset (within a record) and type of the fields tograsp reads.
struct Layout {
    xyz: [(usize, Scalar); 3],
    rgb: Option<(usize, Scalar)>,
    /// Field index of x, y, z, rgb (for ascii and SoA access).
    index: [usize; 3],
    rgb_index: Option<usize>,
}

fn layout(fields: &[Field]) -> Result<Layout, CloudError> {
    let mut offsets = Vec::with_capacity(fields.len());
    let mut off = 0;
    for f in fields {
        offsets.push(off);
        off += f.bytes();
    }
    let find = |n: &str| fields.iter().position(|f| f.name == n);
    let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
        return Err(header_err("fields lack x, y or z"));
    };
    let rgb_index = find("rgb")
        .or_else(|| find("rgba"))
        .filter(|&i| fields[i].ty.size() == 4);
    Ok(Layout {
        xyz: [x, y, z].map(|i| (offsets[i], fields[i].ty)),
        rgb: rgb_index.map(|i| (offsets[i], fields[i].ty)),
        index: [x, y, z],
        rgb_index,
    })
}

/// PCL packs colour as 0x00RRGGBB in 4 little-endian bytes (stored as float or uint).
fn unpack_rgb(b: &[u8]) -> [u8; 3] {
    [b[2], b[1], b[0]]
}

/// Parse PCD bytes.
pub fn parse(bytes: &[u8], limits: &ParseLimits) -> Result<ParsedCloud, CloudError> {
    let h = parse_header(bytes, limits)?;
    let lay = layout(&h.fields)?;
    let data = &bytes[h.data_start..];
    let mut b = CloudBuilder::new(F, h.points, lay.rgb.is_some());
    let step: usize = h.fields.iter().map(Field::bytes).sum();
    match h.data {
        Data::Ascii => parse_ascii(bytes, h.data_start, &h, &lay, &mut b, limits)?,
        Data::Binary => {
            let needed = h.points.saturating_mul(step);
            if data.len() < needed {
                return Err(CloudError::Truncated {
                    format: F,
                    needed,
                    available: data.len(),
                });
            }
            for rec in data.chunks_exact(step.max(1)).take(h.points) {
                let p = lay.xyz.map(|(o, t)| t.read(&rec[o..], false));
                let c = lay.rgb.map_or([0; 3], |(o, _)| unpack_rgb(&rec[o..o + 4]));
                b.push(p, c, limits)?;
            }
        }
        Data::BinaryCompressed => {
            let word = |i: usize| -> Result<usize, CloudError> {
                let w = data.get(i..i + 4).ok_or(CloudError::Truncated {
                    format: F,
                    needed: i + 4,
                    available: data.len(),
                })?;
                Ok(u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize)
            };
            let (csize, usize_) = (word(0)?, word(4)?);
            let expected = h.points.saturating_mul(step);
            if usize_ != expected {
                return Err(CloudError::Compression {
                    format: F,
                    reason: format!(
                        "{usize_} uncompressed bytes declared, header implies {expected}"
                    ),
                });
            }
            let comp = data
                .get(8..8usize.saturating_add(csize))
                .ok_or(CloudError::Truncated {
                    format: F,
                    needed: 8usize.saturating_add(csize),
                    available: data.len(),
                })?;
            let raw = lzf::decompress(comp, usize_).map_err(|e| CloudError::Compression {
                format: F,
                reason: e.to_string(),
            })?;
            // Field-major layout: all of field 0, then all of field 1, …
            let mut starts = Vec::with_capacity(h.fields.len());
            let mut off = 0;
            for f in &h.fields {
                starts.push(off);
                off += f.bytes() * h.points;
            }
            for i in 0..h.points {
                let p = lay.index.map(|fi| {
                    let f = &h.fields[fi];
                    f.ty.read(&raw[starts[fi] + i * f.bytes()..], false)
                });
                let c = lay.rgb_index.map_or([0; 3], |fi| {
                    let o = starts[fi] + i * 4;
                    unpack_rgb(&raw[o..o + 4])
                });
                b.push(p, c, limits)?;
            }
        }
    }
    b.finish()
}

fn parse_ascii(
    whole: &[u8],
    data_start: usize,
    h: &Header,
    lay: &Layout,
    b: &mut CloudBuilder,
    limits: &ParseLimits,
) -> Result<(), CloudError> {
    let header_lines = whole[..data_start].iter().filter(|&&c| c == b'\n').count();
    let text = String::from_utf8_lossy(&whole[data_start..]);
    // Column of each field's first value.
    let mut cols = Vec::with_capacity(h.fields.len());
    let mut c = 0;
    for f in &h.fields {
        cols.push(c);
        c += f.count;
    }
    let ncols = c;
    let mut read = 0;
    for (ln, line) in text.lines().enumerate() {
        if read == h.points {
            break;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.is_empty() {
            continue;
        }
        let syntax = |reason: String| CloudError::Syntax {
            format: F,
            line: header_lines + ln + 1,
            reason,
        };
        if toks.len() < ncols {
            return Err(syntax(format!("{} values, {ncols} expected", toks.len())));
        }
        let val = |col: usize| -> Result<f64, CloudError> {
            let t = toks[col];
            t.parse::<f64>()
                .map_err(|_| syntax(format!("'{t}' is not a number")))
        };
        let p = [
            val(cols[lay.index[0]])?,
            val(cols[lay.index[1]])?,
            val(cols[lay.index[2]])?,
        ];
        let color = match lay.rgb_index {
            Some(fi) => {
                let t = toks[cols[fi]];
                // PCL writes packed rgb in ascii as the float's value or as an integer.
                let bits = match h.fields[fi].ty {
                    Scalar::F32 => t.parse::<f32>().map(f32::to_bits).ok(),
                    _ => t.parse::<u32>().ok(),
                }
                .ok_or_else(|| syntax(format!("bad rgb '{t}'")))?;
                unpack_rgb(&bits.to_le_bytes())
            }
            None => [0; 3],
        };
        b.push(p, color, limits)?;
        read += 1;
    }
    if read < h.points {
        return Err(CloudError::TooFewRows {
            format: F,
            needed: h.points,
            available: read,
        });
    }
    Ok(())
}

/// Write a cloud as a PCD file (`x y z` float32, plus packed `rgb` when the cloud has colours) in
/// the given data encoding. Used by tests and by tools that export clouds.
pub fn write(cloud: &crate::cloud::PointCloud, compressed: bool) -> Vec<u8> {
    let with_rgb = cloud.colors.is_some();
    let fields = if with_rgb { "x y z rgb" } else { "x y z" };
    let n = cloud.len();
    let k = if with_rgb { 4 } else { 3 };
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE{}\nTYPE{}\nCOUNT{}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {}\n",
        " 4".repeat(k),
        if with_rgb { " F F F U" } else { " F F F" },
        " 1".repeat(k),
        if compressed { "binary_compressed" } else { "binary" }
    )
    .into_bytes();
    let rgb = |i: usize| -> [u8; 4] {
        cloud
            .colors
            .as_ref()
            .map_or([0; 4], |c| [c[i][2], c[i][1], c[i][0], 0])
    };
    if compressed {
        let mut raw = Vec::with_capacity(n * k * 4);
        for axis in 0..3 {
            for p in &cloud.points {
                raw.extend(p[axis].to_le_bytes());
            }
        }
        if with_rgb {
            for i in 0..n {
                raw.extend(rgb(i));
            }
        }
        let comp = lzf::encode_literals(&raw);
        out.extend((comp.len() as u32).to_le_bytes());
        out.extend((raw.len() as u32).to_le_bytes());
        out.extend(comp);
    } else {
        for (i, p) in cloud.points.iter().enumerate() {
            for v in p {
                out.extend(v.to_le_bytes());
            }
            if with_rgb {
                out.extend(rgb(i));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::PointCloud;

    fn sample() -> PointCloud {
        PointCloud {
            points: vec![[0.1, -0.2, 0.3], [1.0, 2.0, 3.0], [-4.0, 5.5, 0.0]],
            colors: Some(vec![[255, 0, 0], [0, 128, 0], [1, 2, 3]]),
        }
    }

    #[test]
    fn binary_and_compressed_round_trip() {
        for compressed in [false, true] {
            let bytes = write(&sample(), compressed);
            let p = parse(&bytes, &ParseLimits::default()).unwrap();
            assert_eq!(p.cloud, sample(), "compressed={compressed}");
        }
    }

    #[test]
    fn ascii_with_padding_fields_and_nan() {
        let src = b"# .PCD v0.7\nVERSION 0.7\nFIELDS intensity x y z rgb\nSIZE 4 4 4 4 4\nTYPE F F F F F\nCOUNT 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n\
7 1 2 3 4.2108e+06\n7 nan nan nan 0\n7 4 5 6 0\n7 -1 -2 -3 0\n";
        let p = parse(src, &ParseLimits::default()).unwrap();
        assert_eq!(p.cloud.len(), 3);
        assert_eq!(p.dropped_non_finite, 1);
        assert_eq!(p.cloud.points[0], [1.0, 2.0, 3.0]);
        let c = p.cloud.colors.unwrap();
        // PCL writes packed rgb as the float's value: 4.2108e6f32 has bits 0x4A8080E0, so
        // r = 0x80, g = 0x80, b = 0xE0.
        assert_eq!(4.2108e6f32.to_bits(), 0x4A80_80E0);
        assert_eq!(c[0], [0x80, 0x80, 0xE0]);
    }

    #[test]
    fn binary_double_coordinates_with_count() {
        let mut v = b"VERSION 0.7\nFIELDS x y z normal\nSIZE 8 8 8 4\nTYPE F F F F\nCOUNT 1 1 1 3\nWIDTH 1\nPOINTS 1\nDATA binary\n".to_vec();
        for x in [1.0f64, 2.0, 3.0] {
            v.extend(x.to_le_bytes());
        }
        v.extend([0u8; 12]);
        let p = parse(&v, &ParseLimits::default()).unwrap();
        assert_eq!(p.cloud.points, vec![[1.0, 2.0, 3.0]]);
    }

    #[test]
    fn corrupt_files_are_typed_errors() {
        let mut bin = write(&sample(), false);
        bin.truncate(bin.len() - 1);
        assert!(matches!(
            parse(&bin, &ParseLimits::default()),
            Err(CloudError::Truncated { .. })
        ));
        let mut comp = write(&sample(), true);
        let n = comp.len();
        // 48 raw bytes → [31, 32 literals, 15, 16 literals]: turn the second control byte into a
        // back reference far before the start of the output.
        comp[n - 17] = 0xff;
        assert!(matches!(
            parse(&comp, &ParseLimits::default()),
            Err(CloudError::Compression { .. })
        ));
        for src in [
            &b"VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n"[..],
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n",
            b"VERSION 0.7\nFIELDS x y z\nSIZE 3 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n",
            b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA lzma\n",
            b"VERSION 0.7\nFIELDS x y z\n",
        ] {
            assert!(matches!(
                parse(src, &ParseLimits::default()),
                Err(CloudError::Header { .. })
            ));
        }
        // A text file with fewer points than its header declares: counted in rows, not bytes.
        let short = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n";
        let e = parse(short, &ParseLimits::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PCD data ends after 2 of the 3 rows its header declares"
        );
    }

    #[test]
    fn declared_size_beyond_limit_fails_before_allocating() {
        let src = b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4000000000\nHEIGHT 4000000000\nDATA binary\n";
        assert!(matches!(
            parse(src, &ParseLimits::default()),
            Err(CloudError::TooManyPoints { .. })
        ));
    }
}
