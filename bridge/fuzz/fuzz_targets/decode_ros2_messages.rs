//! Fuzz the other decoders of network input — PoseStamped, PoseArray, rmw_zenoh attachments and
//! key expressions: typed errors, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tograsp_bridge::ros2::pose::{decode_pose_array, decode_pose_stamped, MAX_POSES};
use tograsp_bridge::ros2::rmw::{Attachment, TopicKey};

fuzz_target!(|data: &[u8]| {
    let _ = decode_pose_stamped(data);
    if let Ok((_, poses)) = decode_pose_array(data) {
        assert!(poses.len() <= MAX_POSES);
    }
    if let Ok(a) = Attachment::decode(data) {
        assert_eq!(Attachment::decode(&a.encode()), Ok(a));
    }
    if let Ok(s) = std::str::from_utf8(data) {
        if let Ok(k) = TopicKey::parse(s) {
            assert_eq!(TopicKey::parse(&k.expr()), Ok(k));
        }
    }
});
