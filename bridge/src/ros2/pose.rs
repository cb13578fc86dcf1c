//! `geometry_msgs/PoseStamped` and `geometry_msgs/PoseArray` as CDR: how a selected grasp goes to
//! the robot controller (PoseStamped, in the frame and at the stamp of the cloud it was computed
//! on) and how headless mode publishes its ranked grasps (PoseArray).

use super::cdr::{CdrError, Reader, Writer};
use super::pointcloud2::Header;
use tograsp_core::grasp::Grasp;

/// rmw_zenoh's DDS type name of PoseStamped.
pub const POSE_STAMPED_TYPE: &str = "geometry_msgs::msg::dds_::PoseStamped_";
/// RIHS01 hash of PoseStamped (ROS 2 Jazzy).
pub const POSE_STAMPED_HASH: &str =
    "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8";
/// rmw_zenoh's DDS type name of PoseArray.
pub const POSE_ARRAY_TYPE: &str = "geometry_msgs::msg::dds_::PoseArray_";
/// RIHS01 hash of PoseArray (ROS 2 Jazzy).
pub const POSE_ARRAY_HASH: &str =
    "RIHS01_af0cc36d190e104d546d168d6b39df04fa4b4ccecf59cb4c9ed328d3d5004aa0";

/// Most poses a PoseArray may hold when decoded.
pub const MAX_POSES: usize = 100_000;

/// `geometry_msgs/Pose`: position (metres) and orientation quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub position: [f64; 3],
    /// Orientation, unit quaternion (x, y, z, w).
    pub orientation_xyzw: [f64; 4],
}

impl Pose {
    /// A grasp's pose (gripper frame → cloud frame).
    pub fn of_grasp(g: &Grasp) -> Self {
        let t = g.pose.translation.vector;
        let q = g.pose.rotation;
        Self {
            position: [t.x, t.y, t.z].map(f64::from),
            orientation_xyzw: [q.i, q.j, q.k, q.w].map(f64::from),
        }
    }

    pub(crate) fn read(r: &mut Reader) -> Result<Self, CdrError> {
        Ok(Self {
            position: [r.f64()?, r.f64()?, r.f64()?],
            orientation_xyzw: [r.f64()?, r.f64()?, r.f64()?, r.f64()?],
        })
    }

    pub(crate) fn write(&self, w: &mut Writer) {
        for v in self.position.iter().chain(&self.orientation_xyzw) {
            w.f64(*v);
        }
    }
}

/// Serialise a PoseStamped.
pub fn encode_pose_stamped(header: &Header, pose: &Pose, big_endian: bool) -> Vec<u8> {
    let mut w = Writer::new(big_endian);
    header.write(&mut w);
    pose.write(&mut w);
    w.finish()
}

/// Read a PoseStamped.
pub fn decode_pose_stamped(buf: &[u8]) -> Result<(Header, Pose), CdrError> {
    let mut r = Reader::new(buf)?;
    let h = Header::read(&mut r)?;
    Ok((h, Pose::read(&mut r)?))
}

/// Serialise a PoseArray.
pub fn encode_pose_array(header: &Header, poses: &[Pose], big_endian: bool) -> Vec<u8> {
    let mut w = Writer::new(big_endian);
    header.write(&mut w);
    w.u32(poses.len() as u32);
    for p in poses {
        p.write(&mut w);
    }
    w.finish()
}

/// Read a PoseArray (at most [`MAX_POSES`] poses).
pub fn decode_pose_array(buf: &[u8]) -> Result<(Header, Vec<Pose>), CdrError> {
    let mut r = Reader::new(buf)?;
    let h = Header::read(&mut r)?;
    let n = r.length(MAX_POSES, 56)?;
    let poses = (0..n)
        .map(|_| Pose::read(&mut r))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((h, poses))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            sec: 1_700_000_000,
            nanosec: 7,
            frame_id: "camera_color_optical_frame".into(),
        }
    }

    fn pose(k: f64) -> Pose {
        Pose {
            position: [0.1 * k, -0.2, 0.35],
            orientation_xyzw: [0.0, 0.0, (0.5f64).sin(), (0.5f64).cos()],
        }
    }

    #[test]
    fn poses_round_trip_in_both_byte_orders() {
        for big in [false, true] {
            let b = encode_pose_stamped(&header(), &pose(1.0), big);
            assert_eq!(decode_pose_stamped(&b).unwrap(), (header(), pose(1.0)));
            let arr: Vec<Pose> = (0..5).map(|k| pose(k as f64)).collect();
            let b = encode_pose_array(&header(), &arr, big);
            assert_eq!(decode_pose_array(&b).unwrap(), (header(), arr));
        }
    }

    #[test]
    fn truncated_and_hostile_messages_are_errors() {
        let b = encode_pose_stamped(&header(), &pose(1.0), false);
        for cut in [0, 3, 10, b.len() - 1] {
            assert!(decode_pose_stamped(&b[..cut]).is_err(), "cut at {cut}");
        }
        // A PoseArray claiming a billion poses in a few bytes.
        let mut w = Writer::new(false);
        header().write(&mut w);
        w.u32(1_000_000_000);
        assert!(matches!(
            decode_pose_array(&w.finish()),
            Err(CdrError::TooLong { .. }) | Err(CdrError::Truncated { .. })
        ));
    }
}
