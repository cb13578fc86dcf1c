//! The bridge's server end to end in one process: a camera peer publishes over real Zenoh, a
//! websocket client (tokio-tungstenite) gets the cloud, is refused sending without the token, sends
//! with it, and gets the controller's acknowledgement; bad origins, bad messages, oversized
//! messages and path traversal are refused while the server stays up.

mod common;

use futures_util::{SinkExt, StreamExt};
use std::sync::Arc;
use std::time::Duration;
use tograsp_bridge::config::{CameraSettings, HttpConfig};
use tograsp_bridge::grasp_out::{demo_controller, AckStatus, GraspOut, GraspOutConfig};
use tograsp_bridge::ros2::pointcloud2::{encode, Header};
use tograsp_bridge::ros2::rmw::Attachment;
use tograsp_bridge::server::{relay_camera, router, ServerState};
use tograsp_bridge::ws_protocol::decode_cloud;
use tograsp_core::PointCloud;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;
use zenoh::Wait;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(addr: &str, query: &str, origin: Option<&str>) -> Result<Ws, String> {
    let mut req = format!("ws://{addr}/ws{query}")
        .into_client_request()
        .map_err(|e| e.to_string())?;
    if let Some(o) = origin {
        req.headers_mut()
            .insert("origin", o.parse().map_err(|_| "origin")?);
    }
    tokio_tungstenite::connect_async(req)
        .await
        .map(|(ws, _)| ws)
        .map_err(|e| e.to_string())
}

async fn next_json(ws: &mut Ws) -> serde_json::Value {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("a message within 10 s")
            .expect("open")
            .expect("frame");
        if let Message::Text(t) = m {
            return serde_json::from_str(t.as_str()).expect("JSON");
        }
    }
}

async fn next_cloud(ws: &mut Ws) -> (tograsp_bridge::ws_protocol::CloudMeta, PointCloud) {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("a cloud within 10 s")
            .expect("open")
            .expect("frame");
        if let Message::Binary(b) = m {
            return decode_cloud(&b).expect("cloud frame");
        }
    }
}

fn send_json(id: &str) -> String {
    serde_json::json!({
        "type": "send",
        "grasp": {"id": id, "task": "grasp", "score": 0.9, "width": 0.03,
                  "position": [0.0, 0.0, 0.5], "orientation_xyzw": [0.0, 0.0, 0.0, 1.0]},
        "frame_id": "camera_depth_optical_frame",
        "stamp_ns": 5
    })
    .to_string()
}

#[test]
fn the_server_relays_clouds_and_sends_acknowledged_grasps_only_with_the_token() {
    common::within(120, || {
        tokio::runtime::Runtime::new()
            .expect("runtime")
            .block_on(scenario())
    });
}

async fn scenario() {
    let (bridge, peer, _) = common::sessions();
    let dir = std::env::temp_dir().join(format!("tograsp-static-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(
        dir.join("index.html"),
        "<!doctype html><title>tograsp</title>",
    )
    .expect("index");
    // Stand-ins: the server only picks which file to send.
    std::fs::write(dir.join("core.wasm"), b"\0asm-bytes").expect("wasm");
    std::fs::write(dir.join("core.wasm.gz"), b"GZ").expect("wasm.gz");
    let camera = CameraSettings {
        max_points: 50,
        ..CameraSettings::default()
    };
    let (clouds, _relay) = relay_camera(&bridge, &camera, None).expect("camera");
    let out = Arc::new(
        GraspOut::start(
            &bridge,
            &GraspOutConfig {
                ack_timeout: Duration::from_millis(300),
                ..GraspOutConfig::default()
            },
            None,
        )
        .expect("grasp out"),
    );
    let http = HttpConfig {
        static_dir: dir.clone(),
        sends_per_minute: 3,
        max_clients: 4,
        ..HttpConfig::default()
    };
    let state = ServerState::new(
        http,
        "s3cret".into(),
        camera.topic.clone(),
        clouds,
        Some(out),
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr").to_string();
    tokio::spawn(async move { axum::serve(listener, router(state)).await });

    // The controller acknowledges every grasp.
    let _controller = demo_controller(
        &peer,
        &GraspOutConfig::default(),
        AckStatus::Accepted,
        |_| {},
    )
    .expect("controller");
    tokio::time::sleep(Duration::from_millis(500)).await;

    // A watcher without the token gets the welcome and the camera's cloud, decimated to 50.
    let mut watcher = connect(&addr, "", Some(&format!("http://{addr}")))
        .await
        .expect("watcher");
    let w = next_json(&mut watcher).await;
    assert_eq!(
        (w["type"].as_str(), w["can_send"].as_bool()),
        (Some("welcome"), Some(false))
    );
    let key = tograsp_bridge::ros2::rmw::TopicKey::new(
        0,
        &camera.topic,
        tograsp_bridge::ros2::pointcloud2::TYPE_NAME,
        tograsp_bridge::ros2::pointcloud2::TYPE_HASH,
    )
    .expect("key")
    .expr();
    let cloud = PointCloud::from_points((0..200).map(|i| [i as f32 * 0.001, 0.0, 0.6]).collect());
    let header = Header {
        sec: 3,
        nanosec: 4,
        frame_id: "camera_depth_optical_frame".into(),
    };
    let att = Attachment {
        sequence: 1,
        timestamp_ns: 1,
        gid: [1; 16],
    };
    peer.put(key.as_str(), encode(&cloud, &header, false))
        .attachment(att.encode())
        .wait()
        .expect("put");
    let (meta, got) = next_cloud(&mut watcher).await;
    assert_eq!((meta.points, meta.decimated_from, got.len()), (50, 200, 50));
    assert_eq!(meta.frame_id, "camera_depth_optical_frame");
    assert_eq!(meta.stamp_ns, 3_000_000_004);

    // Sending without the token is refused; a wrong hello keeps it refused.
    watcher
        .send(Message::text(send_json("w1")))
        .await
        .expect("send");
    let e = next_json(&mut watcher).await;
    assert_eq!(e["type"], "error", "{e}");
    watcher
        .send(Message::text(r#"{"type":"hello","token":"guess"}"#))
        .await
        .expect("hello");
    assert_eq!(next_json(&mut watcher).await["can_send"], false);

    // The operator (token in the URL) sends; the controller's acknowledgement comes back.
    let mut op = connect(&addr, "?token=s3cret", None)
        .await
        .expect("operator");
    assert_eq!(next_json(&mut op).await["can_send"], true);
    let (meta, _) = next_cloud(&mut op).await;
    assert_eq!(
        meta.points, 50,
        "a new connection gets the newest cloud at once"
    );
    op.send(Message::text(send_json("op-1")))
        .await
        .expect("send");
    let d = next_json(&mut op).await;
    assert_eq!(
        (
            d["type"].as_str(),
            d["id"].as_str(),
            d["status"].as_str(),
            d["attempts"].as_u64()
        ),
        (Some("delivery"), Some("op-1"), Some("accepted"), Some(1)),
        "{d}"
    );
    // Bad messages get an error and the connection stays usable.
    for bad in [
        Message::text("{oops"),
        Message::binary(vec![1u8, 2, 3]),
        Message::text(r#"{"type":"launch"}"#),
    ] {
        op.send(bad).await.expect("send");
        assert_eq!(next_json(&mut op).await["type"], "error");
    }
    // Rate limit: 3 per minute, one used.
    op.send(Message::text(send_json("op-2")))
        .await
        .expect("send");
    op.send(Message::text(send_json("op-3")))
        .await
        .expect("send");
    op.send(Message::text(send_json("op-4")))
        .await
        .expect("send");
    let mut kinds = Vec::new();
    for _ in 0..3 {
        let m = next_json(&mut op).await;
        kinds.push(format!(
            "{}:{}",
            m["type"].as_str().unwrap_or(""),
            m["id"].as_str().unwrap_or("")
        ));
    }
    kinds.sort();
    assert_eq!(
        kinds,
        vec!["delivery:op-2", "delivery:op-3", "error:"],
        "{kinds:?}"
    );

    // An oversized message closes that connection only.
    op.send(Message::text("x".repeat(100_000))).await.ok();
    assert!(common::closes_within(&mut op, 5).await);

    // A foreign origin is refused; the server still serves the app and new connections.
    assert!(connect(&addr, "", Some("http://evil.example"))
        .await
        .is_err());
    let mut again = connect(&addr, "?token=s3cret", None)
        .await
        .expect("reconnect");
    assert_eq!(next_json(&mut again).await["type"], "welcome");
    let page = common::http_get(&addr, "/").await;
    assert!(
        page.starts_with("HTTP/1.1 200") && page.contains("<title>tograsp</title>"),
        "{page}"
    );
    let traversal = common::http_get(&addr, "/../Cargo.toml").await;
    assert!(!traversal.starts_with("HTTP/1.1 200"), "{traversal}");
    // A precompressed copy (`cargo xtask web` writes one beside each .wasm) goes to browsers that
    // take gzip; others get the file itself.
    let zipped = common::http_get_with(&addr, "/core.wasm", "Accept-Encoding: gzip\r\n").await;
    let head = String::from_utf8_lossy(&zipped[..zipped.len().min(400)]).to_lowercase();
    assert!(
        head.contains("content-encoding: gzip") && zipped.ends_with(b"GZ"),
        "{head}"
    );
    let plain = common::http_get_with(&addr, "/core.wasm", "").await;
    assert!(
        plain.ends_with(b"\0asm-bytes"),
        "{}",
        String::from_utf8_lossy(&plain)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
