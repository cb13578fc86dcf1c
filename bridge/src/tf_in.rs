//! The robot's transforms in from Zenoh: `tf2_msgs/TFMessage` on `/tf` and `/tf_static`, each on
//! its rmw_zenoh key (with the sample attachment rmw_zenoh requires) and on its
//! zenoh-bridge-ros2dds key, into a [`TfBuffer`] that lookups wait on.
//!
//! `/tf_static` is transient_local: its publishers send each fixed transform once, and a
//! subscriber that comes later gets it from the publisher's cache. rmw_zenoh (0.2.2 and later,
//! Jazzy) publishes such topics through zenoh-ext's `AdvancedPublisher` with a cache and
//! publisher detection (and, reliable ones, sample miss detection), so the static keys are
//! subscribed with zenoh-ext's `AdvancedSubscriber`, which asks every such publisher for its
//! cache, those already there when the bridge starts and those that start later, and fetches a
//! sample its heartbeats say was missed: a bridge started after the robot still learns its
//! fixed frames. Older publishers keep their samples in a `PublicationCache` instead, which
//! answers a plain query on the key; the bridge sends one at start. `/tf` is volatile and
//! subscribed plainly.
//!
//! Malformed, oversized or attachment-less samples are counted and dropped; transforms the
//! buffer refuses (NaN values, non-unit quaternions, too many frames) are counted and the rest
//! of their message kept. None stops the feed.

use crate::robot_frame::TfSettings;
use crate::ros2::rmw::{ros2dds_key, Attachment, RmwError, TopicKey};
use crate::ros2::tf::{decode_tf_message, TF_MESSAGE_HASH, TF_MESSAGE_TYPE};
use crate::session::Distro;
use crate::tf_buffer::{TfBuffer, TfError, Transforms};
use nalgebra::Isometry3;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh_ext::{AdvancedSubscriberBuilderExt, HistoryConfig, RecoveryConfig};

/// Largest TFMessage sample decoded, bytes (a robot's whole tree is a few kilobytes).
pub const MAX_TF_MESSAGE_BYTES: usize = 4 << 20;

/// How many cached `/tf_static` messages to ask each publisher for: rmw_zenoh caches its
/// transient_local depth, which is 1 for tf2's static broadcaster.
const STATIC_HISTORY: usize = 16;

/// How long the history queries to `/tf_static` publishers may take.
const STATIC_QUERY_TIMEOUT: Duration = Duration::from_secs(5);

/// What to subscribe to.
#[derive(Debug, Clone)]
pub struct TfConfig {
    /// ROS domain id.
    pub domain: u32,
    /// Key flavour for rmw_zenoh.
    pub distro: Distro,
    /// The moving transforms' topic (`/tf`).
    pub topic: String,
    /// The fixed transforms' topic (`/tf_static`).
    pub static_topic: String,
    /// How much of each moving link's history to keep (tf2's default is 10 s).
    pub cache: Duration,
}

impl Default for TfConfig {
    /// `/tf` and `/tf_static` in domain 0, Jazzy keys, tf2's 10 s of history.
    fn default() -> Self {
        Self {
            domain: 0,
            distro: Distro::Jazzy,
            topic: "/tf".into(),
            static_topic: "/tf_static".into(),
            cache: Duration::from_secs(10),
        }
    }
}

impl TfConfig {
    /// The robot's transforms as `[robot]` names them, in the camera's ROS graph.
    pub fn new(domain: u32, distro: Distro, tf: &TfSettings) -> Self {
        Self {
            domain,
            distro,
            topic: tf.topic.clone(),
            static_topic: tf.static_topic.clone(),
            ..Self::default()
        }
    }
}

/// Counts of what arrived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TfStats {
    /// TFMessages decoded.
    pub messages: u64,
    /// Transforms the buffer took.
    pub transforms: u64,
    /// Transforms the buffer refused (see [`TfError`]).
    pub refused: u64,
    /// Samples that did not decode as TFMessage, or were larger than [`MAX_TF_MESSAGE_BYTES`].
    pub malformed: u64,
    /// Samples on an rmw_zenoh key without a valid attachment (dropped, as rmw_zenoh does).
    pub bad_attachment: u64,
}

impl TfStats {
    /// What was turned away, of every kind: refused transforms, malformed samples and samples
    /// without a valid attachment.
    pub fn rejected(&self) -> u64 {
        self.refused + self.malformed + self.bad_attachment
    }
}

struct State {
    buffer: TfBuffer,
    stats: TfStats,
}

/// A running subscription to the robot's transforms; dropping it undeclares the subscribers.
pub struct TfIn {
    shared: Arc<(Mutex<State>, Condvar)>,
    _live: Vec<zenoh::pubsub::Subscriber<()>>,
    _latched: Vec<zenoh_ext::AdvancedSubscriber<()>>,
    /// The keys subscribed: `/tf`'s rmw_zenoh and ros2dds keys, then `/tf_static`'s.
    pub keys: Vec<String>,
}

/// Why the subscription could not start.
#[derive(Debug, thiserror::Error)]
pub enum TfInError {
    /// A topic is not a ROS 2 name.
    #[error(transparent)]
    Topic(#[from] RmwError),
    /// Zenoh refused a subscriber.
    #[error("zenoh: {0}")]
    Zenoh(String),
}

/// One sample: decoded, checked and put into the buffer.
fn take(shared: &(Mutex<State>, Condvar), sample: &zenoh::sample::Sample, rmw: bool, fixed: bool) {
    let attachment_ok = !rmw
        || sample
            .attachment()
            .is_some_and(|a| Attachment::decode(&a.to_bytes()).is_ok());
    let payload = sample.payload();
    let decoded = (attachment_ok && payload.len() <= MAX_TF_MESSAGE_BYTES)
        .then(|| decode_tf_message(&payload.to_bytes()));
    let (lock, cv) = shared;
    let mut s = lock.lock().unwrap_or_else(|p| p.into_inner());
    match decoded {
        None if !attachment_ok => s.stats.bad_attachment += 1,
        None | Some(Err(_)) => s.stats.malformed += 1,
        Some(Ok(transforms)) => {
            s.stats.messages += 1;
            for t in &transforms {
                match s.buffer.insert(t, fixed) {
                    Ok(()) => s.stats.transforms += 1,
                    Err(_) => s.stats.refused += 1,
                }
            }
            drop(s);
            cv.notify_all();
        }
    }
}

impl TfIn {
    /// Subscribe on `session`.
    pub fn start(session: &zenoh::Session, cfg: &TfConfig) -> Result<Self, TfInError> {
        let shared = Arc::new((
            Mutex::new(State {
                buffer: TfBuffer::new(cfg.cache),
                stats: TfStats::default(),
            }),
            Condvar::new(),
        ));
        let zerr = |e: zenoh::Error| TfInError::Zenoh(e.to_string());
        let keys_of = |topic: &str| -> Result<[String; 2], TfInError> {
            let hash = cfg.distro.hash(TF_MESSAGE_HASH);
            Ok([
                TopicKey::new(cfg.domain, topic, TF_MESSAGE_TYPE, hash)?.expr(),
                ros2dds_key(topic)?,
            ])
        };
        let (live_keys, static_keys) = (keys_of(&cfg.topic)?, keys_of(&cfg.static_topic)?);
        let mut live = Vec::new();
        for (key, rmw) in live_keys.iter().zip([true, false]) {
            let sh = Arc::clone(&shared);
            live.push(
                session
                    .declare_subscriber(key.as_str())
                    .callback(move |sample| take(&sh, &sample, rmw, false))
                    .wait()
                    .map_err(zerr)?,
            );
        }
        let mut latched = Vec::new();
        for (key, rmw) in static_keys.iter().zip([true, false]) {
            let sh = Arc::clone(&shared);
            latched.push(
                session
                    .declare_subscriber(key.as_str())
                    .history(
                        HistoryConfig::default()
                            .detect_late_publishers()
                            .max_samples(STATIC_HISTORY),
                    )
                    .query_timeout(STATIC_QUERY_TIMEOUT)
                    // Reliable publishers' heartbeats say when a sample was missed; it is
                    // then fetched from their cache.
                    .recovery(RecoveryConfig::default().heartbeat())
                    .callback(move |sample| take(&sh, &sample, rmw, true))
                    .wait()
                    .map_err(zerr)?,
            );
        }
        // Publishers of the older kind (a zenoh-ext PublicationCache, as rmw_zenoh before 0.2.2
        // and older zenoh-bridge-ros2dds keep transient_local samples) answer a plain query on
        // the key: ask each once. A sample both kinds return is put in twice, to no effect.
        for (key, rmw) in static_keys.iter().zip([true, false]) {
            let sh = Arc::clone(&shared);
            session
                .get(key.as_str())
                .timeout(STATIC_QUERY_TIMEOUT)
                .callback(move |reply| {
                    if let Ok(sample) = reply.result() {
                        take(&sh, sample, rmw, true);
                    }
                })
                .wait()
                .map_err(zerr)?;
        }
        Ok(Self {
            shared,
            _live: live,
            _latched: latched,
            keys: live_keys.into_iter().chain(static_keys).collect(),
        })
    }

    /// What arrived so far.
    pub fn stats(&self) -> TfStats {
        self.state().stats
    }

    /// How many frames the robot's tree has so far.
    pub fn frames(&self) -> usize {
        self.state().buffer.frames()
    }

    fn state(&self) -> MutexGuard<'_, State> {
        // The callbacks do not panic while holding the lock; if one did, its plain data stays.
        self.shared.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Transforms for TfIn {
    /// The pose of `source` in `target` at `stamp_ns`, trying again as transforms arrive until
    /// it is found or `wait` has passed (then the last refusal).
    fn lookup_within(
        &self,
        target: &str,
        source: &str,
        stamp_ns: i64,
        wait: Duration,
    ) -> Result<Isometry3<f64>, TfError> {
        let deadline = Instant::now() + wait;
        let mut s = self.state();
        loop {
            let found = s.buffer.lookup(target, source, stamp_ns);
            let left = deadline.saturating_duration_since(Instant::now());
            if found.is_ok() || left.is_zero() {
                return found;
            }
            s = match self.shared.1.wait_timeout(s, left) {
                Ok((s, _)) => s,
                Err(p) => p.into_inner().0,
            };
        }
    }
}
