//! Approach cones: the directions a robot's gripper can come in from.
//!
//! An arm reaches an object from its own side: a grasp whose approach axis (the gripper's +z, see
//! [`super::panda`]) points back at the robot, up from under a table or out of a wall is one it
//! cannot carry out, however well it would hold. An [`ApproachCone`] keeps the grasps whose
//! approach axis lies within `max_angle` of a direction in the cloud's frame: `[0, 0, 1]` in a
//! camera's optical frame is "coming in the way the camera looks", the side a camera mounted on
//! or beside the arm sees. Detection drops the candidates outside it before the evaluator scores
//! them ([`crate::pipeline::DetectOptions::approach`]), so further draws refill the ranking.

use nalgebra::{Isometry3, Unit, Vector3};

/// Why an approach cone was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ApproachError {
    /// The direction is zero or not finite.
    #[error("the approach direction must be a finite non-zero vector, not {0:?}")]
    Direction([f32; 3]),
    /// The angle is not in (0°, 180°].
    #[error("the approach cone's max_angle_deg must be in (0, 180], not {0}")]
    Angle(f32),
}

/// The approach directions a grasp may have: within `max_angle` of `direction`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachCone {
    direction: Unit<Vector3<f32>>,
    max_angle_deg: f32,
    cos_max: f32,
}

impl ApproachCone {
    /// The cone about `direction` (any length, the cloud's frame) of half-angle `max_angle_deg`
    /// degrees (0 < angle ≤ 180; 180 admits every grasp).
    pub fn new(direction: [f32; 3], max_angle_deg: f32) -> Result<Self, ApproachError> {
        let v = Vector3::from(direction);
        if !v.iter().all(|c| c.is_finite()) || v.norm() < 1e-6 {
            return Err(ApproachError::Direction(direction));
        }
        if !(max_angle_deg > 0.0 && max_angle_deg <= 180.0) {
            return Err(ApproachError::Angle(max_angle_deg));
        }
        Ok(Self {
            direction: Unit::new_normalize(v),
            max_angle_deg,
            cos_max: max_angle_deg.to_radians().cos(),
        })
    }

    /// The cone's axis, unit length.
    pub fn direction(&self) -> [f32; 3] {
        self.direction.into_inner().into()
    }

    /// The cone's half-angle in degrees.
    pub fn max_angle_deg(&self) -> f32 {
        self.max_angle_deg
    }

    /// The angle in degrees between `pose`'s approach axis and the cone's axis.
    pub fn angle_deg(&self, pose: &Isometry3<f32>) -> f32 {
        self.cos_of(pose).clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// Whether `pose`'s approach axis lies inside the cone (its edge included).
    pub fn admits(&self, pose: &Isometry3<f32>) -> bool {
        self.max_angle_deg >= 180.0 || self.cos_of(pose) >= self.cos_max - 1e-6
    }

    fn cos_of(&self, pose: &Isometry3<f32>) -> f32 {
        (pose.rotation * Vector3::z()).dot(&self.direction)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// A pose at `t` whose approach axis is turned `deg` degrees about x from +z.
    fn tilted(deg: f32, t: [f32; 3]) -> Isometry3<f32> {
        Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), deg.to_radians()),
        )
    }

    #[test]
    fn admits_approaches_within_the_angle_wherever_the_grasp_sits() {
        let cone = ApproachCone::new([0.0, 0.0, 2.0], 45.0).unwrap();
        assert_eq!(cone.direction(), [0.0, 0.0, 1.0]);
        for t in [[0.0; 3], [1.0, -2.0, 0.5]] {
            assert!(cone.admits(&tilted(0.0, t)));
            assert!(cone.admits(&tilted(44.0, t)));
            assert!(cone.admits(&tilted(-44.0, t)));
            assert!(!cone.admits(&tilted(46.0, t)));
            assert!(!cone.admits(&tilted(180.0, t)));
        }
        assert!((cone.angle_deg(&tilted(30.0, [0.0; 3])) - 30.0).abs() < 1e-3);
        // The gripper's turn about its own approach axis does not matter.
        let spun = tilted(40.0, [0.0; 3])
            * Isometry3::rotation(Vector3::z() * std::f32::consts::FRAC_PI_2);
        assert!(cone.admits(&spun));
    }

    #[test]
    fn a_cone_of_180_degrees_admits_every_grasp_and_other_axes_work() {
        let all = ApproachCone::new([1.0, 0.0, 0.0], 180.0).unwrap();
        assert!(all.admits(&tilted(180.0, [0.0; 3])));
        // +z turned +90° about x points along −y.
        let side = ApproachCone::new([0.0, -1.0, 0.0], 10.0).unwrap();
        assert!(side.admits(&tilted(90.0, [0.0; 3])));
        assert!(!side.admits(&tilted(-90.0, [0.0; 3])));
    }

    #[test]
    fn bad_directions_and_angles_are_typed_errors() {
        for d in [[0.0; 3], [f32::NAN, 0.0, 1.0], [f32::INFINITY, 0.0, 0.0]] {
            assert!(matches!(
                ApproachCone::new(d, 45.0),
                Err(ApproachError::Direction(_))
            ));
        }
        for a in [0.0, -5.0, 180.5, f32::NAN] {
            assert!(matches!(
                ApproachCone::new([0.0, 0.0, 1.0], a),
                Err(ApproachError::Angle(_))
            ));
        }
    }
}
