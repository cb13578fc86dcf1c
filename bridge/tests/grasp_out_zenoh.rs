//! Selected grasps to a controller over real Zenoh sessions: the pose arrives as PoseStamped with
//! rmw_zenoh's attachment, the detail as JSON; unanswered sends retry with the same id and
//! sequence; acknowledged ids are never republished; bad acknowledgements change nothing. With
//! `[robot]`, the pose goes out in the robot's base frame; for a camera on the arm, with the
//! camera's pose from `/tf` at the cloud's stamp, remembered after `/tf`'s history has moved on.

mod common;

use std::sync::{Arc, Mutex};
use std::time::Duration;
use tograsp_bridge::grasp_out::{
    Ack, AckStatus, Delivery, GraspOut, GraspOutConfig, GraspOutError, SelectedGrasp,
};
use tograsp_bridge::robot::Robot;
use tograsp_bridge::ros2::pose::decode_pose_stamped;
use tograsp_bridge::ros2::rmw::Attachment;
use tograsp_bridge::session::Distro;
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::Task;
use zenoh::Wait;

fn selected(id: &str) -> SelectedGrasp {
    SelectedGrasp {
        grasp: GraspRecord {
            id: id.into(),
            task: Task::Grasp,
            score: 0.8,
            width: 0.04,
            position: [0.1, -0.05, 0.6],
            orientation_xyzw: [0.0, 0.0, 0.382_683_43, 0.923_879_5],
        },
        frame_id: "camera_color_optical_frame".into(),
        stamp_ns: 1_700_000_000_123_456_789,
    }
}

/// The controller's acknowledgement, on the default ack key.
fn answer(controller: &zenoh::Session, ack: &serde_json::Value) {
    controller
        .put("tograsp/grasp/ack", ack.to_string())
        .wait()
        .expect("ack");
}

/// What the test controller saw: (sequence, frame, x) per pose, and the detail documents.
#[derive(Default)]
struct Seen {
    poses: Vec<(i64, String, f64)>,
    details: Vec<serde_json::Value>,
}

#[test]
fn grasps_reach_the_controller_once_acknowledged_and_retry_with_the_same_id() {
    common::within(90, deliver);
}

fn deliver() {
    let (bridge, controller, _) = common::sessions();
    let cfg = GraspOutConfig {
        ack_timeout: Duration::from_millis(300),
        ..GraspOutConfig::default()
    };
    let out = GraspOut::start(&bridge, &cfg, None).expect("grasp out");
    assert!(out
        .pose_key
        .starts_with("0/tograsp/grasp/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_10f3"));

    let seen: Arc<Mutex<Seen>> = Arc::default();
    let s = Arc::clone(&seen);
    let _poses = controller
        .declare_subscriber(out.pose_key.clone())
        .callback(move |sample| {
            let att = sample
                .attachment()
                .and_then(|a| Attachment::decode(&a.to_bytes()).ok())
                .expect("rmw_zenoh attachment");
            let (h, p) = decode_pose_stamped(&sample.payload().to_bytes()).expect("PoseStamped");
            s.lock()
                .expect("lock")
                .poses
                .push((att.sequence, h.frame_id, p.position[0]));
        })
        .wait()
        .expect("pose subscriber");
    // The controller answers every detail except those whose id starts with "silent", and answers
    // "late" ids only from their second attempt on.
    let s = Arc::clone(&seen);
    let acker = controller.clone();
    let _details = controller
        .declare_subscriber(cfg.detail_key.clone())
        .callback(move |sample| {
            let d: serde_json::Value =
                serde_json::from_slice(&sample.payload().to_bytes()).expect("detail JSON");
            let id = d["id"].as_str().unwrap_or_default().to_string();
            let attempt = d["attempt"].as_u64().unwrap_or(0);
            s.lock().expect("lock").details.push(d);
            if id.starts_with("silent") || (id.starts_with("late") && attempt < 2) {
                return;
            }
            let status = if id.starts_with("no") {
                "rejected"
            } else {
                "accepted"
            };
            let ack = serde_json::json!({"id": id, "status": status, "message": "ok"});
            answer(&acker, &ack);
        })
        .wait()
        .expect("detail subscriber");
    std::thread::sleep(Duration::from_millis(500));

    // Answered at once; resending the same id publishes nothing and returns the recorded answer.
    let want = Delivery::Acknowledged {
        ack: Ack {
            id: "g1".into(),
            status: AckStatus::Accepted,
            message: "ok".into(),
        },
        attempts: 1,
    };
    assert_eq!(out.send(&selected("g1")).expect("send"), want);
    let again = out.send(&selected("g1")).expect("resend");
    assert!(
        matches!(again, Delivery::Acknowledged { attempts: 0, .. }),
        "{again:?}"
    );
    // A rejection is an answer too.
    let no = out.send(&selected("no-reach")).expect("send");
    assert!(
        matches!(&no, Delivery::Acknowledged { ack, attempts: 1 } if ack.status == AckStatus::Rejected),
        "{no:?}"
    );
    // Answered on the second attempt: the retry carries the same sequence number.
    let late = out.send(&selected("late-1")).expect("send");
    assert!(
        matches!(late, Delivery::Acknowledged { attempts: 2, .. }),
        "{late:?}"
    );
    // Never answered: every attempt made, then reported.
    let silent = out.send(&selected("silent-1")).expect("send");
    assert_eq!(silent, Delivery::Unanswered { attempts: 3 });

    // The same id for another grasp, and out-of-range values, are refused before publishing.
    let mut other = selected("g1");
    other.grasp.position[0] = 0.3;
    assert!(matches!(out.send(&other), Err(GraspOutError::BadId(_))));
    let mut nan = selected("nan");
    nan.grasp.position[1] = f32::NAN;
    assert!(matches!(out.send(&nan), Err(GraspOutError::Invalid(_))));
    let mut frameless = selected("frameless");
    frameless.frame_id.clear();
    assert!(matches!(out.send(&frameless), Err(GraspOutError::BadFrame)));

    // Hostile acknowledgements: garbage, oversized, unknown ids; counted, nothing else changes.
    for bad in [
        b"not json".to_vec(),
        vec![b'{'; 10_000],
        br#"{"id":"never-sent","status":"accepted"}"#.to_vec(),
        br#"{"id":"g1","status":"maybe"}"#.to_vec(),
    ] {
        controller
            .put("tograsp/grasp/ack", bad)
            .wait()
            .expect("put");
    }
    let stats = common::wait_until(|| out.stats(), |s| s.bad_acks >= 4);
    assert_eq!(stats.bad_acks, 4, "{stats:?}");

    let seen = seen.lock().expect("lock");
    let by_x: Vec<(i64, &str)> = seen
        .poses
        .iter()
        .map(|(q, f, _)| (*q, f.as_str()))
        .collect();
    // g1 once, no-reach once, late-1 twice, silent-1 three times: 7 poses, all in the cloud's frame.
    assert_eq!(by_x.len(), 7, "{:?}", seen.poses);
    assert!(by_x.iter().all(|(_, f)| *f == "camera_color_optical_frame"));
    assert!(seen.poses.iter().all(|(_, _, x)| (x - 0.1).abs() < 1e-6));
    let seqs: Vec<i64> = by_x.iter().map(|(q, _)| *q).collect();
    assert_eq!(
        seqs,
        vec![1, 2, 3, 3, 4, 4, 4],
        "retries keep the sequence number"
    );
    assert_eq!(stats.published, 7);
}

#[test]
fn with_a_robot_frame_grasps_go_out_in_its_base_frame() {
    common::within(90, in_base_frame);
}

/// A camera 0.8 m over the base's (0.45, 0, 0), looking down, pitched 10° more about y than a
/// plain half turn (a real mount is never square): the controller gets the grasp's pose composed
/// with the camera's, in `panda_link0`, and the detail says both frames; a grasp on another
/// camera's cloud is refused and nothing is published.
fn in_base_frame() {
    use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
    use tograsp_bridge::robot_frame::{RobotConfig, RobotFrame, RobotFrameError};
    let (bridge, controller, _) = common::sessions();
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 10f64.to_radians());
    let q = down.into_inner().coords; // x, y, z, w
    let robot = RobotFrame::from_config(&RobotConfig {
        base_frame: "panda_link0".into(),
        camera_frame: "camera_color_optical_frame".into(),
        camera_position: [0.45, 0.0, 0.8],
        camera_orientation_xyzw: [q.x, q.y, q.z, q.w],
        ..RobotConfig::default()
    })
    .expect("calibration")
    .expect("a base frame");
    let robot = Robot::start(&bridge, robot, 0, Distro::Jazzy).expect("robot");
    let cfg = GraspOutConfig {
        ack_timeout: Duration::from_millis(300),
        ..GraspOutConfig::default()
    };
    let out = GraspOut::start(&bridge, &cfg, Some(robot)).expect("grasp out");
    let heard = accepting(&controller, &out.pose_key, &cfg.detail_key);
    let (poses, details) = (&heard.poses, &heard.details);
    std::thread::sleep(Duration::from_millis(500));

    let sel = selected("b1");
    let sent = out.send(&sel).expect("send");
    assert!(
        matches!(sent, Delivery::Acknowledged { attempts: 1, .. }),
        "{sent:?}"
    );
    // What the controller should get: base ← camera ← gripper, composed here by hand.
    let [x, y, z] = sel.grasp.position.map(f64::from);
    let [qx, qy, qz, qw] = sel.grasp.orientation_xyzw.map(f64::from);
    let in_camera = Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz)),
    );
    let want = Isometry3::from_parts(Translation3::new(0.45, 0.0, 0.8), down) * in_camera;
    let poses = common::wait_until(|| poses.lock().expect("lock").clone(), |p| !p.is_empty());
    assert_eq!(poses.len(), 1);
    let (frame, pose) = &poses[0];
    assert_eq!(frame, "panda_link0");
    let t = want.translation.vector;
    let moved = (Vector3::from(pose.position) - t).norm();
    assert!(moved < 1e-5, "{:?} is not {t:?}", pose.position);
    let [px, py, pz, pw] = pose.orientation_xyzw;
    let got = UnitQuaternion::from_quaternion(Quaternion::new(pw, px, py, pz));
    assert!(got.angle_to(&want.rotation) < 1e-5);
    // The grasp sits below the camera, on the table's side of it.
    assert!(pose.position[2] < 0.8 && pose.position[2] > 0.0);
    let details = details.lock().expect("lock").clone();
    assert_eq!(details[0]["frame_id"], "panda_link0");
    assert_eq!(details[0]["cloud_frame_id"], "camera_color_optical_frame");
    for (k, want) in pose.position.iter().enumerate() {
        let v = details[0]["position"][k].as_f64().expect("position");
        assert!((v - want).abs() < 1e-6);
    }
    // A grasp on a cloud from another camera: refused, its id not taken, nothing published.
    let mut wrist = selected("w1");
    wrist.frame_id = "wrist_camera_optical_frame".into();
    assert!(matches!(
        out.send(&wrist),
        Err(GraspOutError::RobotFrame(
            RobotFrameError::OtherFrame { .. }
        ))
    ));
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(out.stats().published, 1);
    // The same id on the calibrated camera's cloud then goes through.
    let fixed = out.send(&selected("w1")).expect("send");
    assert!(
        matches!(fixed, Delivery::Acknowledged { attempts: 1, .. }),
        "{fixed:?}"
    );
    assert_eq!(out.stats().published, 2);
}

#[test]
fn a_wrist_cameras_grasp_goes_out_with_the_pose_the_camera_had_when_it_took_the_cloud() {
    common::within(90, on_the_wrist);
}

/// A camera on the hand: the hand moves on `/tf` (two samples a second apart, sliding 0.2 m and
/// turning 40° about z), the camera's mount is on `/tf_static`. A grasp on the cloud taken
/// between the samples goes out composed with the hand's pose interpolated to the cloud's
/// stamp; after `/tf`'s history has moved on 30 s, a second grasp on that same cloud still goes
/// out with the pose remembered for it, and one on a cloud never placed is refused with tf2's
/// extrapolation error and nothing published.
fn on_the_wrist() {
    use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
    use tograsp_bridge::robot_frame::{RobotConfig, RobotFrame, RobotFrameError};
    use tograsp_bridge::tf_buffer::TfError;
    let (bridge, controller, _) = common::sessions();
    let frame = RobotFrame::from_config(&RobotConfig {
        base_frame: "panda_link0".into(),
        camera_frame: "camera_color_optical_frame".into(),
        tf: true,
        tf_wait_ms: 300,
        ..RobotConfig::default()
    })
    .expect("tf config")
    .expect("a base frame");
    let robot = Robot::start(&bridge, frame, 0, Distro::Jazzy).expect("robot on /tf");
    let cfg = GraspOutConfig {
        ack_timeout: Duration::from_millis(300),
        ..GraspOutConfig::default()
    };
    let out = GraspOut::start(&bridge, &cfg, Some(robot.clone())).expect("grasp out");
    let heard = accepting(&controller, &out.pose_key, &cfg.detail_key);
    std::thread::sleep(Duration::from_millis(500));
    let yaw = |deg: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), deg.to_radians());
    let hand = |x: f64, deg: f64| Isometry3::from_parts(Translation3::new(x, 0.1, 0.6), yaw(deg));
    let mount = Isometry3::from_parts(
        Translation3::new(0.05, 0.0, 0.04),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let taken = selected("w1");
    let s = taken.stamp_ns;
    let (tf, tf_static) = (common::tf_key("/tf"), common::tf_key("/tf_static"));
    let put = |key: &str, bytes: Vec<u8>, sequence| {
        controller
            .put(key, bytes)
            .attachment(common::robot_attachment(sequence))
            .wait()
            .expect("put");
    };
    put(
        &tf_static,
        common::tf_link("panda_hand", &taken.frame_id, 0, &mount),
        1,
    );
    put(
        &tf,
        common::tf_link(
            "panda_link0",
            "panda_hand",
            s - 500_000_000,
            &hand(0.3, 0.0),
        ),
        1,
    );
    put(
        &tf,
        common::tf_link(
            "panda_link0",
            "panda_hand",
            s + 500_000_000,
            &hand(0.5, 40.0),
        ),
        2,
    );
    let sent = out.send(&taken).expect("send");
    assert!(
        matches!(sent, Delivery::Acknowledged { attempts: 1, .. }),
        "{sent:?}"
    );
    // base ← hand (half way: 0.4 m, 20°) ← camera ← gripper, composed here by hand.
    let [x, y, z] = taken.grasp.position.map(f64::from);
    let [qx, qy, qz, qw] = taken.grasp.orientation_xyzw.map(f64::from);
    let in_camera = Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz)),
    );
    let want = hand(0.4, 20.0) * mount * in_camera;
    let close = |(frame, pose): &Got| {
        let [px, py, pz, pw] = pose.orientation_xyzw;
        let turned = UnitQuaternion::from_quaternion(Quaternion::new(pw, px, py, pz))
            .angle_to(&want.rotation);
        let moved = (Vector3::from(pose.position) - want.translation.vector).norm();
        frame == "panda_link0" && moved < 1e-5 && turned < 1e-5
    };
    let poses = common::wait_until(
        || heard.poses.lock().expect("lock").clone(),
        |p| !p.is_empty(),
    );
    assert!(close(&poses[0]), "{:?} is not {want:?}", poses[0]);
    // /tf moves on: 30 s later the joint's samples around the cloud are gone.
    put(
        &tf,
        common::tf_link(
            "panda_link0",
            "panda_hand",
            s + 30_000_000_000,
            &hand(0.9, 90.0),
        ),
        3,
    );
    std::thread::sleep(Duration::from_millis(300));
    let again = SelectedGrasp {
        grasp: GraspRecord {
            id: "w2".into(),
            ..taken.grasp.clone()
        },
        ..taken.clone()
    };
    let sent = out.send(&again).expect("the remembered placement");
    assert!(matches!(sent, Delivery::Acknowledged { .. }), "{sent:?}");
    let poses = common::wait_until(
        || heard.poses.lock().expect("lock").clone(),
        |p| p.len() > 1,
    );
    assert!(close(&poses[1]), "{:?} is not {want:?}", poses[1]);
    let never = SelectedGrasp {
        grasp: GraspRecord {
            id: "w3".into(),
            ..taken.grasp.clone()
        },
        stamp_ns: s + 1_000_000,
        ..taken.clone()
    };
    let refused = out.send(&never);
    assert!(
        matches!(
            refused,
            Err(GraspOutError::RobotFrame(RobotFrameError::NoTransform { ref source, .. }))
                if matches!(**source, TfError::Extrapolation { .. })
        ),
        "{refused:?}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(out.stats().published, 2);
    let tf_seen = robot.tf_stats().expect("a /tf listener");
    assert_eq!(
        (tf_seen.messages, tf_seen.transforms),
        (4, 4),
        "{tf_seen:?}"
    );
}

/// A pose the controller received: its frame and the pose.
type Got = (String, tograsp_bridge::ros2::pose::Pose);

/// A controller that decodes every PoseStamped on `pose_key`, keeps every detail on
/// `detail_key` and accepts each at once; it listens while this lives.
struct Accepting {
    poses: Arc<Mutex<Vec<Got>>>,
    details: Arc<Mutex<Vec<serde_json::Value>>>,
    _subscribers: [zenoh::pubsub::Subscriber<()>; 2],
}

fn accepting(controller: &zenoh::Session, pose_key: &str, detail_key: &str) -> Accepting {
    let poses: Arc<Mutex<Vec<Got>>> = Arc::default();
    let p = Arc::clone(&poses);
    let pose_subscriber = controller
        .declare_subscriber(pose_key.to_string())
        .callback(move |sample| {
            let (h, pose) = decode_pose_stamped(&sample.payload().to_bytes()).expect("PoseStamped");
            p.lock().expect("lock").push((h.frame_id, pose));
        })
        .wait()
        .expect("pose subscriber");
    let details: Arc<Mutex<Vec<serde_json::Value>>> = Arc::default();
    let d = Arc::clone(&details);
    let acker = controller.clone();
    let detail_subscriber = controller
        .declare_subscriber(detail_key.to_string())
        .callback(move |sample| {
            let v: serde_json::Value =
                serde_json::from_slice(&sample.payload().to_bytes()).expect("detail JSON");
            let ack = serde_json::json!({"id": v["id"], "status": "accepted"});
            d.lock().expect("lock").push(v);
            answer(&acker, &ack);
        })
        .wait()
        .expect("detail subscriber");
    Accepting {
        poses,
        details,
        _subscribers: [pose_subscriber, detail_subscriber],
    }
}
