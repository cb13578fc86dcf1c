//! What the bridge's Zenoh tests share: two real peer sessions on 127.0.0.1 (multicast scouting
//! off) and a watchdog that turns a hang into a failure with a message.

#![allow(dead_code)]

use std::time::{Duration, Instant};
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

/// Poll `get` until `want` holds or 15 s pass; returns the last value.
pub fn wait_until<T>(mut get: impl FnMut() -> T, want: impl Fn(&T) -> bool) -> T {
    let t = Instant::now();
    loop {
        let v = get();
        if want(&v) || t.elapsed() > Duration::from_secs(15) {
            return v;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
