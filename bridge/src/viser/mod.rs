//! viser compatibility: the bridge speaks viser 1.1.1's websocket protocol, so the official viser
//! web client, unchanged, is a second operator view (cloud coloured by heatmap, gripper
//! wireframes, task dropdown, detect and send buttons).
//!
//! - [`wire`]: the frame format both ways (msgpack, stored zstd, aligned binary buffers); no
//!   networking, so the fuzz targets build it.
//! - [`scene`]: the scene and control panel as viser messages, from plain data.
//! - `server` (feature `headless`): the `/viser` endpoint and the hub all viewers share.

pub mod scene;
#[cfg(feature = "headless")]
pub mod server;
pub mod wire;
