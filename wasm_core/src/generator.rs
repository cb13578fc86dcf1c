//! Which network proposes a detection's coarse candidates: the paper's implicit estimation
//! network or Baseline1's conditional VAE. Plain data, so that every build can name the choice
//! (the bridge's viewer and its fuzz targets build without the networks); `pipeline` acts on it.

/// The default of the most rounds of candidates a detection draws while fewer than `top_k`
/// grasps pass (`pipeline::DetectOptions::draws`): a view on which the first `candidates`
/// proposals give too few gets up to seven more rounds (2,048 candidates at the default 256).
pub const DRAWS: usize = 8;

/// The most rounds of candidates a detection draws, whatever it is asked (plain data, like the
/// generator, so that every build can check a request's or a panel's value).
pub const MAX_DRAWS: usize = 16;

/// Which network proposes the coarse candidates.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Generator {
    /// The implicit estimation network, the paper's method (latents uniform in `[0, 1)`).
    #[default]
    Ien,
    /// Baseline1's conditional VAE (latents standard normal): on the dataset's views its
    /// proposals score a lower ESM than the IEN's (`docs/results.md`, Tables II–IV).
    Vae,
}

impl Generator {
    /// Every generator, in the order the apps list them.
    pub const ALL: [Generator; 2] = [Generator::Ien, Generator::Vae];

    /// Its name in requests and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Generator::Ien => "ien",
            Generator::Vae => "vae",
        }
    }
}

impl std::fmt::Display for Generator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A generator name that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown generator {0:?} (ien or vae)")]
pub struct UnknownGenerator(pub String);

impl std::str::FromStr for Generator {
    type Err = UnknownGenerator;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim().to_ascii_lowercase();
        Generator::ALL
            .into_iter()
            .find(|g| g.name() == name)
            .ok_or_else(|| UnknownGenerator(s.to_string()))
    }
}
