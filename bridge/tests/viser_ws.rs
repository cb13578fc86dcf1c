//! The viser endpoint end to end in one process, at the protocol level: a camera peer publishes a
//! real capture over real Zenoh, websocket clients (tokio-tungstenite) speak viser 1.1.1's wire
//! format as its client does. Checked: a client of another viser version is closed with 1002 and
//! the reason viser's client shows; each connect replays the panel and the scene; the scene follows
//! the camera; a viewer without the token cannot send, and hostile frames are answered while the
//! connection stays up; "Detect" draws the heatmap and the grasps; choosing a grasp moves the
//! selection; "Send" reaches the controller once, and pressing it again publishes nothing new.
//! The real viser client in Chromium is `web/e2e/viser.mjs`.

mod common;

use common::viser_frames::{get, kind, messages};
use futures_util::{SinkExt, StreamExt};
use rmpv::Value;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tograsp_bridge::config::{CameraSettings, HttpConfig};
use tograsp_bridge::grasp_out::{demo_controller, AckStatus, GraspOut, GraspOutConfig};
use tograsp_bridge::ros2::pointcloud2::{encode, Header, TYPE_HASH, TYPE_NAME};
use tograsp_bridge::ros2::rmw::{Attachment, TopicKey};
use tograsp_bridge::server::{relay_camera, router, ServerState};
use tograsp_bridge::viser::scene::ids;
use tograsp_bridge::viser::server::{routes, ViserConfig, ViserHub};
use tograsp_bridge::viser::wire::{map, message, MAX_CLIENT_MESSAGE, SUBPROTOCOL};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message;
use zenoh::Wait;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

fn static_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../static")
}

async fn connect(addr: &str, query: &str, protocol: &str) -> Ws {
    let mut req = format!("ws://{addr}/viser{query}")
        .into_client_request()
        .expect("request");
    req.headers_mut()
        .insert("sec-websocket-protocol", protocol.parse().expect("header"));
    tokio_tungstenite::connect_async(req)
        .await
        .expect("connect")
        .0
}

/// Frames until one holds a message passing `want`; all messages read on the way, that one last.
async fn until(ws: &mut Ws, what: &str, want: impl Fn(&Value) -> bool) -> Vec<Value> {
    let mut seen = Vec::new();
    loop {
        let m = tokio::time::timeout(Duration::from_secs(60), ws.next())
            .await
            .unwrap_or_else(|_| panic!("no {what} within 60 s; saw {:?}", types(&seen)))
            .expect("open")
            .expect("frame");
        if let Message::Binary(b) = m {
            for msg in messages(&b) {
                let hit = want(&msg);
                seen.push(msg);
                if hit {
                    return seen;
                }
            }
        }
    }
}

/// Press the number input `id` with each of `bad`, each refused with a notice saying `refusal`,
/// then with `good`, which every panel then shows.
async fn refused_then_taken(ws: &mut Ws, id: &str, bad: &[Value], refusal: &str, good: f64) {
    refused_then(ws, id, bad, refusal, Value::F64(good)).await;
}

/// [`refused_then_taken`] for any value: a number, or a dropdown's choice.
async fn refused_then(ws: &mut Ws, id: &str, bad: &[Value], refusal: &str, good: Value) {
    for v in bad {
        press(ws, id, v.clone()).await;
        until(ws, refusal, |m| notice_says(m, refusal)).await;
    }
    press(ws, id, good.clone()).await;
    until(ws, "the value taken", |m| {
        gui_update(m, id) && {
            let v = get(get(m, "updates"), "value");
            match good.as_f64() {
                Some(g) => v.as_f64() == Some(g),
                None => v.as_str().is_some() && v.as_str() == good.as_str(),
            }
        }
    })
    .await;
}

fn types(ms: &[Value]) -> Vec<String> {
    ms.iter().map(|m| kind(m).to_string()).collect()
}

fn node(m: &Value, k: &str, name: &str) -> bool {
    kind(m) == k && get(m, "name").as_str() == Some(name)
}

fn gui_update(m: &Value, uuid: &str) -> bool {
    kind(m) == "GuiUpdateMessage" && get(m, "uuid").as_str() == Some(uuid)
}

fn status_says(m: &Value, text: &str) -> bool {
    gui_update(m, ids::STATUS)
        && get(get(m, "updates"), "_markdown")
            .as_str()
            .is_some_and(|s| s.contains(text))
}

/// Whether `m` is a notification whose body says `text`.
fn notice_says(m: &Value, text: &str) -> bool {
    kind(m) == "NotificationShowMessage"
        && get(get(m, "props"), "body")
            .as_str()
            .is_some_and(|b| b.contains(text))
}

async fn press(ws: &mut Ws, uuid: &str, value: Value) {
    let m = message(
        "GuiUpdateMessage",
        vec![
            ("uuid", uuid.into()),
            ("updates", map(vec![("value", value)])),
        ],
    );
    let mut bytes = Vec::new();
    rmpv::encode::write_value(&mut bytes, &m).expect("msgpack");
    ws.send(Message::binary(bytes)).await.expect("send");
}

#[test]
fn viser_viewers_see_the_camera_detect_and_send_once_with_the_token() {
    common::within(300, || {
        tokio::runtime::Runtime::new()
            .expect("runtime")
            .block_on(scenario())
    });
}

async fn scenario() {
    let (bridge, peer, _) = common::sessions();
    let camera = CameraSettings::default();
    let (clouds, _relay) = relay_camera(&bridge, &camera, None).expect("camera");
    let out = Arc::new(
        GraspOut::start(
            &bridge,
            &GraspOutConfig {
                ack_timeout: Duration::from_millis(500),
                ..GraspOutConfig::default()
            },
            None,
        )
        .expect("grasp out"),
    );
    let cfg = ViserConfig {
        candidates: 64,
        top_k: 5,
        ..ViserConfig::default()
    };
    let hub =
        ViserHub::start(&bridge, &camera, &cfg, &static_dir(), Some(out), None).expect("viser");
    let state = ServerState::new(
        HttpConfig {
            static_dir: static_dir(),
            ..HttpConfig::default()
        },
        "s3cret".into(),
        camera.topic.clone(),
        clouds,
        None,
    );
    let app = router(Arc::clone(&state)).merge(routes(state, Arc::clone(&hub)));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr").to_string();
    tokio::spawn(async move { axum::serve(listener, app).await });

    let received = Arc::new(Mutex::new(Vec::<String>::new()));
    let log = Arc::clone(&received);
    let _controller = demo_controller(
        &peer,
        &GraspOutConfig::default(),
        AckStatus::Accepted,
        move |d| {
            if let Some(id) = d["id"].as_str() {
                log.lock().expect("log").push(id.to_string());
            }
        },
    )
    .expect("controller");

    // The camera: a real capture, published until the test ends.
    let bytes = std::fs::read(static_dir().join("demo/mug.pcd")).expect("demo cloud");
    let cloud = tograsp_core::io::parse_cloud(&bytes, Some("mug.pcd"), &Default::default())
        .expect("cloud")
        .cloud;
    let key = TopicKey::new(0, &camera.topic, TYPE_NAME, TYPE_HASH)
        .expect("key")
        .expr();
    let payload = encode(
        &cloud,
        &Header {
            sec: 7,
            nanosec: 8,
            frame_id: "camera_depth_optical_frame".into(),
        },
        false,
    );
    let publisher = peer.clone();
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stopped = Arc::clone(&stop);
    std::thread::spawn(move || {
        for seq in 1.. {
            if stopped.load(std::sync::atomic::Ordering::Relaxed) {
                return;
            }
            let att = Attachment {
                sequence: seq,
                timestamp_ns: seq,
                gid: [3; 16],
            };
            if publisher
                .put(key.as_str(), payload.clone())
                .attachment(att.encode())
                .wait()
                .is_err()
            {
                return;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
    });

    // Another viser version is told so and closed, as viser's own server does.
    let mut old = connect(&addr, "", "viser-v0.2.7").await;
    match tokio::time::timeout(Duration::from_secs(10), old.next()).await {
        Ok(Some(Ok(Message::Close(Some(f))))) => {
            assert_eq!(u16::from(f.code), 1002);
            assert!(f.reason.contains("Client: 0.2.7"), "{}", f.reason);
        }
        other => panic!("expected a 1002 close, got {other:?}"),
    }

    // A viewer without the token: the panel, then the end of the replay; then the camera.
    let mut watcher = connect(&addr, "", SUBPROTOCOL).await;
    let replay = until(&mut watcher, "replay end", |m| {
        kind(m) == "ReplayDoneMessage"
    })
    .await;
    let t = types(&replay);
    for k in [
        "GuiMarkdownMessage",
        "GuiDropdownMessage",
        "GuiButtonMessage",
        "GuiCheckboxMessage",
        "SetSceneNodeVisibilityMessage",
    ] {
        assert!(
            t.iter().any(|x| x == k),
            "{k} missing from the replay {t:?}"
        );
    }
    let send = replay
        .iter()
        .find(|m| kind(m) == "GuiButtonMessage" && get(m, "uuid").as_str() == Some(ids::SEND))
        .expect("send button");
    assert_eq!(get(get(send, "props"), "disabled").as_bool(), Some(true));
    let seen = until(&mut watcher, "camera cloud", |m| {
        node(m, "PointCloudMessage", "/camera")
    })
    .await;
    assert!(seen
        .iter()
        .any(|m| kind(m) == "SetCameraLookAtMessage" || kind(m) == "PointCloudMessage"));

    // Without the token, send is refused (a notification); hostile frames within the size limit
    // too; the link stays.
    press(&mut watcher, ids::SEND, true.into()).await;
    until(&mut watcher, "refusal", |m| notice_says(m, "token")).await;
    for junk in [
        vec![0x82, 0xa4],
        vec![0x91; 5000],
        vec![0u8; MAX_CLIENT_MESSAGE],
    ] {
        watcher
            .send(Message::binary(junk))
            .await
            .expect("hostile frame within the limit");
    }
    watcher
        .send(Message::text("hello"))
        .await
        .expect("text frame");
    until(&mut watcher, "hostile-frame notice", |m| {
        kind(m) == "NotificationShowMessage"
    })
    .await;
    assert!(hub.refused() >= 1, "refused {}", hub.refused());
    press(&mut watcher, ids::SEND, true.into()).await;
    until(&mut watcher, "refusal after the hostile frames", |m| {
        notice_says(m, "token")
    })
    .await;

    // A frame over the limit closes that viewer's link only, as the websocket's frame limit does
    // on the app's server; the operator below still connects.
    watcher
        .send(Message::binary(vec![0u8; MAX_CLIENT_MESSAGE + 1]))
        .await
        .ok();
    assert!(
        common::closes_within(&mut watcher, 5).await,
        "an oversized frame left the link open"
    );

    // The operator detects: the heatmap, the grasps and the selection arrive, and send is enabled.
    let mut op = connect(&addr, "?token=s3cret", SUBPROTOCOL).await;
    until(&mut op, "replay end", |m| kind(m) == "ReplayDoneMessage").await;
    // Camera rolls: a fraction or 0 is refused; 1 (sent as the client's msgpack sends a whole
    // number, an integer) is taken, and the detection says it used it. Draws likewise: over the
    // detector's range or a fraction is refused; 16 is taken, and the detection then proposes
    // its 64 candidates up to 16 times.
    let rolls = [Value::F64(1.5), Value::from(0)];
    refused_then_taken(&mut op, ids::ROLLS, &rolls, "camera rolls must be", 1.0).await;
    let draws = [Value::from(17), Value::F64(2.5)];
    refused_then_taken(&mut op, ids::DRAWS, &draws, "draws must be", 16.0).await;
    let alphas = [Value::F64(1.5), Value::F64(-0.25), Value::F64(f64::NAN)];
    refused_then_taken(
        &mut op,
        ids::ALPHA,
        &alphas,
        "the S_C weight α₁ must be",
        0.75,
    )
    .await;
    // What S_V measures: a name that is not one is refused; "held" is taken, and the
    // detection says it ranked with it.
    let names = [Value::from("closest")];
    refused_then(
        &mut op,
        ids::VISUAL_SCORE,
        &names,
        "unknown visual score",
        Value::from("held"),
    )
    .await;
    // The approach cone: 0° or past 180° is refused; 90° about the camera's axis (its side of
    // the mug) is taken, and the detection counts what it left out.
    let cones = [Value::from(0), Value::F64(200.0)];
    refused_then_taken(
        &mut op,
        ids::APPROACH,
        &cones,
        "the approach cone must be",
        90.0,
    )
    .await;
    press(&mut op, ids::DETECT, true.into()).await;
    let seen = until(&mut op, "grasps", |m| {
        node(m, "LineSegmentsMessage", "/grasps")
    })
    .await;
    assert!(seen
        .iter()
        .any(|m| node(m, "PointCloudMessage", "/heatmap")));
    let seen = until(&mut op, "grasp list", |m| {
        gui_update(m, ids::GRASP) && get(get(m, "updates"), "disabled").as_bool() == Some(false)
    })
    .await;
    assert!(
        seen.iter().any(|m| status_says(m, "1 camera roll,")),
        "the detection does not say it used 1 camera roll"
    );
    assert!(
        seen.iter()
            .any(|m| status_says(m, "fine ranking with S_V held")),
        "the detection does not say it ranked with the heat held"
    );
    assert!(
        seen.iter()
            .any(|m| status_says(m, "approached from outside the cone")),
        "the detection does not count the candidates its approach cone left out"
    );
    assert!(
        seen.iter()
            .any(|m| (1..=16).any(|k| status_says(m, &format!("of {} candidates,", 64 * k)))),
        "the detection did not draw 1 to 16 rounds of 64"
    );
    let options: Vec<String> = get(get(seen.last().expect("update"), "updates"), "options")
        .as_array()
        .expect("options")
        .iter()
        .filter_map(|o| o.as_str().map(String::from))
        .collect();
    assert!(
        options.len() >= 2 && options[0].starts_with("#1 · score"),
        "{options:?}"
    );

    // Choose the second grasp, send it: the controller gets it once.
    press(&mut op, ids::GRASP, options[1].as_str().into()).await;
    until(&mut op, "second grasp chosen", |m| {
        gui_update(m, ids::GRASP)
            && get(get(m, "updates"), "value").as_str() == Some(options[1].as_str())
    })
    .await;
    press(&mut op, ids::SEND, true.into()).await;
    // Without `[robot]` it goes out in the camera cloud's own frame, and the status says so.
    until(&mut op, "acknowledgement", |m| {
        status_says(
            m,
            "in `camera_depth_optical_frame`: controller **accepted** (1 publications)",
        )
    })
    .await;
    let ids_got = received.lock().expect("log").clone();
    assert_eq!(ids_got.len(), 1, "{ids_got:?}");
    assert!(
        ids_got[0].starts_with("viser-") && ids_got[0].ends_with("-1-2"),
        "{ids_got:?}"
    );

    // Pressing send again is the same grasp, already acknowledged: nothing is republished.
    press(&mut op, ids::SEND, true.into()).await;
    until(&mut op, "second acknowledgement", |m| {
        status_says(m, "(0 publications)")
    })
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert_eq!(received.lock().expect("log").len(), 1);

    // Ticking "Isolate the object" with grasps on screen detects again, and the detection says
    // what the isolation kept (the camera's mug alone: all of it, no plane).
    press(&mut op, ids::ISOLATE, true.into()).await;
    until(&mut op, "isolated detection", |m| {
        status_says(m, "isolated the object: kept")
    })
    .await;

    // The client page is not configured here: /viser/ says where to get it.
    let page = common::http_get(&addr, "/viser/").await;
    assert!(
        page.starts_with("HTTP/1.1 404") && page.contains("client/build/index.html"),
        "{page}"
    );
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
}
