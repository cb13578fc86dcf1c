//! Stanford PLY reader: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! Reads the `vertex` element's `x y z` (any numeric type) and, when present, its colour
//! (`red green blue`, `r g b` or `diffuse_red …`; integers as 0–255, floats as 0–1). Other vertex
//! properties are ignored; elements before `vertex` (with list properties too) are skipped.

use super::{channel_to_u8, CloudBuilder, CloudError, Format, ParseLimits, ParsedCloud, Scalar};

const F: Format = Format::Ply;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Debug, Clone)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

fn header_err(reason: impl Into<String>) -> CloudError {
    CloudError::Header {
        format: F,
        reason: reason.into(),
    }
}

fn scalar_type(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

/// Parse the header; returns encoding, elements and the byte offset where data starts.
fn parse_header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize), CloudError> {
    let end = find_end_header(bytes).ok_or_else(|| header_err("no end_header line"))?;
    let text = std::str::from_utf8(&bytes[..end.0]).map_err(|_| header_err("not UTF-8 text"))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(header_err("does not start with 'ply'"));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for line in lines {
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", enc, _version] => {
                encoding = Some(match *enc {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLe,
                    "binary_big_endian" => Encoding::BinaryBe,
                    other => return Err(header_err(format!("unknown format '{other}'"))),
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse::<usize>()
                    .map_err(|_| header_err(format!("bad element count '{count}'")))?;
                elements.push(Element {
                    name: (*name).to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", "list", count, item, _name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| header_err("property before any element"))?;
                let count = scalar_type(count)
                    .ok_or_else(|| header_err(format!("unknown list count type '{count}'")))?;
                let item = scalar_type(item)
                    .ok_or_else(|| header_err(format!("unknown list item type '{item}'")))?;
                el.props.push(Property::List { count, item });
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| header_err("property before any element"))?;
                let ty = scalar_type(ty)
                    .ok_or_else(|| header_err(format!("unknown property type '{ty}'")))?;
                el.props.push(Property::Scalar {
                    name: (*name).to_string(),
                    ty,
                });
            }
            _ => return Err(header_err(format!("unexpected header line '{line}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| header_err("no format line"))?;
    Ok((encoding, elements, end.1))
}

/// Returns (end of the header text, start of data).
fn find_end_header(bytes: &[u8]) -> Option<(usize, usize)> {
    let limit = bytes.len().min(1 << 20);
    let hay = &bytes[..limit];
    let key = b"end_header";
    let mut i = 0;
    while i + key.len() <= hay.len() {
        if &hay[i..i + key.len()] == key && (i == 0 || hay[i - 1] == b'\n') {
            let mut j = i + key.len();
            while j < bytes.len() && bytes[j] == b'\r' {
                j += 1;
            }
            if j < bytes.len() && bytes[j] == b'\n' {
                j += 1;
            }
            return Some((i, j));
        }
        i += 1;
    }
    None
}

/// Where in a vertex record the fields tograsp reads sit.
struct VertexLayout {
    xyz: [usize; 3],
    rgb: Option<[usize; 3]>,
}

fn vertex_layout(el: &Element) -> Result<VertexLayout, CloudError> {
    let find = |names: &[&str]| {
        el.props.iter().position(
            |p| matches!(p, Property::Scalar { name, .. } if names.contains(&name.as_str())),
        )
    };
    let xyz = [find(&["x"]), find(&["y"]), find(&["z"])];
    let [Some(x), Some(y), Some(z)] = xyz else {
        return Err(header_err("vertex element lacks x, y or z"));
    };
    let rgb = match (
        find(&["red", "r", "diffuse_red"]),
        find(&["green", "g", "diffuse_green"]),
        find(&["blue", "b", "diffuse_blue"]),
    ) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    Ok(VertexLayout {
        xyz: [x, y, z],
        rgb,
    })
}

/// Parse PLY bytes.
pub fn parse(bytes: &[u8], limits: &ParseLimits) -> Result<ParsedCloud, CloudError> {
    let (encoding, elements, data_start) = parse_header(bytes)?;
    let vi = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| header_err("no vertex element"))?;
    let vertex = &elements[vi];
    CloudBuilder::check_declared(F, vertex.count, limits)?;
    let layout = vertex_layout(vertex)?;
    let data = &bytes[data_start..];
    match encoding {
        Encoding::Ascii => parse_ascii(data, bytes, data_start, &elements, vi, &layout, limits),
        Encoding::BinaryLe | Encoding::BinaryBe => parse_binary(
            data,
            encoding == Encoding::BinaryBe,
            &elements,
            vi,
            &layout,
            limits,
        ),
    }
}

fn line_number(bytes: &[u8], offset: usize) -> usize {
    bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn parse_ascii(
    data: &[u8],
    whole: &[u8],
    data_start: usize,
    elements: &[Element],
    vi: usize,
    layout: &VertexLayout,
    limits: &ParseLimits,
) -> Result<ParsedCloud, CloudError> {
    let text = std::str::from_utf8(data).map_err(|e| CloudError::Syntax {
        format: F,
        line: line_number(whole, data_start + e.valid_up_to()),
        reason: "not UTF-8 text".into(),
    })?;
    let first_line = line_number(whole, data_start);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let skip: usize = elements[..vi].iter().map(|e| e.count).sum();
    for read in 0..skip {
        lines.next().ok_or(CloudError::TooFewRows {
            format: F,
            needed: skip,
            available: read,
        })?;
    }
    let vertex = &elements[vi];
    let mut b = CloudBuilder::new(F, vertex.count, layout.rgb.is_some());
    let types: Vec<Option<Scalar>> = vertex
        .props
        .iter()
        .map(|p| match p {
            Property::Scalar { ty, .. } => Some(*ty),
            Property::List { .. } => None,
        })
        .collect();
    let mut vals = Vec::with_capacity(types.len());
    for read in 0..vertex.count {
        let (ln, line) = lines.next().ok_or(CloudError::TooFewRows {
            format: F,
            needed: vertex.count,
            available: read,
        })?;
        vals.clear();
        for tok in line.split_whitespace() {
            vals.push(tok.parse::<f64>().map_err(|_| CloudError::Syntax {
                format: F,
                line: first_line + ln,
                reason: format!("'{tok}' is not a number"),
            })?);
        }
        if vals.len() < types.len() {
            return Err(CloudError::Syntax {
                format: F,
                line: first_line + ln,
                reason: format!("{} values, {} properties", vals.len(), types.len()),
            });
        }
        let p = [
            vals[layout.xyz[0]],
            vals[layout.xyz[1]],
            vals[layout.xyz[2]],
        ];
        let c = match layout.rgb {
            Some(rgb) => rgb.map(|i| channel_to_u8(vals[i], types[i].unwrap_or(Scalar::U8))),
            None => [0; 3],
        };
        b.push(p, c, limits)?;
    }
    b.finish()
}

/// Skip one binary record of `el` starting at `pos`; returns the new position.
fn skip_record(
    data: &[u8],
    mut pos: usize,
    el: &Element,
    big_endian: bool,
) -> Result<usize, CloudError> {
    for p in &el.props {
        match p {
            Property::Scalar { ty, .. } => pos = pos.saturating_add(ty.size()),
            Property::List { count, item } => {
                let need = pos.saturating_add(count.size());
                if need > data.len() {
                    return Err(CloudError::Truncated {
                        format: F,
                        needed: need,
                        available: data.len(),
                    });
                }
                let n = count.read(&data[pos..], big_endian);
                if !(0.0..=1e9).contains(&n) {
                    return Err(header_err(format!(
                        "list length {n} in element {}",
                        el.name
                    )));
                }
                pos = need.saturating_add((n as usize).saturating_mul(item.size()));
            }
        }
    }
    if pos > data.len() {
        return Err(CloudError::Truncated {
            format: F,
            needed: pos,
            available: data.len(),
        });
    }
    Ok(pos)
}

fn parse_binary(
    data: &[u8],
    big_endian: bool,
    elements: &[Element],
    vi: usize,
    layout: &VertexLayout,
    limits: &ParseLimits,
) -> Result<ParsedCloud, CloudError> {
    let mut pos = 0usize;
    for el in &elements[..vi] {
        for _ in 0..el.count {
            pos = skip_record(data, pos, el, big_endian)?;
        }
    }
    let vertex = &elements[vi];
    let mut b = CloudBuilder::new(F, vertex.count, layout.rgb.is_some());
    // Offsets of scalar properties, valid when the vertex has no list property (the common case).
    let fixed: Option<Vec<(usize, Scalar)>> = {
        let mut off = 0;
        vertex
            .props
            .iter()
            .map(|p| match p {
                Property::Scalar { ty, .. } => {
                    let o = off;
                    off += ty.size();
                    Some((o, *ty))
                }
                Property::List { .. } => None,
            })
            .collect()
    };
    let Some(offsets) = fixed else {
        return Err(header_err(
            "list properties in the vertex element are not supported",
        ));
    };
    let step: usize = offsets.iter().map(|(_, t)| t.size()).sum();
    let needed = pos.saturating_add(vertex.count.saturating_mul(step));
    if needed > data.len() {
        return Err(CloudError::Truncated {
            format: F,
            needed,
            available: data.len(),
        });
    }
    for i in 0..vertex.count {
        let rec = &data[pos + i * step..pos + (i + 1) * step];
        let read = |k: usize| {
            let (o, t) = offsets[k];
            t.read(&rec[o..], big_endian)
        };
        let p = [
            read(layout.xyz[0]),
            read(layout.xyz[1]),
            read(layout.xyz[2]),
        ];
        let c = match layout.rgb {
            Some(rgb) => rgb.map(|k| channel_to_u8(read(k), offsets[k].1)),
            None => [0; 3],
        };
        b.push(p, c, limits)?;
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ParseLimits {
        ParseLimits::default()
    }

    #[test]
    fn ascii_with_colours_and_extra_properties() {
        let src = b"ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\n\
property float x\nproperty float y\nproperty float z\nproperty float nx\n\
property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n\
property list uchar int vertex_indices\nend_header\n\
0 0 0 1 255 0 0\n1 2 3 1 0 255 0\nnan 0 0 1 0 0 255\n3 0 1 2\n";
        let p = parse(src, &limits()).unwrap();
        assert_eq!(p.cloud.points, vec![[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
        assert_eq!(p.cloud.colors, Some(vec![[255, 0, 0], [0, 255, 0]]));
        assert_eq!(p.dropped_non_finite, 1);
    }

    fn binary(big_endian: bool) -> Vec<u8> {
        let fmt = if big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let mut v = format!(
            "ply\nformat {fmt} 1.0\nelement face 1\nproperty list uchar int vertex_indices\n\
element vertex 2\nproperty double x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n"
        )
        .into_bytes();
        // One face with 3 indices, skipped.
        v.push(3);
        for i in 0..3i32 {
            v.extend(if big_endian {
                i.to_be_bytes()
            } else {
                i.to_le_bytes()
            });
        }
        for (x, y, z) in [(1.5f64, 2.5f32, -3.0f32), (4.0, 5.0, 6.0)] {
            if big_endian {
                v.extend(x.to_be_bytes());
                v.extend(y.to_be_bytes());
                v.extend(z.to_be_bytes());
                v.extend(7f32.to_be_bytes());
            } else {
                v.extend(x.to_le_bytes());
                v.extend(y.to_le_bytes());
                v.extend(z.to_le_bytes());
                v.extend(7f32.to_le_bytes());
            }
        }
        v
    }

    #[test]
    fn binary_both_endians_skip_leading_elements() {
        for be in [false, true] {
            let p = parse(&binary(be), &limits()).unwrap();
            assert_eq!(
                p.cloud.points,
                vec![[1.5, 2.5, -3.0], [4.0, 5.0, 6.0]],
                "be={be}"
            );
            assert_eq!(p.cloud.colors, None);
        }
    }

    #[test]
    fn truncated_binary_is_a_typed_error() {
        let mut v = binary(false);
        v.truncate(v.len() - 3);
        assert!(matches!(
            parse(&v, &limits()),
            Err(CloudError::Truncated { .. })
        ));
    }

    #[test]
    fn header_lies_about_count() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
        assert!(matches!(
            parse(src, &limits()),
            Err(CloudError::TooManyPoints { .. })
        ));
        let src = b"ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n";
        let e = parse(src, &limits()).unwrap_err();
        assert!(matches!(
            e,
            CloudError::TooFewRows {
                needed: 5,
                available: 1,
                ..
            }
        ));
        assert_eq!(
            e.to_string(),
            "PLY data ends after 1 of the 5 rows its header declares"
        );
    }

    #[test]
    fn malformed_headers() {
        for src in [
            &b"ply\nformat ascii 1.0\nend_header\n"[..],
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
            b"ply\nformat weird 1.0\nelement vertex 0\nend_header\n",
            b"ply\nelement vertex 1\nproperty float x\n",
            b"ply\nformat ascii 1.0\nproperty float x\nend_header\n",
        ] {
            assert!(
                matches!(parse(src, &limits()), Err(CloudError::Header { .. })),
                "{src:?}"
            );
        }
    }

    #[test]
    fn float_colours_scale_to_bytes() {
        let src = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nproperty float r\nproperty float g\nproperty float b\nend_header\n0 0 0 1.0 0.5 0\n";
        let p = parse(src, &limits()).unwrap();
        assert_eq!(p.cloud.colors, Some(vec![[255, 128, 0]]));
    }
}
