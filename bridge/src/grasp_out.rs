//! Selected grasps out to the robot controller, acknowledged, never lost or duplicated.
//!
//! The contract (also in the README):
//! - **Pose.** `geometry_msgs/PoseStamped` on the rmw_zenoh key of [`GraspOutConfig::topic`]
//!   (default `/tograsp/grasp`), at the stamp of the cloud the grasp was computed on, in that
//!   cloud's `frame_id`, or in the robot's base frame where `[robot]` names one
//!   ([`Robot`], with the camera's pose when it took that cloud; a grasp on a cloud in another
//!   frame than its camera's, or one `/tf` does not place in the base frame, is refused), with
//!   rmw_zenoh's attachment; the bridge also declares rmw_zenoh liveliness tokens for its node
//!   and this publisher, so ROS 2 tools see the topic.
//! - **Detail.** A JSON document on [`GraspOutConfig::detail_key`] (`tograsp/grasp/detail`):
//!   `{"schema": "tograsp.selected/v1", "id", "sequence", "attempt", "task", "score", "width",
//!   "frame_id", "cloud_frame_id", "stamp_ns", "position", "orientation_xyzw"}`: the pose as
//!   published, in `frame_id`; `cloud_frame_id` is the frame of the cloud it was found on.
//! - **Acknowledgement.** The controller answers on [`GraspOutConfig::ack_key`]
//!   (`tograsp/grasp/ack`) with `{"id": "<id>", "status": "accepted" | "rejected", "message": ""}`.
//! - **Retries.** Without an answer within [`GraspOutConfig::ack_timeout`] the bridge publishes
//!   the same pose and detail again, up to [`GraspOutConfig::attempts`] times. Every retry carries
//!   the same `id` and the same attachment sequence number, so a controller that has acted on an
//!   id ignores its repeats. A grasp whose id was already acknowledged is not published again: the
//!   recorded answer is returned. Reusing an id for a different grasp is refused.

use crate::robot::Robot;
use crate::robot_frame::{RobotFrameError, MAX_FRAME_ID};
use crate::ros2::pointcloud2::Header;
use crate::ros2::pose::{encode_pose_stamped, Pose, POSE_STAMPED_HASH, POSE_STAMPED_TYPE};
use crate::ros2::rmw::{
    default_qos_token, endpoint_token, node_token, Attachment, Entity, RmwError, TopicKey,
};
pub use crate::selection::{Ack, AckStatus, SelectedGrasp};
use crate::session::Distro;
use serde::Deserialize;
use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use tograsp_core::grasp::json::{GraspJsonError, GraspRecord};
use zenoh::Wait;

/// Largest acknowledgement accepted, bytes.
pub const MAX_ACK_BYTES: usize = 4096;
/// Ids remembered for deduplication.
pub const REMEMBERED_IDS: usize = 4096;

/// Where grasps go and how long to wait for the controller.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspOutConfig {
    /// ROS domain id.
    pub domain: u32,
    /// The PoseStamped topic.
    pub topic: String,
    /// Key flavour for rmw_zenoh.
    pub distro: Distro,
    /// Key of the JSON detail.
    pub detail_key: String,
    /// Key the controller acknowledges on.
    pub ack_key: String,
    /// Wait for an acknowledgement per attempt, milliseconds.
    #[serde(rename = "ack_timeout_ms", with = "millis")]
    pub ack_timeout: Duration,
    /// Publications per send before giving up (at least 1).
    pub attempts: u32,
    /// ROS node name in the liveliness tokens.
    pub node: String,
}

mod millis {
    use serde::{Deserialize, Deserializer};
    use std::time::Duration;
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Duration, D::Error> {
        Ok(Duration::from_millis(u64::deserialize(d)?))
    }
}

impl Default for GraspOutConfig {
    fn default() -> Self {
        Self {
            domain: 0,
            topic: "/tograsp/grasp".into(),
            distro: Distro::Jazzy,
            detail_key: "tograsp/grasp/detail".into(),
            ack_key: "tograsp/grasp/ack".into(),
            ack_timeout: Duration::from_millis(1000),
            attempts: 3,
            node: "tograsp_bridge".into(),
        }
    }
}

/// How a send ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Delivery {
    /// The controller answered.
    Acknowledged {
        /// Its answer.
        ack: Ack,
        /// Publications this send made (0: already acknowledged before, nothing republished).
        attempts: u32,
    },
    /// No answer after every attempt; the grasp may be sent again with the same id.
    Unanswered {
        /// Publications made.
        attempts: u32,
    },
}

/// Why a grasp was not sent.
#[derive(Debug, thiserror::Error)]
pub enum GraspOutError {
    /// The grasp's values are out of range.
    #[error(transparent)]
    Invalid(#[from] GraspJsonError),
    /// The frame id is empty or too long.
    #[error("frame_id must be 1 to {MAX_FRAME_ID} characters")]
    BadFrame,
    /// The grasp's cloud is in another frame than the robot frame's camera, or the robot's
    /// transforms do not place it in the base frame.
    #[error(transparent)]
    RobotFrame(#[from] RobotFrameError),
    /// The id is empty, too long, or was used for a different grasp.
    #[error("grasp id {0:?} is empty, over 128 characters, or already used for another grasp")]
    BadId(String),
    /// The topic or node name is not a ROS 2 name.
    #[error(transparent)]
    Topic(#[from] RmwError),
    /// Zenoh refused a declaration or a publication.
    #[error("zenoh: {0}")]
    Zenoh(String),
}

/// Counts of what happened.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GraspOutStats {
    /// Pose publications (first attempts and retries).
    pub published: u64,
    /// Acknowledgements matched to a pending grasp.
    pub acks: u64,
    /// Acknowledgements that were not JSON of the contract, too big, or for unknown ids.
    pub bad_acks: u64,
}

struct Sent {
    record: SelectedGrasp,
    sequence: i64,
    ack: Option<Ack>,
}

#[derive(Default)]
struct State {
    sent: HashMap<String, Sent>,
    order: VecDeque<String>,
    stats: GraspOutStats,
}

/// The grasp publisher; dropping it undeclares everything.
pub struct GraspOut {
    cfg: GraspOutConfig,
    pose: zenoh::pubsub::Publisher<'static>,
    detail: zenoh::pubsub::Publisher<'static>,
    _ack: zenoh::pubsub::Subscriber<()>,
    _tokens: Vec<zenoh::liveliness::LivelinessToken>,
    state: Arc<(Mutex<State>, Condvar)>,
    next_sequence: AtomicU64,
    gid: [u8; 16],
    robot: Option<Robot>,
    /// The rmw_zenoh key poses go to.
    pub pose_key: String,
}

fn zerr(e: impl std::fmt::Display) -> GraspOutError {
    GraspOutError::Zenoh(e.to_string())
}

impl GraspOut {
    /// Declare the publishers, the acknowledgement subscriber and the liveliness tokens; with
    /// `robot`, grasps go out in its base frame.
    pub fn start(
        session: &zenoh::Session,
        cfg: &GraspOutConfig,
        robot: Option<Robot>,
    ) -> Result<Self, GraspOutError> {
        let key = TopicKey::new(
            cfg.domain,
            &cfg.topic,
            POSE_STAMPED_TYPE,
            cfg.distro.hash(POSE_STAMPED_HASH),
        )?;
        let pose_key = key.expr();
        let zid = session.zid().to_string();
        let tokens = [
            node_token(cfg.domain, &zid, 0, &cfg.node)?,
            endpoint_token(
                &key,
                &zid,
                0,
                1,
                &cfg.node,
                Entity::Publisher,
                &default_qos_token(10),
            )?,
        ]
        .iter()
        .map(|t| {
            session
                .liveliness()
                .declare_token(t.clone())
                .wait()
                .map_err(zerr)
        })
        .collect::<Result<Vec<_>, _>>()?;
        // Reliable (Zenoh's default) and blocking under congestion: a grasp is never dropped.
        let publisher = |key: String| {
            session
                .declare_publisher(key)
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .wait()
                .map_err(zerr)
        };
        let pose = publisher(pose_key.clone())?;
        let detail = publisher(cfg.detail_key.clone())?;
        let state: Arc<(Mutex<State>, Condvar)> = Arc::default();
        let st = Arc::clone(&state);
        let ack = session
            .declare_subscriber(cfg.ack_key.clone())
            .callback(move |sample| on_ack(&st, &sample.payload().to_bytes()))
            .wait()
            .map_err(zerr)?;
        let gid = crate::session::publisher_gid(session, 1);
        Ok(Self {
            cfg: cfg.clone(),
            pose,
            detail,
            _ack: ack,
            _tokens: tokens,
            state,
            next_sequence: AtomicU64::new(1),
            gid,
            robot,
            pose_key,
        })
    }

    /// Publish `sel` and wait for the controller's answer, retrying with the same id; blocks for
    /// at most `attempts × ack_timeout`.
    pub fn send(&self, sel: &SelectedGrasp) -> Result<Delivery, GraspOutError> {
        let grasp = sel.grasp.to_grasp()?;
        if sel.frame_id.is_empty() || sel.frame_id.len() > MAX_FRAME_ID {
            return Err(GraspOutError::BadFrame);
        }
        let id = sel.grasp.id.clone();
        if id.is_empty() || id.len() > 128 {
            return Err(GraspOutError::BadId(id));
        }
        // The pose as it goes out: in the robot's base frame where there is one, with the
        // camera's pose when it took the grasp's cloud.
        let cloud = Header::at(sel.stamp_ns, &sel.frame_id);
        let (frame_id, grasp) = match &self.robot {
            Some(r) => {
                let placed = r.place(&cloud)?;
                (r.base_frame().to_string(), placed.grasp_in_base(&grasp))
            }
            None => (sel.frame_id.clone(), grasp),
        };
        let sent = GraspRecord::from_grasp(id.clone(), &grasp);
        let (lock, cv) = &*self.state;
        let sequence = {
            let mut s = lock.lock().map_err(zerr)?;
            match s.sent.get(&id) {
                Some(prev) if prev.record != *sel => return Err(GraspOutError::BadId(id)),
                Some(Sent { ack: Some(ack), .. }) => {
                    return Ok(Delivery::Acknowledged {
                        ack: ack.clone(),
                        attempts: 0,
                    })
                }
                Some(prev) => prev.sequence,
                None => {
                    let seq = self.next_sequence.fetch_add(1, Ordering::Relaxed) as i64;
                    remember(&mut s, id.clone(), sel.clone(), seq);
                    seq
                }
            }
        };
        let header = Header::at(sel.stamp_ns, &frame_id);
        let payload = encode_pose_stamped(&header, &Pose::of_grasp(&grasp), false);
        let attempts = self.cfg.attempts.max(1);
        for attempt in 1..=attempts {
            let attachment = Attachment {
                sequence,
                timestamp_ns: now_ns(),
                gid: self.gid,
            };
            self.pose
                .put(payload.clone())
                .attachment(attachment.encode())
                .wait()
                .map_err(zerr)?;
            let detail = serde_json::json!({
                "schema": "tograsp.selected/v1",
                "id": id,
                "sequence": sequence,
                "attempt": attempt,
                "task": sel.grasp.task,
                "score": sel.grasp.score,
                "width": sel.grasp.width,
                "frame_id": frame_id,
                "cloud_frame_id": sel.frame_id,
                "stamp_ns": sel.stamp_ns,
                "position": sent.position,
                "orientation_xyzw": sent.orientation_xyzw,
            });
            self.detail
                .put(detail.to_string())
                .encoding(zenoh::bytes::Encoding::APPLICATION_JSON)
                .wait()
                .map_err(zerr)?;
            let deadline = Instant::now() + self.cfg.ack_timeout;
            let mut s = lock.lock().map_err(zerr)?;
            s.stats.published += 1;
            loop {
                if let Some(ack) = s.sent.get(&id).and_then(|e| e.ack.clone()) {
                    return Ok(Delivery::Acknowledged {
                        ack,
                        attempts: attempt,
                    });
                }
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    break;
                }
                s = cv.wait_timeout(s, left).map_err(zerr)?.0;
            }
        }
        Ok(Delivery::Unanswered { attempts })
    }

    /// What happened so far.
    pub fn stats(&self) -> GraspOutStats {
        self.state.0.lock().map(|s| s.stats).unwrap_or_default()
    }
}

fn remember(s: &mut State, id: String, record: SelectedGrasp, sequence: i64) {
    if s.order.len() >= REMEMBERED_IDS {
        if let Some(old) = s.order.pop_front() {
            s.sent.remove(&old);
        }
    }
    s.order.push_back(id.clone());
    s.sent.insert(
        id,
        Sent {
            record,
            sequence,
            ack: None,
        },
    );
}

fn on_ack(state: &(Mutex<State>, Condvar), bytes: &[u8]) {
    let (lock, cv) = state;
    let Ok(mut s) = lock.lock() else { return };
    let ack = (bytes.len() <= MAX_ACK_BYTES)
        .then(|| serde_json::from_slice::<Ack>(bytes).ok())
        .flatten();
    match ack.and_then(|a| s.sent.get_mut(&a.id).map(|e| (e, a))) {
        Some((entry, ack)) => {
            if entry.ack.is_none() {
                entry.ack = Some(ack);
            }
            s.stats.acks += 1;
            cv.notify_all();
        }
        None => s.stats.bad_acks += 1,
    }
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// A stand-in controller for demos and tests: answers every detail on `cfg.detail_key` with
/// `status`, calling `log` with each detail document. Dropping the subscriber stops it.
pub fn demo_controller(
    session: &zenoh::Session,
    cfg: &GraspOutConfig,
    status: AckStatus,
    log: impl Fn(&serde_json::Value) + Send + Sync + 'static,
) -> Result<zenoh::pubsub::Subscriber<()>, GraspOutError> {
    let answer = session.clone();
    let ack_key = cfg.ack_key.clone();
    session
        .declare_subscriber(cfg.detail_key.clone())
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            let Ok(detail) = serde_json::from_slice::<serde_json::Value>(&bytes) else {
                return;
            };
            let Some(id) = detail["id"].as_str() else {
                return;
            };
            log(&detail);
            let ack = Ack {
                id: id.to_string(),
                status,
                message: "demo controller".into(),
            };
            if let Ok(text) = serde_json::to_string(&ack) {
                let _ = answer.put(ack_key.as_str(), text).wait();
            }
        })
        .wait()
        .map_err(zerr)
}
