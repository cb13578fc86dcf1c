//! The implicit estimation network (IEN): one stream per task proposes grasps from a cloud and a
//! latent vector; sampling many latents gives many diverse grasps (implicit maximum likelihood
//! estimation).
//!
//! Two ways the latent enters ([`LatentEntry`]):
//! - [`LatentEntry::PerPoint`], the paper's: `z` is concatenated to every point and the whole
//!   PointNet++ runs once per latent sample (cost grows with the number of samples);
//! - [`LatentEntry::AfterBackbone`], the lite config's: the backbone runs once per cloud and `z`
//!   joins its feature before each stream's small MLP, so a sample costs only that MLP.
//!
//! Each stream outputs a quaternion (normalised) and a translation in the centred cloud frame.

use super::geometry::quat_to_matrix;
use super::grouping::{LevelSpec, Plan};
use super::pointnet2::{Backbone, BackboneSpec, SharedMlp};
use crate::grasp::Task;
use crate::rng::SplitMix64;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// Where the latent vector enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatentEntry {
    /// Concatenated to every input point (the paper).
    PerPoint,
    /// Concatenated to the backbone's feature (lite).
    AfterBackbone,
}

/// The distribution latents are drawn from, in training and at detection alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatentDist {
    /// Uniform in [0, 1)^L (the authors' released code; the shipped lite IEN).
    Uniform,
    /// Standard normal, N(0, I) (the paper's text, "ζ ∼ M(0, I)"; Baseline1's VAE prior).
    Normal,
}

impl LatentDist {
    /// `n · l` latents from this distribution, deterministic for `seed`.
    pub fn draw(self, n: usize, l: usize, seed: u64) -> Vec<f32> {
        match self {
            LatentDist::Uniform => sample_latents(n, l, seed),
            LatentDist::Normal => normal_latents(n, l, seed),
        }
    }
}

/// Sizes of an IEN.
#[derive(Debug, Clone, PartialEq)]
pub struct IenConfig {
    /// Points per input cloud.
    pub points: usize,
    /// The backbone.
    pub backbone: BackboneSpec,
    /// Latent length (the paper: 2).
    pub latent: usize,
    /// Where the latent enters.
    pub entry: LatentEntry,
    /// What the latents are drawn from.
    pub dist: LatentDist,
    /// Hidden widths of each stream's MLP.
    pub head: Vec<usize>,
}

impl IenConfig {
    /// The paper's sizes: 2048 points, the authors' SA levels, a 1024-d feature, latent per point.
    pub fn paper() -> Self {
        Self {
            points: 2048,
            backbone: BackboneSpec::authors(vec![256, 512, 1024]),
            latent: 2,
            entry: LatentEntry::PerPoint,
            dist: LatentDist::Uniform,
            head: vec![1024, 256],
        }
    }

    /// Sized to train on a 2-core CPU: 1024 points, smaller levels, a 256-d feature, the latent
    /// after the backbone.
    pub fn lite() -> Self {
        Self {
            points: 1024,
            backbone: BackboneSpec {
                levels: vec![
                    LevelSpec {
                        centres: 128,
                        radius: 0.02,
                        samples: 16,
                    },
                    LevelSpec {
                        centres: 32,
                        radius: 0.05,
                        samples: 16,
                    },
                ],
                widths: vec![vec![32, 64], vec![64, 128]],
                global: vec![128, 256],
                extra_scales: Vec::new(),
            },
            latent: 2,
            entry: LatentEntry::AfterBackbone,
            dist: LatentDist::Uniform,
            head: vec![256, 128],
        }
    }

    /// `n` latents of this config's length from its distribution, deterministic for `seed`.
    pub fn draw_latents(&self, n: usize, seed: u64) -> Vec<f32> {
        self.dist.draw(n, self.latent, seed)
    }
}

/// One task's stream head: MLP → a linear layer (the IEN's: 7 outputs, quaternion w x y z and
/// translation x y z).
#[derive(Module, Debug)]
pub struct Stream {
    mlp: SharedMlp,
    out: Linear,
}

impl Stream {
    /// One stream per task in [`Task::ALL`] order: an MLP of widths `head` on `input` features,
    /// then a linear layer to `outputs`.
    pub(crate) fn per_task(
        input: usize,
        head: &[usize],
        outputs: usize,
        device: &Device,
    ) -> Vec<Self> {
        let last = head.last().copied().unwrap_or(input);
        Task::ALL
            .iter()
            .map(|_| Stream {
                mlp: SharedMlp::new(input, head, device),
                out: LinearConfig::new(last, outputs).init(device),
            })
            .collect()
    }

    /// `[R, input]` → `[R, outputs]`.
    pub(crate) fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.out.forward(self.mlp.forward(x))
    }
}

/// The implicit estimation network, with one stream per task in [`Task::ALL`] order.
#[derive(Module, Debug)]
pub struct Ien {
    backbone: Backbone,
    streams: Vec<Stream>,
}

/// Predicted poses: unit quaternions `[R, 4]` (w x y z) folded to rotations `[R, 3, 3]` and
/// translations `[R, 3]`, `R = B · M`.
#[derive(Debug, Clone)]
pub struct PosePrediction {
    /// Rotations `[B·M, 3, 3]`.
    pub rotation: Tensor<3>,
    /// Raw quaternions `[B·M, 4]` (not normalised).
    pub quaternion: Tensor<2>,
    /// Translations `[B·M, 3]`, centred cloud frame, metres.
    pub translation: Tensor<2>,
}

impl Ien {
    /// A freshly initialised network.
    pub fn new(cfg: &IenConfig, device: &Device) -> Self {
        let (in_features, head_in) = match cfg.entry {
            LatentEntry::PerPoint => (cfg.latent, cfg.backbone.out_features()),
            LatentEntry::AfterBackbone => (0, cfg.backbone.out_features() + cfg.latent),
        };
        Self {
            backbone: Backbone::new(&cfg.backbone, in_features, device),
            streams: Stream::per_task(head_in, &cfg.head, 7, device),
        }
    }

    /// The backbone's feature `[B, F]` of each cloud (latent after the backbone only: with the
    /// latent per point there is no latent-free feature).
    pub fn features(
        &self,
        cfg: &IenConfig,
        clouds: &[Vec<[f32; 3]>],
        device: &Device,
    ) -> Tensor<2> {
        let p = cfg.backbone.plan(clouds);
        self.backbone.forward(flat_xyz(clouds, device), None, &p)
    }

    /// Each cloud's backbone feature repeated for its `samples` latent samples: `[B · samples, F]`
    /// (latent after the backbone only).
    pub fn sample_features(
        &self,
        cfg: &IenConfig,
        clouds: &[Vec<[f32; 3]>],
        samples: usize,
        device: &Device,
    ) -> Tensor<2> {
        let feat = self.features(cfg, clouds, device);
        let [b, f] = feat.dims();
        feat.unsqueeze_dim::<3>(1)
            .expand([b, samples, f])
            .reshape([b * samples, f])
    }

    /// `task`'s stream on features `[R, F]` joined with latents `[R, L]` (latent after the
    /// backbone): `R` poses.
    pub fn decode(&self, feat: Tensor<2>, z: Tensor<2>, task: Task) -> PosePrediction {
        poses_of(self.streams[task.index()].forward(Tensor::cat(vec![feat, z], 1)))
    }

    /// Forward for `clouds` (centred, each `cfg.points` long) with latents `z` (`B · M · L`
    /// values, row-major) for `task`. Returns `B · M` poses.
    pub fn forward(
        &self,
        cfg: &IenConfig,
        clouds: &[Vec<[f32; 3]>],
        z: &[f32],
        samples: usize,
        task: Task,
        device: &Device,
    ) -> PosePrediction {
        let b = clouds.len();
        let l = cfg.latent;
        match cfg.entry {
            LatentEntry::AfterBackbone => {
                let feat = self.sample_features(cfg, clouds, samples, device);
                self.decode(feat, latent_tensor(z, b * samples, l, device), task)
            }
            LatentEntry::PerPoint => {
                // Each (cloud, sample) pair becomes its own cloud with z on every point.
                let stream = &self.streams[task.index()];
                let n = cfg.points;
                let rep: Vec<Vec<[f32; 3]>> = clouds
                    .iter()
                    .flat_map(|c| std::iter::repeat_n(c.clone(), samples))
                    .collect();
                let p: Plan = cfg.backbone.plan(&rep);
                let mut zp = Vec::with_capacity(b * samples * n * l);
                for s in 0..b * samples {
                    for _ in 0..n {
                        zp.extend_from_slice(&z[s * l..(s + 1) * l]);
                    }
                }
                let zt = Tensor::<2>::from_data(TensorData::new(zp, [b * samples * n, l]), device);
                let feat = self.backbone.forward(flat_xyz(&rep, device), Some(zt), &p);
                poses_of(stream.forward(feat))
            }
        }
    }

    /// Propose `samples` grasps for each cloud with latents drawn from `seed` (from
    /// [`IenConfig::dist`]), as poses in the centred cloud frame.
    pub async fn propose(
        &self,
        cfg: &IenConfig,
        clouds: &[Vec<[f32; 3]>],
        samples: usize,
        task: Task,
        seed: u64,
        device: &Device,
    ) -> Vec<Vec<Isometry3<f32>>> {
        let chunk = match cfg.entry {
            LatentEntry::AfterBackbone => samples,
            LatentEntry::PerPoint => PER_POINT_CHUNK,
        };
        self.propose_in_chunks(cfg, clouds, samples, task, seed, chunk, device)
            .await
    }

    /// [`Ien::propose`] with at most `chunk` latent samples per cloud through the network at a
    /// time: the same grasps, with memory bounded by `chunk` instead of `samples`.
    #[allow(clippy::too_many_arguments)]
    async fn propose_in_chunks(
        &self,
        cfg: &IenConfig,
        clouds: &[Vec<[f32; 3]>],
        samples: usize,
        task: Task,
        seed: u64,
        chunk: usize,
        device: &Device,
    ) -> Vec<Vec<Isometry3<f32>>> {
        let l = cfg.latent;
        let z = cfg.draw_latents(clouds.len() * samples, seed);
        let chunk = chunk.max(1);
        let mut out: Vec<Vec<Isometry3<f32>>> = vec![Vec::with_capacity(samples); clouds.len()];
        for start in (0..samples).step_by(chunk) {
            let m = chunk.min(samples - start);
            // Cloud b's samples start..start + m, in the row-major order `forward` takes.
            let zc: Vec<f32> = (0..clouds.len())
                .flat_map(|b| &z[(b * samples + start) * l..(b * samples + start + m) * l])
                .copied()
                .collect();
            let part = isometries(
                self.forward(cfg, clouds, &zc, m, task, device),
                clouds.len(),
                m,
            )
            .await;
            for (all, p) in out.iter_mut().zip(part) {
                all.extend(p);
            }
        }
        out
    }
}

/// Latent samples per cloud that one forward pass of a per-point IEN takes at detection: it runs
/// PointNet++ once per sample, so 3,000 candidates at once would need tens of GB.
pub const PER_POINT_CHUNK: usize = 32;

/// A stream's raw outputs `[R, 7]` as poses: the quaternion biased to the identity, the
/// translation as is.
fn poses_of(head_out: Tensor<2>) -> PosePrediction {
    let rows = head_out.dims()[0];
    let quaternion = head_out
        .clone()
        .narrow(1, 0, 4)
        .add(identity_bias(rows, &head_out.device()));
    let translation = head_out.narrow(1, 4, 3);
    PosePrediction {
        rotation: quat_to_matrix(quaternion.clone()),
        quaternion,
        translation,
    }
}

/// Predictions for `clouds × samples` rows as isometries, per cloud (rows whose quaternion is
/// degenerate are left out).
pub async fn isometries(
    p: PosePrediction,
    clouds: usize,
    samples: usize,
) -> Vec<Vec<Isometry3<f32>>> {
    let rows = PoseRows::read(p).await;
    (0..clouds)
        .map(|b| {
            (0..samples)
                .filter_map(|m| rows.pose(b * samples + m))
                .collect()
        })
        .collect()
}

/// A prediction's rows read back from the device: raw quaternions and translations.
pub struct PoseRows {
    quaternion: Vec<f32>,
    translation: Vec<f32>,
}

impl PoseRows {
    /// Read `p`'s quaternions and translations.
    pub async fn read(p: PosePrediction) -> Self {
        Self {
            quaternion: super::read(p.quaternion).await,
            translation: super::read(p.translation).await,
        }
    }

    /// Row `r` as a pose; `None` past the end or for a degenerate quaternion.
    pub fn pose(&self, r: usize) -> Option<Isometry3<f32>> {
        let q = self.quaternion.get(r * 4..r * 4 + 4)?;
        let t = self.translation.get(r * 3..r * 3 + 3)?;
        let quat = UnitQuaternion::try_new(Quaternion::new(q[0], q[1], q[2], q[3]), 1e-9)?;
        Some(Isometry3::from_parts(
            Translation3::new(t[0], t[1], t[2]),
            quat,
        ))
    }
}

/// Latents (`rows · l` values, row-major) as a `[rows, l]` tensor.
pub fn latent_tensor(z: &[f32], rows: usize, l: usize, device: &Device) -> Tensor<2> {
    Tensor::<2>::from_data(TensorData::new(z.to_vec(), [rows, l]), device)
}

/// `n · l` latents uniform in [0, 1), deterministic for `seed`.
pub fn sample_latents(n: usize, l: usize, seed: u64) -> Vec<f32> {
    let mut r = SplitMix64::new(seed);
    (0..n * l).map(|_| r.next_f64() as f32).collect()
}

/// `n · l` standard normal values, deterministic for `seed`.
pub fn normal_latents(n: usize, l: usize, seed: u64) -> Vec<f32> {
    let mut r = SplitMix64::new(seed);
    (0..n * l).map(|_| r.normal() as f32).collect()
}

/// Adds (1, 0, 0, 0) so an untrained stream starts near the identity rotation rather than at a
/// degenerate zero quaternion.
fn identity_bias(rows: usize, device: &Device) -> Tensor<2> {
    let mut v = vec![0.0f32; rows * 4];
    for r in 0..rows {
        v[r * 4] = 1.0;
    }
    Tensor::<2>::from_data(TensorData::new(v, [rows, 4]), device)
}

/// Clouds flattened to a `[B·N, 3]` tensor.
pub fn flat_xyz(clouds: &[Vec<[f32; 3]>], device: &Device) -> Tensor<2> {
    let n: usize = clouds.iter().map(Vec::len).sum();
    let v: Vec<f32> = clouds.iter().flatten().flatten().copied().collect();
    Tensor::<2>::from_data(TensorData::new(v, [n, 3]), device)
}

/// A tiny IEN for unit tests: `points` points, one set-abstraction level of `centres` centres,
/// 16- and 32-wide features, latent 2.
#[cfg(test)]
pub(crate) fn tiny_config(points: usize, centres: usize, entry: LatentEntry) -> IenConfig {
    IenConfig {
        points,
        backbone: BackboneSpec {
            levels: vec![LevelSpec {
                centres,
                radius: 0.03,
                samples: 8,
            }],
            widths: vec![vec![16]],
            global: vec![32],
            extra_scales: Vec::new(),
        },
        latent: 2,
        entry,
        dist: LatentDist::Uniform,
        head: vec![32],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::block_on;
    use crate::rng::SplitMix64;

    fn cloud(n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                [
                    r.normal() as f32 * 0.04,
                    r.normal() as f32 * 0.04,
                    r.normal() as f32 * 0.04,
                ]
            })
            .collect()
    }

    fn tiny(entry: LatentEntry) -> IenConfig {
        tiny_config(128, 32, entry)
    }

    #[test]
    fn both_latent_entries_give_one_pose_per_sample() {
        let dev = Device::flex();
        for entry in [LatentEntry::AfterBackbone, LatentEntry::PerPoint] {
            let cfg = tiny(entry);
            let net = Ien::new(&cfg, &dev);
            let clouds = vec![cloud(128, 1), cloud(128, 2)];
            let poses = block_on(net.propose(&cfg, &clouds, 5, Task::Pour, 3, &dev));
            assert_eq!(poses.len(), 2);
            assert!(poses.iter().all(|p| p.len() == 5), "{entry:?}");
            // Different latents give different grasps.
            assert!(poses[0][0] != poses[0][1], "{entry:?}");
        }
    }

    #[test]
    fn proposing_in_chunks_gives_the_same_grasps_in_the_same_order() {
        let dev = Device::flex();
        let cfg = tiny(LatentEntry::PerPoint);
        let net = Ien::new(&cfg, &dev);
        let clouds = vec![cloud(128, 4), cloud(128, 5)];
        let at_once = block_on(net.propose_in_chunks(&cfg, &clouds, 7, Task::Grasp, 9, 7, &dev));
        let chunked = block_on(net.propose_in_chunks(&cfg, &clouds, 7, Task::Grasp, 9, 3, &dev));
        assert_eq!(chunked.len(), 2);
        for (a, c) in at_once.iter().zip(&chunked) {
            assert_eq!((a.len(), c.len()), (7, 7));
            for (x, y) in a.iter().zip(c) {
                assert!(
                    (x.translation.vector - y.translation.vector).norm() < 1e-5
                        && x.rotation.angle_to(&y.rotation) < 1e-4,
                    "{x} vs {y}"
                );
            }
        }
    }

    #[test]
    fn latents_come_from_the_configured_distribution() {
        let n = 4000;
        let u = LatentDist::Uniform.draw(n, 2, 7);
        let g = LatentDist::Normal.draw(n, 2, 7);
        assert_eq!((u.len(), g.len()), (2 * n, 2 * n));
        assert!(u.iter().all(|v| (0.0..1.0).contains(v)));
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        let var = |v: &[f32]| {
            let m = mean(v);
            v.iter().map(|x| (x - m).powi(2)).sum::<f32>() / v.len() as f32
        };
        assert!((mean(&u) - 0.5).abs() < 0.02 && (var(&u) - 1.0 / 12.0).abs() < 0.01);
        assert!(mean(&g).abs() < 0.05 && (var(&g) - 1.0).abs() < 0.08);
        assert!(
            g.iter().any(|v| *v < 0.0),
            "normal latents take negative values"
        );
        // Proposing draws from the config's distribution: one network, two configs.
        let dev = Device::flex();
        let cfg = tiny(LatentEntry::AfterBackbone);
        let normal = IenConfig {
            dist: LatentDist::Normal,
            ..cfg.clone()
        };
        let net = Ien::new(&cfg, &dev);
        let clouds = vec![cloud(128, 3)];
        let direct = |z: Vec<f32>| {
            block_on(isometries(
                net.forward(&cfg, &clouds, &z, 6, Task::Wrap, &dev),
                1,
                6,
            ))
        };
        let from_normal = block_on(net.propose(&normal, &clouds, 6, Task::Wrap, 11, &dev));
        assert_eq!(from_normal, direct(normal_latents(6, 2, 11)));
        let from_uniform = block_on(net.propose(&cfg, &clouds, 6, Task::Wrap, 11, &dev));
        assert_eq!(from_uniform, direct(sample_latents(6, 2, 11)));
        assert_ne!(from_normal, from_uniform);
    }
}
