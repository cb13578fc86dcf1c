//! The latent ranker: for each latent sample a trained IEN decodes on a cloud, a predicted
//! distance from the grasp it decodes to to the task's nearest ground-truth grasp (ESM's
//! per-proposal distance, in decimetres). Drawing more latents than needed and keeping those
//! with the smallest predicted distance trades some of the IEN's spread for proposals that sit
//! nearer the task's grasps.
//!
//! The authors' released IEN has a confidence head for a like purpose (DESIGN.md §1); this one is
//! a network of its own on the IEN's outputs (the cloud's backbone feature, the latent and the
//! decoded gripper's control points), so a trained IEN stays as it is. One small MLP per task;
//! the latent after the backbone only ([`LatentEntry::AfterBackbone`]).

use super::geometry::control_points;
use super::ien::{latent_tensor, Ien, IenConfig, LatentEntry, PosePrediction, PoseRows, Stream};
use crate::grasp::{panda::CONTROL_POINTS, Task};
use burn::module::Module;
use burn::tensor::{Device, Tensor};
use nalgebra::Isometry3;

/// The ranker's targets are distances in metres times this (decimetres), so they are near 1.
pub const DISTANCE_SCALE: f32 = 10.0;

/// Sizes of a latent ranker.
#[derive(Debug, Clone, PartialEq)]
pub struct LatentRankerConfig {
    /// Hidden widths of each task's MLP.
    pub head: Vec<usize>,
}

impl LatentRankerConfig {
    /// Two hidden layers of 128 and 64.
    pub fn lite() -> Self {
        Self {
            head: vec![128, 64],
        }
    }
}

/// The latent ranker: one stream per task in [`Task::ALL`] order, each an MLP to one predicted
/// distance.
#[derive(Module, Debug)]
pub struct LatentRanker {
    streams: Vec<Stream>,
}

/// Width of the ranker's input for an IEN of config `ien`: backbone feature, latent, control
/// points.
pub fn input_width(ien: &IenConfig) -> usize {
    ien.backbone.out_features() + ien.latent + CONTROL_POINTS.len() * 3
}

/// Latent samples decoded by an IEN, with the ranker's input for each.
pub struct Decoded {
    /// The decoded poses, `B · M` rows.
    pub pred: PosePrediction,
    /// Their gripper control points, `[B · M, 7, 3]`.
    pub control_points: Tensor<3>,
    /// `[B · M, input_width]`: each row's cloud feature, latent and control points.
    pub input: Tensor<2>,
}

/// An IEN config checked to take its latent after the backbone, the only kind the ranker reads:
/// with the latent per point there is no latent-free cloud feature.
#[derive(Debug, Clone, Copy)]
pub struct Rankable<'a>(&'a IenConfig);

impl<'a> Rankable<'a> {
    /// `cfg`, when its latent enters after the backbone.
    pub fn new(cfg: &'a IenConfig) -> Option<Self> {
        (cfg.entry == LatentEntry::AfterBackbone).then_some(Self(cfg))
    }

    /// The IEN config.
    pub fn config(&self) -> &'a IenConfig {
        self.0
    }
}

/// Decode latents `z` (`B · M · L` values) for `clouds` with `ien` (of config `cfg`) and build
/// the ranker's input.
pub fn decode(
    ien: &Ien,
    cfg: Rankable,
    clouds: &[Vec<[f32; 3]>],
    z: &[f32],
    samples: usize,
    task: Task,
    device: &Device,
) -> Decoded {
    let cfg = cfg.config();
    let rows = clouds.len() * samples;
    let feat = ien.sample_features(cfg, clouds, samples, device);
    let zt = latent_tensor(z, rows, cfg.latent, device);
    let pred = ien.decode(feat.clone(), zt.clone(), task);
    let cp = control_points(pred.rotation.clone(), pred.translation.clone());
    let flat = cp.clone().reshape([rows, CONTROL_POINTS.len() * 3]);
    Decoded {
        input: Tensor::cat(vec![feat, zt, flat], 1),
        control_points: cp,
        pred,
    }
}

impl LatentRanker {
    /// A freshly initialised ranker for an IEN of config `ien`.
    pub fn new(ien: &IenConfig, cfg: &LatentRankerConfig, device: &Device) -> Self {
        Self {
            streams: Stream::per_task(input_width(ien), &cfg.head, 1, device),
        }
    }

    /// `task`'s predicted distances `[R]` (decimetres, [`DISTANCE_SCALE`]) for ranker inputs
    /// `[R, input_width]`.
    pub fn forward(&self, input: Tensor<2>, task: Task) -> Tensor<1> {
        let rows = input.dims()[0];
        self.streams[task.index()].forward(input).reshape([rows])
    }

    /// Propose `samples` grasps for each cloud: `samples · oversample` latents drawn from
    /// `seed` (uniform in [0, 1), as [`Ien::propose`] draws them), decoded by `ien`, and per cloud
    /// the `samples` with the smallest predicted distance, nearest first (centred cloud frame).
    #[allow(clippy::too_many_arguments)]
    pub async fn propose(
        &self,
        ien: &Ien,
        cfg: Rankable<'_>,
        clouds: &[Vec<[f32; 3]>],
        samples: usize,
        oversample: usize,
        task: Task,
        seed: u64,
        device: &Device,
    ) -> Vec<Vec<Isometry3<f32>>> {
        let drawn = samples * oversample.max(1);
        let z = cfg.config().draw_latents(clouds.len() * drawn, seed);
        let d = decode(ien, cfg, clouds, &z, drawn, task, device);
        let scores = super::read(self.forward(d.input, task)).await;
        let rows = PoseRows::read(d.pred).await;
        (0..clouds.len())
            .map(|b| {
                let mut order: Vec<usize> = (b * drawn..(b + 1) * drawn).collect();
                order.sort_by(|&i, &j| scores[i].total_cmp(&scores[j]));
                order
                    .into_iter()
                    .filter_map(|r| rows.pose(r))
                    .take(samples)
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::block_on;
    use crate::rng::SplitMix64;

    fn tiny() -> IenConfig {
        crate::nets::ien::tiny_config(64, 16, LatentEntry::AfterBackbone)
    }

    fn cloud(seed: u64) -> Vec<[f32; 3]> {
        let mut r = SplitMix64::new(seed);
        (0..64)
            .map(|_| [0; 3].map(|_: i32| r.normal() as f32 * 0.04))
            .collect()
    }

    #[test]
    fn the_ranked_proposals_are_the_drawn_samples_with_the_smallest_predicted_distance() {
        let dev = Device::flex();
        let cfg = tiny();
        let ien = Ien::new(&cfg, &dev);
        let ranker = LatentRanker::new(&cfg, &LatentRankerConfig { head: vec![16] }, &dev);
        let clouds = vec![cloud(1), cloud(2)];
        let (samples, oversample, seed) = (5, 4, 9);
        let rankable = Rankable::new(&cfg).expect("latent after the backbone");
        let kept = block_on(ranker.propose(
            &ien,
            rankable,
            &clouds,
            samples,
            oversample,
            Task::Pour,
            seed,
            &dev,
        ));
        assert_eq!(kept.len(), 2);
        // The same latents, every one decoded and scored.
        let drawn = samples * oversample;
        let z = cfg.draw_latents(2 * drawn, seed);
        let all = block_on(ien.propose(&cfg, &clouds, drawn, Task::Pour, seed, &dev));
        let d = decode(&ien, rankable, &clouds, &z, drawn, Task::Pour, &dev);
        let scores = block_on(crate::nets::read(ranker.forward(d.input, Task::Pour)));
        for b in 0..2 {
            let row_scores = &scores[b * drawn..(b + 1) * drawn];
            let mut sorted = row_scores.to_vec();
            sorted.sort_by(f32::total_cmp);
            assert_eq!(kept[b].len(), samples);
            for (k, pose) in kept[b].iter().enumerate() {
                let m = all[b]
                    .iter()
                    .position(|p| p == pose)
                    .expect("a kept grasp is one of the drawn samples");
                assert_eq!(row_scores[m], sorted[k], "cloud {b}, rank {k}");
            }
        }
        // An IEN with the latent per point has no cloud feature to rank on.
        let pp = IenConfig {
            entry: LatentEntry::PerPoint,
            ..cfg
        };
        assert!(Rankable::new(&pp).is_none());
    }
}
