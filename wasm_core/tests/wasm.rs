//! The browser half (wasm32, headless Chromium through wasm-pack): the parsers, farthest point
//! sampling and the whole pipeline run in the browser, on flex and on WebGPU (SwiftShader through
//! `--enable-unsafe-webgpu`, webdriver.json), and the pipeline's grasps match the native results
//! stored in `tests/fixtures/demo-mug-detections.json` within the stated tolerances.

#![cfg(target_arch = "wasm32")]

mod common;

use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen_test]
fn the_demo_cloud_parses_in_the_browser() {
    let p = tograsp_core::io::parse_cloud(common::MUG, Some("mug.pcd"), &Default::default())
        .expect("parse");
    assert!(p.cloud.len() > 1000);
    let bad = tograsp_core::io::parse_cloud(b"not a cloud", Some("x.ply"), &Default::default());
    assert!(bad.is_err());
}

#[wasm_bindgen_test]
fn farthest_point_sampling_matches_the_reference_in_the_browser() {
    let p = tograsp_core::io::parse_cloud(common::MUG, Some("mug.pcd"), &Default::default())
        .expect("parse");
    let fast = tograsp_core::preprocess::farthest_point_sampling(&p.cloud.points, 256, 0);
    let slow = tograsp_core::preprocess::farthest_point_sampling_naive(&p.cloud.points, 256, 0);
    assert_eq!(fast, slow);
}

#[wasm_bindgen_test]
async fn browser_detections_on_flex_match_the_native_ones() {
    let responses = common::run_all(&common::flex_detector()).await;
    if let Err(e) = common::check_against_fixture(&responses, common::CPU) {
        panic!("{e}");
    }
}

#[cfg(feature = "webgpu")]
#[wasm_bindgen_test]
async fn browser_detections_on_webgpu_match_the_native_ones() {
    let device = burn::tensor::Device::wgpu_options()
        .init_async()
        .await
        .expect("a WebGPU device (Chromium with --enable-unsafe-webgpu gives SwiftShader's)");
    let det =
        tograsp_core::api::Detector::from_weights_on(common::shipped_weights(), device, "WebGPU")
            .expect("shipped weights load on WebGPU");
    // The two fine-ranked requests (all three networks); SwiftShader takes tens of seconds each.
    let responses = common::run_first(&det, 2).await;
    assert_eq!(responses[0]["backend"], "WebGPU");
    if let Err(e) = common::check_against_fixture(&responses, common::GPU) {
        panic!("{e}");
    }
}

#[wasm_bindgen_test]
fn the_page_reads_a_cloud_in_millimetres_as_metres() {
    use tograsp_core::js::parse_cloud;
    let read = |bytes: &[u8], name: &str, units: Option<&str>| {
        parse_cloud(bytes, Some(name.into()), units.map(String::from))
            .unwrap_or_else(|_| panic!("{name} read in {units:?} does not parse"))
    };
    let metres = read(common::MUG, "mug.pcd", None);
    assert_eq!(metres.units(), "m");
    assert_eq!((metres.units_hint(), metres.too_small()), (None, None));
    let xyz: String = metres
        .points()
        .chunks(3)
        .map(|p| format!("{} {} {}\n", p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0))
        .collect();
    // The mug written in millimetres, read as metres: named, with the units that fit.
    let as_metres = read(xyz.as_bytes(), "mug.xyz", Some("m"));
    assert!(as_metres.units_hint().is_some());
    assert_eq!(as_metres.units_fitting(), ["mm", "cm"]);
    // Read in millimetres: the metre file's points, and nothing to warn of.
    let mm = read(xyz.as_bytes(), "mug.xyz", Some("mm"));
    assert_eq!(mm.units(), "mm");
    assert_eq!((mm.units_hint(), mm.too_small()), (None, None));
    assert!(mm.units_fitting().is_empty());
    let (a, b) = (metres.points(), mm.points());
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    assert!(worst < 1e-6, "{worst} m apart");
    // The metre file read in millimetres is too small, and an unknown unit is refused.
    assert!(read(common::MUG, "mug.pcd", Some("mm"))
        .too_small()
        .is_some());
    assert!(parse_cloud(common::MUG, Some("mug.pcd".into()), Some("inch".into())).is_err());
}
