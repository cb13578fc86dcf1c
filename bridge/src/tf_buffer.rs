//! The robot's transform tree as tf2 keeps it: for each child frame, its parent and a few
//! seconds of timed poses (`/tf`) or one pose for good (`/tf_static`), and a lookup of one
//! frame's pose in another at a stamp, composing the links between them and interpolating each
//! between its samples around the stamp (translation linearly, rotation by slerp).
//!
//! It refuses what tf2 refuses: empty frame ids, a frame its own parent, non-finite values, a
//! quaternion whose norm is off by more than 1%, and a lookup outside the times a link holds
//! (tf2's extrapolation error); and links longer than [`MAX_TRANSLATION`]. A stamp of 0 asks for the latest time every link of the chain
//! holds, as in tf2. Hostile input is bounded: at most [`MAX_FRAMES`] frames and
//! [`MAX_SAMPLES`] samples per link, and chains of at most [`MAX_DEPTH`] links.

use crate::robot_frame::unit_quaternion;
use crate::ros2::tf::TransformStamped;
use nalgebra::{Isometry3, Translation3, Vector3};
use std::collections::{HashMap, VecDeque};
use std::time::Duration;

/// Most frames the buffer holds; transforms that would add more are refused.
pub const MAX_FRAMES: usize = 10_000;
/// Most samples one link keeps (the oldest go first): 10 s at 1 kHz.
pub const MAX_SAMPLES: usize = 10_000;
/// Longest chain followed from a frame to its root (a loop in the tree stops here).
pub const MAX_DEPTH: usize = 1_000;
/// Farthest a link may move its child, metres (100 km: whole chains stay finite).
pub const MAX_TRANSLATION: f64 = 1e5;

/// Why a transform was refused or a lookup failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TfError {
    /// A transform tf2 would ignore.
    #[error("transform {parent:?} → {child:?} refused: {reason}")]
    BadTransform {
        /// Its parent frame.
        parent: String,
        /// Its child frame.
        child: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The buffer holds [`MAX_FRAMES`] frames already.
    #[error("the transform tree holds {MAX_FRAMES} frames already; {0:?} refused")]
    TooManyFrames(String),
    /// A frame the buffer has never heard of.
    #[error("frame {0:?} does not exist in the transform tree")]
    NoFrame(String),
    /// Both frames exist but in trees that do not meet.
    #[error("frames {target:?} and {source_frame:?} are not connected in the transform tree")]
    Unconnected {
        /// The frame asked for the pose in.
        target: String,
        /// The frame whose pose was asked for.
        source_frame: String,
    },
    /// A link holds no pose at the stamp (too old, or not yet received).
    #[error("link {parent:?} → {child:?} holds {earliest_ns}..={latest_ns} ns, not {stamp_ns} ns")]
    Extrapolation {
        /// The link's parent.
        parent: String,
        /// The link's child.
        child: String,
        /// The stamp asked for.
        stamp_ns: i64,
        /// The oldest sample held.
        earliest_ns: i64,
        /// The newest sample held.
        latest_ns: i64,
    },
    /// Following parents from a frame did not reach a root within [`MAX_DEPTH`] links.
    #[error("following parents from {0:?} loops (or runs past {MAX_DEPTH} links)")]
    Loop(String),
}

/// One child frame's link to its parent.
#[derive(Debug, Clone)]
struct Link {
    parent: String,
    /// Static: one pose, for any time.
    is_static: bool,
    /// Samples sorted by stamp (ns), the child's pose in the parent.
    samples: VecDeque<(i64, Isometry3<f64>)>,
}

impl Link {
    fn span(&self) -> Option<(i64, i64)> {
        Some((self.samples.front()?.0, self.samples.back()?.0))
    }

    /// The child's pose in the parent at `stamp_ns`.
    fn at(&self, child: &str, stamp_ns: i64) -> Result<Isometry3<f64>, TfError> {
        let extrapolation = |(earliest_ns, latest_ns)| TfError::Extrapolation {
            parent: self.parent.clone(),
            child: child.into(),
            stamp_ns,
            earliest_ns,
            latest_ns,
        };
        let Some(span) = self.span() else {
            return Err(extrapolation((0, 0)));
        };
        if self.is_static {
            return Ok(self.samples[0].1);
        }
        if stamp_ns < span.0 || stamp_ns > span.1 {
            return Err(extrapolation(span));
        }
        // The first sample at or after the stamp, and the one before it.
        let after = self.samples.partition_point(|(t, _)| *t < stamp_ns);
        let (t1, p1) = self.samples[after];
        if t1 == stamp_ns || after == 0 {
            return Ok(p1);
        }
        let (t0, p0) = self.samples[after - 1];
        let s = (stamp_ns - t0) as f64 / (t1 - t0) as f64;
        let translation = p0.translation.vector.lerp(&p1.translation.vector, s);
        // Two rotations half a turn apart have no one shortest path: take the nearer sample.
        let rotation = p0
            .rotation
            .try_slerp(&p1.rotation, s, 1e-9)
            .unwrap_or(if s < 0.5 { p0.rotation } else { p1.rotation });
        Ok(Isometry3::from_parts(
            Translation3::from(translation),
            rotation,
        ))
    }
}

/// The robot's frames and the timed poses between them.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    cache_ns: i64,
    links: HashMap<String, Link>,
    /// Frames that are only ever parents (the roots, e.g. `world` or `panda_link0`).
    roots: std::collections::HashSet<String>,
}

/// tf2's frame ids may carry a leading `/` (ROS 1); they name the same frame without it.
fn frame(id: &str) -> &str {
    id.strip_prefix('/').unwrap_or(id)
}

impl TfBuffer {
    /// A buffer keeping `cache` of each link's history behind its newest sample (tf2's default
    /// is 10 s).
    pub fn new(cache: Duration) -> Self {
        Self {
            cache_ns: i64::try_from(cache.as_nanos()).unwrap_or(i64::MAX),
            links: HashMap::new(),
            roots: Default::default(),
        }
    }

    /// How many frames the buffer knows.
    pub fn frames(&self) -> usize {
        self.links.len() + self.roots.len()
    }

    /// Add one transform (from `/tf_static` when `is_static`); a child given a new parent drops
    /// its old link, as tf2 does.
    pub fn insert(&mut self, t: &TransformStamped, is_static: bool) -> Result<(), TfError> {
        let parent = frame(&t.header.frame_id);
        let child = frame(&t.child_frame_id);
        let bad = |reason| TfError::BadTransform {
            parent: parent.into(),
            child: child.into(),
            reason,
        };
        if parent.is_empty() || child.is_empty() {
            return Err(bad("empty frame id"));
        }
        if parent == child {
            return Err(bad("a frame cannot be its own parent"));
        }
        if !t.transform.position.iter().all(|v| v.is_finite()) {
            return Err(bad("non-finite translation"));
        }
        if Vector3::from(t.transform.position).norm() > MAX_TRANSLATION {
            return Err(bad("translation beyond 100 km"));
        }
        let rotation = unit_quaternion(t.transform.orientation_xyzw)
            .ok_or_else(|| bad("not a unit quaternion"))?;
        let pose = Isometry3::from_parts(
            Translation3::from(Vector3::from(t.transform.position)),
            rotation,
        );
        let new_frames =
            usize::from(!self.links.contains_key(child) && !self.roots.contains(child))
                + usize::from(!self.links.contains_key(parent) && !self.roots.contains(parent));
        if self.frames() + new_frames > MAX_FRAMES {
            return Err(TfError::TooManyFrames(child.into()));
        }
        // A frame that was only a parent is a child now; a parent no link leads up from is a
        // root (a root given a parent later leaves the set above, one reparented away stays).
        self.roots.remove(child);
        if !self.links.contains_key(parent) {
            self.roots.insert(parent.into());
        }
        let cache_ns = self.cache_ns;
        let link = self.links.entry(child.into()).or_insert_with(|| Link {
            parent: parent.into(),
            is_static,
            samples: VecDeque::new(),
        });
        if link.parent != parent || link.is_static != is_static {
            link.parent = parent.into();
            link.is_static = is_static;
            link.samples.clear();
        }
        let stamp = t.header.stamp_ns();
        if link.is_static {
            link.samples.clear();
            link.samples.push_back((stamp, pose));
            return Ok(());
        }
        let at = link.samples.partition_point(|(s, _)| *s < stamp);
        match link.samples.get_mut(at) {
            Some((s, p)) if *s == stamp => *p = pose,
            _ => link.samples.insert(at, (stamp, pose)),
        }
        let newest = link.samples.back().map_or(stamp, |s| s.0);
        while link.samples.len() > MAX_SAMPLES
            || link
                .samples
                .front()
                .is_some_and(|s| newest.saturating_sub(s.0) > cache_ns)
        {
            link.samples.pop_front();
        }
        Ok(())
    }

    /// The frames from `from` up to its root, each with its link (the root has none).
    fn chain<'a>(&'a self, from: &'a str) -> Result<Vec<(&'a str, Option<&'a Link>)>, TfError> {
        if !self.links.contains_key(from) && !self.roots.contains(from) {
            return Err(TfError::NoFrame(from.into()));
        }
        let mut out = vec![];
        let mut at = from;
        while let Some(link) = self.links.get(at) {
            if out.len() >= MAX_DEPTH {
                return Err(TfError::Loop(from.into()));
            }
            out.push((at, Some(link)));
            at = &link.parent;
        }
        out.push((at, None));
        Ok(out)
    }

    /// The pose of frame `source` in frame `target` at `stamp_ns` (ns since the epoch; 0: the
    /// latest time every link between them holds): what turns `source` coordinates into
    /// `target` ones, as tf2's `lookupTransform(target, source, stamp)` gives.
    pub fn lookup(
        &self,
        target: &str,
        source: &str,
        stamp_ns: i64,
    ) -> Result<Isometry3<f64>, TfError> {
        let (target, source) = (frame(target), frame(source));
        let up = self.chain(source)?;
        let down = self.chain(target)?;
        // The nearest frame both chains pass through.
        let Some((i, j)) = up
            .iter()
            .enumerate()
            .find_map(|(i, (f, _))| down.iter().position(|(g, _)| g == f).map(|j| (i, j)))
        else {
            return Err(TfError::Unconnected {
                target: target.into(),
                source_frame: source.into(),
            });
        };
        let stamp = if stamp_ns == 0 {
            // The latest time every moving link between them holds.
            up[..i]
                .iter()
                .chain(&down[..j])
                .filter_map(|(_, l)| *l)
                .filter(|l| !l.is_static)
                .filter_map(|l| l.span().map(|s| s.1))
                .min()
                .unwrap_or(0)
        } else {
            stamp_ns
        };
        // Each chain's root-side frame ← its start: the product of its links, root side first.
        let compose = |part: &[(&str, Option<&Link>)]| -> Result<Isometry3<f64>, TfError> {
            part.iter().try_fold(Isometry3::identity(), |acc, (f, l)| {
                Ok(match l {
                    Some(l) => l.at(f, stamp)? * acc,
                    None => acc,
                })
            })
        };
        let ancestor_from_source = compose(&up[..i])?;
        let ancestor_from_target = compose(&down[..j])?;
        Ok(ancestor_from_target.inverse() * ancestor_from_source)
    }
}

/// What knows the robot's transforms: a [`TfBuffer`] as it is, or the bridge's `/tf` listener
/// ([`crate::tf_in::TfIn`]), which waits for its transforms to arrive.
pub trait Transforms {
    /// The pose of `source` in `target` at `stamp_ns`, as [`TfBuffer::lookup`] gives it; a
    /// listener waits up to `wait` for the transforms it needs (a buffer answers at once).
    fn lookup_within(
        &self,
        target: &str,
        source: &str,
        stamp_ns: i64,
        wait: Duration,
    ) -> Result<Isometry3<f64>, TfError>;
}

impl Transforms for TfBuffer {
    fn lookup_within(
        &self,
        target: &str,
        source: &str,
        stamp_ns: i64,
        _wait: Duration,
    ) -> Result<Isometry3<f64>, TfError> {
        self.lookup(target, source, stamp_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::pointcloud2::Header;
    use nalgebra::UnitQuaternion;

    const S: i64 = 1_000_000_000;
    const T0: i64 = 1_700_000_000 * S;

    fn tf(parent: &str, child: &str, stamp_ns: i64, pose: Isometry3<f64>) -> TransformStamped {
        TransformStamped::of_isometry(Header::at(stamp_ns, parent), child, &pose)
    }

    fn iso(xyz: [f64; 3], axis: Vector3<f64>, deg: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(Vector3::from(xyz)),
            UnitQuaternion::from_scaled_axis(axis * deg.to_radians()),
        )
    }

    fn close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
        (a.translation.vector - b.translation.vector).norm() < 1e-9
            && a.rotation.angle_to(&b.rotation) < 1e-9
    }

    /// A wrist camera: world → panda_link0 (static), link0 → link1 turning about z from 0° at
    /// T0 to 90° at T0 + 1 s while rising 0.1 m, link1 → panda_hand (static), hand → camera
    /// (static, the hand-eye calibration).
    fn arm() -> TfBuffer {
        let mut b = TfBuffer::new(Duration::from_secs(10));
        let z = Vector3::z();
        b.insert(
            &tf("world", "panda_link0", T0, iso([1.0, 0.0, 0.0], z, 0.0)),
            true,
        )
        .unwrap();
        for (t, deg, up) in [(T0, 0.0, 0.3), (T0 + S, 90.0, 0.4)] {
            b.insert(
                &tf("panda_link0", "panda_link1", t, iso([0.0, 0.0, up], z, deg)),
                false,
            )
            .unwrap();
        }
        b.insert(
            &tf(
                "panda_link1",
                "panda_hand",
                T0,
                iso([0.5, 0.0, 0.0], z, 0.0),
            ),
            true,
        )
        .unwrap();
        let cam = iso([0.05, 0.0, 0.04], Vector3::x(), -90.0);
        b.insert(&tf("/panda_hand", "camera_optical", 0, cam), true)
            .unwrap();
        b
    }

    #[test]
    fn a_chain_composes_and_a_moving_link_is_interpolated_between_its_samples() {
        let b = arm();
        assert_eq!(b.frames(), 5);
        let z = Vector3::z();
        let cam = iso([0.05, 0.0, 0.04], Vector3::x(), -90.0);
        let hand = iso([0.5, 0.0, 0.0], z, 0.0);
        // Halfway: 45° about z, 0.35 m up.
        let mid = iso([0.0, 0.0, 0.35], z, 45.0);
        let got = b
            .lookup("panda_link0", "camera_optical", T0 + S / 2)
            .unwrap();
        assert!(close(&got, &(mid * hand * cam)), "{got}");
        // The hand 0.5 m out along link1's x: at 90°, along link0's y.
        let got = b.lookup("panda_link0", "panda_hand", T0 + S).unwrap();
        assert!((got.translation.vector - Vector3::new(0.0, 0.5, 0.4)).norm() < 1e-9);
        // Through the static root link too, and at exact samples.
        let world = b.lookup("world", "camera_optical", T0).unwrap();
        let want = iso([1.0, 0.0, 0.0], z, 0.0) * iso([0.0, 0.0, 0.3], z, 0.0) * hand * cam;
        assert!(close(&world, &want));
        // The other way round is the inverse, and a frame in itself is the identity.
        let back = b.lookup("camera_optical", "world", T0).unwrap();
        assert!(close(&(world * back), &Isometry3::identity()));
        let same = b.lookup("panda_hand", "panda_hand", T0).unwrap();
        assert!(close(&same, &Isometry3::identity()));
        // From a frame part-way up the chain.
        let from_link1 = b.lookup("panda_link1", "camera_optical", T0).unwrap();
        assert!(close(&from_link1, &(hand * cam)));
    }

    #[test]
    fn stamps_outside_a_links_samples_are_refused_and_zero_means_the_latest() {
        let b = arm();
        for stamp in [T0 - 1, T0 + S + 1] {
            let e = b
                .lookup("panda_link0", "camera_optical", stamp)
                .unwrap_err();
            assert!(
                matches!(&e, TfError::Extrapolation { child, earliest_ns, latest_ns, .. }
                    if child == "panda_link1" && *earliest_ns == T0 && *latest_ns == T0 + S),
                "{e}"
            );
        }
        // Static links hold for any time.
        assert!(b.lookup("panda_link1", "camera_optical", 42).is_ok());
        let latest = b.lookup("panda_link0", "panda_hand", 0).unwrap();
        let at_end = b.lookup("panda_link0", "panda_hand", T0 + S).unwrap();
        assert!(close(&latest, &at_end));
    }

    #[test]
    fn history_older_than_the_cache_is_dropped_and_late_samples_slot_in() {
        let mut b = TfBuffer::new(Duration::from_secs(2));
        let z = Vector3::z();
        for k in [0, 1, 3, 2] {
            let pose = iso([k as f64, 0.0, 0.0], z, 0.0);
            b.insert(&tf("base", "link", T0 + k * S, pose), false)
                .unwrap();
        }
        // Newest 3 s, 2 s of history kept: 1, 2 and 3 s; 2 s arrived last and slotted in.
        assert!(b.lookup("base", "link", T0).is_err());
        let got = b.lookup("base", "link", T0 + 5 * S / 2).unwrap();
        assert!((got.translation.x - 2.5).abs() < 1e-9);
        // A repeated stamp replaces its sample.
        b.insert(
            &tf("base", "link", T0 + 3 * S, iso([9.0, 0.0, 0.0], z, 0.0)),
            false,
        )
        .unwrap();
        assert!((b.lookup("base", "link", T0 + 3 * S).unwrap().translation.x - 9.0).abs() < 1e-9);
        // However many arrive, a link keeps at most MAX_SAMPLES.
        let mut b = TfBuffer::new(Duration::from_secs(3600));
        for k in 0..(MAX_SAMPLES as i64 + 50) {
            b.insert(&tf("base", "link", T0 + k, Isometry3::identity()), false)
                .unwrap();
        }
        assert_eq!(b.links["link"].samples.len(), MAX_SAMPLES);
    }

    #[test]
    fn what_tf2_ignores_is_refused_with_the_reason() {
        let mut b = TfBuffer::new(Duration::from_secs(10));
        let good = tf("base", "cam", T0, Isometry3::identity());
        let mut cases = vec![];
        let mut t = good.clone();
        t.header.frame_id.clear();
        cases.push((t, "empty frame id"));
        let mut t = good.clone();
        t.child_frame_id = "/base".into();
        cases.push((t, "a frame cannot be its own parent"));
        let mut t = good.clone();
        t.transform.position[1] = f64::NAN;
        cases.push((t, "non-finite translation"));
        let mut t = good.clone();
        t.transform.position[2] = 2e5;
        cases.push((t, "translation beyond 100 km"));
        for q in [
            [0.0; 4],
            [0.0, 0.0, 0.0, 1.2],
            [f64::INFINITY, 0.0, 0.0, 1.0],
        ] {
            let mut t = good.clone();
            t.transform.orientation_xyzw = q;
            cases.push((t, "not a unit quaternion"));
        }
        for (t, why) in cases {
            assert!(
                matches!(b.insert(&t, false), Err(TfError::BadTransform { reason, .. }) if reason == why),
                "{why}"
            );
        }
        assert_eq!(b.frames(), 0);
        // Unknown and unconnected frames.
        b.insert(&good, false).unwrap();
        b.insert(&tf("table", "mug", T0, Isometry3::identity()), false)
            .unwrap();
        assert_eq!(
            b.lookup("base", "nowhere", T0),
            Err(TfError::NoFrame("nowhere".into()))
        );
        assert!(matches!(
            b.lookup("base", "mug", T0),
            Err(TfError::Unconnected { .. })
        ));
    }

    #[test]
    fn a_loop_a_reparented_frame_and_a_flood_of_frames_are_handled() {
        let mut b = TfBuffer::new(Duration::from_secs(10));
        let one = Isometry3::identity();
        b.insert(&tf("a", "b", T0, one), false).unwrap();
        b.insert(&tf("b", "a", T0, one), false).unwrap();
        assert_eq!(b.lookup("a", "c", T0), Err(TfError::NoFrame("c".into())));
        b.insert(&tf("b", "c", T0, one), false).unwrap();
        b.insert(&tf("x", "y", T0, one), false).unwrap();
        assert!(matches!(b.lookup("x", "c", T0), Err(TfError::Loop(_))));
        // The camera moved from one mount to another: only the new link counts.
        let mut b = TfBuffer::new(Duration::from_secs(10));
        let z = Vector3::z();
        b.insert(&tf("base", "left", T0, iso([0.0, 1.0, 0.0], z, 0.0)), true)
            .unwrap();
        b.insert(
            &tf("base", "right", T0, iso([0.0, -1.0, 0.0], z, 0.0)),
            true,
        )
        .unwrap();
        b.insert(&tf("left", "cam", T0, Isometry3::identity()), true)
            .unwrap();
        b.insert(&tf("right", "cam", T0, Isometry3::identity()), true)
            .unwrap();
        let y = b.lookup("base", "cam", T0).unwrap().translation.y;
        assert!((y + 1.0).abs() < 1e-12, "{y}");
        // A sender inventing frames stops at MAX_FRAMES, and what is there still works.
        let mut refused = 0;
        for k in 0..MAX_FRAMES {
            if b.insert(&tf("base", &format!("junk{k}"), T0, one), true)
                .is_err()
            {
                refused += 1;
            }
        }
        assert_eq!(b.frames(), MAX_FRAMES);
        assert!(refused > 0);
        assert!(b.lookup("base", "cam", T0).is_ok());
    }
}
