//! Nearest-neighbour queries: a static k-d tree, kNN and PointNet++'s ball query.

use crate::cloud::dist2;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

const LEAF: usize = 16;

#[derive(Debug, Clone)]
enum Node {
    Leaf {
        start: usize,
        end: usize,
    },
    Split {
        axis: usize,
        value: f32,
        left: usize,
        right: usize,
    },
}

/// A k-d tree over a borrowed point slice; queries return indices into that slice.
#[derive(Debug, Clone)]
pub struct KdTree<'a> {
    points: &'a [[f32; 3]],
    order: Vec<usize>,
    nodes: Vec<Node>,
}

#[derive(PartialEq)]
struct Cand(f32, usize);
impl Eq for Cand {}
impl PartialOrd for Cand {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cand {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(self.1.cmp(&o.1))
    }
}

impl<'a> KdTree<'a> {
    /// Build the tree (O(N log N)). Points must be finite.
    pub fn new(points: &'a [[f32; 3]]) -> Self {
        let mut t = Self {
            points,
            order: (0..points.len()).collect(),
            nodes: Vec::with_capacity(2 * points.len() / LEAF + 1),
        };
        if !points.is_empty() {
            t.build(0, points.len());
        }
        t
    }

    fn build(&mut self, start: usize, end: usize) -> usize {
        let id = self.nodes.len();
        if end - start <= LEAF {
            self.nodes.push(Node::Leaf { start, end });
            return id;
        }
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for &i in &self.order[start..end] {
            for k in 0..3 {
                lo[k] = lo[k].min(self.points[i][k]);
                hi[k] = hi[k].max(self.points[i][k]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = (start + end) / 2;
        let pts = self.points;
        self.order[start..end]
            .select_nth_unstable_by(mid - start, |&a, &b| pts[a][axis].total_cmp(&pts[b][axis]));
        let value = pts[self.order[mid]][axis];
        self.nodes.push(Node::Leaf { start: 0, end: 0 });
        let left = self.build(start, mid);
        let right = self.build(mid, end);
        self.nodes[id] = Node::Split {
            axis,
            value,
            left,
            right,
        };
        id
    }

    /// The `k` nearest points to `q` as `(index, squared distance)`, nearest first (ties by index).
    pub fn nearest(&self, q: &[f32; 3], k: usize) -> Vec<(usize, f32)> {
        let mut heap: BinaryHeap<Cand> = BinaryHeap::with_capacity(k + 1);
        if k > 0 && !self.nodes.is_empty() {
            self.nearest_in(0, q, k, &mut heap);
        }
        let mut v: Vec<(usize, f32)> = heap.into_iter().map(|c| (c.1, c.0)).collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        v
    }

    fn nearest_in(&self, node: usize, q: &[f32; 3], k: usize, heap: &mut BinaryHeap<Cand>) {
        match self.nodes[node] {
            Node::Leaf { start, end } => {
                for &i in &self.order[start..end] {
                    let c = Cand(dist2(q, &self.points[i]), i);
                    if heap.len() < k {
                        heap.push(c);
                    } else if heap.peek().is_some_and(|top| c < *top) {
                        heap.pop();
                        heap.push(c);
                    }
                }
            }
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let d = q[axis] - value;
                let (near, far) = if d < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                self.nearest_in(near, q, k, heap);
                if heap.len() < k || heap.peek().is_some_and(|top| d * d <= top.0) {
                    self.nearest_in(far, q, k, heap);
                }
            }
        }
    }

    /// Indices of all points within `radius` of `q` (inclusive), in no particular order.
    pub fn within(&self, q: &[f32; 3], radius: f32, out: &mut Vec<usize>) {
        out.clear();
        if !self.nodes.is_empty() {
            self.within_in(0, q, radius * radius, out);
        }
    }

    fn within_in(&self, node: usize, q: &[f32; 3], r2: f32, out: &mut Vec<usize>) {
        match self.nodes[node] {
            Node::Leaf { start, end } => out.extend(
                self.order[start..end]
                    .iter()
                    .copied()
                    .filter(|&i| dist2(q, &self.points[i]) <= r2),
            ),
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let d = q[axis] - value;
                if d <= 0.0 || d * d <= r2 {
                    self.within_in(left, q, r2, out);
                }
                if d >= 0.0 || d * d <= r2 {
                    self.within_in(right, q, r2, out);
                }
            }
        }
    }
}

/// For each query, the indices of its `k` nearest points (nearest first), flattened:
/// `result[q * k + j]`. When the cloud has fewer than `k` points the list repeats the last one.
pub fn knn(points: &[[f32; 3]], queries: &[[f32; 3]], k: usize) -> Vec<usize> {
    let tree = KdTree::new(points);
    let mut out = Vec::with_capacity(queries.len() * k);
    for q in queries {
        let nn = tree.nearest(q, k);
        let last = nn.last().map_or(0, |x| x.0);
        out.extend(nn.iter().map(|x| x.0));
        out.extend(std::iter::repeat_n(last, k - nn.len()));
    }
    out
}

/// PointNet++ ball query: for each centre, the first `nsample` point indices (in index order) that
/// lie within `radius`, padded by repeating the first one found; a centre with no point in range
/// gets its nearest point. Flattened: `result[c * nsample + j]`. `points` must not be empty.
pub fn ball_query(
    points: &[[f32; 3]],
    centres: &[[f32; 3]],
    radius: f32,
    nsample: usize,
) -> Vec<usize> {
    let tree = KdTree::new(points);
    let mut out = Vec::with_capacity(centres.len() * nsample);
    let mut found = Vec::new();
    for c in centres {
        tree.within(c, radius, &mut found);
        if found.is_empty() {
            found.extend(tree.nearest(c, 1).first().map(|x| x.0));
        }
        found.sort_unstable();
        found.truncate(nsample);
        let first = found.first().copied().unwrap_or(0);
        out.extend_from_slice(&found);
        out.extend(std::iter::repeat_n(first, nsample - found.len()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;
    use proptest::prelude::*;

    fn random_points(n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                [
                    r.next_f64() as f32,
                    r.next_f64() as f32,
                    r.next_f64() as f32,
                ]
            })
            .collect()
    }

    fn brute_knn(points: &[[f32; 3]], q: &[f32; 3], k: usize) -> Vec<usize> {
        let mut v: Vec<(usize, f32)> = points.iter().map(|p| dist2(p, q)).enumerate().collect();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        v.truncate(k);
        v.into_iter().map(|x| x.0).collect()
    }

    proptest! {
        #[test]
        fn kdtree_knn_matches_brute_force(n in 1usize..300, k in 1usize..20, seed in any::<u64>()) {
            let pts = random_points(n, seed);
            let tree = KdTree::new(&pts);
            for q in random_points(5, seed ^ 1) {
                let got: Vec<usize> = tree.nearest(&q, k).into_iter().map(|x| x.0).collect();
                prop_assert_eq!(got, brute_knn(&pts, &q, k));
            }
        }

        #[test]
        fn ball_query_returns_in_range_points_in_index_order(n in 1usize..300, seed in any::<u64>()) {
            let pts = random_points(n, seed);
            let centres = random_points(4, seed ^ 2);
            let r = 0.2f32;
            let idx = ball_query(&pts, &centres, r, 8);
            prop_assert_eq!(idx.len(), 32);
            for (c, group) in centres.iter().zip(idx.chunks(8)) {
                let inside: Vec<usize> = (0..n).filter(|&i| dist2(&pts[i], c) <= r * r).collect();
                if inside.is_empty() {
                    prop_assert!(group.iter().all(|&i| i == brute_knn(&pts, c, 1)[0]));
                } else {
                    let m = inside.len().min(8);
                    prop_assert_eq!(&group[..m], &inside[..m]);
                    prop_assert!(group[m..].iter().all(|&i| i == inside[0]));
                }
            }
        }
    }

    #[test]
    fn knn_pads_small_clouds() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        assert_eq!(knn(&pts, &[[0.9, 0.0, 0.0]], 4), vec![1, 0, 0, 0]);
    }

    #[test]
    fn empty_tree_answers_nothing() {
        let t = KdTree::new(&[]);
        assert!(t.nearest(&[0.0; 3], 3).is_empty());
        let mut out = vec![1];
        t.within(&[0.0; 3], 1.0, &mut out);
        assert!(out.is_empty());
    }
}
