//! Training Baseline1, the conditional VAE ([`tograsp_core::nets::cvae`]), on the same batches as
//! the IEN (a task, clouds that have it, ground-truth grasps as control points): control-point
//! reconstruction + weighted KL.

use crate::ien_train::{make_batch, Batch, TrainConfig};
use crate::parallel::Devices;
use crate::run::Run;
use crate::samples::SampleSource;
use anyhow::Result;
use burn::tensor::{Device, Tensor};
use std::ops::Range;
use tograsp_core::nets::cvae::{Cvae, CvaeBatch, CvaeConfig};
use tograsp_core::nets::ien::normal_latents;

/// Train (or resume) the CVAE in `base.out` on `devices` (the batch's clouds shared out among
/// them); `base.net` must be `cvae.ien` (its `samples` is unused: each ground truth is encoded
/// once).
pub fn train_cvae(
    sources: &[SampleSource],
    base: &TrainConfig,
    cvae: &CvaeConfig,
    devices: &Devices,
) -> Result<Cvae> {
    anyhow::ensure!(
        base.batch > 0 && base.truths > 0,
        "--batch and --truths must be at least 1"
    );
    anyhow::ensure!(
        base.net == cvae.ien,
        "the batch config must be the CVAE decoder's"
    );
    let run = Run::open(
        &base.out,
        "cvae",
        Cvae::new(cvae, devices.main_seeded(base.seed)),
        base.steps,
        base.init.as_deref(),
    )?;
    let make = |step| make_batch(sources, base, step);
    run.train(
        base.steps,
        base.checkpoint_every,
        &make,
        |net, optim, step, batch| {
            let eps = normal_latents(
                batch.clouds.len() * base.truths,
                cvae.ien.latent,
                base.seed ^ (step as u64).wrapping_mul(0x632b_e59b_d9b4_e019),
            );
            let lr = base.lr.at(step, base.steps);
            let (net, value) = devices.step(net, optim, lr, batch.clouds.len(), |n, r, d| {
                cvae_loss(n, base, cvae, &batch, &eps, r, d)
            });
            (net, batch.task.name(), value)
        },
    )
}

/// The CVAE's reconstruction + weighted KL on the clouds `range` of `batch` (mean over clouds and
/// their ground truths); `eps` holds `truths · latent` normal draws per cloud of the batch.
pub fn cvae_loss(
    net: &Cvae,
    base: &TrainConfig,
    cvae: &CvaeConfig,
    batch: &Batch,
    eps: &[f32],
    range: Range<usize>,
    device: &Device,
) -> Tensor<1> {
    let per_eps = base.truths * cvae.ien.latent;
    net.loss(
        cvae,
        &CvaeBatch {
            clouds: &batch.clouds[range.clone()],
            truth: batch.truth_of(range.clone(), base.truths),
            truths: base.truths,
            task: batch.task,
            eps: &eps[range.start * per_eps..range.end * per_eps],
        },
        device,
    )
    .total
}
