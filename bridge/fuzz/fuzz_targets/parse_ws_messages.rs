//! Fuzz the parsers of both browser websockets — the app's client messages and binary cloud
//! frames, and viser 1.1.1 client frames: typed errors, never a panic; a decoded cloud frame
//! re-encodes to the same bytes' meaning.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tograsp_bridge::viser::wire;
use tograsp_bridge::ws_protocol::{decode_cloud, encode_cloud, parse_client, MAX_CLIENT_MESSAGE};

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = std::str::from_utf8(data) {
        let r = parse_client(s);
        if s.len() > MAX_CLIENT_MESSAGE {
            assert!(r.is_err());
        }
    }
    if let Ok((meta, cloud)) = decode_cloud(data) {
        assert_eq!(cloud.points.len(), meta.points);
        let again = decode_cloud(&encode_cloud(&cloud, &meta)).expect("re-encoded frame decodes");
        assert_eq!(again.0, meta);
        assert_eq!(again.1.points.len(), cloud.points.len());
    }
    let v = wire::parse_client(data);
    if data.len() > wire::MAX_CLIENT_MESSAGE {
        assert!(v.is_err());
    }
});
