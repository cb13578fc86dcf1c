//! The bridge's PointCloud2 decoder against real ROS 2 CDR bytes serialised by an independent
//! implementation (rosbags, ROS 2 Jazzy types): little and big endian, an organised cloud with
//! padding between fields and at row ends, NaN points and packed rgb.

use tograsp_bridge::ros2::pointcloud2::{decode, DecodeLimits};
use tograsp_tests::{python, PeerFiles};

#[test]
fn decodes_clouds_serialised_by_rosbags() {
    let Some(py) = python("decodes_clouds_serialised_by_rosbags") else {
        return;
    };
    let peer = PeerFiles::write(&py, "pointcloud2");
    let (dir, expected) = (&peer.dir, &peer.expected);
    for name in ["cloud_le.cdr", "cloud_be.cdr"] {
        let bytes = std::fs::read(dir.join(name)).expect("cdr");
        let d = decode(&bytes, &DecodeLimits::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((d.height, d.width), (4, 50), "{name}");
        assert_eq!(
            d.header.frame_id,
            expected["frame_id"].as_str().expect("frame"),
            "{name}"
        );
        assert_eq!(
            i64::from(d.header.sec),
            expected["sec"].as_i64().expect("sec")
        );
        assert_eq!(
            i64::from(d.header.nanosec),
            expected["nanosec"].as_i64().expect("nanosec")
        );
        assert_eq!(d.dropped_non_finite, 8, "{name}");
        assert_eq!(d.cloud.points, peer.points, "{name}");
        assert_eq!(d.cloud.colors.as_ref(), Some(&peer.colors), "{name}");
    }
}
