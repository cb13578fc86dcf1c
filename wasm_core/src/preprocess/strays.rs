//! Stray clusters in a cloud of one object: small clumps of points apart from the object, a depth
//! camera's flying pixels and specks of the background that its segmentation left in. The
//! networks take every point for the object's, and farthest point sampling, which seeks out the
//! points farthest from those it has, gives the clumps more than their share of the samples. On
//! the authors' real knife captures (`real_captures/mechmind2`), 4–6% of the points lie in such
//! clumps 5–28 cm from the blade (6–10% of the 2,048 sampled points), and with them in, the
//! affordance network reads no `cut` on any of the five knives.
//!
//! A cluster ([`super::isolate`](mod@super::isolate)'s Euclidean clusters, at the same gap) is a
//! stray when it is small (under [`Strays::max_share`] of the points) and apart (at least
//! [`Strays::min_distance`] from every cluster that is not small). The specks a real mug capture
//! has right under it (2–3 cm off) stay, and so does a second object of some size.

use super::isolate::{clusters, thousands};
use super::neighbors::KdTree;
use super::voxel::VoxelGrid;
use serde::Serialize;

/// Which clusters are strays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strays {
    /// Points this close to each other belong to one cluster (metres): the isolation's gap.
    pub gap: f32,
    /// A cluster holding less than this share of the points may be a stray ...
    pub max_share: f32,
    /// ... if it lies at least this far (metres) from every cluster that holds more.
    pub min_distance: f32,
}

impl Default for Strays {
    fn default() -> Self {
        Self {
            gap: 0.02,
            max_share: 0.05,
            min_distance: 0.04,
        }
    }
}

/// What [`drop_strays`] kept and dropped.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StraysDropped {
    /// The points kept: indices into the input, ascending.
    pub kept: Vec<usize>,
    /// The strays' points: indices into the input, ascending.
    pub dropped: Vec<usize>,
    /// How many stray clusters they make.
    pub clusters: usize,
}

/// What dropping the strays did, JSON-ready: `{"dropped": 338, "clusters": 6, "text": "…"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StraysReport {
    /// Stray points dropped.
    pub dropped: usize,
    /// The stray clusters they made.
    pub clusters: usize,
    /// The account of it in the words every status line uses.
    pub text: String,
}

impl StraysDropped {
    /// The report, or `None` when nothing was dropped.
    pub fn report(&self, opts: &Strays) -> Option<StraysReport> {
        (self.clusters > 0).then(|| StraysReport {
            dropped: self.dropped.len(),
            clusters: self.clusters,
            text: format!(
                "left out {} stray point{} in {} small cluster{} {:.0} mm or more from the \
                 object",
                thousands(self.dropped.len()),
                if self.dropped.len() == 1 { "" } else { "s" },
                self.clusters,
                if self.clusters == 1 { "" } else { "s" },
                opts.min_distance * 1000.0
            ),
        })
    }
}

/// `points` (finite, metres) split into the object's and the strays' ([`Strays`]). A cloud with
/// no cluster of [`Strays::max_share`] keeps every point: nothing is the object to be apart from.
pub fn drop_strays(points: &[[f32; 3]], opts: &Strays) -> StraysDropped {
    let all = || StraysDropped {
        kept: (0..points.len()).collect(),
        ..Default::default()
    };
    if points.is_empty() || opts.gap.is_nan() || opts.gap <= 0.0 {
        return all();
    }
    let (label, sizes) = clusters(points, opts.gap);
    let small = |c: usize| (sizes[c] as f32) < opts.max_share * points.len() as f32;
    if sizes.len() < 2 || (0..sizes.len()).all(small) {
        return all();
    }
    // The clusters that are not small, as voxel centroids a quarter of the gap across: the
    // distance to them is then within a voxel's diagonal of the points'.
    let body: Vec<[f32; 3]> = points
        .iter()
        .zip(&label)
        .filter(|(_, &c)| !small(c))
        .map(|(p, _)| *p)
        .collect();
    let grid = VoxelGrid::new(&body, opts.gap / 4.0);
    let tree = KdTree::new(&grid.centroids);
    let mut nearest = vec![f32::INFINITY; sizes.len()];
    for (p, &c) in points.iter().zip(&label) {
        if small(c) {
            if let Some(&(_, d2)) = tree.nearest(p, 1).first() {
                nearest[c] = nearest[c].min(d2);
            }
        }
    }
    let min2 = opts.min_distance * opts.min_distance;
    let stray = |c: usize| small(c) && nearest[c] >= min2;
    let (dropped, kept): (Vec<usize>, Vec<usize>) =
        (0..points.len()).partition(|&i| stray(label[i]));
    StraysDropped {
        kept,
        dropped,
        clusters: (0..sizes.len()).filter(|&c| stray(c)).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bar 20 cm long along x (a point every 2 mm, four rows 2 mm apart): 400 points.
    fn bar() -> Vec<[f32; 3]> {
        (0..100)
            .flat_map(|i| (0..4).map(move |j| [i as f32 * 0.002, j as f32 * 0.002, 0.5]))
            .collect()
    }

    /// A clump of `n` points within 3 mm of `at`.
    fn clump(at: [f32; 3], n: usize) -> Vec<[f32; 3]> {
        (0..n)
            .map(|i| {
                [
                    at[0] + (i % 3) as f32 * 0.001,
                    at[1] + (i / 3 % 3) as f32 * 0.001,
                    at[2],
                ]
            })
            .collect()
    }

    #[test]
    fn small_clumps_apart_from_the_object_are_strays() {
        let mut cloud = bar();
        // 10 cm above the bar's middle, and 6 cm past its end: strays.
        cloud.extend(clump([0.1, 0.1, 0.5], 9));
        cloud.extend(clump([0.26, 0.0, 0.5], 6));
        // 3 cm below it (past the 2 cm gap, so a cluster of its own): a speck that stays.
        cloud.extend(clump([0.05, -0.03, 0.5], 5));
        let got = drop_strays(&cloud, &Strays::default());
        assert_eq!(got.clusters, 2);
        assert_eq!(got.dropped, (400..415).collect::<Vec<_>>());
        assert_eq!(got.kept.len(), 405);
        assert_eq!(
            got.report(&Strays::default()).map(|r| r.text),
            Some(
                "left out 15 stray points in 2 small clusters 40 mm or more from the object".into()
            )
        );
    }

    #[test]
    fn an_object_in_one_piece_or_a_second_object_of_some_size_stays() {
        let whole = drop_strays(&bar(), &Strays::default());
        assert_eq!((whole.kept.len(), whole.clusters), (400, 0));
        assert_eq!(whole.report(&Strays::default()), None);
        // A second bar 10 cm off holds half the points: not small.
        let mut two = bar();
        two.extend(bar().iter().map(|p| [p[0], p[1] + 0.1, p[2]]));
        assert_eq!(drop_strays(&two, &Strays::default()).kept.len(), 800);
        // Only small clusters: none is the object, and all stay.
        let dust: Vec<[f32; 3]> = (0..30)
            .flat_map(|i| clump([i as f32 * 0.1, 0.0, 0.5], 3))
            .collect();
        assert_eq!(drop_strays(&dust, &Strays::default()).kept.len(), 90);
        assert_eq!(
            drop_strays(&[], &Strays::default()),
            StraysDropped::default()
        );
    }
}
