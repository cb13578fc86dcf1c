//! What the native and the wasm32 runs of the same detections share: the requests, the weights
//! and demo cloud they run on, and the comparison with the stored native results
//! (`tests/fixtures/demo-mug-detections.json`).

#![allow(dead_code)]

use serde_json::Value;

/// The shipped weights and the demo cloud, built into the test binary so the browser test needs
/// no file access.
pub const IEN: &[u8] = include_bytes!("../../../static/models/ien-lite.bpk");
/// The shipped evaluator.
pub const EVALUATOR: &[u8] = include_bytes!("../../../static/models/evaluator-lite.bpk");
/// The shipped affordance network.
pub const AFFORDANCE: &[u8] = include_bytes!("../../../static/models/affordance-lite.bpk");
/// The shipped Baseline1 VAE.
pub const CVAE: &[u8] = include_bytes!("../../../static/models/cvae-lite.bpk");
/// The bundled demo cloud.
pub const MUG: &[u8] = include_bytes!("../../../static/demo/mug.pcd");
/// The native results.
pub const FIXTURE: &str = include_str!("../fixtures/demo-mug-detections.json");

/// The requests compared.
pub const REQUESTS: [&str; 4] = [
    r#"{"task": "grasp", "candidates": 64, "top_k": 8, "seed": 1}"#,
    r#"{"task": "pour", "candidates": 64, "top_k": 8, "seed": 2}"#,
    r#"{"task": "grasp", "candidates": 64, "top_k": 8, "seed": 1, "fine": false}"#,
    r#"{"task": "pour", "generator": "vae", "candidates": 64, "top_k": 8, "seed": 3}"#,
];

/// Largest differences allowed from the stored native results: metres for positions and widths,
/// radians for orientations, score units.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// Positions and widths, metres.
    pub position: f64,
    /// Orientations, radians.
    pub angle: f64,
    /// Scores.
    pub score: f64,
}

/// flex on wasm32 (simd128) against flex natively: the same arithmetic up to summation order.
pub const CPU: Tolerance = Tolerance {
    position: 2e-4,
    angle: 2e-3,
    score: 2e-4,
};

/// WebGPU (SwiftShader in the tests) against flex natively: other kernels, other summation
/// orders, fused multiply-adds.
pub const GPU: Tolerance = Tolerance {
    position: 2e-3,
    angle: 2e-2,
    score: 2e-3,
};

/// The fixture's weights id for the shipped weights.
pub fn shipped_weights_id() -> String {
    weights_id(&[IEN, EVALUATOR, AFFORDANCE, CVAE])
}

/// The shipped weights, as the detector takes them.
pub fn shipped_weights() -> tograsp_core::pipeline::Weights {
    tograsp_core::pipeline::Weights {
        ien: IEN.to_vec(),
        evaluator: EVALUATOR.to_vec(),
        affordance: Some(AFFORDANCE.to_vec()),
        cvae: Some(CVAE.to_vec()),
    }
}

/// The shipped weights on flex.
pub fn flex_detector() -> tograsp_core::api::Detector {
    tograsp_core::api::Detector::from_weights(shipped_weights()).expect("shipped weights load")
}

/// Run every request on the demo mug with `det`: the responses as JSON values.
pub async fn run_all(det: &tograsp_core::api::Detector) -> Vec<Value> {
    run_first(det, REQUESTS.len()).await
}

/// Run the first `n` requests (a software GPU is slow: the WebGPU test runs two).
pub async fn run_first(det: &tograsp_core::api::Detector, n: usize) -> Vec<Value> {
    let cloud = tograsp_core::io::parse_cloud(MUG, Some("mug.pcd"), &Default::default())
        .expect("demo cloud parses")
        .cloud;
    let xyz: Vec<f32> = cloud.points.iter().flatten().copied().collect();
    let mut out = Vec::new();
    for r in REQUESTS.iter().take(n) {
        let req = tograsp_core::api::DetectRequest::from_json(r).expect("request");
        let d = det.detect_async(&xyz, &req).await.expect("detect");
        out.push(serde_json::to_value(&d.response).expect("json"));
    }
    out
}

/// Compare `responses` with the fixture (same weights required) within `tol`.
pub fn check_against_fixture(responses: &[Value], tol: Tolerance) -> Result<(), String> {
    let fixture: Value = serde_json::from_str(FIXTURE).map_err(|e| e.to_string())?;
    if fixture["weights"] != shipped_weights_id() {
        return Err(format!(
            "the fixture was made with weights {} but static/models holds {}: re-make it natively \
             with TOGRASP_BLESS=1 cargo test -p tograsp-core --test native_matches_fixture",
            fixture["weights"],
            shipped_weights_id()
        ));
    }
    let mut want = fixture["responses"].as_array().cloned().unwrap_or_default();
    // A prefix of the requests may be checked.
    want.truncate(responses.len().max(1));
    if want.len() != responses.len() {
        return Err(format!(
            "{} responses stored, {} computed",
            want.len(),
            responses.len()
        ));
    }
    for (i, (g, w)) in responses.iter().zip(&want).enumerate() {
        compare(g, w, tol).map_err(|e| format!("request {}: {e}", REQUESTS[i]))?;
    }
    Ok(())
}

/// FNV-1a of the weights, so a stale fixture says so.
pub fn weights_id(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in *p {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut v = v;
    for k in path {
        v = &v[*k];
    }
    v.as_f64().unwrap_or(f64::NAN)
}

/// Compare one response's grasps with the stored ones; a description of the first difference.
pub fn compare(got: &Value, want: &Value, tol: Tolerance) -> Result<(), String> {
    let (g, w) = (
        got["grasps"]["grasps"]
            .as_array()
            .cloned()
            .unwrap_or_default(),
        want["grasps"]["grasps"]
            .as_array()
            .cloned()
            .unwrap_or_default(),
    );
    if g.len() != w.len() || w.is_empty() {
        return Err(format!("{} grasps, want {}", g.len(), w.len()));
    }
    for key in ["ranking", "generator"] {
        if got[key] != want[key] {
            return Err(format!("{key} {} vs {}", got[key], want[key]));
        }
    }
    for (i, (a, b)) in g.iter().zip(&w).enumerate() {
        let dp = (0..3)
            .map(|k| {
                (a["position"][k].as_f64().unwrap_or(f64::NAN)
                    - b["position"][k].as_f64().unwrap_or(f64::NAN))
                .abs()
            })
            .fold(0.0, f64::max);
        let dot: f64 = (0..4)
            .map(|k| {
                a["orientation_xyzw"][k].as_f64().unwrap_or(f64::NAN)
                    * b["orientation_xyzw"][k].as_f64().unwrap_or(f64::NAN)
            })
            .sum();
        let angle = 2.0 * dot.abs().min(1.0).acos();
        let ds = (num(a, &["score"]) - num(b, &["score"])).abs();
        let dw = (num(a, &["width"]) - num(b, &["width"])).abs();
        if !(dp <= tol.position && angle <= tol.angle && ds <= tol.score && dw <= tol.position) {
            return Err(format!(
                "grasp #{i}: position differs by {dp:.2e} m, orientation by {angle:.2e} rad, score by {ds:.2e}, width by {dw:.2e}"
            ));
        }
    }
    Ok(())
}
