//! Voxel-grid downsampling: one point per occupied cube of a fixed size, so that a count of points
//! in a region means the same on a dense capture and on a sparse one.

use std::collections::{HashMap, HashSet};

/// The voxel of edge `size` that finite `p` falls in.
fn voxel_key(p: &[f32; 3], size: f32) -> [i32; 3] {
    p.map(|c| (c / size).floor().clamp(i32::MIN as f32, i32::MAX as f32) as i32)
}

/// Indices of one point per occupied voxel of edge `size` (the first point, in input order, that
/// falls in it), in input order. Non-finite points and a non-positive `size` give no voxel.
pub fn voxel_downsample(points: &[[f32; 3]], size: f32) -> Vec<usize> {
    if !(size > 0.0 && size.is_finite()) {
        return Vec::new();
    }
    let mut seen: HashSet<[i32; 3]> = HashSet::with_capacity(points.len() / 4 + 1);
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.iter().all(|c| c.is_finite()))
        .filter_map(|(i, p)| seen.insert(voxel_key(p, size)).then_some(i))
        .collect()
}

/// The occupied voxels of edge `size` of a cloud, numbered in the order their first point
/// comes: each point's voxel, and each voxel's centroid and point count.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelGrid {
    /// Per point, its voxel.
    pub voxel_of: Vec<usize>,
    /// Per voxel, the mean of its points.
    pub centroids: Vec<[f32; 3]>,
    /// Per voxel, how many points fall in it.
    pub counts: Vec<usize>,
}

impl VoxelGrid {
    /// The grid of `points` (finite) at edge `size` (positive).
    pub fn new(points: &[[f32; 3]], size: f32) -> Self {
        let mut ids: HashMap<[i32; 3], usize> = HashMap::with_capacity(points.len() / 4 + 1);
        let mut sums: Vec<[f64; 3]> = Vec::new();
        let mut counts = Vec::new();
        let voxel_of = points
            .iter()
            .map(|p| {
                let next = ids.len();
                let v = *ids.entry(voxel_key(p, size)).or_insert(next);
                if v == sums.len() {
                    sums.push([0.0; 3]);
                    counts.push(0);
                }
                (0..3).for_each(|k| sums[v][k] += f64::from(p[k]));
                counts[v] += 1;
                v
            })
            .collect();
        let centroids = sums
            .iter()
            .zip(&counts)
            .map(|(s, &n)| s.map(|v| (v / n as f64) as f32))
            .collect();
        Self {
            voxel_of,
            centroids,
            counts,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_point_per_voxel_in_input_order() {
        let pts = [
            [0.0005, 0.0, 0.0],
            [0.0010, 0.0005, 0.0], // same 3 mm voxel as the first
            [0.0040, 0.0, 0.0],    // the next voxel along x
            [-0.0005, 0.0, 0.0],   // below zero: its own voxel
            [f32::NAN, 0.0, 0.0],
        ];
        assert_eq!(voxel_downsample(&pts, 0.003), vec![0, 2, 3]);
        assert!(voxel_downsample(&pts, 0.0).is_empty());
    }

    #[test]
    fn a_grid_numbers_voxels_in_order_and_averages_them() {
        let pts = [
            [0.0005, 0.0, 0.0],
            [0.0015, 0.0, 0.0],
            [0.0040, 0.0, 0.0],
            [0.0010, 0.0020, 0.0],
        ];
        let g = VoxelGrid::new(&pts, 0.003);
        assert_eq!(g.voxel_of, vec![0, 0, 1, 0]);
        assert_eq!(g.counts, vec![3, 1]);
        assert!(
            (g.centroids[0][0] - 0.001).abs() < 1e-7
                && (g.centroids[0][1] - 0.002 / 3.0).abs() < 1e-7
        );
        assert_eq!(g.centroids[1], [0.004, 0.0, 0.0]);
    }

    #[test]
    fn density_no_longer_matters() {
        // The same 3 cm square seen at 0.5 mm and at 1.5 mm spacing: the same voxels.
        let square = |step: f32| -> Vec<[f32; 3]> {
            let n = (0.03 / step) as usize;
            (0..n)
                .flat_map(|i| (0..n).map(move |j| [i as f32 * step, j as f32 * step, 0.0]))
                .collect()
        };
        let fine = voxel_downsample(&square(0.0005), 0.003).len();
        let coarse = voxel_downsample(&square(0.0015), 0.003).len();
        assert_eq!(fine, 100);
        assert_eq!(coarse, 100);
    }
}
