//! `tf2_msgs/TFMessage` as CDR: the transforms a ROS 2 robot publishes on `/tf` (its joints, from
//! `robot_state_publisher`) and `/tf_static` (fixed mounts, a camera's hand-eye calibration from
//! `static_transform_publisher`). The bridge reads them to know where a camera is on the robot.

use super::cdr::{CdrError, Reader, Writer};
use super::pointcloud2::Header;
use super::pose::Pose;
use nalgebra::Isometry3;

/// rmw_zenoh's DDS type name of TFMessage.
pub const TF_MESSAGE_TYPE: &str = "tf2_msgs::msg::dds_::TFMessage_";
/// RIHS01 hash of TFMessage (ROS 2 Jazzy).
pub const TF_MESSAGE_HASH: &str =
    "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087";

/// Most transforms one TFMessage may hold when decoded (a robot publishes tens).
pub const MAX_TRANSFORMS: usize = 10_000;

/// Longest frame id read, bytes.
const MAX_FRAME_ID: usize = 4096;

/// Fewest bytes one serialised TransformStamped takes: a stamp (8), two string lengths (4 each)
/// and seven float64 (56).
const MIN_TRANSFORM_BYTES: usize = 72;

/// `geometry_msgs/TransformStamped`: the pose of `child_frame_id` in `header.frame_id` at
/// `header`'s stamp.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformStamped {
    /// The parent frame and the stamp.
    pub header: Header,
    /// The frame whose pose this is.
    pub child_frame_id: String,
    /// `geometry_msgs/Transform`: the child's origin in the parent (translation, metres) and its
    /// rotation (x, y, z, w); the same wire layout as a `Pose`.
    pub transform: Pose,
}

impl TransformStamped {
    /// `child`'s `pose` in `header`'s frame at `header`'s stamp.
    pub fn of_isometry(header: Header, child: &str, pose: &Isometry3<f64>) -> Self {
        let (t, q) = (pose.translation.vector, pose.rotation.coords);
        Self {
            header,
            child_frame_id: child.into(),
            transform: Pose {
                position: [t.x, t.y, t.z],
                orientation_xyzw: [q.x, q.y, q.z, q.w],
            },
        }
    }
}

/// Serialise a TFMessage.
pub fn encode_tf_message(transforms: &[TransformStamped], big_endian: bool) -> Vec<u8> {
    let mut w = Writer::new(big_endian);
    w.u32(transforms.len() as u32);
    for t in transforms {
        t.header.write(&mut w);
        w.string(&t.child_frame_id);
        t.transform.write(&mut w);
    }
    w.finish()
}

/// Read a TFMessage (at most [`MAX_TRANSFORMS`] transforms).
pub fn decode_tf_message(buf: &[u8]) -> Result<Vec<TransformStamped>, CdrError> {
    let mut r = Reader::new(buf)?;
    let n = r.length(MAX_TRANSFORMS, MIN_TRANSFORM_BYTES)?;
    (0..n)
        .map(|_| {
            Ok(TransformStamped {
                header: Header::read(&mut r)?,
                child_frame_id: r.string(MAX_FRAME_ID)?,
                transform: Pose::read(&mut r)?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn transforms() -> Vec<TransformStamped> {
        (0..3)
            .map(|k| TransformStamped {
                header: Header {
                    sec: 1_700_000_000 + k,
                    nanosec: 5,
                    frame_id: format!("panda_link{k}"),
                },
                child_frame_id: format!("panda_link{}", k + 1),
                transform: Pose {
                    position: [0.0, 0.0, 0.333 * f64::from(k)],
                    orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
                },
            })
            .collect()
    }

    #[test]
    fn transforms_round_trip_in_both_byte_orders() {
        for big in [false, true] {
            let b = encode_tf_message(&transforms(), big);
            assert_eq!(decode_tf_message(&b).expect("decode"), transforms());
        }
        let empty = encode_tf_message(&[], false);
        assert_eq!(decode_tf_message(&empty).expect("decode"), vec![]);
    }

    #[test]
    fn truncated_and_hostile_messages_are_errors() {
        let b = encode_tf_message(&transforms(), false);
        for cut in [0, 3, 7, 20, b.len() - 1] {
            assert!(decode_tf_message(&b[..cut]).is_err(), "cut at {cut}");
        }
        // A message claiming a million transforms in a few bytes, and one over the limit.
        for n in [1_000_000u32, MAX_TRANSFORMS as u32 + 1] {
            let mut w = Writer::new(false);
            w.u32(n);
            assert!(matches!(
                decode_tf_message(&w.finish()),
                Err(CdrError::TooLong { .. }) | Err(CdrError::Truncated { .. })
            ));
        }
    }
}
