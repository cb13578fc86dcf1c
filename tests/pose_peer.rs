//! The bridge's PoseStamped / PoseArray CDR against an independent implementation (rosbags, ROS 2
//! Jazzy types): messages rosbags serialises decode to the same values in both byte orders, and
//! messages the bridge serialises deserialise in rosbags to the values the bridge put in.

use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::pose::{
    decode_pose_array, decode_pose_stamped, encode_pose_array, encode_pose_stamped, Pose,
};
use tograsp_tests::{python, run_peer, PeerFiles};

fn pose_of(v: &serde_json::Value) -> Pose {
    let f: Vec<f64> = serde_json::from_value(v.clone()).expect("7 numbers");
    Pose {
        position: [f[0], f[1], f[2]],
        orientation_xyzw: [f[3], f[4], f[5], f[6]],
    }
}

/// Equal up to the last bit or so that the JSON text between the peers may cost.
fn assert_close(a: &[Pose], b: &[Pose], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (p, q) in a.iter().zip(b) {
        let d = p
            .position
            .iter()
            .chain(&p.orientation_xyzw)
            .zip(q.position.iter().chain(&q.orientation_xyzw))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-12, "{what}: {p:?} vs {q:?}");
    }
}

#[test]
fn poses_serialised_by_rosbags_decode() {
    let Some(py) = python("poses_serialised_by_rosbags_decode") else {
        return;
    };
    let peer = PeerFiles::write(&py, "poses");
    let e = &peer.expected;
    for name in ["stamped_le.cdr", "stamped_be.cdr"] {
        let b = std::fs::read(peer.dir.join(name)).expect("cdr");
        let (h, p) = decode_pose_stamped(&b).unwrap_or_else(|err| panic!("{name}: {err}"));
        assert_eq!(h.frame_id, e["frame_id"].as_str().expect("frame"), "{name}");
        assert_eq!(i64::from(h.sec), e["sec"].as_i64().expect("sec"));
        assert_eq!(i64::from(h.nanosec), e["nanosec"].as_i64().expect("ns"));
        assert_close(&[p], &[pose_of(&e["stamped"])], name);
    }
    let b = std::fs::read(peer.dir.join("array_le.cdr")).expect("cdr");
    let (_, poses) = decode_pose_array(&b).expect("array");
    let want: Vec<Pose> = e["array"]
        .as_array()
        .expect("array")
        .iter()
        .map(pose_of)
        .collect();
    assert_close(&poses, &want, "array");
}

#[test]
fn poses_the_bridge_serialises_read_back_in_rosbags() {
    let Some(py) = python("poses_the_bridge_serialises_read_back_in_rosbags") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-ours-poses-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let header = Header {
        sec: 1_700_000_123,
        nanosec: 456,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let poses: Vec<Pose> = (0..3)
        .map(|k| Pose {
            position: [0.01 * k as f64, 0.2, -0.3],
            orientation_xyzw: [0.0, (0.2 * k as f64).sin(), 0.0, (0.2 * k as f64).cos()],
        })
        .collect();
    for (name, big) in [
        ("ours_stamped_le.cdr", false),
        ("ours_stamped_be.cdr", true),
    ] {
        std::fs::write(dir.join(name), encode_pose_stamped(&header, &poses[1], big)).expect("w");
    }
    std::fs::write(
        dir.join("ours_array.cdr"),
        encode_pose_array(&header, &poses, false),
    )
    .expect("w");
    let out: serde_json::Value =
        serde_json::from_str(&run_peer(&py, &["read-poses", &dir.to_string_lossy()], ""))
            .expect("json");
    for name in ["ours_stamped_le.cdr", "ours_stamped_be.cdr"] {
        let m = &out[name];
        assert_eq!(m["frame_id"], "camera_depth_optical_frame", "{name}");
        assert_eq!(m["sec"], 1_700_000_123);
        assert_eq!(m["nanosec"], 456);
        assert_close(&[pose_of(&m["pose"])], &poses[1..2], name);
    }
    let got: Vec<Pose> = out["ours_array.cdr"]["poses"]
        .as_array()
        .expect("poses")
        .iter()
        .map(pose_of)
        .collect();
    assert_close(&got, &poses, "array");
    let _ = std::fs::remove_dir_all(&dir);
}
