//! The bridge's Zenoh session: peer or client mode, explicit listen and connect endpoints,
//! multicast scouting off unless asked for (DESIGN.md §5), and which ROS 2 distribution's keys to
//! speak.

use serde::Deserialize;

/// Which ROS 2 distribution's rmw_zenoh keys to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distro {
    /// Jazzy and later: the RIHS01 type hash in the key.
    #[default]
    Jazzy,
    /// Humble: `TypeHashNotSupported`.
    Humble,
}

impl Distro {
    /// The key's hash field for a type whose Jazzy hash is `rihs01`.
    pub fn hash(self, rihs01: &'static str) -> &'static str {
        match self {
            Distro::Jazzy => rihs01,
            Distro::Humble => crate::ros2::rmw::HUMBLE_HASH,
        }
    }
}

/// How to open the session.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SessionConfig {
    /// `peer` (the default: no router needed) or `client` (through a zenohd router).
    pub mode: String,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Multicast scouting (off by default: explicit endpoints are predictable and quiet).
    pub multicast_scouting: bool,
    /// A Zenoh configuration file (JSON5) loaded first, for TLS, access control and
    /// authentication settings; the fields above override it.
    pub file: Option<std::path::PathBuf>,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            mode: "peer".into(),
            listen: Vec::new(),
            connect: Vec::new(),
            multicast_scouting: false,
            file: None,
        }
    }
}

/// Why a session could not open.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// A setting Zenoh refused.
    #[error("zenoh configuration {key}: {message}")]
    Config {
        /// The setting.
        key: String,
        /// Zenoh's message.
        message: String,
    },
    /// Zenoh failed to open the session.
    #[error("zenoh session: {0}")]
    Open(String),
}

impl SessionConfig {
    /// A peer that listens on `listen` and connects to `connect`.
    pub fn peer(listen: &[String], connect: &[String]) -> Self {
        Self {
            listen: listen.to_vec(),
            connect: connect.to_vec(),
            ..Self::default()
        }
    }

    /// The Zenoh configuration.
    pub fn zenoh(&self) -> Result<zenoh::Config, SessionError> {
        let mut c = match &self.file {
            Some(f) => zenoh::Config::from_file(f).map_err(|e| SessionError::Config {
                key: f.display().to_string(),
                message: e.to_string(),
            })?,
            None => zenoh::Config::default(),
        };
        let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        let set = |c: &mut zenoh::Config, k: &str, v: String| {
            c.insert_json5(k, &v).map_err(|e| SessionError::Config {
                key: k.to_string(),
                message: e.to_string(),
            })
        };
        if !matches!(self.mode.as_str(), "peer" | "client") {
            return Err(SessionError::Config {
                key: "mode".into(),
                message: format!("{:?} is neither peer nor client", self.mode),
            });
        }
        set(&mut c, "mode", format!("{:?}", self.mode))?;
        set(
            &mut c,
            "scouting/multicast/enabled",
            self.multicast_scouting.to_string(),
        )?;
        set(&mut c, "listen/endpoints", json(&self.listen))?;
        set(&mut c, "connect/endpoints", json(&self.connect))?;
        Ok(c)
    }

    /// Open the session.
    pub fn open(&self) -> Result<zenoh::Session, SessionError> {
        use zenoh::Wait;
        zenoh::open(self.zenoh()?)
            .wait()
            .map_err(|e| SessionError::Open(e.to_string()))
    }
}

/// A `tcp/127.0.0.1:<port>` endpoint on a port that was free a moment ago (bound, then released
/// for Zenoh to listen on), for one-machine setups and tests.
pub fn free_local_endpoint() -> std::io::Result<String> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// An rmw_zenoh publisher gid for `session`'s entity number `entity`: the session's Zenoh id with
/// the entity in the last byte, so each publisher of one bridge has its own.
pub fn publisher_gid(session: &zenoh::Session, entity: u8) -> [u8; 16] {
    let mut gid = [0u8; 16];
    let z = session.zid().to_le_bytes();
    let n = z.len().min(16);
    gid[..n].copy_from_slice(&z[..n]);
    gid[15] ^= entity;
    gid
}
