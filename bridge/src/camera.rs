//! Camera clouds in from Zenoh: a subscriber on a camera topic's rmw_zenoh key (with the sample
//! attachment rmw_zenoh requires) and on its zenoh-bridge-ros2dds key, decoding PointCloud2 and
//! keeping only the newest cloud (latest-only: a slow consumer never builds a queue). Malformed,
//! oversized or attachment-less samples are counted by kind and dropped; none stops the feed.

use crate::ros2::pointcloud2::{decode, DecodeLimits, DecodedCloud, TYPE_HASH, TYPE_NAME};
use crate::ros2::rmw::{ros2dds_key, Attachment, RmwError, TopicKey};
use crate::session::Distro;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;
use zenoh::Wait;

/// What to subscribe to.
#[derive(Debug, Clone)]
pub struct CameraConfig {
    /// ROS domain id.
    pub domain: u32,
    /// The PointCloud2 topic.
    pub topic: String,
    /// Key flavour for rmw_zenoh.
    pub distro: Distro,
    /// Decoder limits.
    pub limits: DecodeLimits,
}

/// The newest cloud and where it came from.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The decoded cloud (header, points, layout).
    pub cloud: DecodedCloud,
    /// Which key it arrived on.
    pub key: String,
    /// The rmw_zenoh attachment (none on zenoh-bridge-ros2dds keys).
    pub attachment: Option<Attachment>,
}

/// Counts of what arrived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CameraStats {
    /// Clouds decoded.
    pub received: u64,
    /// Samples on the rmw_zenoh key without a valid attachment (dropped, as rmw_zenoh does).
    pub bad_attachment: u64,
    /// Samples that did not decode as PointCloud2.
    pub malformed: u64,
    /// Clouds replaced by a newer one before anyone took them.
    pub superseded: u64,
}

#[derive(Default)]
struct Shared {
    latest: Option<Frame>,
    stats: CameraStats,
}

/// A running camera subscription; dropping it undeclares the subscribers.
pub struct CameraIn {
    shared: Arc<(Mutex<Shared>, Condvar)>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    /// The rmw_zenoh key subscribed.
    pub rmw_key: String,
    /// The zenoh-bridge-ros2dds key subscribed.
    pub dds_key: String,
}

/// Why the subscription could not start.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    /// The topic is not a ROS 2 name.
    #[error(transparent)]
    Topic(#[from] RmwError),
    /// Zenoh refused the subscriber.
    #[error("zenoh: {0}")]
    Zenoh(String),
}

impl CameraIn {
    /// Subscribe on `session`.
    pub fn start(session: &zenoh::Session, cfg: &CameraConfig) -> Result<Self, CameraError> {
        let rmw_key = TopicKey::new(
            cfg.domain,
            &cfg.topic,
            TYPE_NAME,
            cfg.distro.hash(TYPE_HASH),
        )?
        .expr();
        let dds_key = ros2dds_key(&cfg.topic)?;
        let shared: Arc<(Mutex<Shared>, Condvar)> = Arc::default();
        let mut subscribers = Vec::new();
        for (key, needs_attachment) in [(rmw_key.clone(), true), (dds_key.clone(), false)] {
            let sh = Arc::clone(&shared);
            let limits = cfg.limits;
            let k = key.clone();
            let sub = session
                .declare_subscriber(key.as_str())
                .callback(move |sample| {
                    let attachment = sample
                        .attachment()
                        .and_then(|a| Attachment::decode(&a.to_bytes()).ok());
                    let decoded = if needs_attachment && attachment.is_none() {
                        None
                    } else {
                        Some(decode(&sample.payload().to_bytes(), &limits))
                    };
                    let (lock, cv) = &*sh;
                    let Ok(mut s) = lock.lock() else { return };
                    let fresh = matches!(decoded, Some(Ok(_)));
                    match decoded {
                        None => s.stats.bad_attachment += 1,
                        Some(Err(_)) => s.stats.malformed += 1,
                        Some(Ok(cloud)) => {
                            s.stats.received += 1;
                            if s.latest.is_some() {
                                s.stats.superseded += 1;
                            }
                            s.latest = Some(Frame {
                                cloud,
                                key: k.clone(),
                                attachment,
                            });
                        }
                    }
                    drop(s);
                    if fresh {
                        cv.notify_all();
                    }
                })
                .wait()
                .map_err(|e| CameraError::Zenoh(e.to_string()))?;
            subscribers.push(sub);
        }
        Ok(Self {
            shared,
            _subscribers: subscribers,
            rmw_key,
            dds_key,
        })
    }

    /// Take the newest cloud, if one arrived since the last take.
    pub fn take_latest(&self) -> Option<Frame> {
        self.shared.0.lock().ok()?.latest.take()
    }

    /// Take the newest cloud, waiting up to `timeout` for one to arrive.
    pub fn wait_latest(&self, timeout: Duration) -> Option<Frame> {
        let (lock, cv) = &*self.shared;
        let guard = lock.lock().ok()?;
        let (mut s, _) = cv
            .wait_timeout_while(guard, timeout, |s| s.latest.is_none())
            .ok()?;
        s.latest.take()
    }

    /// What arrived so far.
    pub fn stats(&self) -> CameraStats {
        self.shared.0.lock().map(|s| s.stats).unwrap_or_default()
    }
}
