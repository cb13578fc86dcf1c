//! `tools/train-report-runs.sh`, the script that trains the results page's runs, driven with a
//! stand-in trainer that only writes a checkpoint at the step it is asked for: the ablation
//! advances in stages on one cosine over all its steps, keeps a weights copy per stage, takes a
//! cut run on where it stopped, and refuses to take a run on with other arguments than it was
//! started with (a new `AFFORDANCE_STEPS` moves the cosine's end) or a run of an older recipe;
//! a slow run's stage does not hold the other runs back, and a failed one stops that run alone.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A stand-in for `tograsp-train`: logs its arguments, then writes the checkpoint (`state.json`
/// at `--steps`, and the weights) into `--out`, as a finished training command does, and logs
/// that it finished. A run whose folder name is `$SLOW` takes 3 s a call; the call `$FAIL`
/// (`<run folder name>:<steps>`) fails without a checkpoint.
const TRAINER: &str = r#"#!/usr/bin/env bash
set -eu
log="$(dirname "$0")/calls.log"
echo "$*" >> "$log"
while [[ $# -gt 0 ]]; do
  case $1 in --steps) s=$2; shift;; --out) o=$2; shift;; esac
  shift
done
name=$(basename "$o")
[[ $name != "${SLOW:-}" ]] || sleep 3
[[ $name:$s != "${FAIL:-}" ]] || exit 1
touch "$o/affordance.bpk" "$o/ien.bpk"
echo "{\"step\":$s}" > "$o/state.json"
echo "done $name $s" >> "$log"
"#;

mod common;
use common::output_text as text;

/// A scratch folder holding the stand-in trainer.
fn scratch(name: &str) -> PathBuf {
    let dir = common::scratch(name);
    let trainer = dir.join("trainer");
    std::fs::write(&trainer, TRAINER).expect("trainer");
    std::fs::set_permissions(&trainer, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    dir
}

/// The script run on `dir`'s runs folder with the ablation at `steps` in 250-step stages and
/// the latent sweep at 20 steps with one seed.
fn script(dir: &Path, steps: u32) -> Output {
    script_with(dir, steps, &[])
}

/// [`script`] with more settings for the stand-in trainer.
fn script_with(dir: &Path, steps: u32, env: &[(&str, &str)]) -> Output {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    Command::new("bash")
        .arg(root.join("tools/train-report-runs.sh"))
        .env("TOGRASP_TRAINER", dir.join("trainer"))
        .env("RUNS", dir.join("runs"))
        .env("LATENT_STEPS", "20")
        .env("LATENT_SEEDS", "1")
        .env("AFFORDANCE_STEPS", steps.to_string())
        .env("STAGE", "250")
        .env("JOBS", "2")
        .envs(env.iter().copied())
        .output()
        .expect("bash runs the script")
}

#[test]
fn the_ablation_trains_in_stages_on_one_cosine_and_refuses_another_recipe() {
    let dir = scratch("report-runs");
    let runs = dir.join("runs");
    let out = script(&dir, 500);
    assert!(out.status.success(), "{}", text(&out));
    let all = runs.join("affordance-all");
    // Every stage kept, the run at the last one, its arguments written down.
    for copy in ["affordance-step250.bpk", "affordance-step500.bpk"] {
        assert!(all.join(copy).exists(), "{copy}: {}", text(&out));
    }
    let state = std::fs::read_to_string(all.join("state.json")).expect("state");
    assert_eq!(state.trim(), r#"{"step":500}"#);
    let args = std::fs::read_to_string(all.join("args.txt")).expect("args.txt");
    assert_eq!(
        args.trim(),
        "affordance --streams point,edge,mhsa --lr-schedule cosine --lr-horizon 500"
    );
    // Each stage's command trains to its stage, on the cosine that ends at the last one.
    let calls = std::fs::read_to_string(dir.join("calls.log")).expect("calls");
    let coords: Vec<&str> = calls
        .lines()
        .filter(|l| l.contains("--coords-only") && !l.starts_with("done"))
        .collect();
    assert_eq!(coords.len(), 2, "{calls}");
    assert!(
        coords[0].contains("--lr-horizon 500 --steps 250"),
        "{calls}"
    );
    assert!(
        coords[1].contains("--lr-horizon 500 --steps 500"),
        "{calls}"
    );
    // The latent sweep trained first, without a horizon of its own.
    assert!(
        calls.contains("ien --latent 2 --seed 1 --pool 8 --lr-schedule cosine --steps 20"),
        "{calls}"
    );

    // Run again: everything is at its step, nothing trains.
    std::fs::remove_file(dir.join("calls.log")).expect("calls");
    let again = script(&dir, 500);
    assert!(again.status.success(), "{}", text(&again));
    assert!(!dir.join("calls.log").exists(), "{}", text(&again));

    // Taken on to more steps would move the cosine's end: refused, nothing trained, and the
    // run's checkpoint untouched.
    let longer = script(&dir, 750);
    assert!(!longer.status.success(), "{}", text(&longer));
    assert!(
        text(&longer).contains("affordance-all was started with"),
        "{}",
        text(&longer)
    );
    assert!(!dir.join("calls.log").exists(), "{}", text(&longer));
    let state = std::fs::read_to_string(all.join("state.json")).expect("state");
    assert_eq!(state.trim(), r#"{"step":500}"#);

    // A run with a checkpoint from before args.txt (an older recipe) is refused too.
    for v in ["edge-mhsa", "point-mhsa", "point-edge", "all", "coords"] {
        std::fs::remove_file(runs.join(format!("affordance-{v}/args.txt"))).expect("args");
    }
    let old = script(&dir, 750);
    assert!(!old.status.success(), "{}", text(&old));
    assert!(
        text(&old).contains("has a checkpoint but no args.txt"),
        "{}",
        text(&old)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The line of `log` at which `needle` first occurs.
fn line_of(log: &str, needle: &str) -> usize {
    log.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("no {needle:?} in {log}"))
}

#[test]
fn a_slow_run_holds_no_other_back_and_a_failed_run_stops_alone() {
    let dir = scratch("report-runs-queue");
    let runs = dir.join("runs");
    let out = script_with(
        &dir,
        750,
        &[
            ("SLOW", "affordance-all"),
            ("FAIL", "affordance-coords:500"),
        ],
    );
    let said = text(&out);
    assert!(!out.status.success(), "{said}");
    let calls = std::fs::read_to_string(dir.join("calls.log")).expect("calls");
    // While the slow run trains its first stage, a free worker takes the next runs' second
    // stage rather than waiting for it.
    assert!(
        line_of(
            &calls,
            "--streams edge,mhsa --lr-schedule cosine --lr-horizon 750 --steps 500"
        ) < line_of(&calls, "done affordance-all 250"),
        "{calls}"
    );
    // The slow run's stages wait for each other, and it reaches the end with every copy.
    let all = runs.join("affordance-all");
    for copy in [250, 500, 750] {
        assert!(
            all.join(format!("affordance-step{copy}.bpk")).exists(),
            "{copy}: {said}"
        );
    }
    assert!(
        line_of(&calls, "done affordance-all 250")
            < line_of(
                &calls,
                "--streams point,edge,mhsa --lr-schedule cosine --lr-horizon 750 --steps 500"
            ),
        "{calls}"
    );
    // The failed run stops at its last good stage, named, and trains no further.
    assert!(
        said.contains("affordance-coords failed at step 500"),
        "{said}"
    );
    assert!(
        said.contains("affordance-coords is not at step 500"),
        "{said}"
    );
    let coords = runs.join("affordance-coords");
    let state = std::fs::read_to_string(coords.join("state.json")).expect("state");
    assert_eq!(state.trim(), r#"{"step":250}"#);
    assert!(!coords.join("affordance-step500.bpk").exists(), "{said}");
    assert!(
        !calls.contains("--coords-only --lr-schedule cosine --lr-horizon 750 --steps 750"),
        "{calls}"
    );
    // The others went on to the end.
    for v in ["edge-mhsa", "point-mhsa", "point-edge"] {
        let state = std::fs::read_to_string(runs.join(format!("affordance-{v}/state.json")))
            .expect("state");
        assert_eq!(state.trim(), r#"{"step":750}"#, "{v}: {said}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
