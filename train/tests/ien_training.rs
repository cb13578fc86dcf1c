//! The IEN learns: on a fixed cloud (the procedural demo mug) with a fixed set of ground-truth
//! grasps, a few dozen Adam steps cut the IMLE loss well down (one shared pool of samples, or a
//! pool per ground truth), and a checkpoint written mid-way reloads to the same predictions.

use burn::module::Module;
use burn::optim::AdamConfig;
use burn::tensor::Device;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Task};
use tograsp_core::nets::ien::{sample_latents, Ien};
use tograsp_train::ien_train::{centred, train_step, Batch, TrainConfig};
use tograsp_train::parallel::Devices;
use tograsp_train::schedule::LearningRate;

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
        steps: 0,
        batch: 2,
        samples: 8,
        truths: 6,
        lr: LearningRate::constant(3e-3),
        checkpoint_every: 1,
        ..TrainConfig::new(net_cfg.clone(), std::env::temp_dir())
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
    // 60 Adam steps from one seeded start on `batch`: the trained network; its loss falls by half.
    let train_60 = |cfg: &TrainConfig| {
        let mut net = common::seeded(&device, 1, || Ien::new(&net_cfg, &device));
        let mut optim = AdamConfig::new().init();
        let z = sample_latents(2 * cfg.latents_per_cloud(), 2, 5);
        let mut losses = Vec::new();
        for _ in 0..60 {
            let (next, loss) = train_step(net, &mut optim, cfg, cfg.lr.base, &batch, &z, &devices);
            net = next;
            losses.push(loss);
        }
        let (first, last) = (losses[0], *losses.last().expect("losses"));
        assert!(
            last < 0.5 * first,
            "pool {}: loss {first} → {last}",
            cfg.pool
        );
        net
    };
    // With each ground truth drawing from its own pool of 3 samples (`--pool 3`) it learns too.
    let pooled = TrainConfig {
        pool: 3,
        ..cfg.clone()
    };
    assert_eq!(pooled.latents_per_cloud(), 18);
    train_60(&pooled);
    let net = train_60(&cfg);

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
        steps: 1,
        batch: 0,
        ..TrainConfig::new(common::small_ien(), dir.clone())
    };
    let err = tograsp_train::ien_train::train(&[], &cfg, &Devices::flex()).expect_err("refused");
    assert!(err.to_string().contains("--batch"), "{err}");
    assert!(!dir.exists(), "no run folder is made for a refused run");
}

/// The latent ranker learns, on a fixed batch, how far each of the IEN's samples lies from the
/// nearest ground truth: its L1 error falls, and the quarter of the samples it ranks nearest lie
/// nearer the truths than the samples do on average.
#[test]
fn the_latent_ranker_learns_which_samples_lie_near_the_truths() {
    use burn::optim::GradientsParams;
    use burn::tensor::Tensor;
    use tograsp_core::nets::geometry::nearest_truth_distances;
    use tograsp_core::nets::latent_ranker::{decode, LatentRanker, LatentRankerConfig, Rankable};
    use tograsp_train::ien_train::truth_tensor;
    use tograsp_train::ranker_train::ranker_loss;
    let device = Device::flex().autodiff();
    let view = common::mug_view(1024);
    let net_cfg = common::small_ien();
    let (pts, grasps, _) = centred(
        &view.points,
        &common::handle_grasps(&view, 6),
        net_cfg.points,
    );
    let cfg = TrainConfig {
        steps: 0,
        batch: 1,
        samples: 32,
        truths: 6,
        lr: LearningRate::constant(3e-3),
        checkpoint_every: 1,
        ..TrainConfig::new(net_cfg.clone(), std::env::temp_dir())
    };
    let batch = Batch {
        task: Task::Grasp,
        clouds: vec![pts],
        truth: grasps
            .iter()
            .flat_map(|g| transform_points(g, &CONTROL_POINTS).into_iter().flatten())
            .collect(),
    };
    let (ien, mut ranker) = common::seeded(&device, 4, || {
        (
            Ien::new(&net_cfg, &device).no_grad(),
            LatentRanker::new(
                &net_cfg,
                &LatentRankerConfig { head: vec![64, 32] },
                &device,
            ),
        )
    });
    let z = sample_latents(cfg.samples, 2, 5);
    let rankable = Rankable::new(&net_cfg).expect("latent after the backbone");
    let mut optim = AdamConfig::new().init();
    let mut losses = Vec::new();
    for _ in 0..150 {
        let l = ranker_loss(&ranker, &ien, rankable, &cfg, &batch, 0..1, &z, &device);
        losses.push(l.clone().into_scalar::<f32>());
        let g = GradientsParams::from_grads(l.backward(), &ranker);
        ranker = optim.step(3e-3, ranker, g);
    }
    let (first, last) = (losses[0], *losses.last().expect("losses"));
    assert!(last < 0.5 * first, "ranker L1 {first} → {last}");

    let d = decode(
        &ien,
        rankable,
        &batch.clouds,
        &z,
        cfg.samples,
        Task::Grasp,
        &device,
    );
    let truth = truth_tensor(&batch.truth, 1, cfg.truths, &device);
    let values = |t: Tensor<1>| t.into_data().try_to_vec::<f32>().expect("f32");
    let actual = values(
        nearest_truth_distances(d.control_points.reshape([1, cfg.samples, 7, 3]), truth)
            .reshape([cfg.samples]),
    );
    let predicted = values(ranker.forward(d.input, Task::Grasp));
    let mut order: Vec<usize> = (0..cfg.samples).collect();
    order.sort_by(|&i, &j| predicted[i].total_cmp(&predicted[j]));
    let mean = |idx: &[usize]| idx.iter().map(|&i| actual[i]).sum::<f32>() / idx.len() as f32;
    let mut truly: Vec<usize> = (0..cfg.samples).collect();
    truly.sort_by(|&i, &j| actual[i].total_cmp(&actual[j]));
    let quarter = cfg.samples / 4;
    let (best, all, oracle) = (
        mean(&order[..quarter]),
        mean(&order),
        mean(&truly[..quarter]),
    );
    eprintln!("nearest quarter: ranked {best} m, truly {oracle} m; all samples {all} m");
    // At least half of what picking by the true distances would gain.
    assert!(
        all - best > 0.5 * (all - oracle),
        "the ranked-nearest quarter lies {best} m from the truths, the truly nearest {oracle} m, \
         all samples {all} m"
    );
}
