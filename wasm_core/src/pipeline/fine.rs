//! The paper's fine ranking: `S_F = α₁·S_C + α₂·S_V` ([`FineRanking`]), and what `S_V` is made
//! of: the task's hottest heatmap points ([`hot_points`]), the paper's distance score
//! ([`visual_scores`]) and the heat held between the pads ([`held_heat`]).

use crate::checks::Fit;
use crate::visual_score::VisualScore;

use crate::grasp::{panda, Task};
use crate::nets::affordance::TASKS;
use crate::preprocess::statistical_outlier_removal;
use nalgebra::{Isometry3, Point3};

/// The paper's fine ranking: `S_F = alpha_coarse·S_C + alpha_visual·S_V`, with the paper's `S_V`
/// or the heat held ([`VisualScore`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FineRanking {
    /// Weight of the evaluator's score `S_C` (α₁).
    pub alpha_coarse: f32,
    /// Weight of the vision-guided score `S_V` (α₂).
    pub alpha_visual: f32,
    /// Hottest heatmap points that stand for the task's region (the paper: 100).
    pub top_points: usize,
    /// `S_V = exp(−d / falloff)` for the distance `d` (metres) from a grasp's middle control point
    /// to the nearest of those points: 1 on the region, 0.37 at `falloff` from it.
    pub falloff: f32,
    /// The coarse candidates the paper re-ranks are the successful ones: grasps the evaluator
    /// scores below this `S_C` are dropped before the fine ranking (0 keeps every candidate).
    pub min_coarse: f32,
    /// What `S_V` measures: the paper's distance to the hottest points, or the heat held.
    pub visual: VisualScore,
}

/// The hottest heatmap points the fine ranking takes for the task's region by default (the
/// paper's 100).
pub const TOP_POINTS: usize = 100;

impl Default for FineRanking {
    fn default() -> Self {
        Self {
            alpha_coarse: 0.5,
            alpha_visual: 0.5,
            top_points: TOP_POINTS,
            falloff: 0.02,
            min_coarse: 0.5,
            visual: VisualScore::Nearest,
        }
    }
}

/// Why a [`FineRanking`] cannot rank.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FineRankingError {
    /// A weight is negative, NaN or infinite.
    #[error("alpha_coarse and alpha_visual must be finite and ≥ 0, not {0:?}")]
    Alphas([f32; 2]),
    /// `min_coarse` is outside [0, 1].
    #[error("min_coarse must be in [0, 1], not {0}")]
    MinCoarse(f32),
    /// `falloff` is not a positive length.
    #[error("falloff must be finite and > 0 m, not {0}")]
    Falloff(f32),
}

impl FineRanking {
    /// Check the weights, the threshold and the falloff (in that order), for every caller that
    /// takes a ranking from a user: the API's requests and the commands' options.
    pub fn check(&self) -> Result<(), FineRankingError> {
        let alphas = [self.alpha_coarse, self.alpha_visual];
        if alphas.iter().any(|a| !a.is_finite() || *a < 0.0) {
            return Err(FineRankingError::Alphas(alphas));
        }
        if !(0.0..=1.0).contains(&self.min_coarse) {
            return Err(FineRankingError::MinCoarse(self.min_coarse));
        }
        if !(self.falloff.is_finite() && self.falloff > 0.0) {
            return Err(FineRankingError::Falloff(self.falloff));
        }
        Ok(())
    }
}

/// Column `task` of a row-major `points × 7` heatmap.
pub fn heat_column(heat: &[f32], task: Task) -> Vec<f32> {
    heat.chunks_exact(TASKS).map(|r| r[task.index()]).collect()
}

/// The points standing for the task's region: the `top` hottest points of `column`, less
/// statistical outliers among them (the paper's "outliers are filtered").
pub fn hot_points(centred: &[[f32; 3]], column: &[f32], top: usize) -> Vec<[f32; 3]> {
    let n = column.len().min(centred.len());
    let pts: Vec<[f32; 3]> = hottest(&column[..n], top)
        .iter()
        .map(|&i| centred[i])
        .collect();
    if pts.len() < 10 {
        return pts;
    }
    let keep = statistical_outlier_removal(&pts, 8, 2.0);
    keep.iter().map(|&i| pts[i]).collect()
}

/// The indices of the `top` hottest entries of `column`, hottest first.
pub fn hottest(column: &[f32], top: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..column.len()).collect();
    order.sort_by(|&a, &b| column[b].total_cmp(&column[a]));
    order.truncate(top);
    order
}

/// `S_V` of each pose: `exp(−d / falloff)`, `d` the distance from its middle control point to the
/// nearest of `hot` (0 for all when `hot` is empty).
pub fn visual_scores(hot: &[[f32; 3]], poses: &[Isometry3<f32>], falloff: f32) -> Vec<f32> {
    poses
        .iter()
        .map(|g| {
            let m = g * Point3::from(panda::MIDDLE_POINT);
            let d = hot
                .iter()
                .map(|h| (Point3::from(*h) - m).norm())
                .fold(f32::INFINITY, f32::min);
            if d.is_finite() {
                (-d / falloff.max(1e-6)).exp()
            } else {
                0.0
            }
        })
        .collect()
}

/// `S_V` of each pose as [`VisualScore::Held`] measures it: the mean of `column` (one heat per
/// point of `cloud`, same frame as `poses`) over the points between its pads at the opening
/// `fits` gives (the full opening where it gives none). A pose that holds none of `cloud`'s points
/// (the checks look at the denser input) scores the heat of the point nearest its middle point.
/// 0 for all when `cloud` is empty.
pub fn held_heat(
    cloud: &[[f32; 3]],
    column: &[f32],
    poses: &[Isometry3<f32>],
    fits: &[Fit],
) -> Vec<f32> {
    let m = panda::MIDDLE_POINT;
    poses
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let width = match fits.get(i) {
                Some(Fit::Kept { width }) => *width,
                _ => panda::MAX_WIDTH,
            };
            // One pass: the heat held, and the heat of the point nearest the middle point.
            let (held, sum, nearest) = crate::checks::in_frame(cloud, g).zip(column).fold(
                (0usize, 0.0f32, (f32::INFINITY, 0.0f32)),
                |(k, s, near), (q, &h)| {
                    let d = (0..3).map(|j| (q[j] - m[j]).powi(2)).sum::<f32>();
                    let near = if d < near.0 { (d, h) } else { near };
                    if panda::in_closing_region(&q, width) {
                        (k + 1, s + h, near)
                    } else {
                        (k, s, near)
                    }
                },
            );
            if held > 0 {
                sum / held as f32
            } else {
                nearest.1
            }
        })
        .collect()
}
