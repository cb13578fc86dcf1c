//! `tograsp-bridge`: serve the app and its websocket with camera clouds in and grasps out over
//! Zenoh (`serve`), or play a cloud file as a camera (`camera`).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use tograsp_bridge::config::BridgeConfig;
use tograsp_bridge::demo_camera::{DemoArm, DemoCamera};
use tograsp_bridge::grasp_out::{AckStatus, GraspOut};
use tograsp_bridge::placer::{Following, Health, HEALTH_PERIOD};
use tograsp_bridge::robot::Robot;
use tograsp_bridge::robot_frame::CameraPose;
use tograsp_bridge::server::{random_token, relay_camera, router, Relay, ServerState};
use tograsp_bridge::session::{Distro, SessionConfig};
use tograsp_bridge::viser::server::{routes as viser_routes, ViserHub};

#[derive(Parser)]
#[command(
    name = "tograsp-bridge",
    version,
    about = "tograsp's bridge between the robot (Zenoh / ROS 2) and the browser"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// Zenoh options shared by the commands (override the config file's `[zenoh]`).
#[derive(clap::Args)]
struct ZenohArgs {
    /// `peer` or `client`.
    #[arg(long)]
    mode: Option<String>,
    /// Endpoint to listen on (repeatable), e.g. tcp/127.0.0.1:7447.
    #[arg(long)]
    listen: Vec<String>,
    /// Endpoint to connect to (repeatable).
    #[arg(long)]
    connect: Vec<String>,
}

impl ZenohArgs {
    fn apply(&self, z: &mut SessionConfig) {
        if let Some(m) = &self.mode {
            z.mode = m.clone();
        }
        if !self.listen.is_empty() {
            z.listen = self.listen.clone();
        }
        if !self.connect.is_empty() {
            z.connect = self.connect.clone();
        }
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Serve the app and the websocket; relay camera clouds in and grasps out.
    Serve {
        /// TOML configuration (see the README; every field optional).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Address to serve on (default 127.0.0.1:8080).
        #[arg(long)]
        bind: Option<SocketAddr>,
        /// Folder to serve (default static).
        #[arg(long = "static")]
        static_dir: Option<PathBuf>,
        /// The token sending needs (default: random per run).
        #[arg(long)]
        token: Option<String>,
        /// Camera PointCloud2 topic.
        #[arg(long)]
        camera_topic: Option<String>,
        /// viser 1.1.1's client page (`viser/client/build/index.html` from its wheel), served at
        /// /viser/.
        #[arg(long)]
        viser_client: Option<PathBuf>,
        /// No viser endpoint.
        #[arg(long)]
        no_viser: bool,
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
    /// Without an operator: detect on each camera cloud and publish the ranked grasps (PoseArray +
    /// JSON).
    Headless {
        /// TOML configuration (`[headless]`, `[camera]`, `[zenoh]`).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Task (overrides the configuration's).
        #[arg(long)]
        task: Option<String>,
        /// Folder with the weights (default static/models).
        #[arg(long)]
        models: Option<PathBuf>,
        /// Camera roll copies per cloud (overrides the configuration's; default 2, 1: none).
        #[arg(long)]
        rolls: Option<usize>,
        /// Most rounds of candidates per cloud while too few grasps pass (overrides the
        /// configuration's; default 8, 1: one round).
        #[arg(long)]
        draws: Option<usize>,
        /// The proposing network, ien or vae (overrides the configuration's; default ien).
        #[arg(long)]
        generator: Option<tograsp_core::pipeline::Generator>,
        /// Camera PointCloud2 topic.
        #[arg(long)]
        camera_topic: Option<String>,
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
    /// A stand-in robot controller for demos: log each grasp the bridge sends and accept it.
    Controller {
        /// Grasp settings (topic, keys) from this configuration's `[grasp]`.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Answer `rejected` instead.
        #[arg(long)]
        reject: bool,
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
    /// Publish a cloud file (PLY, PCD, XYZ, NPY) as PointCloud2 at a fixed rate.
    Camera {
        /// The cloud file.
        file: PathBuf,
        /// Clouds per second.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Clouds to send (default: until stopped).
        #[arg(long)]
        count: Option<u64>,
        /// PointCloud2 topic.
        #[arg(long, default_value = "/camera/depth/points")]
        topic: String,
        /// ROS domain id.
        #[arg(long, default_value_t = 0)]
        domain: u32,
        /// Humble keys (TypeHashNotSupported) instead of Jazzy's.
        #[arg(long)]
        humble: bool,
        /// Frame id in the headers.
        #[arg(long, default_value = "camera_depth_optical_frame")]
        frame_id: String,
        /// Ride on a still Panda arm, as a wrist camera: publish its /tf (panda_link0 →
        /// panda_hand, at each cloud's stamp) and /tf_static (panda_hand → the camera, once, kept
        /// for late subscribers), for a bridge with `[robot]` `tf = true`.
        #[arg(long)]
        arm: bool,
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
}

fn main() -> Result<()> {
    // Before anything allocates or starts a thread: huge pages for the networks' large tensors.
    tograsp_core::hugepages::reexec_with_huge_pages();
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,zenoh=warn".into()),
        )
        .init();
    match Cli::parse().cmd {
        Cmd::Serve {
            config,
            bind,
            static_dir,
            token,
            camera_topic,
            viser_client,
            no_viser,
            zenoh,
        } => {
            let mut cfg = load_config(config.as_deref(), camera_topic, &zenoh)?;
            if viser_client.is_some() {
                cfg.viser.client = viser_client;
            }
            if no_viser {
                cfg.viser.enabled = false;
            }
            if let Some(b) = bind {
                cfg.http.bind = b;
            }
            if let Some(s) = static_dir {
                cfg.http.static_dir = s;
            }
            if let Some(t) = token {
                cfg.http.token = Some(t);
            }
            serve(cfg)
        }
        Cmd::Headless {
            config,
            task,
            models,
            rolls,
            draws,
            generator,
            camera_topic,
            zenoh,
        } => {
            let mut cfg = load_config(config.as_deref(), camera_topic, &zenoh)?;
            if let Some(t) = task {
                cfg.headless.task = t;
            }
            if let Some(r) = rolls {
                cfg.headless.rolls = r;
            }
            if let Some(d) = draws {
                cfg.headless.draws = d;
            }
            if let Some(g) = generator {
                cfg.headless.generator = g;
            }
            if let Some(m) = models {
                cfg.headless.models = m;
            }
            let session = cfg.zenoh.open()?;
            let robot = follow_robot(&session, &cfg)?;
            let h = tograsp_bridge::headless::Headless::start(
                &session,
                &cfg.camera,
                &cfg.headless,
                robot.as_ref(),
            )?;
            println!(
                "headless: task {} ({} proposing) on {}, grasps out{} on {} and {}{}{}",
                cfg.headless.task,
                cfg.headless.generator,
                cfg.camera.topic,
                in_frame(robot.as_ref()),
                h.pose_key,
                cfg.headless.json_key,
                h.heatmap_key
                    .as_ref()
                    .map_or_else(String::new, |k| format!(", the heatmap on {k}")),
                h.markers_key
                    .as_ref()
                    .map_or_else(String::new, |k| format!(", gripper markers on {k}"))
            );
            let mut last = h.stats();
            loop {
                std::thread::sleep(std::time::Duration::from_secs(5));
                let s = h.stats();
                if s != last {
                    match robot.as_ref().and_then(Robot::tf_stats) {
                        Some(tf) => tracing::info!(
                            published = s.published,
                            failed = s.failed,
                            tf_messages = tf.messages,
                            tf_refused = tf.rejected(),
                            "headless"
                        ),
                        None => {
                            tracing::info!(published = s.published, failed = s.failed, "headless")
                        }
                    }
                    last = s;
                }
            }
        }
        Cmd::Controller {
            config,
            reject,
            zenoh,
        } => {
            let cfg = load_config(config.as_deref(), None, &zenoh)?;
            let session = cfg.zenoh.open()?;
            let status = if reject {
                AckStatus::Rejected
            } else {
                AckStatus::Accepted
            };
            let _c =
                tograsp_bridge::grasp_out::demo_controller(&session, &cfg.grasp, status, |d| {
                    println!("controller: {d}");
                })?;
            println!(
                "controller: answering grasps on {} ({status:?})",
                cfg.grasp.ack_key
            );
            loop {
                std::thread::park();
            }
        }
        Cmd::Camera {
            file,
            rate,
            count,
            topic,
            domain,
            humble,
            frame_id,
            arm,
            zenoh,
        } => {
            let bytes = std::fs::read(&file).with_context(|| file.display().to_string())?;
            let name = file.file_name().map(|n| n.to_string_lossy().into_owned());
            let cloud =
                tograsp_core::io::parse_cloud(&bytes, name.as_deref(), &Default::default())?.cloud;
            let mut z = SessionConfig::default();
            zenoh.apply(&mut z);
            let session = z.open()?;
            let cam = DemoCamera {
                domain,
                topic,
                distro: if humble {
                    Distro::Humble
                } else {
                    Distro::Jazzy
                },
                frame_id,
                rate_hz: rate,
                count,
                arm: arm.then(DemoArm::default),
            };
            tracing::info!(points = cloud.len(), file = %file.display(), "camera publishing");
            cam.run(&session, &cloud, |n| tracing::debug!(n, "cloud sent"))?;
            Ok(())
        }
    }
}

/// `[robot]` at work on `session`: `None` when it names no base frame.
fn follow_robot(session: &zenoh::Session, cfg: &BridgeConfig) -> Result<Option<Robot>> {
    Ok(match cfg.robot_frame()? {
        Some(frame) => Some(Robot::start(
            session,
            frame,
            cfg.camera.domain,
            cfg.camera.distro,
        )?),
        None => None,
    })
}

/// Where grasps go out, for the start-up line: nothing without a robot frame (the clouds' own).
fn in_frame(robot: Option<&Robot>) -> String {
    robot.map_or_else(String::new, |r| match r.frame().camera() {
        CameraPose::Fixed(pose) => {
            let t = pose.translation.vector;
            format!(
                " in {} (camera at {:.3}, {:.3}, {:.3} m)",
                r.base_frame(),
                t.x,
                t.y,
                t.z
            )
        }
        CameraPose::Tf(tf) => format!(
            " in {} (camera placed by {} and {} at each cloud's stamp)",
            r.base_frame(),
            tf.topic,
            tf.static_topic
        ),
    })
}

/// The configuration file (or the defaults) with the options every command shares applied.
fn load_config(
    path: Option<&std::path::Path>,
    camera_topic: Option<String>,
    zenoh: &ZenohArgs,
) -> Result<BridgeConfig> {
    let mut cfg = match path {
        Some(p) => BridgeConfig::load(p)?,
        None => BridgeConfig::default(),
    };
    if let Some(t) = camera_topic {
        cfg.camera.topic = t;
    }
    zenoh.apply(&mut cfg.zenoh);
    Ok(cfg)
}

/// Say every [`HEALTH_PERIOD`] what came of the relayed clouds on the robot, when anything came:
/// as a warning when some were not placed.
async fn log_following(robot: Robot, relay: Arc<Relay>) {
    let now = || Following {
        tf: robot.tf_stats(),
        placement: relay.placement_stats().unwrap_or_default(),
    };
    let mut before = now();
    let mut tick = tokio::time::interval(HEALTH_PERIOD);
    tick.tick().await;
    loop {
        tick.tick().await;
        let after = now();
        match after.since(&before) {
            Health::Unchanged => {}
            Health::Placing(m) => tracing::info!("robot: {m}"),
            Health::Failing(m) => tracing::warn!("robot: {m}"),
        }
        before = after;
    }
}

fn serve(cfg: BridgeConfig) -> Result<()> {
    let token = match &cfg.http.token {
        Some(t) if !t.is_empty() => t.clone(),
        _ => random_token()?,
    };
    let rt = tokio::runtime::Runtime::new()?;
    rt.block_on(async move {
        let session = cfg.zenoh.open()?;
        let robot = follow_robot(&session, &cfg)?;
        let (clouds, relay) = relay_camera(&session, &cfg.camera, robot.clone())?;
        let relay = Arc::new(relay);
        if let Some(r) = robot.clone() {
            tokio::spawn(log_following(r, Arc::clone(&relay)));
        }
        let grasp_out = Arc::new(GraspOut::start(&session, &cfg.grasp, robot.clone())?);
        let listener = tokio::net::TcpListener::bind(cfg.http.bind)
            .await
            .with_context(|| format!("bind {}", cfg.http.bind))?;
        let addr = listener.local_addr()?;
        println!(
            "tograsp bridge serving {} on http://{addr}/",
            cfg.http.static_dir.display()
        );
        // The built app lives at /app/ of the served tree; a custom tree may have it at its root.
        let app = if cfg.http.static_dir.join("app/index.html").exists() {
            "app/"
        } else {
            ""
        };
        println!("open http://{addr}/{app}?token={token} to send grasps");
        println!(
            "camera {} in, grasps out{} on {} (ack on {})",
            cfg.camera.topic,
            in_frame(robot.as_ref()),
            grasp_out.pose_key,
            cfg.grasp.ack_key
        );
        let viser = if cfg.viser.enabled {
            match ViserHub::start(
                &session,
                &cfg.camera,
                &cfg.viser,
                &cfg.http.static_dir,
                Some(Arc::clone(&grasp_out)),
                robot.as_ref(),
            ) {
                Ok(hub) => {
                    let ws = format!("ws://{addr}/viser?token={token}");
                    match cfg.viser.client {
                        Some(_) => println!("viser client: http://{addr}/viser/?websocket={ws}"),
                        None => println!("viser 1.1.1 endpoint: {ws} (no client page configured)"),
                    }
                    Some(hub)
                }
                Err(e) => {
                    tracing::warn!("viser endpoint off: {e}");
                    None
                }
            }
        } else {
            None
        };
        let state = ServerState::new(
            cfg.http.clone(),
            token,
            cfg.camera.topic.clone(),
            clouds,
            Some(grasp_out),
        );
        let app = match viser {
            Some(hub) => router(Arc::clone(&state)).merge(viser_routes(state, hub)),
            None => router(state),
        };
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await?;
        Ok(())
    })
}
