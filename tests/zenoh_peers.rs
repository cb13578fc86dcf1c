//! The bridge against independent Zenoh peers (eclipse-zenoh 1.10.2 in Python, rosbags CDR): a
//! camera publishes real PointCloud2 bytes that the bridge decodes, and a robot controller
//! deserialises the bridge's PoseStamped, checks the rmw_zenoh attachment and acknowledges; a
//! robot beside headless mode deserialises its PoseArray and its heatmap PointCloud2; a robot's
//! transforms, sent before the bridge starts, reach its `/tf` listener.

use std::time::{Duration, Instant};
use tograsp_bridge::camera::CameraIn;
use tograsp_bridge::config::CameraSettings;
use tograsp_bridge::demo_camera::DemoCamera;
use tograsp_bridge::grasp_out::{AckStatus, Delivery, GraspOut, GraspOutConfig, SelectedGrasp};
use tograsp_bridge::headless::{Headless, HeadlessConfig};
use tograsp_bridge::session::{free_local_endpoint, SessionConfig};
use tograsp_bridge::tf_buffer::Transforms;
use tograsp_bridge::tf_in::{TfConfig, TfIn};
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::Task;
use tograsp_tests::{pose_gap, python, run_peer, wrist_camera_poses, LivePeer, PeerFiles};

fn selected(id: &str) -> SelectedGrasp {
    SelectedGrasp {
        grasp: GraspRecord {
            id: id.into(),
            task: Task::Pour,
            score: 0.73,
            width: 0.05,
            position: [0.02, -0.11, 0.58],
            orientation_xyzw: [0.5, -0.5, 0.5, 0.5],
        },
        frame_id: "camera_color_optical_frame".into(),
        stamp_ns: 1_700_000_002_000_000_007,
    }
}

#[test]
fn a_python_controller_gets_the_grasp_once_in_the_clouds_frame_and_acknowledges() {
    let Some(py) = python("a_python_controller_gets_the_grasp_once") else {
        return;
    };
    let ep = free_local_endpoint().expect("port");
    let bridge = SessionConfig::peer(std::slice::from_ref(&ep), &[])
        .open()
        .expect("bridge session");
    let out = GraspOut::start(&bridge, &GraspOutConfig::default(), None).expect("grasp out");
    for late in [false, true] {
        let args: &[&str] = if late {
            &["controller", &ep, "--late"]
        } else {
            &["controller", &ep]
        };
        let peer = LivePeer::start(&py, "zenoh_peer.py", args);
        let (_, before) = peer.until_event("ready", 30);
        let tokens = before
            .iter()
            .find(|e| e["event"] == "liveliness")
            .and_then(|e| e["tokens"].as_array().cloned())
            .unwrap_or_default();
        assert!(
            tokens.iter().any(|t| t.as_str().is_some_and(|t| t.contains("/MP/%/%/tograsp_bridge/%tograsp%grasp/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_"))),
            "the controller sees the bridge's publisher token: {tokens:?}"
        );
        let id = if late { "pour-late" } else { "pour-1" };
        let sel = selected(id);
        let d = out.send(&sel).expect("send");
        let Delivery::Acknowledged { ack, attempts } = d else {
            panic!("unanswered: {d:?}")
        };
        assert_eq!((ack.id.as_str(), ack.status), (id, AckStatus::Accepted));
        assert_eq!(attempts, if late { 2 } else { 1 });
        let events: Vec<serde_json::Value> = peer
            .drain(1)
            .iter()
            .map(|l| serde_json::from_str(l).expect("JSON"))
            .collect();
        let poses: Vec<&serde_json::Value> =
            events.iter().filter(|e| e["event"] == "pose").collect();
        assert_eq!(poses.len(), attempts as usize, "{events:?}");
        let seqs: Vec<i64> = poses
            .iter()
            .filter_map(|p| p["sequence"].as_i64())
            .collect();
        assert!(
            seqs.windows(2).all(|w| w[0] == w[1]),
            "one sequence per id: {seqs:?}"
        );
        for p in &poses {
            assert_eq!(p["attachment_ok"], true);
            assert_eq!(p["frame_id"], "camera_color_optical_frame");
            assert_eq!(
                (p["sec"].as_i64(), p["nanosec"].as_i64()),
                (Some(1_700_000_002), Some(7))
            );
            let got: Vec<f64> = serde_json::from_value(p["position"].clone()).expect("xyz");
            let q: Vec<f64> = serde_json::from_value(p["orientation_xyzw"].clone()).expect("q");
            for (a, b) in got.iter().zip(sel.grasp.position) {
                assert!((a - f64::from(b)).abs() < 1e-6, "{got:?}");
            }
            for (a, b) in q.iter().zip(sel.grasp.orientation_xyzw) {
                assert!((a - f64::from(b)).abs() < 1e-6, "{q:?}");
            }
        }
        // Distinct ids the controller acted on: exactly this one.
        let acked: Vec<&serde_json::Value> =
            events.iter().filter(|e| e["event"] == "ack").collect();
        assert_eq!(acked.len(), 1, "{events:?}");
    }
}

#[test]
fn a_python_camera_streams_clouds_the_bridge_decodes() {
    camera_to_bridge("a_python_camera_streams_clouds_the_bridge_decodes", false);
}

#[test]
fn clients_of_a_router_reach_each_other_through_it() {
    camera_to_bridge("clients_of_a_router_reach_each_other_through_it", true);
}

/// A Python camera publishes four rosbags-serialised clouds; the bridge keeps the newest. Peer to
/// peer, or (`router`) both as clients of a Python router, as a multi-site deployment through
/// zenohd would be.
/// Headless mode on the demo mug, seen by a Python robot (eclipse-zenoh + rosbags): the node's
/// and its publishers' liveliness tokens, the ranked poses, the heatmap cloud and the gripper
/// markers, each with its own publisher's attachment, in the camera's frame and stamp.
#[test]
fn a_python_robot_reads_headless_modes_poses_and_heatmap() {
    let Some(py) = python("a_python_robot_reads_headless_modes_poses_and_heatmap") else {
        return;
    };
    let root = tograsp_tests::workspace_root();
    let ep = free_local_endpoint().expect("port");
    let bridge = SessionConfig::peer(std::slice::from_ref(&ep), &[])
        .open()
        .expect("bridge session");
    let cfg = HeadlessConfig {
        task: "pour".into(),
        candidates: 64,
        top_k: 5,
        models: root.join("static/models"),
        ..HeadlessConfig::default()
    };
    let camera = CameraSettings::default();
    let h = Headless::start(&bridge, &camera, &cfg, None).expect("headless");
    let peer = LivePeer::start(&py, "zenoh_peer.py", &["robot", &ep]);
    let (_, before) = peer.until_event("ready", 30);
    let tokens: Vec<String> = before
        .iter()
        .find(|e| e["event"] == "liveliness")
        .and_then(|e| serde_json::from_value(e["tokens"].clone()).ok())
        .unwrap_or_default();
    for want in [
        "/NN/%/%/tograsp_headless",
        "/MP/%/%/tograsp_headless/%tograsp%grasps/geometry_msgs::msg::dds_::PoseArray_/RIHS01_",
        "/MP/%/%/tograsp_headless/%tograsp%heatmap/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_",
        "/MP/%/%/tograsp_headless/%tograsp%markers/visualization_msgs::msg::dds_::MarkerArray_/RIHS01_",
    ] {
        assert!(
            tokens.iter().any(|t| t.contains(want)),
            "the robot sees {want}: {tokens:?}"
        );
    }
    let bytes = std::fs::read(root.join("static/demo/mug.pcd")).expect("demo mug");
    let mug = tograsp_core::io::parse_cloud(&bytes, Some("mug.pcd"), &Default::default())
        .expect("parse")
        .cloud;
    let cam = SessionConfig::peer(&[], std::slice::from_ref(&ep))
        .open()
        .expect("camera session");
    DemoCamera {
        domain: 0,
        topic: camera.topic.clone(),
        distro: camera.distro,
        frame_id: "camera_depth_optical_frame".into(),
        rate_hz: 10.0,
        count: Some(1),
        arm: None,
    }
    .run(&cam, &mug, |_| {})
    .expect("camera");
    let mut events: Vec<serde_json::Value> = Vec::new();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(120)
        && !["poses", "heatmap", "markers"]
            .iter()
            .all(|k| events.iter().any(|e| e["event"] == *k))
    {
        events.extend(
            peer.drain(1)
                .iter()
                .map(|l| serde_json::from_str::<serde_json::Value>(l).expect("JSON")),
        );
    }
    let event = |k: &str| {
        events
            .iter()
            .find(|e| e["event"] == k)
            .unwrap_or_else(|| panic!("no {k} event in {events:?} ({:?})", h.stats()))
    };
    let (poses, heat, markers) = (event("poses"), event("heatmap"), event("markers"));
    let stamp = |e: &serde_json::Value| (e["sec"].as_i64(), e["nanosec"].as_i64());
    let list = markers["markers"].as_array().expect("markers");
    for e in [poses, heat].into_iter().chain(list) {
        assert_eq!(e["frame_id"], "camera_depth_optical_frame", "{e}");
        assert_eq!(stamp(e), stamp(poses), "{e}");
    }
    for e in [poses, heat, markers] {
        assert_eq!(e["attachment_ok"], true, "{e}");
    }
    assert!(
        poses["gid"] != heat["gid"]
            && heat["gid"] != markers["gid"]
            && poses["gid"] != markers["gid"],
        "each publisher its own gid"
    );
    let positions = poses["positions"].as_array().expect("positions");
    assert!((1..=5).contains(&positions.len()), "{poses}");
    // The markers: a DELETEALL, then one gripper per pose, in the same order and place.
    assert_eq!(list.len(), positions.len() + 1, "{markers}");
    assert_eq!(list[0]["action"], 3);
    for (m, p) in list[1..].iter().zip(positions) {
        assert_eq!(
            (m["type"].as_i64(), m["action"].as_i64()),
            (Some(5), Some(0))
        );
        let at: Vec<f64> = serde_json::from_value(m["pose"].clone()).expect("pose");
        let want: Vec<f64> = serde_json::from_value(p.clone()).expect("position");
        assert_eq!(&at[..3], &want[..], "{m}");
        assert_eq!(m["points"].as_array().map_or(0, Vec::len), 8, "{m}");
    }
    assert_eq!(
        heat["fields"],
        serde_json::json!(["x", "y", "z", "intensity"])
    );
    assert!(heat["points"].as_u64().unwrap_or(0) >= 512, "{heat}");
    let (lo, hi) = (
        heat["heat_min"].as_f64().expect("heat"),
        heat["heat_max"].as_f64().expect("heat"),
    );
    assert!(
        (0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi) && hi - lo > 0.05,
        "{heat}"
    );
    let (min, max) = mug.bounds().expect("points");
    let (z0, z1) = (
        heat["z_min"].as_f64().expect("z") as f32,
        heat["z_max"].as_f64().expect("z") as f32,
    );
    assert!(
        z0 >= min[2] - 1e-4 && z1 <= max[2] + 1e-4,
        "{heat} outside the mug's depth {min:?}–{max:?}"
    );
}

fn camera_to_bridge(test: &str, router: bool) {
    let Some(py) = python(test) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!(
        "tograsp-zenoh-camera-{}-{router}",
        std::process::id()
    ));
    run_peer(&py, &["pointcloud2", &dir.to_string_lossy()], "");
    let expected: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("expected.json")).expect("expected.json"),
    )
    .expect("json");
    let ep = free_local_endpoint().expect("port");
    let _router = router.then(|| {
        let r = LivePeer::start(&py, "zenoh_peer.py", &["router", &ep]);
        assert_eq!(r.line(30), "ready");
        r
    });
    let bridge = if router {
        SessionConfig {
            mode: "client".into(),
            connect: vec![ep.clone()],
            ..SessionConfig::default()
        }
    } else {
        SessionConfig::peer(std::slice::from_ref(&ep), &[])
    }
    .open()
    .expect("bridge session");
    let cam =
        CameraIn::start(&bridge, &CameraSettings::default().subscription()).expect("subscribe");
    let d = dir.to_string_lossy();
    let mut args = vec!["camera", ep.as_str(), d.as_ref(), "4"];
    if router {
        args.push("--client");
    }
    let peer = LivePeer::start(&py, "zenoh_peer.py", &args);
    assert_eq!(peer.line(30), "sent 4");
    let t = Instant::now();
    while cam.stats().received < 4 && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let stats = cam.stats();
    assert_eq!(
        (stats.received, stats.malformed, stats.bad_attachment),
        (4, 0, 0),
        "{stats:?}"
    );
    let f = cam.take_latest().expect("a cloud");
    let want: Vec<[f32; 3]> = serde_json::from_value(expected["points"].clone()).expect("points");
    assert_eq!(f.cloud.cloud.len(), want.len());
    for (a, b) in f.cloud.cloud.points.iter().zip(&want) {
        assert_eq!(a, b);
    }
    assert_eq!(f.cloud.header.frame_id, "camera_depth_optical_frame");
    assert_eq!(f.attachment.map(|a| a.sequence), Some(4));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A zenohd-style router (the Python binding) goes away with the bridge, the camera and the
/// controller all its clients: a grasp sent meanwhile is reported unanswered, not lost; when the
/// router is back on the same port every client reconnects by itself, the resend with the same id
/// is acknowledged, clouds flow again, and the controller acted on each id once.
#[test]
fn a_restarted_router_loses_no_grasp_and_clouds_resume() {
    let Some(py) = python("a_restarted_router_loses_no_grasp_and_clouds_resume") else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("tograsp-zenoh-restart-{}", std::process::id()));
    run_peer(&py, &["pointcloud2", &dir.to_string_lossy()], "");
    let d = dir.to_string_lossy().to_string();
    let ep = free_local_endpoint().expect("port");
    let router = LivePeer::start(&py, "zenoh_peer.py", &["router", &ep]);
    assert_eq!(router.line(30), "ready");
    let bridge = SessionConfig {
        mode: "client".into(),
        connect: vec![ep.clone()],
        ..SessionConfig::default()
    }
    .open()
    .expect("bridge session");
    let out = GraspOut::start(
        &bridge,
        &GraspOutConfig {
            ack_timeout: Duration::from_millis(500),
            attempts: 2,
            ..GraspOutConfig::default()
        },
        None,
    )
    .expect("grasp out");
    let cam =
        CameraIn::start(&bridge, &CameraSettings::default().subscription()).expect("subscribe");
    let controller = LivePeer::start(&py, "zenoh_peer.py", &["controller", &ep, "--client"]);
    controller.until_event("ready", 30);

    let before = out.send(&selected("before-restart")).expect("send");
    assert!(
        matches!(before, Delivery::Acknowledged { .. }),
        "{before:?}"
    );
    let camera = LivePeer::start(&py, "zenoh_peer.py", &["camera", &ep, &d, "2", "--client"]);
    assert_eq!(camera.line(30), "sent 2");
    let heard = cam.stats().received;
    assert!(heard >= 1, "no cloud through the router");

    drop(router);
    let during = selected("during-restart");
    let d1 = out.send(&during).expect("send while the router is down");
    assert!(
        matches!(d1, Delivery::Unanswered { .. }),
        "nobody could have answered: {d1:?}"
    );

    let router = LivePeer::start(&py, "zenoh_peer.py", &["router", &ep]);
    assert_eq!(router.line(30), "ready");
    // The operator sends again (same id) until the clients are back: acknowledged, not duplicated.
    let t = Instant::now();
    let ack = loop {
        match out.send(&during).expect("resend") {
            Delivery::Acknowledged { ack, .. } => break ack,
            Delivery::Unanswered { .. } if t.elapsed() < Duration::from_secs(60) => {}
            Delivery::Unanswered { .. } => panic!("not reconnected after 60 s"),
        }
    };
    assert_eq!(ack.id, "during-restart");
    let camera = LivePeer::start(&py, "zenoh_peer.py", &["camera", &ep, &d, "2", "--client"]);
    assert_eq!(camera.line(30), "sent 2");
    let t = Instant::now();
    while cam.stats().received <= heard && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        cam.stats().received > heard,
        "clouds did not resume: {:?}",
        cam.stats()
    );

    let events: Vec<serde_json::Value> = controller
        .drain(1)
        .iter()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let acked: Vec<&str> = events
        .iter()
        .filter(|e| e["event"] == "ack")
        .filter_map(|e| e["ack"]["id"].as_str())
        .collect();
    assert_eq!(acked, ["before-restart", "during-restart"], "{events:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A robot already running when the bridge starts, as rmw_zenoh 0.2.2+ sends its transforms
/// (eclipse-zenoh's AdvancedPublisher with a cache on the transient_local `/tf_static`, plain
/// puts on `/tf`, rosbags' CDR): the bridge's listener, subscribing after the fixed frames were
/// sent, still gets them from the publisher's cache, follows the moving joint, and puts the wrist
/// camera where scipy does, at stamps on and between the joint's samples.
#[test]
fn a_bridge_started_after_the_robot_learns_its_fixed_frames_and_places_the_wrist_camera() {
    let Some(py) = python("a_bridge_started_after_the_robot_learns_its_fixed_frames") else {
        return;
    };
    let files = PeerFiles::write(&py, "tf");
    let ep = free_local_endpoint().expect("port");
    let bridge = SessionConfig::peer(std::slice::from_ref(&ep), &[])
        .open()
        .expect("bridge session");
    let robot = LivePeer::start(
        &py,
        "zenoh_peer.py",
        &["tf-robot", &ep, &files.dir.to_string_lossy()],
    );
    assert_eq!(robot.line(30), "ready");
    // The fixed frames went out before anyone listened.
    std::thread::sleep(Duration::from_millis(500));
    let tf = TfIn::start(&bridge, &TfConfig::default()).expect("tf listener");
    for (stamp, want) in wrist_camera_poses(&files.expected) {
        let got = tf
            .lookup_within("world", "camera_optical", stamp, Duration::from_secs(10))
            .unwrap_or_else(|e| panic!("{stamp}: {e} ({:?})", tf.stats()));
        let (moved, turned) = pose_gap(&got, &want);
        assert!(
            moved < 1e-9 && turned < 1e-9,
            "{stamp}: {moved} m, {turned} rad"
        );
    }
    let s = tf.stats();
    assert!(s.messages >= 3, "{s:?}");
    assert_eq!(
        (s.refused, s.malformed, s.bad_attachment),
        (0, 0, 0),
        "{s:?}"
    );
    assert_eq!(
        tf.frames(),
        5,
        "world, panda_link0, panda_link1, panda_hand, camera_optical"
    );
}
