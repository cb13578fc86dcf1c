//! Relay benchmark: a camera peer publishes 200,000-point PointCloud2 clouds at 30 Hz over real
//! Zenoh; the bridge's server relays them to several websocket clients; each client measures the
//! latency from publication (the header stamp) to arrival and how many clouds it got. Then grasp
//! delivery: websocket send → PoseStamped → controller acknowledgement → delivery message.
//! Prints a Markdown table. `RELAY_SECONDS` (default 10) sets the streaming time, `RELAY_CLIENTS`
//! (default "1,4") the client counts, `RELAY_POINTS` the cloud size; the bridge's resident memory
//! is sampled every 5 s, and the range from 10 s on is printed (`RELAY_SECONDS=600` is the
//! 10-minute soak). A last row relays to one client for a wrist camera (`[robot] tf = true`,
//! the default `tf_wait_ms`) whose robot sends no `/tf` at all: each cloud waits for transforms
//! that never come, and the relay's rate shows whether that wait holds it back.
//!
//! Run: `cargo bench -p tograsp-bridge --bench relay` (or `cargo xtask bench`).

#[path = "../tests/common/mod.rs"]
mod common;

use futures_util::{SinkExt, StreamExt};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tograsp_bridge::config::{CameraSettings, HttpConfig};
use tograsp_bridge::grasp_out::{demo_controller, AckStatus, GraspOut, GraspOutConfig};
use tograsp_bridge::robot::Robot;
use tograsp_bridge::robot_frame::{RobotConfig, RobotFrame};
use tograsp_bridge::ros2::pointcloud2::{encode, Header, TYPE_HASH, TYPE_NAME};
use tograsp_bridge::ros2::rmw::{Attachment, TopicKey};
use tograsp_bridge::server::{relay_camera, router, ServerState};
use tograsp_bridge::session::Distro;
use tograsp_bridge::ws_protocol::decode_cloud;
use tograsp_core::PointCloud;
use tokio_tungstenite::tungstenite::Message;
use zenoh::Wait;

fn env_or<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |pages| pages * 4096.0 / f64::from(1u32 << 20))
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let seconds: f64 = env_or("RELAY_SECONDS", 10.0);
    let points: usize = env_or("RELAY_POINTS", 200_000);
    let clients: Vec<usize> = std::env::var("RELAY_CLIENTS")
        .unwrap_or_else(|_| "1,4".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    println!("relay: {points}-point clouds at 30 Hz for {seconds} s per row, Zenoh peer → bridge → websocket clients on 127.0.0.1");
    println!("| robot | clients | sent | received per client (mean) | rate per client (Hz) | latency p50 (ms) | p99 (ms) | RSS start → end (MiB) |\n|---|---|---|---|---|---|---|---|");
    for &k in &clients {
        rt.block_on(relay_row(k, points, seconds, false));
    }
    rt.block_on(relay_row(1, points, seconds, true));
    rt.block_on(delivery_row());
}

/// A wrist camera's robot (`tf = true`, the default wait) on `bridge`, whose `/tf` nobody sends.
fn silent_wrist(bridge: &zenoh::Session) -> Robot {
    let frame = RobotFrame::from_config(&RobotConfig {
        base_frame: "panda_link0".into(),
        tf: true,
        ..RobotConfig::default()
    })
    .expect("tf config")
    .expect("a base frame");
    Robot::start(bridge, frame, 0, Distro::Jazzy).expect("robot on /tf")
}

async fn start_server(bridge: &zenoh::Session, max_points: usize, robot: Option<Robot>) -> String {
    let camera = CameraSettings {
        max_points,
        ..CameraSettings::default()
    };
    let (clouds, relay) = relay_camera(bridge, &camera, robot).expect("camera");
    // The relay (and its placer) lives as long as the server.
    let relay = Arc::new(relay);
    let out =
        Arc::new(GraspOut::start(bridge, &GraspOutConfig::default(), None).expect("grasp out"));
    let http = HttpConfig {
        sends_per_minute: 100_000,
        ..HttpConfig::default()
    };
    let state = ServerState::new(http, "bench".into(), camera.topic, clouds, Some(out));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr").to_string();
    tokio::spawn(async move {
        let _relay = relay;
        let _ = axum::serve(listener, router(state)).await;
    });
    addr
}

async fn relay_row(k: usize, points: usize, seconds: f64, silent_tf: bool) {
    let (bridge, camera, _) = common::sessions();
    let robot = silent_tf.then(|| silent_wrist(&bridge));
    let addr = start_server(&bridge, points, robot).await;
    let mut tasks = Vec::new();
    for _ in 0..k {
        let url = format!("ws://{addr}/ws");
        let (mut ws, _) = tokio_tungstenite::connect_async(url)
            .await
            .expect("connect");
        tasks.push(tokio::spawn(async move {
            let mut lat = Vec::new();
            while let Ok(Some(Ok(m))) =
                tokio::time::timeout(Duration::from_secs(3), ws.next()).await
            {
                if let Message::Binary(b) = m {
                    if let Ok((meta, _)) = decode_cloud(&b) {
                        lat.push((now_ns() - meta.stamp_ns) as f64 / 1e6);
                    }
                }
            }
            let _ = ws.close(None).await;
            lat
        }));
    }
    tokio::time::sleep(Duration::from_millis(700)).await;
    let rss0 = rss_mib();
    // Resident memory every 5 s while streaming, to see whether it grows with time.
    let sampler = tokio::spawn(async move {
        let mut v = Vec::new();
        let mut tick = tokio::time::interval(Duration::from_secs(5));
        loop {
            tick.tick().await;
            v.push(rss_mib());
            if v.len() as f64 * 5.0 >= seconds {
                return v;
            }
        }
    });
    let key = TopicKey::new(0, "/camera/depth/points", TYPE_NAME, TYPE_HASH)
        .expect("key")
        .expr();
    let cloud = PointCloud::from_points(
        (0..points)
            .map(|i| [(i % 640) as f32 * 0.001, (i / 640) as f32 * 0.001, 0.6])
            .collect(),
    );
    let sent = tokio::task::spawn_blocking(move || {
        let publisher = camera.declare_publisher(key).wait().expect("publisher");
        let period = Duration::from_secs_f64(1.0 / 30.0);
        let start = Instant::now();
        let mut n = 0u64;
        while start.elapsed().as_secs_f64() < seconds {
            let t = now_ns();
            let header = Header {
                sec: (t / 1_000_000_000) as i32,
                nanosec: (t % 1_000_000_000) as u32,
                frame_id: "bench".into(),
            };
            let att = Attachment {
                sequence: n as i64 + 1,
                timestamp_ns: t,
                gid: [3; 16],
            };
            publisher
                .put(encode(&cloud, &header, false))
                .attachment(att.encode())
                .wait()
                .expect("put");
            n += 1;
            std::thread::sleep(
                (start + period.mul_f64(n as f64)).saturating_duration_since(Instant::now()),
            );
        }
        n
    })
    .await
    .expect("camera");
    let mut all = Vec::new();
    let mut counts = Vec::new();
    for t in tasks {
        let l = t.await.expect("client");
        counts.push(l.len());
        all.extend(l);
    }
    let mean = counts.iter().sum::<usize>() as f64 / counts.len().max(1) as f64;
    let p50 = percentile(&mut all, 0.5);
    let p99 = percentile(&mut all, 0.99);
    let samples = sampler.await.unwrap_or_default();
    // After the first samples (buffers warming up), the range of the rest.
    let steady = &samples[samples.len().min(2)..];
    let lo = steady.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = steady.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Runs shorter than 15 s have no steady-state samples to show.
    let range = if steady.is_empty() {
        String::new()
    } else {
        format!(" (from 10 s on: {lo:.0}–{hi:.0}, {} samples)", steady.len())
    };
    println!(
        "| {} | {k} | {sent} | {mean:.0} | {:.1} | {p50:.1} | {p99:.1} | {rss0:.0} → {:.0}{range} |",
        if silent_tf {
            "wrist camera, `/tf` silent"
        } else {
            "none"
        },
        mean / seconds,
        rss_mib(),
    );
}

async fn delivery_row() {
    let (bridge, controller, _) = common::sessions();
    let _c = demo_controller(
        &controller,
        &GraspOutConfig::default(),
        AckStatus::Accepted,
        |_| {},
    )
    .expect("controller");
    let addr = start_server(&bridge, 1000, None).await;
    let url = format!("ws://{addr}/ws?token=bench");
    let (mut ws, _) = tokio_tungstenite::connect_async(url)
        .await
        .expect("connect");
    tokio::time::sleep(Duration::from_millis(700)).await;
    let mut lat = Vec::new();
    for i in 0..200 {
        let msg = serde_json::json!({
            "type": "send",
            "grasp": {"id": format!("b{i}"), "task": "grasp", "score": 0.9, "width": 0.03,
                      "position": [0.0, 0.0, 0.5], "orientation_xyzw": [0.0, 0.0, 0.0, 1.0]},
            "frame_id": "bench", "stamp_ns": 1
        });
        let t = Instant::now();
        ws.send(Message::text(msg.to_string())).await.expect("send");
        loop {
            match ws.next().await {
                Some(Ok(Message::Text(txt))) if txt.as_str().contains("\"delivery\"") => break,
                Some(Ok(_)) => {}
                _ => panic!("connection lost"),
            }
        }
        lat.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let p50 = percentile(&mut lat, 0.5);
    let p99 = percentile(&mut lat, 0.99);
    println!(
        "\ngrasp delivery (websocket send → PoseStamped + detail over Zenoh → controller ack → delivery message), 200 sends: p50 {p50:.2} ms, p99 {p99:.2} ms"
    );
}
