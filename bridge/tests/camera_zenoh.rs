//! Camera clouds over real Zenoh sessions (two peers on 127.0.0.1, multicast scouting off): a
//! publisher plays the camera on the rmw_zenoh key (with and without the attachment, and garbage)
//! and on the zenoh-bridge-ros2dds key; the bridge's subscriber keeps the newest valid cloud and
//! counts the rest.

mod common;

use std::time::Duration;
use tograsp_bridge::camera::{CameraConfig, CameraIn};
use tograsp_bridge::ros2::pointcloud2::{encode, DecodeLimits, Header};
use tograsp_bridge::ros2::rmw::Attachment;
use tograsp_bridge::session::Distro;
use tograsp_core::PointCloud;
use zenoh::Wait;

#[test]
fn the_bridge_keeps_the_newest_valid_camera_cloud() {
    common::within(60, newest_valid_cloud);
}

fn newest_valid_cloud() {
    let (bridge, camera, _) = common::sessions();
    let cam = CameraIn::start(
        &bridge,
        &CameraConfig {
            domain: 0,
            topic: "/camera/depth/points".into(),
            distro: Distro::Jazzy,
            limits: DecodeLimits::default(),
        },
    )
    .expect("subscribe");
    assert!(cam
        .rmw_key
        .starts_with("0/camera/depth/points/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_"));
    // Give the two peers a moment to exchange their declarations.
    std::thread::sleep(Duration::from_millis(500));

    let cloud =
        |n: usize| PointCloud::from_points((0..n).map(|i| [i as f32 * 0.01, 0.0, 0.5]).collect());
    let header = Header {
        sec: 1_700_000_000,
        nanosec: 5,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let att = |seq: i64| {
        Attachment {
            sequence: seq,
            timestamp_ns: 1_700_000_000_000_000_005,
            gid: [9; 16],
        }
        .encode()
    };
    let put = |key: &str, payload: Vec<u8>, attachment: Option<Vec<u8>>| {
        let b = camera.put(key, payload);
        match attachment {
            Some(a) => b.attachment(a).wait(),
            None => b.wait(),
        }
        .expect("put");
    };
    put(
        &cam.rmw_key,
        encode(&cloud(10), &header, false),
        Some(att(1)),
    );
    put(&cam.rmw_key, encode(&cloud(11), &header, false), None);
    put(&cam.rmw_key, vec![0, 1, 0, 0, 7, 7], Some(att(2)));
    let s = common::wait_until(
        || cam.stats(),
        |s| s.received >= 1 && s.bad_attachment >= 1 && s.malformed >= 1,
    );
    assert_eq!(
        (s.received, s.bad_attachment, s.malformed),
        (1, 1, 1),
        "{s:?}"
    );
    let f = cam.take_latest().expect("a cloud");
    assert_eq!(f.cloud.cloud.len(), 10);
    assert_eq!(f.cloud.header, header);
    assert_eq!(f.attachment.map(|a| a.sequence), Some(1));
    assert!(cam.take_latest().is_none(), "taken once");

    // zenoh-bridge-ros2dds: plain key, no attachment; big endian too.
    put(&cam.dds_key, encode(&cloud(12), &header, true), None);
    put(&cam.dds_key, encode(&cloud(13), &header, false), None);
    let s = common::wait_until(|| cam.stats(), |s| s.received >= 3);
    assert_eq!(s.received, 3, "{s:?}");
    let f = cam.take_latest().expect("newest");
    assert_eq!(f.key, "camera/depth/points");
    assert_eq!(f.cloud.cloud.len(), 13, "only the newest is kept");
    assert_eq!(s.superseded, 1);
}
