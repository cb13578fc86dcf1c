//! The bridge's PointCloud2 decoder against real ROS 2 CDR bytes serialised by an independent
//! implementation (rosbags, ROS 2 Jazzy types): little and big endian, an organised cloud with
//! padding between fields and at row ends, NaN points and packed rgb.

use tograsp_bridge::ros2::pointcloud2::{decode, DecodeLimits};
use tograsp_tests::{python, run_peer};

#[test]
fn decodes_clouds_serialised_by_rosbags() {
    let Some(py) = python("decodes_clouds_serialised_by_rosbags") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-pc2-{}", std::process::id()));
    run_peer(&py, &["pointcloud2", &dir.to_string_lossy()], "");
    let expected: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("expected.json")).expect("expected"),
    )
    .expect("json");
    let points: Vec<[f32; 3]> = serde_json::from_value(expected["points"].clone()).expect("points");
    let colors: Vec<[u8; 3]> = serde_json::from_value(expected["colors"].clone()).expect("colors");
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
        assert_eq!(d.cloud.points, points, "{name}");
        assert_eq!(d.cloud.colors.as_ref(), Some(&colors), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
