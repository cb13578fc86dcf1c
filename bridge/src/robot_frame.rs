//! The robot's base frame: where the camera sits on the robot (its hand-eye calibration), so
//! that what the bridge sends the robot is in the frame the arm plans in, and the directions the
//! arm can reach are given in it.
//!
//! `[robot]` in the bridge's configuration (all optional; without `base_frame` nothing is
//! transformed and everything goes out in the camera cloud's own frame). A camera fixed in the
//! cell gives its pose:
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
//! A camera on the wrist moves with the arm: `tf = true` takes its pose from the robot's own
//! `/tf` and `/tf_static` instead (see [`crate::tf_in`]), looked up at each cloud's stamp, waiting
//! up to `tf_wait_ms` for `/tf` to reach it, as tf2's message filter does:
//!
//! ```toml
//! [robot]
//! base_frame = "panda_link0"
//! tf = true                 # the cloud's frame_id in base_frame, from /tf and /tf_static
//! tf_wait_ms = 200          # default 200, at most 10000
//! tf_topic = "/tf"          # defaults; a namespaced robot's are e.g. "/robot1/tf"
//! tf_static_topic = "/tf_static"
//! ```
//!
//! With a base frame, the selected grasp (`PoseStamped` and its JSON detail) and everything
//! headless mode publishes (`PoseArray`, the JSON grasp set, the heatmap cloud, the gripper
//! markers) are in it, and the approach cones of `[headless.approach]` and `[viser.approach]` are
//! given in it too (turned into the camera's frame for each detection, with the camera's pose at
//! that cloud's stamp). The browser and viser views stay in the camera's frame.

use crate::ros2::pointcloud2::Header;
use crate::tf_buffer::{TfError, Transforms};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::time::{Duration, Instant};
#[cfg(feature = "headless")]
use tograsp_core::api::ApproachRequest;
use tograsp_core::grasp::Grasp;

/// Longest frame id accepted, bytes (the same bound as the grasp contract's).
pub const MAX_FRAME_ID: usize = 256;

/// How far a configured quaternion's norm may be from 1 (it is then normalised): four decimals,
/// as people copy them from `tf2_echo`, are well inside.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

/// Longest `tf_wait_ms` accepted: a cloud older than this behind `/tf` is a broken robot.
pub const MAX_TF_WAIT_MS: u64 = 10_000;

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
    /// Take the camera's pose from the robot's `/tf` and `/tf_static` at each cloud's stamp (a
    /// camera that moves with the arm) instead of `camera_position` and
    /// `camera_orientation_xyzw`.
    pub tf: bool,
    /// With `tf`: how long to wait for `/tf` to reach a cloud's stamp, milliseconds.
    pub tf_wait_ms: u64,
    /// With `tf`: the robot's moving transforms.
    pub tf_topic: String,
    /// With `tf`: the robot's fixed transforms (transient_local, so they arrive late too).
    pub tf_static_topic: String,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            base_frame: String::new(),
            camera_frame: String::new(),
            camera_position: [0.0; 3],
            camera_orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            tf: false,
            tf_wait_ms: 200,
            tf_topic: "/tf".into(),
            tf_static_topic: "/tf_static".into(),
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
    /// Both a fixed pose and `tf` are set.
    #[error("[robot] takes the camera's pose from camera_position and camera_orientation_xyzw or from tf = true, not both")]
    BothPoses,
    /// `tf_wait_ms` beyond [`MAX_TF_WAIT_MS`].
    #[error("[robot] tf_wait_ms must be at most {MAX_TF_WAIT_MS}, not {0}")]
    BadTfWait(u64),
    /// `tf_wait_ms`, `tf_topic` or `tf_static_topic` set without `tf = true` (which they are for).
    #[error("[robot] sets {0} but not tf = true, so the camera's pose would not come from /tf")]
    TfSettingWithoutTf(&'static str),
    /// A cloud (or a grasp on it) is in another frame than the calibration's.
    #[error("the cloud is in frame {cloud:?}, but [robot] gives the pose of {camera:?}")]
    OtherFrame {
        /// The cloud's frame.
        cloud: String,
        /// The calibrated camera frame.
        camera: String,
    },
    /// The robot's transforms do not place the cloud's frame in the base frame at its stamp.
    #[error("no pose of {cloud:?} in {base:?} at {stamp_ns} ns from the robot's /tf: {source}")]
    NoTransform {
        /// The cloud's frame.
        cloud: String,
        /// The base frame.
        base: String,
        /// The cloud's stamp.
        stamp_ns: i64,
        /// What the transform tree said (boxed: the error stays small).
        source: Box<TfError>,
    },
    /// `tf = true`, but nothing listens to the robot's transforms.
    #[error("[robot] tf = true, but no /tf listener was started")]
    NoTfListener,
}

/// Where the camera's pose in the base frame comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum CameraPose {
    /// A camera fixed in the cell: one pose.
    Fixed(Isometry3<f64>),
    /// A camera that moves with the arm: the robot's transforms at each cloud's stamp.
    Tf(TfSettings),
}

/// Where the robot's transforms come from and how long to wait for them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TfSettings {
    /// The moving transforms' topic (`/tf`).
    pub topic: String,
    /// The fixed transforms' topic (`/tf_static`).
    pub static_topic: String,
    /// How long a lookup waits for `/tf` to reach a cloud's stamp.
    pub wait: Duration,
}

/// A checked `[robot]`: which clouds it holds for and where their camera is.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFrame {
    base_frame: String,
    camera_frame: Option<String>,
    camera: CameraPose,
}

/// The camera's pose in the base frame for one cloud: grasps, points and headers from the
/// camera's frame into the base frame, and directions from the base frame into the camera's.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    base_frame: String,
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
        let default = RobotConfig::default();
        let camera = if cfg.tf {
            if cfg.camera_position != default.camera_position
                || cfg.camera_orientation_xyzw != default.camera_orientation_xyzw
            {
                return Err(RobotFrameError::BothPoses);
            }
            if cfg.tf_wait_ms > MAX_TF_WAIT_MS {
                return Err(RobotFrameError::BadTfWait(cfg.tf_wait_ms));
            }
            CameraPose::Tf(TfSettings {
                topic: cfg.tf_topic.clone(),
                static_topic: cfg.tf_static_topic.clone(),
                wait: Duration::from_millis(cfg.tf_wait_ms),
            })
        } else {
            // A tf setting alone is a forgotten `tf = true`, not a fixed camera.
            for (name, set) in [
                ("tf_wait_ms", cfg.tf_wait_ms != default.tf_wait_ms),
                ("tf_topic", cfg.tf_topic != default.tf_topic),
                (
                    "tf_static_topic",
                    cfg.tf_static_topic != default.tf_static_topic,
                ),
            ] {
                if set {
                    return Err(RobotFrameError::TfSettingWithoutTf(name));
                }
            }
            let [x, y, z] = cfg.camera_position;
            if !cfg.camera_position.iter().all(|v| v.is_finite()) {
                return Err(RobotFrameError::BadPosition(cfg.camera_position));
            }
            let rotation = unit_quaternion(cfg.camera_orientation_xyzw)
                .ok_or(RobotFrameError::BadOrientation(cfg.camera_orientation_xyzw))?;
            CameraPose::Fixed(Isometry3::from_parts(Translation3::new(x, y, z), rotation))
        };
        Ok(Some(Self {
            base_frame: cfg.base_frame.clone(),
            camera_frame: (!cfg.camera_frame.is_empty()).then(|| cfg.camera_frame.clone()),
            camera,
        }))
    }

    /// The frame what goes to the robot is in.
    pub fn base_frame(&self) -> &str {
        &self.base_frame
    }

    /// Where the camera's pose comes from.
    pub fn camera(&self) -> &CameraPose {
        &self.camera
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

    /// The camera's pose for a cloud with `header`: the fixed one, or `transforms`' pose of the
    /// cloud's frame in the base frame at its stamp (waiting as `[robot]` says).
    pub fn place(
        &self,
        header: &Header,
        transforms: Option<&dyn Transforms>,
    ) -> Result<Placement, RobotFrameError> {
        self.place_by(header, transforms, None)
    }

    /// As [`Self::place`], but a lookup waits for `/tf` only until `deadline` where one is given
    /// (a cloud that waited in a queue has had part of its `tf_wait_ms` already).
    pub fn place_by(
        &self,
        header: &Header,
        transforms: Option<&dyn Transforms>,
        deadline: Option<Instant>,
    ) -> Result<Placement, RobotFrameError> {
        self.check_cloud(&header.frame_id)?;
        let camera_in_base = match &self.camera {
            CameraPose::Fixed(pose) => *pose,
            CameraPose::Tf(tf) => {
                let stamp_ns = header.stamp_ns();
                let wait =
                    deadline.map_or(tf.wait, |d| d.saturating_duration_since(Instant::now()));
                transforms
                    .ok_or(RobotFrameError::NoTfListener)?
                    .lookup_within(&self.base_frame, &header.frame_id, stamp_ns, wait)
                    .map_err(|source| RobotFrameError::NoTransform {
                        cloud: header.frame_id.clone(),
                        base: self.base_frame.clone(),
                        stamp_ns,
                        source: Box::new(source),
                    })?
            }
        };
        Ok(Placement {
            base_frame: self.base_frame.clone(),
            camera_in_base,
        })
    }
}

impl Placement {
    /// The frame what goes to the robot is in.
    pub fn base_frame(&self) -> &str {
        &self.base_frame
    }

    /// The camera frame's pose in the base frame.
    pub fn camera_in_base(&self) -> Isometry3<f64> {
        self.camera_in_base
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
    /// takes it in the camera's frame: given in the base frame where the cloud is `placed`.
    #[cfg(feature = "headless")]
    pub fn cone_for_camera(
        placed: Option<&Self>,
        cone: Option<ApproachRequest>,
    ) -> Option<ApproachRequest> {
        cone.map(|c| placed.map_or(c, |p| p.approach_in_camera(c)))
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
            ..RobotConfig::default()
        }
    }

    fn frame(cfg: &RobotConfig) -> RobotFrame {
        RobotFrame::from_config(cfg)
            .expect("valid")
            .expect("a base frame")
    }

    const CAMERA: &str = "camera_depth_optical_frame";

    /// A fixed camera's placement of its own clouds.
    fn placed(cfg: &RobotConfig) -> Placement {
        frame(cfg)
            .place(&Header::at(0, CAMERA), None)
            .expect("a fixed camera")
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
        let robot = placed(&overhead());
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
        let robot = placed(&RobotConfig {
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
        let robot = placed(&RobotConfig {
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
        let r = placed(&copied).camera_in_base().rotation;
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
        let moved = placed(&overhead()).header_in_base(&h);
        assert_eq!(
            (moved.sec, moved.nanosec, moved.frame_id.as_str()),
            (12, 34, "panda_link0")
        );
    }

    /// A wrist camera: `panda_link0` → `panda_hand` moves (two `/tf` samples 1 s apart, the hand
    /// sliding 0.2 m along x and turning a quarter about z), `panda_hand` → the camera is fixed.
    fn wrist() -> (RobotFrame, crate::tf_buffer::TfBuffer) {
        use crate::ros2::pose::Pose;
        use crate::ros2::tf::TransformStamped;
        let robot = frame(&RobotConfig {
            base_frame: "panda_link0".into(),
            camera_frame: CAMERA.into(),
            tf: true,
            ..RobotConfig::default()
        });
        let mut tf = crate::tf_buffer::TfBuffer::new(Duration::from_secs(10));
        let link = |parent: &str, child: &str, sec: i64, position, yaw: f64| TransformStamped {
            header: Header::at(sec * 1_000_000_000, parent),
            child_frame_id: child.into(),
            transform: Pose {
                position,
                orientation_xyzw: [0.0, 0.0, (yaw / 2.0).sin(), (yaw / 2.0).cos()],
            },
        };
        let hand = |sec, x, yaw| link("panda_link0", "panda_hand", sec, [x, 0.0, 0.5], yaw);
        tf.insert(&hand(100, 0.3, 0.0), false).expect("joint");
        tf.insert(&hand(101, 0.5, std::f64::consts::FRAC_PI_2), false)
            .expect("joint");
        tf.insert(&link("panda_hand", CAMERA, 0, [0.0, 0.0, 0.1], 0.0), true)
            .expect("mount");
        (robot, tf)
    }

    #[test]
    fn a_wrist_camera_is_placed_where_the_robots_transforms_put_it_at_each_clouds_stamp() {
        let (robot, tf) = wrist();
        let at = |ns: i64| {
            robot
                .place(&Header::at(ns, CAMERA), Some(&tf))
                .expect("placed")
        };
        let start = at(100_000_000_000);
        let t = start.camera_in_base().translation.vector;
        assert!(close([t.x, t.y, t.z].map(|v| v as f32), [0.3, 0.0, 0.6]));
        assert_eq!(start.base_frame(), "panda_link0");
        // Half way: the hand slid half way and turned an eighth of a turn.
        let half = at(100_500_000_000);
        let t = half.camera_in_base().translation.vector;
        assert!(close([t.x, t.y, t.z].map(|v| v as f32), [0.4, 0.0, 0.6]));
        let turned = half.camera_in_base().rotation.angle();
        assert!(
            (turned - std::f64::consts::FRAC_PI_4).abs() < 1e-9,
            "{turned}"
        );
        let p = [0.1f32, 0.0, 0.0];
        assert!(close(start.point_in_base(p), [0.4, 0.0, 0.6]));
        // At the end the same camera point lands elsewhere in the base frame.
        let end = at(101_000_000_000);
        assert!(close(end.point_in_base(p), [0.5, 0.1, 0.6]));
        // A base-frame direction turns back by the camera's rotation at that stamp.
        assert!(close(
            end.direction_in_camera([0.0, 1.0, 0.0]),
            [1.0, 0.0, 0.0]
        ));
    }

    #[test]
    fn a_wrist_cloud_without_transforms_at_its_stamp_is_refused_with_tf2s_reason() {
        let (robot, tf) = wrist();
        // Before the joint's first sample: tf2's extrapolation error, named with the stamp.
        let early = robot.place(&Header::at(99_000_000_000, CAMERA), Some(&tf));
        assert!(
            matches!(
                &early,
                Err(RobotFrameError::NoTransform {
                    stamp_ns: 99_000_000_000,
                    source,
                    ..
                }) if matches!(**source, TfError::Extrapolation { .. })
            ),
            "{early:?}"
        );
        // Another camera's cloud is refused before any lookup; no listener is its own error.
        assert!(matches!(
            robot.place(
                &Header::at(100_000_000_000, "camera_color_optical_frame"),
                Some(&tf)
            ),
            Err(RobotFrameError::OtherFrame { .. })
        ));
        assert_eq!(
            robot.place(&Header::at(100_000_000_000, CAMERA), None),
            Err(RobotFrameError::NoTfListener)
        );
        // Any frame allowed: an unknown one is tf2's missing frame.
        let any = frame(&RobotConfig {
            base_frame: "panda_link0".into(),
            tf: true,
            ..RobotConfig::default()
        });
        let unknown = any.place(&Header::at(100_000_000_000, "elsewhere"), Some(&tf));
        assert!(
            matches!(
                &unknown,
                Err(RobotFrameError::NoTransform { source, .. })
                    if **source == TfError::NoFrame("elsewhere".into())
            ),
            "{unknown:?}"
        );
    }

    #[test]
    fn tf_takes_no_fixed_pose_beside_it_a_bounded_wait_and_its_settings_need_it() {
        let both = RobotConfig {
            tf: true,
            ..overhead()
        };
        assert_eq!(
            RobotFrame::from_config(&both),
            Err(RobotFrameError::BothPoses)
        );
        let slow = RobotConfig {
            base_frame: "panda_link0".into(),
            tf: true,
            tf_wait_ms: MAX_TF_WAIT_MS + 1,
            ..RobotConfig::default()
        };
        assert_eq!(
            RobotFrame::from_config(&slow),
            Err(RobotFrameError::BadTfWait(MAX_TF_WAIT_MS + 1))
        );
        let forgotten = RobotConfig {
            tf_topic: "/robot1/tf".into(),
            ..overhead()
        };
        assert_eq!(
            RobotFrame::from_config(&forgotten),
            Err(RobotFrameError::TfSettingWithoutTf("tf_topic"))
        );
        let ok = frame(&RobotConfig {
            tf_wait_ms: 50,
            ..slow
        });
        assert_eq!(
            ok.camera(),
            &CameraPose::Tf(TfSettings {
                topic: "/tf".into(),
                static_topic: "/tf_static".into(),
                wait: Duration::from_millis(50),
            })
        );
    }
}
