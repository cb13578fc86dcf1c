//! Every real camera capture in `../shared/data/real_captures` parses, and gives the same points as
//! independent readers (NumPy for XYZ, pypcd4 for PCD).

use std::path::{Path, PathBuf};
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_tests::{python, run_peer, shared_data};

fn captures(root: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for sub in ["grasp_mug", "mechmind", "mechmind2"] {
        let dir = root.join("real_captures").join(sub);
        for e in std::fs::read_dir(&dir).expect("capture folder").flatten() {
            v.push(e.path());
        }
    }
    v.sort();
    v
}

#[test]
fn every_real_capture_parses_to_a_plausible_cloud() {
    let Some(root) = shared_data("every_real_capture_parses_to_a_plausible_cloud") else {
        return;
    };
    let files = captures(&root);
    assert_eq!(files.len(), 12, "{files:?}");
    for f in files {
        let bytes = std::fs::read(&f).expect("read capture");
        let name = f.file_name().and_then(|n| n.to_str());
        let parsed = parse_cloud(&bytes, name, &ParseLimits::default())
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let c = &parsed.cloud;
        assert!(c.len() > 1000, "{}: only {} points", f.display(), c.len());
        let (lo, hi) = c.bounds().expect("non-empty");
        // A segmented object, in metres: well under a metre across, within 3 m of the camera.
        let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f32::max);
        assert!(
            extent > 0.02 && extent < 1.0,
            "{}: extent {extent}",
            f.display()
        );
        assert!(lo.iter().chain(&hi).all(|v| v.abs() < 3.0));
    }
}

#[test]
fn real_captures_match_independent_readers() {
    let test = "real_captures_match_independent_readers";
    let (Some(root), Some(py)) = (shared_data(test), python(test)) else {
        return;
    };
    for f in captures(&root) {
        let path = f.to_string_lossy().into_owned();
        let reference: serde_json::Value =
            serde_json::from_str(&run_peer(&py, &["load", &path], "")).expect("peer json");
        let bytes = std::fs::read(&f).expect("read capture");
        let ours = parse_cloud(&bytes, Some(&path), &ParseLimits::default()).expect("parse");
        assert_eq!(
            ours.cloud.len() as u64,
            reference["n"].as_u64().expect("n"),
            "{path}"
        );
        for k in 0..3 {
            let sum: f64 = ours.cloud.points.iter().map(|p| f64::from(p[k])).sum();
            let want = reference["sum"][k].as_f64().expect("sum");
            assert!(
                (sum - want).abs() < 1e-3 * (1.0 + want.abs()),
                "{path} axis {k}: {sum} vs {want}"
            );
            let (lo, hi) = ours.cloud.bounds().expect("bounds");
            assert!((f64::from(lo[k]) - reference["min"][k].as_f64().expect("min")).abs() < 1e-6);
            assert!((f64::from(hi[k]) - reference["max"][k].as_f64().expect("max")).abs() < 1e-6);
        }
    }
}
