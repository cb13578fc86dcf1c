//! The bridge's MarkerArray CDR (headless mode's gripper wireframes for RViz) against an
//! independent implementation: rosbags deserialises the bridge's bytes with the Jazzy types (both
//! byte orders) and the Humble ones, and computes the RIHS01 hash the bridge's rmw_zenoh key
//! carries.

use tograsp_bridge::ros2::marker::{
    encode_marker_array, gripper_lines, LINE_WIDTH, MARKER_ARRAY_HASH, NAMESPACE,
};
use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::pose::Pose;
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::{Grasp, Task};
use tograsp_tests::{python, run_peer};

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).expect("numbers")
}

#[test]
fn markers_the_bridge_serialises_read_back_in_rosbags() {
    let Some(py) = python("markers_the_bridge_serialises_read_back_in_rosbags") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-ours-markers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let header = Header {
        sec: 1_700_000_777,
        nanosec: 888,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let grasps: Vec<Grasp> = [(0.9, 0.06), (0.55, 0.04), (0.1, 0.08)]
        .iter()
        .enumerate()
        .map(|(k, &(score, width))| {
            let a = 0.3 * k as f32;
            GraspRecord {
                id: format!("g{k}"),
                task: Task::Pour,
                score,
                width,
                position: [0.01 * k as f32, -0.02, 0.5],
                orientation_xyzw: [0.0, a.sin(), 0.0, a.cos()],
            }
            .to_grasp()
            .expect("a unit quaternion")
        })
        .collect();
    for (name, big) in [
        ("jazzy_le.cdr", false),
        ("jazzy_be.cdr", true),
        ("humble_le.cdr", false),
    ] {
        let bytes = encode_marker_array(&header, &grasps, big);
        std::fs::write(dir.join(name), bytes).expect("write");
    }
    let out: serde_json::Value = serde_json::from_str(&run_peer(
        &py,
        &["read-markers", &dir.to_string_lossy()],
        "",
    ))
    .expect("json");
    assert_eq!(out["hash"], MARKER_ARRAY_HASH);
    for name in ["jazzy_le.cdr", "jazzy_be.cdr", "humble_le.cdr"] {
        let markers = out[name].as_array().expect("markers");
        assert_eq!(markers.len(), grasps.len() + 1, "{name}");
        // First a DELETEALL, so the last detection's grippers go.
        assert_eq!(markers[0]["action"], 3, "{name}");
        let mut reds = Vec::new();
        for (k, (m, g)) in markers[1..].iter().zip(&grasps).enumerate() {
            assert_eq!(
                (m["ns"].as_str(), m["id"].as_u64()),
                (Some(NAMESPACE), Some(k as u64))
            );
            assert_eq!(
                (m["type"].as_i64(), m["action"].as_i64()),
                (Some(5), Some(0)),
                "{name}"
            );
            assert_eq!(m["frame_id"], "camera_depth_optical_frame");
            assert_eq!(
                (m["sec"].as_i64(), m["nanosec"].as_i64()),
                (Some(1_700_000_777), Some(888))
            );
            let want = Pose::of_grasp(g);
            let pose = numbers(&m["pose"]);
            for (a, b) in pose
                .iter()
                .zip(want.position.iter().chain(&want.orientation_xyzw))
            {
                assert!((a - b).abs() < 1e-12, "{name}: {pose:?} vs {want:?}");
            }
            assert_eq!(numbers(&m["scale"])[0], LINE_WIDTH);
            let lines: Vec<[f32; 3]> = m["points"]
                .as_array()
                .expect("points")
                .iter()
                .map(|p| {
                    let v = numbers(p);
                    [v[0] as f32, v[1] as f32, v[2] as f32]
                })
                .collect();
            assert_eq!(lines, gripper_lines(g.width), "{name}");
            let rgba = numbers(&m["color"]);
            assert_eq!(rgba[3], 1.0);
            reds.push(rgba[0] - rgba[2]);
        }
        // Red is best: the redder a gripper, the higher its score.
        assert!(reds.windows(2).all(|w| w[0] > w[1]), "{name}: {reds:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
