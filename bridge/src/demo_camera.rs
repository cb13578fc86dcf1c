//! A demo camera: publishes a cloud file as `sensor_msgs/PointCloud2` on a topic's rmw_zenoh key
//! (with the attachment) at a fixed rate, so the whole loop runs on one machine without a robot.

use crate::ros2::pointcloud2::{encode, Header, TYPE_HASH, TYPE_NAME};
use crate::ros2::rmw::{Attachment, RmwError, TopicKey};
use crate::session::Distro;
use std::time::{Duration, Instant};
use tograsp_core::PointCloud;
use zenoh::Wait;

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
