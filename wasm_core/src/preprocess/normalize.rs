//! Centre-and-scale normalisation, with the inverse kept so grasps found on the normalised cloud
//! go back to the camera frame.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

/// `p_norm = (p - centre) / scale`; the inverse is `p = p_norm · scale + centre`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// The cloud's mean before normalisation.
    pub centre: [f32; 3],
    /// The largest distance from the mean (the cloud's radius); 1 for degenerate clouds.
    pub scale: f32,
}

impl Normalization {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        centre: [0.0; 3],
        scale: 1.0,
    };

    /// Fit to a cloud: centre on the mean, scale to unit radius.
    pub fn fit(points: &[[f32; 3]]) -> Self {
        let Some(c) = crate::PointCloud::from_points(points.to_vec()).centroid() else {
            return Self::IDENTITY;
        };
        let r = points
            .iter()
            .map(|p| crate::cloud::dist2(p, &c))
            .fold(0.0f32, f32::max)
            .sqrt();
        Self {
            centre: c,
            scale: if r > f32::EPSILON { r } else { 1.0 },
        }
    }

    /// Fit to a cloud, centring on the mean but keeping metric units (scale 1).
    pub fn centre_only(points: &[[f32; 3]]) -> Self {
        Self {
            scale: 1.0,
            ..Self::fit(points)
        }
    }

    /// Map a point into the normalised frame.
    pub fn apply(&self, p: &[f32; 3]) -> [f32; 3] {
        [0, 1, 2].map(|k| (p[k] - self.centre[k]) / self.scale)
    }

    /// Map a point back from the normalised frame.
    pub fn invert(&self, p: &[f32; 3]) -> [f32; 3] {
        [0, 1, 2].map(|k| p[k] * self.scale + self.centre[k])
    }

    /// Map every point into the normalised frame.
    pub fn apply_all(&self, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
        points.iter().map(|p| self.apply(p)).collect()
    }

    /// A pose found in the normalised frame, expressed in the original frame: the rotation is
    /// unchanged, the position is scaled and shifted back.
    pub fn invert_pose(&self, pose: &Isometry3<f32>) -> Isometry3<f32> {
        let t = pose.translation.vector * self.scale + Vector3::from(self.centre);
        Isometry3::from_parts(Translation3::from(t), pose.rotation)
    }

    /// A pose in the original frame, expressed in the normalised frame.
    pub fn apply_pose(&self, pose: &Isometry3<f32>) -> Isometry3<f32> {
        let v = pose.translation.vector;
        let p = self.apply(&[v.x, v.y, v.z]);
        Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), pose.rotation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn normalised_cloud_has_zero_mean_and_unit_radius() {
        let pts = vec![
            [1.0, 2.0, 3.0],
            [3.0, 2.0, 3.0],
            [2.0, 4.0, 3.0],
            [2.0, 0.0, 3.0],
        ];
        let n = Normalization::fit(&pts);
        let q = n.apply_all(&pts);
        let c = crate::PointCloud::from_points(q.clone())
            .centroid()
            .unwrap();
        assert!(c.iter().all(|v| v.abs() < 1e-6));
        let r = q
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
            .fold(0.0, f32::max);
        assert!((r - 1.0).abs() < 1e-6);
        for p in &pts {
            let back = n.invert(&n.apply(p));
            assert!((0..3).all(|k| (back[k] - p[k]).abs() < 1e-6));
        }
    }

    #[test]
    fn pose_round_trip() {
        let n = Normalization {
            centre: [0.5, -1.0, 2.0],
            scale: 0.1,
        };
        let pose = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let back = n.invert_pose(&n.apply_pose(&pose));
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-5);
        assert_eq!(back.rotation, pose.rotation);
    }

    #[test]
    fn degenerate_clouds_get_identity_scale() {
        assert_eq!(Normalization::fit(&[]), Normalization::IDENTITY);
        assert_eq!(Normalization::fit(&[[2.0; 3]]).scale, 1.0);
    }
}
