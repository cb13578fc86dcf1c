//! The viser endpoint: the official viser 1.1.1 web client, unchanged, as a second operator view.
//!
//! - `GET /viser/` serves the client page (viser's `client/build/index.html`, from its wheel; the
//!   bridge does not ship it); the page connects back to `ws://<host>/viser` by default, or to
//!   `?websocket=ws://<host>/viser?token=…` to be allowed to send.
//! - Every viewer shares one [`ViserHub`]: the task, the number of test-time camera rolls, the
//!   newest detection and the selected grasp. Until the first detection the scene follows the
//!   camera (at most twice a second); "Detect" (or choosing another task) runs the native
//!   pipeline on the newest cloud, off the async threads; the scene then shows that cloud, its
//!   heatmap and the ranked grasps.
//! - "Send to robot" goes through the same [`GraspOut`] as the app (same contract, retries with
//!   the same id, never duplicated), only from a viewer that presented the run's token, and
//!   within the per-connection rate limit; the controller's answer lands in the status line.
//! - Each connect replays the whole state (viser's client starts empty), then follows changes.
//!   Hostile frames are answered with a notification and counted; the connection stays up.

use super::scene::{self, ids, Panel};
use super::wire::{self, message, Batch, ClientMessage, GuiValue, SUBPROTOCOL};
use crate::camera::{CameraIn, Frame};
use crate::config::CameraSettings;
use crate::grasp_out::GraspOut;
use crate::headless::{detect_request, load_detector, HeadlessError, RequestSettings};
use crate::robot::Robot;
use crate::robot_frame::Placement;
use crate::selection::SelectedGrasp;
use crate::server::{admit, delivery_message, token_in, Bucket, ServerState};
use crate::ws_protocol::ServerMessage;
use axum::body::Bytes;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex, MutexGuard, Weak};
use std::time::{Duration, Instant};
use tograsp_core::api::{
    decimation_stride, ApproachRequest, DetectRequest, Detector, MAX_DRAWS, MAX_ROLLS,
};
use tograsp_core::grasp::json::GraspRecord;
use tograsp_core::grasp::{ApproachCone, Task};
use tograsp_core::pipeline::{Generator, VisualScore};
use tokio::sync::watch;

/// The `[viser]` section of the bridge's configuration.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ViserConfig {
    /// Offer the viser endpoint.
    pub enabled: bool,
    /// viser 1.1.1's client page (`viser/client/build/index.html` from the wheel;
    /// `tools/setup.sh` puts it in `~/.cache/tograsp/viser-1.1.1/`). Without it `/viser/` says
    /// where to get it and any viser 1.1.1 client can still connect to `/viser`.
    pub client: Option<PathBuf>,
    /// The task first selected.
    pub task: String,
    /// Coarse candidates per detection.
    pub candidates: usize,
    /// Grasps shown.
    pub top_k: usize,
    /// Re-rank with the affordance heatmap.
    pub fine: bool,
    /// The proposing network (see [`crate::headless::HeadlessConfig::generator`]).
    pub generator: tograsp_core::pipeline::Generator,
    /// Test-time camera roll copies (see [`crate::headless::HeadlessConfig::rolls`]).
    pub rolls: usize,
    /// The depth search's reach in millimetres (see
    /// [`crate::headless::HeadlessConfig::depth_search_mm`]).
    pub depth_search_mm: f32,
    /// The most rounds of proposals per detection (see
    /// [`crate::headless::HeadlessConfig::draws`]).
    pub draws: usize,
    /// The fine ranking's evaluator weight α₁ the viewers start from (see
    /// [`crate::headless::HeadlessConfig::alpha_coarse`]); the panel changes it.
    pub alpha_coarse: f32,
    /// What the fine ranking's `S_V` measures (see
    /// [`crate::headless::HeadlessConfig::visual_score`]).
    pub visual_score: tograsp_core::pipeline::VisualScore,
    /// How to isolate the object in the camera's scene while the panel's "Isolate the object" box
    /// is ticked (`[viser.isolate]`; see [`crate::headless::HeadlessConfig::isolate`]): set, the
    /// box starts ticked; absent, it starts clear and ticking it uses the defaults.
    pub isolate: Option<tograsp_core::api::IsolateRequest>,
    /// Without the isolation, keep each cloud's stray clumps in (`keep_strays`; see
    /// [`crate::headless::HeadlessConfig::keep_strays`]).
    pub keep_strays: bool,
    /// Show only grasps that approach within a cone (`[viser.approach]`; see
    /// [`crate::headless::HeadlessConfig::approach`]: in `[robot]`'s base frame where it names
    /// one); absent: any direction.
    pub approach: Option<tograsp_core::api::ApproachRequest>,
    /// The weights folder (default: `models/` of the served tree, the weights the app loads).
    pub models: Option<PathBuf>,
    /// Camera points shown (decimated to this).
    pub max_points: usize,
}

impl Default for ViserConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            client: None,
            task: "grasp".into(),
            candidates: 256,
            top_k: 10,
            fine: true,
            generator: tograsp_core::pipeline::Generator::Ien,
            rolls: tograsp_core::pipeline::DetectOptions::default().rolls,
            depth_search_mm: tograsp_core::api::default_depth_search_mm(),
            draws: tograsp_core::pipeline::DetectOptions::default().draws,
            alpha_coarse: tograsp_core::pipeline::FineRanking::default().alpha_coarse,
            visual_score: Default::default(),
            isolate: None,
            keep_strays: false,
            approach: None,
            models: None,
            max_points: 50_000,
        }
    }
}

/// How often the scene follows the camera before the first detection.
const LIVE_PERIOD: Duration = Duration::from_millis(500);

/// The detection on screen.
#[derive(Debug, Clone)]
struct Shown {
    seq: u64,
    frame_id: String,
    stamp_ns: i64,
    grasps: Vec<GraspRecord>,
}

#[derive(Debug, Default)]
struct Status {
    camera: String,
    detection: String,
    delivery: String,
}

#[derive(Debug)]
struct HubState {
    task: Task,
    generator: Generator,
    rolls: usize,
    draws: usize,
    alpha: f32,
    visual: VisualScore,
    isolate: bool,
    /// The approach cone's half-angle in degrees (180: any direction).
    approach_deg: f32,
    shown: Option<Shown>,
    choice: usize,
    status: Status,
}

/// A detection a viewer asked for.
#[derive(Debug, Clone, Copy)]
struct Ask {
    task: Task,
    generator: Generator,
    rolls: usize,
    draws: usize,
    /// The fine ranking's evaluator weight α₁.
    alpha: f32,
    /// What the fine ranking's `S_V` measures.
    visual: VisualScore,
    /// Isolate the object in the scene first.
    isolate: bool,
    /// The approach cone's half-angle in degrees (180: any direction).
    approach_deg: f32,
}

/// What every viser viewer shares: the task, the newest detection, the selected grasp, and the
/// status line. Dropping the last handle stops its detection thread.
pub struct ViserHub {
    cfg: ViserConfig,
    client_page: Option<Bytes>,
    state: Mutex<HubState>,
    scene: watch::Sender<Option<Bytes>>,
    view: watch::Sender<Option<Bytes>>,
    panel: watch::Sender<u64>,
    detect: Mutex<mpsc::Sender<Ask>>,
    grasp_out: Option<Arc<GraspOut>>,
    /// `[robot]`: each detection's cone turned into its cloud's camera frame.
    robot: Option<Robot>,
    /// The generators the loaded weights offer.
    generators: Vec<Generator>,
    run: String,
    refused: AtomicU64,
    started: Instant,
}

/// Why the viser endpoint could not start.
#[derive(Debug, thiserror::Error)]
pub enum ViserStartError {
    /// The task is not one of the seven.
    #[error("viser task: {0}")]
    Task(String),
    /// The networks or the camera.
    #[error(transparent)]
    Detector(#[from] HeadlessError),
    /// The client page could not be read.
    #[error("viser client page {path}: {source}")]
    Client {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl ViserHub {
    /// Load the networks and the client page, subscribe to the camera and start the detection
    /// thread. With `robot`, `cfg`'s approach cone is given in its base frame, turned into each
    /// cloud's camera frame with the camera's pose at its stamp (the view stays in
    /// the camera's).
    pub fn start(
        session: &zenoh::Session,
        camera: &CameraSettings,
        cfg: &ViserConfig,
        static_dir: &std::path::Path,
        grasp_out: Option<Arc<GraspOut>>,
        robot: Option<&Robot>,
    ) -> Result<Arc<Self>, ViserStartError> {
        let task: Task = cfg
            .task
            .parse()
            .map_err(|e: tograsp_core::grasp::UnknownName| ViserStartError::Task(e.to_string()))?;
        request(
            cfg,
            Ask {
                task,
                generator: cfg.generator,
                rolls: cfg.rolls,
                draws: cfg.draws,
                alpha: cfg.alpha_coarse,
                visual: cfg.visual_score,
                isolate: cfg.isolate.is_some(),
                approach_deg: start_approach_deg(cfg),
            },
            None,
        )?;
        let models = cfg
            .models
            .clone()
            .unwrap_or_else(|| static_dir.join("models"));
        let detector = load_detector(&models, cfg.generator)?;
        let client_page = match &cfg.client {
            Some(path) => Some(Bytes::from(std::fs::read(path).map_err(|source| {
                ViserStartError::Client {
                    path: path.clone(),
                    source,
                }
            })?)),
            None => None,
        };
        let cam = CameraIn::start(session, &camera.subscription()).map_err(HeadlessError::from)?;
        let (tx, rx) = mpsc::channel();
        let mut run = [0u8; 4];
        // An id prefix per run, so a restarted bridge never reuses a grasp id.
        let _ = getrandom::fill(&mut run);
        let hub = Arc::new(Self {
            cfg: cfg.clone(),
            client_page,
            state: Mutex::new(HubState {
                task,
                generator: cfg.generator,
                rolls: cfg.rolls,
                draws: cfg.draws,
                alpha: cfg.alpha_coarse,
                visual: cfg.visual_score,
                isolate: cfg.isolate.is_some(),
                approach_deg: start_approach_deg(cfg),
                shown: None,
                choice: 0,
                status: Status {
                    camera: format!("waiting for the camera on `{}`", camera.topic),
                    ..Status::default()
                },
            }),
            scene: watch::channel(None).0,
            view: watch::channel(None).0,
            panel: watch::channel(0).0,
            detect: Mutex::new(tx),
            grasp_out,
            robot: robot.cloned(),
            generators: detector.generators(),
            run: run.iter().map(|b| format!("{b:02x}")).collect(),
            refused: AtomicU64::new(0),
            started: Instant::now(),
        });
        let weak = Arc::downgrade(&hub);
        let topic = camera.topic.clone();
        std::thread::spawn(move || detection_thread(weak, cam, detector, rx, topic));
        Ok(hub)
    }

    fn lock(&self) -> MutexGuard<'_, HubState> {
        // A panic elsewhere while holding the lock leaves plain data behind; keep serving it.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn changed(&self) {
        self.panel.send_modify(|v| *v += 1);
    }

    fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Point every viewer's camera at `f`'s cloud.
    fn frame_view(&self, f: &Frame) {
        let (pts, _) = decimated(f, 5_000);
        let b = scene::framing(&pts, &f.cloud.header.frame_id);
        self.view
            .send_replace(Some(Bytes::from(b.encode(self.now()))));
    }

    /// Client frames refused so far (malformed, oversized, not msgpack).
    pub fn refused(&self) -> u64 {
        self.refused.load(Ordering::Relaxed)
    }

    fn panel_for(&self, authorised: bool) -> Panel {
        let s = self.lock();
        let grasps = s.shown.as_ref().map_or_else(Vec::new, |d| {
            d.grasps
                .iter()
                .enumerate()
                .map(|(i, g)| scene::grasp_label(i, g))
                .collect()
        });
        let send_hint = if self.grasp_out.is_none() {
            Some("this bridge has no grasp output".to_string())
        } else if !authorised {
            Some(
                "open this viewer with ?websocket=ws://…/viser?token=<the run's token> to send"
                    .into(),
            )
        } else {
            None
        };
        let lines = [&s.status.camera, &s.status.detection, &s.status.delivery];
        Panel {
            task: s.task,
            generator: s.generator,
            generators: self.generators.clone(),
            rolls: s.rolls,
            draws: s.draws,
            alpha: s.alpha,
            visual: s.visual,
            isolate: s.isolate,
            approach_deg: s.approach_deg,
            approach_axis: approach_axis(&self.cfg),
            grasps,
            choice: s.choice,
            can_send: authorised && self.grasp_out.is_some(),
            send_hint,
            status: lines
                .iter()
                .filter(|l| !l.is_empty())
                .map(|l| l.as_str())
                .collect::<Vec<_>>()
                .join("\n\n"),
        }
    }

    fn selected(&self) -> Option<GraspRecord> {
        let s = self.lock();
        s.shown
            .as_ref()
            .and_then(|d| d.grasps.get(s.choice).cloned())
    }

    fn ask_detection(&self) {
        let ask = {
            let s = self.lock();
            Ask {
                task: s.task,
                generator: s.generator,
                rolls: s.rolls,
                draws: s.draws,
                alpha: s.alpha,
                visual: s.visual,
                isolate: s.isolate,
                approach_deg: s.approach_deg,
            }
        };
        let task = ask.task;
        let sent = self
            .detect
            .lock()
            .map(|tx| tx.send(ask).is_ok())
            .unwrap_or(false);
        self.lock().status.detection = if sent {
            format!("detecting for **{}** …", task.name())
        } else {
            "the detection thread has stopped".into()
        };
        self.changed();
    }

    fn set_task(&self, name: &str) -> Result<(), String> {
        let task: Task = name
            .parse()
            .map_err(|e: tograsp_core::grasp::UnknownName| e.to_string())?;
        self.set_and_redetect(|s| std::mem::replace(&mut s.task, task) != task);
        Ok(())
    }

    /// Apply `set` to the shared settings (it says whether it changed them) and, when it did
    /// with grasps on screen, detect again; else show the panels what holds.
    fn set_and_redetect(&self, set: impl FnOnce(&mut HubState) -> bool) {
        let again = {
            let mut s = self.lock();
            set(&mut s) && s.shown.is_some()
        };
        if again {
            self.ask_detection();
        } else {
            self.changed();
        }
    }

    /// Choose the generator of the next detections, one the loaded weights offer; detects again
    /// when grasps are on screen, as a new task does. A refused name leaves the old choice.
    fn set_generator(&self, name: &str) -> Result<(), String> {
        let chosen = name
            .parse::<Generator>()
            .map_err(|e| e.to_string())
            .and_then(|g| {
                if self.generators.contains(&g) {
                    Ok(g)
                } else {
                    Err(format!("no weights are loaded for the {g} generator"))
                }
            });
        match chosen {
            Ok(g) => self.set_and_redetect(|s| std::mem::replace(&mut s.generator, g) != g),
            Err(_) => self.changed(),
        }
        chosen.map(|_| ())
    }

    /// Isolate the object in the camera's scene for the next detections, or not; when grasps
    /// are on screen, detect again, as a new task does.
    fn set_isolate(&self, on: bool) {
        self.set_and_redetect(|s| std::mem::replace(&mut s.isolate, on) != on);
    }

    /// Set the camera rolls of the next detections: a whole number in 1..=[`MAX_ROLLS`], as the
    /// detector checks it. A refused value leaves the old one (and puts it back in every panel).
    fn set_rolls(&self, value: f64) -> Result<(), String> {
        self.set_count(value, MAX_ROLLS, "camera rolls", |s| &mut s.rolls)
    }

    /// Set the most rounds of candidates the next detections draw: a whole number in
    /// 1..=[`MAX_DRAWS`], as the detector checks it; a refused value leaves the old one.
    fn set_draws(&self, value: f64) -> Result<(), String> {
        self.set_count(value, MAX_DRAWS, "draws", |s| &mut s.draws)
    }

    /// Set the fine ranking's evaluator weight α₁ of the next detections (the heatmap's is
    /// 1 − α₁): a number in [0, 1]; a refused value leaves the old one.
    fn set_alpha(&self, value: f64) -> Result<(), String> {
        self.set_if(
            (0.0..=1.0).contains(&value),
            |s| s.alpha = value as f32,
            || format!("the S_C weight α₁ must be in [0, 1], not {value}"),
        )
    }

    /// Set what the fine ranking of the next detections takes for `S_V` (a
    /// [`VisualScore`] name); a refused name leaves the old choice.
    fn set_visual_score(&self, name: &str) -> Result<(), String> {
        match name.parse::<VisualScore>() {
            Ok(v) => self.set_if(true, |s| s.visual = v, String::new),
            Err(e) => self.set_if(false, |_| {}, || e.to_string()),
        }
    }

    /// Set the approach cone's half-angle of the next detections: degrees in (0, 180], 180 for
    /// any direction, as the core's cone checks it; a refused value leaves the old one.
    fn set_approach(&self, value: f64) -> Result<(), String> {
        self.set_if(
            ApproachCone::new(approach_axis(&self.cfg), value as f32).is_ok(),
            |s| s.approach_deg = value as f32,
            || format!("the approach cone must be in (0, 180] degrees, not {value}"),
        )
    }

    /// Set the count `field` picks to `value` when it is a whole number in 1..=`max`, and show
    /// the panels what holds (a refused value leaves the old one).
    fn set_count(
        &self,
        value: f64,
        max: usize,
        what: &str,
        field: fn(&mut HubState) -> &mut usize,
    ) -> Result<(), String> {
        self.set_if(
            value.fract() == 0.0 && (1.0..=max as f64).contains(&value),
            |s| *field(s) = value as usize,
            || format!("{what} must be a whole number 1..={max}, not {value}"),
        )
    }

    /// Apply `set` to the shared settings when `ok`, and show the panels what holds either way
    /// (a refused value leaves the old one, and every panel shows it again); the error is
    /// `refusal`'s words.
    fn set_if(
        &self,
        ok: bool,
        set: impl FnOnce(&mut HubState),
        refusal: impl FnOnce() -> String,
    ) -> Result<(), String> {
        if ok {
            set(&mut self.lock());
        }
        self.changed();
        if ok {
            Ok(())
        } else {
            Err(refusal())
        }
    }

    fn choose(&self, label: &str) -> Result<(), String> {
        {
            let mut s = self.lock();
            let shown = s.shown.as_ref().ok_or("no grasps yet")?;
            let i = shown
                .grasps
                .iter()
                .enumerate()
                .position(|(i, g)| scene::grasp_label(i, g) == label)
                .ok_or_else(|| format!("no grasp {label:?}"))?;
            s.choice = i;
        }
        self.changed();
        Ok(())
    }

    /// The selected grasp as the controller gets it: an id unique to this run, detection and
    /// rank (the same on every press, so a resend is a retry), the cloud's frame and stamp.
    fn selection(&self) -> Option<SelectedGrasp> {
        let s = self.lock();
        let shown = s.shown.as_ref()?;
        let mut grasp = shown.grasps.get(s.choice)?.clone();
        grasp.id = format!("viser-{}-{}-{}", self.run, shown.seq, s.choice + 1);
        Some(SelectedGrasp {
            grasp,
            frame_id: shown.frame_id.clone(),
            stamp_ns: shown.stamp_ns,
        })
    }

    /// The frame a grasp on a cloud in `cloud_frame` goes out in: `[robot]`'s base frame, or
    /// the cloud's own.
    fn out_frame<'a>(&'a self, cloud_frame: &'a str) -> &'a str {
        self.robot.as_ref().map_or(cloud_frame, Robot::base_frame)
    }

    /// Show the controller's answer to grasp delivery `m`, sent in `frame`.
    fn delivered(&self, m: ServerMessage, frame: &str) {
        self.lock().status.delivery = match m {
            ServerMessage::Delivery {
                id,
                status,
                attempts,
                message,
            } => {
                let extra = if message.is_empty() {
                    String::new()
                } else {
                    format!(": {message}")
                };
                let status = status.name();
                format!(
                    "grasp `{id}` in `{frame}`: controller **{status}** ({attempts} \
                     publications){extra}"
                )
            }
            ServerMessage::Error { message } => format!("send failed: {message}"),
            ServerMessage::Welcome { .. } => return,
        };
        self.changed();
    }
}

/// The detector's request for what a viewer asked, under `cfg`, on a cloud `placed` on the
/// robot (the cone's axis is in its base frame) or not (in the camera's).
fn request(
    cfg: &ViserConfig,
    ask: Ask,
    placed: Option<&Placement>,
) -> Result<DetectRequest, HeadlessError> {
    let axis = approach_axis(cfg);
    detect_request(&RequestSettings {
        task: ask.task.name(),
        generator: ask.generator,
        candidates: cfg.candidates,
        top_k: cfg.top_k,
        fine: cfg.fine,
        rolls: ask.rolls,
        depth_search_mm: cfg.depth_search_mm,
        draws: ask.draws,
        alpha_coarse: ask.alpha,
        visual_score: ask.visual,
        // The panel's box turns it on; `[viser.isolate]` sets how (and ticks the box at start).
        isolate: ask.isolate.then(|| cfg.isolate.unwrap_or_default()),
        keep_strays: cfg.keep_strays,
        // The panel's angle, about `[viser.approach]`'s axis; 180° is no cone at all.
        approach: (ask.approach_deg < 180.0).then(|| ApproachRequest {
            direction: placed.map_or(axis, |p| p.direction_in_camera(axis)),
            max_angle_deg: ask.approach_deg,
        }),
    })
}

/// The approach cone's axis: `[viser.approach]`'s, else the camera's viewing direction.
fn approach_axis(cfg: &ViserConfig) -> [f32; 3] {
    cfg.approach.unwrap_or_default().direction
}

/// The panel's first approach angle: `[viser.approach]`'s, else 180° (any direction).
fn start_approach_deg(cfg: &ViserConfig) -> f32 {
    cfg.approach.map_or(180.0, |a| a.max_angle_deg)
}

fn decimated(frame: &Frame, max: usize) -> (Vec<[f32; 3]>, Option<Vec<[u8; 3]>>) {
    let c = &frame.cloud.cloud;
    let stride = decimation_stride(c.points.len(), max.max(1));
    let pts = c.points.iter().step_by(stride).copied().collect();
    let cols = c
        .colors
        .as_ref()
        .map(|v| v.iter().step_by(stride).copied().collect());
    (pts, cols)
}

fn camera_batch(frame: &Frame, max: usize) -> Batch {
    let (pts, cols) = decimated(frame, max);
    scene::camera_cloud(&pts, cols.as_deref())
}

/// Follows the camera and runs the detections the viewers ask for, until the hub is gone.
fn detection_thread(
    hub: Weak<ViserHub>,
    cam: CameraIn,
    detector: Detector,
    asks: mpsc::Receiver<Ask>,
    topic: String,
) {
    let mut newest: Option<Frame> = None;
    let mut clouds = 0u64;
    let mut live_at: Option<Instant> = None;
    let mut seq = 0u64;
    loop {
        let ask = asks.recv_timeout(Duration::from_millis(100));
        let Some(hub) = hub.upgrade() else { return };
        if let Some(f) = cam.take_latest() {
            clouds += 1;
            newest = Some(f);
        }
        match ask {
            Err(RecvTimeoutError::Disconnected) => return,
            Err(RecvTimeoutError::Timeout) => {
                let due = live_at.is_none_or(|t| t.elapsed() >= LIVE_PERIOD);
                if let (Some(f), true) = (&newest, due) {
                    live_at = Some(Instant::now());
                    hub.lock().status.camera = format!(
                        "camera `{topic}`: {clouds} clouds, newest {} points in `{}`",
                        f.cloud.cloud.points.len(),
                        f.cloud.header.frame_id
                    );
                    if hub.lock().shown.is_none() {
                        let frame = camera_batch(f, hub.cfg.max_points).encode(hub.now());
                        hub.scene.send_replace(Some(Bytes::from(frame)));
                        if hub.view.borrow().is_none() {
                            hub.frame_view(f);
                        }
                    }
                    hub.changed();
                }
            }
            Ok(ask) => {
                let Some(f) = newest.clone() else {
                    hub.lock().status.detection =
                        format!("no cloud from `{topic}` yet: nothing to detect on");
                    hub.changed();
                    continue;
                };
                seq += 1;
                detect_and_show(&hub, &detector, &f, ask, seq);
            }
        }
    }
}

fn detect_and_show(hub: &ViserHub, detector: &Detector, f: &Frame, ask: Ask, seq: u64) {
    let Ask {
        task,
        generator,
        rolls,
        ..
    } = ask;
    let xyz: Vec<f32> = f.cloud.cloud.points.iter().flatten().copied().collect();
    // Where the camera was when it took this cloud: the cone's axis is in the base frame.
    let placed = hub
        .robot
        .as_ref()
        .map(|r| r.place(&f.cloud.header))
        .transpose()
        .map_err(|e| e.to_string());
    let result = placed
        .and_then(|p| request(&hub.cfg, ask, p.as_ref()).map_err(|e| e.to_string()))
        .and_then(|r| detector.detect(&xyz, &r).map_err(|e| e.to_string()));
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            hub.lock().status.detection = format!("detection for **{}** failed: {e}", task.name());
            hub.changed();
            return;
        }
    };
    let (points, column) = r.task_heat(task);
    let grasps = r.response.grasps.grasps;
    let mut b = camera_batch(f, hub.cfg.max_points);
    b.extend(scene::heatmap(&points, column.as_deref()));
    b.extend(scene::ranked_grasps(&grasps));
    let total: f64 = r.response.timings.total_ms();
    {
        let mut s = hub.lock();
        let heat = column.as_ref().map_or_else(
            || "no affordance network".to_string(),
            |c| {
                let (lo, hi) = c
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    });
                format!("heat {lo:.2}–{hi:.2}")
            },
        );
        let c = r.response.candidates;
        let isolated = r.response.isolation.as_ref().map_or_else(String::new, |i| {
            format!("; isolated the object: {}", i.text)
        }) + &r
            .response
            .strays
            .as_ref()
            .map_or_else(String::new, |s| format!("; {}", s.text));
        let absent = r
            .response
            .presence
            .as_ref()
            .and_then(|p| p.text.as_ref())
            .map_or_else(String::new, |t| format!("; **warning**: {t}"));
        s.status.detection = format!(
            "detection {seq} for **{}**: {} grasps ({} ranking{}, proposed by the {}) on {} points{isolated}, {rolls} camera {}, in {total:.0} ms; of {c}; {heat}{absent}",
            task.name(),
            grasps.len(),
            r.response.ranking,
            r.response
                .visual_score
                .map_or_else(String::new, |v| format!(" with S_V {}", v.name())),
            generator.name().to_uppercase(),
            r.response.input_points,
            if rolls == 1 { "roll" } else { "rolls" },
        );
        s.shown = Some(Shown {
            seq,
            frame_id: f.cloud.header.frame_id.clone(),
            stamp_ns: f.cloud.header.stamp_ns(),
            grasps,
        });
        s.choice = 0;
    }
    hub.scene
        .send_replace(Some(Bytes::from(b.encode(hub.now()))));
    hub.frame_view(f);
    hub.changed();
}

/// `/viser` (the websocket) and `/viser/` (the client page).
pub fn routes(state: Arc<ServerState>, hub: Arc<ViserHub>) -> Router {
    Router::new()
        .route("/viser", get(endpoint))
        .route("/viser/", get(page))
        .with_state((state, hub))
}

type Shared = (Arc<ServerState>, Arc<ViserHub>);

async fn page(State((_, hub)): State<Shared>) -> Response {
    match &hub.client_page {
        Some(b) => Html(b.clone()).into_response(),
        None => (
            StatusCode::NOT_FOUND,
            "the viser client page is not configured: set [viser] client to viser 1.1.1's \
             client/build/index.html (tools/setup.sh puts it in ~/.cache/tograsp/viser-1.1.1/), \
             or point any viser 1.1.1 client at ws://<this host>/viser",
        )
            .into_response(),
    }
}

async fn endpoint(
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
    Query(q): Query<HashMap<String, String>>,
    headers: HeaderMap,
    State((st, hub)): State<Shared>,
) -> Response {
    let Ok(ws) = ws else {
        return Redirect::permanent("/viser/").into_response();
    };
    let slot = match admit(&headers, &st) {
        Ok(s) => s,
        Err(refusal) => return refusal,
    };
    let authorised = token_in(&q, &st);
    // Echo the viser version the client offers (any), as viser's server does, so that a client of
    // another version is told why it is closed instead of failing the handshake.
    let offered = headers
        .get(header::SEC_WEBSOCKET_PROTOCOL)
        .and_then(|h| h.to_str().ok())
        .and_then(|h| {
            h.split(',')
                .map(str::trim)
                .find(|p| p.starts_with("viser-v"))
        })
        .unwrap_or("")
        .to_string();
    let per_minute = st.http.sends_per_minute;
    ws.protocols([offered.clone()])
        .max_message_size(wire::MAX_CLIENT_MESSAGE)
        .max_frame_size(wire::MAX_CLIENT_MESSAGE)
        .on_upgrade(move |socket| async move {
            viewer(socket, hub, authorised, per_minute, offered).await;
            drop(slot);
        })
}

fn binary(b: Batch, hub: &ViserHub) -> Message {
    Message::Binary(Bytes::from(b.encode(hub.now())))
}

fn note(title: &str, body: &str, n: u64, hub: &ViserHub) -> Message {
    let mut b = Batch::new();
    b.push(message(
        "NotificationShowMessage",
        vec![
            ("uuid", format!("tograsp-note-{n}").into()),
            (
                "props",
                wire::map(vec![
                    ("title", title.into()),
                    ("body", body.into()),
                    ("loading", false.into()),
                    ("with_close_button", true.into()),
                    ("auto_close_seconds", 6.0.into()),
                    ("color", "red".into()),
                ]),
            ),
        ],
    ));
    binary(b, hub)
}

fn panel_changes(hub: &ViserHub, authorised: bool) -> Batch {
    let mut b = scene::panel_update(&hub.panel_for(authorised));
    b.extend(scene::selected(hub.selected().as_ref()));
    b
}

async fn viewer(
    socket: WebSocket,
    hub: Arc<ViserHub>,
    authorised: bool,
    per_minute: u32,
    offered: String,
) {
    let (mut tx, mut rx) = socket.split();
    if offered != SUBPROTOCOL {
        // What viser's own server does for another client version: close 1002 with the reason
        // its client shows.
        let client = offered.strip_prefix("viser-v").unwrap_or("unknown");
        let reason = format!("Version mismatch. Client: {client}, Server: 1.1.1");
        let _ = tx
            .send(Message::Close(Some(CloseFrame {
                code: 1002,
                reason: reason.into(),
            })))
            .await;
        return;
    }
    let mut scene_rx = hub.scene.subscribe();
    let mut view_rx = hub.view.subscribe();
    let mut panel_rx = hub.panel.subscribe();
    let mut replay = scene::panel(&hub.panel_for(authorised));
    replay.extend(scene::selected(hub.selected().as_ref()));
    let first = scene_rx.borrow_and_update().clone();
    let view = view_rx.borrow_and_update().clone();
    panel_rx.borrow_and_update();
    let mut opening = vec![binary(replay, &hub)];
    opening.extend(first.map(Message::Binary));
    opening.extend(view.map(Message::Binary));
    let mut done = Batch::new();
    done.push(scene::replay_done());
    opening.push(binary(done, &hub));
    for m in opening {
        if tx.send(m).await.is_err() {
            return;
        }
    }
    let mut bucket = Bucket::new(per_minute);
    let mut notes = 0u64;
    loop {
        let out = tokio::select! {
            changed = scene_rx.changed() => {
                if changed.is_err() { break; }
                match scene_rx.borrow_and_update().clone() {
                    Some(b) => Message::Binary(b),
                    None => continue,
                }
            }
            changed = view_rx.changed() => {
                if changed.is_err() { break; }
                match view_rx.borrow_and_update().clone() {
                    Some(b) => Message::Binary(b),
                    None => continue,
                }
            }
            changed = panel_rx.changed() => {
                if changed.is_err() { break; }
                panel_rx.borrow_and_update();
                binary(panel_changes(&hub, authorised), &hub)
            }
            msg = rx.next() => match msg {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                Some(Ok(Message::Binary(b))) => {
                    let refusal = match wire::parse_client(&b) {
                        Ok(m) => act(&hub, m, authorised, &mut bucket),
                        Err(e) => {
                            hub.refused.fetch_add(1, Ordering::Relaxed);
                            Some(e.to_string())
                        }
                    };
                    match refusal {
                        Some(why) => { notes += 1; note("tograsp", &why, notes, &hub) }
                        None => continue,
                    }
                }
                Some(Ok(Message::Text(_))) => {
                    hub.refused.fetch_add(1, Ordering::Relaxed);
                    notes += 1;
                    note("tograsp", "viser messages are binary msgpack", notes, &hub)
                }
                Some(Ok(_)) => continue,
            },
        };
        if tx.send(out).await.is_err() {
            break;
        }
    }
}

/// Act on a client message; `Some(reason)` when it was refused.
fn act(
    hub: &Arc<ViserHub>,
    m: ClientMessage,
    authorised: bool,
    bucket: &mut Bucket,
) -> Option<String> {
    let ClientMessage::GuiValue { uuid, value } = m else {
        return None;
    };
    match (uuid.as_str(), value) {
        (ids::TASK, GuiValue::Text(t)) => hub.set_task(&t).err(),
        (ids::GENERATOR, GuiValue::Text(g)) => hub.set_generator(&g).err(),
        (ids::ROLLS, GuiValue::Number(n)) => hub.set_rolls(n).err(),
        (ids::DRAWS, GuiValue::Number(n)) => hub.set_draws(n).err(),
        (ids::ALPHA, GuiValue::Number(n)) => hub.set_alpha(n).err(),
        (ids::VISUAL_SCORE, GuiValue::Text(v)) => hub.set_visual_score(&v).err(),
        (ids::APPROACH, GuiValue::Number(n)) => hub.set_approach(n).err(),
        (ids::ISOLATE, GuiValue::Bool(on)) => {
            hub.set_isolate(on);
            None
        }
        (ids::GRASP, GuiValue::Text(label)) => hub.choose(&label).err(),
        (ids::DETECT, GuiValue::Bool(true)) => {
            hub.ask_detection();
            None
        }
        (ids::SEND, GuiValue::Bool(true)) => {
            if !authorised {
                return Some("sending a grasp needs this run's token".into());
            }
            let Some(out) = hub.grasp_out.clone() else {
                return Some("this bridge has no grasp output".into());
            };
            let Some(sel) = hub.selection() else {
                return Some("no grasp selected: detect first".into());
            };
            if !bucket.take() {
                return Some("too many sends: wait a moment".into());
            }
            let frame = hub.out_frame(&sel.frame_id).to_string();
            hub.lock().status.delivery = format!("sending grasp `{}` in `{frame}` …", sel.grasp.id);
            hub.changed();
            // The answer goes to the hub, so it is shown even if this viewer has gone.
            let hub = Arc::clone(hub);
            tokio::spawn(async move {
                let id = sel.grasp.id.clone();
                let r = tokio::task::spawn_blocking(move || out.send(&sel)).await;
                hub.delivered(delivery_message(id, r), &frame);
            });
            None
        }
        (
            ids::TASK
            | ids::GENERATOR
            | ids::ROLLS
            | ids::DRAWS
            | ids::ALPHA
            | ids::VISUAL_SCORE
            | ids::APPROACH
            | ids::ISOLATE
            | ids::GRASP
            | ids::DETECT
            | ids::SEND,
            v,
        ) => Some(format!("unexpected value {v:?} for {uuid}")),
        _ => None,
    }
}
