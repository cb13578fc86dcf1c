//! Farthest point sampling (FPS).
//!
//! [`farthest_point_sampling_naive`] is the textbook O(N·k) loop: after each pick, every point's
//! distance to the picked set is refreshed. [`farthest_point_sampling`] gives the same indices
//! faster: points are grouped into spatial buckets (k-d leaves) with bounding boxes, and a bucket
//! whose box is farther from the new pick than its own largest remaining distance cannot change,
//! so it is skipped. Late in sampling almost every bucket is skipped. Both start at `start`,
//! break ties by the lowest index, and agree exactly (the box bound never exceeds a point's
//! distance in floating point, so the skip test is exact).

use crate::cloud::dist2;

/// The textbook FPS: `k` indices (fewer if the cloud is smaller), the first being `start`.
pub fn farthest_point_sampling_naive(points: &[[f32; 3]], k: usize, start: usize) -> Vec<usize> {
    let n = points.len();
    let k = k.min(n);
    if k == 0 {
        return Vec::new();
    }
    let mut picked = Vec::with_capacity(k);
    let mut md = vec![f32::INFINITY; n];
    let mut cur = start.min(n - 1);
    for _ in 0..k {
        picked.push(cur);
        let c = points[cur];
        let (mut best, mut best_d) = (0usize, f32::NEG_INFINITY);
        for (i, p) in points.iter().enumerate() {
            let d = dist2(p, &c);
            if d < md[i] {
                md[i] = d;
            }
            if md[i] > best_d {
                best_d = md[i];
                best = i;
            }
        }
        cur = best;
    }
    picked
}

const BUCKET: usize = 64;

struct Bucket {
    start: usize,
    end: usize,
    lo: [f32; 3],
    hi: [f32; 3],
    /// Largest remaining distance in the bucket and the original index holding it.
    max_d: f32,
    max_i: usize,
}

/// Squared distance from `c` to the box `[lo, hi]` (0 inside).
#[inline]
fn box_dist2(c: &[f32; 3], lo: &[f32; 3], hi: &[f32; 3]) -> f32 {
    let mut s = 0.0;
    for k in 0..3 {
        let g = if c[k] < lo[k] {
            lo[k] - c[k]
        } else if c[k] > hi[k] {
            c[k] - hi[k]
        } else {
            0.0
        };
        s += g * g;
    }
    s
}

/// Split `order[start..end]` by median on the widest axis until buckets hold ≤ [`BUCKET`] points.
fn partition(
    points: &[[f32; 3]],
    order: &mut [usize],
    start: usize,
    out: &mut Vec<(usize, usize)>,
) {
    if order.len() <= BUCKET {
        out.push((start, start + order.len()));
        return;
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &i in order.iter() {
        for k in 0..3 {
            lo[k] = lo[k].min(points[i][k]);
            hi[k] = hi[k].max(points[i][k]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
    let (l, r) = order.split_at_mut(mid);
    partition(points, l, start, out);
    partition(points, r, start + mid, out);
}

/// Farthest point sampling, exact and bucketed: the same indices as
/// [`farthest_point_sampling_naive`], much faster on large clouds.
pub fn farthest_point_sampling(points: &[[f32; 3]], k: usize, start: usize) -> Vec<usize> {
    let n = points.len();
    let k = k.min(n);
    if k == 0 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..n).collect();
    let mut ranges = Vec::with_capacity(n / BUCKET * 2 + 1);
    partition(points, &mut order, 0, &mut ranges);
    // Structure of arrays in bucket order, so the inner loop streams through memory.
    let xs: Vec<f32> = order.iter().map(|&i| points[i][0]).collect();
    let ys: Vec<f32> = order.iter().map(|&i| points[i][1]).collect();
    let zs: Vec<f32> = order.iter().map(|&i| points[i][2]).collect();
    let mut md = vec![f32::INFINITY; n];
    let mut buckets: Vec<Bucket> = ranges
        .iter()
        .map(|&(s, e)| {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for j in s..e {
                let p = [xs[j], ys[j], zs[j]];
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            let max_i = order[s..e].iter().copied().min().unwrap_or(0);
            Bucket {
                start: s,
                end: e,
                lo,
                hi,
                max_d: f32::INFINITY,
                max_i,
            }
        })
        .collect();
    let mut picked = Vec::with_capacity(k);
    let mut cur = start.min(n - 1);
    for _ in 0..k {
        picked.push(cur);
        let c = points[cur];
        let mut best = (f32::NEG_INFINITY, usize::MAX);
        for b in buckets.iter_mut() {
            if box_dist2(&c, &b.lo, &b.hi) < b.max_d {
                let (mut bd, mut bi) = (f32::NEG_INFINITY, usize::MAX);
                for j in b.start..b.end {
                    let dx = xs[j] - c[0];
                    let dy = ys[j] - c[1];
                    let dz = zs[j] - c[2];
                    let d = dx * dx + dy * dy + dz * dz;
                    let m = if d < md[j] { d } else { md[j] };
                    md[j] = m;
                    if m > bd || (m == bd && order[j] < bi) {
                        bd = m;
                        bi = order[j];
                    }
                }
                b.max_d = bd;
                b.max_i = bi;
            }
            if b.max_d > best.0 || (b.max_d == best.0 && b.max_i < best.1) {
                best = (b.max_d, b.max_i);
            }
        }
        cur = best.1;
    }
    picked
}

/// Exactly `k` indices: FPS when the cloud has at least `k` points; otherwise every point once
/// (in FPS order) and then repeats in the same order until `k` are listed. Empty for an empty cloud.
pub fn sample_exactly(points: &[[f32; 3]], k: usize) -> Vec<usize> {
    let base = farthest_point_sampling(points, k, 0);
    if base.is_empty() {
        return base;
    }
    base.iter().copied().cycle().take(k).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    fn cloud(n: usize, seed: u64, quantise: bool) -> Vec<[f32; 3]> {
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let mut p = [
                    r.normal() as f32,
                    r.normal() as f32,
                    (r.next_f64() * 0.2) as f32,
                ];
                if quantise {
                    // Many duplicates and exact ties.
                    p = p.map(|v| (v * 3.0).round() / 3.0);
                }
                p
            })
            .collect()
    }

    proptest! {
        #[test]
        fn bucketed_fps_equals_naive(n in 1usize..2000, k in 1usize..200, seed in any::<u64>(), q in any::<bool>()) {
            let pts = cloud(n, seed, q);
            let start = seed as usize % n;
            prop_assert_eq!(farthest_point_sampling(&pts, k, start), farthest_point_sampling_naive(&pts, k, start));
        }

        #[test]
        fn fps_picks_distinct_points_while_distinct_ones_remain(n in 1usize..500, seed in any::<u64>()) {
            let pts = cloud(n, seed, false);
            let idx = farthest_point_sampling(&pts, n, 0);
            let mut s = idx.clone();
            s.sort_unstable();
            s.dedup();
            prop_assert_eq!(s.len(), n);
        }

        #[test]
        fn sample_exactly_has_k_valid_indices(n in 1usize..300, k in 1usize..700, seed in any::<u64>()) {
            let pts = cloud(n, seed, false);
            let idx = sample_exactly(&pts, k);
            prop_assert_eq!(idx.len(), k);
            prop_assert!(idx.iter().all(|&i| i < n));
        }

        #[test]
        fn fps_min_separation_is_non_increasing(seed in any::<u64>()) {
            // Each new pick is at least as far from the earlier picks as any later pick is.
            let pts = cloud(400, seed, false);
            let idx = farthest_point_sampling(&pts, 50, 0);
            let sep: Vec<f32> = (1..idx.len())
                .map(|m| idx[..m].iter().map(|&j| dist2(&pts[idx[m]], &pts[j])).fold(f32::INFINITY, f32::min))
                .collect();
            prop_assert!(sep.windows(2).all(|w| w[0] >= w[1]));
        }
    }

    #[test]
    fn fps_covers_the_extremes_of_a_line() {
        let pts: Vec<[f32; 3]> = (0..11).map(|i| [i as f32, 0.0, 0.0]).collect();
        assert_eq!(farthest_point_sampling(&pts, 3, 0), vec![0, 10, 5]);
        assert!(farthest_point_sampling(&[], 3, 0).is_empty());
        assert!(sample_exactly(&[], 3).is_empty());
    }
}
