//! Training the latent ranker ([`tograsp_core::nets::latent_ranker`]) on a trained, frozen IEN:
//! the IEN's batches (views rendered on the fly, [`make_batch`]), its latent samples decoded, and
//! each sample's distance to the nearest ground truth (ESM's distance) as the ranker's target, an
//! L1 regression; CSV log, PNG loss curve, checkpoints and resume as every run.

use crate::ien_train::{make_batch, truth_tensor, Batch, TrainConfig};
use crate::parallel::{Devices, Replicas};
use crate::run::{load_module, Run};
use crate::samples::SampleSource;
use anyhow::Result;
use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::{Device, Tensor};
use std::path::PathBuf;
use tograsp_core::nets::geometry::nearest_truth_distances;
use tograsp_core::nets::ien::Ien;
use tograsp_core::nets::latent_ranker::{
    decode, LatentRanker, LatentRankerConfig, Rankable, DISTANCE_SCALE,
};

/// How a ranker run trains.
#[derive(Debug, Clone)]
pub struct RankerTrainConfig {
    /// The batches, as the IEN's run draws them (its `net` is the frozen IEN's config; its
    /// steps, learning rate, seed, run folder and `init` are the ranker's).
    pub batches: TrainConfig,
    /// The ranker's sizes.
    pub ranker: LatentRankerConfig,
    /// The trained IEN's weights.
    pub ien: PathBuf,
}

/// Train (or resume) a ranker run in `cfg.batches.out`; returns the trained ranker.
pub fn train_ranker(
    sources: &[SampleSource],
    cfg: &RankerTrainConfig,
    devices: &Devices,
) -> Result<LatentRanker> {
    let b = &cfg.batches;
    anyhow::ensure!(
        b.batch > 0 && b.samples > 0 && b.truths > 0,
        "--batch, --samples and --truths must be at least 1"
    );
    let rankable = Rankable::new(&b.net).ok_or_else(|| {
        anyhow::anyhow!("the latent ranker needs an IEN with the latent after the backbone")
    })?;
    let ien = load_module(Ien::new(&b.net, devices.main()), &cfg.ien)?.no_grad();
    let run = Run::open(
        &b.out,
        "ranker",
        LatentRanker::new(&b.net, &cfg.ranker, devices.main_seeded(b.seed)),
        b.steps,
        b.init.as_deref(),
    )?;
    // The frozen IEN on every device, once: each shard decodes its latents on its own copy.
    let iens = devices.replicate(&ien);
    let make = |step| make_batch(sources, b, step);
    run.train(
        b.steps,
        b.checkpoint_every,
        &make,
        |net, optim, step, batch| {
            let z = b
                .net
                .draw_latents(batch.clouds.len() * b.samples, b.seed ^ step as u64);
            let lr = b.lr.at(step, b.steps);
            let (net, value) = ranker_step(net, optim, &iens, rankable, b, lr, &batch, &z, devices);
            (net, batch.task.name(), value)
        },
    )
}

/// One optimiser step of the ranker at rate `lr` on `batch` with latents `z` (`samples · latent`
/// per cloud), its clouds shared out among `devices`; `iens` is the frozen IEN on each of them
/// ([`Devices::replicate`]). Returns the updated ranker and the loss.
#[allow(clippy::too_many_arguments)]
pub fn ranker_step(
    net: LatentRanker,
    optim: &mut ModuleOptimizer,
    iens: &Replicas<Ien>,
    rankable: Rankable,
    cfg: &TrainConfig,
    lr: f64,
    batch: &Batch,
    z: &[f32],
    devices: &Devices,
) -> (LatentRanker, f32) {
    let per_z = cfg.samples * cfg.net.latent;
    devices.step_with(
        net,
        optim,
        lr,
        batch.clouds.len(),
        iens,
        |net, r, device, ien| {
            ranker_loss(
                net,
                ien,
                rankable,
                cfg,
                batch,
                r.clone(),
                &z[r.start * per_z..r.end * per_z],
                device,
            )
        },
    )
}

/// The mean L1 error of the ranker's predicted distances for the clouds `r` of `batch` with
/// latents `z`, against each decoded sample's distance to its nearest ground truth; `ien` is of
/// config `rankable`, which `cfg.net` is too.
#[allow(clippy::too_many_arguments)]
pub fn ranker_loss(
    net: &LatentRanker,
    ien: &Ien,
    rankable: Rankable,
    cfg: &TrainConfig,
    batch: &Batch,
    r: std::ops::Range<usize>,
    z: &[f32],
    device: &Device,
) -> Tensor<1> {
    let clouds = &batch.clouds[r.clone()];
    let (n, m) = (clouds.len(), cfg.samples);
    let d = decode(ien, rankable, clouds, z, m, batch.task, device);
    let cp = d.control_points.reshape([n, m, 7, 3]);
    let truth = truth_tensor(batch.truth_of(r, cfg.truths), n, cfg.truths, device);
    let target = nearest_truth_distances(cp, truth)
        .reshape([n * m])
        .mul_scalar(DISTANCE_SCALE)
        .detach();
    (net.forward(d.input.detach(), batch.task) - target)
        .abs()
        .mean()
}
