//! Headless mode, for robots without an operator: the native pipeline runs on each camera cloud
//! (the newest one whenever the previous detection finishes; clouds that arrive meanwhile are
//! skipped, never queued) for one configured task, and the ranked grasps are published as
//! `geometry_msgs/PoseArray` on the rmw_zenoh key of [`HeadlessConfig::topic`] (frame and stamp of
//! the cloud, rmw_zenoh attachment) and as a `tograsp.grasps/v1` JSON document on
//! [`HeadlessConfig::json_key`] (same order: best first; ids `g0`, `g1`, …). With an affordance
//! network, the points the networks saw go out too, as `sensor_msgs/PointCloud2` with the task's
//! heat in an `intensity` field, on [`HeadlessConfig::heatmap_topic`] (RViz colours a cloud by
//! it), and the ranked grasps as gripper wireframes, `visualization_msgs/MarkerArray`, on
//! [`HeadlessConfig::markers_topic`], in the same frame and stamp. With a robot frame
//! (`[robot]`, [`Robot`]) all four are in its base frame instead, with the camera's pose at each
//! cloud's stamp, and clouds in other frames than its camera's, or that the robot's `/tf` does
//! not place in the base frame in time, are refused (counted as failed).

use crate::camera::{CameraError, CameraIn};
use crate::config::CameraSettings;
use crate::robot::Robot;
use crate::robot_frame::Placement;
use crate::ros2::marker::{encode_marker_array, MARKER_ARRAY_HASH, MARKER_ARRAY_TYPE};
use crate::ros2::pointcloud2::{self, encode_with_intensity};
use crate::ros2::pose::{encode_pose_array, Pose, POSE_ARRAY_HASH, POSE_ARRAY_TYPE};
use crate::ros2::rmw::{
    default_qos_token, endpoint_token, node_token, Attachment, Entity, RmwError, TopicKey,
};
use crate::streak::FailureStreak;
use serde::Deserialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tograsp_core::api::{ApiError, ApproachRequest, DetectRequest, Detector, IsolateRequest};
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::{Grasp, Task};
use tograsp_core::pipeline::{DetectError, Generator, VisualScore, Weights};
use tograsp_core::PointCloud;
use zenoh::Wait;

/// What headless mode detects and where it publishes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeadlessConfig {
    /// The task (grasp, wrap, pour, contain, cut, wear, tooluse).
    pub task: String,
    /// Coarse candidates per cloud.
    pub candidates: usize,
    /// Grasps published per cloud.
    pub top_k: usize,
    /// Re-rank with the affordance heatmap.
    pub fine: bool,
    /// The network that proposes the candidates: `"ien"` (default) or `"vae"` (Baseline1's
    /// conditional VAE; needs `cvae-lite.bpk` in [`HeadlessConfig::models`]).
    pub generator: Generator,
    /// Test-time camera roll: copies of each cloud, turned about the camera's optical axis, that
    /// the generator proposes on (1: the cloud as it is; default 2, the cloud and it upside down: see
    /// `tograsp_core::pipeline::DetectOptions::rolls`).
    pub rolls: usize,
    /// The depth search's reach in millimetres (0: off; default 20: see
    /// `tograsp_core::pipeline::DetectOptions::depth_search`).
    pub depth_search_mm: f32,
    /// The most rounds of `candidates` proposals per cloud while fewer than `top_k` grasps
    /// pass (1: one round; default 8: see `tograsp_core::pipeline::DetectOptions::draws`).
    pub draws: usize,
    /// The fine ranking's evaluator weight α₁ in [0, 1] (the heatmap's is 1 − α₁; default the
    /// paper's 0.5: see `tograsp_core::pipeline::FineRanking`).
    pub alpha_coarse: f32,
    /// What the fine ranking's `S_V` measures: `"nearest"`, the paper's (default), or `"held"`,
    /// the heat between the pads (see `tograsp_core::pipeline::VisualScore`).
    pub visual_score: VisualScore,
    /// Isolate the object in each cloud first (`[headless.isolate]`, the request's `"isolate"`:
    /// the camera sees a scene, a table top, a wall); absent: each cloud is one object.
    pub isolate: Option<IsolateRequest>,
    /// Without `isolate`, keep each cloud's stray clumps in what the networks see (the
    /// request's `"keep_strays"`; default false: small clusters apart from the object are left
    /// out and kept as obstacles, see `tograsp_core::preprocess::strays`).
    pub keep_strays: bool,
    /// Publish only grasps that approach within a cone (`[headless.approach]`, the request's
    /// `"approach"`: `direction` in the camera cloud's frame, or in the base frame where
    /// `[robot]` names one; `max_angle_deg`), the directions the arm can reach; absent: any
    /// direction.
    pub approach: Option<ApproachRequest>,
    /// Folder with `ien-lite.bpk`, `evaluator-lite.bpk` and (optional) `affordance-lite.bpk` and
    /// `cvae-lite.bpk`.
    pub models: PathBuf,
    /// The PoseArray topic.
    pub topic: String,
    /// Key of the JSON grasp set.
    pub json_key: String,
    /// The heatmap's PointCloud2 topic (`""`: not published).
    pub heatmap_topic: String,
    /// The ranked grasps as gripper wireframes, a `visualization_msgs/MarkerArray` for RViz
    /// (`""`: not published).
    pub markers_topic: String,
    /// ROS node name in the liveliness tokens of the PoseArray, heatmap and marker publishers
    /// (what `ros2 node list` and `ros2 topic list` show through rmw_zenoh).
    pub node: String,
}

impl Default for HeadlessConfig {
    fn default() -> Self {
        Self {
            task: "grasp".into(),
            candidates: 256,
            top_k: 10,
            fine: true,
            generator: Generator::Ien,
            rolls: tograsp_core::pipeline::DetectOptions::default().rolls,
            depth_search_mm: tograsp_core::api::default_depth_search_mm(),
            draws: tograsp_core::pipeline::DetectOptions::default().draws,
            alpha_coarse: tograsp_core::pipeline::FineRanking::default().alpha_coarse,
            visual_score: VisualScore::default(),
            isolate: None,
            keep_strays: false,
            approach: None,
            models: PathBuf::from("static/models"),
            topic: "/tograsp/grasps".into(),
            json_key: "tograsp/grasps/json".into(),
            heatmap_topic: "/tograsp/heatmap".into(),
            markers_topic: "/tograsp/markers".into(),
            node: "tograsp_headless".into(),
        }
    }
}

/// Why headless mode could not start.
#[derive(Debug, thiserror::Error)]
pub enum HeadlessError {
    /// A weights file in this folder could not be read.
    #[error("weights in {path}: {source}")]
    Weights {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The weights or the request were refused.
    #[error(transparent)]
    Api(#[from] ApiError),
    /// The topic is not a ROS 2 name.
    #[error(transparent)]
    Topic(#[from] RmwError),
    /// The camera subscription failed.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// Zenoh refused a declaration.
    #[error("zenoh: {0}")]
    Zenoh(String),
}

/// What a detection request is made of in headless mode and the viser viewer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RequestSettings<'a> {
    /// The task's name.
    pub task: &'a str,
    /// The proposing network.
    pub generator: Generator,
    /// Coarse candidates.
    pub candidates: usize,
    /// Grasps kept.
    pub top_k: usize,
    /// Re-rank with the heatmap.
    pub fine: bool,
    /// Camera roll copies.
    pub rolls: usize,
    /// The depth search's reach (mm).
    pub depth_search_mm: f32,
    /// The most rounds of proposals.
    pub draws: usize,
    /// The fine ranking's evaluator weight α₁ (the heatmap's: 1 − α₁).
    pub alpha_coarse: f32,
    /// What the fine ranking's `S_V` measures.
    pub visual_score: VisualScore,
    /// Isolate the object in the scene first.
    pub isolate: Option<IsolateRequest>,
    /// Keep the stray clumps in (without `isolate`).
    pub keep_strays: bool,
    /// Only grasps that approach within this cone.
    pub approach: Option<ApproachRequest>,
}

/// A checked detection request, as headless mode and the viser viewer build them from their
/// settings ([`DetectRequest::from_json`] checks every part of it).
pub fn detect_request(s: &RequestSettings) -> Result<DetectRequest, HeadlessError> {
    Ok(DetectRequest::from_json(
        &serde_json::json!({
            "task": s.task, "generator": s.generator, "candidates": s.candidates,
            "top_k": s.top_k, "fine": s.fine, "rolls": s.rolls,
            "depth_search_mm": s.depth_search_mm, "draws": s.draws,
            "alpha_coarse": s.alpha_coarse, "alpha_visual": 1.0 - s.alpha_coarse,
            "visual_score": s.visual_score,
            "isolate": s.isolate, "keep_strays": s.keep_strays, "approach": s.approach,
        })
        .to_string(),
    )?)
}

/// The detector from the weights in `models` (`ien-lite.bpk`, `evaluator-lite.bpk`, optional
/// `affordance-lite.bpk` and `cvae-lite.bpk`), as headless mode and the viser viewer load it: an
/// error at start-up, not at every cloud, when `generator` has no weights there.
pub fn load_detector(
    models: &std::path::Path,
    generator: Generator,
) -> Result<Detector, HeadlessError> {
    let w = Weights::read_dir(models).map_err(|source| HeadlessError::Weights {
        path: models.to_path_buf(),
        source,
    })?;
    let detector = Detector::from_weights(w)?;
    if !detector.generators().contains(&generator) {
        return Err(ApiError::Detect(DetectError::NoGenerator(generator)).into());
    }
    Ok(detector)
}

/// Counts of what headless mode did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HeadlessStats {
    /// Clouds detected on and published.
    pub published: u64,
    /// Clouds whose detection failed (e.g. too few points).
    pub failed: u64,
}

/// A running headless detector; dropping it stops the worker.
pub struct Headless {
    stop: Arc<AtomicBool>,
    worker: Option<std::thread::JoinHandle<()>>,
    published: Arc<AtomicU64>,
    failed: Arc<AtomicU64>,
    /// The rmw_zenoh key poses go to.
    pub pose_key: String,
    /// The rmw_zenoh key the heatmap cloud goes to (`None`: not published).
    pub heatmap_key: Option<String>,
    /// The rmw_zenoh key the gripper markers go to (`None`: not published).
    pub markers_key: Option<String>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
}

/// rmw_zenoh's entity id of headless mode's node in its session; its three publishers take the
/// next three. rmw_zenoh numbers nodes and endpoints from one counter per session, and the grasp
/// publisher's node and endpoint are 0 and 1, so these stay clear of them.
const NODE_ID: u32 = 10;

impl Headless {
    /// Load the networks, subscribe to the camera and start detecting; with `robot`, publish in
    /// its base frame and take `cfg`'s approach cone as given in it (turned into each cloud's
    /// camera frame with the camera's pose at its stamp).
    pub fn start(
        session: &zenoh::Session,
        camera: &CameraSettings,
        cfg: &HeadlessConfig,
        robot: Option<&Robot>,
    ) -> Result<Self, HeadlessError> {
        let request = detect_request(&RequestSettings {
            task: &cfg.task,
            generator: cfg.generator,
            candidates: cfg.candidates,
            top_k: cfg.top_k,
            fine: cfg.fine,
            rolls: cfg.rolls,
            depth_search_mm: cfg.depth_search_mm,
            draws: cfg.draws,
            alpha_coarse: cfg.alpha_coarse,
            visual_score: cfg.visual_score,
            isolate: cfg.isolate,
            keep_strays: cfg.keep_strays,
            approach: cfg.approach,
        })?;
        let task: Task = request
            .task
            .parse()
            .map_err(|e| ApiError::BadRequest(format!("{e}")))?;
        let detector = load_detector(&cfg.models, cfg.generator)?;
        let key = TopicKey::new(
            camera.domain,
            &cfg.topic,
            POSE_ARRAY_TYPE,
            camera.distro.hash(POSE_ARRAY_HASH),
        )?;
        let zerr = |e: zenoh::Error| HeadlessError::Zenoh(e.to_string());
        let poses = session.declare_publisher(key.expr()).wait().map_err(zerr)?;
        let json = session
            .declare_publisher(cfg.json_key.clone())
            .wait()
            .map_err(zerr)?;
        // The optional topics: none where the setting is "".
        let optional = |topic: &str, type_name, hash| {
            (!topic.is_empty())
                .then(|| TopicKey::new(camera.domain, topic, type_name, camera.distro.hash(hash)))
                .transpose()
        };
        let heat_topic = optional(
            &cfg.heatmap_topic,
            pointcloud2::TYPE_NAME,
            pointcloud2::TYPE_HASH,
        )?;
        let marker_topic = optional(&cfg.markers_topic, MARKER_ARRAY_TYPE, MARKER_ARRAY_HASH)?;
        let publisher = |topic: &Option<TopicKey>| {
            topic
                .as_ref()
                .map(|k| session.declare_publisher(k.expr()).wait().map_err(zerr))
                .transpose()
        };
        let (heat, markers) = (publisher(&heat_topic)?, publisher(&marker_topic)?);
        let zid = session.zid().to_string();
        let mut names = vec![node_token(camera.domain, &zid, NODE_ID, &cfg.node)?];
        for (entity, topic) in [
            (NODE_ID + 1, Some(&key)),
            (NODE_ID + 2, heat_topic.as_ref()),
            (NODE_ID + 3, marker_topic.as_ref()),
        ] {
            if let Some(topic) = topic {
                names.push(endpoint_token(
                    topic,
                    &zid,
                    NODE_ID,
                    entity,
                    &cfg.node,
                    Entity::Publisher,
                    &default_qos_token(10),
                )?);
            }
        }
        let tokens = names
            .into_iter()
            .map(|t| session.liveliness().declare_token(t).wait().map_err(zerr))
            .collect::<Result<Vec<_>, _>>()?;
        let cam = CameraIn::start(session, &camera.subscription())?;
        let stop = Arc::new(AtomicBool::new(false));
        let (published, failed) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
        let (s, p, f) = (
            Arc::clone(&stop),
            Arc::clone(&published),
            Arc::clone(&failed),
        );
        let gid = crate::session::publisher_gid(session, 2);
        let heat_gid = crate::session::publisher_gid(session, 3);
        let marker_gid = crate::session::publisher_gid(session, 4);
        let robot = robot.cloned();
        let worker = std::thread::spawn(move || {
            let mut sequence = 0i64;
            // Failures at the camera's rate are logged when they start and when they end.
            let mut placing = FailureStreak::new(
                "headless: clouds are not placed on the robot",
                "headless: clouds are placed on the robot again",
            );
            let mut detecting = FailureStreak::new(
                "headless detection failed",
                "headless detection works again",
            );
            while !s.load(Ordering::Relaxed) {
                let Some(frame) = cam.wait_latest(Duration::from_millis(200)) else {
                    continue;
                };
                let header = frame.cloud.header.clone();
                // Where the camera was when it took this cloud (refused: another camera's
                // cloud, or no transform to the base frame at its stamp).
                let placed = match robot.as_ref().map(|r| r.place(&header)).transpose() {
                    Ok(p) => {
                        placing.succeeded();
                        p
                    }
                    Err(e) => {
                        placing.failed(&e);
                        f.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                };
                let request = DetectRequest {
                    approach: Placement::cone_for_camera(placed.as_ref(), request.approach),
                    ..request.clone()
                };
                let xyz: Vec<f32> = frame.cloud.cloud.points.iter().flatten().copied().collect();
                let result = match detector.detect(&xyz, &request) {
                    Ok(r) => {
                        detecting.succeeded();
                        r
                    }
                    Err(e) => {
                        detecting.failed(&e);
                        f.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                };
                // Only where the heatmap goes out: the points it covers and their heat.
                let mut heated = heat.as_ref().map(|_| result.task_heat(task));
                let mut set = result.response.grasps;
                // Each record's grasp, read once (the PoseArray and the markers are made of them);
                // the JSON, the PoseArray and the markers hold the same grasps in the same order.
                let (records, mut grasps): (Vec<GraspRecord>, Vec<Grasp>) = set
                    .grasps
                    .into_iter()
                    .filter_map(|record| {
                        let g = record.to_grasp().ok()?;
                        Some((record, g))
                    })
                    .unzip();
                set.grasps = records;
                // What goes out, in the robot's base frame where there is one.
                let header = match &placed {
                    Some(r) => {
                        grasps.iter_mut().for_each(|g| *g = r.grasp_in_base(g));
                        set.grasps = set
                            .grasps
                            .iter()
                            .zip(&grasps)
                            .map(|(record, g)| GraspRecord::from_grasp(record.id.clone(), g))
                            .collect();
                        if let Some((points, _)) = heated.as_mut() {
                            points.iter_mut().for_each(|p| *p = r.point_in_base(*p));
                        }
                        r.header_in_base(&header)
                    }
                    None => header,
                };
                set.frame_id = Some(header.frame_id.clone());
                set.stamp_ns = Some(header.stamp_ns());
                let list: Vec<Pose> = grasps.iter().map(Pose::of_grasp).collect();
                sequence += 1;
                let attachment = Attachment {
                    sequence,
                    timestamp_ns: header.stamp_ns(),
                    gid,
                };
                // Each ROS publisher's sample carries its own gid, one sequence for all three.
                let put = |publisher: &zenoh::pubsub::Publisher<'_>, bytes: Vec<u8>, gid| {
                    publisher
                        .put(bytes)
                        .attachment(Attachment { gid, ..attachment }.encode())
                        .wait()
                };
                let sent = put(&poses, encode_pose_array(&header, &list, false), gid)
                    .and_then(|()| {
                        json.put(serde_json::to_string(&set).unwrap_or_default())
                            .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
                            .wait()
                    })
                    .and_then(|()| match (&heat, heated) {
                        (Some(publisher), Some((points, Some(column)))) => put(
                            publisher,
                            encode_with_intensity(
                                &PointCloud::from_points(points),
                                Some(&column),
                                &header,
                                false,
                            ),
                            heat_gid,
                        ),
                        _ => Ok(()),
                    })
                    .and_then(|()| match &markers {
                        Some(publisher) => put(
                            publisher,
                            encode_marker_array(&header, &grasps, false),
                            marker_gid,
                        ),
                        None => Ok(()),
                    });
                match sent {
                    Ok(()) => p.fetch_add(1, Ordering::Relaxed),
                    Err(_) => f.fetch_add(1, Ordering::Relaxed),
                };
            }
        });
        Ok(Self {
            stop,
            worker: Some(worker),
            published,
            failed,
            pose_key: key.expr(),
            heatmap_key: heat_topic.as_ref().map(TopicKey::expr),
            markers_key: marker_topic.as_ref().map(TopicKey::expr),
            _tokens: tokens,
        })
    }

    /// What happened so far.
    pub fn stats(&self) -> HeadlessStats {
        HeadlessStats {
            published: self.published.load(Ordering::Relaxed),
            failed: self.failed.load(Ordering::Relaxed),
        }
    }
}

impl Drop for Headless {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tograsp_core::preprocess::Pick;

    #[test]
    fn a_generator_without_weights_stops_start_up_with_a_typed_error() {
        let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../static/models");
        let dir = std::env::temp_dir().join(format!("tograsp-no-vae-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        for f in ["ien-lite.bpk", "evaluator-lite.bpk", "affordance-lite.bpk"] {
            std::fs::copy(shipped.join(f), dir.join(f)).expect("copy");
        }
        assert!(matches!(
            load_detector(&dir, Generator::Vae),
            Err(HeadlessError::Api(ApiError::Detect(
                DetectError::NoGenerator(Generator::Vae)
            )))
        ));
        assert!(load_detector(&dir, Generator::Ien).is_ok());
        let both = load_detector(&shipped, Generator::Vae).expect("the shipped VAE");
        assert_eq!(both.generators(), vec![Generator::Ien, Generator::Vae]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Small request settings with `alpha_coarse` and `isolate`.
    fn settings_with(
        alpha_coarse: f32,
        isolate: Option<IsolateRequest>,
    ) -> RequestSettings<'static> {
        RequestSettings {
            task: "grasp",
            generator: Generator::Ien,
            candidates: 64,
            top_k: 5,
            fine: true,
            rolls: 1,
            depth_search_mm: 20.0,
            draws: 1,
            alpha_coarse,
            visual_score: VisualScore::Nearest,
            isolate,
            keep_strays: false,
            approach: None,
        }
    }

    #[test]
    fn the_evaluator_weight_reaches_the_request_and_bad_ones_stop_start_up() {
        let settings = |alpha_coarse| settings_with(alpha_coarse, None);
        let fine = detect_request(&settings(0.75))
            .expect("a weight in [0, 1]")
            .options()
            .expect("options")
            .fine
            .expect("the fine ranking");
        assert_eq!((fine.alpha_coarse, fine.alpha_visual), (0.75, 0.25));
        assert_eq!(fine.visual, VisualScore::Nearest);
        let held = RequestSettings {
            visual_score: VisualScore::Held,
            ..settings(0.5)
        };
        let held = detect_request(&held)
            .expect("held")
            .options()
            .expect("options");
        assert_eq!(held.fine.map(|f| f.visual), Some(VisualScore::Held));
        for bad in [1.5, -0.25, f32::NAN] {
            assert!(
                matches!(detect_request(&settings(bad)), Err(HeadlessError::Api(_))),
                "{bad} accepted"
            );
        }
    }

    #[test]
    fn the_isolation_reaches_the_request_and_bad_ones_stop_start_up() {
        let settings = |isolate| settings_with(0.5, isolate);
        let two = IsolateRequest {
            planes: 2,
            near: Some([0.0; 3]),
            ..IsolateRequest::default()
        };
        let request = detect_request(&settings(Some(two))).expect("two planes");
        let iso = request.isolation().expect("checked").expect("asked for");
        assert_eq!((iso.planes, iso.pick), (2, Pick::Nearest([0.0; 3])));
        assert_eq!(
            detect_request(&settings(None)).expect("none").isolation(),
            Ok(None)
        );
        for bad in [
            IsolateRequest {
                planes: 9,
                ..IsolateRequest::default()
            },
            IsolateRequest {
                gap_mm: 0.0,
                ..IsolateRequest::default()
            },
        ] {
            assert!(
                matches!(
                    detect_request(&settings(Some(bad))),
                    Err(HeadlessError::Api(ApiError::BadRequest(_)))
                ),
                "{bad:?} accepted"
            );
        }
    }

    #[test]
    fn the_approach_cone_reaches_the_request_and_bad_ones_stop_start_up() {
        let settings = |approach| RequestSettings {
            approach,
            ..settings_with(0.5, None)
        };
        let down = ApproachRequest {
            direction: [0.0, 1.0, 0.0],
            max_angle_deg: 30.0,
        };
        let cone = detect_request(&settings(Some(down)))
            .expect("a cone")
            .options()
            .expect("options")
            .approach
            .expect("asked for");
        assert_eq!(
            (cone.direction(), cone.max_angle_deg()),
            ([0.0, 1.0, 0.0], 30.0)
        );
        let none = detect_request(&settings(None)).expect("none").options();
        assert_eq!(none.expect("options").approach, None);
        for bad in [[0.0; 3], [f32::NAN, 0.0, 1.0]] {
            let cone = ApproachRequest {
                direction: bad,
                ..down
            };
            assert!(
                matches!(
                    detect_request(&settings(Some(cone))),
                    Err(HeadlessError::Api(ApiError::BadRequest(_)))
                ),
                "{bad:?} accepted"
            );
        }
        let wide = ApproachRequest {
            max_angle_deg: 200.0,
            ..down
        };
        assert!(detect_request(&settings(Some(wide))).is_err());
    }
}
