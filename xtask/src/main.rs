//! Build chores for tograsp, as `cargo xtask <command>`:
//!
//! - `test`: everything CI checks — rustfmt, clippy with warnings denied, the native test suite
//!   (with the independent peers from the test venv), the wasm32 build of the pipeline crate, and a
//!   short fuzz run of every parser. Ends with one `N passed, N failed` line.
//! - `demo`: the main job on the bundled demo cloud.
//! - `fuzz-smoke [SECONDS]`: only the fuzz runs.
//! - `bench`: the benchmarks (FPS, renderer).
//!
//! All cargo invocations share one target directory outside the clone (`$CARGO_TARGET_DIR`, else
//! `~/.cache/tograsp/target`) so CI on this machine reuses earlier builds.

use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let home =
                std::env::var_os("HOME").map_or_else(|| PathBuf::from("/tmp"), PathBuf::from);
            home.join(".cache/tograsp/target")
        })
}

fn venv_python() -> PathBuf {
    std::env::var_os("TOGRASP_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            let home =
                std::env::var_os("HOME").map_or_else(|| PathBuf::from("/tmp"), PathBuf::from);
            home.join(".cache/tograsp-venv/bin/python")
        })
}

/// One step of a run: a name and a command.
struct Step {
    name: &'static str,
    cmd: Command,
}

fn cargo(args: &[&str]) -> Command {
    let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    c.args(args)
        .current_dir(root())
        .env("CARGO_TARGET_DIR", target_dir());
    c
}

fn run_steps(steps: Vec<Step>) -> ExitCode {
    let (mut passed, mut failed) = (0usize, Vec::new());
    for mut s in steps {
        println!("\n==> {}", s.name);
        let t = Instant::now();
        let ok = s.cmd.status().map(|st| st.success()).unwrap_or(false);
        println!(
            "<== {} {} in {:.0} s",
            s.name,
            if ok { "ok" } else { "FAILED" },
            t.elapsed().as_secs_f64()
        );
        if ok {
            passed += 1;
        } else {
            failed.push(s.name);
        }
    }
    if !failed.is_empty() {
        println!("\nfailed steps: {}", failed.join(", "));
    }
    println!("\nxtask: {passed} passed, {} failed", failed.len());
    if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

const FUZZ_TARGETS: [&str; 4] = ["parse_ply", "parse_pcd", "parse_xyz", "parse_npy"];

fn fuzz_steps(seconds: u64) -> Vec<Step> {
    FUZZ_TARGETS
        .iter()
        .map(|t| {
            let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
            c.args(["fuzz", "run", "--fuzz-dir", "wasm_core/fuzz", t, "--"])
                .arg(format!("-max_total_time={seconds}"))
                .arg("-rss_limit_mb=2048")
                .current_dir(root())
                .env("CARGO_TARGET_DIR", target_dir().join("fuzz"))
                // cargo-fuzz needs nightly-only flags; the stable toolchain accepts them this way.
                .env("RUSTC_BOOTSTRAP", "1");
            Step { name: t, cmd: c }
        })
        .collect()
}

fn test_steps() -> Vec<Step> {
    let mut tests = cargo(&["test", "--workspace", "--all-targets"]);
    tests.env("TOGRASP_PYTHON", venv_python());
    if std::env::var_os("CI").is_some() {
        tests.env("TOGRASP_REQUIRE_PEERS", "1");
    }
    let mut steps = vec![
        Step {
            name: "rustfmt",
            cmd: cargo(&["fmt", "--all", "--check"]),
        },
        Step {
            name: "clippy",
            cmd: cargo(&[
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]),
        },
        Step {
            name: "tests",
            cmd: tests,
        },
        Step {
            name: "doc-tests",
            cmd: cargo(&["test", "--workspace", "--doc"]),
        },
        Step {
            name: "wasm32 build",
            cmd: cargo(&[
                "build",
                "-p",
                "tograsp-core",
                "--target",
                "wasm32-unknown-unknown",
                "--release",
            ]),
        },
    ];
    steps.extend(fuzz_steps(20));
    steps
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("test") => run_steps(test_steps()),
        Some("fuzz-smoke") => {
            let secs = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
            run_steps(fuzz_steps(secs))
        }
        Some("demo") => {
            let mut c = cargo(&[
                "run",
                "--release",
                "-p",
                "tograsp-train",
                "--bin",
                "tograsp-data",
                "--",
                "demo",
            ]);
            c.args(&args[1..]);
            run_steps(vec![Step {
                name: "demo",
                cmd: c,
            }])
        }
        Some("bench") => run_steps(vec![
            Step {
                name: "fps bench",
                cmd: cargo(&["bench", "-p", "tograsp-core", "--bench", "fps"]),
            },
            Step {
                name: "render bench",
                cmd: cargo(&["bench", "-p", "tograsp-train", "--bench", "render"]),
            },
        ]),
        _ => {
            eprintln!("usage: cargo xtask <test | demo | fuzz-smoke [SECONDS] | bench>");
            ExitCode::from(2)
        }
    }
}
