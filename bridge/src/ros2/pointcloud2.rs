//! `sensor_msgs/PointCloud2` over CDR, as ROS 2 cameras publish it.
//!
//! Layout: `std_msgs/Header header` (`builtin_interfaces/Time stamp {int32 sec, uint32 nanosec}`,
//! `string frame_id`), `uint32 height, width`, `PointField[] fields` (`string name, uint32 offset,
//! uint8 datatype, uint32 count`), `bool is_bigendian`, `uint32 point_step, row_step`,
//! `uint8[] data`, `bool is_dense`. Datatypes 1–8 are i8, u8, i16, u16, i32, u32, f32, f64.
//! [`decode`] reads `x y z` of any numeric type at any offset, with any `point_step` and
//! `row_step`, organised (height > 1) or not; points with a non-finite coordinate are dropped and
//! counted; `rgb` / `rgba` (packed `0x00RRGGBB` in a 4-byte field, PCL's convention) become colours.

use super::cdr::{CdrError, Reader, Writer};
use tograsp_core::io::Scalar;
use tograsp_core::PointCloud;

/// The message's type name, as in rmw_zenoh key expressions.
pub const TYPE_NAME: &str = "sensor_msgs::msg::dds_::PointCloud2_";
/// RIHS01 type hash of `sensor_msgs/msg/PointCloud2` (ROS 2 Jazzy).
pub const TYPE_HASH: &str =
    "RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5";

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Header {
    /// Stamp, seconds.
    pub sec: i32,
    /// Stamp, nanoseconds.
    pub nanosec: u32,
    /// Frame of the data.
    pub frame_id: String,
}

impl Header {
    /// Read a header (stamp, then frame id up to 4096 bytes).
    pub fn read(r: &mut Reader) -> Result<Self, CdrError> {
        Ok(Self {
            sec: r.i32()?,
            nanosec: r.u32()?,
            frame_id: r.string(4096)?,
        })
    }

    /// Write a header.
    pub fn write(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.u32(self.nanosec);
        w.string(&self.frame_id);
    }

    /// The stamp as nanoseconds since the epoch.
    pub fn stamp_ns(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// A header at `stamp_ns` (nanoseconds since the epoch) in `frame_id`; seconds beyond
    /// `i32` saturate, as `builtin_interfaces/Time` cannot hold them.
    pub fn at(stamp_ns: i64, frame_id: &str) -> Self {
        let sec = stamp_ns.div_euclid(1_000_000_000);
        Self {
            sec: sec.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32,
            nanosec: stamp_ns.rem_euclid(1_000_000_000) as u32,
            frame_id: frame_id.into(),
        }
    }
}

/// `sensor_msgs/PointField`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PointField {
    /// Field name (`x`, `y`, `z`, `rgb`, `intensity`, …).
    pub name: String,
    /// Byte offset within a point.
    pub offset: u32,
    /// Datatype code, 1–8.
    pub datatype: u8,
    /// Elements in the field.
    pub count: u32,
}

fn scalar(datatype: u8) -> Option<Scalar> {
    Some(match datatype {
        1 => Scalar::I8,
        2 => Scalar::U8,
        3 => Scalar::I16,
        4 => Scalar::U16,
        5 => Scalar::I32,
        6 => Scalar::U32,
        7 => Scalar::F32,
        8 => Scalar::F64,
        _ => return None,
    })
}

/// Why a PointCloud2 message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Pc2Error {
    /// The CDR does not parse.
    #[error("CDR: {0}")]
    Cdr(#[from] CdrError),
    /// The message is larger than [`DecodeLimits::max_bytes`].
    #[error("message of {size} bytes exceeds the limit of {limit}")]
    TooLarge {
        /// Message size.
        size: usize,
        /// The limit.
        limit: usize,
    },
    /// More points than [`DecodeLimits::max_points`].
    #[error("{count} points exceed the limit of {limit}")]
    TooManyPoints {
        /// Points declared.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// A field tograsp needs is missing or unusable.
    #[error("field {name}: {reason}")]
    Field {
        /// The field.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Dimensions, steps and data length disagree.
    #[error("layout: {0}")]
    Layout(String),
    /// Every point was NaN/Inf, or the cloud is empty.
    #[error("no finite points ({dropped} dropped)")]
    NoFinitePoints {
        /// Points dropped.
        dropped: usize,
    },
}

/// Limits applied before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DecodeLimits {
    /// Largest message accepted.
    pub max_bytes: usize,
    /// Most points accepted.
    pub max_points: usize,
}

impl Default for DecodeLimits {
    /// 256 MiB, 8 million points (a 4K organised depth cloud).
    fn default() -> Self {
        Self {
            max_bytes: 256 << 20,
            max_points: 8_000_000,
        }
    }
}

/// A decoded cloud and what came with it.
#[derive(Debug, Clone, PartialEq)]
pub struct DecodedCloud {
    /// The message header (frame and stamp the grasps must carry back).
    pub header: Header,
    /// The finite points, with colours when the message has `rgb`/`rgba`.
    pub cloud: PointCloud,
    /// Per kept point, its `intensity` field (any numeric type) when the message has one.
    pub intensity: Option<Vec<f32>>,
    /// Points dropped for NaN/Inf coordinates.
    pub dropped_non_finite: usize,
    /// Organised height (1 for unorganised clouds).
    pub height: u32,
    /// Organised width.
    pub width: u32,
}

/// Decode a CDR-serialised PointCloud2 (encapsulation header included).
pub fn decode(buf: &[u8], limits: &DecodeLimits) -> Result<DecodedCloud, Pc2Error> {
    if buf.len() > limits.max_bytes {
        return Err(Pc2Error::TooLarge {
            size: buf.len(),
            limit: limits.max_bytes,
        });
    }
    let mut r = Reader::new(buf)?;
    let header = Header::read(&mut r)?;
    let height = r.u32()?;
    let width = r.u32()?;
    let nfields = r.length(1024, 13)?;
    let mut fields = Vec::with_capacity(nfields);
    for _ in 0..nfields {
        fields.push(PointField {
            name: r.string(256)?,
            offset: r.u32()?,
            datatype: r.u8()?,
            count: r.u32()?,
        });
    }
    let big = r.bool()?;
    let point_step = r.u32()? as usize;
    let row_step = r.u32()? as usize;
    let data = r.bytes(limits.max_bytes)?;
    // is_dense is informational; a message cut right after the data is still usable.
    let _is_dense = r.bool().unwrap_or(false);

    let count = (height as usize).saturating_mul(width as usize);
    if count > limits.max_points {
        return Err(Pc2Error::TooManyPoints {
            count,
            limit: limits.max_points,
        });
    }
    let field = |name: &str| -> Result<(usize, Scalar), Pc2Error> {
        let f = fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| Pc2Error::Field {
                name: name.into(),
                reason: "missing".into(),
            })?;
        let s = scalar(f.datatype).ok_or_else(|| Pc2Error::Field {
            name: name.into(),
            reason: format!("datatype {}", f.datatype),
        })?;
        let end = f.offset as usize + s.size();
        if end > point_step {
            return Err(Pc2Error::Field {
                name: name.into(),
                reason: format!("ends at byte {end}, past point_step {point_step}"),
            });
        }
        Ok((f.offset as usize, s))
    };
    let xyz = [field("x")?, field("y")?, field("z")?];
    let rgb = field("rgb")
        .or_else(|_| field("rgba"))
        .ok()
        .filter(|(_, s)| s.size() == 4);
    // Optional, as colours are: a camera whose intensity field is unusable still gives points.
    let intensity_field = field("intensity").ok();
    if count > 0 {
        if row_step < (width as usize).saturating_mul(point_step) {
            return Err(Pc2Error::Layout(format!(
                "row_step {row_step} < width {width} × point_step {point_step}"
            )));
        }
        let need = (height as usize - 1)
            .saturating_mul(row_step)
            .saturating_add((width as usize).saturating_mul(point_step));
        if data.len() < need {
            return Err(Pc2Error::Layout(format!(
                "{} data bytes, {need} needed",
                data.len()
            )));
        }
    }
    let mut points = Vec::with_capacity(count);
    let mut colors = rgb.map(|_| Vec::with_capacity(count));
    let mut intensity = intensity_field.map(|_| Vec::with_capacity(count));
    let mut dropped = 0;
    for row in 0..height as usize {
        for col in 0..width as usize {
            let p = &data[row * row_step + col * point_step..][..point_step];
            let v = xyz.map(|(o, s)| s.read(&p[o..], big) as f32);
            if !v.iter().all(|x| x.is_finite()) {
                dropped += 1;
                continue;
            }
            points.push(v);
            if let (Some(c), Some((o, _))) = (colors.as_mut(), rgb) {
                let a = [p[o], p[o + 1], p[o + 2], p[o + 3]];
                let packed = if big {
                    u32::from_be_bytes(a)
                } else {
                    u32::from_le_bytes(a)
                };
                c.push([(packed >> 16) as u8, (packed >> 8) as u8, packed as u8]);
            }
            if let (Some(v), Some((o, s))) = (intensity.as_mut(), intensity_field) {
                v.push(s.read(&p[o..], big) as f32);
            }
        }
    }
    if points.is_empty() {
        return Err(Pc2Error::NoFinitePoints { dropped });
    }
    Ok(DecodedCloud {
        header,
        cloud: PointCloud { points, colors },
        intensity,
        dropped_non_finite: dropped,
        height,
        width,
    })
}

/// Encode an unorganised cloud: `x y z` float32 (+ packed `rgb` float32 with colours), CDR in the
/// given byte order, point data in the same order. This is what the bridge's demo camera sends.
pub fn encode(cloud: &PointCloud, header: &Header, big_endian: bool) -> Vec<u8> {
    encode_with_intensity(cloud, None, header, big_endian)
}

/// [`encode`] with a float32 `intensity` field after the others, one value per point (what RViz
/// colours a cloud by: headless mode's heatmap). `None`, or a slice whose length is not the
/// cloud's, writes no such field.
pub fn encode_with_intensity(
    cloud: &PointCloud,
    intensity: Option<&[f32]>,
    header: &Header,
    big_endian: bool,
) -> Vec<u8> {
    let with_rgb = cloud.colors.is_some();
    let intensity = intensity.filter(|v| v.len() == cloud.len());
    let mut names = vec!["x", "y", "z"];
    if with_rgb {
        names.push("rgb");
    }
    if intensity.is_some() {
        names.push("intensity");
    }
    let point_step = 4 * names.len() as u32;
    let mut w = Writer::new(big_endian);
    header.write(&mut w);
    w.u32(1);
    w.u32(cloud.len() as u32);
    w.u32(names.len() as u32);
    for (i, n) in names.iter().enumerate() {
        w.string(n);
        w.u32(4 * i as u32);
        w.u8(7);
        w.u32(1);
    }
    w.bool(big_endian);
    w.u32(point_step);
    w.u32(point_step * cloud.len() as u32);
    let mut data = Vec::with_capacity(cloud.len() * point_step as usize);
    let put = |d: &mut Vec<u8>, v: u32| {
        d.extend(if big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        })
    };
    for (i, p) in cloud.points.iter().enumerate() {
        for v in p {
            put(&mut data, v.to_bits());
        }
        if let Some(c) = &cloud.colors {
            let [r, g, b] = c[i];
            put(
                &mut data,
                u32::from(r) << 16 | u32::from(g) << 8 | u32::from(b),
            );
        }
        if let Some(v) = intensity {
            put(&mut data, v[i].to_bits());
        }
    }
    w.bytes(&data);
    w.bool(true);
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            sec: 1_700_000_000,
            nanosec: 5,
            frame_id: "camera_depth_optical_frame".into(),
        }
    }

    fn cloud() -> PointCloud {
        PointCloud {
            points: vec![[0.1, 0.2, 0.3], [-1.0, 2.5, 4.0], [0.0, 0.0, 1.0]],
            colors: Some(vec![[255, 0, 10], [1, 2, 3], [9, 8, 7]]),
        }
    }

    #[test]
    fn round_trip_both_byte_orders() {
        for be in [false, true] {
            let d = decode(&encode(&cloud(), &header(), be), &DecodeLimits::default()).unwrap();
            assert_eq!(d.cloud, cloud(), "big endian {be}");
            assert_eq!(d.header, header());
            assert_eq!(d.header.stamp_ns(), 1_700_000_000_000_000_005);
        }
    }

    /// An organised 2×2 cloud with f64 coordinates at odd offsets, padding, a NaN point and
    /// row padding — the shape real depth cameras send.
    fn organised(big: bool) -> Vec<u8> {
        let mut w = Writer::new(false);
        w.i32(1);
        w.u32(2);
        w.string("cam");
        w.u32(2);
        w.u32(2);
        w.u32(4);
        for (n, off, dt) in [
            ("intensity", 0u32, 2u8),
            ("x", 4, 8),
            ("y", 12, 8),
            ("z", 20, 8),
        ] {
            w.string(n);
            w.u32(off);
            w.u8(dt);
            w.u32(1);
        }
        w.bool(big);
        let point_step = 32u32;
        let row_step = 2 * point_step + 8;
        w.u32(point_step);
        w.u32(row_step);
        let mut data = Vec::new();
        let pts = [
            [1.0f64, 2.0, 3.0],
            [f64::NAN, 0.0, 0.0],
            [4.0, 5.0, 6.0],
            [7.0, 8.0, 9.0],
        ];
        for row in 0..2 {
            for col in 0..2 {
                let mut rec = vec![0u8; point_step as usize];
                for k in 0..3 {
                    let b = if big {
                        pts[row * 2 + col][k].to_be_bytes()
                    } else {
                        pts[row * 2 + col][k].to_le_bytes()
                    };
                    rec[4 + 8 * k..12 + 8 * k].copy_from_slice(&b);
                }
                data.extend(rec);
            }
            data.extend([0xAA; 8]);
        }
        w.bytes(&data);
        w.bool(false);
        w.finish()
    }

    #[test]
    fn intensity_round_trips_beside_colours_and_a_wrong_length_writes_none() {
        let heat = [0.25, 1.0, 0.0];
        for be in [false, true] {
            let bytes = encode_with_intensity(&cloud(), Some(&heat), &header(), be);
            let d = decode(&bytes, &DecodeLimits::default()).unwrap();
            assert_eq!(d.cloud, cloud(), "big endian {be}");
            assert_eq!(d.intensity.as_deref(), Some(&heat[..]));
        }
        let plain = PointCloud::from_points(cloud().points);
        let d = decode(
            &encode_with_intensity(&plain, Some(&heat), &header(), false),
            &DecodeLimits::default(),
        )
        .unwrap();
        assert_eq!(
            (d.cloud.colors, d.intensity.as_deref()),
            (None, Some(&heat[..]))
        );
        let short = encode_with_intensity(&plain, Some(&heat[..2]), &header(), false);
        assert_eq!(short, encode(&plain, &header(), false));
        let d = decode(&short, &DecodeLimits::default()).unwrap();
        assert_eq!(d.intensity, None);
    }

    #[test]
    fn organised_padded_double_clouds_with_nans() {
        for big in [false, true] {
            let d = decode(&organised(big), &DecodeLimits::default()).unwrap();
            assert_eq!(
                d.cloud.points,
                vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]
            );
            assert_eq!(d.dropped_non_finite, 1);
            assert_eq!((d.height, d.width), (2, 2));
            assert_eq!(d.cloud.colors, None);
            // The u8 intensity of the kept points (all 0 here), aligned with them.
            assert_eq!(d.intensity, Some(vec![0.0; 3]));
        }
    }

    #[test]
    fn hostile_messages_are_typed_errors() {
        let good = encode(&cloud(), &header(), false);
        for cut in [0, 3, 10, 40, good.len() - 20] {
            assert!(
                decode(&good[..cut], &DecodeLimits::default()).is_err(),
                "cut at {cut}"
            );
        }
        let small = DecodeLimits {
            max_points: 2,
            ..DecodeLimits::default()
        };
        assert!(matches!(
            decode(&good, &small),
            Err(Pc2Error::TooManyPoints { .. })
        ));
        let tiny = DecodeLimits {
            max_bytes: 10,
            ..DecodeLimits::default()
        };
        assert!(matches!(
            decode(&good, &tiny),
            Err(Pc2Error::TooLarge { .. })
        ));
        let nan = PointCloud::from_points(vec![[f32::NAN; 3]]);
        assert_eq!(
            decode(&encode(&nan, &header(), false), &DecodeLimits::default()),
            Err(Pc2Error::NoFinitePoints { dropped: 1 })
        );
    }

    #[test]
    fn missing_or_misplaced_fields() {
        let mut w = Writer::new(false);
        w.i32(0);
        w.u32(0);
        w.string("f");
        w.u32(1);
        w.u32(1);
        w.u32(2);
        for (n, off) in [("x", 0u32), ("y", 4)] {
            w.string(n);
            w.u32(off);
            w.u8(7);
            w.u32(1);
        }
        w.bool(false);
        w.u32(8);
        w.u32(8);
        w.bytes(&[0; 8]);
        w.bool(true);
        assert!(matches!(
            decode(&w.finish(), &DecodeLimits::default()),
            Err(Pc2Error::Field { .. })
        ));
    }
}
