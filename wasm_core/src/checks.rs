//! The geometric checks on a candidate grasp against the cloud: how many points it holds between
//! its pads, whether its hand or fingers would sit in the object ([`fit`]), and the depth search
//! that moves a candidate the checks would drop along its approach axis to a depth they keep
//! ([`settle_depth`]).
//!
//! Each check looks only at the points within the gripper's reach ([`panda::within_reach_along`]).
//! The batch forms ([`fits`], [`settle_depths`]) check many poses on one cloud through a
//! [`ReachIndex`], which, on a cloud wider than the gripper's reach (a table top, a bin), hands
//! each pose only the points near it, so that a scene costs about what the object in it would.
//!
//! The `_among` forms ([`fit_among`], [`fits_among`], [`settle_depths_among`]) also take the
//! obstacles around the object: the rest of a scene the object was isolated from
//! ([`crate::preprocess::isolate`](mod@crate::preprocess::isolate)), a table top, a wall, the objects beside it. A grasp must
//! hold the object's points, and its hand and fingers must clear both.

use crate::cloud::bounds_of;
use crate::grasp::panda;
use crate::preprocess::KdTree;
use nalgebra::{Isometry3, Point3};

/// Points a grasp must hold between its pads to be kept.
pub const MIN_HELD_POINTS: usize = 3;

/// Cloud points a grasp may have inside its hand or fingers (sensor noise) and still be kept.
pub const MAX_COLLISION_POINTS: usize = 2;

/// Points of `cloud` inside the gripper's hand or fingers at `pose` and opening `width`.
pub fn collisions(cloud: &[[f32; 3]], pose: &nalgebra::Isometry3<f32>, width: f32) -> usize {
    collisions_of(in_frame(cloud, pose), width)
}

/// The points of `cloud` (same frame as `pose`) between the pads of the fully open gripper, and
/// the finger opening they call for: their x-extent plus 1 cm, within the gripper's range (the
/// full opening when none is there).
pub fn held(cloud: &[[f32; 3]], pose: &nalgebra::Isometry3<f32>) -> (usize, f32) {
    held_of(in_frame(cloud, pose))
}

/// `cloud`'s points in `pose`'s gripper frame.
pub(crate) fn in_frame<'a>(
    cloud: impl IntoIterator<Item = &'a [f32; 3]> + 'a,
    pose: &Isometry3<f32>,
) -> impl Iterator<Item = [f32; 3]> + 'a {
    let inv = pose.inverse();
    cloud.into_iter().map(move |p| {
        let q = inv * Point3::from(*p);
        [q.x, q.y, q.z]
    })
}

/// [`collisions`] of points already in the gripper frame.
fn collisions_of(local: impl Iterator<Item = [f32; 3]>, width: f32) -> usize {
    local.filter(|q| panda::in_gripper_body(q, width)).count()
}

/// [`held`] of points already in the gripper frame.
fn held_of(local: impl Iterator<Item = [f32; 3]>) -> (usize, f32) {
    let (n, extent) = local
        .filter(|q| panda::in_closing_region(q, panda::MAX_WIDTH))
        .fold((0, None::<f32>), |(n, m), q| {
            (n + 1, Some(m.map_or(q[0].abs(), |m| m.max(q[0].abs()))))
        });
    let width = match extent {
        Some(m) => (2.0 * m + 0.01).min(panda::MAX_WIDTH),
        None => panda::MAX_WIDTH,
    };
    (n, width)
}

/// What the geometric checks make of one candidate grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fit {
    /// Fewer than [`MIN_HELD_POINTS`] points between the pads: it closes on nothing.
    Empty,
    /// More than [`MAX_COLLISION_POINTS`] points inside the hand or fingers.
    Colliding,
    /// Kept, with the finger opening the points held call for.
    Kept {
        /// The opening (metres), as [`held`] sets it.
        width: f32,
    },
}

impl Fit {
    /// Whether the grasp passed the checks ([`Fit::Kept`]).
    pub fn is_kept(&self) -> bool {
        matches!(self, Fit::Kept { .. })
    }
}

/// The geometric checks on one candidate `pose` against `cloud` (same frame): see [`Fit`]. One
/// pass over the cloud: only the points within the gripper's reach
/// ([`panda::within_reach`]) are kept for the two checks, and the collision count stops once
/// it is over [`MAX_COLLISION_POINTS`].
pub fn fit(cloud: &[[f32; 3]], pose: &Isometry3<f32>) -> Fit {
    fit_among(cloud, &[], pose)
}

/// [`fit`] of `pose` on `object` among `obstacles` (same frame): it must hold `object`'s points,
/// and more than [`MAX_COLLISION_POINTS`] of both clouds' points inside its hand or fingers make
/// it [`Fit::Colliding`].
pub fn fit_among(object: &[[f32; 3]], obstacles: &[[f32; 3]], pose: &Isometry3<f32>) -> Fit {
    DepthProbe::new(&CheckIndex::scan(object, obstacles, 0.0), pose).fit_at(0.0)
}

/// [`fit`] of each of `poses` on `cloud`, the same verdicts, with the cloud indexed once for all
/// of them ([`ReachIndex`]).
pub fn fits(cloud: &[[f32; 3]], poses: &[Isometry3<f32>]) -> Vec<Fit> {
    fits_among(cloud, &[], poses)
}

/// [`fit_among`] of each of `poses`, both clouds indexed once for all of them.
pub fn fits_among(
    object: &[[f32; 3]],
    obstacles: &[[f32; 3]],
    poses: &[Isometry3<f32>],
) -> Vec<Fit> {
    let index = CheckIndex::new(object, obstacles, 0.0);
    poses
        .iter()
        .map(|pose| DepthProbe::new(&index, pose).fit_at(0.0))
        .collect()
}

/// Step (metres) of the depth search ([`settle_depth`]).
pub const DEPTH_STEP: f32 = 0.002;

/// The depth search's default reach (metres): [`crate::pipeline::DetectOptions::depth_search`].
pub const DEPTH_SEARCH: f32 = 0.02;

/// The depth search's longest reach (metres): [`settle_depth`] searches no further, whatever it
/// is asked. The fingers are 46 mm long; a grasp moved further than this is another grasp.
pub const MAX_DEPTH_SEARCH: f32 = 0.05;

/// A depth search's reach outside 0..=[`MAX_DEPTH_SEARCH`] (or NaN), as a user gave it in
/// millimetres.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("must be 0..={max} mm, not {0}", max = MAX_DEPTH_SEARCH * 1000.0)]
pub struct DepthSearchError(pub f32);

/// The depth search's reach in metres from a user's millimetres, checked for every caller that
/// takes one from a user (the API's requests and the commands' `--depth-search-mm`).
pub fn depth_search_from_mm(mm: f32) -> Result<f32, DepthSearchError> {
    let reach = mm / 1000.0;
    if (0.0..=MAX_DEPTH_SEARCH).contains(&reach) {
        Ok(reach)
    } else {
        Err(DepthSearchError(mm))
    }
}

/// `pose` moved along its approach axis (+z of the gripper frame) by `advance` metres: forward
/// (deeper into the object) when positive, back when negative.
pub fn advanced(pose: &Isometry3<f32>, advance: f32) -> Isometry3<f32> {
    pose * nalgebra::Translation3::new(0.0, 0.0, advance)
}

/// The depth search: `pose` moved along its approach axis to the nearest depth, within `reach`
/// metres either way in [`DEPTH_STEP`]s, at which [`fit`] on `cloud` keeps it, and the move
/// (metres, as [`advanced`] takes it); at a tie, backing off wins over going deeper. A generator
/// gets a grasp's orientation and place right more often than its depth: a proposal whose hand
/// would sit in the rim, or whose fingertips stop short of it, becomes a grasp the robot can make
/// by approaching a little less or a little more along the same line. `None` when no depth in
/// reach passes (the pose is then wrong in more than its depth), and `Some((pose, 0.0))` when
/// the pose passes as it is. A `reach` over [`MAX_DEPTH_SEARCH`] searches that far; a NaN or
/// negative one, not at all.
pub fn settle_depth(
    cloud: &[[f32; 3]],
    pose: &Isometry3<f32>,
    reach: f32,
) -> Option<(Isometry3<f32>, f32)> {
    search_depth(&CheckIndex::scan(cloud, &[], searched_reach(reach)), pose)
        .0
        .map(|advance| (advanced(pose, advance), advance))
}

/// The reach a depth search asked for `reach` searches: `reach` cut to
/// 0..=[`MAX_DEPTH_SEARCH`], and 0 (no search) for NaN.
fn searched_reach(reach: f32) -> f32 {
    if reach.is_nan() {
        0.0
    } else {
        reach.clamp(0.0, MAX_DEPTH_SEARCH)
    }
}

/// The depth search on one pose over the index's reach ([`ReachIndex::slack`], already cut by
/// [`searched_reach`]): the move [`settle_depth`] makes (`None` when no depth in reach passes), and
/// what [`fit`] makes of the pose after it, or at its own depth when nothing in reach passes. The
/// verdict at depth 0 is [`fit`]'s own: the same points, the same checks.
fn search_depth(index: &CheckIndex, pose: &Isometry3<f32>) -> (Option<f32>, Fit) {
    let reach = index.object.slack;
    let probe = DepthProbe::new(index, pose);
    let as_proposed = probe.fit_at(0.0);
    if as_proposed.is_kept() {
        return (Some(0.0), as_proposed);
    }
    let steps = (reach / DEPTH_STEP + 1e-3).floor() as i32;
    // Back 1 step, forward 1 step, back 2, forward 2, …
    (1..=steps)
        .flat_map(|k| [-k, k])
        .map(|k| k as f32 * DEPTH_STEP)
        .find_map(|advance| {
            let verdict = probe.fit_at(advance);
            verdict.is_kept().then_some((Some(advance), verdict))
        })
        .unwrap_or((None, as_proposed))
}

/// The points one pose's checks can see at any depth the search tries, in its gripper frame.
/// For a search over depths they are sorted along the approach axis, so that each depth looks
/// only at the points level with the parts that can hold or hit them; for one depth they are
/// scanned as they are (sorting would cost more than it saves).
struct DepthProbe {
    /// The object's points within reach of the gripper moved up to the search's reach either
    /// way ([`panda::within_reach_along`]).
    near: Vec<[f32; 3]>,
    /// The obstacles' points within the same reach.
    blocking: Vec<[f32; 3]>,
    /// Whether `near` and `blocking` are sorted by z.
    sorted: bool,
}

impl DepthProbe {
    /// The probe of `pose` over `index`'s clouds, for depths up to its slack.
    fn new(index: &CheckIndex, pose: &Isometry3<f32>) -> Self {
        let mut near = index.object.in_reach(pose);
        let mut blocking = index.obstacles.in_reach(pose);
        let sorted = index.object.slack > 0.0;
        if sorted {
            near.sort_unstable_by(|a, b| a[2].total_cmp(&b[2]));
            blocking.sort_unstable_by(|a, b| a[2].total_cmp(&b[2]));
        }
        Self {
            near,
            blocking,
            sorted,
        }
    }

    /// The points of `points` (`near` or `blocking`) whose z, less `advance`, lies in
    /// `lo..=hi`, or some more (every point, unsorted): moving the gripper forward by `advance`
    /// moves the points back by as much in its frame. The shifted z is monotone in z, so these
    /// are one run of the sorted points. The checks test z themselves, so the extra points
    /// change nothing.
    fn level<'p>(&self, points: &'p [[f32; 3]], advance: f32, lo: f32, hi: f32) -> &'p [[f32; 3]] {
        if !self.sorted {
            return points;
        }
        let start = points.partition_point(|q| q[2] - advance < lo);
        let end = points.partition_point(|q| q[2] - advance <= hi);
        &points[start..end.max(start)]
    }

    /// [`fit`] of the pose moved forward by `advance`. Only the points level with the closing
    /// region can be held and only those level with the hand or the fingers can collide, and
    /// those lie within reach wherever they are, so the verdict is [`fit`]'s exactly.
    fn fit_at(&self, advance: f32) -> Fit {
        let moved = |q: &[f32; 3]| [q[0], q[1], q[2] - advance];
        let between = self.level(&self.near, advance, panda::HAND_TOP_Z, panda::FINGER_TIP_Z);
        let (n, width) = held_of(between.iter().map(moved));
        if n < MIN_HELD_POINTS {
            return Fit::Empty;
        }
        let (lo, hi) = panda::HAND_BOX;
        let (lo, hi) = (lo[2].min(panda::HAND_TOP_Z), hi[2].max(panda::FINGER_TIP_Z));
        let inside = self
            .level(&self.near, advance, lo, hi)
            .iter()
            .chain(self.level(&self.blocking, advance, lo, hi))
            .map(moved)
            .filter(|q| panda::in_gripper_body(q, width))
            .take(MAX_COLLISION_POINTS + 1)
            .count();
        if inside > MAX_COLLISION_POINTS {
            Fit::Colliding
        } else {
            Fit::Kept { width }
        }
    }
}

/// [`settle_depth`] of each of `poses` on `cloud`, in place, and what [`fit`] makes of each
/// afterwards (the ranking's verdicts, so that no candidate is checked twice). The poses no depth
/// in reach saves are left as they are, with the verdict at their own depth; a `reach` of 0 (or
/// less, or NaN) moves none and is [`fit`] of each. The cloud is indexed once for all the poses
/// ([`ReachIndex`]).
pub fn settle_depths(cloud: &[[f32; 3]], poses: &mut [Isometry3<f32>], reach: f32) -> Vec<Fit> {
    settle_depths_among(cloud, &[], poses, reach)
}

/// [`settle_depths`] on `object` among `obstacles` ([`fit_among`]'s checks at every depth).
pub fn settle_depths_among(
    object: &[[f32; 3]],
    obstacles: &[[f32; 3]],
    poses: &mut [Isometry3<f32>],
    reach: f32,
) -> Vec<Fit> {
    let index = CheckIndex::new(object, obstacles, searched_reach(reach));
    poses
        .iter_mut()
        .map(|pose| {
            let (advance, verdict) = search_depth(&index, pose);
            if let Some(advance) = advance {
                *pose = advanced(pose, advance);
            }
            verdict
        })
        .collect()
}

/// The fewest points a [`ReachIndex`] builds a tree for. On the real captures of 565 and 3,255
/// points on the checks' grid (a knife among clutter, a wide object), the tree's walk cost as
/// much as a scan or more; on a table top of 43,529 it saves most of the scan.
pub const MIN_INDEXED_POINTS: usize = 4096;

/// A cloud's points, indexed for the checks of many poses. A pose's checks see only the points
/// in its gripper's reach box ([`panda::reach_box`]); the index hands each pose the points
/// within that box's bounding sphere, from a k-d tree, instead of every point of the cloud. Only
/// a cloud wider than the sphere and of at least [`MIN_INDEXED_POINTS`] gets the tree: on an
/// object-sized cloud the sphere holds it all wherever a candidate sits, and on a sparse one a
/// scan is as quick as the tree's walk (`cargo bench -p tograsp-core --bench checks`), so each
/// pose scans every point, as without an index. Either way a pose gets the same points
/// ([`ReachIndex::in_reach`]), so the verdicts are the same.
pub struct ReachIndex<'a> {
    points: &'a [[f32; 3]],
    /// How far (metres) the gripper may move along its approach axis: the depth search's reach.
    slack: f32,
    /// The middle of the reach box, gripper frame.
    centre: Point3<f32>,
    /// The radius of the sphere about `centre` that holds the reach box, with a millimetre over
    /// for rounding.
    radius: f32,
    /// The tree over `points`, when the cloud is wider than the sphere.
    tree: Option<KdTree<'a>>,
}

impl<'a> ReachIndex<'a> {
    /// The index of `points` for poses moved up to `slack` metres either way along their
    /// approach axis (0 for [`fit`]): a tree when there are at least [`MIN_INDEXED_POINTS`],
    /// every one finite, and their bounding box is wider than the reach sphere; a plain scan
    /// otherwise.
    pub fn new(points: &'a [[f32; 3]], slack: f32) -> Self {
        let mut index = Self::scan(points, slack);
        if points.len() >= MIN_INDEXED_POINTS && wider_than(points, index.radius) {
            index.tree = Some(KdTree::new(points));
        }
        index
    }

    /// The index that scans every point for every pose (no tree): for one pose, where building
    /// a tree would cost more than it saves.
    fn scan(points: &'a [[f32; 3]], slack: f32) -> Self {
        let (lo, hi) = panda::reach_box(slack);
        let centre = Point3::from([0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])));
        let half = nalgebra::Vector3::from([0, 1, 2].map(|k| 0.5 * (hi[k] - lo[k])));
        Self {
            points,
            slack,
            centre,
            radius: half.norm() + 1e-3,
            tree: None,
        }
    }

    /// Whether this index looks points up in a tree (the cloud is wider than the gripper's
    /// reach) rather than scanning them all.
    pub fn is_tree(&self) -> bool {
        self.tree.is_some()
    }

    /// The cloud's points in `pose`'s gripper frame that lie within its reach, moved up to the
    /// index's slack either way ([`panda::within_reach_along`]), in no particular order.
    pub fn in_reach(&self, pose: &Isometry3<f32>) -> Vec<[f32; 3]> {
        let keep = |q: &[f32; 3]| panda::within_reach_along(q, self.slack);
        match &self.tree {
            None => in_frame(self.points, pose).filter(keep).collect(),
            Some(tree) => {
                let c = pose * self.centre;
                let mut near = Vec::new();
                tree.within(&[c.x, c.y, c.z], self.radius, &mut near);
                in_frame(near.iter().map(|&i| &self.points[i]), pose)
                    .filter(keep)
                    .collect()
            }
        }
    }
}

/// The object's and the obstacles' [`ReachIndex`]es, for the same slack.
struct CheckIndex<'a> {
    object: ReachIndex<'a>,
    obstacles: ReachIndex<'a>,
}

impl<'a> CheckIndex<'a> {
    /// Both clouds indexed ([`ReachIndex::new`]).
    fn new(object: &'a [[f32; 3]], obstacles: &'a [[f32; 3]], slack: f32) -> Self {
        Self {
            object: ReachIndex::new(object, slack),
            obstacles: ReachIndex::new(obstacles, slack),
        }
    }

    /// Both clouds scanned ([`ReachIndex::scan`]).
    fn scan(object: &'a [[f32; 3]], obstacles: &'a [[f32; 3]], slack: f32) -> Self {
        Self {
            object: ReachIndex::scan(object, slack),
            obstacles: ReachIndex::scan(obstacles, slack),
        }
    }
}

/// Whether `points` are all finite and their bounding box's half-diagonal is longer than
/// `radius`, so that a sphere of that radius leaves some of them out wherever it sits.
fn wider_than(points: &[[f32; 3]], radius: f32) -> bool {
    if !points.iter().flatten().all(|v| v.is_finite()) {
        return false;
    }
    bounds_of(points).is_some_and(|(lo, hi)| {
        let half2: f32 = (0..3).map(|k| (0.5 * (hi[k] - lo[k])).powi(2)).sum();
        half2 > radius * radius
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 cm bar of points, x ∈ [−0.02, 0.02], at the middle of the pads of an identity grasp.
    fn bar_between_the_pads() -> Vec<[f32; 3]> {
        (0..41)
            .map(|i| [-0.02 + 0.001 * i as f32, 0.0, 0.09])
            .collect()
    }

    #[test]
    fn held_points_and_opening_measure_the_object_between_the_pads() {
        let pts = bar_between_the_pads();
        let (n, w) = held(&pts, &nalgebra::Isometry3::identity());
        assert_eq!(n, 41);
        assert!((w - 0.05).abs() < 1e-3, "{w}");
        assert_eq!(
            held(&[], &nalgebra::Isometry3::identity()),
            (0, panda::MAX_WIDTH)
        );
    }

    #[test]
    fn the_geometric_checks_tell_empty_colliding_and_kept_grasps_apart() {
        let id = nalgebra::Isometry3::identity();
        // A 4 cm bar between the pads is kept, with the opening it calls for.
        let bar = bar_between_the_pads();
        match fit(&bar, &id) {
            Fit::Kept { width } => assert!((width - 0.05).abs() < 1e-3, "{width}"),
            other => panic!("the bar: {other:?}"),
        }
        // Nothing between the pads: empty, whatever else is near.
        let far: Vec<[f32; 3]> = bar.iter().map(|p| [p[0], p[1] + 0.5, p[2]]).collect();
        assert_eq!(fit(&far, &id), Fit::Empty);
        assert_eq!(fit(&[], &id), Fit::Empty);
        // The bar held, and a slab through the hand: colliding.
        let slab: Vec<[f32; 3]> = (0..10)
            .map(|i| [-0.01 + 0.002 * i as f32, 0.0, 0.03])
            .collect();
        assert!(
            slab.iter().all(|p| panda::in_gripper_body(p, 0.05)),
            "the slab must lie in the hand"
        );
        let mut through = bar;
        through.extend(slab.iter().copied());
        assert_eq!(fit(&through, &id), Fit::Colliding);
        // The slab as an obstacle beside the object: the bar is held and the hand hits the slab.
        let bar = bar_between_the_pads();
        assert_eq!(fit_among(&bar, &slab, &id), Fit::Colliding);
        assert!(fit_among(&bar, &[], &id).is_kept());
        // An obstacle between the pads is not held: with no object there, the grasp is empty.
        assert_eq!(fit_among(&[], &bar, &id), Fit::Empty);
        assert_eq!(fits_among(&bar, &slab, &[id, id]), vec![Fit::Colliding; 2]);
    }

    #[test]
    fn the_checks_on_the_points_within_reach_match_the_checks_on_the_whole_cloud() {
        let mut r = crate::rng::SplitMix64::new(9);
        // A 20 cm blob and grasps all over it: held, colliding and empty ones.
        let cloud: Vec<[f32; 3]> = (0..3000)
            .map(|_| [0.06, 0.04, 0.05].map(|s| s * r.normal() as f32))
            .collect();
        let mut seen = [0; 3];
        for _ in 0..300 {
            let t = [0.15, 0.15, 0.15].map(|s| s * r.uniform(-1.0, 1.0) as f32);
            let axis = [1.0; 3].map(|_| r.normal() as f32);
            let pose = Isometry3::new(t.into(), nalgebra::Vector3::from(axis) * 2.0);
            let (n, width) = held(&cloud, &pose);
            let want = if n < MIN_HELD_POINTS {
                Fit::Empty
            } else if collisions(&cloud, &pose, width) > MAX_COLLISION_POINTS {
                Fit::Colliding
            } else {
                Fit::Kept { width }
            };
            let got = fit(&cloud, &pose);
            assert_eq!(got, want, "{pose}");
            seen[match got {
                Fit::Empty => 0,
                Fit::Colliding => 1,
                Fit::Kept { .. } => 2,
            }] += 1;
        }
        assert!(seen.iter().all(|&k| k > 0), "every outcome met: {seen:?}");
    }

    /// A wall 4 mm thick (the demo mug's), x ∈ [−2, 2] mm, spanning y and z, seen as points on
    /// both faces: what a rim or a mug's side looks like to a grasp that closes across it.
    fn wall(z_top: f32) -> Vec<[f32; 3]> {
        let mut pts = Vec::new();
        for i in 0..30 {
            for j in 0..40 {
                let (y, z) = (-0.03 + 0.002 * i as f32, z_top + 0.002 * j as f32);
                pts.push([-0.002, y, z]);
                pts.push([0.002, y, z]);
            }
        }
        pts
    }

    #[test]
    fn the_depth_search_backs_off_a_grasp_whose_hand_sits_in_the_rim() {
        let id = Isometry3::identity();
        // The rim 2 mm below the hand's face: the hand is in the wall.
        let rim = wall(panda::HAND_TOP_Z - 0.002);
        assert_eq!(fit(&rim, &id), Fit::Colliding);
        let (pose, advance) = settle_depth(&rim, &id, DEPTH_SEARCH).expect("a depth in reach");
        assert!(advance < 0.0, "it backs off: {advance}");
        assert!(advance >= -DEPTH_SEARCH, "within reach: {advance}");
        assert!(fit(&rim, &pose).is_kept());
        // The nearest depth that passes: one step less and the hand is still in the wall.
        assert!(!fit(&rim, &advanced(&id, advance + DEPTH_STEP)).is_kept());
        assert!((pose.translation.z - advance).abs() < 1e-6);
    }

    #[test]
    fn the_depth_search_takes_a_grasp_that_stops_short_further_in() {
        let id = Isometry3::identity();
        // The rim 9 mm past the fingertips: the pads close on nothing.
        let rim = wall(panda::FINGER_TIP_Z + 0.009);
        assert_eq!(fit(&rim, &id), Fit::Empty);
        let (pose, advance) = settle_depth(&rim, &id, DEPTH_SEARCH).expect("a depth in reach");
        assert!((0.009..=0.012).contains(&advance), "{advance}");
        assert!(fit(&rim, &pose).is_kept());
        // Too far for a shorter reach.
        assert_eq!(settle_depth(&rim, &id, 0.004), None);
    }

    #[test]
    fn the_sorted_depth_search_gives_the_plain_checks_verdicts() {
        // The plain way: at each depth every point moved, filtered to the reach and checked.
        let plain = |cloud: &[[f32; 3]], pose: &Isometry3<f32>, reach: f32| {
            let near: Vec<[f32; 3]> = in_frame(cloud, pose)
                .filter(|q| panda::within_reach_along(q, reach))
                .collect();
            let at = |advance: f32| {
                let local: Vec<[f32; 3]> = near
                    .iter()
                    .map(|q| [q[0], q[1], q[2] - advance])
                    .filter(panda::within_reach)
                    .collect();
                let (n, width) = held_of(local.iter().copied());
                if n < MIN_HELD_POINTS {
                    Fit::Empty
                } else if collisions_of(local.iter().copied(), width) > MAX_COLLISION_POINTS {
                    Fit::Colliding
                } else {
                    Fit::Kept { width }
                }
            };
            let steps = (reach / DEPTH_STEP + 1e-3).floor() as i32;
            std::iter::once(0)
                .chain((1..=steps).flat_map(|k| [-k, k]))
                .map(|k| k as f32 * DEPTH_STEP)
                .find_map(|a| at(a).is_kept().then(|| (Some(a), at(a))))
                .unwrap_or((None, at(0.0)))
        };
        // A mug-sized shell and grasps aimed at its points from every direction.
        let mut r = crate::rng::SplitMix64::new(5);
        let cloud: Vec<[f32; 3]> = (0..1500)
            .map(|_| {
                let (a, h) = (r.uniform(0.0, std::f64::consts::TAU), r.uniform(0.0, 0.1));
                [(0.04 * a.cos()) as f32, (0.04 * a.sin()) as f32, h as f32]
            })
            .collect();
        let mut seen = std::collections::HashSet::new();
        for i in 0..400 {
            let pose = aimed_pose(&cloud, &mut r, (-0.01, 0.06));
            for reach in [0.0, DEPTH_SEARCH, MAX_DEPTH_SEARCH] {
                let (advance, verdict) = search_depth(&CheckIndex::scan(&cloud, &[], reach), &pose);
                assert_eq!((advance, verdict), plain(&cloud, &pose, reach), "pose {i}");
                seen.insert((std::mem::discriminant(&verdict), advance.map(|a| a != 0.0)));
            }
        }
        // Kept as proposed, kept after a move, and each way of failing all came up.
        assert!(seen.len() >= 4, "{seen:?}");
    }

    #[test]
    fn the_depth_search_leaves_good_grasps_alone_and_gives_up_on_hopeless_ones() {
        let id = Isometry3::identity();
        let bar = bar_between_the_pads();
        assert_eq!(settle_depth(&bar, &id, DEPTH_SEARCH), Some((id, 0.0)));
        // Beside the fingers at every depth: no move saves it.
        let beside: Vec<[f32; 3]> = bar.iter().map(|p| [p[0], p[1] + 0.03, p[2]]).collect();
        assert_eq!(settle_depth(&beside, &id, DEPTH_SEARCH), None);
        // Off (0), NaN or negative reach: only the pose as it is.
        let rim = wall(panda::HAND_TOP_Z - 0.002);
        for reach in [0.0, f32::NAN, -1.0] {
            assert_eq!(settle_depth(&rim, &id, reach), None, "{reach}");
        }
        // A hostile reach is cut to the longest: the same answer as at that reach.
        let deep = wall(panda::FINGER_TIP_Z + 0.045);
        let longest = settle_depth(&deep, &id, MAX_DEPTH_SEARCH);
        assert!(longest.is_some());
        for reach in [1e9, f32::INFINITY] {
            assert_eq!(settle_depth(&deep, &id, reach), longest, "{reach}");
        }
        // A user's millimetres: 0 ..= 50 in metres, anything else (NaN too) refused.
        assert_eq!(depth_search_from_mm(0.0), Ok(0.0));
        assert_eq!(depth_search_from_mm(50.0), Ok(MAX_DEPTH_SEARCH));
        for bad in [-1.0, 51.0, f32::NAN, f32::INFINITY] {
            assert!(depth_search_from_mm(bad).is_err(), "{bad}");
        }
        // In place on many: the ones saved move, the others stay.
        // Each comes with what `fit` makes of it where it ends up, the verdict the ranking uses.
        let mut poses = vec![id, advanced(&id, 0.2)];
        let verdicts = settle_depths(&rim, &mut poses, DEPTH_SEARCH);
        assert!(fit(&rim, &poses[0]).is_kept());
        assert_eq!(poses[1], advanced(&id, 0.2));
        let refit: Vec<Fit> = poses.iter().map(|p| fit(&rim, p)).collect();
        assert_eq!(verdicts, refit);
        assert!(verdicts[0].is_kept() && !verdicts[1].is_kept());
        // No reach: nothing moves, and the verdicts are `fit`'s.
        let mut unmoved = vec![id, advanced(&id, 0.2)];
        for reach in [0.0, -1.0, f32::NAN] {
            let verdicts = settle_depths(&rim, &mut unmoved, reach);
            assert_eq!(unmoved, vec![id, advanced(&id, 0.2)]);
            assert_eq!(
                verdicts,
                vec![fit(&rim, &id), fit(&rim, &advanced(&id, 0.2))]
            );
        }
    }

    /// A table top 60 cm square on a 3 mm grid with a mug-sized shell standing on it: a cloud
    /// wider than the gripper's reach.
    fn table_and_shell() -> Vec<[f32; 3]> {
        let mut cloud: Vec<[f32; 3]> = (0..200)
            .flat_map(|i| {
                (0..200).map(move |j| [-0.3 + 0.003 * i as f32, -0.3 + 0.003 * j as f32, 0.0])
            })
            .collect();
        for k in 0..120 {
            for h in 0..34 {
                let a = std::f32::consts::TAU * k as f32 / 120.0;
                cloud.push([0.04 * a.cos(), 0.04 * a.sin(), 0.003 * (h + 1) as f32]);
            }
        }
        cloud
    }

    /// A pose whose middle point lies on a random point of `cloud`, moved along its approach
    /// axis by a distance drawn from `off` (metres: back when negative), from any direction.
    fn aimed_pose(
        cloud: &[[f32; 3]],
        r: &mut crate::rng::SplitMix64,
        off: (f64, f64),
    ) -> Isometry3<f32> {
        let p = cloud[r.below(cloud.len())];
        let axis = nalgebra::Vector3::new(r.normal(), r.normal(), r.normal()).cast::<f32>();
        let rotation = nalgebra::UnitQuaternion::from_scaled_axis(axis * 2.0);
        let mid = nalgebra::Vector3::from(panda::MIDDLE_POINT);
        let off = r.uniform(off.0, off.1) as f32;
        let target = nalgebra::Vector3::from(p) + rotation * nalgebra::Vector3::z() * off;
        Isometry3::from_parts((target - rotation * mid).into(), rotation)
    }

    /// `n` [`aimed_pose`]s on `cloud`, some short of the surface, some in it.
    fn aimed(cloud: &[[f32; 3]], n: usize, seed: u64) -> Vec<Isometry3<f32>> {
        let mut r = crate::rng::SplitMix64::new(seed);
        (0..n)
            .map(|_| aimed_pose(cloud, &mut r, (-0.01, 0.03)))
            .collect()
    }

    #[test]
    fn the_index_gives_each_pose_the_points_a_scan_would() {
        let table = table_and_shell();
        let sorted = |mut v: Vec<[f32; 3]>| {
            v.sort_by(|a, b| {
                a.iter()
                    .zip(b)
                    .fold(std::cmp::Ordering::Equal, |o, (x, y)| {
                        o.then(x.total_cmp(y))
                    })
            });
            v
        };
        for slack in [0.0, DEPTH_SEARCH, MAX_DEPTH_SEARCH] {
            let index = ReachIndex::new(&table, slack);
            assert!(index.is_tree(), "a table top is wider than the reach");
            let scan = ReachIndex::scan(&table, slack);
            let mut touched = 0;
            for pose in aimed(&table, 200, 3) {
                let near = index.in_reach(&pose);
                touched += near.len();
                assert_eq!(sorted(near), sorted(scan.in_reach(&pose)), "{pose}");
            }
            assert!(touched > 0, "some poses reach the cloud");
        }
        // An object-sized cloud is scanned: a sphere about any pose would hold all of it.
        let shell: Vec<[f32; 3]> = table.iter().filter(|p| p[2] > 0.0).copied().collect();
        assert!(!ReachIndex::new(&shell, DEPTH_SEARCH).is_tree());
        // So is a sparse cloud, however wide: every tenth point of the table.
        let sparse: Vec<[f32; 3]> = table
            .iter()
            .step_by(10)
            .take(MIN_INDEXED_POINTS - 1)
            .copied()
            .collect();
        assert!(!ReachIndex::new(&sparse, DEPTH_SEARCH).is_tree());
        // And an empty cloud and one with a point that is not finite.
        assert!(!ReachIndex::new(&[], 0.0).is_tree());
        let mut bad = table.clone();
        bad.push([f32::NAN, 0.0, 0.0]);
        assert!(!ReachIndex::new(&bad, 0.0).is_tree());
    }

    #[test]
    fn on_a_scene_the_batch_checks_and_search_match_them_pose_by_pose() {
        let table = table_and_shell();
        let poses = aimed(&table, 300, 4);
        let one_by_one: Vec<Fit> = poses.iter().map(|p| fit(&table, p)).collect();
        assert_eq!(fits(&table, &poses), one_by_one);
        assert!(
            one_by_one.iter().any(|f| f.is_kept()),
            "some are kept as they are"
        );
        // The search through the index, against the search of each pose on a scan of the cloud.
        let mut settled = poses.clone();
        let verdicts = settle_depths(&table, &mut settled, DEPTH_SEARCH);
        let scan = CheckIndex::scan(&table, &[], DEPTH_SEARCH);
        let mut moved = 0;
        for ((pose, after), verdict) in poses.iter().zip(&settled).zip(&verdicts) {
            let (advance, want) = search_depth(&scan, pose);
            assert_eq!(*verdict, want);
            assert_eq!(*after, advanced(pose, advance.unwrap_or(0.0)));
            moved += usize::from(advance.is_some_and(|a| a != 0.0));
        }
        assert!(moved > 0, "the search moved some");
    }

    #[test]
    fn among_obstacles_the_batch_checks_and_search_match_them_pose_by_pose() {
        let scene = table_and_shell();
        let (object, table): (Vec<[f32; 3]>, Vec<[f32; 3]>) =
            scene.iter().copied().partition(|p| p[2] > 0.0);
        let poses = aimed(&scene, 300, 4);
        let one_by_one: Vec<Fit> = poses
            .iter()
            .map(|p| fit_among(&object, &table, p))
            .collect();
        assert_eq!(fits_among(&object, &table, &poses), one_by_one);
        // The table never adds a held point, and only ever takes grasps away.
        let alone = fits(&object, &poses);
        let mut blocked = 0;
        for (with, without) in one_by_one.iter().zip(&alone) {
            match (with, without) {
                (Fit::Colliding, Fit::Kept { .. }) => blocked += 1,
                (a, b) => assert_eq!(a, b),
            }
        }
        assert!(
            blocked > 0,
            "the table blocks some grasps the object alone allows"
        );
        let mut settled = poses.clone();
        let verdicts = settle_depths_among(&object, &table, &mut settled, DEPTH_SEARCH);
        let scan = CheckIndex::scan(&object, &table, DEPTH_SEARCH);
        for ((pose, after), verdict) in poses.iter().zip(&settled).zip(&verdicts) {
            let (advance, want) = search_depth(&scan, pose);
            assert_eq!(*verdict, want);
            assert_eq!(*after, advanced(pose, advance.unwrap_or(0.0)));
        }
    }
}
