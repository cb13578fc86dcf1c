//! How ROS 2 topics appear on Zenoh (DESIGN.md §5): rmw_zenoh's key expressions
//! (`<domain>/<topic>/<type>/<hash>`, Humble's `TypeHashNotSupported`) and its per-sample
//! attachment (sequence number, source timestamp, publisher gid), and zenoh-bridge-ros2dds's plain
//! topic keys. rmw_zenoh subscribers drop samples without the attachment, so the bridge writes one
//! on every sample it publishes and checks it on every sample it receives.

/// Humble's stand-in for the type hash in rmw_zenoh keys.
pub const HUMBLE_HASH: &str = "TypeHashNotSupported";

/// Why a key or an attachment was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RmwError {
    /// A topic name that is empty or not a ROS 2 name.
    #[error("not a ROS 2 topic name: {0:?}")]
    BadTopic(String),
    /// A key expression that is not `<domain>/<topic…>/<type>/<hash>`.
    #[error("not an rmw_zenoh topic key: {0:?}")]
    BadKey(String),
    /// An attachment of the wrong size or layout.
    #[error("rmw_zenoh attachment: {0}")]
    BadAttachment(String),
}

/// A topic's rmw_zenoh key parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicKey {
    /// ROS domain id.
    pub domain: u32,
    /// Topic without the leading slash (`camera/depth/points`).
    pub topic: String,
    /// DDS type name (`sensor_msgs::msg::dds_::PointCloud2_`).
    pub type_name: String,
    /// `RIHS01_…` (Jazzy and later) or [`HUMBLE_HASH`].
    pub hash: String,
}

fn check_topic(topic: &str) -> Result<String, RmwError> {
    let t = topic.trim_start_matches('/');
    let ok = !t.is_empty()
        && !t.ends_with('/')
        && !t.contains("//")
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
        && t.split('/')
            .all(|s| !s.starts_with(|c: char| c.is_ascii_digit()));
    if ok {
        Ok(t.to_string())
    } else {
        Err(RmwError::BadTopic(topic.to_string()))
    }
}

impl TopicKey {
    /// The key for `topic` (with or without its leading slash) of a type.
    pub fn new(domain: u32, topic: &str, type_name: &str, hash: &str) -> Result<Self, RmwError> {
        Ok(Self {
            domain,
            topic: check_topic(topic)?,
            type_name: type_name.to_string(),
            hash: hash.to_string(),
        })
    }

    /// The key expression.
    pub fn expr(&self) -> String {
        format!(
            "{}/{}/{}/{}",
            self.domain, self.topic, self.type_name, self.hash
        )
    }

    /// Parse a key expression (a topic may have several levels; the last two parts are the type
    /// and the hash).
    pub fn parse(key: &str) -> Result<Self, RmwError> {
        let bad = || RmwError::BadKey(key.to_string());
        let parts: Vec<&str> = key.split('/').collect();
        if parts.len() < 4 {
            return Err(bad());
        }
        let domain = parts[0].parse().map_err(|_| bad())?;
        let (hash, type_name) = (parts[parts.len() - 1], parts[parts.len() - 2]);
        if !type_name.contains("::msg::dds_::")
            || !(hash.starts_with("RIHS01_") || hash == HUMBLE_HASH)
        {
            return Err(bad());
        }
        let topic = parts[1..parts.len() - 2].join("/");
        Self::new(domain, &topic, type_name, hash).map_err(|_| bad())
    }
}

/// zenoh-bridge-ros2dds's key for a topic: the name without its leading slash.
pub fn ros2dds_key(topic: &str) -> Result<String, RmwError> {
    check_topic(topic)
}

/// Kind of a ROS graph entity in an rmw_zenoh liveliness token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entity {
    /// A publisher (`MP`).
    Publisher,
    /// A subscription (`MS`).
    Subscription,
}

/// The QoS field of a liveliness token for a reliable, volatile, keep-last-`depth` endpoint
/// (rmw_zenoh leaves default policies empty: `::,10:,:,:,,`).
pub fn default_qos_token(depth: u32) -> String {
    format!("::,{depth}:,:,:,,")
}

/// rmw_zenoh's liveliness token of a node: `@ros2_lv/<domain>/<zid>/<nid>/<nid>/NN/%/%/<node>`
/// (no enclave, root namespace). Tokens make the bridge's endpoints visible to `ros2 node list`
/// and `ros2 topic info` through rmw_zenoh.
pub fn node_token(domain: u32, zid: &str, node_id: u32, node: &str) -> Result<String, RmwError> {
    check_name(node)?;
    Ok(format!(
        "@ros2_lv/{domain}/{zid}/{node_id}/{node_id}/NN/%/%/{node}"
    ))
}

/// rmw_zenoh's liveliness token of a publisher or subscription of `key`'s topic:
/// `@ros2_lv/<domain>/<zid>/<nid>/<eid>/MP|MS/%/%/<node>/<topic with / as %>/<type>/<hash>/<qos>`.
pub fn endpoint_token(
    key: &TopicKey,
    zid: &str,
    node_id: u32,
    entity_id: u32,
    node: &str,
    entity: Entity,
    qos: &str,
) -> Result<String, RmwError> {
    check_name(node)?;
    let kind = match entity {
        Entity::Publisher => "MP",
        Entity::Subscription => "MS",
    };
    Ok(format!(
        "@ros2_lv/{}/{zid}/{node_id}/{entity_id}/{kind}/%/%/{node}/%{}/{}/{}/{qos}",
        key.domain,
        key.topic.replace('/', "%"),
        key.type_name,
        key.hash
    ))
}

fn check_name(node: &str) -> Result<(), RmwError> {
    let ok = !node.is_empty()
        && !node.starts_with(|c: char| c.is_ascii_digit())
        && node.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(RmwError::BadTopic(node.to_string()))
    }
}

/// rmw_zenoh's per-sample attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Publisher's sequence number.
    pub sequence: i64,
    /// Source timestamp, nanoseconds since the epoch.
    pub timestamp_ns: i64,
    /// Publisher gid.
    pub gid: [u8; 16],
}

impl Attachment {
    /// The 33 bytes: i64 sequence, i64 timestamp (little endian), LEB128 length 16, the gid.
    pub fn encode(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(33);
        b.extend_from_slice(&self.sequence.to_le_bytes());
        b.extend_from_slice(&self.timestamp_ns.to_le_bytes());
        b.push(0x10);
        b.extend_from_slice(&self.gid);
        b
    }

    /// Read an attachment; anything but the 33-byte layout is an error.
    pub fn decode(b: &[u8]) -> Result<Self, RmwError> {
        if b.len() != 33 {
            return Err(RmwError::BadAttachment(format!(
                "{} bytes, 33 expected",
                b.len()
            )));
        }
        if b[16] != 0x10 {
            return Err(RmwError::BadAttachment(format!(
                "gid length byte {:#04x}, 0x10 expected",
                b[16]
            )));
        }
        let i64_at = |o: usize| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&b[o..o + 8]);
            i64::from_le_bytes(a)
        };
        let mut gid = [0u8; 16];
        gid.copy_from_slice(&b[17..33]);
        Ok(Self {
            sequence: i64_at(0),
            timestamp_ns: i64_at(8),
            gid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::pointcloud2::{TYPE_HASH, TYPE_NAME};

    #[test]
    fn liveliness_tokens_follow_rmw_zenoh() {
        let k = TopicKey::new(
            0,
            "/tograsp/grasp",
            "geometry_msgs::msg::dds_::PoseStamped_",
            "RIHS01_ab",
        )
        .unwrap();
        assert_eq!(
            endpoint_token(&k, "45f0", 0, 3, "tograsp_bridge", Entity::Publisher, &default_qos_token(10)).unwrap(),
            "@ros2_lv/0/45f0/0/3/MP/%/%/tograsp_bridge/%tograsp%grasp/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_ab/::,10:,:,:,,"
        );
        assert_eq!(
            node_token(7, "45f0", 0, "tograsp_bridge").unwrap(),
            "@ros2_lv/7/45f0/0/0/NN/%/%/tograsp_bridge"
        );
        assert!(node_token(0, "z", 0, "bad/name").is_err());
    }

    #[test]
    fn keys_follow_rmw_zenoh_and_parse_back() {
        let k = TopicKey::new(0, "/camera/depth/points", TYPE_NAME, TYPE_HASH).unwrap();
        assert_eq!(
            k.expr(),
            format!("0/camera/depth/points/sensor_msgs::msg::dds_::PointCloud2_/{TYPE_HASH}")
        );
        assert_eq!(TopicKey::parse(&k.expr()).unwrap(), k);
        let humble = TopicKey::new(42, "points", TYPE_NAME, HUMBLE_HASH).unwrap();
        assert_eq!(TopicKey::parse(&humble.expr()).unwrap(), humble);
        assert_eq!(ros2dds_key("/camera/points").unwrap(), "camera/points");
        for bad in ["", "/", "a//b", "camera/", "1cam", "cam era", "cam/1x"] {
            assert!(
                TopicKey::new(0, bad, TYPE_NAME, TYPE_HASH).is_err(),
                "{bad:?}"
            );
        }
        for bad in [
            "camera/points",
            "x/camera/sensor_msgs::msg::dds_::PointCloud2_/RIHS01_a",
            "0/camera/PointCloud2/RIHS01_a",
            "0/camera/sensor_msgs::msg::dds_::PointCloud2_/md5",
        ] {
            assert!(TopicKey::parse(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn attachments_are_33_bytes_and_checked() {
        let a = Attachment {
            sequence: 7,
            timestamp_ns: 1_700_000_000_123_456_789,
            gid: [3; 16],
        };
        let b = a.encode();
        assert_eq!(b.len(), 33);
        assert_eq!(b[16], 0x10);
        assert_eq!(Attachment::decode(&b).unwrap(), a);
        assert!(Attachment::decode(&b[..32]).is_err());
        let mut wrong = b.clone();
        wrong[16] = 0x0f;
        assert!(Attachment::decode(&wrong).is_err());
        assert!(Attachment::decode(&[]).is_err());
    }
}
