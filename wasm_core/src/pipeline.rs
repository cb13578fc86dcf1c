//! The detection pipeline: a cloud and a task in, ranked 6-DoF grasps out, the same code natively
//! and in the browser.
//!
//! clean (finite points only, by construction of [`PointCloud`]) → farthest point sampling to the
//! network's size → centre on the mean → the implicit estimation network proposes `candidates`
//! coarse grasps for the task → the grasp evaluation network scores them (`S_C`) → ranked, finger
//! opening measured from the points between the pads → poses back in the input frame.
//!
//! The fine ranking with the visual affordance heatmap (`S_F = α₁·S_C + α₂·S_V`) joins here when
//! the affordance network is trained; until then the ranking is `S_C` (the paper's Baseline2).

use crate::cloud::PointCloud;
use crate::grasp::{panda, Grasp, Task};
use crate::nets::evaluator::{Evaluator, EvaluatorConfig};
use crate::nets::ien::{Ien, IenConfig};
use crate::preprocess::{sample_exactly, Normalization};
use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use nalgebra::Point3;

/// Which sizes the shipped weights have.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelConfig {
    /// The IEN's sizes.
    pub ien: IenConfig,
    /// The evaluator's sizes.
    pub evaluator: EvaluatorConfig,
}

impl ModelConfig {
    /// The lite configuration (what tograsp ships).
    pub fn lite() -> Self {
        Self {
            ien: IenConfig::lite(),
            evaluator: EvaluatorConfig::lite(),
        }
    }
}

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
}

/// The loaded networks.
#[derive(Debug)]
pub struct Models {
    /// Their sizes.
    pub config: ModelConfig,
    ien: Ien,
    evaluator: Evaluator,
    device: Device,
}

fn load<M: Module>(net: M, bytes: Vec<u8>, what: &str) -> Result<M, DetectError> {
    let rec = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| DetectError::Weights(format!("{what}: {e}")))?;
    net.try_load_record(rec)
        .map_err(|e| DetectError::Weights(format!("{what}: {e}")))
}

impl Models {
    /// Load burnpack weights (as written by training) on `device`.
    pub fn from_bytes(
        config: ModelConfig,
        ien: Vec<u8>,
        evaluator: Vec<u8>,
        device: Device,
    ) -> Result<Self, DetectError> {
        let ien = load(Ien::new(&config.ien, &device), ien, "IEN")?;
        let evaluator = load(
            Evaluator::new(&config.evaluator, &device),
            evaluator,
            "evaluator",
        )?;
        Ok(Self {
            config,
            ien,
            evaluator,
            device,
        })
    }
}

/// What to detect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectOptions {
    /// The task.
    pub task: Task,
    /// Coarse candidates the IEN proposes.
    pub candidates: usize,
    /// Grasps returned (the best ones).
    pub top_k: usize,
    /// Seed of the latent samples.
    pub seed: u64,
}

impl Default for DetectOptions {
    fn default() -> Self {
        Self {
            task: Task::Grasp,
            candidates: 256,
            top_k: 10,
            seed: 0,
        }
    }
}

/// Ranked grasps and what was done to the cloud.
#[derive(Debug, Clone)]
pub struct Detection {
    /// Best first, in the input cloud's frame.
    pub grasps: Vec<Grasp>,
    /// The centring applied before the networks.
    pub normalization: Normalization,
    /// The network's input points, in the input frame.
    pub sampled: Vec<[f32; 3]>,
}

/// Points a grasp must hold between its pads to be kept.
pub const MIN_HELD_POINTS: usize = 3;

/// Cloud points a grasp may have inside its hand or fingers (sensor noise) and still be kept.
pub const MAX_COLLISION_POINTS: usize = 2;

/// Points of `cloud` inside the gripper's hand or fingers at `pose` and opening `width`.
pub fn collisions(cloud: &[[f32; 3]], pose: &nalgebra::Isometry3<f32>, width: f32) -> usize {
    let inv = pose.inverse();
    cloud
        .iter()
        .map(|p| inv * Point3::from(*p))
        .filter(|q| panda::in_gripper_body(&[q.x, q.y, q.z], width))
        .count()
}

/// The points of `cloud` (same frame as `pose`) between the pads of the fully open gripper, and
/// the finger opening they call for: their x-extent plus 1 cm, within the gripper's range (the
/// full opening when none is there).
pub fn held(cloud: &[[f32; 3]], pose: &nalgebra::Isometry3<f32>) -> (usize, f32) {
    let inv = pose.inverse();
    let xs: Vec<f32> = cloud
        .iter()
        .map(|p| inv * Point3::from(*p))
        .filter(|q| panda::in_closing_region(&[q.x, q.y, q.z], panda::MAX_WIDTH))
        .map(|q| q.x.abs())
        .collect();
    let width = match xs.iter().copied().reduce(f32::max) {
        Some(m) => (2.0 * m + 0.01).min(panda::MAX_WIDTH),
        None => panda::MAX_WIDTH,
    };
    (xs.len(), width)
}

/// Rank candidate `poses` (centred frame) by `scores`: drop those holding fewer than
/// [`MIN_HELD_POINTS`] of `centred` between the pads (a grasp that closes on nothing cannot hold
/// the object, whatever its score) and those whose hand or fingers would sit in the object (more
/// than [`MAX_COLLISION_POINTS`] points inside), keep the best `opts.top_k`, set each opening from
/// the points held, and move them back to the input frame with `norm`.
pub fn rank(
    centred: &[[f32; 3]],
    poses: &[nalgebra::Isometry3<f32>],
    scores: &[f32],
    norm: &Normalization,
    opts: &DetectOptions,
) -> Vec<Grasp> {
    let mut ranked: Vec<(f32, usize, f32)> = scores
        .iter()
        .zip(poses)
        .enumerate()
        .filter_map(|(i, (&s, p))| {
            let (n, width) = held(centred, p);
            let ok = n >= MIN_HELD_POINTS && collisions(centred, p, width) <= MAX_COLLISION_POINTS;
            ok.then_some((s, i, width))
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    ranked
        .iter()
        .take(opts.top_k)
        .map(|&(score, i, width)| Grasp {
            pose: norm.invert_pose(&poses[i]),
            width,
            score,
            task: opts.task,
        })
        .collect()
}

/// Detect grasps for `opts.task` on `cloud`.
pub fn detect(
    models: &Models,
    cloud: &PointCloud,
    opts: &DetectOptions,
) -> Result<Detection, DetectError> {
    if cloud.len() < 32 {
        return Err(DetectError::TooFewPoints(cloud.len()));
    }
    let n = models.config.ien.points;
    let idx = sample_exactly(&cloud.points, n);
    let sampled: Vec<[f32; 3]> = idx.iter().map(|&i| cloud.points[i]).collect();
    let norm = Normalization::centre_only(&sampled);
    let centred = norm.apply_all(&sampled);
    let proposals = models.ien.propose(
        &models.config.ien,
        std::slice::from_ref(&centred),
        opts.candidates,
        opts.task,
        opts.seed,
        &models.device,
    );
    let poses = proposals.into_iter().next().unwrap_or_default();
    let scores = models
        .evaluator
        .score(&models.config.evaluator, &centred, &poses, &models.device);
    let grasps = rank(&centred, &poses, &scores, &norm, opts);
    Ok(Detection {
        grasps,
        normalization: norm,
        sampled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn untrained(device: &Device) -> Models {
        let config = ModelConfig::lite();
        let ien = Ien::new(&config.ien, device)
            .into_record()
            .into_bytes()
            .unwrap()
            .to_vec();
        let ev = Evaluator::new(&config.evaluator, device)
            .into_record()
            .into_bytes()
            .unwrap()
            .to_vec();
        Models::from_bytes(config, ien, ev, device.clone()).unwrap()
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
        let g = rank(&centred, &poses, &[0.4, 0.99, 0.7, 0.95], &norm, &opts);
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
            &poses,
            &[0.4, 0.99, 0.7, 0.95],
            &norm,
            &DetectOptions { top_k: 1, ..opts },
        );
        assert_eq!(top1.len(), 1);
    }

    #[test]
    fn detect_runs_end_to_end_with_any_weights() {
        let device = Device::flex();
        let m = untrained(&device);
        let mut r = crate::rng::SplitMix64::new(3);
        let cloud = PointCloud::from_points(
            (0..3000)
                .map(|_| {
                    [
                        1.0 + r.normal() as f32 * 0.03,
                        r.normal() as f32 * 0.03,
                        0.5,
                    ]
                })
                .collect(),
        );
        let d = detect(
            &m,
            &cloud,
            &DetectOptions {
                candidates: 32,
                top_k: 5,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(d.grasps.len() <= 5);
        assert!(d.grasps.windows(2).all(|w| w[0].score >= w[1].score));
        assert_eq!(d.sampled.len(), m.config.ien.points);
        assert!((d.normalization.centre[0] - 1.0).abs() < 0.01);
    }

    #[test]
    fn bad_weights_and_tiny_clouds_are_typed_errors() {
        let device = Device::flex();
        assert!(matches!(
            Models::from_bytes(ModelConfig::lite(), vec![1, 2, 3], vec![], device.clone()),
            Err(DetectError::Weights(_))
        ));
        let m = untrained(&device);
        let tiny = PointCloud::from_points(vec![[0.0; 3]; 5]);
        assert_eq!(
            detect(&m, &tiny, &DetectOptions::default()).unwrap_err(),
            DetectError::TooFewPoints(5)
        );
    }

    #[test]
    fn held_points_and_opening_measure_the_object_between_the_pads() {
        // Points spanning x ∈ [−0.02, 0.02] at the middle of the pads.
        let pts: Vec<[f32; 3]> = (0..41)
            .map(|i| [-0.02 + 0.001 * i as f32, 0.0, 0.09])
            .collect();
        let (n, w) = held(&pts, &nalgebra::Isometry3::identity());
        assert_eq!(n, 41);
        assert!((w - 0.05).abs() < 1e-3, "{w}");
        assert_eq!(
            held(&[], &nalgebra::Isometry3::identity()),
            (0, panda::MAX_WIDTH)
        );
    }
}
