//! Point-cloud file parsers, from bytes, with typed errors and size limits.
//!
//! [`parse_cloud`] sniffs the format from the content (a file-name hint breaks ties) and dispatches
//! to [`ply`], [`pcd`], [`xyz`] or [`npy`]. Every parser drops points with a NaN or infinite
//! coordinate and counts them in [`ParsedCloud::dropped_non_finite`]; a file whose points are all
//! dropped is an error ([`CloudError::NoFinitePoints`]), so callers never receive an empty cloud
//! as success. [`units`] scales a file in other units to metres and says when a cloud read as
//! metres is too big to be one.

pub mod lzf;
pub mod npy;
pub mod pcd;
pub mod ply;
pub mod units;
pub mod xyz;

use crate::cloud::PointCloud;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The file formats tograsp reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Stanford PLY: ascii, binary little endian or binary big endian.
    Ply,
    /// Point Cloud Library PCD: ascii, binary or binary_compressed (LZF).
    Pcd,
    /// Whitespace- or comma-separated text, `x y z` first on each line (`.xyz`, `.txt`, `.csv`).
    Xyz,
    /// NumPy `.npy`, shape `(N, 3)` (or `(N, C ≥ 3)`, first three columns), `f4` or `f8`.
    Npy,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Ply => "PLY",
            Format::Pcd => "PCD",
            Format::Xyz => "XYZ",
            Format::Npy => "NPY",
        })
    }
}

impl Format {
    /// The format a file name's extension suggests, if any.
    pub fn from_file_name(name: &str) -> Option<Self> {
        let ext = name.rsplit('.').next()?.to_ascii_lowercase();
        match ext.as_str() {
            "ply" => Some(Format::Ply),
            "pcd" => Some(Format::Pcd),
            "xyz" | "txt" | "csv" | "pts" => Some(Format::Xyz),
            "npy" => Some(Format::Npy),
            _ => None,
        }
    }

    /// The format the first bytes announce; text without a known header is taken as XYZ.
    pub fn sniff(bytes: &[u8]) -> Option<Self> {
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Some(Format::Ply);
        }
        if bytes.starts_with(b"\x93NUMPY") {
            return Some(Format::Npy);
        }
        let head = &bytes[..bytes.len().min(512)];
        let text = String::from_utf8_lossy(head);
        let first = text
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty() && (!l.starts_with('#') || l.contains(".PCD")))?;
        if text.starts_with("# .PCD") || first.starts_with("VERSION") || first.starts_with("FIELDS")
        {
            return Some(Format::Pcd);
        }
        let looks_numeric = first
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty())
            .take(3)
            .all(|t| t.parse::<f64>().is_ok());
        looks_numeric.then_some(Format::Xyz)
    }
}

/// Limits a parser enforces before it allocates, so a hostile or huge file fails fast and cleanly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseLimits {
    /// Largest input accepted, in bytes.
    pub max_bytes: usize,
    /// Largest number of points a file may declare or contain.
    pub max_points: usize,
}

impl Default for ParseLimits {
    /// 1 GiB and 50 million points: a 10-million-point capture parses, a corrupt header that claims
    /// billions of points does not allocate.
    fn default() -> Self {
        Self {
            max_bytes: 1 << 30,
            max_points: 50_000_000,
        }
    }
}

/// Why a point-cloud file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CloudError {
    /// The input is larger than [`ParseLimits::max_bytes`].
    #[error("input is {size} bytes, over the limit of {limit} bytes")]
    TooLarge {
        /// Input size.
        size: usize,
        /// The limit in force.
        limit: usize,
    },
    /// The file declares or holds more points than [`ParseLimits::max_points`].
    #[error("{format}: {count} points, over the limit of {limit}")]
    TooManyPoints {
        /// Format being parsed.
        format: Format,
        /// Points declared or found.
        count: usize,
        /// The limit in force.
        limit: usize,
    },
    /// Neither the content nor the file name says which format this is.
    #[error("not a point-cloud file tograsp knows (PLY, PCD, XYZ/TXT or NPY)")]
    UnknownFormat,
    /// The header is malformed or describes something this reader does not support.
    #[error("{format} header: {reason}")]
    Header {
        /// Format being parsed.
        format: Format,
        /// What is wrong.
        reason: String,
    },
    /// A text data section ends before the header's count of rows (points, or the elements
    /// before them) is met.
    #[error("{format} data ends after {available} of the {needed} rows its header declares")]
    TooFewRows {
        /// Format being parsed.
        format: Format,
        /// Rows the header declares.
        needed: usize,
        /// Rows present.
        available: usize,
    },
    /// A binary data section ends before the header's promise is met.
    #[error("{format} data truncated: {needed} bytes needed, {available} present")]
    Truncated {
        /// Format being parsed.
        format: Format,
        /// Bytes the header implies.
        needed: usize,
        /// Bytes present.
        available: usize,
    },
    /// A text line (ascii PLY/PCD, XYZ) that does not parse.
    #[error("{format} line {line}: {reason}")]
    Syntax {
        /// Format being parsed.
        format: Format,
        /// 1-based line number in the file.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A compressed block (PCD binary_compressed) that does not decompress as declared.
    #[error("{format} compressed data corrupt: {reason}")]
    Compression {
        /// Format being parsed.
        format: Format,
        /// What is wrong.
        reason: String,
    },
    /// Every point had a NaN or infinite coordinate, or the file has no points at all.
    #[error("the cloud has no finite points ({dropped} NaN/Inf points dropped)")]
    NoFinitePoints {
        /// Points dropped for non-finite coordinates.
        dropped: usize,
    },
}

/// A parsed cloud and what the parser had to leave out.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedCloud {
    /// The finite points (and colours, where the file has them).
    pub cloud: PointCloud,
    /// The format that was read.
    pub format: Format,
    /// Points dropped because a coordinate was NaN or infinite.
    pub dropped_non_finite: usize,
}

/// Parse a point-cloud file from its bytes. `file_name` (optional) only breaks ties when the
/// content does not announce its format.
pub fn parse_cloud(
    bytes: &[u8],
    file_name: Option<&str>,
    limits: &ParseLimits,
) -> Result<ParsedCloud, CloudError> {
    if bytes.len() > limits.max_bytes {
        return Err(CloudError::TooLarge {
            size: bytes.len(),
            limit: limits.max_bytes,
        });
    }
    let format = Format::sniff(bytes)
        .or_else(|| file_name.and_then(Format::from_file_name))
        .ok_or(CloudError::UnknownFormat)?;
    match format {
        Format::Ply => ply::parse(bytes, limits),
        Format::Pcd => pcd::parse(bytes, limits),
        Format::Xyz => xyz::parse(bytes, limits),
        Format::Npy => npy::parse(bytes, limits),
    }
}

/// Collects points while parsing: drops non-finite ones, enforces the point limit, keeps colours
/// aligned. Shared by all parsers so they treat bad points the same way.
#[derive(Debug)]
pub(crate) struct CloudBuilder {
    format: Format,
    points: Vec<[f32; 3]>,
    colors: Option<Vec<[u8; 3]>>,
    dropped: usize,
}

impl CloudBuilder {
    /// A builder that expects about `capacity` points (capped: a header may lie) and keeps colours
    /// when `with_colors`.
    pub(crate) fn new(format: Format, capacity: usize, with_colors: bool) -> Self {
        let cap = capacity.min(1 << 22);
        Self {
            format,
            points: Vec::with_capacity(cap),
            colors: with_colors.then(|| Vec::with_capacity(cap)),
            dropped: 0,
        }
    }

    /// Fail early when a header declares more than the limit.
    pub(crate) fn check_declared(
        format: Format,
        count: usize,
        limits: &ParseLimits,
    ) -> Result<(), CloudError> {
        if count > limits.max_points {
            Err(CloudError::TooManyPoints {
                format,
                count,
                limit: limits.max_points,
            })
        } else {
            Ok(())
        }
    }

    /// Add one point (and its colour, used only when the builder keeps colours).
    pub(crate) fn push(
        &mut self,
        p: [f64; 3],
        color: [u8; 3],
        limits: &ParseLimits,
    ) -> Result<(), CloudError> {
        let q = [p[0] as f32, p[1] as f32, p[2] as f32];
        if !(q[0].is_finite() && q[1].is_finite() && q[2].is_finite()) {
            self.dropped += 1;
            return Ok(());
        }
        if self.points.len() >= limits.max_points {
            return Err(CloudError::TooManyPoints {
                format: self.format,
                count: self.points.len() + 1,
                limit: limits.max_points,
            });
        }
        self.points.push(q);
        if let Some(c) = self.colors.as_mut() {
            c.push(color);
        }
        Ok(())
    }

    /// The finished cloud, or [`CloudError::NoFinitePoints`] when nothing usable was read.
    pub(crate) fn finish(self) -> Result<ParsedCloud, CloudError> {
        if self.points.is_empty() {
            return Err(CloudError::NoFinitePoints {
                dropped: self.dropped,
            });
        }
        Ok(ParsedCloud {
            cloud: PointCloud {
                points: self.points,
                colors: self.colors,
            },
            format: self.format,
            dropped_non_finite: self.dropped,
        })
    }
}

/// The numeric types binary point formats store (PLY, PCD, NPY, ROS 2 PointCloud2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    /// `i8`.
    I8,
    /// `u8`.
    U8,
    /// `i16`.
    I16,
    /// `u16`.
    U16,
    /// `i32`.
    I32,
    /// `u32`.
    U32,
    /// `f32`.
    F32,
    /// `f64`.
    F64,
}

impl Scalar {
    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    /// Read one value at the start of `b` (which must hold [`Scalar::size`] bytes).
    pub fn read(self, b: &[u8], big_endian: bool) -> f64 {
        macro_rules! rd {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                if big_endian {
                    <$t>::from_be_bytes(a) as f64
                } else {
                    <$t>::from_le_bytes(a) as f64
                }
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => rd!(i16, 2),
            Scalar::U16 => rd!(u16, 2),
            Scalar::I32 => rd!(i32, 4),
            Scalar::U32 => rd!(u32, 4),
            Scalar::F32 => rd!(f32, 4),
            Scalar::F64 => rd!(f64, 8),
        }
    }
}

/// A colour channel from a stored value: integers are taken as 0–255, floats as 0–1.
pub(crate) fn channel_to_u8(v: f64, scalar: Scalar) -> u8 {
    let v = if matches!(scalar, Scalar::F32 | Scalar::F64) {
        v * 255.0
    } else {
        v
    };
    v.round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_each_format() {
        assert_eq!(Format::sniff(b"ply\nformat ascii 1.0\n"), Some(Format::Ply));
        assert_eq!(Format::sniff(b"\x93NUMPY\x01\x00"), Some(Format::Npy));
        assert_eq!(
            Format::sniff(b"# .PCD v0.7 - Point Cloud Data\nVERSION 0.7\n"),
            Some(Format::Pcd)
        );
        assert_eq!(
            Format::sniff(b"VERSION .7\nFIELDS x y z\n"),
            Some(Format::Pcd)
        );
        assert_eq!(Format::sniff(b"1.0 2.0 3.0\n"), Some(Format::Xyz));
        assert_eq!(Format::sniff(b"# comment\n1,2,3\n"), Some(Format::Xyz));
        assert_eq!(Format::sniff(b"\x89PNG\r\n\x1a\n"), None);
        assert_eq!(Format::sniff(b""), None);
    }

    #[test]
    fn rejects_unknown_and_oversized_input() {
        let limits = ParseLimits::default();
        assert_eq!(
            parse_cloud(b"GIF89a....", Some("cat.gif"), &limits),
            Err(CloudError::UnknownFormat)
        );
        let small = ParseLimits {
            max_bytes: 4,
            ..limits
        };
        assert!(matches!(
            parse_cloud(b"1 2 3\n", None, &small),
            Err(CloudError::TooLarge { size: 6, limit: 4 })
        ));
    }

    #[test]
    fn builder_drops_and_counts_non_finite_points() {
        let limits = ParseLimits::default();
        let mut b = CloudBuilder::new(Format::Xyz, 3, false);
        b.push([1.0, 2.0, 3.0], [0; 3], &limits).unwrap();
        b.push([f64::NAN, 2.0, 3.0], [0; 3], &limits).unwrap();
        b.push([1.0, f64::INFINITY, 3.0], [0; 3], &limits).unwrap();
        let parsed = b.finish().unwrap();
        assert_eq!(parsed.cloud.len(), 1);
        assert_eq!(parsed.dropped_non_finite, 2);
    }

    #[test]
    fn builder_without_finite_points_is_an_error() {
        let limits = ParseLimits::default();
        let mut b = CloudBuilder::new(Format::Xyz, 1, false);
        b.push([f64::NAN; 3], [0; 3], &limits).unwrap();
        assert_eq!(b.finish(), Err(CloudError::NoFinitePoints { dropped: 1 }));
    }

    #[test]
    fn values_beyond_f32_range_count_as_non_finite() {
        let limits = ParseLimits::default();
        let mut b = CloudBuilder::new(Format::Npy, 2, false);
        b.push([1e300, 0.0, 0.0], [0; 3], &limits).unwrap();
        b.push([0.0, 0.0, 0.0], [0; 3], &limits).unwrap();
        assert_eq!(b.finish().unwrap().dropped_non_finite, 1);
    }
}
