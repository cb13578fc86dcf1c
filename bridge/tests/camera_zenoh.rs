//! Camera clouds over real Zenoh sessions (two peers on 127.0.0.1, multicast scouting off): a
//! publisher plays the camera on the rmw_zenoh key (with and without the attachment, and garbage)
//! and on the zenoh-bridge-ros2dds key; the bridge's subscriber keeps the newest valid cloud and
//! counts the rest. Floods, another type hash, truncated and over-limit CDR and a restarting camera
//! leave the feed working.

mod common;

use std::time::Duration;
use tograsp_bridge::camera::CameraIn;
use tograsp_bridge::config::CameraSettings;
use tograsp_bridge::ros2::pointcloud2::{encode, Header};
use tograsp_bridge::ros2::rmw::Attachment;
use tograsp_core::PointCloud;
use zenoh::Wait;

#[test]
fn the_bridge_keeps_the_newest_valid_camera_cloud() {
    common::within(60, newest_valid_cloud);
}

fn newest_valid_cloud() {
    let (bridge, camera, _) = common::sessions();
    let cam =
        CameraIn::start(&bridge, &CameraSettings::default().subscription()).expect("subscribe");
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

#[test]
fn floods_foreign_hashes_bad_cdr_and_a_restarting_camera_leave_the_feed_working() {
    common::within(90, hostile_feed);
}

fn hostile_feed() {
    let (bridge, camera, ep) = common::sessions();
    let cam = CameraIn::start(
        &bridge,
        &CameraSettings {
            max_message_bytes: 64 * 1024,
            ..CameraSettings::default()
        }
        .subscription(),
    )
    .expect("subscribe");
    std::thread::sleep(Duration::from_millis(500));
    let header = Header {
        sec: 7,
        nanosec: 0,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let cloud =
        |n: usize| PointCloud::from_points((0..n).map(|i| [i as f32 * 0.01, 0.0, 0.5]).collect());
    let att = |seq: i64| {
        Attachment {
            sequence: seq,
            timestamp_ns: 1,
            gid: [5; 16],
        }
        .encode()
    };
    let put = |s: &zenoh::Session, key: &str, payload: Vec<u8>, seq: i64| {
        s.put(key, payload)
            .attachment(att(seq))
            .wait()
            .expect("put");
    };

    // A flood: 300 clouds as fast as Zenoh takes them. Only the newest is kept.
    for i in 0..300i64 {
        put(
            &camera,
            &cam.rmw_key,
            encode(&cloud(20 + (i % 5) as usize), &header, false),
            i,
        );
    }
    // Wait until the flood has drained (no new sample for 300 ms).
    let mut s = cam.stats();
    loop {
        std::thread::sleep(Duration::from_millis(300));
        let now = cam.stats();
        if now == s {
            break;
        }
        s = now;
    }
    assert!(s.received >= 1 && s.superseded + 1 >= s.received, "{s:?}");
    assert!(cam.take_latest().is_some());
    assert!(cam.take_latest().is_none(), "one cloud kept, not a queue");

    // The Humble key (another type hash), truncated CDR and an over-limit message.
    let humble = cam.rmw_key.replace(
        tograsp_bridge::ros2::pointcloud2::TYPE_HASH,
        tograsp_bridge::ros2::rmw::HUMBLE_HASH,
    );
    put(&camera, &humble, encode(&cloud(30), &header, false), 1);
    let good = encode(&cloud(40), &header, false);
    put(&camera, &cam.rmw_key, good[..good.len() / 2].to_vec(), 2);
    put(
        &camera,
        &cam.rmw_key,
        encode(&cloud(10_000), &header, false),
        3,
    );
    let before = s.received;
    let s = common::wait_until(|| cam.stats(), |s| s.malformed >= 2);
    assert_eq!(s.malformed, 2, "truncated and oversized: {s:?}");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        cam.take_latest().is_none(),
        "the Humble-keyed cloud is not this bridge's topic"
    );
    assert_eq!(cam.stats().received, before);

    // The camera restarts (a new session on the same endpoint): its clouds arrive again.
    camera.close().wait().expect("close");
    let camera = tograsp_bridge::session::SessionConfig::peer(&[], std::slice::from_ref(&ep))
        .open()
        .expect("restarted camera");
    // Until the new session has found the bridge, its puts reach nobody: publish until heard.
    let f = common::wait_until(
        || {
            put(&camera, &cam.rmw_key, encode(&cloud(41), &header, false), 1);
            std::thread::sleep(Duration::from_millis(100));
            cam.take_latest()
        },
        Option::is_some,
    )
    .expect("a cloud after the restart");
    assert_eq!(f.cloud.cloud.len(), 41);
}
