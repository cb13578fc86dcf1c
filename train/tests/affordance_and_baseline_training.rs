//! The visual affordance network and Baseline1 (the CVAE) learn: on a fixed rendered view of the
//! procedural mug, a few dozen Adam steps cut their losses well down, and the affordance network's
//! heat then ranks the labelled part above the rest. Every network starts from seeded weights
//! (`common::seeded`), so a run's figures are the same every time.

use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Task};
use tograsp_core::metrics::average_precision;
use tograsp_core::nets::affordance::{
    affordance_loss, AffordanceNet, AffordanceNetConfig, AffordancePlan, TASKS,
};
use tograsp_core::nets::cvae::{Cvae, CvaeBatch, CvaeConfig};
use tograsp_core::nets::ien::normal_latents;
use tograsp_train::ien_train::centred;

mod common;

#[test]
fn the_affordance_network_learns_a_part_of_a_fixed_view() {
    let device = Device::flex().autodiff();
    let view = common::mug_view(512);
    let cfg = AffordanceNetConfig {
        points: 512,
        ..AffordanceNetConfig::lite()
    };
    let (cloud, _, _) = centred(&view.points, &[], cfg.points);
    // Label the handle side (mesh x beyond the body's 4 cm radius) hot for `grasp`.
    let inv = view.object_to_camera.inverse();
    let c = tograsp_core::preprocess::Normalization::centre_only(&view.points);
    let labels: Vec<bool> = cloud
        .iter()
        .map(|p| (inv * nalgebra::Point3::from(c.invert(p))).x > 0.042)
        .collect();
    assert!(
        labels.iter().filter(|&&l| l).count() > 10,
        "the view shows the handle"
    );
    let mut target = vec![0.0f32; cloud.len() * TASKS];
    for (i, &l) in labels.iter().enumerate() {
        target[i * TASKS + Task::Grasp.index()] = if l { 1.0 } else { 0.0 };
    }
    let plan = AffordancePlan::new(&cfg, std::slice::from_ref(&cloud));
    let mut net = common::seeded(&device, 1, || AffordanceNet::new(&cfg, &device));
    let mut opt = AdamConfig::new().init();
    let mut losses = Vec::new();
    for _ in 0..80 {
        let t = Tensor::<1>::from_data(TensorData::new(target.clone(), [target.len()]), &device)
            .reshape([1, cloud.len(), TASKS]);
        let loss = affordance_loss(net.forward(&cfg, &plan, &device), t, 0.4, 0.6);
        losses.push(loss.clone().into_scalar::<f32>());
        let g = GradientsParams::from_grads(loss.backward(), &net);
        net = opt.step(3e-3, net, g);
    }
    let (first, last) = (losses[0], *losses.last().expect("losses"));
    assert!(last < 0.6 * first, "loss {first} → {last}");
    let heat = tograsp_core::nets::block_on(net.heat(&cfg, std::slice::from_ref(&cloud), &device))
        .remove(0);
    let col: Vec<f32> = heat.chunks(TASKS).map(|r| r[Task::Grasp.index()]).collect();
    let ap = average_precision(&labels, &col);
    assert!(ap > 0.9, "AP on the learnt part {ap}");
}

#[test]
fn the_cvae_reconstruction_falls_on_a_fixed_batch() {
    let device = Device::flex().autodiff();
    let view = common::mug_view(1024);
    let truth_poses = common::handle_grasps(&view, 4);
    let cfg = CvaeConfig {
        ien: common::small_ien(),
        encoder: vec![64],
        kl_weight: 0.01,
    };
    let (pts, grasps, _) = centred(&view.points, &truth_poses, cfg.ien.points);
    let truth: Vec<f32> = grasps
        .iter()
        .flat_map(|g| transform_points(g, &CONTROL_POINTS).into_iter().flatten())
        .collect();
    let mut net = common::seeded(&device, 2, || Cvae::new(&cfg, &device));
    let mut opt = AdamConfig::new().init();
    let mut recon = Vec::new();
    for step in 0..60 {
        let eps = normal_latents(4, 2, step);
        let batch = CvaeBatch {
            clouds: std::slice::from_ref(&pts),
            truth: &truth,
            truths: 4,
            task: Task::Grasp,
            eps: &eps,
        };
        let l = net.loss(&cfg, &batch, &device);
        assert!(l.kl >= 0.0, "KL {}", l.kl);
        recon.push(l.reconstruction);
        let g = GradientsParams::from_grads(l.total.backward(), &net);
        net = opt.step(3e-3, net, g);
    }
    let (first, last) = (recon[0], *recon.last().expect("losses"));
    assert!(last < 0.5 * first, "reconstruction {first} → {last}");
}

#[test]
fn the_split_decoder_trains_as_the_decoder_of_the_concatenation() {
    use burn::optim::SgdConfig;
    use tograsp_core::nets::affordance::{NormMlp, Part};
    let device = Device::flex().autodiff();
    let (b, n) = (2, 6);
    let normal = |dims: [usize; 3], seed: u64| {
        let mut r = tograsp_core::rng::SplitMix64::new(seed);
        let v: Vec<f32> = (0..dims.iter().product::<usize>())
            .map(|_| r.normal() as f32)
            .collect();
        let len = v.len();
        Tensor::<1>::from_data(TensorData::new(v, [len]), &device).reshape(dims)
    };
    let parts = vec![
        Part::Cloud(normal([b, 1, 5], 1)),
        Part::Point(normal([b, n, 3], 2)),
        Part::Cloud(normal([b, 1, 2], 3)),
    ];
    let full_input = || Tensor::cat(parts.iter().cloned().map(|p| p.at_points(n)).collect(), 2);
    let mlp = common::seeded(&device, 3, || NormMlp::new(10, &[8, 4], &device));
    // One SGD step from the same weights, through either path.
    let step = |split: bool| {
        let y = if split {
            mlp.forward_parts(parts.clone(), b, n)
        } else {
            mlp.forward(full_input())
        };
        let loss = y.mul_scalar(1.7).sin().sum();
        let g = GradientsParams::from_grads(loss.backward(), &mlp);
        SgdConfig::new().init().step(0.5, mlp.clone(), g)
    };
    let (a, c) = (step(true), step(false));
    let after = |m: &NormMlp| {
        m.forward(full_input())
            .into_data()
            .try_to_vec::<f32>()
            .expect("floats")
    };
    let (ya, yc, y0) = (after(&a), after(&c), after(&mlp));
    let d = ya
        .iter()
        .zip(&yc)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f32::max);
    let moved = ya
        .iter()
        .zip(&y0)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1e-2, "the step changed the weights ({moved})");
    assert!(d < 1e-4 * moved.max(1.0), "the two steps differ by {d}");
}
