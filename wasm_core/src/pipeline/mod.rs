//! The detection pipeline: a cloud and a task in, ranked 6-DoF grasps out, the same code natively
//! and in the browser.
//!
//! clean (finite points only, by construction of [`PointCloud`]) → farthest point sampling to the
//! network's size → centre on the mean → the implicit estimation network (or, by
//! [`DetectOptions::generator`], Baseline1's conditional VAE) proposes `candidates`
//! coarse grasps for the task, on [`DetectOptions::rolls`] copies of the cloud turned about the
//! camera's axis → each candidate the geometric checks would drop slides along its approach axis
//! to the nearest depth they keep, within [`DetectOptions::depth_search`] ([`settle_depth`]),
//! the checks made on the whole input on a 3 mm voxel grid ([`Prepared::dense`]) → the grasp
//! evaluation network scores those they keep (`S_C`) → the visual
//! affordance network paints the heatmap and each grasp gets `S_V` from how close its middle
//! control point is to the task's hottest points → ranked by `S_F = α₁·S_C + α₂·S_V` (the paper's
//! fine ranking; by `S_C` alone, the paper's Baseline2, without an affordance network or with
//! [`DetectOptions::fine`] off) → the best that close on the cloud without the hand or fingers in
//! it ([`rank_checked`]) → finger opening measured from the points between the pads → poses back
//! in the input frame.
//!
//! [`models`] holds the networks' sizes and weights, [`fine`] the fine ranking and its `S_V`,
//! [`counts`] what the checks made of the candidates; all of them are re-exported here.

pub mod counts;
pub mod fine;
pub mod models;

pub use counts::CandidateCounts;
pub use fine::{
    heat_column, held_heat, hot_points, hottest, visual_scores, FineRanking, FineRankingError,
    TOP_POINTS,
};
pub use models::{ModelConfig, Models, Weights};

use crate::cloud::PointCloud;
use crate::grasp::{ApproachCone, Grasp, Task};
use crate::preprocess::roll::propose_rolled;
use crate::preprocess::{sample_exactly, voxel_downsample, Normalization};
use nalgebra::Isometry3;
use web_time::Instant;

/// The geometric checks and the depth search, where detection uses them ([`crate::checks`]).
pub use crate::checks::{
    advanced, collisions, depth_search_from_mm, fit, fit_among, fits, fits_among, held,
    settle_depth, settle_depths, settle_depths_among, DepthSearchError, Fit, ReachIndex,
    DEPTH_SEARCH, DEPTH_STEP, MAX_COLLISION_POINTS, MAX_DEPTH_SEARCH, MIN_HELD_POINTS,
};

pub use crate::generator::{Generator, UnknownGenerator};
pub use crate::visual_score::{UnknownVisualScore, VisualScore};

/// Why detection could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectError {
    /// The weights do not load into the configured networks.
    #[error("weights: {0}")]
    Weights(String),
    /// The cloud is too small to hold a grasp.
    #[error("the cloud has {0} points; at least 32 are needed")]
    TooFewPoints(usize),
    /// The task has no trained stream.
    #[error("task {0} is unknown to the loaded networks")]
    UnknownTask(Task),
    /// The generator asked for has no weights loaded.
    #[error("no weights are loaded for the {0} generator (cvae-lite.bpk for vae)")]
    NoGenerator(Generator),
}

/// What to detect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// The task.
    pub task: Task,
    /// The network that proposes the coarse candidates.
    pub generator: Generator,
    /// Coarse candidates the generator proposes.
    pub candidates: usize,
    /// Grasps returned (the best ones).
    pub top_k: usize,
    /// Seed of the latent samples.
    pub seed: u64,
    /// The fine ranking (`None`: rank by `S_C` alone, the paper's Baseline2).
    pub fine: Option<FineRanking>,
    /// Test-time camera roll: the IEN proposes on this many copies of the cloud turned about the
    /// camera's optical axis (`2πk/rolls`), `candidates / rolls` each, pooled in the input frame
    /// ([`crate::preprocess::roll`]). 1 proposes on the cloud as it is; the default, 2, on it and
    /// on it turned upside down: the paper's views show an upright object upright from some sides
    /// and upside down from the others, and a real camera's cloud may match either.
    pub rolls: usize,
    /// The depth search's reach (metres; 0: off, the generator's depths as they are): each
    /// proposal the geometric checks would drop is moved along its approach axis, up to this
    /// far either way, to the nearest depth at which they keep it ([`settle_depth`]). Default
    /// [`DEPTH_SEARCH`].
    pub depth_search: f32,
    /// The most rounds of `candidates` proposals [`detect`] draws: while fewer than `top_k`
    /// grasps pass the ranking, the generator proposes `candidates` more from fresh latents
    /// ([`draw_seed`]), until `top_k` pass or this many rounds are spent. 1: one round, the
    /// paper's fixed budget. Default [`DRAWS`]; at most [`MAX_DRAWS`] count.
    pub draws: usize,
    /// The approach directions the robot can reach (`None`: any): [`propose`] drops the
    /// candidates whose approach axis lies outside this cone (in the cloud's frame) before the
    /// depth search and the evaluator, and counts them in [`CandidateCounts::off_approach`];
    /// the draws go on while too few are left.
    pub approach: Option<ApproachCone>,
}

pub use crate::generator::{DRAWS, MAX_DRAWS};

/// The seed of draw `draw` (0-based) of a detection with `seed`: the seed itself for the first,
/// so one draw gives what the seed always gave, and a hash of both for the others (SplitMix64
/// seeds one step apart would give the same latents shifted by one).
pub fn draw_seed(seed: u64, draw: usize) -> u64 {
    if draw == 0 {
        return seed;
    }
    crate::rng::SplitMix64::new(seed ^ (draw as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

impl Default for DetectOptions {
    fn default() -> Self {
        Self {
            task: Task::Grasp,
            generator: Generator::Ien,
            candidates: 256,
            top_k: 10,
            seed: 0,
            fine: Some(FineRanking::default()),
            rolls: 2,
            depth_search: DEPTH_SEARCH,
            draws: DRAWS,
            approach: None,
        }
    }
}

/// Milliseconds spent in each stage of one detection.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StageTimings {
    /// Farthest point sampling and centring.
    pub fps_ms: f64,
    /// The generator (the implicit estimation network, or the VAE when it proposes).
    pub ien_ms: f64,
    /// The grasp evaluator.
    pub evaluator_ms: f64,
    /// The visual affordance network.
    pub affordance_ms: f64,
    /// Filtering, fine scores and sorting.
    pub ranking_ms: f64,
}

impl StageTimings {
    /// All stages together.
    pub fn total_ms(&self) -> f64 {
        self.fps_ms + self.ien_ms + self.evaluator_ms + self.affordance_ms + self.ranking_ms
    }
}

/// One returned grasp's scores.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ScoreParts {
    /// The evaluator's `S_C`.
    pub coarse: f32,
    /// The vision-guided `S_V` (none without fine ranking).
    pub visual: Option<f32>,
}

/// Ranked grasps and what was done to the cloud.
#[derive(Debug, Clone)]
pub struct Detection {
    /// Best first, in the input cloud's frame; `score` is `S_F` (or `S_C` without fine ranking).
    pub grasps: Vec<Grasp>,
    /// Per returned grasp, its score parts.
    pub parts: Vec<ScoreParts>,
    /// The centring applied before the networks.
    pub normalization: Normalization,
    /// The networks' input points (farthest-point samples), in the input frame.
    pub sampled: Vec<[f32; 3]>,
    /// Row-major `points × 7` heatmap over the first points of `sampled` (tasks in [`Task::ALL`]
    /// order), when an affordance network is loaded.
    pub heat: Option<Vec<f32>>,
    /// Time per stage.
    pub timings: StageTimings,
    /// What the geometric checks made of the coarse candidates.
    pub candidates: CandidateCounts,
}

/// Coarse candidates (centred frame) with what the geometric checks ([`fit`]) made of each: what
/// [`propose`] returns and [`coarse_scores`] takes, so that the checks the depth search ends with
/// are the ones the evaluator and the ranking go by. [`propose`] checks them on
/// [`Prepared::dense`], the whole input on a 3 mm grid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Proposals {
    /// The candidates' poses.
    pub poses: Vec<Isometry3<f32>>,
    /// Per pose, [`fit`] of it on the cloud it was checked on.
    pub fits: Vec<Fit>,
    /// Candidates proposed and dropped before the checks for their approach direction
    /// ([`DetectOptions::approach`]); they are not among `poses`.
    pub off_approach: usize,
}

impl Proposals {
    /// `poses` as they are, each checked with [`fit`] on `cloud` (no depth search): any
    /// generator's candidates, or hand-made ones.
    pub fn checked(cloud: &[[f32; 3]], poses: Vec<Isometry3<f32>>) -> Self {
        let fits = fits(cloud, &poses);
        Self {
            poses,
            fits,
            off_approach: 0,
        }
    }

    /// `poses` settled to a depth the checks keep within `reach` ([`settle_depths`]), with the
    /// checks' verdicts.
    pub fn settled(cloud: &[[f32; 3]], poses: Vec<Isometry3<f32>>, reach: f32) -> Self {
        Self::settled_among(cloud, &[], poses, reach)
    }

    /// [`Proposals::settled`] on `object` among `obstacles` ([`settle_depths_among`]).
    pub fn settled_among(
        object: &[[f32; 3]],
        obstacles: &[[f32; 3]],
        mut poses: Vec<Isometry3<f32>>,
        reach: f32,
    ) -> Self {
        let fits = settle_depths_among(object, obstacles, &mut poses, reach);
        Self {
            poses,
            fits,
            off_approach: 0,
        }
    }

    /// Append `more` (another draw's candidates).
    pub fn extend(&mut self, more: Proposals) {
        self.poses.extend(more.poses);
        self.fits.extend(more.fits);
        self.off_approach += more.off_approach;
    }

    /// What the approach cone and the checks made of the candidates, counted from
    /// [`Proposals::off_approach`] and [`Proposals::fits`].
    pub fn counts(&self) -> CandidateCounts {
        let mut c = CandidateCounts::of(&self.fits);
        c.proposed += self.off_approach;
        c.off_approach = self.off_approach;
        c
    }
}

/// Rank candidate `poses` (centred frame) by `scores`: drop those holding fewer than
/// [`MIN_HELD_POINTS`] of `centred` between the pads (a grasp that closes on nothing cannot hold
/// the object, whatever its score) and those whose hand or fingers would sit in the object (more
/// than [`MAX_COLLISION_POINTS`] points inside), then [`rank_checked`] the rest. Each grasp comes
/// with its index into `poses`.
pub fn rank(
    centred: &[[f32; 3]],
    dense: &[[f32; 3]],
    poses: &[Isometry3<f32>],
    scores: &[f32],
    norm: &Normalization,
    opts: &DetectOptions,
) -> Vec<(usize, Grasp)> {
    let passed: Vec<usize> = (0..poses.len().min(scores.len()))
        .filter(|&i| fit(centred, &poses[i]).is_kept())
        .collect();
    rank_checked(dense, &[], poses, scores, &passed, norm, opts)
}

/// Rank the candidates `passed` (indices into `poses` and `scores`, poses in the centred frame)
/// that have already passed [`fit`] on some cloud: keep the best `opts.top_k` that pass the same
/// checks on `dense` (the finer cloud, [`Prepared::dense`]: checked for the best only, in score
/// order; [`propose`]'s candidates were checked on it already, so none of theirs is dropped
/// here), set each opening from the points of `dense` held, and move them back to the input frame
/// with `norm`. Each grasp comes with its index into `poses`.
pub fn rank_checked(
    dense: &[[f32; 3]],
    obstacles: &[[f32; 3]],
    poses: &[Isometry3<f32>],
    scores: &[f32],
    passed: &[usize],
    norm: &Normalization,
    opts: &DetectOptions,
) -> Vec<(usize, Grasp)> {
    let mut ranked: Vec<(f32, usize)> = passed
        .iter()
        .filter(|&&i| i < poses.len())
        .filter_map(|&i| scores.get(i).map(|&s| (s, i)))
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    ranked
        .iter()
        .filter_map(|&(score, i)| match fit_among(dense, obstacles, &poses[i]) {
            Fit::Kept { width } => Some((
                i,
                Grasp {
                    pose: norm.invert_pose(&poses[i]),
                    width,
                    score,
                    task: opts.task,
                },
            )),
            Fit::Empty | Fit::Colliding => None,
        })
        .take(opts.top_k)
        .collect()
}

/// Milliseconds since `t`, as every stage's timing is given.
pub(crate) fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A cloud prepared for the networks.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Farthest-point samples of the input, in the input frame: as many as the largest network
    /// takes; each network uses a prefix (an FPS prefix is itself an FPS sample).
    pub sampled: Vec<[f32; 3]>,
    /// The same points centred.
    pub centred: Vec<[f32; 3]>,
    /// The centring (fitted on the IEN's points).
    pub normalization: Normalization,
    /// Points the IEN and the evaluator take (a prefix of `centred`).
    pub ien_points: usize,
    /// The whole input on a [`COLLISION_VOXEL`] grid, centred: what the geometric checks and the
    /// depth search see, finer than the networks' samples (a finger can pass between those, and a
    /// depth that clears them can put a finger in a thin wall).
    pub dense: Vec<[f32; 3]>,
    /// The obstacles around the object on the same grid, centred: the rest of the scene it was
    /// isolated from (a table top, a wall), which the gripper must clear and may not hold
    /// ([`fit_among`]). Empty when the input is the object alone.
    pub obstacles: Vec<[f32; 3]>,
}

/// Edge (metres) of the voxel grid of [`Prepared::dense`]: one point per 3 mm cube, so that
/// [`MAX_COLLISION_POINTS`] means the same on a dense capture and on a sparse one.
pub const COLLISION_VOXEL: f32 = 0.003;

impl Prepared {
    /// Sample and centre `cloud` for `config`.
    pub fn new(config: &ModelConfig, cloud: &PointCloud) -> Self {
        Self::among(config, cloud, &[])
    }

    /// Sample and centre `cloud`, the object, for `config`, and put `obstacles` (same frame) on
    /// the checks' grid in the same centred frame ([`Prepared::obstacles`]).
    pub fn among(config: &ModelConfig, cloud: &PointCloud, obstacles: &[[f32; 3]]) -> Self {
        let n = config.ien.points.max(config.affordance.points);
        let idx = sample_exactly(&cloud.points, n);
        let sampled: Vec<[f32; 3]> = idx.iter().map(|&i| cloud.points[i]).collect();
        let ien_points = config.ien.points.min(sampled.len());
        let normalization = Normalization::centre_only(&sampled[..ien_points]);
        let centred = normalization.apply_all(&sampled);
        let on_grid = |points: &[[f32; 3]]| {
            let voxels: Vec<[f32; 3]> = voxel_downsample(points, COLLISION_VOXEL)
                .into_iter()
                .map(|i| points[i])
                .collect();
            normalization.apply_all(&voxels)
        };
        Self {
            sampled,
            centred,
            normalization,
            ien_points,
            dense: on_grid(&cloud.points),
            obstacles: on_grid(obstacles),
        }
    }

    /// The IEN's and the evaluator's input.
    pub fn ien_cloud(&self) -> &[[f32; 3]] {
        &self.centred[..self.ien_points]
    }

    /// `poses` (centred frame, from any generator) settled within `reach` and checked as
    /// detection settles and checks its own candidates: on [`Prepared::dense`] among
    /// [`Prepared::obstacles`] ([`Proposals::settled_among`]).
    pub fn settle(&self, poses: Vec<Isometry3<f32>>, reach: f32) -> Proposals {
        Proposals::settled_among(&self.dense, &self.obstacles, poses, reach)
    }
}

/// The affordance network's input: the first of the prepared cloud's farthest-point samples
/// (centred frame).
fn heat_cloud<'a>(models: &Models, prepared: &'a Prepared) -> &'a [[f32; 3]] {
    &prepared.centred[..heat_points(models, prepared).len()]
}

/// The points a view's heatmap ([`view_heat`]) has one row for, in the input frame: for a
/// heatmap from elsewhere (a ground truth, say) to rank with [`rank_scored`].
pub fn heat_points<'a>(models: &Models, prepared: &'a Prepared) -> &'a [[f32; 3]] {
    let n = models.config.affordance.points.min(prepared.sampled.len());
    &prepared.sampled[..n]
}

/// The view's heatmap (row-major `points × 7` over the affordance network's prefix of the
/// prepared samples), `None` without an affordance network. One per view: every task and every
/// ranking of the view's candidates shares it.
pub async fn view_heat(models: &Models, prepared: &Prepared) -> Option<Vec<f32>> {
    let net = models.affordance.as_ref()?;
    net.heat(
        &models.config.affordance,
        &[heat_cloud(models, prepared).to_vec()],
        &models.device,
    )
    .await
    .into_iter()
    .next()
}

/// The evaluator's `S_C` of a detection's coarse candidates ([`coarse_scores`] of a
/// [`Proposals`], which keeps the checks' verdicts that go with them).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoarseScores {
    /// Per candidate, its `S_C`; 0 for the ones the geometric checks drop, which the evaluator
    /// does not score and the ranking never keeps. Empty when the network's output could not
    /// be read.
    pub scores: Vec<f32>,
}

impl CoarseScores {
    /// Whether every one of `proposals` has its score (the network's output was read).
    pub fn is_complete_for(&self, proposals: &Proposals) -> bool {
        self.scores.len() == proposals.poses.len()
    }

    /// Append `more` (another draw's candidates' scores, in step with [`Proposals::extend`]).
    pub fn extend(&mut self, more: CoarseScores) {
        self.scores.extend(more.scores);
    }
}

/// The evaluator's `S_C` of each of `proposals` (centred frame) on a prepared cloud. Only the
/// poses that passed the geometric checks ([`Proposals::fits`]: [`fit`] on the whole input on a
/// 3 mm grid, for [`propose`]'s) are scored: a grasp that closes on nothing or collides is dropped
/// whatever its score, and on real captures that is often more than half the candidates.
pub async fn coarse_scores(
    models: &Models,
    prepared: &Prepared,
    proposals: &Proposals,
) -> CoarseScores {
    let fits = &proposals.fits;
    let checked: Vec<Isometry3<f32>> = proposals
        .poses
        .iter()
        .zip(fits)
        .filter(|(_, f)| f.is_kept())
        .map(|(p, _)| *p)
        .collect();
    let scored = models
        .evaluator
        .score(
            &models.config.evaluator,
            prepared.ien_cloud(),
            &checked,
            &models.device,
        )
        .await;
    if scored.len() != checked.len() {
        return CoarseScores::default();
    }
    let mut next = scored.into_iter();
    let scores = fits
        .iter()
        .map(|f| if f.is_kept() { next.next() } else { None }.unwrap_or(0.0))
        .collect();
    CoarseScores { scores }
}

/// Score, re-rank and keep the best of candidate `proposals` (centred frame) on a prepared
/// cloud: the evaluator's `S_C`, and with an affordance network and `opts.fine`, the heatmap's
/// `S_V` and `S_F`. Any generator's poses can be ranked this way (the evaluation ranks the
/// baselines' too). `timings.fps_ms` and `timings.ien_ms` are left at 0.
pub async fn rank_proposals(
    models: &Models,
    prepared: &Prepared,
    proposals: &Proposals,
    opts: &DetectOptions,
) -> Detection {
    let t = Instant::now();
    let coarse = coarse_scores(models, prepared, proposals).await;
    let evaluator_ms = ms_since(t);
    let t = Instant::now();
    let heat = view_heat(models, prepared).await;
    let affordance_ms = ms_since(t);
    let mut d = rank_scored(models, prepared, proposals, &coarse, heat, opts);
    d.timings.evaluator_ms = evaluator_ms;
    d.timings.affordance_ms = affordance_ms;
    d
}

/// [`rank_proposals`] from scores already computed: `coarse` is [`coarse_scores`] of
/// `proposals`, `heat` the view's [`view_heat`] (or any heatmap with a row per [`heat_points`]).
/// Ranking the same candidates several ways (the baselines' `S_C` and ours `S_F`) runs the
/// networks once. The ranking keeps only the candidates [`Proposals::fits`] says the checks
/// kept, and does not check them again on the IEN's cloud. Only `timings.ranking_ms` is set.
pub fn rank_scored(
    models: &Models,
    prepared: &Prepared,
    proposals: &Proposals,
    coarse: &CoarseScores,
    heat: Option<Vec<f32>>,
    opts: &DetectOptions,
) -> Detection {
    let t = Instant::now();
    let mut counts = proposals.counts();
    let (poses, fits) = (&proposals.poses[..], &proposals.fits[..]);
    let coarse = &coarse.scores[..];
    let heat_cloud = heat_cloud(models, prepared);
    let visual = match (&heat, opts.fine) {
        (Some(h), Some(f)) => {
            let column = heat_column(h, opts.task);
            Some(match f.visual {
                VisualScore::Nearest => {
                    let hot = hot_points(heat_cloud, &column, f.top_points);
                    visual_scores(&hot, poses, f.falloff)
                }
                VisualScore::Held => held_heat(heat_cloud, &column, poses, fits),
            })
        }
        _ => None,
    };
    let fine: Vec<f32> = match (&visual, opts.fine) {
        (Some(v), Some(f)) => coarse
            .iter()
            .zip(v)
            .map(|(c, v)| f.alpha_coarse * c + f.alpha_visual * v)
            .collect(),
        _ => coarse.to_vec(),
    };
    // The ranking takes the candidates that passed the geometric checks and have a score (all
    // of those unless a read failed); the fine ranking, the successful ones among them only.
    let passed: Vec<usize> = (0..poses.len().min(coarse.len()).min(fits.len()))
        .filter(|&i| fits[i].is_kept())
        .collect();
    let passed_checks = passed.len();
    let eligible: Vec<usize> = match opts.fine {
        Some(f) if visual.is_some() => passed
            .into_iter()
            .filter(|&i| coarse[i] >= f.min_coarse)
            .collect(),
        _ => passed,
    };
    counts.below_threshold = passed_checks - eligible.len();
    let ranked = rank_checked(
        &prepared.dense,
        &prepared.obstacles,
        poses,
        &fine,
        &eligible,
        &prepared.normalization,
        opts,
    );
    let parts = ranked
        .iter()
        .map(|(i, _)| ScoreParts {
            coarse: coarse[*i],
            visual: visual.as_ref().map(|v| v[*i]),
        })
        .collect();
    let timings = StageTimings {
        ranking_ms: ms_since(t),
        ..StageTimings::default()
    };
    Detection {
        grasps: ranked.into_iter().map(|(_, g)| g).collect(),
        parts,
        normalization: prepared.normalization,
        sampled: prepared.sampled[..heat_cloud.len().max(prepared.ien_points)].to_vec(),
        heat,
        timings,
        candidates: counts,
    }
}

/// Propose `opts.candidates` coarse grasps with `opts.generator` on a prepared cloud (centred
/// frame), over `opts.rolls` rolled copies of it, each settled to a depth the checks keep within
/// `opts.depth_search` ([`settle_depths`]), with the checks' verdicts. The generator sees the
/// IEN's samples; the checks see [`Prepared::dense`], so that a grasp the ranking's final check
/// would drop is settled to a depth that passes it. An error when that generator has no weights.
pub async fn propose(
    models: &Models,
    prepared: &Prepared,
    opts: &DetectOptions,
) -> Result<Proposals, DetectError> {
    let cvae = match opts.generator {
        Generator::Ien => None,
        Generator::Vae => Some(
            models
                .cvae
                .as_ref()
                .ok_or(DetectError::NoGenerator(Generator::Vae))?,
        ),
    };
    let poses = propose_rolled(
        prepared.ien_cloud(),
        opts.candidates,
        opts.rolls,
        |c, n| async move {
            let clouds = [c];
            let proposed = match cvae {
                Some(net) => {
                    net.propose(
                        &models.config.cvae,
                        &clouds,
                        n,
                        opts.task,
                        opts.seed,
                        &models.device,
                    )
                    .await
                }
                None => {
                    models
                        .ien
                        .propose(
                            &models.config.ien,
                            &clouds,
                            n,
                            opts.task,
                            opts.seed,
                            &models.device,
                        )
                        .await
                }
            };
            proposed.into_iter().next().unwrap_or_default()
        },
    )
    .await;
    let proposed = poses.len();
    let poses: Vec<Isometry3<f32>> = match opts.approach {
        Some(cone) => poses.into_iter().filter(|p| cone.admits(p)).collect(),
        None => poses,
    };
    let off_approach = proposed - poses.len();
    Ok(Proposals {
        off_approach,
        ..prepared.settle(poses, opts.depth_search)
    })
}

/// Draw `draw` of a detection ([`draw_seed`]): its proposals and their `S_C`, the time taken
/// added to `timings`.
async fn draw_scored(
    models: &Models,
    prepared: &Prepared,
    opts: &DetectOptions,
    draw: usize,
    timings: &mut StageTimings,
) -> Result<(Proposals, CoarseScores), DetectError> {
    let t = Instant::now();
    let seeded = DetectOptions {
        seed: draw_seed(opts.seed, draw),
        ..*opts
    };
    let proposals = propose(models, prepared, &seeded).await?;
    timings.ien_ms += ms_since(t);
    let t = Instant::now();
    let scored = coarse_scores(models, prepared, &proposals).await;
    timings.evaluator_ms += ms_since(t);
    Ok((proposals, scored))
}

/// Detect grasps for `opts.task` on `cloud` (every network read awaited: see [`crate::nets::read`]):
/// propose, score and rank `opts.candidates`, and while fewer than `opts.top_k` grasps pass,
/// draw `opts.candidates` more, up to `opts.draws` rounds ([`DetectOptions::draws`]). Every
/// round's candidates are ranked together, and [`Detection::candidates`] counts them all; the
/// heatmap, one per view, is painted once.
pub async fn detect(
    models: &Models,
    cloud: &PointCloud,
    opts: &DetectOptions,
) -> Result<Detection, DetectError> {
    detect_among(models, cloud, &[], opts).await
}

/// [`detect`] on `cloud`, one object, among `obstacles` (same frame): the rest of the scene it
/// was isolated from ([`crate::preprocess::isolate`](mod@crate::preprocess::isolate)). The networks see the object only; every
/// geometric check and the depth search also keep the gripper clear of the obstacles
/// ([`fit_among`]), so no grasp reaches through the table the object stands on.
pub async fn detect_among(
    models: &Models,
    cloud: &PointCloud,
    obstacles: &[[f32; 3]],
    opts: &DetectOptions,
) -> Result<Detection, DetectError> {
    if cloud.len() < 32 {
        return Err(DetectError::TooFewPoints(cloud.len()));
    }
    let t = Instant::now();
    let prepared = Prepared::among(&models.config, cloud, obstacles);
    let mut timings = StageTimings {
        fps_ms: ms_since(t),
        ..StageTimings::default()
    };
    let t = Instant::now();
    let heat = view_heat(models, &prepared).await;
    timings.affordance_ms = ms_since(t);
    let rank = |proposals: &Proposals, coarse: &CoarseScores, timings: &mut StageTimings| {
        let d = rank_scored(models, &prepared, proposals, coarse, heat.clone(), opts);
        timings.ranking_ms += d.timings.ranking_ms;
        d
    };
    let (mut proposals, mut coarse) = draw_scored(models, &prepared, opts, 0, &mut timings).await?;
    let mut d = rank(&proposals, &coarse, &mut timings);
    for draw in 1..opts.draws.min(MAX_DRAWS) {
        if d.grasps.len() >= opts.top_k || !coarse.is_complete_for(&proposals) {
            break;
        }
        let (more, scored) = draw_scored(models, &prepared, opts, draw, &mut timings).await?;
        // A draw whose scores could not be read adds nothing.
        if !scored.is_complete_for(&more) {
            break;
        }
        proposals.extend(more);
        coarse.extend(scored);
        d = rank(&proposals, &coarse, &mut timings);
    }
    d.timings = timings;
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::panda;
    use crate::nets::affordance::{AffordanceNet, TASKS};
    use crate::nets::block_on;
    use crate::nets::cvae::Cvae;
    use crate::nets::evaluator::Evaluator;
    use crate::nets::ien::Ien;
    use burn::module::Module;
    use burn::tensor::Device;

    fn bytes<M: Module>(m: M) -> Vec<u8> {
        m.into_record().into_bytes().unwrap().to_vec()
    }

    /// Fresh networks through the same byte path as shipped weights.
    fn untrained(device: &Device) -> Models {
        let config = ModelConfig::lite();
        let weights = Weights {
            ien: bytes(Ien::new(&config.ien, device)),
            evaluator: bytes(Evaluator::new(&config.evaluator, device)),
            affordance: Some(bytes(AffordanceNet::new(&config.affordance, device))),
            cvae: Some(bytes(Cvae::new(&config.cvae, device))),
        };
        Models::from_bytes(config, weights, device.clone()).unwrap()
    }

    #[test]
    fn candidate_counts_are_written_with_their_words() {
        let c = CandidateCounts {
            proposed: 256,
            off_approach: 0,
            empty: 104,
            colliding: 90,
            below_threshold: 0,
        };
        assert_eq!(
            serde_json::to_value(c).expect("json"),
            serde_json::json!({
                "proposed": 256,
                "off_approach": 0,
                "empty": 104,
                "colliding": 90,
                "kept": 62,
                "below_threshold": 0,
                "text": "256 candidates, 104 closed on nothing and 90 collided",
            })
        );
        // The fine ranking's threshold is named only where it left candidates out.
        let c = CandidateCounts {
            below_threshold: 12,
            ..c
        };
        assert_eq!(
            c.to_string(),
            "256 candidates, 104 closed on nothing and 90 collided; 12 scored below the S_C threshold"
        );
        // So is the approach cone, and what it dropped is not kept.
        let c = CandidateCounts {
            proposed: 356,
            off_approach: 100,
            ..c
        };
        assert_eq!(c.kept(), 62);
        assert_eq!(
            c.to_string(),
            "356 candidates, 100 approached from outside the cone, 104 closed on nothing and 90 \
             collided; 12 scored below the S_C threshold"
        );
    }

    #[test]
    fn rank_drops_empty_grasps_sorts_and_returns_to_the_input_frame() {
        use nalgebra::Isometry3;
        // A bar across the pads of a gripper at the origin: x ∈ [−0.015, 0.015] at z = 0.09.
        let centred: Vec<[f32; 3]> = (0..31)
            .map(|i| [-0.015 + 0.001 * i as f32, 0.0, 0.09])
            .collect();
        let poses = [
            Isometry3::identity(),                   // holds the bar
            Isometry3::translation(0.5, 0.0, 0.0),   // closes on nothing
            Isometry3::translation(0.0, 0.0, -0.01), // holds it, a little further back
            Isometry3::translation(0.0, 0.0, 0.03),  // pushed in: the bar sits in the palm
        ];
        let norm = Normalization {
            centre: [1.0, 2.0, 3.0],
            scale: 1.0,
        };
        let opts = DetectOptions {
            top_k: 5,
            task: Task::Pour,
            ..Default::default()
        };
        let scores = [0.4, 0.99, 0.7, 0.95];
        let g: Vec<Grasp> = rank(&centred, &centred, &poses, &scores, &norm, &opts)
            .into_iter()
            .map(|(_, g)| g)
            .collect();
        assert_eq!(
            g.len(),
            2,
            "the empty and the colliding grasps are dropped despite their scores"
        );
        assert_eq!(g[0].score, 0.7);
        assert_eq!(g[1].score, 0.4);
        assert!(
            (g[1].pose.translation.vector - nalgebra::Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-6
        );
        assert!((g[1].width - 0.04).abs() < 1e-3, "{}", g[1].width);
        assert!(g.iter().all(|x| x.task == Task::Pour));
        let top1 = rank(
            &centred,
            &centred,
            &poses,
            &scores,
            &norm,
            &DetectOptions { top_k: 1, ..opts },
        );
        assert_eq!(top1.len(), 1);
        // The finer cloud sees what the sparse one missed: a few points at the palm of the grasp
        // at the origin, clear of the one set back. That grasp goes; the next in line stays.
        let z = (0..600)
            .map(|k| k as f32 * 1e-4)
            .find(|&z| {
                panda::in_gripper_body(&[0.0, 0.0, z], 0.04)
                    && !panda::in_gripper_body(&[0.0, 0.0, z + 0.01], 0.04)
            })
            .expect("the palm's front face");
        let mut dense = centred.clone();
        dense.extend([[0.0, 0.0, z]; 3]);
        let g = rank(&centred, &dense, &poses, &scores, &norm, &opts);
        assert_eq!(g.len(), 1, "{g:?}");
        assert_eq!((g[0].0, g[0].1.score), (2, 0.7));
    }

    /// `n` points scattered (normal, σ `sigma`) in the plane `z = centre[2]` about `centre`, from
    /// `seed`.
    fn flat_blob(n: usize, centre: [f32; 3], sigma: f32, seed: u64) -> PointCloud {
        let mut r = crate::rng::SplitMix64::new(seed);
        PointCloud::from_points(
            (0..n)
                .map(|_| {
                    [
                        centre[0] + r.normal() as f32 * sigma,
                        centre[1] + r.normal() as f32 * sigma,
                        centre[2],
                    ]
                })
                .collect(),
        )
    }

    #[test]
    fn detect_runs_end_to_end_with_any_weights() {
        let device = Device::flex();
        let m = untrained(&device);
        let cloud = flat_blob(3000, [1.0, 0.0, 0.5], 0.03, 3);
        let d = block_on(detect(
            &m,
            &cloud,
            &DetectOptions {
                candidates: 32,
                top_k: 5,
                ..Default::default()
            },
        ))
        .unwrap();
        assert!(d.grasps.len() <= 5);
        assert_eq!(d.parts.len(), d.grasps.len());
        assert_eq!(
            d.heat.as_ref().map(Vec::len),
            Some(m.config.affordance.points * TASKS)
        );
        for (g, p) in d.grasps.iter().zip(&d.parts) {
            let v = p.visual.expect("fine ranking ran");
            assert!((g.score - (0.5 * p.coarse + 0.5 * v)).abs() < 1e-6);
            assert!(
                p.coarse >= 0.5,
                "only successful coarse candidates are re-ranked"
            );
        }
        assert!(d.timings.total_ms() > 0.0);
        assert!(d.grasps.windows(2).all(|w| w[0].score >= w[1].score));
        assert_eq!(d.sampled.len(), m.config.affordance.points);
        assert!((d.normalization.centre[0] - 1.0).abs() < 0.01);
    }

    #[test]
    fn an_approach_cone_drops_the_candidates_outside_it_before_the_checks() {
        let device = Device::flex();
        let m = untrained(&device);
        let cloud = flat_blob(3000, [0.2, 0.0, 0.5], 0.03, 5);
        let prepared = Prepared::new(&m.config, &cloud);
        let any = DetectOptions {
            candidates: 128,
            ..Default::default()
        };
        let all = block_on(propose(&m, &prepared, &any)).unwrap();
        // A cone about the first candidate's approach that holds about half of them.
        let first: [f32; 3] = (all.poses[0].rotation * nalgebra::Vector3::z()).into();
        let axis = ApproachCone::new(first, 180.0).unwrap();
        let mut angles: Vec<f32> = all.poses.iter().map(|p| axis.angle_deg(p)).collect();
        angles.sort_by(f32::total_cmp);
        let cone = ApproachCone::new(first, angles[angles.len() / 2].max(1.0)).unwrap();
        let within = block_on(propose(
            &m,
            &prepared,
            &DetectOptions {
                approach: Some(cone),
                ..any
            },
        ))
        .unwrap();
        // The same proposals, less the ones the cone leaves out, each settled and checked alike.
        let admitted: Vec<usize> = (0..all.poses.len())
            .filter(|&i| cone.admits(&all.poses[i]))
            .collect();
        assert!(!admitted.is_empty() && admitted.len() < all.poses.len());
        assert_eq!(
            within.poses,
            admitted.iter().map(|&i| all.poses[i]).collect::<Vec<_>>()
        );
        assert_eq!(
            within.fits,
            admitted.iter().map(|&i| all.fits[i]).collect::<Vec<_>>()
        );
        assert_eq!(within.off_approach, all.poses.len() - admitted.len());
        let c = within.counts();
        assert_eq!(c.proposed, all.counts().proposed);
        assert_eq!(
            c.off_approach + c.empty + c.colliding + c.kept(),
            c.proposed
        );
        // A detection with the cone ranks only grasps inside it, and counts every draw's.
        let d = block_on(detect(
            &m,
            &cloud,
            &DetectOptions {
                approach: Some(cone),
                top_k: 5,
                ..any
            },
        ))
        .unwrap();
        assert!(d.candidates.off_approach > 0);
        assert!(d.grasps.iter().all(|g| cone.admits(&g.pose)));
    }

    #[test]
    fn each_draw_has_latents_of_its_own_and_the_first_the_seeds() {
        assert_eq!(draw_seed(7, 0), 7);
        let seeds: std::collections::HashSet<u64> =
            (0..MAX_DRAWS).map(|d| draw_seed(7, d)).collect();
        assert_eq!(seeds.len(), MAX_DRAWS);
        // Not the next seeds' streams either (SplitMix64 seeds one apart share theirs).
        for d in 1..MAX_DRAWS {
            let s = draw_seed(7, d);
            assert!(
                s.abs_diff(7) > 1 << 32 && s != draw_seed(8, d),
                "draw {d}: {s}"
            );
        }
    }

    #[test]
    fn the_vae_proposes_when_asked_and_its_absence_is_a_typed_error() {
        let device = Device::flex();
        let m = untrained(&device);
        assert_eq!(m.generators(), vec![Generator::Ien, Generator::Vae]);
        let cloud = flat_blob(2000, [0.0, 0.0, 0.4], 0.03, 5);
        let prepared = Prepared::new(&m.config, &cloud);
        let opts = |generator| DetectOptions {
            generator,
            candidates: 24,
            ..Default::default()
        };
        let by = |g| {
            block_on(propose(&m, &prepared, &opts(g)))
                .expect("both are loaded")
                .poses
        };
        let (ien, vae) = (by(Generator::Ien), by(Generator::Vae));
        assert_eq!((ien.len(), vae.len()), (24, 24));
        assert_ne!(ien, vae, "each network proposes its own grasps");
        // Without the VAE's weights: the IEN still works, and asking for the VAE is an error.
        let config = ModelConfig::lite();
        let weights = Weights {
            ien: bytes(Ien::new(&config.ien, &device)),
            evaluator: bytes(Evaluator::new(&config.evaluator, &device)),
            ..Default::default()
        };
        let no_vae = Models::from_bytes(config, weights, device).unwrap();
        assert_eq!(no_vae.generators(), vec![Generator::Ien]);
        assert_eq!(
            block_on(detect(&no_vae, &cloud, &opts(Generator::Vae))).unwrap_err(),
            DetectError::NoGenerator(Generator::Vae)
        );
        assert!(block_on(detect(&no_vae, &cloud, &opts(Generator::Ien))).is_ok());
        assert_eq!("VAE".parse::<Generator>(), Ok(Generator::Vae));
        assert!("gan".parse::<Generator>().is_err());
    }

    #[test]
    fn bad_weights_and_tiny_clouds_are_typed_errors() {
        let device = Device::flex();
        assert!(matches!(
            Models::from_bytes(
                ModelConfig::lite(),
                Weights {
                    ien: vec![1, 2, 3],
                    ..Default::default()
                },
                device.clone()
            ),
            Err(DetectError::Weights(_))
        ));
        let m = untrained(&device);
        let tiny = PointCloud::from_points(vec![[0.0; 3]; 5]);
        assert_eq!(
            block_on(detect(&m, &tiny, &DetectOptions::default())).unwrap_err(),
            DetectError::TooFewPoints(5)
        );
    }

    #[test]
    fn the_visual_score_favours_grasps_at_the_hot_region() {
        // Hot points around x = 0.1; a grasp whose middle point sits there scores 1, one 2 cm
        // beyond the region's edge (x = 0.1018) scores e^{-1}, and a lone hot outlier far off
        // does not count.
        let mut pts: Vec<[f32; 3]> = (0..50)
            .map(|i| {
                [
                    0.1 + 0.0002 * (i % 10) as f32,
                    0.0002 * (i / 10) as f32,
                    0.0,
                ]
            })
            .collect();
        pts.push([-0.3, 0.0, 0.0]);
        let mut col = vec![1.0; 51];
        col.extend(vec![0.0; 20]);
        pts.extend((0..20).map(|i| [0.0, 0.01 * i as f32, 0.0]));
        let hot = hot_points(&pts, &col, 51);
        assert!(
            hot.iter().all(|p| p[0] > 0.0),
            "the far outlier is filtered out"
        );
        let at = |x: f32| {
            let m = panda::MIDDLE_POINT;
            Isometry3::translation(x - m[0], -m[1], -m[2])
        };
        let s = visual_scores(&hot, &[at(0.1), at(0.1218), at(-0.3)], 0.02);
        assert!((s[0] - 1.0).abs() < 0.02, "{s:?}");
        assert!((s[1] - (-1.0f32).exp()).abs() < 0.03, "{s:?}");
        assert!(s[2] < 1e-5, "{s:?}");
        assert_eq!(visual_scores(&[], &[at(0.0)], 0.02), vec![0.0]);
    }

    #[test]
    fn held_heat_scores_a_grasp_around_a_wide_hot_part_as_hot() {
        // Two walls of a 6 cm wide part, 3 cm either side of the middle point of a grasp at the
        // origin, both in its closing region: the paper's S_V sees the middle point 3 cm from
        // the nearest hot point; the heat held is the walls' heat.
        let m = panda::MIDDLE_POINT;
        let mut pts = Vec::new();
        for side in [-0.03f32, 0.03] {
            for k in 0..10 {
                pts.push([side, 0.0, m[2] - 0.01 + 0.002 * k as f32]);
            }
        }
        // A cold point far from the grasp, and the heat: 0.9 on the walls.
        pts.push([0.0, 0.0, 0.5]);
        let mut column = vec![0.9; 20];
        column.push(0.0);
        let grasp = Isometry3::identity();
        let kept = [Fit::Kept { width: 0.07 }];
        let held = held_heat(&pts, &column, &[grasp], &kept);
        assert!((held[0] - 0.9).abs() < 1e-6, "{held:?}");
        let nearest = visual_scores(&pts[..20], &[grasp], 0.02);
        assert!(nearest[0] < 0.25, "the paper's S_V: {nearest:?}");
        // Closed to 4 cm the pads no longer reach the walls: nothing is held, so the grasp
        // scores the heat of the point nearest its middle point (a wall's).
        let narrow = held_heat(&pts, &column, &[grasp], &[Fit::Kept { width: 0.04 }]);
        assert!((narrow[0] - 0.9).abs() < 1e-6, "{narrow:?}");
        // A grasp at the cold point holds it alone.
        let away = Isometry3::translation(0.0, 0.0, 0.5 - m[2]);
        assert_eq!(held_heat(&pts, &column, &[away], &kept), vec![0.0]);
        // Hot and cold points held together: their mean.
        column[0..10].fill(0.1);
        let mixed = held_heat(&pts, &column, &[grasp], &kept);
        assert!((mixed[0] - 0.5).abs() < 1e-6, "{mixed:?}");
        assert_eq!(held_heat(&[], &[], &[grasp], &kept), vec![0.0]);
    }

    /// Grasps whose middle points sit on every `step`-th of `points`: they hold some.
    fn middles_on(points: &[[f32; 3]], step: usize) -> Vec<Isometry3<f32>> {
        let mid = panda::MIDDLE_POINT;
        points
            .iter()
            .step_by(step)
            .map(|p| Isometry3::translation(p[0] - mid[0], p[1] - mid[1], p[2] - mid[2]))
            .collect()
    }

    #[test]
    fn the_ranking_takes_the_visual_score_it_is_asked_for() {
        let device = Device::flex();
        let m = untrained(&device);
        let cloud = flat_blob(2500, [0.0, 0.0, 0.4], 0.01, 5);
        let prepared = Prepared::new(&m.config, &cloud);
        let poses = middles_on(prepared.ien_cloud(), 53);
        let proposals = Proposals::checked(prepared.ien_cloud(), poses);
        let coarse = CoarseScores {
            scores: vec![0.9; proposals.poses.len()],
        };
        // The same heat everywhere: every grasp holds 0.6 on average, while the paper's S_V
        // goes by distances alone (to the first 100 points, all "hottest").
        let heat = Some(vec![0.6; heat_points(&m, &prepared).len() * TASKS]);
        let visual = |score| {
            let opts = DetectOptions {
                top_k: proposals.poses.len(),
                fine: Some(FineRanking {
                    visual: score,
                    ..FineRanking::default()
                }),
                ..Default::default()
            };
            let d = rank_scored(&m, &prepared, &proposals, &coarse, heat.clone(), &opts);
            assert!(d.parts.len() > 5, "{} grasps ranked", d.parts.len());
            d.parts
                .iter()
                .map(|p| p.visual.expect("S_V"))
                .collect::<Vec<f32>>()
        };
        let held = visual(VisualScore::Held);
        assert!(held.iter().all(|v| (v - 0.6).abs() < 1e-4), "{held:?}");
        let nearest = visual(VisualScore::Nearest);
        assert!(nearest.iter().any(|v| (v - 0.6).abs() > 0.1), "{nearest:?}");
    }

    #[test]
    fn ranking_from_shared_scores_matches_ranking_from_scratch() {
        let device = Device::flex();
        let m = untrained(&device);
        let cloud = flat_blob(2500, [0.0, 0.0, 0.4], 0.01, 5);
        let prepared = Prepared::new(&m.config, &cloud);
        let opts = DetectOptions {
            candidates: 48,
            top_k: 48,
            ..Default::default()
        };
        // The IEN's proposals, and grasps whose middle points sit on cloud points (they hold some).
        let mut poses = block_on(propose(&m, &prepared, &opts))
            .expect("the IEN is loaded")
            .poses;
        poses.extend(middles_on(prepared.ien_cloud(), 97));
        let proposals = Proposals::checked(prepared.ien_cloud(), poses.clone());
        let coarse = block_on(coarse_scores(&m, &prepared, &proposals));
        let heat = block_on(view_heat(&m, &prepared));
        let summary = |d: &Detection| {
            d.grasps
                .iter()
                .map(|g| (g.pose.translation.vector, g.score))
                .collect::<Vec<_>>()
        };
        let coarse_only = DetectOptions { fine: None, ..opts };
        // A threshold at the kept candidates' median score, so that the fine ranking leaves
        // some out.
        let mut kept_scores: Vec<f32> = proposals
            .fits
            .iter()
            .zip(&coarse.scores)
            .filter(|(f, _)| f.is_kept())
            .map(|(_, s)| *s)
            .collect();
        kept_scores.sort_by(f32::total_cmp);
        let strict = DetectOptions {
            fine: Some(FineRanking {
                min_coarse: kept_scores[kept_scores.len() / 2],
                ..FineRanking::default()
            }),
            ..opts
        };
        for o in [opts, strict, coarse_only] {
            let shared = rank_scored(&m, &prepared, &proposals, &coarse, heat.clone(), &o);
            // The fine ranking counts the kept candidates its threshold leaves out; by S_C alone
            // none is left out.
            let below = match o.fine {
                Some(f) => proposals
                    .fits
                    .iter()
                    .zip(&coarse.scores)
                    .filter(|(fit, s)| fit.is_kept() && **s < f.min_coarse)
                    .count(),
                None => 0,
            };
            assert_eq!(shared.candidates.below_threshold, below);
            if o.fine == strict.fine {
                assert!(below > 0, "the median threshold leaves some out");
            }
            assert_eq!(
                CandidateCounts {
                    below_threshold: 0,
                    ..shared.candidates
                },
                proposals.counts()
            );
            let scratch = block_on(rank_proposals(&m, &prepared, &proposals, &o));
            assert_eq!(summary(&shared), summary(&scratch));
            assert_eq!(shared.heat, scratch.heat);
            if o.fine.is_none() {
                assert!(!shared.grasps.is_empty(), "something to compare");
                // The checks made once in `coarse_scores` rank as `rank` checking them itself.
                let checked_here = rank(
                    prepared.ien_cloud(),
                    &prepared.dense,
                    &poses,
                    &coarse.scores,
                    &prepared.normalization,
                    &o,
                );
                let g: Vec<_> = checked_here.into_iter().map(|(_, g)| g).collect();
                assert_eq!(shared.grasps, g);
            }
        }
        // The checks' counts add up, and only the kept candidates carry a score.
        let c = proposals.counts();
        assert_eq!(c.proposed, poses.len());
        assert!(coarse.is_complete_for(&proposals));
        let fits: Vec<Fit> = poses.iter().map(|p| fit(prepared.ien_cloud(), p)).collect();
        assert_eq!(proposals.fits, fits);
        assert_eq!(
            c.kept(),
            fits.iter()
                .filter(|f| matches!(f, Fit::Kept { .. }))
                .count()
        );
        assert!(
            c.kept() > 0 && c.kept() < c.proposed,
            "{c:?}: both kinds to compare"
        );
        for (f, s) in fits.iter().zip(&coarse.scores) {
            assert!(
                matches!(f, Fit::Kept { .. }) || *s == 0.0,
                "{f:?} scored {s}"
            );
        }
        // The ranking goes by the checks' verdicts in `proposals.fits`: none kept, none ranked.
        let none_kept = Proposals {
            fits: vec![Fit::Empty; poses.len()],
            ..proposals.clone()
        };
        let d = rank_scored(
            &m,
            &prepared,
            &none_kept,
            &coarse,
            heat.clone(),
            &coarse_only,
        );
        assert!(d.grasps.is_empty(), "{} ranked", d.grasps.len());
        assert_eq!(d.candidates, none_kept.counts());
        // Scores for fewer poses than given (a failed read) rank what they cover, no panic.
        let short = CoarseScores {
            scores: coarse.scores[..3].to_vec(),
        };
        assert!(!short.is_complete_for(&proposals));
        let short = rank_scored(&m, &prepared, &proposals, &short, heat, &opts);
        assert!(short.grasps.len() <= 3);
        let none = rank_scored(
            &m,
            &prepared,
            &proposals,
            &CoarseScores::default(),
            None,
            &opts,
        );
        assert!(none.grasps.is_empty());
    }

    #[test]
    fn the_fine_ranking_can_be_switched_off() {
        let device = Device::flex();
        let m = untrained(&device);
        let cloud = PointCloud::from_points(
            (0..500)
                .map(|i| [0.0003 * (i % 100) as f32, 0.0003 * (i / 100) as f32, 0.0])
                .collect(),
        );
        let d = block_on(detect(
            &m,
            &cloud,
            &DetectOptions {
                candidates: 32,
                fine: None,
                ..Default::default()
            },
        ))
        .unwrap();
        for (g, p) in d.grasps.iter().zip(&d.parts) {
            assert_eq!(p.visual, None);
            assert_eq!(g.score, p.coarse);
        }
    }

    #[test]
    fn rolled_proposals_turn_with_the_camera() {
        // The same scene seen by a camera turned a quarter about its optical axis: with 4 rolls,
        // the IEN's candidates are the first camera's, turned with the cloud; with none they are not.
        let device = Device::flex();
        let m = untrained(&device);
        let mut r = crate::rng::SplitMix64::new(8);
        let pts: Vec<[f32; 3]> = (0..1500)
            .map(|_| {
                [
                    0.02 + r.normal() as f32 * 0.03,
                    -0.01 + r.normal() as f32 * 0.01,
                    0.5 + r.normal() as f32 * 0.02,
                ]
            })
            .collect();
        let quarter = std::f32::consts::FRAC_PI_2;
        let turned = crate::preprocess::roll::roll_points(&pts, quarter);
        let turn = Isometry3::rotation(nalgebra::Vector3::z() * quarter);
        let proposals = |cloud: &[[f32; 3]], rolls: usize| {
            let prepared = Prepared::new(&m.config, &PointCloud::from_points(cloud.to_vec()));
            let opts = DetectOptions {
                candidates: 16,
                rolls,
                ..Default::default()
            };
            block_on(propose(&m, &prepared, &opts))
                .expect("the IEN is loaded")
                .poses
        };
        let matched = |a: &[Isometry3<f32>], b: &[Isometry3<f32>]| {
            a.iter()
                .filter(|g| {
                    let g = turn * *g;
                    b.iter().any(|h| {
                        (g.translation.vector - h.translation.vector).norm() < 1e-4
                            && g.rotation.angle_to(&h.rotation) < 1e-3
                    })
                })
                .count()
        };
        let (a, b) = (proposals(&pts, 4), proposals(&turned, 4));
        assert_eq!((a.len(), b.len()), (16, 16));
        assert_eq!(matched(&a, &b), 16, "every proposal turns with the camera");
        let (a, b) = (proposals(&pts, 1), proposals(&turned, 1));
        assert!(
            matched(&a, &b) < 16,
            "without rolls the IEN is not roll-equivariant"
        );
    }
}
