//! The app-facing API in plain data, shared by the browser bindings (`js`, wasm32 only) and
//! native callers: load the three networks from bytes, run a detection on flat `xyz` points with a
//! JSON request, get a JSON-ready response plus the heatmap and sampled points as flat arrays.
//!
//! Every input is checked here: a malformed request, a point array whose length is not a
//! multiple of 3, NaN-only or too few points and bad weights are typed [`ApiError`]s; nothing
//! panics on input.

use crate::cloud::PointCloud;
use crate::grasp::json::GraspSet;
use crate::grasp::{ApproachCone, Task};
pub use crate::pipeline::MAX_DRAWS;
use crate::pipeline::{
    depth_search_from_mm, detect_among, heat_column, CandidateCounts, DetectError, DetectOptions,
    FineRanking, Generator, ModelConfig, Models, ScoreParts, StageTimings, VisualScore, Weights,
    DEPTH_SEARCH,
};
pub use crate::preprocess::isolate::MAX_PLANES;
use crate::preprocess::isolate::{isolate, IsolateError, Isolated, Isolation, Pick, Plane};
pub use crate::preprocess::roll::MAX_ROLLS;
use crate::preprocess::strays::{drop_strays, Strays, StraysDropped, StraysReport};
use burn::tensor::Device;
use serde::{Deserialize, Serialize};

/// Largest candidate count a request may ask for.
pub const MAX_CANDIDATES: usize = 4096;

/// Clouds above this many points are decimated (evenly, by stride) before detection; the
/// networks see 2048 farthest-point samples anyway.
pub const MAX_INPUT_POINTS: usize = 500_000;

/// Why a call failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// The request JSON does not parse or has out-of-range values.
    #[error("bad request: {0}")]
    BadRequest(String),
    /// The flat point array's length is not a multiple of 3.
    #[error("the point array has {0} values, not a multiple of 3 (x, y, z per point)")]
    NotXyz(usize),
    /// No finite point at all.
    #[error("the cloud has no finite point (all {0} are NaN or infinite)")]
    NoFinitePoints(usize),
    /// Detection failed (weights, too few points).
    #[error(transparent)]
    Detect(#[from] DetectError),
    /// The request asked to isolate the object and there was none to isolate.
    #[error("isolating the object: {0}")]
    Isolate(#[from] IsolateError),
}

fn default_candidates() -> usize {
    256
}
fn default_top_k() -> usize {
    10
}
fn default_true() -> bool {
    true
}
fn default_half() -> f32 {
    0.5
}
fn default_rolls() -> usize {
    DetectOptions::default().rolls
}
fn default_draws() -> usize {
    DetectOptions::default().draws
}
/// The pipeline's depth search reach in millimetres ([`DEPTH_SEARCH`]): the request's default, and
/// the bridge's settings'.
pub fn default_depth_search_mm() -> f32 {
    DEPTH_SEARCH * 1000.0
}

/// A box in a request: `{"min": [x, y, z], "max": [x, y, z]}` (input frame, metres).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxRequest {
    /// The low corner.
    pub min: [f32; 3],
    /// The high corner.
    pub max: [f32; 3],
}

fn default_planes() -> usize {
    Isolation::default().planes
}
fn default_plane_mm() -> f32 {
    Isolation::default().plane_distance * 1000.0
}
fn default_gap_mm() -> f32 {
    Isolation::default().gap * 1000.0
}
fn default_min_points() -> usize {
    Isolation::default().min_points
}

/// Isolate the object in a scene before detecting ([`crate::preprocess::isolate`](mod@crate::preprocess::isolate)), as JSON:
/// `{"within": {"min": [..], "max": [..]}, "planes": 1, "plane_mm": 8, "gap_mm": 20,
/// "min_points": 50, "near": [x, y, z]}`, everything optional (`{}`: take the largest plane
/// away and keep the largest cluster). The same table is the bridge's `[headless.isolate]` and
/// `[viser.isolate]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct IsolateRequest {
    /// Keep only the points in this box first (input frame, metres), e.g. the workspace.
    #[serde(default)]
    pub within: Option<BoxRequest>,
    /// Planes to take away (0..=[`MAX_PLANES`]; 1: the table top, 2: a wall behind it too).
    #[serde(default = "default_planes")]
    pub planes: usize,
    /// Points this close to a plane are the plane's (mm).
    #[serde(default = "default_plane_mm")]
    pub plane_mm: f32,
    /// Points this close to each other are one object (mm).
    #[serde(default = "default_gap_mm")]
    pub gap_mm: f32,
    /// Smaller clusters are strays.
    #[serde(default = "default_min_points")]
    pub min_points: usize,
    /// Keep the cluster nearest this point (input frame, metres; `[0, 0, 0]` in a camera's
    /// frame: the object nearest the camera) instead of the largest.
    #[serde(default)]
    pub near: Option<[f32; 3]>,
}

impl Default for IsolateRequest {
    fn default() -> Self {
        Self {
            within: None,
            planes: default_planes(),
            plane_mm: default_plane_mm(),
            gap_mm: default_gap_mm(),
            min_points: default_min_points(),
            near: None,
        }
    }
}

impl IsolateRequest {
    /// The checked isolation this asks for.
    pub fn isolation(&self) -> Result<Isolation, ApiError> {
        let iso = Isolation {
            within: self.within.map(|b| (b.min, b.max)),
            planes: self.planes,
            plane_distance: self.plane_mm / 1000.0,
            gap: self.gap_mm / 1000.0,
            min_points: self.min_points,
            pick: self.near.map_or(Pick::Largest, Pick::Nearest),
            seed: 0,
        };
        iso.check()
            .map_err(|e| ApiError::BadRequest(format!("isolate: {e}")))?;
        Ok(iso)
    }
}

fn default_approach_direction() -> [f32; 3] {
    [0.0, 0.0, 1.0]
}
fn default_approach_deg() -> f32 {
    90.0
}

/// The approach directions the robot can reach ([`crate::grasp::approach`]), as JSON:
/// `{"direction": [0, 0, 1], "max_angle_deg": 90}`, both optional (`{}`: within 90° of the
/// cloud frame's +z, a camera's viewing direction: grasps from the camera's side). The same table is the bridge's
/// `[headless.approach]` and `[viser.approach]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachRequest {
    /// The cone's axis in the cloud's frame (any length): the way the gripper should move as it
    /// closes in.
    #[serde(default = "default_approach_direction")]
    pub direction: [f32; 3],
    /// The cone's half-angle in degrees, (0, 180].
    #[serde(default = "default_approach_deg")]
    pub max_angle_deg: f32,
}

impl Default for ApproachRequest {
    fn default() -> Self {
        Self {
            direction: default_approach_direction(),
            max_angle_deg: default_approach_deg(),
        }
    }
}

impl ApproachRequest {
    /// The checked cone this asks for.
    pub fn cone(&self) -> Result<ApproachCone, ApiError> {
        ApproachCone::new(self.direction, self.max_angle_deg)
            .map_err(|e| ApiError::BadRequest(format!("approach: {e}")))
    }
}

/// What isolating the object did, JSON-ready.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IsolationReport {
    /// Points kept: the object's.
    pub kept: usize,
    /// Points before.
    pub input: usize,
    /// Points outside the box.
    pub outside: usize,
    /// The planes taken away.
    pub planes: Vec<Plane>,
    /// Clusters left after them.
    pub clusters: usize,
    /// Points in clusters too small to count.
    pub stray: usize,
    /// Milliseconds it took.
    pub ms: f64,
    /// The account in words, e.g. "kept 3,412 of 48,210 points: 1 plane (41,002 points) taken
    /// away, 2 clusters".
    pub text: String,
}

impl IsolationReport {
    /// The report of `isolated`, which took `ms`.
    pub fn new(isolated: &Isolated, ms: f64) -> Self {
        Self {
            kept: isolated.indices.len(),
            input: isolated.input,
            outside: isolated.outside,
            planes: isolated.planes.clone(),
            clusters: isolated.clusters,
            stray: isolated.stray,
            ms,
            text: isolated.text(),
        }
    }
}

/// A scene split for detection: the object, what is around it, and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolatedScene {
    /// The object's points: what the networks see.
    pub object: Vec<[f32; 3]>,
    /// The rest of the scene inside the box: what the gripper must clear
    /// ([`crate::pipeline::detect_among`]).
    pub obstacles: Vec<[f32; 3]>,
    /// The account of it.
    pub report: IsolationReport,
}

/// `points` split as `iso` isolates the object in them.
pub fn isolate_points(points: &[[f32; 3]], iso: &Isolation) -> Result<IsolatedScene, ApiError> {
    let t = web_time::Instant::now();
    let got = isolate(points, iso)?;
    let gather = |idx: &[usize]| idx.iter().map(|&i| points[i]).collect();
    let (object, obstacles) = (gather(&got.indices), gather(&got.obstacles));
    let ms = crate::pipeline::ms_since(t);
    Ok(IsolatedScene {
        object,
        obstacles,
        report: IsolationReport::new(&got, ms),
    })
}

/// The points a detection runs on, and what is around them.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPoints {
    /// The object's points: what the networks see.
    pub object: Vec<[f32; 3]>,
    /// The rest (the scene around an isolated object, or the strays left out): what the gripper
    /// must clear ([`crate::pipeline::detect_among`]).
    pub obstacles: Vec<[f32; 3]>,
    /// What isolating the object did, when asked.
    pub isolation: Option<IsolationReport>,
    /// The strays left out of a cloud of one object, when there were any.
    pub strays: Option<StraysReport>,
}

/// The object in `points` (finite, metres): isolated in a scene as `iso` asks, or, for a cloud
/// that is one object already, the cloud less its stray clusters
/// ([`crate::preprocess::strays`]) unless `keep_strays`. What is left out stays in as obstacles,
/// so no grasp is planned through it.
pub fn object_points(
    points: Vec<[f32; 3]>,
    iso: Option<&Isolation>,
    keep_strays: bool,
) -> Result<ObjectPoints, ApiError> {
    if let Some(iso) = iso {
        let scene = isolate_points(&points, iso)?;
        return Ok(ObjectPoints {
            object: scene.object,
            obstacles: scene.obstacles,
            isolation: Some(scene.report),
            strays: None,
        });
    }
    let opts = Strays::default();
    let split = if keep_strays {
        StraysDropped::default()
    } else {
        drop_strays(&points, &opts)
    };
    let Some(report) = split.report(&opts) else {
        return Ok(ObjectPoints {
            object: points,
            obstacles: Vec::new(),
            isolation: None,
            strays: None,
        });
    };
    let gather = |idx: &[usize]| idx.iter().map(|&i| points[i]).collect();
    Ok(ObjectPoints {
        object: gather(&split.kept),
        obstacles: gather(&split.dropped),
        isolation: None,
        strays: Some(report),
    })
}

/// A detection request, as JSON: `{"task": "grasp", "generator": "ien", "candidates": 256,
/// "top_k": 10, "seed": 0, "fine": true, "alpha_coarse": 0.5, "alpha_visual": 0.5,
/// "visual_score": "nearest", "min_coarse": 0.5, "rolls": 2, "depth_search_mm": 20, "draws": 8, "isolate": {},
/// "keep_strays": false, "approach": {"direction": [0, 0, 1], "max_angle_deg": 90}}`; everything
/// but `task` optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectRequest {
    /// Task name (grasp, wrap, pour, contain, cut, wear, tooluse).
    pub task: String,
    /// The network that proposes the candidates: `ien` (default) or `vae` (Baseline1's, when
    /// its weights are loaded).
    #[serde(default)]
    pub generator: Generator,
    /// Coarse candidates (1..=[`MAX_CANDIDATES`]).
    #[serde(default = "default_candidates")]
    pub candidates: usize,
    /// Grasps returned (1..=candidates).
    #[serde(default = "default_top_k")]
    pub top_k: usize,
    /// Seed of the latent samples.
    #[serde(default)]
    pub seed: u64,
    /// Use the affordance re-ranking when an affordance network is loaded.
    #[serde(default = "default_true")]
    pub fine: bool,
    /// α₁ of the fine ranking.
    #[serde(default = "default_half")]
    pub alpha_coarse: f32,
    /// α₂ of the fine ranking.
    #[serde(default = "default_half")]
    pub alpha_visual: f32,
    /// What the fine ranking's `S_V` measures: `"nearest"` (the paper's, default) or `"held"`.
    #[serde(default)]
    pub visual_score: VisualScore,
    /// Fine ranking: drop candidates the evaluator scores below this `S_C` (0 keeps all).
    #[serde(default = "default_half")]
    pub min_coarse: f32,
    /// Test-time camera roll: propose on this many copies of the cloud turned about the camera's
    /// optical axis (1..=[`MAX_ROLLS`]; 1: the cloud as it is; default [`DetectOptions::rolls`]'s).
    #[serde(default = "default_rolls")]
    pub rolls: usize,
    /// The depth search's reach in millimetres (0 ..= [`crate::pipeline::MAX_DEPTH_SEARCH`] in mm; 0: off; default
    /// [`DEPTH_SEARCH`]'s): see [`DetectOptions::depth_search`].
    #[serde(default = "default_depth_search_mm")]
    pub depth_search_mm: f32,
    /// The most rounds of `candidates` proposals drawn while fewer than `top_k` grasps pass
    /// (1..=[`MAX_DRAWS`]; 1: one round; default [`DetectOptions::draws`]'s): see
    /// [`DetectOptions::draws`].
    #[serde(default = "default_draws")]
    pub draws: usize,
    /// Isolate the object in a scene first ([`IsolateRequest`]); absent: the cloud is one
    /// object already, as the networks expect.
    #[serde(default)]
    pub isolate: Option<IsolateRequest>,
    /// Without `isolate`, keep the cloud's stray clusters in (small clumps apart from the object,
    /// [`crate::preprocess::strays`]); by default they are left out of what the networks see.
    #[serde(default)]
    pub keep_strays: bool,
    /// Keep only grasps that approach within a cone ([`ApproachRequest`]); absent: any
    /// direction.
    #[serde(default)]
    pub approach: Option<ApproachRequest>,
}

impl DetectRequest {
    /// Parse and check a request.
    pub fn from_json(text: &str) -> Result<Self, ApiError> {
        let r: Self =
            serde_json::from_str(text).map_err(|e| ApiError::BadRequest(e.to_string()))?;
        r.check()?;
        Ok(r)
    }

    /// Check every part of the request.
    pub fn check(&self) -> Result<(), ApiError> {
        self.options()?;
        self.isolation()?;
        Ok(())
    }

    /// The isolation this request asks for, checked (`None`: none).
    pub fn isolation(&self) -> Result<Option<Isolation>, ApiError> {
        self.isolate
            .as_ref()
            .map(IsolateRequest::isolation)
            .transpose()
    }

    /// The pipeline options this request asks for.
    pub fn options(&self) -> Result<DetectOptions, ApiError> {
        let task: Task = self
            .task
            .parse()
            .map_err(|e| ApiError::BadRequest(format!("{e}")))?;
        if !(1..=MAX_CANDIDATES).contains(&self.candidates) {
            return Err(ApiError::BadRequest(format!(
                "candidates must be 1..={MAX_CANDIDATES}, not {}",
                self.candidates
            )));
        }
        if self.top_k == 0 || self.top_k > self.candidates {
            return Err(ApiError::BadRequest(format!(
                "top_k must be 1..=candidates ({}), not {}",
                self.candidates, self.top_k
            )));
        }
        let ranking = FineRanking {
            alpha_coarse: self.alpha_coarse,
            alpha_visual: self.alpha_visual,
            min_coarse: self.min_coarse,
            visual: self.visual_score,
            ..Default::default()
        };
        ranking
            .check()
            .map_err(|e| ApiError::BadRequest(e.to_string()))?;
        if !(1..=MAX_ROLLS).contains(&self.rolls) {
            return Err(ApiError::BadRequest(format!(
                "rolls must be 1..={MAX_ROLLS}, not {}",
                self.rolls
            )));
        }
        let depth_search = depth_search_from_mm(self.depth_search_mm)
            .map_err(|e| ApiError::BadRequest(format!("depth_search_mm {e}")))?;
        if !(1..=MAX_DRAWS).contains(&self.draws) {
            return Err(ApiError::BadRequest(format!(
                "draws must be 1..={MAX_DRAWS}, not {}",
                self.draws
            )));
        }
        let approach = self
            .approach
            .as_ref()
            .map(ApproachRequest::cone)
            .transpose()?;
        Ok(DetectOptions {
            task,
            generator: self.generator,
            candidates: self.candidates,
            top_k: self.top_k,
            seed: self.seed,
            fine: self.fine.then_some(ranking),
            rolls: self.rolls,
            depth_search,
            draws: self.draws,
            approach,
        })
    }
}

/// What a detection returns, JSON-ready.
#[derive(Debug, Clone, Serialize)]
pub struct DetectResponse {
    /// The ranked grasps (`tograsp.grasps/v1`), best first, input frame.
    pub grasps: GraspSet,
    /// Per grasp, its `S_C` and `S_V`.
    pub parts: Vec<ScoreParts>,
    /// `"fine"` (S_F with the heatmap) or `"coarse"` (S_C alone).
    pub ranking: &'static str,
    /// What the fine ranking's `S_V` measured (`"nearest"` or `"held"`); `null` when it ranked
    /// by `S_C` alone.
    pub visual_score: Option<VisualScore>,
    /// The network that proposed the candidates (`"ien"` or `"vae"`).
    pub generator: Generator,
    /// Milliseconds per stage.
    pub timings: StageTimings,
    /// The coarse candidates, how many the geometric checks dropped as empty or colliding and
    /// kept, and how many of those the fine ranking left out, with the words every status line
    /// uses (`{"proposed": 1024, "empty": 385, "colliding": 348, "kept": 291, "below_threshold":
    /// 0, "text": "1024 candidates, 385 closed on nothing and 348 collided"}`).
    pub candidates: CandidateCounts,
    /// Finite points received.
    pub input_points: usize,
    /// Non-finite points dropped.
    pub dropped_points: usize,
    /// Whether the input was decimated to [`MAX_INPUT_POINTS`] first.
    pub decimated: bool,
    /// What isolating the object did, when the request asked for it (after decimation; the
    /// networks saw only the kept points).
    pub isolation: Option<IsolationReport>,
    /// The stray clusters left out of a cloud of one object (`null`: none, or the request kept
    /// them, or isolated the object).
    pub strays: Option<StraysReport>,
    /// The heatmap's reading of which tasks the cloud affords, with a warning when it shows
    /// little of the detected task ([`crate::presence::Presence`]); `null` without an affordance
    /// network.
    pub presence: Option<crate::presence::Presence>,
    /// The backend that ran the networks.
    pub backend: &'static str,
}

/// A detection's full result: the response and the per-point arrays.
#[derive(Debug, Clone)]
pub struct DetectResult {
    /// JSON-ready summary.
    pub response: DetectResponse,
    /// The networks' points, flat `xyz`, input frame.
    pub sampled: Vec<f32>,
    /// Row-major `points × 7` heatmap over the first points of `sampled` (empty without an
    /// affordance network).
    pub heat: Vec<f32>,
}

impl DetectResult {
    /// The networks' points paired with `task`'s heat, as a heatmap is drawn: every sampled point
    /// and no heat without an affordance network, else the points the heatmap covers and theirs.
    pub fn task_heat(&self, task: Task) -> (Vec<[f32; 3]>, Option<Vec<f32>>) {
        let mut points: Vec<[f32; 3]> = self
            .sampled
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        if self.heat.is_empty() {
            return (points, None);
        }
        let mut column = heat_column(&self.heat, task);
        let n = column.len().min(points.len());
        points.truncate(n);
        column.truncate(n);
        (points, Some(column))
    }
}

/// Points of a flat `xyz` array, finite ones only, with the count dropped.
pub fn points_of(xyz: &[f32]) -> Result<(Vec<[f32; 3]>, usize), ApiError> {
    if xyz.len() % 3 != 0 {
        return Err(ApiError::NotXyz(xyz.len()));
    }
    let all = xyz.len() / 3;
    let pts: Vec<[f32; 3]> = xyz
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    if pts.is_empty() && all > 0 {
        return Err(ApiError::NoFinitePoints(all));
    }
    let dropped = all - pts.len();
    Ok((pts, dropped))
}

/// The stride that keeps at most `max` of `n` points: `ceil(n / max)`, or 1 (keep all) when `n`
/// fits or `max` is 0.
pub fn decimation_stride(n: usize, max: usize) -> usize {
    if n <= max || max == 0 {
        1
    } else {
        n.div_ceil(max)
    }
}

/// Every `ceil(n / max)`-th point when there are more than `max`.
pub fn decimate(points: Vec<[f32; 3]>, max: usize) -> (Vec<[f32; 3]>, bool) {
    match decimation_stride(points.len(), max) {
        1 => (points, false),
        stride => (points.into_iter().step_by(stride).collect(), true),
    }
}

/// The loaded networks, ready to detect.
#[derive(Debug)]
pub struct Detector {
    models: Models,
    backend: &'static str,
}

impl Detector {
    /// Load the lite networks from burnpack bytes (the affordance network and the VAE optional)
    /// on flex.
    pub fn from_weights(weights: Weights) -> Result<Self, ApiError> {
        Self::from_weights_on(weights, Device::flex(), "flex (CPU)")
    }

    /// The same on `device`, reported as `backend` in every response (e.g. a WebGPU device from
    /// `Device::wgpu_options().init_async()`, "WebGPU").
    pub fn from_weights_on(
        weights: Weights,
        device: Device,
        backend: &'static str,
    ) -> Result<Self, ApiError> {
        let models = Models::from_bytes(ModelConfig::lite(), weights, device)?;
        Ok(Self { models, backend })
    }

    /// The backend the networks run on, as responses name it.
    pub fn backend(&self) -> &'static str {
        self.backend
    }

    /// Whether the affordance network is loaded.
    pub fn has_affordance(&self) -> bool {
        self.models.has_affordance()
    }

    /// The generators a request may name: `ien`, and `vae` when its weights are loaded.
    pub fn generators(&self) -> Vec<Generator> {
        self.models.generators()
    }

    /// Detect on flat `xyz` points (input frame, metres) for `request`, blocking this thread
    /// (native callers, on the CPU).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn detect(&self, xyz: &[f32], request: &DetectRequest) -> Result<DetectResult, ApiError> {
        crate::nets::block_on(self.detect_async(xyz, request))
    }

    /// Detect on flat `xyz` points (input frame, metres) for `request`; every read of the
    /// networks' outputs is awaited, as WebGPU in a browser requires.
    pub async fn detect_async(
        &self,
        xyz: &[f32],
        request: &DetectRequest,
    ) -> Result<DetectResult, ApiError> {
        let opts = request.options()?;
        let iso = request.isolation()?;
        let (pts, dropped) = points_of(xyz)?;
        let (pts, decimated) = decimate(pts, MAX_INPUT_POINTS);
        let input_points = pts.len();
        let found = object_points(pts, iso.as_ref(), request.keep_strays)?;
        let cloud = PointCloud::from_points(found.object);
        let d = detect_among(&self.models, &cloud, &found.obstacles, &opts).await?;
        let fine = d.parts.first().is_some_and(|p| p.visual.is_some());
        let presence = d.presence(opts.task);
        Ok(DetectResult {
            response: DetectResponse {
                grasps: GraspSet::from_grasps(&d.grasps, None, None),
                parts: d.parts,
                ranking: if fine { "fine" } else { "coarse" },
                visual_score: fine.then_some(request.visual_score),
                generator: opts.generator,
                timings: d.timings,
                candidates: d.candidates,
                input_points,
                dropped_points: dropped,
                decimated,
                isolation: found.isolation,
                strays: found.strays,
                presence,
                backend: self.backend,
            },
            sampled: d.sampled.iter().flatten().copied().collect(),
            heat: d.heat.unwrap_or_default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stray_clumps_leave_the_object_and_stay_as_obstacles() {
        // A 20 cm bar (400 points) and a clump of 9 points 10 cm off it.
        let mut cloud: Vec<[f32; 3]> = (0..100)
            .flat_map(|i| (0..4).map(move |j| [i as f32 * 0.002, j as f32 * 0.002, 0.5]))
            .collect();
        cloud.extend((0..9).map(|i| [0.1 + (i % 3) as f32 * 0.001, 0.1, 0.5]));
        let found = object_points(cloud.clone(), None, false).unwrap();
        assert_eq!((found.object.len(), found.obstacles.len()), (400, 9));
        assert_eq!(found.obstacles[0], cloud[400]);
        let report = found.strays.expect("a report");
        assert_eq!((report.dropped, report.clusters), (9, 1));
        // Kept in on request; and an isolation, which keeps one cluster anyway, reports none.
        let kept = object_points(cloud.clone(), None, true).unwrap();
        assert_eq!((kept.object.len(), kept.strays), (409, None));
        let iso = Isolation {
            planes: 0,
            ..Default::default()
        };
        let isolated = object_points(cloud, Some(&iso), false).unwrap();
        assert_eq!(isolated.object.len(), 400);
        assert!(isolated.isolation.is_some() && isolated.strays.is_none());
        let r = DetectRequest::from_json(r#"{"task": "cut", "keep_strays": true}"#).unwrap();
        assert!(r.keep_strays);
        assert!(
            !DetectRequest::from_json(r#"{"task": "cut"}"#)
                .unwrap()
                .keep_strays
        );
    }

    #[test]
    fn requests_are_checked() {
        let r = DetectRequest::from_json(r#"{"task": "pour"}"#).unwrap();
        assert_eq!(r.candidates, 256);
        assert!(r.fine);
        assert_eq!(r.options().unwrap().task, Task::Pour);
        assert_eq!(r.options().unwrap().rolls, DetectOptions::default().rolls);
        assert_eq!(r.options().unwrap().generator, Generator::Ien);
        let vae = DetectRequest::from_json(r#"{"task": "wrap", "generator": "vae"}"#).unwrap();
        assert_eq!(vae.options().unwrap().generator, Generator::Vae);
        let fine = |r: &DetectRequest| r.options().unwrap().fine.unwrap().visual;
        assert_eq!(fine(&r), VisualScore::Nearest, "the paper's S_V by default");
        let held = DetectRequest::from_json(r#"{"task": "pour", "visual_score": "held"}"#).unwrap();
        assert_eq!(fine(&held), VisualScore::Held);
        let rolled = DetectRequest::from_json(r#"{"task": "grasp", "rolls": 8}"#).unwrap();
        assert_eq!(rolled.options().unwrap().rolls, 8);
        assert_eq!(r.options().unwrap().depth_search, DEPTH_SEARCH);
        let off = DetectRequest::from_json(r#"{"task": "grasp", "depth_search_mm": 0}"#).unwrap();
        assert_eq!(off.options().unwrap().depth_search, 0.0);
        let far = DetectRequest::from_json(r#"{"task": "grasp", "depth_search_mm": 35}"#).unwrap();
        assert!((far.options().unwrap().depth_search - 0.035).abs() < 1e-6);
        assert_eq!(r.options().unwrap().draws, DetectOptions::default().draws);
        let once = DetectRequest::from_json(r#"{"task": "grasp", "draws": 1}"#).unwrap();
        assert_eq!(once.options().unwrap().draws, 1);
        assert_eq!(r.isolation().unwrap(), None);
        let scene = DetectRequest::from_json(r#"{"task": "grasp", "isolate": {}}"#).unwrap();
        assert_eq!(scene.isolation().unwrap(), Some(Isolation::default()));
        let picked = DetectRequest::from_json(
            r#"{"task": "grasp", "isolate": {"planes": 2, "gap_mm": 25, "near": [0, 0, 0],
                "within": {"min": [-1, -1, 0], "max": [1, 1, 2]}}}"#,
        )
        .unwrap();
        assert_eq!(
            picked.isolation().unwrap(),
            Some(Isolation {
                within: Some(([-1.0, -1.0, 0.0], [1.0, 1.0, 2.0])),
                planes: 2,
                gap: 0.025,
                pick: Pick::Nearest([0.0; 3]),
                ..Isolation::default()
            })
        );
        assert_eq!(r.options().unwrap().approach, None);
        let cone = |text: &str| {
            DetectRequest::from_json(text)
                .unwrap()
                .options()
                .unwrap()
                .approach
        };
        let camera_side = cone(r#"{"task": "grasp", "approach": {}}"#).expect("a cone");
        assert_eq!(
            (camera_side.direction(), camera_side.max_angle_deg()),
            ([0.0, 0.0, 1.0], 90.0)
        );
        let above = cone(
            r#"{"task": "grasp", "approach": {"direction": [0, -2, 0], "max_angle_deg": 30}}"#,
        )
        .expect("a cone");
        assert_eq!(
            (above.direction(), above.max_angle_deg()),
            ([0.0, -1.0, 0.0], 30.0)
        );
        // The cone's own checks name it.
        for bad in [
            r#"{"task": "grasp", "approach": {"direction": [0, 0, 0]}}"#,
            r#"{"task": "grasp", "approach": {"max_angle_deg": 181}}"#,
        ] {
            let got = DetectRequest::from_json(bad);
            assert!(
                matches!(&got, Err(ApiError::BadRequest(m)) if m.contains("approach")),
                "{bad}: {got:?}"
            );
        }
        for bad in [
            r#"{"task": "grasp", "draws": 0}"#,
            r#"{"task": "grasp", "draws": 17}"#,
            r#"{"task": "grasp", "depth_search_mm": -1}"#,
            r#"{"task": "grasp", "depth_search_mm": 51}"#,
            r#"{"task": "grasp", "depth_search_mm": 1e40}"#,
            r#"{"task": "grasp", "rolls": 0}"#,
            r#"{"task": "grasp", "rolls": 1000}"#,
            r#"{"task": "juggle"}"#,
            r#"{"task": "grasp", "generator": "gan"}"#,
            r#"{"task": "grasp", "candidates": 0}"#,
            r#"{"task": "grasp", "candidates": 100000}"#,
            r#"{"task": "grasp", "top_k": 300}"#,
            r#"{"task": "grasp", "alpha_visual": -1}"#,
            r#"{"task": "grasp", "visual_score": "closest"}"#,
            r#"{"task": "grasp", "min_coarse": 2}"#,
            r#"{"task": "grasp", "colour": "red"}"#,
            r#"{"task": "grasp", "isolate": true}"#,
            r#"{"task": "grasp", "isolate": {"planes": 5}}"#,
            r#"{"task": "grasp", "isolate": {"gap_mm": 0}}"#,
            r#"{"task": "grasp", "isolate": {"plane_mm": -3}}"#,
            r#"{"task": "grasp", "isolate": {"min_points": 0}}"#,
            r#"{"task": "grasp", "isolate": {"near": [1, 2]}}"#,
            r#"{"task": "grasp", "isolate": {"near": [1e40, 0, 0]}}"#,
            r#"{"task": "grasp", "isolate": {"within": {"min": [1, 1, 1], "max": [0, 0, 0]}}}"#,
            r#"{"task": "grasp", "isolate": {"within": {"min": [0, 0, 0]}}}"#,
            r#"{"task": "grasp", "isolate": {"table": 1}}"#,
            r#"{"task": "grasp", "approach": {"direction": [0, 0]}}"#,
            r#"{"task": "grasp", "approach": {"direction": [1e40, 0, 0]}}"#,
            r#"{"task": "grasp", "approach": {"max_angle_deg": 0}}"#,
            r#"{"task": "grasp", "approach": {"angle": 30}}"#,
            r#"{"task": "grasp", "approach": true}"#,
            r#"{"candidates": 5}"#,
            "not json",
        ] {
            assert!(
                matches!(DetectRequest::from_json(bad), Err(ApiError::BadRequest(_))),
                "{bad}"
            );
        }
    }

    #[test]
    fn point_arrays_are_checked_and_non_finite_points_dropped() {
        assert_eq!(points_of(&[1.0, 2.0]), Err(ApiError::NotXyz(2)));
        assert_eq!(
            points_of(&[f32::NAN, 0.0, 0.0, 1.0, f32::INFINITY, 0.0]),
            Err(ApiError::NoFinitePoints(2))
        );
        let (p, dropped) = points_of(&[f32::NAN, 0.0, 0.0, 1.0, 2.0, 3.0]).unwrap();
        assert_eq!((p, dropped), (vec![[1.0, 2.0, 3.0]], 1));
        let (d, yes) = decimate(vec![[0.0; 3]; 10], 4);
        assert!(yes);
        assert_eq!(d.len(), 4);
        assert!(!decimate(vec![[0.0; 3]; 4], 4).1);
    }

    #[test]
    fn bad_weights_and_tiny_clouds_are_errors_not_panics() {
        assert!(matches!(
            Detector::from_weights(Weights {
                ien: vec![0; 10],
                ..Default::default()
            }),
            Err(ApiError::Detect(DetectError::Weights(_)))
        ));
    }
}
