//! A demo camera: publishes a cloud file as `sensor_msgs/PointCloud2` on a topic's rmw_zenoh key
//! (with the attachment) at a fixed rate, so the whole loop runs on one machine without a robot.
//! With a [`DemoArm`] the camera rides on a (still) arm's hand, and the arm's transforms go out
//! too, as a robot with a wrist camera sends them: `/tf_static` (the camera's mount) once through
//! zenoh-ext's AdvancedPublisher, as rmw_zenoh sends a reliable transient_local topic, and `/tf`
//! (the hand in the base frame) with each cloud, at its stamp.

use crate::ros2::pointcloud2::{encode, Header, TYPE_HASH, TYPE_NAME};
use crate::ros2::rmw::{Attachment, RmwError, TopicKey};
use crate::ros2::tf::{encode_tf_message, TransformStamped, TF_MESSAGE_HASH, TF_MESSAGE_TYPE};
use crate::session::Distro;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::time::{Duration, Instant};
use tograsp_core::PointCloud;
use zenoh::Wait;
use zenoh_ext::{AdvancedPublisherBuilderExt, CacheConfig, MissDetectionConfig};

/// The arm a demo camera rides on.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoArm {
    /// The arm's base frame (`/tf`'s parent).
    pub base_frame: String,
    /// The hand the camera is mounted on (`/tf`'s child, `/tf_static`'s parent).
    pub hand_frame: String,
    /// The hand's pose in the base frame (it stays there).
    pub hand_in_base: Isometry3<f64>,
    /// The camera's mount: its optical frame's pose in the hand.
    pub camera_in_hand: Isometry3<f64>,
}

impl Default for DemoArm {
    /// A Panda's hand 0.75 m over the base's (0.45, 0, 0), pointing down, with the camera 5 cm
    /// behind its flange: the camera 0.8 m over the table looking straight down, the pose the
    /// README's fixed `[robot]` example gives.
    fn default() -> Self {
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        Self {
            base_frame: "panda_link0".into(),
            hand_frame: "panda_hand".into(),
            hand_in_base: Isometry3::from_parts(Translation3::new(0.45, 0.0, 0.75), down),
            camera_in_hand: Isometry3::translation(0.0, 0.0, -0.05),
        }
    }
}

/// One transform as a TFMessage: `child`'s `pose` in `parent`, stamped `header`'s time.
fn tf_message(header: &Header, parent: &str, child: &str, pose: &Isometry3<f64>) -> Vec<u8> {
    let header = Header::at(header.stamp_ns(), parent);
    encode_tf_message(&[TransformStamped::of_isometry(header, child, pose)], false)
}

/// What to publish.
#[derive(Debug, Clone)]
pub struct DemoCamera {
    /// ROS domain id.
    pub domain: u32,
    /// The PointCloud2 topic.
    pub topic: String,
    /// Key flavour.
    pub distro: Distro,
    /// Frame id written into each header.
    pub frame_id: String,
    /// Clouds per second.
    pub rate_hz: f64,
    /// Clouds to send (`None`: until stopped).
    pub count: Option<u64>,
    /// The arm the camera rides on, whose transforms go out too (`None`: a camera on its own).
    pub arm: Option<DemoArm>,
}

/// Why the camera stopped.
#[derive(Debug, thiserror::Error)]
pub enum DemoCameraError {
    /// The topic is not a ROS 2 name.
    #[error(transparent)]
    Topic(#[from] RmwError),
    /// The rate is not a positive number.
    #[error("rate must be a positive number of clouds per second")]
    Rate,
    /// Zenoh refused the publisher or a publication.
    #[error("zenoh: {0}")]
    Zenoh(String),
}

impl DemoCamera {
    /// Publish `cloud` on `session` until `count` clouds are sent (or forever), calling `sent`
    /// after each.
    pub fn run(
        &self,
        session: &zenoh::Session,
        cloud: &PointCloud,
        mut sent: impl FnMut(u64),
    ) -> Result<(), DemoCameraError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(DemoCameraError::Rate);
        }
        let key = TopicKey::new(
            self.domain,
            &self.topic,
            TYPE_NAME,
            self.distro.hash(TYPE_HASH),
        )?;
        let zerr = |e: zenoh::Error| DemoCameraError::Zenoh(e.to_string());
        let publisher = session.declare_publisher(key.expr()).wait().map_err(zerr)?;
        let gid = crate::session::publisher_gid(session, 3);
        let tf_key = |topic: &str| {
            TopicKey::new(
                self.domain,
                topic,
                TF_MESSAGE_TYPE,
                self.distro.hash(TF_MESSAGE_HASH),
            )
            .map(|k| k.expr())
        };
        // The arm: its mount once on /tf_static (kept in the publisher's cache for late
        // subscribers), and a publisher for its hand on /tf.
        let (tf_gid, mount_gid) = (
            crate::session::publisher_gid(session, 4),
            crate::session::publisher_gid(session, 5),
        );
        let arm = match &self.arm {
            Some(arm) => {
                let latched = session
                    .declare_publisher(tf_key("/tf_static")?)
                    .cache(CacheConfig::default().max_samples(1))
                    .sample_miss_detection(
                        MissDetectionConfig::default().sporadic_heartbeat(Duration::from_secs(1)),
                    )
                    .publisher_detection()
                    .wait()
                    .map_err(zerr)?;
                let stamp = Header::at(0, &self.frame_id);
                latched
                    .put(tf_message(
                        &stamp,
                        &arm.hand_frame,
                        &self.frame_id,
                        &arm.camera_in_hand,
                    ))
                    .attachment(
                        Attachment {
                            sequence: 1,
                            timestamp_ns: 0,
                            gid: mount_gid,
                        }
                        .encode(),
                    )
                    .wait()
                    .map_err(zerr)?;
                let hand = session
                    .declare_publisher(tf_key("/tf")?)
                    .wait()
                    .map_err(zerr)?;
                Some((arm, latched, hand))
            }
            None => None,
        };
        let period = Duration::from_secs_f64(1.0 / self.rate_hz);
        let start = Instant::now();
        let mut n = 0u64;
        while self.count.is_none_or(|c| n < c) {
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default();
            let header = Header {
                sec: now.as_secs() as i32,
                nanosec: now.subsec_nanos(),
                frame_id: self.frame_id.clone(),
            };
            let attachment = Attachment {
                sequence: n as i64 + 1,
                timestamp_ns: now.as_nanos() as i64,
                gid,
            };
            // The hand where it is at the cloud's stamp, sent before the cloud.
            if let Some((arm, _, hand)) = &arm {
                let pose = tf_message(&header, &arm.base_frame, &arm.hand_frame, &arm.hand_in_base);
                hand.put(pose)
                    .attachment(
                        Attachment {
                            gid: tf_gid,
                            ..attachment
                        }
                        .encode(),
                    )
                    .wait()
                    .map_err(zerr)?;
            }
            publisher
                .put(encode(cloud, &header, false))
                .attachment(attachment.encode())
                .wait()
                .map_err(zerr)?;
            n += 1;
            sent(n);
            let next = start + period.mul_f64(n as f64);
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
        Ok(())
    }
}
