//! Fuzz the other decoders of network input — PoseStamped, PoseArray, TFMessage (and the
//! transform buffer it feeds), rmw_zenoh attachments and key expressions: typed errors, never a
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tograsp_bridge::ros2::pose::{decode_pose_array, decode_pose_stamped, MAX_POSES};
use tograsp_bridge::ros2::rmw::{Attachment, TopicKey};
use tograsp_bridge::ros2::tf::{decode_tf_message, MAX_TRANSFORMS};
use tograsp_bridge::tf_buffer::TfBuffer;

fuzz_target!(|data: &[u8]| {
    let _ = decode_pose_stamped(data);
    if let Ok((_, poses)) = decode_pose_array(data) {
        assert!(poses.len() <= MAX_POSES);
    }
    if let Ok(transforms) = decode_tf_message(data) {
        assert!(transforms.len() <= MAX_TRANSFORMS);
        // Whatever arrives, every lookup among its frames gives a pose or a typed error.
        let mut buffer = TfBuffer::new(std::time::Duration::from_secs(10));
        for (k, t) in transforms.iter().enumerate() {
            let _ = buffer.insert(t, k % 2 == 0);
        }
        for t in transforms.iter().take(8) {
            for u in transforms.iter().take(8) {
                let stamp = u.header.stamp_ns();
                if let Ok(p) = buffer.lookup(&t.child_frame_id, &u.header.frame_id, stamp) {
                    assert!(p.translation.vector.iter().all(|v| v.is_finite()));
                }
            }
        }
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
