//! Training the grasp evaluation network: binary cross-entropy on the dataset's successful
//! (label 1) and failed (label 0) grasps on views rendered on the fly. Negatives are the dataset's
//! failed grasps and, as many again, successful grasps knocked off their pose (2–5 cm shifted or
//! 30–70° turned about their middle point), which teaches the network that a grasp must sit where
//! the object is.

use crate::ien_train::centred;
use crate::parallel::Devices;
use crate::render::ViewConfig;
use crate::run::Run;
use crate::samples::SampleSource;
use crate::schedule::LearningRate;
use anyhow::Result;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;
use tograsp_core::grasp::panda;
use tograsp_core::metrics::roc_auc;
use tograsp_core::nets::evaluator::{bce_with_logits, Evaluator, EvaluatorConfig};
use tograsp_core::rng::SplitMix64;

/// How the evaluator trains.
#[derive(Debug, Clone)]
pub struct EvalTrainConfig {
    /// Network sizes.
    pub net: EvaluatorConfig,
    /// Points per cloud.
    pub points: usize,
    /// Total steps.
    pub steps: usize,
    /// Views per step.
    pub views: usize,
    /// Grasps per view (half positives, half negatives).
    pub grasps: usize,
    /// Learning rate.
    pub lr: LearningRate,
    /// Seed.
    pub seed: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Run folder.
    pub out: PathBuf,
    /// Weights to start from when the run folder has no checkpoint yet (fine-tuning);
    /// `None`: fresh weights.
    pub init: Option<PathBuf>,
}

/// The seed of the labelled test views the evaluator is measured on (`eval-evaluator` and the
/// results page draw the same views).
pub const EVALUATOR_TEST_SEED: u64 = 11;

impl EvalTrainConfig {
    /// A config that only measures `net` on clouds of `points` (32 grasps a view, half
    /// successes); its training fields are unused.
    pub fn measuring(net: EvaluatorConfig, points: usize) -> Self {
        EvalTrainConfig {
            net,
            points,
            steps: 0,
            views: 1,
            grasps: 32,
            lr: LearningRate::constant(0.0),
            seed: 0,
            checkpoint_every: 1,
            out: PathBuf::new(),
            init: None,
        }
    }
}

/// One view's labelled grasps, centred.
pub struct Labelled {
    /// The centred cloud.
    pub cloud: Vec<[f32; 3]>,
    /// Grasps (centred frame).
    pub grasps: Vec<Isometry3<f32>>,
    /// 1 for success, 0 for failure.
    pub labels: Vec<f32>,
}

/// `g` knocked off its pose: shifted 2–5 cm or turned 30–70° about its middle point.
pub fn perturb(g: &Isometry3<f32>, rng: &mut SplitMix64) -> Isometry3<f32> {
    let dir = Vector3::new(
        rng.normal() as f32,
        rng.normal() as f32,
        rng.normal() as f32,
    )
    .normalize();
    if rng.next_f64() < 0.5 {
        let d = rng.uniform(0.02, 0.05) as f32;
        Isometry3::from_parts(Translation3::from(dir * d), UnitQuaternion::identity()) * g
    } else {
        let angle = rng.uniform(30f64.to_radians(), 70f64.to_radians()) as f32;
        let m = g * Point3::from(panda::MIDDLE_POINT);
        let r = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(dir), angle);
        let about = Isometry3::translation(m.x, m.y, m.z)
            * Isometry3::from_parts(Default::default(), r)
            * Isometry3::translation(-m.x, -m.y, -m.z);
        about * g
    }
}

/// One labelled view of a random object, `seed`-determined.
pub fn labelled_view(
    src: &SampleSource,
    cfg: &EvalTrainConfig,
    rng: &mut SplitMix64,
) -> Result<Labelled> {
    let s = src.sample(&ViewConfig::default(), rng.next_u64())?;
    let good: Vec<Isometry3<f32>> = s
        .grasps
        .iter()
        .flat_map(|g| g.good.iter().copied())
        .collect();
    let bad: Vec<Isometry3<f32>> = s
        .grasps
        .iter()
        .flat_map(|g| g.bad.iter().copied())
        .collect();
    let half = cfg.grasps / 2;
    let mut grasps = Vec::with_capacity(cfg.grasps);
    let mut labels = Vec::with_capacity(cfg.grasps);
    for _ in 0..half {
        grasps.push(good[rng.below(good.len())]);
        labels.push(1.0);
    }
    for k in 0..cfg.grasps - half {
        let g = if k % 2 == 0 && !bad.is_empty() {
            bad[rng.below(bad.len())]
        } else {
            perturb(&good[rng.below(good.len())], rng)
        };
        grasps.push(g);
        labels.push(0.0);
    }
    let (cloud, grasps, _) = centred(&s.view.points, &grasps, cfg.points);
    Ok(Labelled {
        cloud,
        grasps,
        labels,
    })
}

/// The binary cross-entropy of `net`'s scores on `views`' labelled grasps (mean over grasps; every
/// view has the same number).
pub fn bce_loss(
    net: &Evaluator,
    cfg: &EvalTrainConfig,
    views: &[Labelled],
    device: &Device,
) -> Tensor<1> {
    let logits: Vec<Tensor<1>> = views
        .iter()
        .map(|v| net.logits(&cfg.net, &v.cloud, &v.grasps, device))
        .collect();
    let labels: Vec<f32> = views
        .iter()
        .flat_map(|v| v.labels.iter().copied())
        .collect();
    let n = labels.len();
    bce_with_logits(
        Tensor::cat(logits, 0),
        Tensor::<1>::from_data(TensorData::new(labels, [n]), device),
    )
}

/// Train (or resume) the evaluator in `cfg.out` on `devices` (the step's views shared out
/// among them).
pub fn train_evaluator(
    sources: &[SampleSource],
    cfg: &EvalTrainConfig,
    devices: &Devices,
) -> Result<Evaluator> {
    anyhow::ensure!(
        cfg.views > 0 && cfg.grasps >= 2,
        "--views must be at least 1 and --grasps at least 2 (half positives, half negatives)"
    );
    let run = Run::open(
        &cfg.out,
        "evaluator",
        Evaluator::new(&cfg.net, devices.main_seeded(cfg.seed)),
        cfg.steps,
        cfg.init.as_deref(),
    )?;
    let make = |step: usize| {
        let mut rng = SplitMix64::new(cfg.seed ^ (step as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        (0..cfg.views)
            .map(|_| labelled_view(&sources[rng.below(sources.len())], cfg, &mut rng))
            .collect::<Result<Vec<_>>>()
    };
    run.train(
        cfg.steps,
        cfg.checkpoint_every,
        &make,
        |net, optim, step, views| {
            let lr = cfg.lr.at(step, cfg.steps);
            let (net, value) = devices.step(net, optim, lr, views.len(), |n, r, d| {
                bce_loss(n, cfg, &views[r], d)
            });
            (net, "bce", value)
        },
    )
}

/// Accuracy at 0.5 and ROC-AUC of the evaluator on `views` fresh labelled views per object.
pub fn evaluate_evaluator(
    net: &Evaluator,
    cfg: &EvalTrainConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    device: &Device,
) -> Result<(f64, f64, usize)> {
    let mut rng = SplitMix64::new(seed);
    let (mut truth, mut score) = (Vec::new(), Vec::new());
    for src in sources {
        for _ in 0..views {
            let v = labelled_view(src, cfg, &mut rng)?;
            score.extend(tograsp_core::nets::block_on(
                net.score(&cfg.net, &v.cloud, &v.grasps, device),
            ));
            truth.extend(v.labels.iter().map(|&l| l > 0.5));
        }
    }
    let correct = truth
        .iter()
        .zip(&score)
        .filter(|(t, s)| **t == (**s >= 0.5))
        .count();
    Ok((
        correct as f64 / truth.len().max(1) as f64,
        roc_auc(&truth, &score),
        truth.len(),
    ))
}
