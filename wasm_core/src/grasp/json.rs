//! The JSON schema grasps are exchanged in (browser ↔ bridge ↔ files), `tograsp.grasps/v1`.
//!
//! ```json
//! {
//!   "schema": "tograsp.grasps/v1",
//!   "frame_id": "camera_color_optical_frame",
//!   "stamp_ns": 1700000000000000000,
//!   "grasps": [
//!     { "id": "g0", "task": "grasp", "score": 0.91, "width": 0.042,
//!       "position": [0.01, -0.02, 0.35], "orientation_xyzw": [0, 0, 0, 1] }
//!   ]
//! }
//! ```
//! Units are metres; `orientation_xyzw` is a unit quaternion (x, y, z, w) rotating the gripper
//! frame (see [`super::panda`]) into `frame_id`. `stamp_ns` and `frame_id` are those of the cloud
//! the grasps were computed on, and may be absent for files. Readers reject non-finite numbers,
//! a quaternion far from unit length, widths outside `[0, 1.25·MAX_WIDTH]` and scores outside [0, 1].

use super::{panda, Grasp, Task};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// The schema identifier written into every file.
pub const SCHEMA: &str = "tograsp.grasps/v1";

/// One grasp on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspRecord {
    /// Identifier, unique within a set; retries of a send carry the same id.
    pub id: String,
    /// The task the grasp serves.
    pub task: Task,
    /// Ranking score in [0, 1].
    pub score: f32,
    /// Finger opening, metres.
    pub width: f32,
    /// Gripper origin in `frame_id`, metres.
    pub position: [f32; 3],
    /// Unit quaternion (x, y, z, w): gripper frame → `frame_id`.
    pub orientation_xyzw: [f32; 4],
}

/// A set of grasps computed on one cloud.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspSet {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Frame of the cloud the grasps were computed on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_id: Option<String>,
    /// Stamp of that cloud, nanoseconds since the epoch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stamp_ns: Option<i64>,
    /// The grasps, best first.
    pub grasps: Vec<GraspRecord>,
}

/// Why a grasp JSON document was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspJsonError {
    /// Not valid JSON for this schema.
    #[error("not a grasp set: {0}")]
    Syntax(String),
    /// A different schema identifier.
    #[error("schema '{0}' is not {SCHEMA}")]
    Schema(String),
    /// A grasp whose values are out of range.
    #[error("grasp '{id}': {reason}")]
    Invalid {
        /// The grasp's id.
        id: String,
        /// What is wrong.
        reason: String,
    },
}

impl GraspRecord {
    /// The wire form of `g` with identifier `id`.
    pub fn from_grasp(id: impl Into<String>, g: &Grasp) -> Self {
        let q = g.pose.rotation.into_inner();
        let t = g.pose.translation.vector;
        Self {
            id: id.into(),
            task: g.task,
            score: g.score,
            width: g.width,
            position: [t.x, t.y, t.z],
            orientation_xyzw: [q.i, q.j, q.k, q.w],
        }
    }

    /// Check ranges, then build the grasp (the quaternion is renormalised).
    pub fn to_grasp(&self) -> Result<Grasp, GraspJsonError> {
        let bad = |reason: &str| GraspJsonError::Invalid {
            id: self.id.clone(),
            reason: reason.to_string(),
        };
        let finite = self
            .position
            .iter()
            .chain(&self.orientation_xyzw)
            .chain([&self.score, &self.width])
            .all(|v| v.is_finite());
        if !finite {
            return Err(bad("non-finite number"));
        }
        let [x, y, z, w] = self.orientation_xyzw;
        let q = Quaternion::new(w, x, y, z);
        if (q.norm() - 1.0).abs() > 1e-2 {
            return Err(bad("orientation is not a unit quaternion"));
        }
        if !(0.0..=panda::MAX_WIDTH * 1.25).contains(&self.width) {
            return Err(bad("width out of range"));
        }
        if !(0.0..=1.0).contains(&self.score) {
            return Err(bad("score outside [0, 1]"));
        }
        let [px, py, pz] = self.position;
        Ok(Grasp {
            pose: Isometry3::from_parts(
                Translation3::new(px, py, pz),
                UnitQuaternion::from_quaternion(q),
            ),
            width: self.width,
            score: self.score,
            task: self.task,
        })
    }
}

impl GraspSet {
    /// A set from ranked grasps, with ids `g0, g1, …`.
    pub fn from_grasps(grasps: &[Grasp], frame_id: Option<String>, stamp_ns: Option<i64>) -> Self {
        Self {
            schema: SCHEMA.to_string(),
            frame_id,
            stamp_ns,
            grasps: grasps
                .iter()
                .enumerate()
                .map(|(i, g)| GraspRecord::from_grasp(format!("g{i}"), g))
                .collect(),
        }
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        // Serialising plain structs of numbers and strings cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parse and validate a document.
    pub fn from_json(text: &str) -> Result<Self, GraspJsonError> {
        let set: GraspSet =
            serde_json::from_str(text).map_err(|e| GraspJsonError::Syntax(e.to_string()))?;
        if set.schema != SCHEMA {
            return Err(GraspJsonError::Schema(set.schema));
        }
        for r in &set.grasps {
            r.to_grasp()?;
        }
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grasp() -> Grasp {
        Grasp {
            pose: Isometry3::from_parts(
                Translation3::new(0.1, 0.2, 0.3),
                UnitQuaternion::from_euler_angles(0.5, 0.1, -0.7),
            ),
            width: 0.05,
            score: 0.75,
            task: Task::Pour,
        }
    }

    #[test]
    fn round_trip_through_json() {
        let set = GraspSet::from_grasps(&[grasp()], Some("cam".into()), Some(42));
        let back = GraspSet::from_json(&set.to_json()).unwrap();
        assert_eq!(back, set);
        let g = back.grasps[0].to_grasp().unwrap();
        assert!(g.pose.rotation.angle_to(&grasp().pose.rotation) < 1e-6);
        assert!(set.to_json().contains("\"task\": \"pour\""));
    }

    #[test]
    fn rejects_bad_documents() {
        let good = GraspSet::from_grasps(&[grasp()], None, None).to_json();
        assert!(matches!(
            GraspSet::from_json("{"),
            Err(GraspJsonError::Syntax(_))
        ));
        let other = good.replace(SCHEMA, "other/v9");
        assert!(matches!(
            GraspSet::from_json(&other),
            Err(GraspJsonError::Schema(_))
        ));
        let mut set = GraspSet::from_json(&good).unwrap();
        set.grasps[0].orientation_xyzw = [0.0, 0.0, 0.0, 3.0];
        assert!(matches!(
            GraspSet::from_json(&set.to_json()),
            Err(GraspJsonError::Invalid { .. })
        ));
        set.grasps[0].orientation_xyzw = [0.0, 0.0, 0.0, 1.0];
        set.grasps[0].width = 0.5;
        assert!(matches!(
            GraspSet::from_json(&set.to_json()),
            Err(GraspJsonError::Invalid { .. })
        ));
        let unknown = good.replace("\"width\"", "\"extra\": 1, \"width\"");
        assert!(matches!(
            GraspSet::from_json(&unknown),
            Err(GraspJsonError::Syntax(_))
        ));
    }
}
