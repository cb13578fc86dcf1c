//! The browser websocket's messages (`tograsp.ws/v1`), and their checked parsing.
//!
//! Browser → bridge, JSON text frames of at most [`MAX_CLIENT_MESSAGE`] bytes:
//! - `{"type": "hello", "token": "…"}` — optional; the token may also come in the websocket URL
//!   (`/ws?token=…`). Without the right token the connection may watch but not send.
//! - `{"type": "send", "grasp": {tograsp.grasps/v1 record}, "frame_id": "…", "stamp_ns": …}` —
//!   send the selected grasp to the robot (see `grasp_out`).
//!
//! Bridge → browser:
//! - text `{"type": "welcome", "can_send": bool, "camera": "<topic>", "version": "…"}`
//! - binary cloud frames ([`encode_cloud`]): `u32 LE n`, `n` bytes of JSON
//!   `{"type": "cloud", "frame_id", "stamp_ns", "points", "colors": bool, "decimated_from", "seq"}`,
//!   zero padding to a multiple of 4, then `points × 3` f32 LE coordinates, then (with colours)
//!   `points × 3` u8 RGB.
//! - text `{"type": "delivery", "id", "status": "accepted" | "rejected" | "unanswered",
//!   "attempts", "message"}` — the controller's answer to a send.
//! - text `{"type": "error", "message": "…"}` — a refused message; the connection stays open.

use crate::selection::SelectedGrasp;
use serde::{Deserialize, Serialize};
use tograsp_core::PointCloud;

/// Largest browser message accepted, bytes.
pub const MAX_CLIENT_MESSAGE: usize = 16 * 1024;

/// A message from the browser.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ClientMessage {
    /// Present the run's token.
    Hello {
        /// The token printed at the bridge's start.
        token: String,
    },
    /// Send a grasp to the robot.
    Send(SelectedGrasp),
}

/// Why a browser message was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// Over [`MAX_CLIENT_MESSAGE`].
    #[error("message of {0} bytes is over the {MAX_CLIENT_MESSAGE}-byte limit")]
    TooLarge(usize),
    /// Binary frames are not part of the browser's side of the protocol.
    #[error("binary messages are not accepted")]
    Binary,
    /// Not one of the messages above.
    #[error("bad message: {0}")]
    Syntax(String),
}

/// Parse a browser text frame.
pub fn parse_client(text: &str) -> Result<ClientMessage, ProtocolError> {
    if text.len() > MAX_CLIENT_MESSAGE {
        return Err(ProtocolError::TooLarge(text.len()));
    }
    serde_json::from_str(text).map_err(|e| ProtocolError::Syntax(e.to_string()))
}

/// A message to the browser (text frames).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ServerMessage {
    /// First message on every connection.
    Welcome {
        /// Whether this connection may send grasps (it presented the token).
        can_send: bool,
        /// The camera topic relayed.
        camera: String,
        /// The bridge's version.
        version: String,
    },
    /// The controller's answer to a send.
    Delivery {
        /// The grasp's id.
        id: String,
        /// What became of it.
        status: DeliveryStatus,
        /// Publications made.
        attempts: u32,
        /// Free text.
        message: String,
    },
    /// A refused message or a failed send.
    Error {
        /// What went wrong.
        message: String,
    },
}

/// What became of a sent grasp, as the browser is told.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeliveryStatus {
    /// The controller took it.
    Accepted,
    /// The controller refused it.
    Rejected,
    /// No answer after every attempt; sending again retries with the same id.
    Unanswered,
}

impl DeliveryStatus {
    /// The wire name (`accepted`, `rejected`, `unanswered`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Accepted => "accepted",
            Self::Rejected => "rejected",
            Self::Unanswered => "unanswered",
        }
    }
}

impl ServerMessage {
    /// The JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self)
            .unwrap_or_else(|_| r#"{"type":"error","message":"encoding"}"#.into())
    }
}

/// The metadata of a cloud frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloudMeta {
    /// Always `cloud`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Frame of the cloud (grasps computed on it carry it back).
    pub frame_id: String,
    /// Stamp, nanoseconds since the epoch.
    pub stamp_ns: i64,
    /// Points in the frame.
    pub points: usize,
    /// Whether RGB follows the coordinates.
    pub colors: bool,
    /// Points before decimation.
    pub decimated_from: usize,
    /// Clouds relayed before this one.
    pub seq: u64,
}

/// The binary frame of `cloud` (see the module docs).
pub fn encode_cloud(cloud: &PointCloud, meta: &CloudMeta) -> Vec<u8> {
    let json = serde_json::to_vec(meta).unwrap_or_default();
    let pad = (4 - json.len() % 4) % 4;
    let n = cloud.points.len();
    let mut out = Vec::with_capacity(4 + json.len() + pad + n * 15);
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend(std::iter::repeat_n(0u8, pad));
    for p in &cloud.points {
        for v in p {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    if meta.colors {
        if let Some(c) = &cloud.colors {
            out.extend(c.iter().flatten());
        }
    }
    out
}

/// Read a binary cloud frame back (what the browser does; used by tests and tools).
pub fn decode_cloud(b: &[u8]) -> Result<(CloudMeta, PointCloud), ProtocolError> {
    let bad = |m: &str| ProtocolError::Syntax(m.to_string());
    let len = b
        .get(..4)
        .map(|h| u32::from_le_bytes([h[0], h[1], h[2], h[3]]) as usize)
        .ok_or_else(|| bad("short frame"))?;
    let json = b.get(4..4 + len).ok_or_else(|| bad("short header"))?;
    let meta: CloudMeta =
        serde_json::from_slice(json).map_err(|e| ProtocolError::Syntax(e.to_string()))?;
    let start = 4 + len + (4 - len % 4) % 4;
    let n = meta.points;
    let xyz_end = n
        .checked_mul(12)
        .and_then(|x| x.checked_add(start))
        .ok_or_else(|| bad("point count"))?;
    let xyz = b
        .get(start..xyz_end)
        .ok_or_else(|| bad("short coordinates"))?;
    let points = xyz
        .chunks_exact(12)
        .map(|c| {
            let f = |o: usize| f32::from_le_bytes([c[o], c[o + 1], c[o + 2], c[o + 3]]);
            [f(0), f(4), f(8)]
        })
        .collect();
    let colors = if meta.colors {
        let rgb = b
            .get(xyz_end..xyz_end + n * 3)
            .ok_or_else(|| bad("short colours"))?;
        Some(rgb.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    } else {
        None
    };
    Ok((meta, PointCloud { points, colors }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn client_messages_parse_and_bad_ones_are_refused() {
        assert_eq!(
            parse_client(r#"{"type":"hello","token":"abc"}"#),
            Ok(ClientMessage::Hello {
                token: "abc".into()
            })
        );
        let send = r#"{"type":"send","grasp":{"id":"g0","task":"pour","score":0.5,"width":0.04,
            "position":[0,0,0.5],"orientation_xyzw":[0,0,0,1]},"frame_id":"cam","stamp_ns":5}"#;
        assert!(matches!(parse_client(send), Ok(ClientMessage::Send(s)) if s.grasp.id == "g0"));
        for bad in [
            "",
            "null",
            r#"{"type":"launch"}"#,
            r#"{"type":"hello"}"#,
            r#"{"type":"hello","token":"a","extra":1}"#,
        ] {
            assert!(
                matches!(parse_client(bad), Err(ProtocolError::Syntax(_))),
                "{bad}"
            );
        }
        let huge = format!(
            r#"{{"type":"hello","token":"{}"}}"#,
            "a".repeat(MAX_CLIENT_MESSAGE)
        );
        assert!(matches!(
            parse_client(&huge),
            Err(ProtocolError::TooLarge(_))
        ));
    }

    #[test]
    fn cloud_frames_round_trip_with_and_without_colours() {
        let mut cloud = PointCloud::from_points(vec![[0.5, -1.0, 2.0], [3.0, 4.0, 5.5]]);
        for colors in [false, true] {
            if colors {
                cloud.colors = Some(vec![[1, 2, 3], [250, 251, 252]]);
            }
            let meta = CloudMeta {
                kind: "cloud".into(),
                frame_id: "camera_depth_optical_frame".into(),
                stamp_ns: 17,
                points: 2,
                colors,
                decimated_from: 9,
                seq: 3,
            };
            let b = encode_cloud(&cloud, &meta);
            let (m, c) = decode_cloud(&b).expect("decode");
            assert_eq!(m, meta);
            assert_eq!(c, cloud);
            assert!(decode_cloud(&b[..b.len() - 1]).is_err(), "truncated");
        }
        assert!(decode_cloud(&[1, 0]).is_err());
        assert!(decode_cloud(&[255, 255, 255, 255, b'{']).is_err());
    }
}
