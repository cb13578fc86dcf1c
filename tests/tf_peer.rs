//! The bridge's TFMessage CDR and its transform buffer against independent implementations:
//! rosbags serialises a wrist camera's `/tf_static` and two samples of a moving joint on `/tf`
//! (both byte orders), and the buffer puts the camera where scipy's `Rotation` and `Slerp` put
//! it at stamps on and between the samples; messages the bridge serialises deserialise in rosbags
//! to the values it put in, and rosbags computes the RIHS01 hash of the bridge's rmw_zenoh key.

use std::time::Duration;
use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::pose::Pose;
use tograsp_bridge::ros2::tf::{
    decode_tf_message, encode_tf_message, TransformStamped, TF_MESSAGE_HASH,
};
use tograsp_bridge::tf_buffer::TfBuffer;
use tograsp_tests::{pose_gap, python, run_peer, wrist_camera_poses, PeerFiles};

fn numbers<const N: usize>(v: &serde_json::Value) -> [f64; N] {
    let all: Vec<f64> = serde_json::from_value(v.clone()).expect("numbers");
    all.try_into().expect("the right count of numbers")
}

#[test]
fn a_wrist_camera_serialised_by_rosbags_is_where_scipy_puts_it() {
    let Some(py) = python("a_wrist_camera_serialised_by_rosbags_is_where_scipy_puts_it") else {
        return;
    };
    let peer = PeerFiles::write(&py, "tf");
    let mut buffer = TfBuffer::new(Duration::from_secs(10));
    for (name, is_static) in [
        ("tf_static.cdr", true),
        ("tf_1.cdr", false),
        ("tf_2_be.cdr", false),
    ] {
        let bytes = std::fs::read(peer.dir.join(name)).expect("cdr");
        let transforms = decode_tf_message(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(transforms.len(), if is_static { 3 } else { 1 }, "{name}");
        for t in &transforms {
            buffer
                .insert(t, is_static)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
    let queries = wrist_camera_poses(&peer.expected);
    assert_eq!(queries.len(), 4);
    for (stamp, want) in &queries {
        let got = buffer
            .lookup("world", "camera_optical", *stamp)
            .unwrap_or_else(|e| panic!("{stamp}: {e}"));
        let (moved, turned) = pose_gap(&got, want);
        assert!(
            moved < 1e-9 && turned < 1e-9,
            "{stamp}: {moved} m, {turned} rad"
        );
    }
    // Before the first joint sample: tf2's extrapolation error, not a guess.
    let first = queries[0].0;
    assert!(buffer.lookup("world", "camera_optical", first - 1).is_err());
}

#[test]
fn transforms_the_bridge_serialises_read_back_in_rosbags() {
    let Some(py) = python("transforms_the_bridge_serialises_read_back_in_rosbags") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-ours-tf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let transforms: Vec<TransformStamped> = (0..3)
        .map(|k| TransformStamped {
            header: Header {
                sec: 1_700_000_100 + k,
                nanosec: 17 * k as u32,
                frame_id: format!("panda_link{k}"),
            },
            child_frame_id: format!("panda_link{}", k + 1),
            transform: Pose {
                position: [0.0, -0.316 * f64::from(k), 0.333],
                orientation_xyzw: [
                    (0.3 * f64::from(k)).sin(),
                    0.0,
                    0.0,
                    (0.3 * f64::from(k)).cos(),
                ],
            },
        })
        .collect();
    for (name, big) in [("ours_le.cdr", false), ("ours_be.cdr", true)] {
        std::fs::write(dir.join(name), encode_tf_message(&transforms, big)).expect("write");
    }
    let out: serde_json::Value =
        serde_json::from_str(&run_peer(&py, &["read-tf", &dir.to_string_lossy()], ""))
            .expect("json");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out["hash"], TF_MESSAGE_HASH);
    for name in ["ours_le.cdr", "ours_be.cdr"] {
        let got = out[name].as_array().expect("transforms");
        assert_eq!(got.len(), transforms.len(), "{name}");
        for (g, t) in got.iter().zip(&transforms) {
            assert_eq!(g["frame_id"], t.header.frame_id.as_str());
            assert_eq!(g["child_frame_id"], t.child_frame_id.as_str());
            assert_eq!(g["sec"], t.header.sec);
            assert_eq!(g["nanosec"], t.header.nanosec);
            let v: [f64; 7] = numbers(&g["transform"]);
            let want: Vec<f64> = t
                .transform
                .position
                .iter()
                .chain(&t.transform.orientation_xyzw)
                .copied()
                .collect();
            assert_eq!(v.to_vec(), want, "{name}");
        }
    }
}
