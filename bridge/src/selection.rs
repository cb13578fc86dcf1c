//! What the operator selects and what the controller answers: the plain data that crosses the
//! browser websocket and the Zenoh grasp contract ([`crate::grasp_out`]), without any networking.

use serde::{Deserialize, Serialize};
use tograsp_core::grasp::json::GraspRecord;

/// A grasp the operator chose, with the frame and stamp of the cloud it was computed on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelectedGrasp {
    /// The grasp (`tograsp.grasps/v1` record; its `id` identifies the send).
    pub grasp: GraspRecord,
    /// Frame of the cloud.
    pub frame_id: String,
    /// Stamp of the cloud, nanoseconds since the epoch.
    pub stamp_ns: i64,
}

/// The controller's answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ack {
    /// The grasp's id.
    pub id: String,
    /// Accepted or rejected.
    pub status: AckStatus,
    /// Free text from the controller.
    #[serde(default)]
    pub message: String,
}

/// What the controller decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AckStatus {
    /// The controller took the grasp.
    Accepted,
    /// The controller refused it (unreachable, busy, …).
    Rejected,
}
