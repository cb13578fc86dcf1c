//! Data-parallel training takes the same step as one device: for each network's training loss
//! (IEN, evaluator, affordance, CVAE, the latent ranker on a frozen IEN), one SGD step with the batch shared out among two devices
//! (two flex workers here; GPUs with `--device wgpu:0,wgpu:1`) moves every parameter as one step
//! on one device does, up to float rounding, and reports the same batch loss.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::SgdConfig;
use burn::tensor::{Device, Tensor};
use std::ops::Range;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Category, Task};
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig, TASKS};
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::nets::evaluator::{Evaluator, EvaluatorConfig};
use tograsp_core::nets::ien::{normal_latents, sample_latents, Ien};
use tograsp_train::cvae_train::cvae_loss;
use tograsp_train::eval_train::{bce_loss, perturb, EvalTrainConfig, Labelled};
use tograsp_train::heat_train::{heat_loss, HeatTrainConfig, HeatView};
use tograsp_train::ien_train::{centred, train_step, Batch, TrainConfig};
use tograsp_train::parallel::Devices;
use tograsp_train::schedule::LearningRate;

mod common;

/// Every float parameter, flattened in visiting order.
fn params<M: Module>(m: &M) -> Vec<f32> {
    struct Flat(Vec<f32>);
    impl ModuleVisitor for Flat {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let v = p
                .val()
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32 parameter");
            self.0.extend(v);
        }
    }
    let mut f = Flat(Vec::new());
    m.visit(&mut f);
    f.0
}

/// One SGD step on one flex device and on two; the parameter updates and losses must agree.
fn same_step<M, F>(what: &str, net: M, items: usize, loss: F)
where
    M: Module + Clone + Send,
    F: Fn(&M, Range<usize>, &Device) -> Tensor<1> + Sync,
{
    let two = Devices::parse("flex,flex").expect("two flex devices");
    same_step_on(what, net, items, loss, &Devices::flex(), &two);
}

/// One SGD step on devices `a` and on devices `b` (the network starting on each list's main
/// device); the parameter updates and losses must agree.
fn same_step_on<M, F>(what: &str, net: M, items: usize, loss: F, a: &Devices, b: &Devices)
where
    M: Module + Clone + Send,
    F: Fn(&M, Range<usize>, &Device) -> Tensor<1> + Sync,
{
    let step = |devices: &Devices| {
        let start = net.clone().fork(devices.main());
        devices.step(start, &mut SgdConfig::new().init(), 0.1, items, &loss)
    };
    agree(what, &net, step(a), step(b));
}

/// `one` and `two` (network and loss after a step from `before`) took the same step.
fn agree<M: Module>(what: &str, before: &M, (a, la): (M, f32), (b, lb): (M, f32)) {
    assert!(
        (la - lb).abs() <= 1e-4 * la.abs().max(1.0),
        "{what}: loss {la} on the first devices, {lb} on the second"
    );
    let (p0, pa, pb) = (params(before), params(&a), params(&b));
    assert_eq!(pa.len(), pb.len());
    let largest = |x: &[f32], y: &[f32]| {
        x.iter()
            .zip(y)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    let (moved, differ) = (largest(&pa, &p0), largest(&pa, &pb));
    assert!(moved > 1e-6, "{what}: the step moved nothing");
    assert!(
        differ <= 1e-3 * moved,
        "{what}: the second devices' step differs by {differ} (largest move {moved})"
    );
}

fn handle_batch(points: usize, truths: usize) -> (Batch, Vec<[f32; 3]>) {
    let view = common::mug_view(1024);
    let poses = common::handle_grasps(&view, truths);
    let (pts, grasps, _) = centred(&view.points, &poses, points);
    let truth: Vec<f32> = (0..4)
        .flat_map(|k| {
            // Each cloud pulls toward its own rotation of the ground truths, so the shards differ.
            let mut g = grasps.clone();
            g.rotate_left(k % truths);
            g.iter()
                .flat_map(|g| transform_points(g, &CONTROL_POINTS).into_iter().flatten())
                .collect::<Vec<_>>()
        })
        .collect();
    let batch = Batch {
        task: Task::Grasp,
        clouds: vec![pts.clone(); 4],
        truth,
    };
    (batch, pts)
}

/// The IEN's batches of [`handle_batch`]: 4 clouds, 8 latent samples and 6 ground truths each.
fn four_cloud_config(net_cfg: &tograsp_core::nets::ien::IenConfig) -> TrainConfig {
    TrainConfig {
        steps: 0,
        batch: 4,
        samples: 8,
        truths: 6,
        lr: LearningRate::constant(0.1),
        checkpoint_every: 1,
        ..TrainConfig::new(net_cfg.clone(), std::env::temp_dir())
    }
}

#[test]
fn the_ien_takes_the_same_step_on_two_devices() {
    let net_cfg = common::small_ien();
    let (batch, _) = handle_batch(net_cfg.points, 6);
    let cfg = four_cloud_config(&net_cfg);
    let z = sample_latents(4 * cfg.samples, net_cfg.latent, 5);
    let net = Ien::new(&net_cfg, Devices::flex().main());
    let step = |devices: &Devices| {
        train_step(
            net.clone(),
            &mut SgdConfig::new().init(),
            &cfg,
            cfg.lr.base,
            &batch,
            &z,
            devices,
        )
    };
    let one = step(&Devices::flex());
    let two = step(&Devices::parse("flex,flex").expect("devices"));
    agree("ien", &net, one, two);
}

#[test]
fn the_latent_ranker_takes_the_same_step_on_two_devices() {
    use tograsp_core::nets::latent_ranker::{LatentRanker, LatentRankerConfig, Rankable};
    use tograsp_train::ranker_train::ranker_step;
    let net_cfg = common::small_ien();
    let rankable = Rankable::new(&net_cfg).expect("the latent enters after the backbone");
    let (batch, _) = handle_batch(net_cfg.points, 6);
    let cfg = four_cloud_config(&net_cfg);
    let z = sample_latents(4 * cfg.samples, net_cfg.latent, 9);
    let main = Devices::flex();
    let ien = Ien::new(&net_cfg, main.main()).no_grad();
    let net = LatentRanker::new(
        &net_cfg,
        &LatentRankerConfig { head: vec![32] },
        main.main(),
    );
    let step = |devices: &Devices| {
        let iens = devices.replicate(&ien);
        ranker_step(
            net.clone(),
            &mut SgdConfig::new().init(),
            &iens,
            rankable,
            &cfg,
            cfg.lr.base,
            &batch,
            &z,
            devices,
        )
    };
    let one = step(&main);
    let two = step(&Devices::parse("flex,flex").expect("devices"));
    agree("latent ranker", &net, one, two);
}

/// Three labelled views of the mug (its handle grasps and those knocked off), with the lite
/// evaluator's training config.
fn evaluator_views() -> (EvalTrainConfig, Vec<Labelled>) {
    let view = common::mug_view(1024);
    let good = common::handle_grasps(&view, 4);
    let mut rng = tograsp_core::rng::SplitMix64::new(3);
    let cfg = EvalTrainConfig {
        net: EvaluatorConfig::lite(),
        points: 1024,
        steps: 0,
        views: 3,
        grasps: 8,
        lr: LearningRate::constant(0.1),
        seed: 1,
        checkpoint_every: 1,
        out: std::env::temp_dir(),
        init: None,
    };
    let views: Vec<Labelled> = (0..3)
        .map(|k| {
            let mut grasps = good.clone();
            grasps.extend(good.iter().map(|g| perturb(g, &mut rng)));
            let mut labels = vec![1.0; 4];
            labels.extend([0.0; 4]);
            grasps.rotate_left(k);
            labels.rotate_left(k);
            let (cloud, grasps, _) = centred(&view.points, &grasps, cfg.points);
            Labelled {
                cloud,
                grasps,
                labels,
            }
        })
        .collect();
    (cfg, views)
}

#[test]
fn the_evaluator_takes_the_same_step_on_two_devices() {
    let (cfg, views) = evaluator_views();
    let net = Evaluator::new(&cfg.net, Devices::flex().main());
    same_step("evaluator", net, views.len(), |n, r, d| {
        bce_loss(n, &cfg, &views[r], d)
    });
}

#[test]
fn the_affordance_network_takes_the_same_step_on_two_devices() {
    let cfg = HeatTrainConfig {
        net: AffordanceNetConfig {
            points: 256,
            ..AffordanceNetConfig::lite()
        },
        steps: 0,
        batch: 3,
        lr: LearningRate::constant(0.1),
        w_ce: 0.4,
        w_dice: 0.6,
        seed: 1,
        checkpoint_every: 1,
        out: std::env::temp_dir(),
        init: None,
        mask_unlabelled: true,
        unlabelled_pairs: vec![(Category::Mug, Task::Wrap)],
        stray_clumps: None,
    };
    let view = common::mug_view(512);
    let (cloud, _, _) = centred(&view.points, &[], cfg.net.points);
    // Three views with a different hot part each (the Dice term is per view and task).
    let views: Vec<HeatView> = (0..3)
        .map(|k| HeatView {
            heat: cloud
                .iter()
                .flat_map(|p| {
                    let mut row = [0.0f32; TASKS];
                    row[k] = if p[k] > 0.0 { 1.0 } else { 0.0 };
                    row
                })
                .collect(),
            cloud: cloud.clone(),
            // View 2 leaves task 2 unlabelled: the mask must split the same way.
            labelled: std::array::from_fn(|t| k != 2 || t != 2),
            // View 1 is a mug: its `wrap` is left out by the pair above.
            category: if k == 1 {
                Category::Mug
            } else {
                Category::Bowl
            },
        })
        .collect();
    let flips = [[false; 3], [true, false, true], [false, true, false]];
    let net = AffordanceNet::new(&cfg.net, Devices::flex().main());
    same_step("affordance", net, views.len(), |n, r, d| {
        heat_loss(n, &cfg, &views[r.clone()], &flips[r], d)
    });
}

#[test]
fn the_cvae_takes_the_same_step_on_two_devices() {
    let cvae = CvaeConfig {
        ien: common::small_ien(),
        ..CvaeConfig::lite()
    };
    let (batch, _) = handle_batch(cvae.ien.points, 6);
    let base = TrainConfig {
        steps: 0,
        batch: 4,
        samples: 0,
        truths: 6,
        lr: LearningRate::constant(0.1),
        checkpoint_every: 1,
        ..TrainConfig::new(cvae.ien.clone(), std::env::temp_dir())
    };
    let eps = normal_latents(4 * base.truths, cvae.ien.latent, 9);
    let net = Cvae::new(&cvae, Devices::flex().main());
    same_step("cvae", net, batch.clouds.len(), |n, r, d| {
        cvae_loss(n, &base, &cvae, &batch, &eps, r, d)
    });
}

/// burn's wgpu backend (a GPU, or lavapipe's software Vulkan where there is none, as on CI):
/// training steps there as on flex, alone and data-parallel beside flex.
#[cfg(feature = "wgpu")]
mod wgpu {
    use super::*;

    #[test]
    fn the_evaluator_steps_on_wgpu_as_on_flex_and_across_wgpu_and_flex() {
        let (cfg, views) = evaluator_views();
        let net = Evaluator::new(&cfg.net, Devices::flex().main());
        let loss = |n: &Evaluator, r: Range<usize>, d: &Device| bce_loss(n, &cfg, &views[r], d);
        let flex = Devices::flex();
        let gpu = Devices::parse("wgpu").expect("wgpu device");
        let mixed = Devices::parse("wgpu,flex").expect("wgpu and flex");
        same_step_on(
            "evaluator on wgpu",
            net.clone(),
            views.len(),
            loss,
            &flex,
            &gpu,
        );
        same_step_on(
            "evaluator on wgpu+flex",
            net,
            views.len(),
            loss,
            &flex,
            &mixed,
        );
    }

    #[test]
    fn a_gpu_that_is_not_there_is_a_typed_error() {
        match Devices::parse("flex,wgpu:99") {
            Err(tograsp_train::parallel::DeviceError::Unavailable(name, _)) => {
                assert_eq!(name, "wgpu:99")
            }
            other => panic!("expected Unavailable, got {other:?}"),
        }
    }
}
