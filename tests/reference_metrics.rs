//! tograsp-core against independent implementations: the heatmap metrics against scikit-learn,
//! and the parsers against files written by plyfile, pypcd4 and NumPy.

use tograsp_core::io::{parse_cloud, Format, ParseLimits};
use tograsp_core::metrics::{average_iou, average_precision, roc_auc};
use tograsp_core::rng::SplitMix64;
use tograsp_tests::{python, run_peer, PeerFiles};

#[test]
fn heatmap_metrics_match_scikit_learn_on_random_data() {
    let Some(py) = python("heatmap_metrics_match_scikit_learn_on_random_data") else {
        return;
    };
    let mut rng = SplitMix64::new(11);
    let mut cases = Vec::new();
    for case in 0..40 {
        let n = 20 + rng.below(400);
        let rate = rng.uniform(0.02, 0.6);
        // Some cases quantise scores to force ties, which the metrics must treat as sklearn does.
        let levels = if case % 3 == 0 { 8.0 } else { 0.0 };
        let mut truth: Vec<bool> = (0..n).map(|_| rng.next_f64() < rate).collect();
        truth[0] = true;
        truth[1] = false;
        let score: Vec<f32> = truth
            .iter()
            .map(|&t| {
                let s = (rng.next_f64() * 0.7 + if t { 0.3 } else { 0.0 }) as f32;
                if levels > 0.0 {
                    (s * levels).round() / levels
                } else {
                    s
                }
            })
            .collect();
        cases.push((truth, score));
    }
    let input: Vec<serde_json::Value> = cases
        .iter()
        .map(|(t, s)| serde_json::json!({"truth": t.iter().map(|&b| u8::from(b)).collect::<Vec<_>>(), "score": s}))
        .collect();
    let out = run_peer(
        &py,
        &["metrics"],
        &serde_json::to_string(&input).expect("json"),
    );
    let reference: Vec<serde_json::Value> = serde_json::from_str(&out).expect("peer json");
    for (i, ((t, s), r)) in cases.iter().zip(&reference).enumerate() {
        let ap = average_precision(t, s);
        let auc = roc_auc(t, s);
        let aiou = average_iou(t, s, 20);
        let want = |k: &str| r[k].as_f64().expect("number");
        assert!(
            (ap - want("ap")).abs() < 1e-9,
            "case {i}: AP {ap} vs {}",
            want("ap")
        );
        assert!(
            (auc - want("auc")).abs() < 1e-9,
            "case {i}: AUC {auc} vs {}",
            want("auc")
        );
        assert!(
            (aiou - want("aiou")).abs() < 1e-9,
            "case {i}: aIOU {aiou} vs {}",
            want("aiou")
        );
    }
}

#[test]
fn parsers_read_files_written_by_independent_writers() {
    let Some(py) = python("parsers_read_files_written_by_independent_writers") else {
        return;
    };
    let peer = PeerFiles::write(&py, "write-clouds");
    let (dir, points, colors) = (&peer.dir, &peer.points, &peer.colors);
    let cases = [
        ("cloud_ascii.ply", Format::Ply, true),
        ("cloud_le.ply", Format::Ply, true),
        ("cloud_be.ply", Format::Ply, true),
        // pypcd4 prints packed rgb floats with 10 decimals in ascii, which loses them: xyz only.
        ("cloud_ascii.pcd", Format::Pcd, false),
        ("cloud_binary.pcd", Format::Pcd, true),
        ("cloud_binary_compressed.pcd", Format::Pcd, true),
        ("cloud_f4.npy", Format::Npy, false),
        ("cloud_f8.npy", Format::Npy, false),
        ("cloud_fortran.npy", Format::Npy, false),
        ("cloud.xyz", Format::Xyz, false),
    ];
    for (name, format, with_colors) in cases {
        let bytes = std::fs::read(dir.join(name)).expect("peer file");
        let p = parse_cloud(&bytes, Some(name), &ParseLimits::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(p.format, format, "{name}");
        assert_eq!(p.dropped_non_finite, 10, "{name}");
        assert_eq!(&p.cloud.points, points, "{name}");
        if with_colors {
            assert_eq!(p.cloud.colors.as_ref(), Some(colors), "{name}");
        }
    }
}
