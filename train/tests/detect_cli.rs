//! `tograsp-data detect`, the command a user runs on a cloud file, run as a user runs it: from a
//! folder outside the repository it detects with the shipped weights built into the binary, and
//! those give the same grasps as the files in `static/models`; a cloud in millimetres is named as
//! such and read with `--units mm`; a task the object does not afford is warned of; a malformed
//! cloud or a missing weights folder ends it with an error that names the problem, never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{output_text as text, scratch};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `tograsp-data detect` on `cloud` with `args`, run in `cwd`.
fn detect(cwd: &Path, cloud: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tograsp-data"))
        .current_dir(cwd)
        .arg("detect")
        .arg(cloud)
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("the binary runs")
}

/// The grasps of a `tograsp.grasps/v1` file.
fn grasps(path: &Path) -> Vec<serde_json::Value> {
    let bytes = std::fs::read(path).expect("grasps.json written");
    let v: serde_json::Value = serde_json::from_slice(&bytes).expect("grasps.json is JSON");
    v["grasps"].as_array().expect("a grasps array").clone()
}

#[test]
fn detect_runs_outside_the_repository_on_its_built_in_weights() {
    let dir = scratch("detect-cli");
    let mug = root().join("static/demo/mug.pcd");
    let built_in = detect(&dir, &mug, &["--task", "grasp", "--top", "5", "--out", "a"]);
    assert!(built_in.status.success(), "{}", text(&built_in));
    assert!(
        text(&built_in).contains("lite weights: built in"),
        "{}",
        text(&built_in)
    );
    let a = grasps(&dir.join("a/grasps.json"));
    assert_eq!(a.len(), 5, "{}", text(&built_in));
    let png = std::fs::read(dir.join("a/detect.png")).expect("picture written");
    assert!(png.starts_with(b"\x89PNG"), "detect.png is a PNG");

    // The same weights as the repository's files: the same grasps.
    let models = root().join("static/models");
    let models = models.to_str().expect("a UTF-8 path");
    let from_files = detect(
        &dir,
        &mug,
        &[
            "--task", "grasp", "--top", "5", "--out", "b", "--models", models,
        ],
    );
    assert!(from_files.status.success(), "{}", text(&from_files));
    assert_eq!(a, grasps(&dir.join("b/grasps.json")));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn detect_names_a_malformed_cloud_and_a_missing_weights_folder() {
    let dir = scratch("detect-cli-errors");
    let junk = dir.join("junk.pcd");
    std::fs::write(
        &junk,
        b"# .PCD v0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 9\n",
    )
    .expect("junk written");
    let out = detect(&dir, &junk, &["--task", "grasp"]);
    assert!(!out.status.success(), "{}", text(&out));
    let said = text(&out);
    assert!(said.contains("Error:"), "{said}");
    assert!(!said.contains("panicked"), "{said}");
    assert!(!dir.join("out/detect/grasps.json").exists(), "{said}");

    let mug = root().join("static/demo/mug.pcd");
    let out = detect(
        &dir,
        &mug,
        &["--task", "grasp", "--models", "no-such-folder"],
    );
    assert!(!out.status.success(), "{}", text(&out));
    let said = text(&out);
    assert!(said.contains("no-such-folder/ien-lite.bpk"), "{said}");
    assert!(!said.contains("panicked"), "{said}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The grasps' positions (metres).
fn positions(grasps: &[serde_json::Value]) -> Vec<[f64; 3]> {
    grasps
        .iter()
        .map(|g| [0, 1, 2].map(|i| g["position"][i].as_f64().expect("a number")))
        .collect()
}

#[test]
fn a_cloud_in_millimetres_is_named_and_read_with_its_units() {
    let dir = scratch("detect-cli-units");
    let mug = root().join("static/demo/mug.pcd");
    let bytes = std::fs::read(&mug).expect("demo mug");
    let parsed = tograsp_core::io::parse_cloud(&bytes, Some("mug.pcd"), &Default::default())
        .expect("demo mug parses");
    let mm: String = parsed
        .cloud
        .points
        .iter()
        .map(|p| format!("{} {} {}\n", p[0] * 1000.0, p[1] * 1000.0, p[2] * 1000.0))
        .collect();
    let mm_file = dir.join("mug-mm.xyz");
    std::fs::write(&mm_file, mm).expect("written");

    let as_metres = detect(
        &dir,
        &mm_file,
        &["--task", "grasp", "--top", "5", "--out", "m"],
    );
    let said = text(&as_metres);
    assert!(as_metres.status.success(), "{said}");
    assert!(said.contains("warning: the cloud spans"), "{said}");
    assert!(said.contains("millimetres"), "{said}");
    assert!(said.contains("--units mm"), "{said}");

    let in_mm = detect(
        &dir,
        &mm_file,
        &[
            "--task", "grasp", "--top", "5", "--units", "mm", "--out", "mm",
        ],
    );
    let said = text(&in_mm);
    assert!(in_mm.status.success(), "{said}");
    assert!(!said.contains("warning"), "{said}");
    let got = positions(&grasps(&dir.join("mm/grasps.json")));
    assert_eq!(got.len(), 5, "{said}");
    // Read in its units, it is the demo mug again: the same best grasp, in metres.
    let metres = detect(
        &dir,
        &mug,
        &["--task", "grasp", "--top", "5", "--out", "ref"],
    );
    assert!(metres.status.success(), "{}", text(&metres));
    let want = positions(&grasps(&dir.join("ref/grasps.json")));
    let far = (0..3)
        .map(|i| (got[0][i] - want[0][i]).abs())
        .fold(0.0, f64::max);
    assert!(
        far < 1e-3,
        "best grasp at {:?}, in metres {:?}",
        got[0],
        want[0]
    );

    // The metre file read in millimetres: too small to be an object, and said so.
    let wrong = detect(
        &dir,
        &mug,
        &["--task", "grasp", "--units", "mm", "--out", "wrong"],
    );
    let said = text(&wrong);
    assert!(wrong.status.success(), "{said}");
    assert!(
        said.contains("warning: read in mm, the cloud spans 0.1 mm"),
        "{said}"
    );
    assert!(said.contains("If so, leave out --units"), "{said}");

    let bad = detect(&dir, &mug, &["--task", "grasp", "--units", "inch"]);
    assert!(!bad.status.success());
    assert!(
        text(&bad).contains("unknown units 'inch'"),
        "{}",
        text(&bad)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn detect_warns_of_a_task_the_heatmap_does_not_show() {
    let dir = scratch("detect-cli-presence");
    let mug = root().join("static/demo/mug.pcd");
    // The mug's own tasks: read present, no warning.
    let grasp = detect(&dir, &mug, &["--task", "grasp", "--top", "3", "--out", "g"]);
    let said = text(&grasp);
    assert!(grasp.status.success(), "{said}");
    assert!(said.contains("affordance presence: grasp 0."), "{said}");
    assert!(!said.contains("warning"), "{said}");
    // A knife's task on a mug: warned of, naming the tasks the heatmap does show.
    let cut = detect(&dir, &mug, &["--task", "cut", "--top", "3", "--out", "c"]);
    let said = text(&cut);
    assert!(cut.status.success(), "{said}");
    assert!(
        said.contains("warning: the heatmap shows little of cut on this cloud"),
        "{said}"
    );
    assert!(
        said.contains("may not afford cut; it reads grasp, wrap"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
