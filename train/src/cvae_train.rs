//! Training Baseline1, the conditional VAE ([`tograsp_core::nets::cvae`]), on the same batches as
//! the IEN (a task, clouds that have it, ground-truth grasps as control points): control-point
//! reconstruction + weighted KL.

use crate::ien_train::{make_batch, TrainConfig};
use crate::run::Run;
use crate::samples::SampleSource;
use anyhow::Result;
use burn::optim::GradientsParams;
use burn::tensor::Device;
use tograsp_core::nets::cvae::{normal_latents, Cvae, CvaeBatch, CvaeConfig};

/// Train (or resume) the CVAE in `base.out`; `base.net` must be `cvae.ien` (its `samples` is
/// unused: each ground truth is encoded once).
pub fn train_cvae(
    sources: &[SampleSource],
    base: &TrainConfig,
    cvae: &CvaeConfig,
    device: &Device,
) -> Result<Cvae> {
    anyhow::ensure!(
        base.net == cvae.ien,
        "the batch config must be the CVAE decoder's"
    );
    let mut run = Run::open(&base.out, "cvae", Cvae::new(cvae, device), base.steps)?;
    for step in run.start..base.steps {
        let batch = make_batch(sources, base, step)?;
        let eps = normal_latents(
            batch.clouds.len() * base.truths,
            cvae.ien.latent,
            base.seed ^ (step as u64).wrapping_mul(0x632b_e59b_d9b4_e019),
        );
        let l = run.net.loss(
            cvae,
            &CvaeBatch {
                clouds: &batch.clouds,
                truth: &batch.truth,
                truths: base.truths,
                task: batch.task,
                eps: &eps,
            },
            device,
        );
        let grads = GradientsParams::from_grads(l.total.backward(), &run.net);
        run.net = run.optim.step(base.lr, run.net, grads);
        run.record(
            step + 1,
            batch.task.name(),
            l.reconstruction + cvae.kl_weight * l.kl,
        )?;
        if (step + 1) % base.checkpoint_every == 0 || step + 1 == base.steps {
            run.checkpoint(step + 1)?;
        }
    }
    Ok(run.finish())
}
