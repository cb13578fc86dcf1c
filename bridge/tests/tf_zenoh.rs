//! The robot's transforms over real Zenoh sessions (two peers on 127.0.0.1): a hostile or broken
//! robot puts garbage, attachment-less samples, transforms tf2 would ignore, a flood of frames
//! and an oversized message on `/tf`; the bridge's listener counts each by kind, keeps every good
//! transform (those beside a bad one in the same message too) and still places the camera,
//! from the rmw_zenoh key and from zenoh-bridge-ros2dds' plain one.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::time::Duration;
use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::pose::Pose;
use tograsp_bridge::ros2::tf::{encode_tf_message, TransformStamped, MAX_TRANSFORMS};
use tograsp_bridge::session::Distro;
use tograsp_bridge::tf_buffer::{TfError, Transforms, MAX_FRAMES};
use tograsp_bridge::tf_in::{TfConfig, TfIn, TfStats, MAX_TF_MESSAGE_BYTES};
use zenoh::Wait;

const T: i64 = 1_700_000_000_000_000_000;

fn transform(parent: &str, child: &str, position: [f64; 3], xyzw: [f64; 4]) -> TransformStamped {
    TransformStamped {
        header: Header::at(T, parent),
        child_frame_id: child.into(),
        transform: Pose {
            position,
            orientation_xyzw: xyzw,
        },
    }
}

#[test]
fn hostile_transforms_are_counted_and_dropped_and_the_good_ones_kept() {
    common::within(60, hostile);
}

fn hostile() {
    let (bridge, robot, _) = common::sessions();
    let tf = TfIn::start(&bridge, &TfConfig::default()).expect("tf listener");
    assert_eq!(tf.keys[0], common::tf_key("/tf"));
    assert_eq!(tf.keys[1], "tf");
    std::thread::sleep(Duration::from_millis(500));
    let key = common::tf_key("/tf");
    let put = |key: &str, payload: Vec<u8>, attachment: bool| {
        let b = robot.put(key, payload);
        if attachment {
            b.attachment(common::robot_attachment(1)).wait()
        } else {
            b.wait()
        }
        .expect("put");
    };
    let up = [0.0, 0.0, 0.0, 1.0];
    // Garbage, a truncated message, and a good one without rmw_zenoh's attachment.
    put(&key, b"not CDR at all".to_vec(), true);
    let good = encode_tf_message(
        &[transform("world", "panda_link0", [0.0, 0.0, 0.1], up)],
        false,
    );
    put(&key, good[..good.len() - 3].to_vec(), true);
    put(&key, good.clone(), false);
    // One message: a NaN, a quaternion of norm 2, a frame its own parent, and one good link.
    let mixed = encode_tf_message(
        &[
            transform("world", "nan_frame", [f64::NAN, 0.0, 0.0], up),
            transform("world", "long_frame", [0.0; 3], [0.0, 0.0, 0.0, 2.0]),
            transform("self", "self", [0.0; 3], up),
            transform("world", "panda_link0", [0.0, 0.0, 0.1], up),
        ],
        false,
    );
    put(&key, mixed, true);
    // The camera's link on zenoh-bridge-ros2dds' plain key (no attachment there), big-endian.
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let q = down.coords;
    let camera = encode_tf_message(
        &[transform(
            "panda_link0",
            "camera_optical",
            [0.4, 0.0, 0.7],
            [q.x, q.y, q.z, q.w],
        )],
        true,
    );
    put("tf", camera, false);
    // A message over the bound, and a flood of frames past the tree's bound.
    put(&key, vec![0; MAX_TF_MESSAGE_BYTES + 1], true);
    let flood: Vec<TransformStamped> = (0..MAX_TRANSFORMS)
        .map(|k| transform("world", &format!("f{k}"), [0.0; 3], up))
        .collect();
    put(&key, encode_tf_message(&flood, false), true);
    // The flood fills the tree up to its bound: world, panda_link0 and the camera were there.
    let want = TfStats {
        messages: 3,
        transforms: 1 + 1 + (MAX_FRAMES - 3) as u64,
        refused: 3 + 3,
        malformed: 3,
        bad_attachment: 1,
    };
    let seen = common::wait_until(|| tf.stats(), |s| *s == want);
    assert_eq!(seen, want);
    assert_eq!(tf.frames(), MAX_FRAMES);
    let got = tf
        .lookup_within("world", "camera_optical", 0, Duration::from_secs(5))
        .expect("placed");
    let expected = Isometry3::from_parts(Translation3::new(0.4, 0.0, 0.8), down);
    assert!((got.translation.vector - expected.translation.vector).norm() < 1e-12);
    assert!(got.rotation.angle_to(&expected.rotation) < 1e-12);
    // Nothing of what was refused is in the tree, and waiting for it times out with tf2's reason.
    assert_eq!(
        tf.lookup_within("world", "nan_frame", 0, Duration::from_millis(100)),
        Err(TfError::NoFrame("nan_frame".into()))
    );
}

#[test]
fn the_demo_cameras_arm_places_it_where_the_fixed_example_does() {
    common::within(60, demo_arm);
}

/// `tograsp-bridge camera --arm`: with each cloud, the arm's `/tf` at the cloud's stamp, and its
/// mount on `/tf_static`; the camera is then where the README's fixed `[robot]` example puts it
/// (0.8 m over the base's (0.45, 0, 0), looking straight down) at every cloud's stamp.
fn demo_arm() {
    use tograsp_bridge::camera::CameraIn;
    use tograsp_bridge::config::CameraSettings;
    use tograsp_bridge::demo_camera::{DemoArm, DemoCamera};
    let (bridge, robot, _) = common::sessions();
    let tf = TfIn::start(&bridge, &TfConfig::default()).expect("tf listener");
    let camera = CameraSettings::default();
    let cam = CameraIn::start(&bridge, &camera.subscription()).expect("camera");
    std::thread::sleep(Duration::from_millis(500));
    let mug = tograsp_core::PointCloud::from_points(vec![[0.0, 0.0, 0.5]; 8]);
    DemoCamera {
        domain: 0,
        topic: camera.topic.clone(),
        distro: Distro::Jazzy,
        frame_id: "camera_depth_optical_frame".into(),
        rate_hz: 20.0,
        count: Some(3),
        arm: Some(DemoArm::default()),
    }
    .run(&robot, &mug, |_| {})
    .expect("camera");
    let frame = cam.wait_latest(Duration::from_secs(5)).expect("a cloud");
    let h = &frame.cloud.header;
    let got = tf
        .lookup_within(
            "panda_link0",
            &h.frame_id,
            h.stamp_ns(),
            Duration::from_secs(5),
        )
        .unwrap_or_else(|e| panic!("{e} ({:?})", tf.stats()));
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let fixed = Isometry3::from_parts(Translation3::new(0.45, 0.0, 0.8), down);
    assert!((got.translation.vector - fixed.translation.vector).norm() < 1e-12);
    assert!(got.rotation.angle_to(&fixed.rotation) < 1e-12);
    let s = tf.stats();
    assert_eq!((s.messages, s.transforms, s.refused), (4, 4, 0), "{s:?}");
}

#[test]
fn fixed_frames_kept_in_an_older_publication_cache_reach_a_later_listener() {
    common::within(60, publication_cache);
}

/// A robot of the older kind (rmw_zenoh before 0.2.2 kept transient_local samples in a zenoh-ext
/// `PublicationCache`, now deprecated) sent its mount before the bridge started: the listener's
/// query at start gets it from the cache, and the camera is placed.
#[allow(deprecated)]
fn publication_cache() {
    use zenoh_ext::SessionExt;
    let (bridge, _, ep) = common::sessions();
    // The cache needs timestamped samples: the robot's session stamps them, as rmw_zenoh's
    // configuration does.
    let mut config = tograsp_bridge::session::SessionConfig::peer(&[], &[ep])
        .zenoh()
        .expect("config");
    config
        .insert_json5("timestamping/enabled", "true")
        .expect("timestamping");
    let robot = zenoh::open(config).wait().expect("robot session");
    let key = common::tf_key("/tf_static");
    let _cache = robot
        .declare_publication_cache(key.as_str())
        .history(1)
        .wait()
        .expect("publication cache");
    let mount = Isometry3::translation(0.0, 0.0, 0.1);
    robot
        .put(
            key.as_str(),
            common::tf_link("panda_hand", "camera_optical", 0, &mount),
        )
        .attachment(common::robot_attachment(1))
        .wait()
        .expect("put");
    std::thread::sleep(Duration::from_millis(500));
    let tf = TfIn::start(&bridge, &TfConfig::default()).expect("tf listener");
    let got = tf
        .lookup_within("panda_hand", "camera_optical", 0, Duration::from_secs(5))
        .unwrap_or_else(|e| panic!("{e} ({:?})", tf.stats()));
    assert!((got.translation.vector - mount.translation.vector).norm() < 1e-12);
    assert_eq!(tf.stats().bad_attachment, 0);
}
