//! Seconds per training step of each network on synthetic batches of the training commands'
//! shapes (`tograsp-train bench-train`). It needs no dataset, so it runs wherever the binary
//! does, a GPU machine that has neither the dataset nor a network included.
//!
//! The batches are one bundled cloud (the demo mug), with random grasps on its points (half of
//! them labelled good for the evaluator) and random heat. The steps are the trainers' own, each
//! through [`Devices::step`] with Adam, as [`crate::run::Run`] trains:
//! [`ien_train::train_step`], [`crate::eval_train::bce_loss`], [`crate::heat_train::heat_loss`]
//! and [`crate::cvae_train::cvae_loss`]. So a step here costs what a training step costs, less
//! making its batch, which the trainers do on worker threads while the step before trains
//! ([`crate::prefetch`]). The first step is timed apart: on a GPU it compiles the kernels.

use crate::cvae_train::cvae_loss;
use crate::eval_train::{bce_loss, EvalTrainConfig, Labelled};
use crate::heat_train::{heat_loss, HeatTrainConfig, HeatView};
use crate::ien_train::{self, centred, Batch, TrainConfig};
use crate::parallel::Devices;
use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::time::Instant;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Category, Task};
use tograsp_core::nets::affordance::{AffordanceNet, TASKS};
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::nets::evaluator::Evaluator;
use tograsp_core::nets::ien::{normal_latents, Ien};
use tograsp_core::rng::SplitMix64;

/// How long one network's steps took, seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTimes {
    /// The first step (on a GPU, with its kernels' compilation).
    pub first: f64,
    /// Every step after it.
    pub rest: Vec<f64>,
    /// The last step's loss (finite where the step worked).
    pub loss: f32,
}

impl StepTimes {
    /// The mean of the steps after the first (the first where there is no other).
    pub fn per_step(&self) -> f64 {
        if self.rest.is_empty() {
            self.first
        } else {
            self.rest.iter().sum::<f64>() / self.rest.len() as f64
        }
    }
}

/// `steps` steps (at least 1) of `step` from `net` with a fresh Adam, each timed.
fn time_steps<M: Module>(
    net: M,
    steps: usize,
    mut step: impl FnMut(M, &mut ModuleOptimizer) -> (M, f32),
) -> StepTimes {
    let mut optim = AdamConfig::new().init();
    let mut net = net;
    let mut times = Vec::with_capacity(steps.max(1));
    let mut loss = f32::NAN;
    for _ in 0..steps.max(1) {
        let t = Instant::now();
        let (next, l) = step(net, &mut optim);
        // The loss is read back to the host, so the step's work on a GPU is done here.
        times.push(t.elapsed().as_secs_f64());
        net = next;
        loss = l;
    }
    StepTimes {
        first: times[0],
        rest: times[1..].to_vec(),
        loss,
    }
}

/// `n` random grasps on `points`: each at a random point, turned uniformly at random.
fn random_grasps(points: &[[f32; 3]], n: usize, rng: &mut SplitMix64) -> Vec<Isometry3<f32>> {
    if points.is_empty() {
        return Vec::new();
    }
    (0..n)
        .map(|_| {
            let p = points[rng.below(points.len())];
            let q = Quaternion::new(
                rng.normal() as f32,
                rng.normal() as f32,
                rng.normal() as f32,
                rng.normal() as f32,
            );
            Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_quaternion(q),
            )
        })
        .collect()
}

/// A batch of the IEN's (and the VAE's) shape: `cfg.batch` copies of `cloud` (centred,
/// subsampled to the network's points) and `cfg.truths` random grasps each.
fn ien_batch(cloud: &[[f32; 3]], cfg: &TrainConfig, rng: &mut SplitMix64) -> Batch {
    let mut clouds = Vec::with_capacity(cfg.batch);
    let mut truth = Vec::with_capacity(cfg.batch * cfg.truths * CONTROL_POINTS.len() * 3);
    for _ in 0..cfg.batch {
        let grasps = random_grasps(cloud, cfg.truths, rng);
        let (pts, grasps, _) = centred(cloud, &grasps, cfg.net.points);
        for g in &grasps {
            truth.extend(transform_points(g, &CONTROL_POINTS).iter().flatten());
        }
        clouds.push(pts);
    }
    Batch {
        task: Task::Grasp,
        clouds,
        truth,
    }
}

/// The IEN's steps on `cloud` at `cfg`'s batch, latents and ground truths.
pub fn time_ien(
    cloud: &[[f32; 3]],
    cfg: &TrainConfig,
    devices: &Devices,
    steps: usize,
) -> StepTimes {
    let mut rng = SplitMix64::new(cfg.seed);
    let batch = ien_batch(cloud, cfg, &mut rng);
    let z = cfg
        .net
        .draw_latents(cfg.batch * cfg.latents_per_cloud(), cfg.seed);
    let net = Ien::new(&cfg.net, devices.main_seeded(cfg.seed));
    time_steps(net, steps, |net, optim| {
        ien_train::train_step(net, optim, cfg, cfg.lr.base, &batch, &z, devices)
    })
}

/// Baseline1's VAE's steps on `cloud` at `base`'s batch and ground truths.
pub fn time_cvae(
    cloud: &[[f32; 3]],
    base: &TrainConfig,
    cvae: &CvaeConfig,
    devices: &Devices,
    steps: usize,
) -> StepTimes {
    let mut rng = SplitMix64::new(base.seed);
    let batch = ien_batch(cloud, base, &mut rng);
    let eps = normal_latents(base.batch * base.truths, cvae.ien.latent, base.seed);
    let net = Cvae::new(cvae, devices.main_seeded(base.seed));
    time_steps(net, steps, |net, optim| {
        devices.step(net, optim, base.lr.base, batch.clouds.len(), |n, r, d| {
            cvae_loss(n, base, cvae, &batch, &eps, r, d)
        })
    })
}

/// The evaluator's steps on `cloud` at `cfg`'s views and grasps per view.
pub fn time_evaluator(
    cloud: &[[f32; 3]],
    cfg: &EvalTrainConfig,
    devices: &Devices,
    steps: usize,
) -> StepTimes {
    let mut rng = SplitMix64::new(cfg.seed);
    let views: Vec<Labelled> = (0..cfg.views)
        .map(|_| {
            let grasps = random_grasps(cloud, cfg.grasps, &mut rng);
            let (cloud, grasps, _) = centred(cloud, &grasps, cfg.points);
            let labels = (0..grasps.len()).map(|i| (i % 2) as f32).collect();
            Labelled {
                cloud,
                grasps,
                labels,
            }
        })
        .collect();
    let net = Evaluator::new(&cfg.net, devices.main_seeded(cfg.seed));
    time_steps(net, steps, |net, optim| {
        devices.step(net, optim, cfg.lr.base, views.len(), |n, r, d| {
            bce_loss(n, cfg, &views[r], d)
        })
    })
}

/// The affordance network's steps on `cloud` at `cfg`'s views per step, every task labelled.
pub fn time_affordance(
    cloud: &[[f32; 3]],
    cfg: &HeatTrainConfig,
    devices: &Devices,
    steps: usize,
) -> StepTimes {
    let mut rng = SplitMix64::new(cfg.seed);
    let views: Vec<HeatView> = (0..cfg.batch)
        .map(|_| {
            let (cloud, _, _) = centred(cloud, &[], cfg.net.points);
            let heat = (0..cloud.len() * TASKS)
                .map(|_| f32::from(u8::from(rng.below(4) == 0)))
                .collect();
            HeatView {
                cloud,
                heat,
                labelled: [true; TASKS],
                category: Category::Mug,
            }
        })
        .collect();
    let flips: Vec<[bool; 3]> = (0..views.len())
        .map(|_| std::array::from_fn(|_| rng.below(2) == 1))
        .collect();
    let net = AffordanceNet::new(&cfg.net, devices.main_seeded(cfg.seed));
    time_steps(net, steps, |net, optim| {
        devices.step(net, optim, cfg.lr.base, views.len(), |n, r, d| {
            heat_loss(n, cfg, &views[r.clone()], &flips[r], d)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::LearningRate;
    use tograsp_core::nets::evaluator::EvaluatorConfig;

    fn cloud() -> Vec<[f32; 3]> {
        (0..600)
            .map(|i| {
                let a = i as f32 * 0.1;
                [0.04 * a.cos(), 0.04 * a.sin(), 0.5 + 0.0002 * i as f32]
            })
            .collect()
    }

    #[test]
    fn each_network_takes_its_steps_and_reports_a_finite_loss() {
        let devices = Devices::flex();
        let evaluator = EvalTrainConfig {
            net: EvaluatorConfig::lite(),
            points: 256,
            steps: 0,
            views: 2,
            grasps: 4,
            lr: LearningRate::constant(1e-3),
            seed: 1,
            checkpoint_every: 1,
            out: std::env::temp_dir(),
            init: None,
        };
        let t = time_evaluator(&cloud(), &evaluator, &devices, 2);
        assert_eq!(t.rest.len(), 1);
        assert!(
            t.loss.is_finite() && t.first > 0.0 && t.per_step() > 0.0,
            "{t:?}"
        );
        // Zero steps still takes (and times) one.
        let one = time_evaluator(&cloud(), &evaluator, &devices, 0);
        assert!(one.rest.is_empty() && one.per_step() == one.first);
    }

    #[test]
    fn random_grasps_sit_on_the_cloud_and_are_rotations() {
        let pts = cloud();
        let mut rng = SplitMix64::new(5);
        for g in random_grasps(&pts, 50, &mut rng) {
            let t = g.translation.vector;
            assert!(pts
                .iter()
                .any(|p| (p[0] - t.x).abs() + (p[1] - t.y).abs() + (p[2] - t.z).abs() < 1e-6));
            assert!((g.rotation.quaternion().norm() - 1.0).abs() < 1e-5);
        }
    }
}
