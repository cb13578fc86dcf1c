//! The IEN learns: on a fixed cloud (the procedural demo mug) with a fixed set of ground-truth
//! grasps, a few dozen Adam steps cut the IMLE loss well down, and a checkpoint written mid-way
//! reloads to the same predictions.

use burn::module::Module;
use burn::optim::AdamConfig;
use burn::tensor::Device;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Task};
use tograsp_core::nets::ien::{sample_latents, Ien};
use tograsp_train::ien_train::{centred, train_step, Batch, TrainConfig};
use tograsp_train::parallel::Devices;

mod common;

#[test]
fn imle_loss_falls_on_a_fixed_batch_and_checkpoints_reload() {
    let devices = Devices::flex();
    let device = devices.main().clone();
    let view = common::mug_view(1024);
    let truth_poses = common::handle_grasps(&view, 6);
    let net_cfg = common::small_ien();
    let (pts, grasps, _) = centred(&view.points, &truth_poses, net_cfg.points);
    let cfg = TrainConfig {
        net: net_cfg.clone(),
        steps: 0,
        batch: 2,
        samples: 8,
        truths: 6,
        lr: 3e-3,
        precision: 0.0,
        visible_truths: false,
        camera_roll: false,
        seed: 1,
        checkpoint_every: 1,
        out: std::env::temp_dir(),
        init: None,
    };
    let truth: Vec<f32> = (0..2)
        .flat_map(|_| {
            grasps
                .iter()
                .flat_map(|g| transform_points(g, &CONTROL_POINTS).into_iter().flatten())
                .collect::<Vec<_>>()
        })
        .collect();
    let batch = Batch {
        task: Task::Grasp,
        clouds: vec![pts.clone(), pts.clone()],
        truth,
    };
    let mut net = common::seeded(&device, 1, || Ien::new(&net_cfg, &device));
    let mut optim = AdamConfig::new().init();
    let z = sample_latents(2 * cfg.samples, 2, 5);
    let mut losses = Vec::new();
    for _ in 0..60 {
        let (next, loss) = train_step(net, &mut optim, &cfg, &batch, &z, &devices);
        net = next;
        losses.push(loss);
    }
    let (first, last) = (losses[0], *losses.last().expect("losses"));
    assert!(last < 0.5 * first, "loss {first} → {last}");

    // A saved record reloads to the same proposals.
    let dir = std::env::temp_dir().join(format!("tograsp-ien-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("ien.bpk");
    net.clone().into_record().save(&path).expect("save");
    let plain = Device::flex();
    let loaded = Ien::new(&net_cfg, &plain)
        .try_load_record(burn::store::ModuleRecord::load(&path).expect("load"))
        .expect("fits");
    let a = tograsp_core::nets::block_on(net.propose(
        &net_cfg,
        std::slice::from_ref(&pts),
        4,
        Task::Grasp,
        9,
        &device,
    ));
    let b =
        tograsp_core::nets::block_on(loaded.propose(&net_cfg, &[pts], 4, Task::Grasp, 9, &plain));
    for (p, q) in a[0].iter().zip(&b[0]) {
        assert!((p.translation.vector - q.translation.vector).norm() < 1e-5);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_empty_batch_is_refused_before_training_starts() {
    let dir = std::env::temp_dir().join(format!("tograsp-ien-empty-{}", std::process::id()));
    let cfg = TrainConfig {
        net: common::small_ien(),
        steps: 1,
        batch: 0,
        samples: 8,
        truths: 6,
        lr: 1e-3,
        precision: 0.0,
        visible_truths: false,
        camera_roll: false,
        seed: 1,
        checkpoint_every: 1,
        out: dir.clone(),
        init: None,
    };
    let err = tograsp_train::ien_train::train(&[], &cfg, &Devices::flex()).expect_err("refused");
    assert!(err.to_string().contains("--batch"), "{err}");
    assert!(!dir.exists(), "no run folder is made for a refused run");
}
