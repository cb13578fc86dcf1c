//! Isolating one object in a scene: the points outside a workspace box dropped, the supporting
//! planes (a table top, a wall behind) found by RANSAC and taken away, the rest split into
//! Euclidean clusters, and one cluster kept: the largest, or the one nearest a point the operator
//! picks.
//!
//! The networks were trained on segmented objects, as the paper's inputs are, and a camera's
//! whole frame is mostly table: on it they find no object. This is the classic tabletop
//! segmentation of PCL's tutorials (plane model segmentation, then Euclidean cluster extraction),
//! deterministic for a seed, and every bad option or cloud is a typed [`IsolateError`].

use super::descriptors::principal_axes;
use super::neighbors::KdTree;
use super::voxel::VoxelGrid;
use crate::cloud::dist2;
use crate::rng::SplitMix64;
use nalgebra::Vector3;
use serde::Serialize;

/// Most planes one isolation takes away.
pub const MAX_PLANES: usize = 4;

/// A plane is a support (and taken away) only if it holds at least this share of the points left.
pub const MIN_PLANE_SHARE: f32 = 0.1;

/// ... and only if it is at least this wide (metres) in its narrower direction, measured as the
/// width of a uniform strip with the inliers' spread (`√12·σ`). A table top or a wall is wider;
/// the band of a mug's side that a plane touches is not, so isolating a cloud that is already one
/// object leaves it whole.
pub const MIN_PLANE_WIDTH: f32 = 0.15;

/// Largest coordinate (metres) a point may have: far beyond any camera's range, and small
/// enough that the planes' and clusters' sums of squares stay finite in `f32`.
pub const MAX_COORDINATE: f32 = 1e5;

/// RANSAC hypotheses per plane.
const RANSAC_ITERATIONS: usize = 300;

/// Hypotheses are scored on at most this many of the points left (evenly strided); the winner is
/// then refitted on all of them.
const RANSAC_SCORED: usize = 4096;

/// Which cluster is the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pick {
    /// The cluster with the most points.
    Largest,
    /// The cluster holding the point nearest this one (input frame, metres): where an operator
    /// clicked, or `[0, 0, 0]` in a camera-frame cloud for the object nearest the camera.
    Nearest([f32; 3]),
}

/// How to isolate the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Isolation {
    /// Keep only the points inside this box (`min`, `max`; input frame, metres, inclusive) before
    /// anything else, e.g. the robot's workspace. `None`: the whole cloud.
    pub within: Option<([f32; 3], [f32; 3])>,
    /// Planes to take away, most populous first (0 ..= [`MAX_PLANES`]): 1 for a table top, 2
    /// with a wall behind. Fewer are taken when the next plane found is not a support
    /// ([`MIN_PLANE_SHARE`], [`MIN_PLANE_WIDTH`]).
    pub planes: usize,
    /// Points this close to a plane are the plane's (metres).
    pub plane_distance: f32,
    /// Points this close to each other belong to one object (metres). The default, 20 mm, keeps
    /// each of the shared data's real mugs in one piece, where 10 mm split two of them in two.
    pub gap: f32,
    /// Clusters with fewer points are strays (sensor noise, a plane's ragged edge).
    pub min_points: usize,
    /// Which cluster is kept.
    pub pick: Pick,
    /// Seed of the RANSAC draws.
    pub seed: u64,
}

impl Default for Isolation {
    fn default() -> Self {
        Self {
            within: None,
            planes: 1,
            plane_distance: 0.008,
            gap: 0.02,
            min_points: 50,
            pick: Pick::Largest,
            seed: 0,
        }
    }
}

impl Isolation {
    /// Refuse options that cannot isolate anything: a reversed or non-finite box, too many
    /// planes, distances outside (0, 10 cm] (the plane's) or (0, 20 cm] (the gap), no point
    /// required per cluster, a non-finite pick.
    pub fn check(&self) -> Result<(), IsolateError> {
        let bad = |s: String| Err(IsolateError::BadOptions(s));
        if let Some((lo, hi)) = self.within {
            if lo.iter().chain(&hi).any(|v| !v.is_finite()) || (0..3).any(|k| lo[k] > hi[k]) {
                return bad(format!(
                    "the box must be finite with min ≤ max, not {lo:?} .. {hi:?}"
                ));
            }
        }
        if self.planes > MAX_PLANES {
            return bad(format!(
                "planes must be 0..={MAX_PLANES}, not {}",
                self.planes
            ));
        }
        if !(self.plane_distance > 0.0 && self.plane_distance <= 0.1) {
            return bad(format!(
                "the plane distance must be in (0, 0.1] m, not {}",
                self.plane_distance
            ));
        }
        if !(self.gap > 0.0 && self.gap <= 0.2) {
            return bad(format!(
                "the cluster gap must be in (0, 0.2] m, not {}",
                self.gap
            ));
        }
        if self.min_points == 0 {
            return bad("a cluster needs at least 1 point, not 0".into());
        }
        if let Pick::Nearest(q) = self.pick {
            if q.iter().any(|v| !v.is_finite()) {
                return bad(format!("the picked point must be finite, not {q:?}"));
            }
        }
        Ok(())
    }
}

/// A plane taken away: `normal · p + offset = 0` (unit normal, metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: [f32; 3],
    /// Offset: the plane holds the points `p` with `normal · p = −offset`.
    pub offset: f32,
    /// Points within the plane distance of it, taken away.
    pub points: usize,
}

impl Plane {
    /// Signed distance of `p` from the plane (metres, positive on the normal's side).
    pub fn distance(&self, p: &[f32; 3]) -> f32 {
        self.normal[0] * p[0] + self.normal[1] * p[1] + self.normal[2] * p[2] + self.offset
    }
}

/// What an isolation kept and took away.
#[derive(Debug, Clone, PartialEq)]
pub struct Isolated {
    /// The object's points: indices into the input, ascending.
    pub indices: Vec<usize>,
    /// The rest of the points inside the box (the planes, the other clusters, the strays):
    /// what a grasp on the object must clear. Indices into the input, ascending.
    pub obstacles: Vec<usize>,
    /// Points the input had.
    pub input: usize,
    /// Points outside the box ([`Isolation::within`]).
    pub outside: usize,
    /// The planes taken away, in the order found.
    pub planes: Vec<Plane>,
    /// Clusters of at least [`Isolation::min_points`] left after the planes.
    pub clusters: usize,
    /// Points in smaller clusters.
    pub stray: usize,
}

impl Isolated {
    /// The account of it in the words every status line uses, e.g. "kept 3,412 of 48,210 points:
    /// 1 plane (41,002 points) taken away, 2 clusters, 96 stray points".
    pub fn text(&self) -> String {
        let mut s = format!(
            "kept {} of {} points",
            thousands(self.indices.len()),
            thousands(self.input)
        );
        let mut parts = Vec::new();
        if self.outside > 0 {
            parts.push(format!("{} outside the box", thousands(self.outside)));
        }
        let on_planes: usize = self.planes.iter().map(|p| p.points).sum();
        parts.push(match self.planes.len() {
            0 => "no plane taken away".to_string(),
            1 => format!("1 plane ({} points) taken away", thousands(on_planes)),
            n => format!("{n} planes ({} points) taken away", thousands(on_planes)),
        });
        parts.push(format!(
            "{} cluster{}",
            self.clusters,
            if self.clusters == 1 { "" } else { "s" }
        ));
        if self.stray > 0 {
            parts.push(format!("{} stray points", thousands(self.stray)));
        }
        s.push_str(": ");
        s.push_str(&parts.join(", "));
        s
    }
}

pub(crate) fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Why no object could be isolated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IsolateError {
    /// The options cannot isolate anything.
    #[error("bad isolation options: {0}")]
    BadOptions(String),
    /// The cloud is empty.
    #[error("the cloud is empty")]
    Empty,
    /// A point is NaN or infinite.
    #[error("point {0} is not finite")]
    NonFinite(usize),
    /// A point lies further out than [`MAX_COORDINATE`] on some axis.
    #[error("point {0} lies further than {MAX_COORDINATE} m out: is the cloud in metres?")]
    TooFar(usize),
    /// No point lies inside the box.
    #[error("none of the {0} points is inside the box")]
    NothingInside(usize),
    /// Every cluster left is smaller than the minimum.
    #[error(
        "no object left: {left} points after {planes} plane(s), the largest cluster has {largest} \
         (fewer than {min_points})"
    )]
    NoObject {
        /// Planes taken away.
        planes: usize,
        /// Points left after them.
        left: usize,
        /// The largest cluster's points.
        largest: usize,
        /// The minimum asked for.
        min_points: usize,
    },
}

/// Isolate the object in `points` (finite, metres) as `opts` asks.
pub fn isolate(points: &[[f32; 3]], opts: &Isolation) -> Result<Isolated, IsolateError> {
    opts.check()?;
    if points.is_empty() {
        return Err(IsolateError::Empty);
    }
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(IsolateError::NonFinite(i));
    }
    if let Some(i) = points
        .iter()
        .position(|p| p.iter().any(|v| v.abs() > MAX_COORDINATE))
    {
        return Err(IsolateError::TooFar(i));
    }
    let mut left: Vec<usize> = match opts.within {
        Some((lo, hi)) => super::crop_box(points, lo, hi),
        None => (0..points.len()).collect(),
    };
    if left.is_empty() {
        return Err(IsolateError::NothingInside(points.len()));
    }
    let outside = points.len() - left.len();
    let inside = left.clone();
    let mut rng = SplitMix64::new(opts.seed);
    let mut planes = Vec::new();
    for _ in 0..opts.planes {
        let Some(plane) = support_plane(points, &left, opts.plane_distance, &mut rng) else {
            break;
        };
        left.retain(|&i| plane.distance(&points[i]).abs() > opts.plane_distance);
        planes.push(plane);
        if left.is_empty() {
            break;
        }
    }
    let sub: Vec<[f32; 3]> = left.iter().map(|&i| points[i]).collect();
    let (label, sizes) = clusters(&sub, opts.gap);
    let big = |c: usize| sizes[c] >= opts.min_points;
    let chosen = match opts.pick {
        Pick::Largest => (0..sizes.len())
            .filter(|&c| big(c))
            .max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a))),
        Pick::Nearest(q) => (0..sub.len())
            .filter(|&i| big(label[i]))
            .min_by(|&a, &b| dist2(&sub[a], &q).total_cmp(&dist2(&sub[b], &q)))
            .map(|i| label[i]),
    };
    let Some(chosen) = chosen else {
        return Err(IsolateError::NoObject {
            planes: planes.len(),
            left: left.len(),
            largest: sizes.iter().copied().max().unwrap_or(0),
            min_points: opts.min_points,
        });
    };
    let clusters = (0..sizes.len()).filter(|&c| big(c)).count();
    let stray = (0..sizes.len())
        .filter(|&c| !big(c))
        .map(|c| sizes[c])
        .sum();
    let indices: Vec<usize> = left
        .iter()
        .zip(&label)
        .filter(|(_, &l)| l == chosen)
        .map(|(&i, _)| i)
        .collect();
    let mut mine = vec![false; points.len()];
    indices.iter().for_each(|&i| mine[i] = true);
    let obstacles = inside.into_iter().filter(|&i| !mine[i]).collect();
    Ok(Isolated {
        indices,
        obstacles,
        input: points.len(),
        outside,
        planes,
        clusters,
        stray,
    })
}

/// The most populous plane through `points[left]` by RANSAC, refitted to its inliers, if it is a
/// support ([`MIN_PLANE_SHARE`], [`MIN_PLANE_WIDTH`]).
fn support_plane(
    points: &[[f32; 3]],
    left: &[usize],
    distance: f32,
    rng: &mut SplitMix64,
) -> Option<Plane> {
    if left.len() < 3 {
        return None;
    }
    let stride = left.len().div_ceil(RANSAC_SCORED);
    let scored: Vec<[f32; 3]> = left.iter().step_by(stride).map(|&i| points[i]).collect();
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..RANSAC_ITERATIONS {
        let [a, b, c] = [0; 3].map(|_| Vector3::from(scored[rng.below(scored.len())]));
        let n = (b - a).cross(&(c - a));
        let norm = n.norm();
        if norm <= 1e-9 {
            continue;
        }
        let n = n / norm;
        let plane = Plane {
            normal: n.into(),
            offset: -n.dot(&a),
            points: 0,
        };
        let count = scored
            .iter()
            .filter(|p| plane.distance(p).abs() <= distance)
            .count();
        if best.as_ref().is_none_or(|(c, _)| count > *c) {
            best = Some((count, plane));
        }
    }
    let (_, mut plane) = best?;
    // Refit twice on the inliers over all the points left: the normal of least variance.
    let mut inliers = Vec::new();
    let mut width = 0.0;
    for _ in 0..2 {
        inliers.clear();
        inliers.extend(
            left.iter()
                .map(|&i| points[i])
                .filter(|p| plane.distance(p).abs() <= distance),
        );
        let (mean, axes) = principal_axes(&inliers)?;
        let n = axes[2];
        plane.normal = n.into();
        plane.offset = -n.dot(&mean);
        let spread = inliers
            .iter()
            .map(|p| (Vector3::from(*p) - mean).dot(&axes[1]).powi(2))
            .sum::<f32>()
            / inliers.len() as f32;
        width = (12.0 * spread).sqrt();
    }
    plane.points = left
        .iter()
        .filter(|&&i| plane.distance(&points[i]).abs() <= distance)
        .count();
    let share = plane.points as f32 / left.len() as f32;
    (share >= MIN_PLANE_SHARE && width >= MIN_PLANE_WIDTH).then_some(plane)
}

/// Euclidean clusters of `points`: points within about `gap` of each other are in one. The gap
/// is measured between the centroids of voxels of edge `gap / 4`, so that the cost follows the
/// surface the cloud covers, not its density (a capture ten times denser is not a hundred times
/// slower). The cluster of each point (numbered in the order their first point appears) and each
/// cluster's size in points.
pub(crate) fn clusters(points: &[[f32; 3]], gap: f32) -> (Vec<usize>, Vec<usize>) {
    const NONE: usize = usize::MAX;
    let grid = VoxelGrid::new(points, gap / 4.0);
    let tree = KdTree::new(&grid.centroids);
    let mut label = vec![NONE; grid.centroids.len()];
    let mut sizes = Vec::new();
    let mut queue = Vec::new();
    let mut near = Vec::new();
    for seed in 0..grid.centroids.len() {
        if label[seed] != NONE {
            continue;
        }
        let c = sizes.len();
        label[seed] = c;
        queue.push(seed);
        let mut size = 0;
        while let Some(v) = queue.pop() {
            size += grid.counts[v];
            tree.within(&grid.centroids[v], gap, &mut near);
            for &w in &near {
                if label[w] == NONE {
                    label[w] = c;
                    queue.push(w);
                }
            }
        }
        sizes.push(size);
    }
    (grid.voxel_of.iter().map(|&v| label[v]).collect(), sizes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table top (z = 0, `side` square, 5 mm grid, ±1 mm noise), a cylinder 4 cm in radius and
    /// 10 cm tall standing on it at the origin (its camera-facing half), and a 5 cm cube standing
    /// at `(0.15, 0.1)`. Returns the points and each one's part: 0 table, 1 cylinder, 2 cube.
    fn tabletop(side: f32) -> (Vec<[f32; 3]>, Vec<u8>) {
        let mut r = SplitMix64::new(3);
        let mut noise = || (r.uniform(-0.001, 0.001)) as f32;
        let mut pts = Vec::new();
        let mut part = Vec::new();
        let n = (side / 0.005) as i32;
        for i in -n / 2..=n / 2 {
            for j in -n / 2..=n / 2 {
                let (x, y) = (i as f32 * 0.005, j as f32 * 0.005);
                let in_cylinder = x * x + y * y < 0.04 * 0.04;
                let in_cube = (x - 0.15).abs() < 0.025 && (y - 0.1).abs() < 0.025;
                if !in_cylinder && !in_cube {
                    pts.push([x, y, noise()]);
                    part.push(0);
                }
            }
        }
        for k in 0..60 {
            for h in 0..50 {
                let a = std::f32::consts::PI * k as f32 / 59.0;
                let z = 0.002 * h as f32;
                pts.push([0.04 * a.cos(), -0.04 * a.sin(), z + noise()]);
                part.push(1);
            }
        }
        for u in 0..20 {
            for v in 0..20 {
                let (s, t) = (0.0025 * u as f32, 0.0025 * v as f32);
                // The cube's top and its side facing −y.
                pts.push([0.125 + s, 0.075 + t, 0.05 + noise()]);
                pts.push([0.125 + s, 0.075, t + noise()]);
                part.extend([2, 2]);
            }
        }
        (pts, part)
    }

    fn parts_of(isolated: &Isolated, part: &[u8]) -> [usize; 3] {
        let mut count = [0; 3];
        for &i in &isolated.indices {
            count[part[i] as usize] += 1;
        }
        count
    }

    #[test]
    fn the_table_goes_and_the_largest_object_stays() {
        let (pts, part) = tabletop(0.6);
        let got = isolate(&pts, &Isolation::default()).unwrap();
        assert_eq!(got.planes.len(), 1);
        assert!(got.planes[0].normal[2].abs() > 0.999, "{:?}", got.planes[0]);
        let [table, cylinder, cube] = parts_of(&got, &part);
        assert_eq!((table, cube), (0, 0), "only the cylinder");
        // Its lowest 8 mm lie on the table's plane and go with it.
        let all = part.iter().filter(|&&p| p == 1).count();
        assert!(cylinder >= all * 85 / 100, "{cylinder} of {all}");
        assert_eq!(got.clusters, 2, "{}", got.text());
        assert!(got.indices.windows(2).all(|w| w[0] < w[1]));
        // Every other point is an obstacle, once.
        assert_eq!(got.indices.len() + got.obstacles.len(), pts.len());
        assert!(got.obstacles.windows(2).all(|w| w[0] < w[1]));
        assert!(got
            .obstacles
            .iter()
            .all(|i| got.indices.binary_search(i).is_err()));
    }

    #[test]
    fn a_picked_point_chooses_its_object() {
        let (pts, part) = tabletop(0.6);
        let opts = Isolation {
            pick: Pick::Nearest([0.2, 0.2, 0.1]),
            ..Isolation::default()
        };
        let [table, cylinder, cube] = parts_of(&isolate(&pts, &opts).unwrap(), &part);
        assert_eq!((table, cylinder), (0, 0));
        assert!(cube > 600, "{cube}");
    }

    #[test]
    fn a_box_drops_the_rest_first() {
        let (pts, part) = tabletop(0.6);
        let opts = Isolation {
            within: Some(([0.1, 0.05, -0.1], [0.3, 0.3, 0.3])),
            ..Isolation::default()
        };
        let got = isolate(&pts, &opts).unwrap();
        assert!(got.outside > pts.len() / 2);
        // The points outside the box are neither the object nor its obstacles.
        assert_eq!(
            got.indices.len() + got.obstacles.len() + got.outside,
            pts.len()
        );
        let [table, cylinder, _] = parts_of(&got, &part);
        assert_eq!((table, cylinder), (0, 0), "{}", got.text());
    }

    #[test]
    fn a_wall_behind_is_a_second_plane() {
        let (mut pts, mut part) = tabletop(0.6);
        // A wall at y = 0.2, 60 cm wide and 40 cm tall.
        for i in 0..120 {
            for k in 0..80 {
                pts.push([-0.3 + 0.005 * i as f32, 0.2, 0.005 * k as f32 + 0.01]);
                part.push(0);
            }
        }
        let one = isolate(&pts, &Isolation::default()).unwrap();
        assert!(
            parts_of(&one, &part)[0] > 0,
            "one plane leaves the wall: {}",
            one.text()
        );
        let two = Isolation {
            planes: 2,
            ..Isolation::default()
        };
        let got = isolate(&pts, &two).unwrap();
        assert_eq!(got.planes.len(), 2, "{}", got.text());
        let [table, cylinder, cube] = parts_of(&got, &part);
        assert_eq!((table, cube), (0, 0));
        assert!(cylinder > 2500, "{cylinder}");
    }

    #[test]
    fn an_object_alone_is_left_whole() {
        let (pts, part) = tabletop(0.6);
        let cylinder: Vec<[f32; 3]> = pts
            .iter()
            .zip(&part)
            .filter(|(_, &p)| p == 1)
            .map(|(p, _)| *p)
            .collect();
        let opts = Isolation {
            planes: MAX_PLANES,
            ..Isolation::default()
        };
        let got = isolate(&cylinder, &opts).unwrap();
        assert!(got.planes.is_empty(), "{:?}", got.planes);
        assert_eq!(got.indices, (0..cylinder.len()).collect::<Vec<_>>());
        assert_eq!(
            got.text(),
            "kept 3,000 of 3,000 points: no plane taken away, 1 cluster"
        );
    }

    #[test]
    fn it_is_the_same_for_a_seed() {
        let (pts, _) = tabletop(0.4);
        let a = isolate(&pts, &Isolation::default()).unwrap();
        assert_eq!(a, isolate(&pts, &Isolation::default()).unwrap());
    }

    #[test]
    fn bad_clouds_and_options_are_errors() {
        let opts = Isolation::default();
        assert_eq!(isolate(&[], &opts), Err(IsolateError::Empty));
        assert_eq!(
            isolate(&[[0.0; 3], [f32::NAN, 0.0, 0.0]], &opts),
            Err(IsolateError::NonFinite(1))
        );
        assert_eq!(
            isolate(&[[0.0; 3], [0.0, 0.0, 3e20]], &opts),
            Err(IsolateError::TooFar(1))
        );
        let boxed = Isolation {
            within: Some(([1.0; 3], [2.0; 3])),
            ..opts
        };
        assert_eq!(
            isolate(&[[0.0; 3]], &boxed),
            Err(IsolateError::NothingInside(1))
        );
        // A bare table: nothing left but its ragged strays.
        let table: Vec<[f32; 3]> = (0..10_000)
            .map(|i| [(i % 100) as f32 * 0.005, (i / 100) as f32 * 0.005, 0.0])
            .collect();
        assert!(matches!(
            isolate(&table, &opts),
            Err(IsolateError::NoObject {
                planes: 1,
                left: 0,
                ..
            })
        ));
        for bad in [
            Isolation {
                within: Some(([1.0; 3], [0.0; 3])),
                ..opts
            },
            Isolation {
                within: Some(([f32::NAN; 3], [0.0; 3])),
                ..opts
            },
            Isolation {
                planes: MAX_PLANES + 1,
                ..opts
            },
            Isolation {
                plane_distance: 0.0,
                ..opts
            },
            Isolation {
                plane_distance: f32::NAN,
                ..opts
            },
            Isolation { gap: 1.0, ..opts },
            Isolation {
                min_points: 0,
                ..opts
            },
            Isolation {
                pick: Pick::Nearest([f32::INFINITY, 0.0, 0.0]),
                ..opts
            },
        ] {
            assert!(
                matches!(isolate(&[[0.0; 3]], &bad), Err(IsolateError::BadOptions(_))),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn clusters_part_at_the_gap_whatever_the_density() {
        // Two 10 cm bars, `apart` metres apart, with points every `step`.
        let bars = |apart: f32, step: f32| -> Vec<[f32; 3]> {
            let n = (0.1 / step) as usize;
            (0..n)
                .flat_map(|i| [[i as f32 * step, 0.0, 0.0], [i as f32 * step, apart, 0.0]])
                .collect()
        };
        for step in [0.0005, 0.002, 0.005] {
            let (_, far) = clusters(&bars(0.03, step), 0.015);
            assert_eq!(far.len(), 2, "3 cm apart, every {step} m");
            let (_, near) = clusters(&bars(0.008, step), 0.015);
            assert_eq!(near.len(), 1, "8 mm apart, every {step} m");
            assert_eq!(near[0], bars(0.008, step).len());
        }
    }

    proptest::proptest! {
        /// Whatever the cloud (a blob, a flat sheet, one repeated point, a line) and whatever
        /// valid options: a typed error or a split of the points into the object, its obstacles
        /// and the points outside the box, each point once.
        #[test]
        fn isolation_splits_any_cloud_or_says_why_not(
            n in 0usize..600,
            shape in 0u8..4,
            scale in 0.001f32..1000.0,
            planes in 0usize..=MAX_PLANES,
            gap in 0.001f32..0.2,
            min_points in 1usize..100,
            seed in proptest::prelude::any::<u64>(),
            boxed in proptest::prelude::any::<bool>(),
        ) {
            let mut r = SplitMix64::new(seed);
            let pts: Vec<[f32; 3]> = (0..n)
                .map(|_| {
                    let p = [0; 3].map(|_| r.normal() as f32 * scale);
                    match shape {
                        0 => p,
                        1 => [p[0], p[1], 0.0],
                        2 => [1.0, 2.0, 3.0],
                        _ => [p[0], 0.0, 0.0],
                    }
                })
                .collect();
            let opts = Isolation {
                within: boxed.then_some(([-scale; 3], [scale; 3])),
                planes,
                gap,
                min_points,
                seed,
                ..Isolation::default()
            };
            match isolate(&pts, &opts) {
                Ok(got) => {
                    proptest::prop_assert!(!got.indices.is_empty());
                    proptest::prop_assert_eq!(
                        got.indices.len() + got.obstacles.len() + got.outside,
                        pts.len()
                    );
                    let mut seen = vec![false; pts.len()];
                    for &i in got.indices.iter().chain(&got.obstacles) {
                        proptest::prop_assert!(!seen[i]);
                        seen[i] = true;
                    }
                    proptest::prop_assert!(got.indices.len() >= min_points);
                }
                Err(e) => {
                    let expected = matches!(
                        e,
                        IsolateError::Empty
                            | IsolateError::NothingInside(_)
                            | IsolateError::NoObject { .. }
                    );
                    proptest::prop_assert!(expected, "{}", e);
                }
            }
        }
    }

    #[test]
    fn counts_are_written_with_separators() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(1_234_567), "1,234,567");
    }
}
