//! The robot's base frame: where the camera sits on the robot (its hand-eye calibration), so
//! that what the bridge sends the robot is in the frame the arm plans in, and the directions the
//! arm can reach are given in it.
//!
//! `[robot]` in the bridge's configuration (all optional; without `base_frame` nothing is
//! transformed and everything goes out in the camera cloud's own frame):
//!
//! ```toml
//! [robot]
//! base_frame = "panda_link0"                  # the frame_id of what goes out
//! camera_frame = "camera_depth_optical_frame" # clouds in another frame are refused ("": any)
//! camera_position = [0.45, 0.0, 0.80]         # the camera frame's origin in base_frame, metres
//! camera_orientation_xyzw = [1.0, 0.0, 0.0, 0.0]  # its rotation in base_frame (here: looking down)
//! ```
//!
//! The numbers are those `ros2 run tf2_ros static_transform_publisher --x … --qw …
//! --frame-id <base_frame> --child-frame-id <camera_frame>` takes, and `ros2 run tf2_ros
//! tf2_echo <base_frame> <camera_frame>` prints: the camera's pose in the base frame.
//!
//! With a base frame, the selected grasp (`PoseStamped` and its JSON detail) and everything
//! headless mode publishes (`PoseArray`, the JSON grasp set, the heatmap cloud, the gripper
//! markers) are in it, and the approach cones of `[headless.approach]` and `[viser.approach]` are
//! given in it too (turned into the camera's frame for each detection). The browser and viser
//! views stay in the camera's frame.

use crate::ros2::pointcloud2::Header;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
#[cfg(feature = "headless")]
use tograsp_core::api::ApproachRequest;
use tograsp_core::grasp::Grasp;

/// Longest frame id accepted, bytes (the same bound as the grasp contract's).
pub const MAX_FRAME_ID: usize = 256;

/// How far a configured quaternion's norm may be from 1 (it is then normalised): four decimals,
/// as people copy them from `tf2_echo`, are well inside.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

/// `[robot]`: the base frame and the camera's pose in it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// The frame what goes to the robot is in (e.g. `panda_link0`); `""` (default): the camera
    /// cloud's own frame, no transform.
    pub base_frame: String,
    /// The cloud frame the calibration holds for; a cloud whose `frame_id` differs is refused.
    /// `""` (default): any.
    pub camera_frame: String,
    /// The camera frame's origin in the base frame, metres.
    pub camera_position: [f64; 3],
    /// The camera frame's rotation in the base frame, a unit quaternion x, y, z, w.
    pub camera_orientation_xyzw: [f64; 4],
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            base_frame: String::new(),
            camera_frame: String::new(),
            camera_position: [0.0; 3],
            camera_orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

/// Why a `[robot]` section or a cloud's frame was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotFrameError {
    /// A frame name is empty where one is needed, or too long.
    #[error("[robot] {field} must be 1 to {MAX_FRAME_ID} bytes, not {value:?}")]
    BadFrameName {
        /// The setting.
        field: &'static str,
        /// Its value.
        value: String,
    },
    /// The camera's pose is set but not the frame it is in.
    #[error("[robot] sets the camera's pose or frame but no base_frame to put grasps in")]
    NoBaseFrame,
    /// The position has a NaN or infinite coordinate.
    #[error("[robot] camera_position must be finite metres, not {0:?}")]
    BadPosition([f64; 3]),
    /// The orientation is not a unit quaternion.
    #[error("[robot] camera_orientation_xyzw must be a unit quaternion [x, y, z, w], not {0:?}")]
    BadOrientation([f64; 4]),
    /// A cloud (or a grasp on it) is in another frame than the calibration's.
    #[error("the cloud is in frame {cloud:?}, but [robot] gives the pose of {camera:?}")]
    OtherFrame {
        /// The cloud's frame.
        cloud: String,
        /// The calibrated camera frame.
        camera: String,
    },
}

/// A checked `[robot]`: grasps, points and headers from the camera's frame into the base frame,
/// and directions from the base frame into the camera's.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFrame {
    base_frame: String,
    camera_frame: Option<String>,
    camera_in_base: Isometry3<f64>,
}

/// `xyzw` as a rotation, normalised, where its norm is within [`QUATERNION_NORM_TOLERANCE`] of
/// 1 (as tf2 takes quaternions); `None` otherwise.
pub(crate) fn unit_quaternion(xyzw: [f64; 4]) -> Option<UnitQuaternion<f64>> {
    let [x, y, z, w] = xyzw;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    (norm.is_finite() && (norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE)
        .then(|| UnitQuaternion::from_quaternion(q))
}

fn frame_name(field: &'static str, value: &str) -> Result<(), RobotFrameError> {
    if value.is_empty() || value.len() > MAX_FRAME_ID {
        return Err(RobotFrameError::BadFrameName {
            field,
            value: value.into(),
        });
    }
    Ok(())
}

impl RobotFrame {
    /// Check `cfg`: `None` when it names no base frame (and sets nothing else).
    pub fn from_config(cfg: &RobotConfig) -> Result<Option<Self>, RobotFrameError> {
        if cfg.base_frame.is_empty() {
            return if *cfg == RobotConfig::default() {
                Ok(None)
            } else {
                Err(RobotFrameError::NoBaseFrame)
            };
        }
        frame_name("base_frame", &cfg.base_frame)?;
        if !cfg.camera_frame.is_empty() {
            frame_name("camera_frame", &cfg.camera_frame)?;
        }
        let [x, y, z] = cfg.camera_position;
        if !cfg.camera_position.iter().all(|v| v.is_finite()) {
            return Err(RobotFrameError::BadPosition(cfg.camera_position));
        }
        let rotation = unit_quaternion(cfg.camera_orientation_xyzw)
            .ok_or(RobotFrameError::BadOrientation(cfg.camera_orientation_xyzw))?;
        Ok(Some(Self {
            base_frame: cfg.base_frame.clone(),
            camera_frame: (!cfg.camera_frame.is_empty()).then(|| cfg.camera_frame.clone()),
            camera_in_base: Isometry3::from_parts(Translation3::new(x, y, z), rotation),
        }))
    }

    /// The frame what goes to the robot is in.
    pub fn base_frame(&self) -> &str {
        &self.base_frame
    }

    /// The camera frame's pose in the base frame.
    pub fn camera_in_base(&self) -> Isometry3<f64> {
        self.camera_in_base
    }

    /// Whether a cloud in `frame_id` is one the calibration holds for.
    pub fn check_cloud(&self, frame_id: &str) -> Result<(), RobotFrameError> {
        match &self.camera_frame {
            Some(camera) if camera != frame_id => Err(RobotFrameError::OtherFrame {
                cloud: frame_id.into(),
                camera: camera.clone(),
            }),
            _ => Ok(()),
        }
    }

    /// A grasp on a camera cloud, in the base frame (width, score and task as they were).
    pub fn grasp_in_base(&self, g: &Grasp) -> Grasp {
        let pose: Isometry3<f64> = self.camera_in_base * g.pose.cast::<f64>();
        Grasp {
            pose: pose.cast::<f32>(),
            ..*g
        }
    }

    /// A camera-frame point in the base frame.
    pub fn point_in_base(&self, p: [f32; 3]) -> [f32; 3] {
        let q = self.camera_in_base * Point3::from(p.map(f64::from));
        [q.x, q.y, q.z].map(|v| v as f32)
    }

    /// A base-frame direction in the camera's frame.
    pub fn direction_in_camera(&self, d: [f32; 3]) -> [f32; 3] {
        let v = self
            .camera_in_base
            .rotation
            .inverse_transform_vector(&Vector3::from(d.map(f64::from)));
        [v.x, v.y, v.z].map(|c| c as f32)
    }

    /// An approach cone given in the base frame, about the same directions in the camera's.
    #[cfg(feature = "headless")]
    pub fn approach_in_camera(&self, cone: ApproachRequest) -> ApproachRequest {
        ApproachRequest {
            direction: self.direction_in_camera(cone.direction),
            ..cone
        }
    }

    /// A configured cone (`[headless.approach]`, `[viser.approach]`) for the detector, which
    /// takes it in the camera's frame: given in the base frame where there is a `robot`.
    #[cfg(feature = "headless")]
    pub fn cone_for_camera(
        robot: Option<&Self>,
        cone: Option<ApproachRequest>,
    ) -> Option<ApproachRequest> {
        cone.map(|c| robot.map_or(c, |r| r.approach_in_camera(c)))
    }

    /// A camera cloud's header for data put in the base frame: the same stamp, the base frame.
    pub fn header_in_base(&self, h: &Header) -> Header {
        Header {
            frame_id: self.base_frame.clone(),
            ..h.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tograsp_core::grasp::Task;

    /// A camera 0.8 m over the base's (0.45, 0, 0), looking straight down: a half turn about x.
    fn overhead() -> RobotConfig {
        RobotConfig {
            base_frame: "panda_link0".into(),
            camera_frame: "camera_depth_optical_frame".into(),
            camera_position: [0.45, 0.0, 0.8],
            camera_orientation_xyzw: [1.0, 0.0, 0.0, 0.0],
        }
    }

    fn frame(cfg: &RobotConfig) -> RobotFrame {
        RobotFrame::from_config(cfg)
            .expect("valid")
            .expect("a base frame")
    }

    fn close(a: [f32; 3], b: [f32; 3]) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5)
    }

    #[test]
    fn no_base_frame_means_no_transform_and_a_half_set_section_is_refused() {
        assert_eq!(RobotFrame::from_config(&RobotConfig::default()), Ok(None));
        let orphan = RobotConfig {
            base_frame: String::new(),
            ..overhead()
        };
        assert_eq!(
            RobotFrame::from_config(&orphan),
            Err(RobotFrameError::NoBaseFrame)
        );
    }

    #[test]
    fn a_grasp_seen_from_an_overhead_camera_comes_down_onto_the_table_in_the_base_frame() {
        let robot = frame(&overhead());
        // Half a metre in front of the camera, approaching the way the camera looks (+z), the
        // fingers closing along the camera's x.
        let g = Grasp {
            pose: Isometry3::translation(0.1, 0.05, 0.5),
            width: 0.04,
            score: 0.9,
            task: Task::Pour,
        };
        let b = robot.grasp_in_base(&g);
        let t = b.pose.translation.vector;
        assert!(close([t.x, t.y, t.z], [0.55, -0.05, 0.3]), "{t:?}");
        let approach = b.pose.rotation * Vector3::z();
        let closing = b.pose.rotation * Vector3::x();
        assert!(
            (approach - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-6,
            "down"
        );
        assert!((closing - Vector3::x()).norm() < 1e-6);
        assert_eq!((b.width, b.score, b.task), (0.04, 0.9, Task::Pour));
        assert!(close(
            robot.point_in_base([0.1, 0.05, 0.5]),
            [0.55, -0.05, 0.3]
        ));
    }

    #[test]
    fn points_and_grasps_follow_one_rigid_motion_and_directions_go_back_by_its_inverse() {
        // A camera turned 30° about z and 60° about the turned x, somewhere off the base.
        let rot = UnitQuaternion::from_euler_angles(60f64.to_radians(), 0.0, 30f64.to_radians());
        let q = rot.coords; // x, y, z, w
        let robot = frame(&RobotConfig {
            camera_position: [0.3, -0.2, 0.6],
            camera_orientation_xyzw: [q.x, q.y, q.z, q.w],
            ..overhead()
        });
        let m = robot.camera_in_base().to_homogeneous();
        let p = [0.02f32, -0.1, 0.7];
        let by_matrix = m * nalgebra::Vector4::new(0.02, -0.1, 0.7, 1.0);
        assert!(close(
            robot.point_in_base(p),
            [by_matrix.x, by_matrix.y, by_matrix.z].map(|v| v as f32)
        ));
        // The grasp's origin goes where its point goes; its approach turns like a direction.
        let g = Grasp {
            pose: Isometry3::new(
                nalgebra::Vector3::new(0.02, -0.1, 0.7),
                nalgebra::Vector3::new(0.3, -0.4, 0.2),
            ),
            width: 0.05,
            score: 0.5,
            task: Task::Grasp,
        };
        let b = robot.grasp_in_base(&g);
        let t = b.pose.translation.vector;
        assert!(close([t.x, t.y, t.z], robot.point_in_base(p)));
        let approach = b.pose.rotation * Vector3::z();
        let camera_approach = g.pose.rotation * Vector3::z();
        let back = robot.direction_in_camera([approach.x, approach.y, approach.z]);
        assert!(close(
            back,
            [camera_approach.x, camera_approach.y, camera_approach.z]
        ));
    }

    #[cfg(feature = "headless")]
    #[test]
    fn a_base_frame_cone_turns_into_the_same_directions_in_the_cameras_frame() {
        let rot = UnitQuaternion::from_euler_angles(60f64.to_radians(), 0.0, 30f64.to_radians());
        let q = rot.coords;
        let robot = frame(&RobotConfig {
            camera_orientation_xyzw: [q.x, q.y, q.z, q.w],
            ..overhead()
        });
        let cone = robot.approach_in_camera(ApproachRequest {
            direction: [0.0, 0.0, -1.0],
            max_angle_deg: 40.0,
        });
        assert_eq!(cone.max_angle_deg, 40.0);
        let down = rot.inverse_transform_vector(&-Vector3::z());
        assert!(close(
            cone.direction,
            [down.x, down.y, down.z].map(|v| v as f32)
        ));
    }

    #[test]
    fn a_quaternion_copied_to_four_decimals_is_normalised_and_a_wrong_one_refused() {
        let copied = RobotConfig {
            camera_orientation_xyzw: [0.0, 0.0, 0.2588, 0.9659], // 30° about z
            ..overhead()
        };
        let r = frame(&copied).camera_in_base().rotation;
        assert!((r.quaternion().norm() - 1.0).abs() < 1e-12);
        for bad in [
            [0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 2.0],
            [f64::NAN, 0.0, 0.0, 1.0],
            [0.5, 0.5, 0.5, 0.0],
        ] {
            let cfg = RobotConfig {
                camera_orientation_xyzw: bad,
                ..overhead()
            };
            assert!(
                matches!(
                    RobotFrame::from_config(&cfg),
                    Err(RobotFrameError::BadOrientation(q)) if q[1..] == bad[1..]
                ),
                "{bad:?}"
            );
        }
        let lost = RobotConfig {
            camera_position: [0.0, f64::INFINITY, 0.0],
            ..overhead()
        };
        assert!(matches!(
            RobotFrame::from_config(&lost),
            Err(RobotFrameError::BadPosition(_))
        ));
        let long = RobotConfig {
            base_frame: "b".repeat(MAX_FRAME_ID + 1),
            ..overhead()
        };
        assert!(matches!(
            RobotFrame::from_config(&long),
            Err(RobotFrameError::BadFrameName {
                field: "base_frame",
                ..
            })
        ));
    }

    #[test]
    fn clouds_in_another_frame_are_refused_unless_any_frame_is_allowed() {
        let robot = frame(&overhead());
        assert_eq!(robot.check_cloud("camera_depth_optical_frame"), Ok(()));
        assert_eq!(
            robot.check_cloud("camera_color_optical_frame"),
            Err(RobotFrameError::OtherFrame {
                cloud: "camera_color_optical_frame".into(),
                camera: "camera_depth_optical_frame".into(),
            })
        );
        let any = frame(&RobotConfig {
            camera_frame: String::new(),
            ..overhead()
        });
        assert_eq!(any.check_cloud("whatever"), Ok(()));
        let h = Header {
            sec: 12,
            nanosec: 34,
            frame_id: "camera_depth_optical_frame".into(),
        };
        let moved = robot.header_in_base(&h);
        assert_eq!(
            (moved.sec, moved.nanosec, moved.frame_id.as_str()),
            (12, 34, "panda_link0")
        );
    }
}
