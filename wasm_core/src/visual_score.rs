//! What the fine ranking's vision-guided score `S_V` measures of a grasp: the paper's distance
//! from the gripper's middle point to the task's hottest points, or the heat held between the
//! pads. Plain data, as [`crate::generator`] is, so that every build can name the choice (the
//! bridge's viewer and its fuzz targets build without the networks); `pipeline` acts on it.

/// What the fine ranking's vision-guided score `S_V` measures of a grasp.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VisualScore {
    /// The paper's: `exp(−d / falloff)` for the distance `d` from the gripper's middle control
    /// point to the nearest of the task's `top_points` hottest points (`pipeline::visual_scores`).
    #[default]
    Nearest,
    /// The mean heat of the heatmap's points between the pads at the grasp's opening
    /// (`pipeline::held_heat`; `top_points` and `falloff` do not apply). A grasp around a part wider
    /// than a few millimetres has its middle point inside the part, a radius from every
    /// surface point, so `Nearest` favours pinches of thin parts; the heat held does not, and
    /// it reads the whole heatmap, not its hottest 5%. Not in the paper: `docs/results.md`
    /// measures both.
    Held,
}

impl VisualScore {
    /// Both, the paper's first.
    pub const ALL: [VisualScore; 2] = [VisualScore::Nearest, VisualScore::Held];

    /// Its name in requests and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            VisualScore::Nearest => "nearest",
            VisualScore::Held => "held",
        }
    }
}

/// A vision-score name that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown visual score {0:?} (nearest or held)")]
pub struct UnknownVisualScore(pub String);

impl std::str::FromStr for VisualScore {
    type Err = UnknownVisualScore;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let name = s.trim().to_ascii_lowercase();
        VisualScore::ALL
            .into_iter()
            .find(|v| v.name() == name)
            .ok_or_else(|| UnknownVisualScore(s.to_string()))
    }
}
