//! viser 1.1.1's websocket wire format, both directions (DESIGN.md §6; viser's
//! `infra/_infra.py` and its client's `WebsocketClientWorker.ts` describe the same layout).
//!
//! Server → client, one binary frame per batch of messages:
//!
//! ```text
//! [u64 LE msgpack length][u64 LE zstd length][zstd(msgpack)][pad to 8][buffer 0][pad][buffer 1]…
//! ```
//!
//! The msgpack is `{"messages": [...], "timestampSec": f64, "binaryBufferLengths": [...]}` and
//! every array in a message is a placeholder `{"__binary_index": i, "dtype": "<f4"}` pointing at a
//! raw buffer placed after the compressed part, 8-byte aligned from the start of the frame. The
//! zstd part is written as raw (stored) blocks: a valid zstd frame that any decoder reads, without
//! a compressor in the bridge; the metadata it holds is small.
//!
//! Client → server, one binary frame per message: plain msgpack `{"type": "<ClassName>", …}`.
//! [`parse_client`] reads it with depth and size limits and keeps what the bridge acts on (GUI
//! updates); every other message is reported by name and ignored.

use rmpv::Value;

/// The websocket subprotocol the viser 1.1.1 client offers; the server must echo it.
pub const SUBPROTOCOL: &str = "viser-v1.1.1";

/// The largest client message accepted (GUI updates and camera moves are a few hundred bytes).
pub const MAX_CLIENT_MESSAGE: usize = 64 * 1024;

/// Deepest nesting accepted in a client message.
const MAX_DEPTH: usize = 16;

/// zstd's largest block (the format's `Block_Maximum_Size`).
const ZSTD_BLOCK: usize = 128 * 1024;

/// A message as viser's Python side builds it: its fields and `"type": kind`.
pub fn message(kind: &str, fields: Vec<(&str, Value)>) -> Value {
    let mut m: Vec<(Value, Value)> = fields
        .into_iter()
        .map(|(k, v)| (Value::from(k), v))
        .collect();
    m.push((Value::from("type"), Value::from(kind)));
    Value::Map(m)
}

/// A msgpack map from string keys.
pub fn map(fields: Vec<(&str, Value)>) -> Value {
    Value::Map(
        fields
            .into_iter()
            .map(|(k, v)| (Value::from(k), v))
            .collect(),
    )
}

/// Messages bound for one frame, with the raw arrays they point at.
#[derive(Debug, Default, Clone)]
pub struct Batch {
    messages: Vec<Value>,
    buffers: Vec<Vec<u8>>,
}

impl Batch {
    /// An empty batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append a message (built with [`message`]).
    pub fn push(&mut self, message: Value) {
        self.messages.push(message);
    }

    /// Append the messages of `other`, renumbering its arrays.
    pub fn extend(&mut self, other: Batch) {
        let base = self.buffers.len();
        for mut m in other.messages {
            renumber(&mut m, base);
            self.messages.push(m);
        }
        self.buffers.extend(other.buffers);
    }

    /// Store a little-endian `f32` array and return its placeholder.
    pub fn f32s(&mut self, values: impl IntoIterator<Item = f32>) -> Value {
        let bytes = values.into_iter().flat_map(f32::to_le_bytes).collect();
        self.array(bytes, "<f4")
    }

    /// Store a `u8` array and return its placeholder.
    pub fn u8s(&mut self, values: impl IntoIterator<Item = u8>) -> Value {
        self.array(values.into_iter().collect(), "|u1")
    }

    fn array(&mut self, bytes: Vec<u8>, dtype: &str) -> Value {
        let index = self.buffers.len();
        self.buffers.push(bytes);
        map(vec![
            ("__binary_index", Value::from(index)),
            ("dtype", Value::from(dtype)),
        ])
    }

    /// How many messages the batch holds.
    pub fn len(&self) -> usize {
        self.messages.len()
    }

    /// Whether the batch holds no message.
    pub fn is_empty(&self) -> bool {
        self.messages.is_empty()
    }

    /// The frame the viser client decodes; `timestamp_sec` paces its playback (any monotonic
    /// clock in seconds).
    pub fn encode(&self, timestamp_sec: f64) -> Vec<u8> {
        let lengths: Vec<Value> = self.buffers.iter().map(|b| Value::from(b.len())).collect();
        let inner = map(vec![
            ("messages", Value::Array(self.messages.clone())),
            ("timestampSec", Value::F64(timestamp_sec)),
            ("binaryBufferLengths", Value::Array(lengths)),
        ]);
        let mut packed = Vec::new();
        // Writing msgpack into a Vec cannot fail.
        let _ = rmpv::encode::write_value(&mut packed, &inner);
        let stored = zstd_stored(&packed);
        let total: usize = self.buffers.iter().map(|b| b.len() + 7).sum();
        let mut out = Vec::with_capacity(16 + stored.len() + 7 + total);
        out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
        out.extend_from_slice(&(stored.len() as u64).to_le_bytes());
        out.extend_from_slice(&stored);
        for b in &self.buffers {
            out.resize(out.len().next_multiple_of(8), 0);
            out.extend_from_slice(b);
        }
        out
    }
}

fn renumber(v: &mut Value, base: usize) {
    match v {
        Value::Map(fields) => {
            let placeholder = fields.iter().any(|(k, _)| k.as_str() == Some("dtype"));
            for (k, val) in fields.iter_mut() {
                if placeholder && k.as_str() == Some("__binary_index") {
                    if let Some(i) = val.as_u64() {
                        *val = Value::from(i as usize + base);
                    }
                } else {
                    renumber(val, base);
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|i| renumber(i, base)),
        _ => {}
    }
}

/// `data` as a zstd frame of raw blocks: magic, a single-segment header with the 8-byte content
/// size, then blocks of at most 128 KiB (the last one flagged).
pub fn zstd_stored(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + 13 + 3 * (data.len() / ZSTD_BLOCK + 1));
    out.extend_from_slice(&0xFD2F_B528u32.to_le_bytes());
    // Frame_Header_Descriptor: FCS field 8 bytes (0b11 << 6), Single_Segment (1 << 5).
    out.push(0b1110_0000);
    out.extend_from_slice(&(data.len() as u64).to_le_bytes());
    let mut chunks = data.chunks(ZSTD_BLOCK).peekable();
    if chunks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0]);
    }
    while let Some(chunk) = chunks.next() {
        let last = u32::from(chunks.peek().is_none());
        // Block_Header: Last_Block bit, Block_Type 0 (raw), Block_Size << 3; 3 bytes LE.
        let header = last | ((chunk.len() as u32) << 3);
        out.extend_from_slice(&header.to_le_bytes()[..3]);
        out.extend_from_slice(chunk);
    }
    out
}

/// A GUI value the client reports.
#[derive(Debug, Clone, PartialEq)]
pub enum GuiValue {
    /// A button press (`true`) or a checkbox.
    Bool(bool),
    /// A dropdown choice or a text field.
    Text(String),
    /// A number.
    Number(f64),
}

/// What the client said, as far as the bridge cares.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMessage {
    /// `GuiUpdateMessage`: a GUI element's `value` changed (a button was pressed, a dropdown
    /// choice made).
    GuiValue {
        /// The element.
        uuid: String,
        /// Its new value.
        value: GuiValue,
    },
    /// Any other message (camera moves, other GUI props, …), by its type name.
    Other(String),
}

/// Why a client message was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViserError {
    /// Over [`MAX_CLIENT_MESSAGE`].
    #[error("viser message of {0} bytes is over the {MAX_CLIENT_MESSAGE}-byte limit")]
    TooLarge(usize),
    /// Not msgpack, truncated, or nested too deep.
    #[error("viser message is not msgpack: {0}")]
    NotMsgpack(String),
    /// Bytes left after the message.
    #[error("viser message has {0} trailing bytes")]
    Trailing(usize),
    /// Not a map with a string `type`.
    #[error("viser message has no type")]
    NoType,
    /// A known message with a missing or mistyped field.
    #[error("{kind}: field `{field}` is missing or of the wrong type")]
    BadField {
        /// The message type.
        kind: String,
        /// The field.
        field: &'static str,
    },
}

fn field<'a>(fields: &'a [(Value, Value)], name: &str) -> Option<&'a Value> {
    fields
        .iter()
        .find(|(k, _)| k.as_str() == Some(name))
        .map(|(_, v)| v)
}

/// Read one client frame.
pub fn parse_client(bytes: &[u8]) -> Result<ClientMessage, ViserError> {
    if bytes.len() > MAX_CLIENT_MESSAGE {
        return Err(ViserError::TooLarge(bytes.len()));
    }
    let mut rd = bytes;
    let v = rmpv::decode::read_value_with_max_depth(&mut rd, MAX_DEPTH)
        .map_err(|e| ViserError::NotMsgpack(e.to_string()))?;
    if !rd.is_empty() {
        return Err(ViserError::Trailing(rd.len()));
    }
    let Value::Map(fields) = v else {
        return Err(ViserError::NoType);
    };
    let kind = field(&fields, "type")
        .and_then(Value::as_str)
        .ok_or(ViserError::NoType)?
        .to_string();
    if kind != "GuiUpdateMessage" {
        return Ok(ClientMessage::Other(kind));
    }
    let bad = |field| ViserError::BadField {
        kind: kind.clone(),
        field,
    };
    let uuid = field(&fields, "uuid")
        .and_then(Value::as_str)
        .ok_or_else(|| bad("uuid"))?
        .to_string();
    let Some(Value::Map(updates)) = field(&fields, "updates") else {
        return Err(bad("updates"));
    };
    let Some(value) = field(updates, "value") else {
        return Ok(ClientMessage::Other(kind));
    };
    let value = match value {
        Value::Boolean(b) => GuiValue::Bool(*b),
        Value::String(s) => GuiValue::Text(s.as_str().ok_or_else(|| bad("value"))?.to_string()),
        v => GuiValue::Number(v.as_f64().ok_or_else(|| bad("value"))?),
    };
    Ok(ClientMessage::GuiValue { uuid, value })
}

/// Decoding for tests, shared with the websocket test.
#[cfg(test)]
#[path = "../../tests/common/viser_frames.rs"]
pub(crate) mod testing;

#[cfg(test)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn stored_zstd_frames_decode_with_an_independent_decoder() {
        for n in [
            0,
            1,
            100,
            ZSTD_BLOCK - 1,
            ZSTD_BLOCK,
            ZSTD_BLOCK + 1,
            3 * ZSTD_BLOCK + 17,
        ] {
            let data: Vec<u8> = (0..n).map(|i| (i * 31 % 251) as u8).collect();
            assert_eq!(unzstd(&zstd_stored(&data)), data, "{n} bytes");
        }
    }

    #[test]
    fn frames_carry_messages_and_aligned_buffers() {
        let mut b = Batch::new();
        let pts = b.f32s([1.0, 2.0, 3.0]);
        let col = b.u8s([7, 8, 9]);
        b.push(message(
            "PointCloudMessage",
            vec![("name", "/cloud".into()), ("points", pts)],
        ));
        let mut other = Batch::new();
        let more = other.u8s([1; 5]);
        other.push(message(
            "LineSegmentsMessage",
            vec![("colors", more), ("extra", col)],
        ));
        b.extend(other);
        assert_eq!(b.len(), 2);
        let frame = b.encode(1.5);
        let (v, bufs) = decode_frame(&frame);
        assert_eq!(bufs[0].len(), 12);
        assert_eq!(f32::from_le_bytes(bufs[0][4..8].try_into().unwrap()), 2.0);
        assert_eq!(bufs[1], vec![7, 8, 9]);
        assert_eq!(bufs[2], vec![1; 5]);
        let Value::Map(top) = v else { panic!() };
        let msgs = field(&top, "messages").and_then(Value::as_array).unwrap();
        let Value::Map(second) = &msgs[1] else {
            panic!()
        };
        assert_eq!(
            field(second, "type").and_then(Value::as_str),
            Some("LineSegmentsMessage")
        );
        // The appended batch's own array was renumbered after the first batch's two.
        let Some(Value::Map(ph)) = field(second, "colors") else {
            panic!()
        };
        assert_eq!(field(ph, "__binary_index").and_then(Value::as_u64), Some(2));
        assert_eq!(field(ph, "dtype").and_then(Value::as_str), Some("|u1"));
        assert_eq!(
            field(&top, "timestampSec").and_then(Value::as_f64),
            Some(1.5)
        );
    }

    fn pack(v: &Value) -> Vec<u8> {
        let mut out = Vec::new();
        rmpv::encode::write_value(&mut out, v).unwrap();
        out
    }

    #[test]
    fn client_gui_updates_are_read_and_the_rest_named() {
        let press = message(
            "GuiUpdateMessage",
            vec![
                ("uuid", "send".into()),
                ("updates", map(vec![("value", true.into())])),
            ],
        );
        assert_eq!(
            parse_client(&pack(&press)),
            Ok(ClientMessage::GuiValue {
                uuid: "send".into(),
                value: GuiValue::Bool(true)
            })
        );
        let choice = message(
            "GuiUpdateMessage",
            vec![
                ("uuid", "task".into()),
                ("updates", map(vec![("value", "pour".into())])),
            ],
        );
        assert_eq!(
            parse_client(&pack(&choice)),
            Ok(ClientMessage::GuiValue {
                uuid: "task".into(),
                value: GuiValue::Text("pour".into())
            })
        );
        let camera = message("ViewerCameraMessage", vec![("fov", 1.0.into())]);
        assert_eq!(
            parse_client(&pack(&camera)),
            Ok(ClientMessage::Other("ViewerCameraMessage".into()))
        );
    }

    #[test]
    fn hostile_client_messages_get_typed_errors() {
        // Truncated: a two-entry map whose first key stops short.
        assert!(matches!(
            parse_client(&[0x82, 0xa4, b't']),
            Err(ViserError::NotMsgpack(_))
        ));
        assert!(matches!(parse_client(&[]), Err(ViserError::NotMsgpack(_))));
        assert_eq!(
            parse_client(&pack(&Value::from(3))),
            Err(ViserError::NoType)
        );
        assert_eq!(
            parse_client(&pack(&map(vec![("type", 5.into())]))),
            Err(ViserError::NoType)
        );
        let mut two = pack(&message("X", vec![]));
        two.push(0);
        assert_eq!(parse_client(&two), Err(ViserError::Trailing(1)));
        assert_eq!(
            parse_client(&vec![0; MAX_CLIENT_MESSAGE + 1]),
            Err(ViserError::TooLarge(MAX_CLIENT_MESSAGE + 1))
        );
        // 10,000 nested arrays: refused, not a stack overflow.
        let deep = vec![0x91; 10_000];
        assert!(matches!(
            parse_client(&deep),
            Err(ViserError::NotMsgpack(_))
        ));
        let no_uuid = message("GuiUpdateMessage", vec![("updates", map(vec![]))]);
        assert!(matches!(
            parse_client(&pack(&no_uuid)),
            Err(ViserError::BadField { field: "uuid", .. })
        ));
        let odd = message(
            "GuiUpdateMessage",
            vec![
                ("uuid", "x".into()),
                ("updates", map(vec![("value", Value::Nil)])),
            ],
        );
        assert!(matches!(
            parse_client(&pack(&odd)),
            Err(ViserError::BadField { field: "value", .. })
        ));
    }
}
