//! Native half of the native-vs-wasm32 check: the native pipeline on the demo mug with the
//! shipped weights reproduces the stored results (`tests/fixtures/demo-mug-detections.json`),
//! which the browser test (`tests/wasm.rs`, in headless Chromium) compares its own against.
//! `TOGRASP_BLESS=1` rewrites the fixture after the weights change.

#![cfg(not(target_arch = "wasm32"))]

mod common;

#[test]
fn native_detections_match_the_stored_results() {
    let responses = tograsp_core::nets::block_on(common::run_all(&common::flex_detector()));
    if std::env::var_os("TOGRASP_BLESS").is_some() {
        let v = serde_json::json!({
            "about": "tograsp-core api::Detector on static/demo/mug.pcd with static/models, native flex; compared by tests/wasm.rs in the browser",
            "weights": common::shipped_weights_id(),
            "requests": common::REQUESTS,
            "responses": responses,
        });
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/demo-mug-detections.json");
        std::fs::write(&path, serde_json::to_string_pretty(&v).expect("json")).expect("write");
        eprintln!("wrote {}", path.display());
        return;
    }
    if let Err(e) = common::check_against_fixture(&responses, common::CPU) {
        panic!("{e}");
    }
}
