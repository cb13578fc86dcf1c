//! The bridge's HTTP side: the app (static files) and the browser websocket
//! ([`crate::ws_protocol`]) on one address.
//!
//! - Camera clouds go to every browser through a latest-only slot: a slow browser skips clouds,
//!   it never builds a queue, and a fast one gets each cloud once.
//! - A grasp is sent only by a connection that presented the run's token (URL `?token=` or a
//!   `hello` message), at most `sends_per_minute` per connection; the send runs off the async
//!   threads and its acknowledgement comes back as a `delivery` message.
//! - A websocket upgrade whose `Origin` is neither the bridge's own host nor an allowed origin is
//!   refused (403), as are connections beyond `max_clients` (503). Bad messages get an `error`
//!   reply; the connection and the bridge stay up.

use crate::camera::CameraIn;
use crate::config::HttpConfig;
use crate::grasp_out::{AckStatus, Delivery, GraspOut};
use crate::placer::{PlacementStats, Placer};
use crate::robot::Robot;
use crate::ws_protocol::{
    encode_cloud, parse_client, ClientMessage, CloudMeta, DeliveryStatus, ServerMessage,
    MAX_CLIENT_MESSAGE,
};
use axum::body::Bytes;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tograsp_core::api::decimation_stride;
use tokio::sync::{mpsc, watch};
use tower_http::services::ServeDir;

/// The newest camera cloud, encoded once for every browser.
pub type CloudSlot = watch::Receiver<Option<Bytes>>;

/// What every connection shares.
pub struct ServerState {
    /// HTTP settings.
    pub http: HttpConfig,
    /// The run's token.
    pub token: String,
    /// The camera topic relayed (for the welcome message).
    pub camera_topic: String,
    /// The newest cloud.
    pub clouds: CloudSlot,
    /// Grasps out (`None`: sending is unavailable).
    pub grasp_out: Option<Arc<GraspOut>>,
    clients: AtomicUsize,
}

impl ServerState {
    /// Shared state for [`router`].
    pub fn new(
        http: HttpConfig,
        token: String,
        camera_topic: String,
        clouds: CloudSlot,
        grasp_out: Option<Arc<GraspOut>>,
    ) -> Arc<Self> {
        Arc::new(Self {
            http,
            token,
            camera_topic,
            clouds,
            grasp_out,
            clients: AtomicUsize::new(0),
        })
    }
}

/// A fresh random token (128 bits, hex).
pub fn random_token() -> std::io::Result<String> {
    let mut b = [0u8; 16];
    getrandom::fill(&mut b).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

/// Compare without an early exit, so the time taken does not leak how much of a guess was right.
pub(crate) fn same_token(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

/// The app and `/ws`.
pub fn router(state: Arc<ServerState>) -> Router {
    // `cargo xtask web` writes a gzip copy beside each .wasm (the WebGPU build is 30 MB, 4.8 MB
    // gzipped); browsers that accept gzip get it.
    let files = ServeDir::new(&state.http.static_dir).precompressed_gzip();
    Router::new()
        .route("/ws", get(upgrade))
        .fallback_service(files)
        .with_state(state)
}

fn origin_allowed(headers: &HeaderMap, allowed: &[String]) -> bool {
    let Some(origin) = headers.get(header::ORIGIN).and_then(|o| o.to_str().ok()) else {
        // Not a browser: it can watch; sending still needs the token.
        return true;
    };
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or_default();
    let own = origin
        .strip_prefix("http://")
        .or_else(|| origin.strip_prefix("https://"))
        .is_some_and(|o| o == host);
    own || allowed.iter().any(|a| a == origin)
}

/// A websocket connection's place under `max_clients`, given back when dropped.
pub(crate) struct ClientSlot(Arc<ServerState>);

impl Drop for ClientSlot {
    fn drop(&mut self) {
        self.0.clients.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Admit a websocket upgrade: its origin must be allowed (else 403) and a client place free
/// (else 503). Both websockets (the app's and viser's) go through here.
pub(crate) fn admit(headers: &HeaderMap, st: &Arc<ServerState>) -> Result<ClientSlot, Response> {
    if !origin_allowed(headers, &st.http.allowed_origins) {
        tracing::warn!(origin = ?headers.get(header::ORIGIN), "websocket refused: origin");
        return Err((StatusCode::FORBIDDEN, "origin not allowed").into_response());
    }
    if st.clients.fetch_add(1, Ordering::SeqCst) >= st.http.max_clients {
        st.clients.fetch_sub(1, Ordering::SeqCst);
        return Err((StatusCode::SERVICE_UNAVAILABLE, "too many clients").into_response());
    }
    Ok(ClientSlot(Arc::clone(st)))
}

/// Whether the URL's `?token=` is this run's token.
pub(crate) fn token_in(q: &HashMap<String, String>, st: &ServerState) -> bool {
    q.get("token").is_some_and(|t| same_token(t, &st.token))
}

async fn upgrade(
    ws: WebSocketUpgrade,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    State(st): State<Arc<ServerState>>,
) -> Response {
    let slot = match admit(&headers, &st) {
        Ok(s) => s,
        Err(refusal) => return refusal,
    };
    let authorised = token_in(&q, &st);
    ws.max_message_size(MAX_CLIENT_MESSAGE)
        .max_frame_size(MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| async move {
            serve_client(socket, st, authorised).await;
            drop(slot);
        })
}

/// A per-connection token bucket: `per_minute` sends, refilled continuously.
pub(crate) struct Bucket {
    per_minute: f64,
    level: f64,
    at: Instant,
}

impl Bucket {
    pub(crate) fn new(per_minute: u32) -> Self {
        Self {
            per_minute: f64::from(per_minute),
            level: f64::from(per_minute),
            at: Instant::now(),
        }
    }

    pub(crate) fn take(&mut self) -> bool {
        let now = Instant::now();
        let refill = now.duration_since(self.at).as_secs_f64() * self.per_minute / 60.0;
        self.level = (self.level + refill).min(self.per_minute);
        self.at = now;
        if self.level >= 1.0 {
            self.level -= 1.0;
            true
        } else {
            false
        }
    }
}

fn welcome(st: &ServerState, can_send: bool) -> Message {
    Message::Text(
        ServerMessage::Welcome {
            can_send: can_send && st.grasp_out.is_some(),
            camera: st.camera_topic.clone(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
        .to_json()
        .into(),
    )
}

fn text(m: ServerMessage) -> Message {
    Message::Text(m.to_json().into())
}

async fn serve_client(socket: WebSocket, st: Arc<ServerState>, mut authorised: bool) {
    let (mut tx, mut rx) = socket.split();
    if tx.send(welcome(&st, authorised)).await.is_err() {
        return;
    }
    let mut clouds = st.clouds.clone();
    clouds.mark_changed();
    let (reply_tx, mut replies) = mpsc::channel::<ServerMessage>(16);
    let mut bucket = Bucket::new(st.http.sends_per_minute);
    loop {
        let out = tokio::select! {
            changed = clouds.changed() => {
                if changed.is_err() {
                    break;
                }
                let frame = clouds.borrow_and_update().clone();
                match frame {
                    Some(b) => Message::Binary(b),
                    None => continue,
                }
            }
            reply = replies.recv() => match reply {
                Some(m) => text(m),
                None => continue,
            },
            msg = rx.next() => match msg {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                Some(Ok(Message::Text(t))) => match parse_client(t.as_str()) {
                    Ok(ClientMessage::Hello { token }) => {
                        authorised = same_token(&token, &st.token);
                        welcome(&st, authorised)
                    }
                    Ok(ClientMessage::Send(sel)) => {
                        let refusal = if !authorised {
                            Some("sending a grasp needs this run's token")
                        } else if !bucket.take() {
                            Some("too many sends: wait a moment")
                        } else {
                            None
                        };
                        match (refusal, st.grasp_out.clone()) {
                            (Some(why), _) => text(ServerMessage::Error { message: why.into() }),
                            (None, None) => text(ServerMessage::Error {
                                message: "this bridge has no grasp output".into(),
                            }),
                            (None, Some(out)) => {
                                let reply = reply_tx.clone();
                                tokio::spawn(async move {
                                    let id = sel.grasp.id.clone();
                                    let r = tokio::task::spawn_blocking(move || out.send(&sel)).await;
                                    let _ = reply.send(delivery_message(id, r)).await;
                                });
                                continue;
                            }
                        }
                    }
                    Err(e) => text(ServerMessage::Error { message: e.to_string() }),
                },
                Some(Ok(Message::Binary(_))) => text(ServerMessage::Error {
                    message: crate::ws_protocol::ProtocolError::Binary.to_string(),
                }),
                Some(Ok(_)) => continue,
            },
        };
        if tx.send(out).await.is_err() {
            break;
        }
    }
}

pub(crate) fn delivery_message(
    id: String,
    r: Result<Result<Delivery, crate::grasp_out::GraspOutError>, tokio::task::JoinError>,
) -> ServerMessage {
    match r {
        Ok(Ok(Delivery::Acknowledged { ack, attempts })) => ServerMessage::Delivery {
            id,
            status: match ack.status {
                AckStatus::Accepted => DeliveryStatus::Accepted,
                AckStatus::Rejected => DeliveryStatus::Rejected,
            },
            attempts,
            message: ack.message,
        },
        Ok(Ok(Delivery::Unanswered { attempts })) => ServerMessage::Delivery {
            id,
            status: DeliveryStatus::Unanswered,
            attempts,
            message: "the controller did not answer; send again to retry with the same id".into(),
        },
        Ok(Err(e)) => ServerMessage::Error {
            message: format!("grasp {id}: {e}"),
        },
        Err(e) => ServerMessage::Error {
            message: format!("grasp {id}: {e}"),
        },
    }
}

/// The running relay: its thread and, with a robot, the placer its clouds go to.
pub struct Relay {
    /// The relay's thread; it ends when every receiver of the slot is gone.
    thread: std::thread::JoinHandle<()>,
    placer: Option<Arc<Placer>>,
}

impl Relay {
    /// Wait for the relay to end, once every receiver of its slot is gone (it looks every
    /// 200 ms), and for its placer to stop (within [`crate::placer::POLL`], whatever
    /// `tf_wait_ms` is); `Err` if its thread panicked.
    pub fn join(self) -> std::thread::Result<()> {
        drop(self.placer);
        self.thread.join()
    }

    /// What the placer did with the relayed clouds (`None`: no `[robot]`).
    pub fn placement_stats(&self) -> Option<PlacementStats> {
        self.placer.as_ref().map(|p| p.stats())
    }
}

/// Relay the camera's newest cloud into the slot, decimated to `max_points` and encoded once, on
/// a thread of its own (off the async workers); returns the slot's receiver and the relay. With
/// `robot`, each relayed cloud is handed to a [`Placer`] once it is in the slot, which places it
/// on the robot on a thread of its own (see [`Robot`]), so a grasp picked on it later goes out
/// with the pose its camera had, and a slow `/tf` never slows the relay.
pub fn relay_camera(
    session: &zenoh::Session,
    cfg: &crate::config::CameraSettings,
    robot: Option<Robot>,
) -> Result<(CloudSlot, Relay), crate::camera::CameraError> {
    let cam = CameraIn::start(session, &cfg.subscription())?;
    let (slot, rx) = watch::channel(None);
    let max = cfg.max_points.max(1);
    let placer = robot.map(|r| Arc::new(Placer::start(r)));
    let to_place = placer.clone();
    let thread = std::thread::spawn(move || {
        let mut seq = 0u64;
        while !slot.is_closed() {
            let Some(frame) = cam.wait_latest(Duration::from_millis(200)) else {
                continue;
            };
            let header = frame.cloud.header.clone();
            let n = frame.cloud.cloud.len();
            let cloud = match decimation_stride(n, max) {
                1 => frame.cloud.cloud,
                stride => {
                    let idx: Vec<usize> = (0..n).step_by(stride).collect();
                    frame.cloud.cloud.select(&idx)
                }
            };
            let meta = CloudMeta {
                kind: "cloud".into(),
                frame_id: frame.cloud.header.frame_id.clone(),
                stamp_ns: frame.cloud.header.stamp_ns(),
                points: cloud.len(),
                colors: cloud.colors.is_some(),
                decimated_from: n,
                seq,
            };
            seq += 1;
            slot.send_replace(Some(Bytes::from(encode_cloud(&cloud, &meta))));
            if let Some(p) = &to_place {
                p.submit(header);
            }
        }
    });
    Ok((rx, Relay { thread, placer }))
}

/// How long the server waits for connections to finish on shutdown.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);
