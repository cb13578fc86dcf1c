//! The grasp model: tasks and object categories, a grasp (SE(3) pose + width + score + task),
//! Franka Panda geometry, and the JSON schema grasps are exchanged in.
//!
//! Frame convention (ACRONYM / 6-DOF GraspNet, Franka Panda): the grasp pose maps gripper
//! coordinates to object (or camera) coordinates; the gripper origin is at the hand base, +z is the
//! approach direction, and the fingers open along ±x. See [`panda`].

pub mod approach;
pub mod json;
pub mod panda;
mod task;

pub use approach::{ApproachCone, ApproachError};
pub use task::{Category, Task, UnknownName};

use nalgebra::{Isometry3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// One 6-DoF parallel-jaw grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Gripper frame → object/camera frame.
    pub pose: Isometry3<f32>,
    /// Finger opening in metres (0 to [`panda::MAX_WIDTH`]).
    pub width: f32,
    /// Ranking score in [0, 1]; higher is better.
    pub score: f32,
    /// The task this grasp serves.
    pub task: Task,
}

/// Why a 4×4 matrix is not a grasp pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// A matrix entry is NaN or infinite.
    #[error("matrix has non-finite entries")]
    NonFinite,
    /// The bottom row is not `[0 0 0 1]`.
    #[error("bottom row is not [0 0 0 1]")]
    NotHomogeneous,
    /// The rotation block is not orthonormal with determinant +1 (within tolerance).
    #[error("rotation block is not a rotation (orthonormality error {0:.3e})")]
    NotRotation(f64),
}

/// A rigid pose from a row-major 4×4 homogeneous matrix (as stored in ACRONYM files), checking
/// that the rotation block is a proper rotation within `1e-3`, then re-orthonormalising it.
pub fn pose_from_matrix(m: &[[f64; 4]; 4]) -> Result<Isometry3<f32>, PoseError> {
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(PoseError::NonFinite);
    }
    if m[3][0].abs() > 1e-9
        || m[3][1].abs() > 1e-9
        || m[3][2].abs() > 1e-9
        || (m[3][3] - 1.0).abs() > 1e-9
    {
        return Err(PoseError::NotHomogeneous);
    }
    let r = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
    let err = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err > 1e-3 || r.determinant() < 0.0 {
        return Err(PoseError::NotRotation(err));
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r)).cast::<f32>();
    Ok(Isometry3::from_parts(
        Translation3::new(m[0][3] as f32, m[1][3] as f32, m[2][3] as f32),
        q,
    ))
}

/// The row-major 4×4 matrix of a pose.
pub fn pose_to_matrix(pose: &Isometry3<f32>) -> [[f32; 4]; 4] {
    let h: Matrix4<f32> = pose.to_homogeneous();
    std::array::from_fn(|i| std::array::from_fn(|j| h[(i, j)]))
}

impl Grasp {
    /// The grasp's [`panda::CONTROL_POINTS`] in the object/camera frame.
    pub fn control_points(&self) -> [[f32; 3]; panda::CONTROL_POINTS.len()] {
        transform_points(&self.pose, &panda::CONTROL_POINTS)
    }

    /// The point between the fingertips' centres ([`panda::MIDDLE_POINT`]), where the object should be.
    pub fn middle_point(&self) -> [f32; 3] {
        middle_point(&self.pose)
    }
}

/// The point between the fingertips' centres ([`panda::MIDDLE_POINT`]) of a gripper at `pose`.
pub fn middle_point(pose: &Isometry3<f32>) -> [f32; 3] {
    let [p] = transform_points(pose, &[panda::MIDDLE_POINT]);
    p
}

/// Apply `pose` to each of `points`.
pub fn transform_points<const N: usize>(
    pose: &Isometry3<f32>,
    points: &[[f32; 3]; N],
) -> [[f32; 3]; N] {
    points.map(|p| {
        let q = pose * Point3::from(p);
        [q.x, q.y, q.z]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_round_trip() {
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -1.0, 2.0),
        );
        let m = pose_to_matrix(&pose);
        let m64 = m.map(|r| r.map(f64::from));
        let back = pose_from_matrix(&m64).unwrap();
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-6);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-5);
    }

    #[test]
    fn rejects_non_poses() {
        let mut m = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert!(pose_from_matrix(&m).is_ok());
        m[0][0] = -1.0; // a reflection
        assert!(matches!(
            pose_from_matrix(&m),
            Err(PoseError::NotRotation(_))
        ));
        m[0][0] = 2.0;
        assert!(matches!(
            pose_from_matrix(&m),
            Err(PoseError::NotRotation(_))
        ));
        m[0][0] = f64::NAN;
        assert_eq!(pose_from_matrix(&m), Err(PoseError::NonFinite));
        m[0][0] = 1.0;
        m[3][0] = 0.5;
        assert_eq!(pose_from_matrix(&m), Err(PoseError::NotHomogeneous));
    }

    #[test]
    fn control_points_follow_the_pose() {
        let g = Grasp {
            pose: Isometry3::translation(1.0, 0.0, 0.0),
            width: 0.04,
            score: 1.0,
            task: Task::Grasp,
        };
        assert_eq!(g.control_points()[0], [1.0, 0.0, 0.0]);
        let m = g.middle_point();
        assert!((m[0] - 1.0).abs() < 1e-6 && (m[2] - panda::MIDDLE_POINT[2]).abs() < 1e-6);
    }
}
