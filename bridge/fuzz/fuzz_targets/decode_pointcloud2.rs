//! Fuzz the PointCloud2 CDR decoder: any bytes from the network give a cloud or a typed error,
//! never a panic, a hang or an allocation past the limits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tograsp_bridge::ros2::pointcloud2::{decode, DecodeLimits};

fuzz_target!(|data: &[u8]| {
    let limits = DecodeLimits {
        max_bytes: 1 << 20,
        ..DecodeLimits::default()
    };
    if let Ok(d) = decode(data, &limits) {
        assert!(d.cloud.points.iter().flatten().all(|v| v.is_finite()));
        if let Some(c) = &d.cloud.colors {
            assert_eq!(c.len(), d.cloud.len());
        }
    }
});
