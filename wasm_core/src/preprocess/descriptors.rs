//! Rotation-invariant per-point shape descriptors and a cloud's principal axes.
//!
//! The visual affordance network sees randomly rotated partial views; raw coordinates change with
//! every rotation, so the lite network also gets, per point, quantities that do not: where the point
//! sits in the cloud (distance from the centroid and from the major axis, absolute principal
//! coordinates) and the shape of its neighbourhood (linearity, planarity, scattering of the local
//! covariance, the normal's angle to the radial direction, the neighbourhood's extent). They are
//! the classic eigenvalue features of point-cloud segmentation (Weinmann et al. 2015).

use super::KdTree;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Descriptors per point, see [`point_descriptors`].
pub const DESCRIPTORS: usize = 10;

/// A cloud's mean and principal axes (largest variance first), each axis' sign chosen so the third
/// moment along it is positive. `None` for an empty cloud.
pub fn principal_axes(points: &[[f32; 3]]) -> Option<(Vector3<f32>, [Vector3<f32>; 3])> {
    if points.is_empty() {
        return None;
    }
    let mean = centroid(points.iter().map(|p| Vector3::from(*p)));
    let eig = SymmetricEigen::new(covariance(points.iter().map(|p| Vector3::from(*p)), &mean));
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let axis = |k: usize| {
        let e: Vector3<f32> = eig.eigenvectors.column(order[k]).into();
        let m3: f32 = points
            .iter()
            .map(|p| (Vector3::from(*p) - mean).dot(&e).powi(3))
            .sum();
        if m3 < 0.0 {
            -e
        } else {
            e
        }
    };
    Some((mean, [axis(0), axis(1), axis(2)]))
}

fn centroid(points: impl ExactSizeIterator<Item = Vector3<f32>>) -> Vector3<f32> {
    let n = points.len().max(1) as f32;
    points.fold(Vector3::zeros(), |a, p| a + p) / n
}

fn covariance(
    points: impl ExactSizeIterator<Item = Vector3<f32>>,
    mean: &Vector3<f32>,
) -> Matrix3<f32> {
    let n = points.len().max(1) as f32;
    points.fold(Matrix3::zeros(), |a, p| {
        let d = p - mean;
        a + d * d.transpose()
    }) / n
}

/// Per point of `points` (centred and scaled to unit radius), with `k` nearest neighbours:
/// `[|p − c|, |x′|, |y′|, |z′|, distance from the major axis, linearity, planarity, scattering,
/// |normal · radial|, 10 × local extent]`, where `c` is the centroid and `x′, y′, z′` the principal
/// coordinates. Every entry is unchanged by rotating or reflecting the cloud.
pub fn point_descriptors(points: &[[f32; 3]], k: usize) -> Vec<[f32; DESCRIPTORS]> {
    let Some((mean, axes)) = principal_axes(points) else {
        return Vec::new();
    };
    let tree = KdTree::new(points);
    points
        .iter()
        .map(|p| {
            let v = Vector3::from(*p);
            let d = v - mean;
            let c = [d.dot(&axes[0]), d.dot(&axes[1]), d.dot(&axes[2])];
            let nn: Vec<Vector3<f32>> = tree
                .nearest(p, k.max(3))
                .iter()
                .map(|(i, _)| Vector3::from(points[*i]))
                .collect();
            let local_mean = centroid(nn.iter().copied());
            let eig = SymmetricEigen::new(covariance(nn.iter().copied(), &local_mean));
            let mut order = [0usize, 1, 2];
            order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
            let l = order.map(|i| eig.eigenvalues[i].max(0.0));
            let normal: Vector3<f32> = eig.eigenvectors.column(order[2]).into();
            let (lin, pla, sca) = if l[0] > 1e-12 {
                ((l[0] - l[1]) / l[0], (l[1] - l[2]) / l[0], l[2] / l[0])
            } else {
                (0.0, 0.0, 0.0)
            };
            let r = d.norm();
            let radial = if r > 1e-9 {
                normal.dot(&d).abs() / r
            } else {
                0.0
            };
            [
                r,
                c[0].abs(),
                c[1].abs(),
                c[2].abs(),
                (c[1] * c[1] + c[2] * c[2]).sqrt(),
                lin,
                pla,
                sca,
                radial,
                10.0 * (l[0] + l[1] + l[2]).sqrt(),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    fn blob() -> Vec<[f32; 3]> {
        let mut rng = crate::rng::SplitMix64::new(3);
        (0..300)
            .map(|i| {
                let t = i as f32 / 300.0;
                // An elongated, lopsided cloud: a line with a bump, so every axis is defined.
                [
                    2.0 * t - 1.0,
                    0.3 * (t * 9.0).sin() + 0.05 * rng.next_f64() as f32,
                    0.1 * t * t + 0.05 * rng.next_f64() as f32,
                ]
            })
            .collect()
    }

    #[test]
    fn descriptors_do_not_change_under_rotation_or_reflection() {
        let pts = blob();
        let a = point_descriptors(&pts, 12);
        let rot =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -1.0, 0.5)), 1.1);
        let moved: Vec<[f32; 3]> = pts
            .iter()
            .map(|p| {
                let q = rot * Vector3::from(*p);
                [-q.x, q.y, q.z]
            })
            .collect();
        let b = point_descriptors(&moved, 12);
        assert_eq!(a.len(), pts.len());
        for (x, y) in a.iter().zip(&b) {
            for (u, v) in x.iter().zip(y) {
                assert!((u - v).abs() < 2e-3, "{x:?} vs {y:?}");
            }
        }
    }

    #[test]
    fn a_line_is_linear_and_a_plane_is_planar() {
        let line: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        let d = point_descriptors(&line, 8);
        assert!(d.iter().all(|x| x[5] > 0.99), "{:?}", d[10]);
        let plane: Vec<[f32; 3]> = (0..400)
            .map(|i| [(i % 20) as f32 * 0.01, (i / 20) as f32 * 0.01, 0.0])
            .collect();
        let d = point_descriptors(&plane, 12);
        // Interior points: flat neighbourhoods, normal along z, orthogonal to the in-plane radius.
        let mid = &d[10 * 20 + 10];
        assert!(mid[7] < 1e-3 && mid[6] > 0.5, "{mid:?}");
        assert!(mid[8] < 1e-3, "{mid:?}");
        assert!(point_descriptors(&[], 8).is_empty());
    }
}
