//! Baseline1: a conditional variational auto-encoder grasp generator per task, in the style of
//! 6-DOF GraspNet (Mousavian et al.), as the paper's TaskGrasp-like baseline adapts it.
//!
//! The decoder is the IEN's layout with the latent joining the backbone's feature (one backbone,
//! one head per task), so IEN-vs-VAE compares the training objective, not the architecture. The
//! encoder sees the same feature and a ground-truth grasp (its 7 control points) and outputs
//! `μ, log σ²`; training minimises control-point L1 reconstruction + `kl_weight`·KL(q(z|x,g) ‖
//! N(0, I)); generation decodes `z ~ N(0, I)`.

use super::geometry::control_points;
use super::ien::{isometries, Ien, IenConfig, LatentDist, LatentEntry};
use super::pointnet2::SharedMlp;
use crate::grasp::Task;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::Isometry3;

/// Sizes of the baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct CvaeConfig {
    /// The decoder (its latent always joins after the backbone and is drawn from N(0, I)).
    pub ien: IenConfig,
    /// Hidden widths of each task's encoder MLP.
    pub encoder: Vec<usize>,
    /// Weight of the KL term (6-DOF GraspNet: 0.01).
    pub kl_weight: f32,
}

impl CvaeConfig {
    /// On the lite IEN's sizes.
    pub fn lite() -> Self {
        Self::on(IenConfig::lite())
    }

    /// On the paper IEN's sizes (latent after the backbone).
    pub fn paper() -> Self {
        Self::on(IenConfig::paper())
    }

    fn on(ien: IenConfig) -> Self {
        Self {
            ien: IenConfig {
                entry: LatentEntry::AfterBackbone,
                dist: LatentDist::Normal,
                ..ien
            },
            encoder: vec![256, 128],
            kl_weight: 0.01,
        }
    }
}

/// One task's encoder: MLP → `2·L` (μ, log σ²).
#[derive(Module, Debug)]
pub struct Encoder {
    mlp: SharedMlp,
    out: Linear,
}

/// The conditional VAE.
#[derive(Module, Debug)]
pub struct Cvae {
    decoder: Ien,
    encoders: Vec<Encoder>,
}

/// The loss and its parts.
#[derive(Debug, Clone)]
pub struct CvaeLoss {
    /// Reconstruction + weighted KL (differentiable).
    pub total: Tensor<1>,
    /// Mean control-point L1 of the reconstructions, metres.
    pub reconstruction: f32,
    /// Mean KL per grasp.
    pub kl: f32,
}

/// One training batch.
#[derive(Debug, Clone, Copy)]
pub struct CvaeBatch<'a> {
    /// Centred clouds, `cfg.ien.points` each.
    pub clouds: &'a [Vec<[f32; 3]>],
    /// `B · truths · 7 · 3` ground-truth control-point coordinates.
    pub truth: &'a [f32],
    /// Ground-truth grasps per cloud.
    pub truths: usize,
    /// The task.
    pub task: Task,
    /// Reparameterisation noise, `B · truths · L` standard normals.
    pub eps: &'a [f32],
}

/// Control points are centimetre-scale; this brings them to order 1 at the encoder's input.
const CP_SCALE: f32 = 10.0;

impl Cvae {
    /// A freshly initialised network.
    pub fn new(cfg: &CvaeConfig, device: &Device) -> Self {
        let f = cfg.ien.backbone.out_features();
        let l = cfg.ien.latent;
        let last = cfg.encoder.last().copied().unwrap_or(f + 21);
        Self {
            decoder: Ien::new(&cfg.ien, device),
            encoders: Task::ALL
                .iter()
                .map(|_| Encoder {
                    mlp: SharedMlp::new(f + 21, &cfg.encoder, device),
                    out: LinearConfig::new(last, 2 * l).init(device),
                })
                .collect(),
        }
    }

    /// The training loss on a batch.
    pub fn loss(&self, cfg: &CvaeConfig, batch: &CvaeBatch, device: &Device) -> CvaeLoss {
        let CvaeBatch {
            clouds,
            truth,
            truths,
            task,
            eps,
        } = *batch;
        let b = clouds.len();
        let rows = b * truths;
        let l = cfg.ien.latent;
        let feat = self.decoder.features(&cfg.ien, clouds, device);
        let f = feat.dims()[1];
        let feat = feat
            .unsqueeze_dim::<3>(1)
            .expand([b, truths, f])
            .reshape([rows, f]);
        let cp = Tensor::<2>::from_data(TensorData::new(truth.to_vec(), [rows, 21]), device);
        let enc = &self.encoders[task.index()];
        let stats = enc.out.forward(enc.mlp.forward(Tensor::cat(
            vec![feat.clone(), cp.clone().mul_scalar(CP_SCALE)],
            1,
        )));
        let mu = stats.clone().narrow(1, 0, l);
        let logvar = stats.narrow(1, l, l).clamp(-10.0, 10.0);
        let noise = Tensor::<2>::from_data(TensorData::new(eps.to_vec(), [rows, l]), device);
        let z = mu.clone() + logvar.clone().mul_scalar(0.5).exp() * noise;
        let pred = self.decoder.decode(feat, z, task);
        let recon = (control_points(pred.rotation, pred.translation) - cp.reshape([rows, 7, 3]))
            .abs()
            .sum_dim(2)
            .mean();
        let kl = (logvar.clone().add_scalar(1.0) - mu.powi_scalar(2) - logvar.exp())
            .sum_dim(1)
            .mean()
            .mul_scalar(-0.5);
        let (r, k): (f32, f32) = (recon.clone().into_scalar(), kl.clone().into_scalar());
        CvaeLoss {
            total: recon + kl.mul_scalar(cfg.kl_weight),
            reconstruction: r,
            kl: k,
        }
    }

    /// Generate `samples` grasps per cloud (centred) for `task` from `z ~ N(0, I)` drawn from
    /// `seed`.
    pub async fn propose(
        &self,
        cfg: &CvaeConfig,
        clouds: &[Vec<[f32; 3]>],
        samples: usize,
        task: Task,
        seed: u64,
        device: &Device,
    ) -> Vec<Vec<Isometry3<f32>>> {
        let z = cfg.ien.draw_latents(clouds.len() * samples, seed);
        isometries(
            self.decoder
                .forward(&cfg.ien, clouds, &z, samples, task, device),
            clouds.len(),
            samples,
        )
        .await
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::{panda::CONTROL_POINTS, transform_points};
    use crate::nets::block_on;
    use crate::nets::ien::normal_latents;
    use crate::rng::SplitMix64;

    fn tiny() -> CvaeConfig {
        CvaeConfig {
            ien: IenConfig {
                dist: LatentDist::Normal,
                ..crate::nets::ien::tiny_config(64, 16, LatentEntry::AfterBackbone)
            },
            encoder: vec![32],
            kl_weight: 0.01,
        }
    }

    #[test]
    fn the_loss_parts_are_sound_and_generation_gives_one_pose_per_sample() {
        let dev = Device::flex();
        let cfg = tiny();
        let mut r = SplitMix64::new(5);
        let cloud: Vec<[f32; 3]> = (0..64)
            .map(|_| [r.normal() as f32 * 0.03, r.normal() as f32 * 0.03, 0.0])
            .collect();
        let goal = Isometry3::translation(0.01, 0.0, -0.08);
        let truth: Vec<f32> = (0..4)
            .flat_map(|_| transform_points(&goal, &CONTROL_POINTS))
            .flatten()
            .collect();
        let net = Cvae::new(&cfg, &dev);
        let clouds = [cloud.clone()];
        let eps = normal_latents(4, 2, 1);
        let batch = CvaeBatch {
            clouds: &clouds,
            truth: &truth,
            truths: 4,
            task: Task::Grasp,
            eps: &eps,
        };
        let l = net.loss(&cfg, &batch, &dev);
        assert!(
            l.kl >= 0.0 && l.kl.is_finite(),
            "KL is never negative: {}",
            l.kl
        );
        assert!(l.reconstruction > 0.0 && l.reconstruction.is_finite());
        let total: f32 = l.total.into_scalar();
        assert!((total - (l.reconstruction + 0.01 * l.kl)).abs() < 1e-5);
        let p = block_on(net.propose(&cfg, &[cloud.clone(), cloud], 6, Task::Grasp, 1, &dev));
        assert_eq!(p.len(), 2);
        assert!(p.iter().all(|c| c.len() == 6));
        assert_ne!(p[0][0], p[0][1], "different latents, different grasps");
    }
}
