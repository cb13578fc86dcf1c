//! Headless mode over real Zenoh with the shipped weights: a camera cloud in, the ranked grasps
//! out as PoseArray (rmw_zenoh key, attachment, the cloud's frame and stamp) and as JSON, in the
//! same order, and the networks' points with the task's heat as a PointCloud2 `intensity`; a cloud
//! too small to detect on is counted as failed and the mode keeps going. With
//! `[headless.isolate]`, a scene's object is isolated and grasped, and the heatmap holds only it;
//! with `[headless.approach]` too, every grasp comes in within the cone; with `[robot]`, the same
//! grasps, heatmap and frame come out in the robot's base frame, with the camera's pose given
//! or taken from the robot's `/tf` and `/tf_static`.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tograsp_bridge::config::CameraSettings;
use tograsp_bridge::demo_camera::DemoCamera;
use tograsp_bridge::headless::{Headless, HeadlessConfig};
use tograsp_bridge::robot::Robot;
use tograsp_bridge::robot_frame::Placement;
use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::pointcloud2::{decode, DecodeLimits, DecodedCloud};
use tograsp_bridge::ros2::pose::decode_pose_array;
use tograsp_bridge::ros2::rmw::Attachment;
use tograsp_bridge::session::Distro;
use tograsp_core::grasp::json::GraspSet;
use tograsp_core::PointCloud;
use zenoh::Wait;
use zenoh_ext::{AdvancedPublisherBuilderExt, CacheConfig, MissDetectionConfig};

/// The camera's optical frame the demo camera stamps its clouds with.
const CAMERA: &str = "camera_depth_optical_frame";

/// A payload and its attachment, as the robot received them.
type Received = (Vec<u8>, Option<Attachment>);

/// Every sample `robot` receives on `key`, with its rmw_zenoh attachment, and the subscriber
/// that collects them (they stop with it).
fn raw_samples(
    robot: &zenoh::Session,
    key: &str,
) -> (Arc<Mutex<Vec<Received>>>, zenoh::pubsub::Subscriber<()>) {
    let got: Arc<Mutex<Vec<Received>>> = Arc::default();
    let g = Arc::clone(&got);
    let subscriber = robot
        .declare_subscriber(key.to_string())
        .callback(move |s| {
            let a = s
                .attachment()
                .and_then(|a| Attachment::decode(&a.to_bytes()).ok());
            g.lock()
                .expect("lock")
                .push((s.payload().to_bytes().to_vec(), a));
        })
        .wait()
        .expect("subscriber");
    (got, subscriber)
}

/// The first heatmap cloud `got` receives, decoded, with its attachment.
fn first_heatmap(got: &Arc<Mutex<Vec<Received>>>) -> (DecodedCloud, Attachment) {
    let got = common::wait_until(|| got.lock().expect("lock").clone(), |g| !g.is_empty());
    let d = decode(&got[0].0, &DecodeLimits::default()).expect("PointCloud2");
    (d, got[0].1.expect("rmw_zenoh attachment"))
}

#[test]
fn headless_mode_publishes_ranked_grasps_for_each_cloud() {
    common::within(300, publishes);
}

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A bundled cloud of `static/demo`.
fn bundled(name: &str) -> PointCloud {
    let bytes = std::fs::read(root().join("static/demo").join(name)).expect("bundled cloud");
    tograsp_core::io::parse_cloud(&bytes, Some(name), &Default::default())
        .expect("parse")
        .cloud
}

/// The grasp sets published as JSON on `key`, as `robot` receives them, and the subscriber that
/// collects them (they stop with it).
fn grasp_sets(
    robot: &zenoh::Session,
    key: &str,
) -> (Arc<Mutex<Vec<GraspSet>>>, zenoh::pubsub::Subscriber<()>) {
    let sets: Arc<Mutex<Vec<GraspSet>>> = Arc::default();
    let j = Arc::clone(&sets);
    let subscriber = robot
        .declare_subscriber(key.to_string())
        .callback(move |s| {
            let set: GraspSet = serde_json::from_slice(&s.payload().to_bytes()).expect("grasp set");
            j.lock().expect("lock").push(set);
        })
        .wait()
        .expect("subscriber");
    (sets, subscriber)
}

/// Publish `cloud` once on `topic` from `robot`'s session, as a ROS 2 camera would.
fn play(robot: &zenoh::Session, topic: &str, cloud: &PointCloud) {
    DemoCamera {
        domain: 0,
        topic: topic.into(),
        distro: Distro::Jazzy,
        frame_id: CAMERA.into(),
        rate_hz: 10.0,
        count: Some(1),
        arm: None,
    }
    .run(robot, cloud, |_| {})
    .expect("camera");
}

fn publishes() {
    let root = root();
    let cloud = bundled("mug.pcd");
    let (bridge, robot, _) = common::sessions();
    let cfg = HeadlessConfig {
        task: "pour".into(),
        candidates: 64,
        top_k: 5,
        models: root.join("static/models"),
        ..HeadlessConfig::default()
    };
    let camera = CameraSettings::default();
    let h = Headless::start(&bridge, &camera, &cfg, None).expect("headless");
    assert!(h
        .pose_key
        .starts_with("0/tograsp/grasps/geometry_msgs::msg::dds_::PoseArray_/RIHS01_af0c"));
    let heat_key = h.heatmap_key.clone().expect("a heatmap topic by default");
    assert!(h.markers_key.as_deref().is_some_and(|k| k
        .starts_with("0/tograsp/markers/visualization_msgs::msg::dds_::MarkerArray_/RIHS01_86cb")));
    assert!(
        heat_key.starts_with("0/tograsp/heatmap/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_9198")
    );
    let (got, _poses) = raw_samples(&robot, &h.pose_key);
    let (heat, _heat) = raw_samples(&robot, &heat_key);
    let (sets, _json) = grasp_sets(&robot, &cfg.json_key);
    std::thread::sleep(Duration::from_millis(500));
    let play = |cloud: &PointCloud| play(&robot, &camera.topic, cloud);
    // Two points: nothing to detect on; counted, and the mode goes on.
    play(&PointCloud::from_points(vec![
        [0.0, 0.0, 0.5],
        [0.01, 0.0, 0.5],
    ]));
    let s = common::wait_until(|| h.stats(), |s| s.failed >= 1);
    assert_eq!((s.published, s.failed), (0, 1), "{s:?}");
    play(&cloud);
    let s = common::wait_until(|| h.stats(), |s| s.published >= 1);
    assert_eq!(s.published, 1, "{s:?}");
    let got = common::wait_until(|| got.lock().expect("lock").clone(), |g| !g.is_empty());
    let sets = common::wait_until(|| sets.lock().expect("lock").clone(), |s| !s.is_empty());
    let (header, poses) = decode_pose_array(&got[0].0).expect("PoseArray");
    assert!(got[0].1.is_some(), "rmw_zenoh attachment");
    assert_eq!(header.frame_id, CAMERA);
    let set = &sets[0];
    assert_eq!(set.frame_id.as_deref(), Some(CAMERA));
    assert_eq!(set.stamp_ns, Some(header.stamp_ns()));
    assert!(!poses.is_empty() && poses.len() <= 5, "{}", poses.len());
    assert_eq!(poses.len(), set.grasps.len());
    for (p, g) in poses.iter().zip(&set.grasps) {
        assert!(g.task == tograsp_core::grasp::Task::Pour);
        for k in 0..3 {
            assert!((p.position[k] - f64::from(g.position[k])).abs() < 1e-6);
        }
    }
    let scores: Vec<f32> = set.grasps.iter().map(|g| g.score).collect();
    assert!(
        scores.windows(2).all(|w| w[0] >= w[1]),
        "best first: {scores:?}"
    );
    // The heatmap: the cloud's frame and stamp, an attachment of its own publisher, one `pour`
    // heat in [0, 1] per point (the network's own values: RViz sets its colour range from them),
    // not the same everywhere, every point on the mug.
    let (d, a) = first_heatmap(&heat);
    assert_eq!(d.header, header);
    assert_ne!(a.gid, got[0].1.expect("attachment").gid);
    let values = d.intensity.expect("an intensity field");
    assert_eq!(values.len(), d.cloud.len());
    assert!(d.cloud.len() >= 512, "{} points", d.cloud.len());
    assert!(values.iter().all(|v| (0.0..=1.0).contains(v)));
    let (lo, hi) = values
        .iter()
        .fold((1.0f32, 0.0f32), |(l, h), &v| (l.min(v), h.max(v)));
    assert!(hi - lo > 0.05, "heat {lo}–{hi}");
    let (min, max) = cloud.bounds().expect("points");
    for p in &d.cloud.points {
        assert!((0..3).all(|k| p[k] >= min[k] - 1e-4 && p[k] <= max[k] + 1e-4));
    }
    drop(h);
    let none = HeadlessConfig {
        heatmap_topic: String::new(),
        markers_topic: String::new(),
        ..cfg
    };
    let h = Headless::start(&bridge, &camera, &none, None).expect("headless without a heatmap");
    assert_eq!((&h.heatmap_key, &h.markers_key), (&None, &None));
}

/// Play `cloud` once on the default camera topic to headless mode `h`, which must detect on it
/// and publish, and return the grasp set `robot` receives as JSON on `json_key`.
fn detect_once(
    h: &Headless,
    robot: &zenoh::Session,
    json_key: &str,
    cloud: &PointCloud,
) -> GraspSet {
    let (sets, _json) = grasp_sets(robot, json_key);
    std::thread::sleep(Duration::from_millis(500));
    play(robot, &CameraSettings::default().topic, cloud);
    let s = common::wait_until(|| h.stats(), |s| s.published + s.failed >= 1);
    assert_eq!((s.published, s.failed), (1, 0), "{s:?}");
    let sets = common::wait_until(|| sets.lock().expect("lock").clone(), |s| !s.is_empty());
    sets[0].clone()
}

#[test]
fn headless_mode_isolates_the_object_in_a_scene() {
    common::within(300, isolates);
}

fn isolates() {
    let scene = bundled("mug-on-table.pcd");
    let (bridge, robot, _) = common::sessions();
    let cfg = HeadlessConfig {
        task: "grasp".into(),
        candidates: 128,
        top_k: 5,
        isolate: Some(tograsp_core::api::IsolateRequest::default()),
        models: root().join("static/models"),
        ..HeadlessConfig::default()
    };
    let camera = CameraSettings::default();
    let h = Headless::start(&bridge, &camera, &cfg, None).expect("headless");
    let (heat, _heat) = raw_samples(&robot, h.heatmap_key.as_deref().expect("heatmap"));
    let set = detect_once(&h, &robot, &cfg.json_key, &scene);
    assert_eq!(set.grasps.len(), 5);
    // Every gripper's base is within a hand's length (the Panda's is 10 cm to the fingertips)
    // and the mug's size of the mug's middle, none out on the table.
    let iso = tograsp_core::api::isolate_points(&scene.points, &Default::default()).expect("mug");
    let mug = PointCloud::from_points(iso.object);
    let middle = mug.centroid().expect("points");
    for g in &set.grasps {
        let d: f32 = (0..3).map(|k| (g.position[k] - middle[k]).powi(2)).sum();
        assert!(d.sqrt() < 0.18, "{:?} from {middle:?}", g.position);
    }
    // The heatmap holds the points the networks saw: the mug's, none of the table's.
    let (d, _) = first_heatmap(&heat);
    assert!(!d.cloud.is_empty());
    for p in &d.cloud.points {
        let nearest = mug
            .points
            .iter()
            .map(|q| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f32>())
            .fold(f32::INFINITY, f32::min);
        assert!(nearest.sqrt() < 1e-4, "{p:?} is not a mug point");
    }
    drop(h);
    // With `[headless.approach]` every published grasp comes in within the cone: here 45° of
    // the camera's viewing direction.
    let coned = HeadlessConfig {
        approach: Some(tograsp_core::api::ApproachRequest {
            direction: [0.0, 0.0, 1.0],
            max_angle_deg: 45.0,
        }),
        topic: "/tograsp/coned".into(),
        json_key: "tograsp/coned/json".into(),
        ..cfg
    };
    let h = Headless::start(&bridge, &camera, &coned, None).expect("headless with a cone");
    let in_camera = detect_once(&h, &robot, &coned.json_key, &scene);
    assert_eq!(in_camera.grasps.len(), 5);
    for g in &in_camera.grasps {
        let z = approach_z(g);
        assert!(
            z >= 45f32.to_radians().cos() - 1e-4,
            "{} comes in {:.1}° from the camera's axis",
            g.id,
            z.acos().to_degrees()
        );
    }
    drop(h);
    robot_frame(&bridge, &robot, &coned, &scene, &in_camera);
}

/// The z of a grasp's approach axis (the third entry of its rotation's third column).
fn approach_z(g: &tograsp_core::grasp::json::GraspRecord) -> f32 {
    let [x, y, _, _] = g.orientation_xyzw;
    1.0 - 2.0 * (x * x + y * y)
}

/// With `[robot]`: a camera 0.8 m over the base's (1, −0.5, 0), looking down, and the cone now
/// given in the base frame, 45° of straight down (the camera's axis again). The same grasps as
/// `in_camera` (the same cloud, cone and seed) come out moved into the base frame, and so do the
/// PoseArray, the heatmap and the frame: first with the pose in `[robot]`, then with the camera
/// on the arm and its pose from the robot's `/tf` (a joint) and `/tf_static` (the mount,
/// published before the bridge starts); a cloud from another camera is refused.
fn robot_frame(
    bridge: &zenoh::Session,
    robot: &zenoh::Session,
    coned: &HeadlessConfig,
    scene: &PointCloud,
    in_camera: &GraspSet,
) {
    use tograsp_bridge::robot_frame::{RobotConfig, RobotFrame};
    let calibration = |camera_frame: &str| RobotConfig {
        base_frame: "panda_link0".into(),
        camera_frame: camera_frame.into(),
        camera_position: [1.0, -0.5, 0.8],
        camera_orientation_xyzw: [1.0, 0.0, 0.0, 0.0],
        ..RobotConfig::default()
    };
    let frame = RobotFrame::from_config(&calibration(CAMERA))
        .expect("calibration")
        .expect("a base frame");
    let placed = frame
        .place(&Header::at(0, CAMERA), None)
        .expect("a fixed camera");
    let cfg = HeadlessConfig {
        approach: Some(tograsp_core::api::ApproachRequest {
            direction: [0.0, 0.0, -1.0],
            max_angle_deg: 45.0,
        }),
        topic: "/tograsp/based".into(),
        json_key: "tograsp/based/json".into(),
        ..coned.clone()
    };
    let fixed = Robot::start(bridge, frame, 0, Distro::Jazzy).expect("robot");
    in_base_frame(bridge, robot, &cfg, &fixed, &placed, scene, in_camera);
    // The camera on the arm: the joint's pose on /tf, ticking; the mount on /tf_static, once,
    // from zenoh-ext's AdvancedPublisher as rmw_zenoh sends reliable transient_local topics (a
    // cache, sample miss detection with sporadic heartbeats, publisher detection), before the
    // bridge subscribes. Together they put the camera where the calibration did.
    let joint = Isometry3::from_parts(
        Translation3::new(1.0, -0.5, 0.75),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 30f64.to_radians()),
    );
    let mount = joint.inverse() * placed.camera_in_base();
    let latched = robot
        .declare_publisher(common::tf_key("/tf_static"))
        .cache(CacheConfig::default().max_samples(1))
        .sample_miss_detection(
            MissDetectionConfig::default().sporadic_heartbeat(Duration::from_secs(1)),
        )
        .publisher_detection()
        .wait()
        .expect("static publisher");
    latched
        .put(common::tf_link("panda_link7", CAMERA, 0, &mount))
        .attachment(common::robot_attachment(1))
        .wait()
        .expect("mount");
    let ticking = Arc::new(AtomicBool::new(true));
    let ticker = {
        let (robot, ticking, key) = (robot.clone(), Arc::clone(&ticking), common::tf_key("/tf"));
        std::thread::spawn(move || {
            let publisher = robot.declare_publisher(key).wait().expect("tf publisher");
            for sequence in 1.. {
                if !ticking.load(Ordering::Relaxed) {
                    break;
                }
                let now = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .expect("clock")
                    .as_nanos() as i64;
                let bytes = common::tf_link("panda_link0", "panda_link7", now, &joint);
                let attachment = common::robot_attachment(sequence);
                let _ = publisher.put(bytes).attachment(attachment).wait();
                std::thread::sleep(Duration::from_millis(20));
            }
        })
    };
    std::thread::sleep(Duration::from_millis(300));
    let on_arm = RobotFrame::from_config(&RobotConfig {
        base_frame: "panda_link0".into(),
        camera_frame: CAMERA.into(),
        tf: true,
        tf_wait_ms: 500,
        ..RobotConfig::default()
    })
    .expect("tf config")
    .expect("a base frame");
    let arm = Robot::start(bridge, on_arm, 0, Distro::Jazzy).expect("robot on /tf");
    in_base_frame(bridge, robot, &cfg, &arm, &placed, scene, in_camera);
    let tf = arm.tf_stats().expect("a /tf listener");
    assert!(
        tf.messages >= 2 && tf.refused + tf.malformed + tf.bad_attachment == 0,
        "{tf:?}"
    );
    ticking.store(false, Ordering::Relaxed);
    ticker.join().expect("ticker");
    // A calibration for another camera: this cloud is refused, nothing published.
    let other = RobotFrame::from_config(&calibration("wrist_camera_optical_frame"))
        .expect("calibration")
        .expect("a base frame");
    let other = Robot::start(bridge, other, 0, Distro::Jazzy).expect("robot");
    let camera = CameraSettings::default();
    let h = Headless::start(bridge, &camera, &cfg, Some(&other)).expect("headless");
    let (sets, _json) = grasp_sets(robot, &cfg.json_key);
    std::thread::sleep(Duration::from_millis(500));
    play(robot, &camera.topic, scene);
    let s = common::wait_until(|| h.stats(), |s| s.published + s.failed >= 1);
    assert_eq!((s.published, s.failed), (0, 1), "{s:?}");
    std::thread::sleep(Duration::from_millis(300));
    assert!(sets.lock().expect("lock").is_empty());
}

/// Headless mode with `arm`, whose camera is `placed` when it takes the scene: the grasps of
/// `in_camera` moved into the base frame, in the JSON, the PoseArray and the heatmap.
fn in_base_frame(
    bridge: &zenoh::Session,
    robot: &zenoh::Session,
    cfg: &HeadlessConfig,
    arm: &Robot,
    placed: &Placement,
    scene: &PointCloud,
    in_camera: &GraspSet,
) {
    let camera = CameraSettings::default();
    let h = Headless::start(bridge, &camera, cfg, Some(arm)).expect("headless in base frame");
    let (poses, _poses) = raw_samples(robot, &h.pose_key);
    let (heat, _heat) = raw_samples(robot, h.heatmap_key.as_deref().expect("heatmap"));
    let set = detect_once(&h, robot, &cfg.json_key, scene);
    assert_eq!(set.frame_id.as_deref(), Some("panda_link0"));
    assert_eq!(set.grasps.len(), in_camera.grasps.len());
    let to_base = placed.camera_in_base();
    for (b, c) in set.grasps.iter().zip(&in_camera.grasps) {
        assert_eq!(b.id, c.id);
        let c = c.to_grasp().expect("grasp");
        let want = to_base * c.pose.cast::<f64>();
        let got = b.to_grasp().expect("grasp").pose.cast::<f64>();
        let moved = (want.translation.vector - got.translation.vector).norm();
        let turned = want.rotation.angle_to(&got.rotation);
        assert!(
            moved < 1e-4 && turned < 1e-3,
            "{}: {moved} m, {turned} rad",
            b.id
        );
        assert!(
            approach_z(b) <= -(45f32.to_radians().cos()) + 1e-4,
            "{}",
            b.id
        );
        assert!(
            b.position[2] > 0.0 && b.position[2] < 0.8,
            "{:?}",
            b.position
        );
    }
    let got = common::wait_until(|| poses.lock().expect("lock").clone(), |g| !g.is_empty());
    let (header, poses) = decode_pose_array(&got[0].0).expect("PoseArray");
    assert_eq!(header.frame_id, "panda_link0");
    for (p, g) in poses.iter().zip(&set.grasps) {
        assert!((0..3).all(|k| (p.position[k] - f64::from(g.position[k])).abs() < 1e-6));
    }
    // The heatmap's points are the camera's (the isolated mug's) moved into the base frame.
    let iso = tograsp_core::api::isolate_points(&scene.points, &Default::default()).expect("mug");
    let (d, _) = first_heatmap(&heat);
    assert_eq!(d.header.frame_id, "panda_link0");
    for p in &d.cloud.points {
        let nearest = iso
            .object
            .iter()
            .map(|&q| {
                let q = placed.point_in_base(q);
                (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f32>()
            })
            .fold(f32::INFINITY, f32::min);
        assert!(
            nearest.sqrt() < 1e-4,
            "{p:?} is not a mug point in the base frame"
        );
    }
}
