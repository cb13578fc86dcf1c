//! Fuzz the PLY parser: any bytes give a cloud or a typed error, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tograsp_core::io::{ply, ParseLimits};

fuzz_target!(|data: &[u8]| {
    // Small limits so a header that declares millions of points is refused, not allocated.
    let limits = ParseLimits { max_bytes: 1 << 20, max_points: 100_000 };
    if let Ok(p) = ply::parse(data, &limits) {
        assert!(!p.cloud.is_empty());
        assert!(p.cloud.points.iter().flatten().all(|v| v.is_finite()));
        if let Some(c) = &p.cloud.colors {
            assert_eq!(c.len(), p.cloud.len());
        }
    }
});
