//! The robot as the bridge follows it: `[robot]`'s checked frames ([`RobotFrame`]) and, for a
//! camera that moves with the arm, the `/tf` listener ([`TfIn`]) that places each cloud.
//!
//! A wrist camera's pose is looked up at each cloud's stamp. The operator may take longer to pick
//! a grasp than `/tf`'s history lasts (10 s), so each cloud's placement is remembered (the last
//! [`REMEMBERED`] clouds, by frame and stamp) once found: the relay looks it up as it hands the
//! cloud to the browsers, and the grasp picked on that cloud later goes out with the pose the
//! camera had when it took it.

use crate::robot_frame::{CameraPose, Placement, RobotFrame, RobotFrameError};
use crate::ros2::pointcloud2::Header;
use crate::session::Distro;
use crate::tf_buffer::Transforms;
use crate::tf_in::{TfConfig, TfIn, TfInError, TfStats};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// How many clouds' placements are remembered.
pub const REMEMBERED: usize = 256;

/// The clouds placed so far: (frame, stamp) and the camera's pose then, oldest first.
type Memory = VecDeque<((String, i64), Placement)>;

/// `[robot]` at work: cheap to clone (the listener and the memory are shared).
#[derive(Clone)]
pub struct Robot {
    frame: RobotFrame,
    tf: Option<Arc<TfIn>>,
    memory: Arc<Mutex<Memory>>,
}

impl Robot {
    /// Start following the robot: with `tf = true`, subscribe to its transforms in the camera's
    /// ROS graph (`domain`, `distro`).
    pub fn start(
        session: &zenoh::Session,
        frame: RobotFrame,
        domain: u32,
        distro: Distro,
    ) -> Result<Self, TfInError> {
        let tf = match frame.camera() {
            CameraPose::Fixed(_) => None,
            CameraPose::Tf(settings) => Some(Arc::new(TfIn::start(
                session,
                &TfConfig::new(domain, distro, settings),
            )?)),
        };
        Ok(Self {
            frame,
            tf,
            memory: Arc::default(),
        })
    }

    /// The checked `[robot]`.
    pub fn frame(&self) -> &RobotFrame {
        &self.frame
    }

    /// The frame what goes to the robot is in.
    pub fn base_frame(&self) -> &str {
        self.frame.base_frame()
    }

    /// What the `/tf` listener received (`None`: a fixed camera, no listener).
    pub fn tf_stats(&self) -> Option<TfStats> {
        self.tf.as_ref().map(|t| t.stats())
    }

    /// The camera's pose for the cloud with `header`: remembered if this cloud was placed
    /// before, else the fixed pose or the robot's transforms at its stamp (then remembered).
    pub fn place(&self, header: &Header) -> Result<Placement, RobotFrameError> {
        self.place_by(header, None)
    }

    /// As [`Self::place`], but waiting for `/tf` only until `deadline` where one is given.
    pub fn place_by(
        &self,
        header: &Header,
        deadline: Option<Instant>,
    ) -> Result<Placement, RobotFrameError> {
        let CameraPose::Tf(_) = self.frame.camera() else {
            return self.frame.place(header, None);
        };
        let key = (header.frame_id.clone(), header.stamp_ns());
        if let Some(found) = self.recall(&key) {
            return Ok(found);
        }
        let tf = self.tf.as_deref().map(|t| t as &dyn Transforms);
        let placed = self.frame.place_by(header, tf, deadline)?;
        if let Ok(mut m) = self.memory.lock() {
            if m.len() >= REMEMBERED {
                m.pop_front();
            }
            m.push_back((key, placed.clone()));
        }
        Ok(placed)
    }

    fn recall(&self, key: &(String, i64)) -> Option<Placement> {
        let m = self.memory.lock().ok()?;
        m.iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, p)| p.clone())
    }
}
