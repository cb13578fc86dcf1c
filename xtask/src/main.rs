//! Build chores for tograsp, as `cargo xtask <command>`:
//!
//! - `test`: everything CI checks — rustfmt, clippy with warnings denied, rustdoc with broken
//!   links denied, the native test suite (with the independent peers from the test venv), the
//!   browser app build, the core's wasm tests in headless Chromium (wasm-pack), the page end to
//!   end in Chromium (playwright-core), and a short fuzz run of every parser. Ends with one
//!   `N passed, N failed` line.
//! - `demo [--no-serve]`: the main job — the native pipeline on the bundled demo cloud (JSON and
//!   pictures in `out/demo`), then the browser app built and served on http://127.0.0.1:8080/app/.
//! - `web`: build the browser app into `static/app/` — the pipeline crate for wasm32 (release,
//!   simd128), its JavaScript bindings (wasm-bindgen, pinned), and the TypeScript front end (npm,
//!   esbuild) — with the demo clouds listed in `static/app/demo/index.json`.
//! - `serve [PORT]`: build the app and serve `static/` on 127.0.0.1 (default port 8080).
//! - `fuzz-smoke [SECONDS]`: only the fuzz runs.
//! - `bench`: the benchmarks (FPS, renderer).
//!
//! All cargo invocations share one target directory outside the clone (`$CARGO_TARGET_DIR`, else
//! `~/.cache/tograsp/target`) so CI on this machine reuses earlier builds.

use std::path::PathBuf;
use std::process::{Command, ExitCode};
use std::time::Instant;

/// The workspace root: from the `CARGO_MANIFEST_DIR` that `cargo xtask` (`cargo run`) sets, so
/// that a binary another checkout built into a shared target folder still works on this one;
/// the folder it was built in otherwise.
fn root() -> PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from)
        .join("..")
}

/// `$var`, else `in_home` under `$HOME` (`/tmp` without one).
fn env_or_home(var: &str, in_home: &str) -> PathBuf {
    std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| {
        std::env::var_os("HOME")
            .map_or_else(|| PathBuf::from("/tmp"), PathBuf::from)
            .join(in_home)
    })
}

fn target_dir() -> PathBuf {
    env_or_home("CARGO_TARGET_DIR", ".cache/tograsp/target")
}

fn venv_python() -> PathBuf {
    env_or_home("TOGRASP_PYTHON", ".cache/tograsp-venv/bin/python")
}

/// viser 1.1.1's client page, as `tools/setup.sh` extracts it from the viser wheel
/// (`$TOGRASP_VISER_CLIENT/index.html`, else `~/.cache/tograsp/viser-1.1.1/index.html`).
fn viser_client() -> PathBuf {
    env_or_home("TOGRASP_VISER_CLIENT", ".cache/tograsp/viser-1.1.1").join("index.html")
}

/// The shared data folder (`$TOGRASP_DATA`, else `../shared/data`).
fn shared_data() -> PathBuf {
    std::env::var_os("TOGRASP_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/data"))
}

/// `name` on the PATH, or the bare name (the step then fails with a clear spawn error).
fn which(name: &str) -> PathBuf {
    std::env::var_os("PATH")
        .and_then(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join(name))
                .find(|f| f.is_file())
        })
        .unwrap_or_else(|| PathBuf::from(name))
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

/// Every fuzz target, with its cargo-fuzz folder: the core's file parsers and the bridge's
/// decoders of network input.
const FUZZ_TARGETS: [(&str, &str); 7] = [
    ("wasm_core/fuzz", "parse_ply"),
    ("wasm_core/fuzz", "parse_pcd"),
    ("wasm_core/fuzz", "parse_xyz"),
    ("wasm_core/fuzz", "parse_npy"),
    ("bridge/fuzz", "decode_pointcloud2"),
    ("bridge/fuzz", "decode_ros2_messages"),
    ("bridge/fuzz", "parse_ws_messages"),
];

fn fuzz_steps(seconds: u64) -> Vec<Step> {
    FUZZ_TARGETS
        .iter()
        .map(|&(dir, t)| {
            let mut c = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
            c.args(["fuzz", "run", "--fuzz-dir", dir, t, "--"])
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

/// The wasm-bindgen CLI version, equal to the `wasm-bindgen` crate pinned in wasm_core.
const WASM_BINDGEN: &str = "0.2.130";

/// Whether the installed wasm-bindgen CLI is the pinned one (its output must match the crate).
fn wasm_bindgen_ok() -> bool {
    let v = Command::new("wasm-bindgen")
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    if v.contains(WASM_BINDGEN) {
        return true;
    }
    eprintln!(
        "wasm-bindgen {WASM_BINDGEN} is needed (found: {:?}); run bash tools/setup.sh",
        v.trim()
    );
    false
}

fn web_steps() -> Vec<Step> {
    let wasm = target_dir().join("wasm32-unknown-unknown/release/tograsp_core.wasm");
    // Two builds of the core: flex only (3 MB, the fastest on the CPU: compiling wgpu in slowed
    // flex by about 1.5× in the browser) and with WebGPU (30 MB), loaded only where the browser
    // gives an adapter. Each is built, then bound, before the other overwrites the .wasm.
    let build = |features: &[&str]| {
        let mut args = vec![
            "build",
            "-p",
            "tograsp-core",
            "--lib",
            "--target",
            "wasm32-unknown-unknown",
            "--release",
        ];
        args.extend_from_slice(features);
        cargo(&args)
    };
    let bindgen = |out: &str| {
        let mut b = Command::new("wasm-bindgen");
        b.args(["--target", "web", "--out-dir", out])
            .arg(&wasm)
            .current_dir(root());
        b
    };
    let mut npm_ci = Command::new("npm");
    npm_ci
        .args(["ci", "--no-audit", "--no-fund", "--loglevel=error"])
        .current_dir(root().join("web"));
    let mut npm_build = Command::new("npm");
    npm_build
        .args(["run", "build", "--silent"])
        .current_dir(root().join("web"));
    let mut demos = Command::new(std::env::current_exe().unwrap_or_else(|_| "xtask".into()));
    demos.arg("web-demos").current_dir(root());
    // Gzip copies beside the builds, which the bridge serves to browsers that take gzip
    // (30 MB → 4.8 MB for WebGPU, 3.1 → 0.7 MB for flex).
    let mut gzip = Command::new("gzip");
    gzip.args([
        "--keep",
        "--force",
        "static/app/pkg/tograsp_core_bg.wasm",
        "static/app/pkg-webgpu/tograsp_core_bg.wasm",
    ])
    .current_dir(root());
    vec![
        Step {
            name: "wasm32 build, flex (release, simd128)",
            cmd: build(&[]),
        },
        Step {
            name: "wasm-bindgen, flex",
            cmd: bindgen("static/app/pkg"),
        },
        // With the core's wasm test target, so the dependencies are built with the features the
        // headless-Chromium tests (`wasm-pack test --release --features webgpu`) unify them to,
        // and those tests then compile nothing again (cold, this tree took about 20 min on a
        // 2-core machine).
        Step {
            name: "wasm32 build, WebGPU (release, simd128)",
            cmd: build(&["--features", "webgpu", "--test", "wasm"]),
        },
        Step {
            name: "wasm-bindgen, WebGPU",
            cmd: bindgen("static/app/pkg-webgpu"),
        },
        Step {
            name: "gzip copies of the builds",
            cmd: gzip,
        },
        Step {
            name: "npm ci",
            cmd: npm_ci,
        },
        Step {
            name: "front end build",
            cmd: npm_build,
        },
        Step {
            name: "demo clouds",
            cmd: demos,
        },
    ]
}

/// Copy the demo clouds into `static/app/demo/` and list them: the bundled mug and, when the
/// shared data is at hand, the real captures (copied into the ignored build output only).
fn web_demos() -> std::io::Result<()> {
    let out = root().join("static/app/demo");
    std::fs::create_dir_all(&out)?;
    let mut list = vec![];
    // `scene`: the cloud is a scene, and the app ticks "isolate the object" for it.
    let mut add = |src: PathBuf, name: String, scene: bool| -> std::io::Result<()> {
        let file = src
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        std::fs::copy(&src, out.join(&file))?;
        list.push(format!(
            "{{\"name\": \"{name}\", \"url\": \"demo/{file}\", \"scene\": {scene}}}"
        ));
        Ok(())
    };
    add(
        root().join("static/demo/mug.pcd"),
        "procedural mug (bundled)".into(),
        false,
    )?;
    add(
        root().join("static/demo/mug-on-table.pcd"),
        "procedural mug on a table, a box beside it (bundled scene: isolate)".into(),
        true,
    )?;
    let shared = shared_data().join("real_captures");
    for rel in [
        "grasp_mug/mug1_real.pcd",
        "grasp_mug/mug2_real.pcd",
        "mechmind2/knife1.xyz",
    ] {
        let p = shared.join(rel);
        if p.exists() {
            add(p, format!("real capture: {rel}"), false)?;
        }
    }
    std::fs::write(out.join("index.json"), format!("[{}]\n", list.join(", ")))
}

/// The whole loop on this machine until Ctrl-C: tograsp-bridge serves `static/` (the app at
/// `/app/`) on 127.0.0.1:`port`, its demo camera streams the bundled mug as PointCloud2 over
/// Zenoh, and its stand-in controller accepts the grasps the page sends.
fn serve_bridge(port: &str) -> ExitCode {
    let build = cargo(&[
        "build",
        "--release",
        "-p",
        "tograsp-bridge",
        "--bin",
        "tograsp-bridge",
    ]);
    let code = run_steps(vec![Step {
        name: "build the bridge",
        cmd: build,
    }]);
    if code != ExitCode::SUCCESS {
        return code;
    }
    let bin = target_dir().join("release/tograsp-bridge");
    let (bridge_ep, controller_ep) = ("tcp/127.0.0.1:7447", "tcp/127.0.0.1:7448");
    let spawn = |args: &[&str]| Command::new(&bin).args(args).current_dir(root()).spawn();
    let helpers = [
        spawn(&["controller", "--listen", controller_ep]),
        spawn(&[
            "camera",
            "static/demo/mug.pcd",
            "--rate",
            "0.5",
            "--connect",
            bridge_ep,
        ]),
    ];
    let token = format!("demo-{}", std::process::id());
    println!("\nthe app, with the demo camera and controller: http://127.0.0.1:{port}/app/?token={token}  (Ctrl-C stops)");
    let client = viser_client();
    let mut viser = Vec::new();
    if client.exists() {
        println!("the same in the viser 1.1.1 client: http://127.0.0.1:{port}/viser/?websocket=ws://127.0.0.1:{port}/viser?token={token}");
        viser = vec!["--viser-client".into(), client.into_os_string()];
    }
    let bind = format!("127.0.0.1:{port}");
    let status = Command::new(&bin)
        .args([
            "serve", "--bind", &bind, "--static", "static", "--token", &token,
        ])
        .args(["--listen", bridge_ep, "--connect", controller_ep])
        .args(viser)
        .current_dir(root())
        .status();
    for mut h in helpers.into_iter().flatten() {
        let _ = h.kill();
        let _ = h.wait();
    }
    match status {
        Ok(s) if s.success() => ExitCode::SUCCESS,
        Ok(s) => {
            eprintln!("tograsp-bridge serve: {s}");
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("tograsp-bridge serve: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The cloud the browser tests run on: a real capture when ../shared is there, else the demo mug.
fn e2e_cloud() -> PathBuf {
    let capture = shared_data().join("real_captures/grasp_mug/mug1_real.pcd");
    if capture.exists() {
        capture
    } else {
        root().join("static/demo/mug.pcd")
    }
}

/// The browser end-to-end runs: the page on a file, then the whole robot loop (bridge, demo
/// camera, an independent Python controller) on the same real capture, from the app and from the
/// official viser client.
fn browser_e2e_steps(steps: &mut Vec<Step>, e2e: Command) {
    steps.push(Step {
        name: "browser end-to-end",
        cmd: e2e,
    });
    // The bridge binary as the test suite built it (cargo builds a package's binaries for its
    // integration tests): the same features, so nothing is compiled again.
    steps.push(Step {
        name: "build the bridge",
        cmd: native_test(&["--all-targets", "--no-run"]),
    });
    let cloud = e2e_cloud();
    let mut robot = Command::new("node");
    robot
        .arg("e2e/robot.mjs")
        .arg(target_dir().join("debug/tograsp-bridge"))
        .arg(venv_python())
        .arg(cloud)
        .args(["grasp", "../out/e2e/robot.png"])
        .current_dir(root().join("web"));
    steps.push(Step {
        name: "robot loop end-to-end (bridge, camera, Python controller, Chromium)",
        cmd: robot,
    });
    let mut viser = Command::new("node");
    viser
        .arg("e2e/viser.mjs")
        .arg(target_dir().join("debug/tograsp-bridge"))
        .arg(venv_python())
        .arg(viser_client())
        .arg(e2e_cloud())
        .args(["pour", "../out/e2e/viser.png"])
        .current_dir(root().join("web"));
    steps.push(Step {
        name: "viser 1.1.1 client end-to-end (bridge, camera, Python controller, Chromium)",
        cmd: viser,
    });
}

/// The features every native check builds with. burn's wgpu backend is among them, so the test
/// suite also trains on wgpu (lavapipe's software Vulkan where there is no GPU) and across wgpu +
/// flex (`train/tests/data_parallel.rs`). Clippy, the tests, the doc-tests and the bridge that the
/// browser runs use share this one set, so a cold machine compiles the dependency tree once for
/// them rather than once per feature set.
const NATIVE_FEATURES: &str = "tograsp-train/wgpu";

/// `cargo test --workspace` with [`NATIVE_FEATURES`] and the given selection.
fn native_test(selection: &[&str]) -> Command {
    let mut args = vec!["test", "--workspace", "--features", NATIVE_FEATURES];
    args.extend_from_slice(selection);
    cargo(&args)
}

fn test_steps() -> Vec<Step> {
    let mut tests = native_test(&["--all-targets"]);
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
                "--features",
                NATIVE_FEATURES,
                "--",
                "-D",
                "warnings",
            ]),
        },
        Step {
            name: "clippy (wasm32: the browser bindings)",
            cmd: cargo(&[
                "clippy",
                "-p",
                "tograsp-core",
                "--target",
                "wasm32-unknown-unknown",
                "--all-targets",
                "--features",
                "webgpu",
                "--",
                "-D",
                "warnings",
            ]),
        },
        Step {
            name: "rustdoc (broken links denied)",
            cmd: {
                let mut doc = cargo(&[
                    "doc",
                    "--workspace",
                    "--no-deps",
                    "--features",
                    NATIVE_FEATURES,
                ]);
                doc.env("RUSTDOCFLAGS", "-D warnings");
                doc
            },
        },
        Step {
            name: "tests",
            cmd: tests,
        },
        Step {
            name: "doc-tests",
            cmd: native_test(&["--doc"]),
        },
    ];
    // The browser: the app build (wasm32 + bindings + front end), the core's tests in headless
    // Chromium (wasm-pack), and the served page driven end to end in Chromium.
    steps.extend(web_steps());
    let mut wasm_tests = Command::new("wasm-pack");
    wasm_tests
        .args([
            "test",
            "--headless",
            "--chrome",
            "--release",
            "--chromedriver",
        ])
        .arg(which("chromedriver"))
        .args(["--", "--test", "wasm", "--features", "webgpu"])
        .current_dir(root().join("wasm_core"))
        .env("CARGO_TARGET_DIR", target_dir())
        // The WebGPU test runs on SwiftShader, a software GPU: minutes, not the default 20 s.
        .env("WASM_BINDGEN_TEST_TIMEOUT", "900");
    steps.push(Step {
        name: "wasm tests in headless Chromium",
        cmd: wasm_tests,
    });
    let mut e2e = Command::new("node");
    let cloud = e2e_cloud();
    e2e.arg("e2e/app.mjs")
        .arg(cloud)
        .args(["grasp", "../out/e2e/app.png"])
        .current_dir(root().join("web"));
    browser_e2e_steps(&mut steps, e2e);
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
        Some("demo") if !wasm_bindgen_ok() => ExitCode::FAILURE,
        Some("demo") => {
            let serve = !args.iter().any(|a| a == "--no-serve");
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
            c.args(args[1..].iter().filter(|a| *a != "--no-serve"));
            let mut steps = vec![Step {
                name: "native demo",
                cmd: c,
            }];
            steps.extend(web_steps());
            let code = run_steps(steps);
            if code != ExitCode::SUCCESS || !serve {
                return code;
            }
            serve_bridge("8080")
        }
        Some("web") if !wasm_bindgen_ok() => ExitCode::FAILURE,
        Some("web") => run_steps(web_steps()),
        Some("web-demos") => match web_demos() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("demo clouds: {e}");
                ExitCode::FAILURE
            }
        },
        Some("serve") if !wasm_bindgen_ok() => ExitCode::FAILURE,
        Some("serve") => {
            let code = run_steps(web_steps());
            if code != ExitCode::SUCCESS {
                return code;
            }
            serve_bridge(args.get(1).map_or("8080", String::as_str))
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
            Step {
                name: "bridge relay bench",
                cmd: cargo(&["bench", "-p", "tograsp-bridge", "--bench", "relay"]),
            },
        ]),
        _ => {
            eprintln!("usage: cargo xtask <test | demo [--no-serve] | web | serve [PORT] | fuzz-smoke [SECONDS] | bench>");
            ExitCode::from(2)
        }
    }
}
