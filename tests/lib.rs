//! Helpers shared by tograsp's integration tests: where the read-only shared data and the test
//! venv's Python (with the independent reference peers) are, and how to run a peer.
//!
//! A test that needs something absent skips with a message on stderr, except when
//! `TOGRASP_REQUIRE_PEERS=1` (set by CI), where absence is a failure: CI must not pass by skipping.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn missing(what: &str, test: &str) -> Option<PathBuf> {
    if std::env::var("TOGRASP_REQUIRE_PEERS").is_ok_and(|v| v == "1") {
        panic!("{test}: {what} is required (TOGRASP_REQUIRE_PEERS=1) but absent");
    }
    eprintln!("skipping {test}: {what} is absent");
    None
}

/// `../shared/data` (or `$TOGRASP_DATA`), or `None` with a skip message.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let p = std::env::var_os("TOGRASP_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("../shared/data"));
    if p.join("real_captures").is_dir() {
        Some(p)
    } else {
        missing(&format!("the shared data at {}", p.display()), test)
    }
}

/// The test venv's Python (`$TOGRASP_PYTHON`, else `~/.cache/tograsp-venv/bin/python`), or `None`
/// with a skip message.
pub fn python(test: &str) -> Option<PathBuf> {
    let p = std::env::var_os("TOGRASP_PYTHON")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .map(|h| PathBuf::from(h).join(".cache/tograsp-venv/bin/python"))
        });
    match p {
        Some(p) if p.exists() => Some(p),
        _ => missing("the test venv's python (run tools/setup.sh)", test),
    }
}

/// Run `tests/peers/reference.py` with `args`, feeding `stdin`; returns stdout. Panics with the
/// peer's stderr when it fails.
pub fn run_peer(python: &PathBuf, args: &[&str], stdin: &str) -> String {
    let script = workspace_root().join("tests/peers/reference.py");
    let mut child = Command::new(python)
        .arg(script)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the reference peer");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("write to the peer");
    let out = child.wait_with_output().expect("peer output");
    assert!(
        out.status.success(),
        "reference peer {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

/// Files a peer wrote into a fresh temporary folder, with its `expected.json` already read; the
/// folder is removed when this is dropped.
pub struct PeerFiles {
    /// The folder.
    pub dir: PathBuf,
    /// `expected.json`.
    pub expected: serde_json::Value,
    /// `expected["points"]`.
    pub points: Vec<[f32; 3]>,
    /// `expected["colors"]`.
    pub colors: Vec<[u8; 3]>,
}

impl PeerFiles {
    /// Run `reference.py <command> DIR` and read what it wrote.
    pub fn write(python: &PathBuf, command: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("tograsp-peer-{command}-{}", std::process::id()));
        run_peer(python, &[command, &dir.to_string_lossy()], "");
        let text = std::fs::read_to_string(dir.join("expected.json")).expect("expected.json");
        let expected: serde_json::Value = serde_json::from_str(&text).expect("json");
        let points = serde_json::from_value(expected["points"].clone()).expect("points");
        let colors = serde_json::from_value(expected["colors"].clone()).expect("colors");
        Self {
            dir,
            expected,
            points,
            colors,
        }
    }
}

/// Where `reference.py tf`'s scipy put the wrist camera (`expected.json`'s queries): each stamp
/// (ns) and the camera's pose in `world` then.
pub fn wrist_camera_poses(expected: &serde_json::Value) -> Vec<(i64, nalgebra::Isometry3<f64>)> {
    let queries = expected["queries"].as_array().expect("queries");
    queries
        .iter()
        .map(|q| {
            let [x, y, z]: [f64; 3] =
                serde_json::from_value(q["position"].clone()).expect("position");
            let [qx, qy, qz, qw]: [f64; 4] =
                serde_json::from_value(q["orientation_xyzw"].clone()).expect("orientation");
            let rotation = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                qw, qx, qy, qz,
            ));
            let pose =
                nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), rotation);
            (q["stamp_ns"].as_i64().expect("stamp"), pose)
        })
        .collect()
}

/// How far apart two poses are: metres between their origins, radians between their rotations.
pub fn pose_gap(a: &nalgebra::Isometry3<f64>, b: &nalgebra::Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

impl Drop for PeerFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A long-running peer (`tests/peers/<script>`) whose stdout is read line by line; killed when
/// dropped.
pub struct LivePeer {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
}

impl LivePeer {
    /// Start `tests/peers/<script> <args…>` with piped stdin and stdout.
    pub fn start(python: &PathBuf, script: &str, args: &[&str]) -> Self {
        let mut child = Command::new(python)
            .arg(workspace_root().join("tests/peers").join(script))
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("start the peer");
        let out = child.stdout.take().expect("stdout");
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self { child, lines }
    }

    /// The next line, waiting at most `secs` seconds; panics on timeout or exit.
    pub fn line(&self, secs: u64) -> String {
        self.lines
            .recv_timeout(std::time::Duration::from_secs(secs))
            .unwrap_or_else(|e| panic!("no line from the peer within {secs} s: {e}"))
    }

    /// Lines as JSON until one has `"event": event`; returns it and those before it.
    pub fn until_event(
        &self,
        event: &str,
        secs: u64,
    ) -> (serde_json::Value, Vec<serde_json::Value>) {
        let mut before = Vec::new();
        loop {
            let v: serde_json::Value = serde_json::from_str(&self.line(secs)).expect("JSON line");
            if v["event"] == event {
                return (v, before);
            }
            before.push(v);
        }
    }

    /// Every line that arrives within `secs` seconds of quiet.
    pub fn drain(&self, secs: u64) -> Vec<String> {
        let mut v = Vec::new();
        while let Ok(l) = self
            .lines
            .recv_timeout(std::time::Duration::from_secs(secs))
        {
            v.push(l);
        }
        v
    }
}

impl Drop for LivePeer {
    fn drop(&mut self) {
        drop(self.child.stdin.take());
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
