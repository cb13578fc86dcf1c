//! The relay's clouds placed on the robot off the relay's own thread, as tf2's message filter
//! places messages: each cloud waits for `/tf` to reach its stamp up to `tf_wait_ms` after it
//! arrived, in a queue of its own, so a slow or silent `/tf` never holds back the clouds the
//! browsers see. A placed cloud's pose is remembered ([`Robot::place`]), so the grasp an operator
//! picks on it later goes out with the pose the camera had then.
//!
//! The queue holds [`QUEUE`] clouds; when it is full the oldest is dropped and counted, as tf2's
//! filter drops its oldest. Changes between placing and failing are logged once each, not per
//! cloud ([`FailureStreak`]), and `serve` says every [`HEALTH_PERIOD`] what came of the period's clouds
//! ([`Following::since`]).

use crate::robot::Robot;
use crate::robot_frame::{CameraPose, Placement, RobotFrameError};
use crate::ros2::pointcloud2::Header;
use crate::streak::FailureStreak;
use crate::tf_in::TfStats;
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How many clouds may wait for their transforms at once.
pub const QUEUE: usize = 64;

/// How often `serve` says how the robot is followed.
pub const HEALTH_PERIOD: Duration = Duration::from_secs(30);

/// How long the placer waits for a transform before it looks whether it was stopped: a
/// `tf_wait_ms` of up to 10 s never holds up `serve`'s shutdown.
pub const POLL: Duration = Duration::from_millis(50);

/// What the placer did with the clouds handed to it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlacementStats {
    /// Clouds placed on the robot (their pose is remembered).
    pub placed: u64,
    /// Clouds refused: another camera's, or no transform to the base frame in time.
    pub unplaced: u64,
    /// Clouds dropped unplaced because the queue was full.
    pub dropped: u64,
}

#[derive(Default)]
struct State {
    pending: VecDeque<(Header, Instant)>,
    stats: PlacementStats,
    closed: bool,
}

type Shared = Arc<(Mutex<State>, Condvar)>;

/// A running placer; dropping it stops it within [`POLL`], the cloud waiting for its transform
/// left unplaced.
pub struct Placer {
    shared: Shared,
    thread: Option<JoinHandle<()>>,
}

fn lock(shared: &(Mutex<State>, Condvar)) -> MutexGuard<'_, State> {
    // Nothing panics while holding the lock; if something did, its plain data stays.
    shared.0.lock().unwrap_or_else(|p| p.into_inner())
}

impl Placer {
    /// Start placing clouds on `robot`, on a thread of its own.
    pub fn start(robot: Robot) -> Self {
        let shared: Shared = Arc::default();
        let sh = Arc::clone(&shared);
        let wait = match robot.frame().camera() {
            CameraPose::Tf(tf) => tf.wait,
            CameraPose::Fixed(_) => Duration::ZERO,
        };
        let thread = std::thread::spawn(move || place_all(&sh, &robot, wait));
        Self {
            shared,
            thread: Some(thread),
        }
    }

    /// Hand over a cloud's header, as it arrives; returns at once.
    pub fn submit(&self, header: Header) {
        let mut s = lock(&self.shared);
        if s.pending.len() >= QUEUE {
            s.pending.pop_front();
            s.stats.dropped += 1;
        }
        s.pending.push_back((header, Instant::now()));
        drop(s);
        self.shared.1.notify_all();
    }

    /// What was placed, refused and dropped so far.
    pub fn stats(&self) -> PlacementStats {
        lock(&self.shared).stats
    }
}

impl Drop for Placer {
    fn drop(&mut self) {
        lock(&self.shared).closed = true;
        self.shared.1.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The placer's loop: the oldest waiting cloud first, each with what is left of its own wait.
fn place_all(shared: &(Mutex<State>, Condvar), robot: &Robot, wait: Duration) {
    let mut streak = FailureStreak::new(
        "relayed clouds are not placed on the robot",
        "relayed clouds are placed on the robot again",
    );
    loop {
        let mut s = lock(shared);
        while s.pending.is_empty() && !s.closed {
            s = shared.1.wait(s).unwrap_or_else(|p| p.into_inner());
        }
        if s.closed {
            return;
        }
        let Some((header, arrived)) = s.pending.pop_front() else {
            continue;
        };
        drop(s);
        let Some(placed) = place_unless_closed(shared, robot, &header, arrived + wait) else {
            return;
        };
        let mut s = lock(shared);
        match placed {
            Ok(_) => {
                s.stats.placed += 1;
                streak.succeeded();
            }
            Err(e) => {
                s.stats.unplaced += 1;
                streak.failed(&e);
            }
        }
    }
}

/// Place `header` by `deadline`, waiting for its transform [`POLL`] at a time; `None` when the
/// placer is closed before it is placed or refused.
fn place_unless_closed(
    shared: &(Mutex<State>, Condvar),
    robot: &Robot,
    header: &Header,
    deadline: Instant,
) -> Option<Result<Placement, RobotFrameError>> {
    loop {
        let slice = (Instant::now() + POLL).min(deadline);
        let placed = robot.place_by(header, Some(slice));
        if lock(shared).closed {
            return None;
        }
        match placed {
            // Only a transform not there yet is worth waiting on; any other refusal is final.
            // A lookup that does not wait itself must not spin: the rest of the slice is slept.
            Err(RobotFrameError::NoTransform { .. }) if slice < deadline => {
                std::thread::sleep(slice.saturating_duration_since(Instant::now()));
            }
            done => return Some(done),
        }
    }
}

/// How the robot is followed at one moment: what the `/tf` listener received (`None`: a fixed
/// camera) and what the placer did with the relayed clouds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Following {
    /// The `/tf` listener's counts.
    pub tf: Option<TfStats>,
    /// The placer's counts.
    pub placement: PlacementStats,
}

/// What a period of following the robot comes to, for the log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Health {
    /// No cloud came and no transform: nothing to say.
    Unchanged,
    /// Every cloud of the period was placed.
    Placing(String),
    /// Some clouds of the period were not placed (or dropped): a warning, saying whether `/tf`
    /// was silent all the while.
    Failing(String),
}

impl Following {
    /// The period from `before` to `self`, in words.
    pub fn since(&self, before: &Following) -> Health {
        if self == before {
            return Health::Unchanged;
        }
        let (now, then) = (self.placement, before.placement);
        let placed = now.placed.saturating_sub(then.placed);
        let unplaced = now.unplaced.saturating_sub(then.unplaced);
        let dropped = now.dropped.saturating_sub(then.dropped);
        let tf = match (self.tf, before.tf) {
            (Some(n), Some(b)) => {
                let messages = n.messages.saturating_sub(b.messages);
                let refused = n.rejected().saturating_sub(b.rejected());
                match (messages, refused) {
                    (0, 0) => "; no /tf or /tf_static message came".to_string(),
                    (m, 0) => format!("; {m} TF messages"),
                    (m, r) => format!("; {m} TF messages, {r} transforms or samples refused"),
                }
            }
            _ => String::new(),
        };
        let counts = format!(
            "relayed clouds: {placed} placed on the robot, {unplaced} not placed, {dropped} \
             dropped waiting{tf}"
        );
        if unplaced + dropped > 0 {
            Health::Failing(counts)
        } else {
            Health::Placing(counts)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(placed: u64, unplaced: u64, dropped: u64, tf: Option<(u64, u64)>) -> Following {
        Following {
            tf: tf.map(|(messages, refused)| TfStats {
                messages,
                refused,
                ..TfStats::default()
            }),
            placement: PlacementStats {
                placed,
                unplaced,
                dropped,
            },
        }
    }

    #[test]
    fn a_period_says_what_came_of_its_clouds_and_whether_tf_was_silent() {
        let start = at(10, 2, 0, Some((100, 1)));
        assert_eq!(start.since(&start), Health::Unchanged);
        assert_eq!(
            at(40, 2, 0, Some((400, 1))).since(&start),
            Health::Placing(
                "relayed clouds: 30 placed on the robot, 0 not placed, 0 dropped waiting; \
                 300 TF messages"
                    .into()
            )
        );
        assert_eq!(
            at(10, 32, 3, Some((100, 1))).since(&start),
            Health::Failing(
                "relayed clouds: 0 placed on the robot, 30 not placed, 3 dropped waiting; \
                 no /tf or /tf_static message came"
                    .into()
            )
        );
        assert_eq!(
            at(12, 3, 0, Some((110, 6))).since(&start),
            Health::Failing(
                "relayed clouds: 2 placed on the robot, 1 not placed, 0 dropped waiting; \
                 10 TF messages, 5 transforms or samples refused"
                    .into()
            )
        );
        // A fixed camera has no listener: only the clouds are counted.
        assert_eq!(
            at(5, 1, 0, None).since(&at(0, 0, 0, None)),
            Health::Failing(
                "relayed clouds: 5 placed on the robot, 1 not placed, 0 dropped waiting".into()
            )
        );
    }
}
