//! The bridge's PointCloud2 decoder against real ROS 2 CDR bytes serialised by an independent
//! implementation (rosbags, ROS 2 Jazzy types): little and big endian, an organised cloud with
//! padding between fields and at row ends, NaN points and packed rgb; and the clouds the bridge
//! serialises (the demo camera's, headless mode's heatmap with its `intensity`) read back by
//! rosbags.

use tograsp_bridge::ros2::pointcloud2::{
    decode, encode, encode_with_intensity, DecodeLimits, Header,
};
use tograsp_core::PointCloud;
use tograsp_tests::{python, run_peer, PeerFiles};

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

#[test]
fn clouds_the_bridge_serialises_read_back_in_rosbags() {
    let Some(py) = python("clouds_the_bridge_serialises_read_back_in_rosbags") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-ours-clouds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let header = Header {
        sec: 1_700_000_321,
        nanosec: 654,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let points: Vec<[f32; 3]> = (0..40)
        .map(|i| {
            let t = i as f32 * 0.1;
            [t.cos() * 0.04, t.sin() * 0.04, 0.5 + 0.001 * i as f32]
        })
        .collect();
    let heat: Vec<f32> = (0..40).map(|i| i as f32 / 39.0).collect();
    let coloured = PointCloud {
        points: points.clone(),
        colors: Some((0..40u8).map(|i| [i, 255 - i, 7]).collect()),
    };
    let plain = PointCloud::from_points(points.clone());
    for (name, bytes) in [
        (
            "heat_le.cdr",
            encode_with_intensity(&plain, Some(&heat), &header, false),
        ),
        (
            "heat_be.cdr",
            encode_with_intensity(&plain, Some(&heat), &header, true),
        ),
        (
            "rgb_heat_le.cdr",
            encode_with_intensity(&coloured, Some(&heat), &header, false),
        ),
        ("camera_le.cdr", encode(&coloured, &header, false)),
    ] {
        std::fs::write(dir.join(name), bytes).expect("write");
    }
    let out: serde_json::Value =
        serde_json::from_str(&run_peer(&py, &["read-clouds", &dir.to_string_lossy()], ""))
            .expect("json");
    let floats = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array()
            .expect("array")
            .iter()
            .map(|x| x.as_f64().expect("number") as f32)
            .collect()
    };
    for (name, fields) in [
        ("heat_le.cdr", vec!["x", "y", "z", "intensity"]),
        ("heat_be.cdr", vec!["x", "y", "z", "intensity"]),
        ("rgb_heat_le.cdr", vec!["x", "y", "z", "rgb", "intensity"]),
        ("camera_le.cdr", vec!["x", "y", "z", "rgb"]),
    ] {
        let m = &out[name];
        assert_eq!(m["frame_id"], "camera_depth_optical_frame", "{name}");
        assert_eq!(
            (m["sec"].as_i64(), m["nanosec"].as_i64()),
            (Some(1_700_000_321), Some(654))
        );
        assert_eq!(
            (m["height"].as_u64(), m["width"].as_u64()),
            (Some(1), Some(40)),
            "{name}"
        );
        let names: Vec<&str> = m["fields"]
            .as_array()
            .expect("fields")
            .iter()
            .map(|f| f.as_str().expect("name"))
            .collect();
        assert_eq!(names, fields, "{name}");
        let got: Vec<[f32; 3]> = m["points"]
            .as_array()
            .expect("points")
            .iter()
            .map(|p| {
                let v = floats(p);
                [v[0], v[1], v[2]]
            })
            .collect();
        assert_eq!(got, points, "{name}");
        if fields.contains(&"intensity") {
            assert_eq!(floats(&m["intensity"]), heat, "{name}");
        }
        if fields.contains(&"rgb") {
            let colors: Vec<[u8; 3]> = m["colors"]
                .as_array()
                .expect("colors")
                .iter()
                .map(|c| {
                    let v = floats(c);
                    [v[0] as u8, v[1] as u8, v[2] as u8]
                })
                .collect();
            assert_eq!(Some(&colors), coloured.colors.as_ref(), "{name}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
