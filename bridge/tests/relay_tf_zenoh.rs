//! The relay beside a wrist camera's `/tf`, over real Zenoh sessions (two peers on 127.0.0.1):
//! while the robot's `/tf` is silent, every camera cloud still reaches the browsers' slot at the
//! camera's rate, though each waits up to `tf_wait_ms` (here the longest allowed, 10 s) for its
//! transforms; when `/tf` arrives, the clouds that waited are placed, and their poses are
//! remembered after `/tf`'s history has moved on. A relay stopped while its clouds wait on a
//! silent `/tf` stops at once, its placer with it, not a `tf_wait_ms` later.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::time::{Duration, Instant};
use tograsp_bridge::config::CameraSettings;
use tograsp_bridge::robot::Robot;
use tograsp_bridge::robot_frame::{RobotConfig, RobotFrame, MAX_TF_WAIT_MS};
use tograsp_bridge::ros2::pointcloud2::{encode, Header};
use tograsp_bridge::ros2::rmw::ros2dds_key;
use tograsp_bridge::server::relay_camera;
use tograsp_bridge::session::Distro;
use tograsp_core::PointCloud;
use zenoh::Wait;

const CAMERA: &str = "camera_color_optical_frame";
const S: i64 = 1_000_000_000;
const T0: i64 = 1_700_000_000 * S;

#[test]
fn a_silent_tf_holds_back_no_relayed_cloud_and_the_clouds_are_placed_when_it_speaks() {
    common::within(90, silent_then_speaking);
}

/// A wrist camera on the bridge's session whose clouds wait the longest allowed for `/tf`.
fn wrist_robot(bridge: &zenoh::Session) -> Robot {
    let frame = RobotFrame::from_config(&RobotConfig {
        base_frame: "panda_link0".into(),
        camera_frame: CAMERA.into(),
        tf: true,
        tf_wait_ms: MAX_TF_WAIT_MS,
        ..RobotConfig::default()
    })
    .expect("tf config")
    .expect("a base frame");
    Robot::start(bridge, frame, 0, Distro::Jazzy).expect("robot on /tf")
}

fn silent_then_speaking() {
    let (bridge, robot_side, _) = common::sessions();
    let robot = wrist_robot(&bridge);
    let camera = CameraSettings::default();
    let (clouds, relay) = relay_camera(&bridge, &camera, Some(robot.clone())).expect("relay");
    std::thread::sleep(Duration::from_millis(500));

    // Five clouds 150 ms apart, 100 ms apart in stamp, on zenoh-bridge-ros2dds' key.
    let key = ros2dds_key(&camera.topic).expect("a topic");
    let headers: Vec<Header> = (0..5)
        .map(|i| Header::at(T0 + i * S / 10, CAMERA))
        .collect();
    let started = Instant::now();
    let mut relayed = Vec::new();
    for (i, h) in headers.iter().enumerate() {
        let cloud = PointCloud::from_points(vec![[0.01 * i as f32, 0.0, 0.5]; 3 + i]);
        robot_side
            .put(key.as_str(), encode(&cloud, h, false))
            .wait()
            .expect("put");
        let deadline = Instant::now() + Duration::from_millis(150);
        while Instant::now() < deadline {
            if let Some(b) = clouds.borrow().clone() {
                if relayed.last() != Some(&b) {
                    relayed.push(b);
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let relayed = common::wait_until(
        || {
            if let Some(b) = clouds.borrow().clone() {
                if relayed.last() != Some(&b) {
                    relayed.push(b);
                }
            }
            relayed.len()
        },
        |n| *n >= 5,
    );
    let took = started.elapsed();
    assert_eq!(relayed, 5, "clouds relayed while /tf was silent");
    assert!(
        took < Duration::from_secs(5),
        "the relay waited on /tf: 5 clouds took {took:?} with tf_wait_ms {MAX_TF_WAIT_MS}"
    );
    let waiting = relay.placement_stats().expect("a placer");
    assert_eq!(waiting.placed, 0, "placed with no /tf: {waiting:?}");

    // The robot speaks: the camera's mount once on /tf_static, the hand on /tf around the stamps.
    let put = |topic: &str, bytes: Vec<u8>, sequence| {
        robot_side
            .put(common::tf_key(topic), bytes)
            .attachment(common::robot_attachment(sequence))
            .wait()
            .expect("put");
    };
    let yaw = |deg: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
    let hand = |x: f64, deg: f64| Isometry3::from_parts(Translation3::new(x, 0.1, 0.6), yaw(deg));
    let mount = Isometry3::from_parts(Translation3::new(0.05, 0.0, 0.04), yaw(0.0));
    put(
        "/tf_static",
        common::tf_link("panda_hand", CAMERA, 0, &mount),
        1,
    );
    put(
        "/tf",
        common::tf_link("panda_link0", "panda_hand", T0 - S, &hand(0.3, 0.0)),
        1,
    );
    put(
        "/tf",
        common::tf_link("panda_link0", "panda_hand", T0 + S, &hand(0.5, 40.0)),
        2,
    );
    let stats = common::wait_until(
        || relay.placement_stats().expect("a placer"),
        |s| s.placed == 5,
    );
    assert_eq!(
        (stats.placed, stats.unplaced, stats.dropped),
        (5, 0, 0),
        "{stats:?}"
    );

    // /tf moves on 30 s; the third cloud's pose (stamped 1.2 s into the 2 s between the two
    // samples: 0.6 of the way, x = 0.42 m and 24°) is the one remembered for it.
    put(
        "/tf",
        common::tf_link("panda_link0", "panda_hand", T0 + 30 * S, &hand(0.9, 90.0)),
        3,
    );
    std::thread::sleep(Duration::from_millis(300));
    let third = robot.place(&headers[2]).expect("remembered");
    let want = hand(0.3 + 0.2 * 0.6, 24.0) * mount;
    let moved = (third.camera_in_base().translation.vector - want.translation.vector).norm();
    let turned = third.camera_in_base().rotation.angle_to(&want.rotation);
    assert!(
        moved < 1e-6 && turned < 1e-6,
        "{:?} is not {want:?}",
        third.camera_in_base()
    );
}

#[test]
fn a_relay_stopped_while_its_clouds_wait_on_a_silent_tf_stops_at_once() {
    common::within(60, stopped_while_waiting);
}

fn stopped_while_waiting() {
    let (bridge, robot_side, _) = common::sessions();
    let camera = CameraSettings::default();
    let (clouds, relay) =
        relay_camera(&bridge, &camera, Some(wrist_robot(&bridge))).expect("relay");
    std::thread::sleep(Duration::from_millis(500));
    let key = ros2dds_key(&camera.topic).expect("a topic");
    for i in 0..2 {
        let cloud = PointCloud::from_points(vec![[0.0, 0.0, 0.5]; 3]);
        robot_side
            .put(
                key.as_str(),
                encode(&cloud, &Header::at(T0 + i * S, CAMERA), false),
            )
            .wait()
            .expect("put");
    }
    common::wait_until(|| clouds.borrow().is_some(), |relayed| *relayed);
    // The placer has the clouds and waits on /tf for the first.
    std::thread::sleep(Duration::from_millis(300));
    let waiting = relay.placement_stats().expect("a placer");
    assert_eq!(waiting.placed + waiting.unplaced, 0, "{waiting:?}");
    // The browsers' slot goes: the relay's thread ends, and with it the placer.
    let started = Instant::now();
    drop(clouds);
    relay.join().expect("the relay's thread");
    let took = started.elapsed();
    assert!(
        took < Duration::from_secs(2),
        "stopping the relay took {took:?}, with tf_wait_ms {MAX_TF_WAIT_MS}"
    );
}
