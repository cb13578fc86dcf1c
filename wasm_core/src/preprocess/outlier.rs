//! Removing stray points: PCL's statistical outlier removal and an axis-aligned crop.

use super::neighbors::KdTree;

/// PCL's StatisticalOutlierRemoval: for each point, the mean distance to its `k` nearest
/// neighbours; points whose mean exceeds the global mean by more than `std_ratio` standard
/// deviations are outliers. Returns the indices kept, in order. Clouds with `≤ k` points are kept
/// whole.
pub fn statistical_outlier_removal(points: &[[f32; 3]], k: usize, std_ratio: f32) -> Vec<usize> {
    let n = points.len();
    if n <= k || k == 0 {
        return (0..n).collect();
    }
    let tree = KdTree::new(points);
    let means: Vec<f64> = points
        .iter()
        .map(|p| {
            let nn = tree.nearest(p, k + 1);
            // The nearest is the point itself (distance 0) — skip it.
            nn.iter()
                .skip(1)
                .map(|x| f64::from(x.1).sqrt())
                .sum::<f64>()
                / k as f64
        })
        .collect();
    let mu = means.iter().sum::<f64>() / n as f64;
    let var = means.iter().map(|m| (m - mu).powi(2)).sum::<f64>() / (n as f64 - 1.0).max(1.0);
    let thresh = mu + f64::from(std_ratio) * var.sqrt();
    (0..n).filter(|&i| means[i] <= thresh).collect()
}

/// Indices of the points inside the box `[lo, hi]` (inclusive).
pub fn crop_box(points: &[[f32; 3]], lo: [f32; 3], hi: [f32; 3]) -> Vec<usize> {
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]))
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn far_points_are_removed_and_the_cluster_kept() {
        let mut r = SplitMix64::new(5);
        let mut pts: Vec<[f32; 3]> = (0..500)
            .map(|_| {
                [
                    r.normal() as f32 * 0.01,
                    r.normal() as f32 * 0.01,
                    r.normal() as f32 * 0.01,
                ]
            })
            .collect();
        pts.push([1.0, 1.0, 1.0]);
        pts.push([-2.0, 0.0, 0.5]);
        let kept = statistical_outlier_removal(&pts, 8, 2.0);
        assert!(!kept.contains(&500) && !kept.contains(&501));
        assert!(kept.len() >= 480, "kept {}", kept.len());
    }

    #[test]
    fn tiny_clouds_are_kept_whole() {
        assert_eq!(
            statistical_outlier_removal(&[[0.0; 3], [9.0; 3]], 8, 1.0),
            vec![0, 1]
        );
    }

    #[test]
    fn crop_is_inclusive() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [1.5, 0.0, 0.0]];
        assert_eq!(crop_box(&pts, [0.0; 3], [1.0; 3]), vec![0, 1]);
    }
}
