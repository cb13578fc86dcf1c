//! The bridge's TOML configuration. Every section and field is optional; the defaults run the
//! one-machine demo (HTTP on 127.0.0.1:8080, a Zenoh peer without a router, the camera on
//! `/camera/depth/points`, grasps to `/tograsp/grasp`).
//!
//! ```toml
//! [http]
//! bind = "127.0.0.1:8080"       # 0.0.0.0 exposes the bridge to the network: set a token
//! static_dir = "static"
//! token = "…"                   # default: a fresh random token per run, printed at start
//! allowed_origins = ["https://lab.example"]
//! sends_per_minute = 30
//! max_clients = 16
//!
//! [zenoh]
//! mode = "peer"                 # or "client" through a zenohd router
//! listen = ["tcp/127.0.0.1:7447"]
//! connect = []
//! file = "zenoh.json5"          # TLS, access control, authentication: passed through to Zenoh
//!
//! [camera]
//! domain = 0
//! topic = "/camera/depth/points"
//! distro = "jazzy"              # or "humble"
//! max_points = 200000           # decimated to this before the browsers get it
//! max_message_bytes = 268435456
//!
//! [robot]                       # grasps out in the robot's base frame (README: the robot's frame)
//! base_frame = "panda_link0"    # default "": the camera cloud's frame, nothing transformed
//! camera_frame = "camera_depth_optical_frame"  # refuse clouds in other frames ("": any)
//! camera_position = [0.45, 0.0, 0.80]          # the camera's pose in base_frame, metres,
//! camera_orientation_xyzw = [1.0, 0.0, 0.0, 0.0]  # and quaternion: here looking straight down
//! # tf = true                 # a camera on the wrist: its pose from /tf at each cloud's stamp
//!
//! [grasp]
//! topic = "/tograsp/grasp"
//! ack_timeout_ms = 1000
//! attempts = 3
//!
//! [headless]                    # tograsp-bridge headless
//! task = "pour"
//! candidates = 256
//! top_k = 10
//! rolls = 4                     # camera roll copies (default 2; 1: none): README, camera roll
//! depth_search_mm = 10          # depth search reach (default 20; 0: the generator's depths)
//! draws = 2                     # rounds of candidates while too few grasps pass (default 8)
//! alpha_coarse = 0.7            # the re-ranking's S_C weight α₁; S_V's is 1 − α₁ (default 0.5)
//! visual_score = "held"         # S_V: the heat between the pads (default "nearest", the paper's)
//! generator = "vae"             # Baseline1's VAE proposes (default "ien")
//! models = "static/models"
//! topic = "/tograsp/grasps"      # PoseArray; JSON on tograsp/grasps/json
//! heatmap_topic = "/tograsp/heatmap"  # PointCloud2, the task's heat as intensity ("": none)
//! markers_topic = "/tograsp/markers"  # MarkerArray, the grasps as gripper wireframes ("": none)
//! node = "tograsp_headless"     # the ROS node name its publishers' liveliness tokens carry
//!
//! [headless.isolate]            # the camera sees a scene: isolate the object first (README)
//! planes = 2                    # the table top and a wall behind it (default 1)
//! within = { min = [-0.4, -0.3, 0.2], max = [0.4, 0.3, 1.2] }  # the workspace, camera frame
//!
//! [headless.approach]           # only grasps the arm can reach: approach within a cone (README)
//! direction = [0, 0, -1]        # [robot]'s base frame (else the camera's): from above
//! max_angle_deg = 45            # the cone's half-angle (default 90)
//!
//! [viser]                       # the viser 1.1.1 endpoint of `serve`, at /viser
//! enabled = true
//! client = "/root/.cache/tograsp/viser-1.1.1/index.html"  # viser's client page, from its wheel
//! task = "grasp"
//! candidates = 256
//! top_k = 10
//! max_points = 50000            # camera points shown
//! keep_strays = true            # keep each cloud's stray clumps in (default false: README)
//! ```

use crate::camera::CameraConfig;
use crate::grasp_out::GraspOutConfig;
use crate::robot_frame::{RobotConfig, RobotFrame, RobotFrameError};
use crate::ros2::pointcloud2::DecodeLimits;
use crate::session::{Distro, SessionConfig};
use serde::Deserialize;
use std::net::SocketAddr;
use std::path::PathBuf;

/// The whole configuration.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BridgeConfig {
    /// The app and websocket server.
    pub http: HttpConfig,
    /// The Zenoh session.
    pub zenoh: SessionConfig,
    /// Camera clouds in.
    pub camera: CameraSettings,
    /// Grasps out.
    pub grasp: GraspOutConfig,
    /// The robot's base frame and the camera's pose in it (grasps go out in that frame).
    pub robot: RobotConfig,
    /// Headless mode (`tograsp-bridge headless`).
    #[cfg(feature = "headless")]
    pub headless: crate::headless::HeadlessConfig,
    /// The viser 1.1.1 endpoint of `serve` (`/viser`).
    #[cfg(feature = "headless")]
    pub viser: crate::viser::server::ViserConfig,
}

/// The app and websocket server.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HttpConfig {
    /// Address to serve on.
    pub bind: SocketAddr,
    /// Folder served (the built app).
    pub static_dir: PathBuf,
    /// The token sending needs; `None`: a random one per run.
    pub token: Option<String>,
    /// Origins besides the bridge's own allowed to open the websocket.
    pub allowed_origins: Vec<String>,
    /// Grasp sends allowed per connection per minute.
    pub sends_per_minute: u32,
    /// Websocket connections served at once.
    pub max_clients: usize,
}

impl Default for HttpConfig {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            static_dir: PathBuf::from("static"),
            token: None,
            allowed_origins: Vec::new(),
            sends_per_minute: 30,
            max_clients: 16,
        }
    }
}

/// Camera clouds in.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSettings {
    /// ROS domain id.
    pub domain: u32,
    /// The PointCloud2 topic.
    pub topic: String,
    /// Key flavour for rmw_zenoh.
    pub distro: Distro,
    /// Points relayed to browsers per cloud (decimated beyond).
    pub max_points: usize,
    /// Largest PointCloud2 message decoded.
    pub max_message_bytes: usize,
}

impl Default for CameraSettings {
    fn default() -> Self {
        Self {
            domain: 0,
            topic: "/camera/depth/points".into(),
            distro: Distro::Jazzy,
            max_points: 200_000,
            max_message_bytes: DecodeLimits::default().max_bytes,
        }
    }
}

impl CameraSettings {
    /// The subscription these settings describe.
    pub fn subscription(&self) -> CameraConfig {
        CameraConfig {
            domain: self.domain,
            topic: self.topic.clone(),
            distro: self.distro,
            limits: DecodeLimits {
                max_bytes: self.max_message_bytes,
                ..DecodeLimits::default()
            },
        }
    }
}

/// Why the configuration was refused.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not TOML of this shape.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
}

impl BridgeConfig {
    /// Parse TOML text (`path` names it in errors).
    pub fn from_toml(text: &str, path: &std::path::Path) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// The checked `[robot]` section: `None` when it names no base frame.
    pub fn robot_frame(&self) -> Result<Option<RobotFrame>, RobotFrameError> {
        RobotFrame::from_config(&self.robot)
    }

    /// Read and parse a TOML file.
    pub fn load(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&text, path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2::pointcloud2::Header;
    use std::path::Path;

    #[test]
    fn the_documented_example_parses_and_defaults_fill_the_rest() {
        let doc = include_str!("config.rs");
        let toml_text: String = doc
            .lines()
            .skip_while(|l| !l.starts_with("//! ```toml"))
            .skip(1)
            .take_while(|l| !l.starts_with("//! ```"))
            .map(|l| l.trim_start_matches("//!").trim_start().to_string() + "\n")
            .collect();
        let c = BridgeConfig::from_toml(&toml_text, Path::new("doc")).expect("example parses");
        assert_eq!(c.http.sends_per_minute, 30);
        assert_eq!(c.zenoh.listen, vec!["tcp/127.0.0.1:7447".to_string()]);
        assert_eq!(c.grasp.ack_timeout, std::time::Duration::from_millis(1000));
        assert_eq!(c.camera.distro, Distro::Jazzy);
        let robot = c.robot_frame().expect("valid").expect("[robot]");
        assert_eq!(robot.base_frame(), "panda_link0");
        let camera = Header::at(0, "camera_depth_optical_frame");
        let placed = robot.place(&camera, None).expect("a fixed camera");
        assert_eq!(placed.camera_in_base().translation.vector.z, 0.8);
        #[cfg(feature = "headless")]
        assert_eq!((c.headless.rolls, c.viser.rolls), (4, 2));
        #[cfg(feature = "headless")]
        assert_eq!((c.headless.keep_strays, c.viser.keep_strays), (false, true));
        #[cfg(feature = "headless")]
        {
            let iso = c.headless.isolate.expect("[headless.isolate]");
            assert_eq!(iso.planes, 2);
            assert_eq!(iso.within.map(|b| b.max), Some([0.4, 0.3, 1.2]));
            assert_eq!(
                iso.gap_mm,
                tograsp_core::api::IsolateRequest::default().gap_mm
            );
            assert_eq!(c.viser.isolate, None);
            let cone = c.headless.approach.expect("[headless.approach]");
            assert_eq!(
                (cone.direction, cone.max_angle_deg),
                ([0.0, 0.0, -1.0], 45.0)
            );
            // The example's overhead camera looks down the base frame's −z: the cone from
            // above is the camera's own viewing direction.
            let d = placed.approach_in_camera(cone).direction;
            assert!(
                (d[2] - 1.0).abs() < 1e-6 && d[0].abs() + d[1].abs() < 1e-6,
                "{d:?}"
            );
            assert_eq!(c.viser.approach, None);
        }
        #[cfg(feature = "headless")]
        assert_eq!((c.headless.draws, c.viser.draws), (2, 8));
        #[cfg(feature = "headless")]
        assert_eq!((c.headless.alpha_coarse, c.viser.alpha_coarse), (0.7, 0.5));
        #[cfg(feature = "headless")]
        assert_eq!(
            (c.headless.visual_score, c.viser.visual_score),
            (
                tograsp_core::pipeline::VisualScore::Held,
                tograsp_core::pipeline::VisualScore::Nearest
            )
        );
        #[cfg(feature = "headless")]
        assert_eq!(
            (c.headless.depth_search_mm, c.viser.depth_search_mm),
            (10.0, 20.0)
        );
        #[cfg(feature = "headless")]
        assert_eq!(
            (c.headless.generator, c.viser.generator),
            (
                tograsp_core::pipeline::Generator::Vae,
                tograsp_core::pipeline::Generator::Ien
            )
        );
        assert_eq!(
            BridgeConfig::from_toml("", Path::new("x")).expect("empty"),
            BridgeConfig::default()
        );
    }

    #[test]
    fn unknown_keys_and_bad_values_are_errors() {
        for bad in [
            "[http]\nbindd = \"x\"",
            "[camera]\ndistro = \"foxy\"",
            "[http]\nbind = \"nowhere\"",
            "[robot]\nbase = \"panda_link0\"",
            "[robot]\ncamera_position = [0.1, 0.2]",
            "[[[",
        ] {
            assert!(
                matches!(
                    BridgeConfig::from_toml(bad, Path::new("b.toml")),
                    Err(ConfigError::Syntax { .. })
                ),
                "{bad}"
            );
        }
    }
}
