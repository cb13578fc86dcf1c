//! What the bridge's Zenoh tests share: two real peer sessions on 127.0.0.1 (multicast scouting
//! off), a watchdog that turns a hang into a failure with a message, a plain HTTP GET, and the viser
//! frame reader ([`viser_frames`]), a check that a websocket link closes, and a robot's
//! transforms as rmw_zenoh puts them on `/tf` and `/tf_static` ([`tf_key`], [`tf_link`]).

#![allow(dead_code)]

pub mod viser_frames;

use nalgebra::Isometry3;
use std::time::{Duration, Instant};
use tograsp_bridge::ros2::pointcloud2::Header;
use tograsp_bridge::ros2::rmw::{Attachment, TopicKey};
use tograsp_bridge::ros2::tf::{
    encode_tf_message, TransformStamped, TF_MESSAGE_HASH, TF_MESSAGE_TYPE,
};
use tograsp_bridge::session::{free_local_endpoint, SessionConfig};

/// The bridge's session (listening on a fresh port) and a peer connected to it, given a moment to
/// exchange their declarations.
pub fn sessions() -> (zenoh::Session, zenoh::Session, String) {
    let ep = free_local_endpoint().expect("a free port");
    let bridge = SessionConfig::peer(std::slice::from_ref(&ep), &[])
        .open()
        .expect("bridge session");
    let peer = SessionConfig::peer(&[], std::slice::from_ref(&ep))
        .open()
        .expect("peer session");
    (bridge, peer, ep)
}

/// Run `f` on its own thread; fail if it has not finished after `secs` seconds.
pub fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    });
    match rx.recv_timeout(Duration::from_secs(secs)) {
        Ok(Ok(v)) => v,
        Ok(Err(panic)) => std::panic::resume_unwind(panic),
        Err(_) => panic!("the test did not finish within {secs} s (hung)"),
    }
}

/// Poll `get` until `want` holds or 60 s pass; returns the last value. Generous: a detection
/// that takes under a second alone took more than 15 s on this 2-core machine with training
/// and the rest of the suite beside it. Every wait is for something that must come, so only a
/// failure waits that long.
pub fn wait_until<T>(mut get: impl FnMut() -> T, want: impl Fn(&T) -> bool) -> T {
    let t = Instant::now();
    loop {
        let v = get();
        if want(&v) || t.elapsed() > Duration::from_secs(60) {
            return v;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A plain HTTP/1.1 GET of `path` on `addr`; the whole response as text (lossy).
pub async fn http_get(addr: &str, path: &str) -> String {
    String::from_utf8_lossy(&http_get_with(addr, path, "").await).into_owned()
}

/// The same with extra header lines (`"Name: value\r\n"` each); the raw response bytes.
pub async fn http_get_with(addr: &str, path: &str, headers: &str) -> Vec<u8> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(addr).await.expect("connect");
    s.write_all(
        format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\n{headers}Connection: close\r\n\r\n")
            .as_bytes(),
    )
    .await
    .expect("write");
    let mut out = Vec::new();
    s.read_to_end(&mut out).await.expect("read");
    out
}

/// Whether the server closes `ws` within `secs` seconds (a close frame, an error or the end),
/// reading past whatever it still sends before that.
pub async fn closes_within<S>(ws: &mut S, secs: u64) -> bool
where
    S: futures_util::Stream<
            Item = Result<
                tokio_tungstenite::tungstenite::Message,
                tokio_tungstenite::tungstenite::Error,
            >,
        > + Unpin,
{
    use futures_util::StreamExt;
    use tokio_tungstenite::tungstenite::Message;
    tokio::time::timeout(Duration::from_secs(secs), async {
        loop {
            match ws.next().await {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return,
                Some(Ok(_)) => {}
            }
        }
    })
    .await
    .is_ok()
}

/// The rmw_zenoh key of a TFMessage topic in domain 0 (Jazzy).
pub fn tf_key(topic: &str) -> String {
    TopicKey::new(0, topic, TF_MESSAGE_TYPE, TF_MESSAGE_HASH)
        .expect("a ROS 2 topic")
        .expr()
}

/// One transform as a TFMessage: `child`'s `pose` in `parent` at `stamp_ns`.
pub fn tf_link(parent: &str, child: &str, stamp_ns: i64, pose: &Isometry3<f64>) -> Vec<u8> {
    let header = Header::at(stamp_ns, parent);
    encode_tf_message(&[TransformStamped::of_isometry(header, child, pose)], false)
}

/// rmw_zenoh's attachment for the `sequence`-th sample of a robot's publisher.
pub fn robot_attachment(sequence: i64) -> Vec<u8> {
    Attachment {
        sequence,
        timestamp_ns: 0,
        gid: [3; 16],
    }
    .encode()
}
