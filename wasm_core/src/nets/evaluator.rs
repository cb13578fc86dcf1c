//! The grasp evaluation network: scores how likely a grasp on a cloud succeeds, in [0, 1].
//!
//! Its input is a set of points with a 0/1 "is gripper" channel: the object's points and the
//! gripper's points, through a PointNet++ backbone, then FC layers and a sigmoid.
//! - [`EvaluatorInput::Full`], the paper's: the whole cloud plus the gripper's points placed at the
//!   grasp, in the cloud frame.
//! - [`EvaluatorInput::Local`], the lite config's: only the object points nearest the grasp's
//!   middle point, expressed in the gripper frame, plus the gripper's points there — what decides a
//!   grasp is what lies between and around the fingers, and this input is 10× smaller.

use super::ien::flat_xyz;
use super::pointnet2::{Backbone, BackboneSpec, SharedMlp};
use crate::grasp::panda;
use crate::preprocess::KdTree;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::sigmoid;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Isometry3, Point3};

/// What the evaluator looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvaluatorInput {
    /// The whole cloud and the gripper, cloud frame (the paper).
    Full,
    /// The object points nearest the grasp, gripper frame (lite).
    Local {
        /// Object points kept.
        neighbours: usize,
    },
}

/// Sizes of an evaluator.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluatorConfig {
    /// What it looks at.
    pub input: EvaluatorInput,
    /// Gripper points added.
    pub gripper_points: usize,
    /// The backbone over object ⊕ gripper points.
    pub backbone: BackboneSpec,
    /// FC widths after the backbone (a final 1-wide layer and the sigmoid follow).
    pub fc: Vec<usize>,
}

impl EvaluatorConfig {
    /// The paper's: full cloud, PointNet++, FC 1024-512-256.
    pub fn paper() -> Self {
        Self {
            input: EvaluatorInput::Full,
            gripper_points: 256,
            backbone: BackboneSpec::authors(vec![256, 512, 1024]),
            fc: vec![1024, 512, 256],
        }
    }

    /// Lite: 128 nearest object points in the gripper frame, 64 gripper points, a PointNet.
    pub fn lite() -> Self {
        Self {
            input: EvaluatorInput::Local { neighbours: 128 },
            gripper_points: 64,
            backbone: BackboneSpec {
                levels: vec![],
                widths: vec![],
                global: vec![64, 128, 256],
                extra_scales: Vec::new(),
            },
            fc: vec![128, 64],
        }
    }
}

/// The grasp evaluation network.
#[derive(Module, Debug)]
pub struct Evaluator {
    backbone: Backbone,
    fc: SharedMlp,
    out: Linear,
}

/// Scale applied to gripper-frame coordinates so they are of order 1.
const LOCAL_SCALE: f32 = 10.0;

impl Evaluator {
    /// A freshly initialised network.
    pub fn new(cfg: &EvaluatorConfig, device: &Device) -> Self {
        let f = cfg.backbone.out_features();
        let last = cfg.fc.last().copied().unwrap_or(f);
        Self {
            backbone: Backbone::new(&cfg.backbone, 1, device),
            fc: SharedMlp::new(f, &cfg.fc, device),
            out: LinearConfig::new(last, 1).init(device),
        }
    }

    /// The object points nearest grasp `g`'s middle point, in its gripper frame (scaled by
    /// [`LOCAL_SCALE`]), padded to `neighbours` by repeating the last one.
    fn local_points(
        tree: &KdTree,
        cloud: &[[f32; 3]],
        g: &Isometry3<f32>,
        neighbours: usize,
    ) -> Vec<[f32; 3]> {
        let m = g * Point3::from(panda::MIDDLE_POINT);
        let inv = g.inverse();
        let mut v: Vec<[f32; 3]> = tree
            .nearest(&[m.x, m.y, m.z], neighbours)
            .iter()
            .map(|(i, _)| {
                let q = inv * Point3::from(cloud[*i]);
                [q.x * LOCAL_SCALE, q.y * LOCAL_SCALE, q.z * LOCAL_SCALE]
            })
            .collect();
        // Pad small clouds by repeating, so every set has the same size.
        while v.len() < neighbours {
            v.push(v.last().copied().unwrap_or([0.0; 3]));
        }
        v
    }

    /// The gripper's points in the frame the network sees them in for the identity grasp: the
    /// gripper frame, scaled by [`LOCAL_SCALE`] for [`EvaluatorInput::Local`] (the same for
    /// every grasp); for [`EvaluatorInput::Full`] each grasp then places them in the cloud.
    fn gripper_points(cfg: &EvaluatorConfig) -> Vec<[f32; 3]> {
        let gripper = panda::gripper_cloud(panda::MAX_WIDTH, cfg.gripper_points, 7);
        match cfg.input {
            EvaluatorInput::Local { .. } => {
                gripper.iter().map(|p| p.map(|v| v * LOCAL_SCALE)).collect()
            }
            EvaluatorInput::Full => gripper,
        }
    }

    /// The point sets (xyz and channel) the network sees for `grasps` on `cloud` (centred):
    /// each grasp's object points (channel 0), then the gripper's (channel 1).
    pub fn inputs(
        cfg: &EvaluatorConfig,
        cloud: &[[f32; 3]],
        grasps: &[Isometry3<f32>],
    ) -> (Vec<Vec<[f32; 3]>>, Vec<f32>) {
        let gripper = Self::gripper_points(cfg);
        let tree = KdTree::new(cloud);
        let mut sets = Vec::with_capacity(grasps.len());
        let mut channel = Vec::new();
        for g in grasps {
            let pts = match cfg.input {
                EvaluatorInput::Local { neighbours } => {
                    let mut pts = Self::local_points(&tree, cloud, g, neighbours);
                    pts.extend_from_slice(&gripper);
                    pts
                }
                EvaluatorInput::Full => {
                    let mut pts = cloud.to_vec();
                    pts.extend(gripper.iter().map(|p| {
                        let q = g * Point3::from(*p);
                        [q.x, q.y, q.z]
                    }));
                    pts
                }
            };
            channel.extend(std::iter::repeat_n(0.0, pts.len() - gripper.len()));
            channel.extend(std::iter::repeat_n(1.0, gripper.len()));
            sets.push(pts);
        }
        (sets, channel)
    }

    /// Logits `[G]` for `grasps` on `cloud` (centred).
    ///
    /// For the lite input (local points, a backbone without grouped levels) the gripper's
    /// points are the same for every grasp, so their part of the max-pool is computed once and
    /// only the object points run per grasp: the same function as `logits_joint`, a
    /// third of the work.
    pub fn logits(
        &self,
        cfg: &EvaluatorConfig,
        cloud: &[[f32; 3]],
        grasps: &[Isometry3<f32>],
        device: &Device,
    ) -> Tensor<1> {
        match cfg.input {
            EvaluatorInput::Local { neighbours }
                if cfg.backbone.levels.is_empty() && !grasps.is_empty() =>
            {
                let g = grasps.len();
                let tree = KdTree::new(cloud);
                let objects: Vec<f32> = grasps
                    .iter()
                    .flat_map(|grasp| Self::local_points(&tree, cloud, grasp, neighbours))
                    .flat_map(|[x, y, z]| [x, y, z, 0.0])
                    .collect();
                let objects =
                    Tensor::<3>::from_data(TensorData::new(objects, [g, neighbours, 4]), device);
                let gripper: Vec<f32> = Self::gripper_points(cfg)
                    .into_iter()
                    .flat_map(|[x, y, z]| [x, y, z, 1.0])
                    .collect();
                let m = gripper.len() / 4;
                let gripper = Tensor::<3>::from_data(TensorData::new(gripper, [1, m, 4]), device);
                let feat = Tensor::cat(
                    vec![
                        self.backbone.pool_points(objects),
                        self.backbone.pool_points(gripper).expand([g as i64, 1, -1]),
                    ],
                    1,
                )
                .max_dim(1)
                .reshape([g as i64, -1]);
                self.out.forward(self.fc.forward(feat)).reshape([g])
            }
            _ => self.logits_joint(cfg, cloud, grasps, device),
        }
    }

    /// Logits `[G]` with every grasp's object and gripper points through the backbone together
    /// ([`Self::inputs`]): the paper's input, and the reference for [`Self::logits`].
    fn logits_joint(
        &self,
        cfg: &EvaluatorConfig,
        cloud: &[[f32; 3]],
        grasps: &[Isometry3<f32>],
        device: &Device,
    ) -> Tensor<1> {
        let (sets, channel) = Self::inputs(cfg, cloud, grasps);
        let n = channel.len();
        let ch = Tensor::<2>::from_data(TensorData::new(channel, [n, 1]), device);
        let p = cfg.backbone.plan(&sets);
        let feat = self.backbone.forward(flat_xyz(&sets, device), Some(ch), &p);
        let g = grasps.len();
        self.out.forward(self.fc.forward(feat)).reshape([g])
    }

    /// Success probabilities for `grasps` on `cloud` (centred), scored [`score_chunk`]`(cfg)`
    /// grasps at a time so that memory does not grow with the candidates.
    pub async fn score(
        &self,
        cfg: &EvaluatorConfig,
        cloud: &[[f32; 3]],
        grasps: &[Isometry3<f32>],
        device: &Device,
    ) -> Vec<f32> {
        self.score_in_chunks(cfg, cloud, grasps, score_chunk(cfg), device)
            .await
    }

    async fn score_in_chunks(
        &self,
        cfg: &EvaluatorConfig,
        cloud: &[[f32; 3]],
        grasps: &[Isometry3<f32>],
        chunk: usize,
        device: &Device,
    ) -> Vec<f32> {
        let mut out = Vec::with_capacity(grasps.len());
        for part in grasps.chunks(chunk.max(1)) {
            out.extend(super::read(sigmoid(self.logits(cfg, cloud, part, device))).await);
        }
        out
    }
}

/// Grasps the evaluator scores in one pass: 1,024 for the lite input (each grasp's 128 nearest
/// points), 32 when every grasp takes the whole cloud through PointNet++ (the paper's: at 3,000
/// candidates at once that pass needed 19 GB here).
pub fn score_chunk(cfg: &EvaluatorConfig) -> usize {
    match cfg.input {
        EvaluatorInput::Local { .. } if cfg.backbone.levels.is_empty() => 1024,
        _ => 32,
    }
}

/// Binary cross-entropy with logits, mean over the batch: `labels` are 0/1.
pub fn bce_with_logits(logits: Tensor<1>, labels: Tensor<1>) -> Tensor<1> {
    bce_terms(logits, labels).mean()
}

/// The binary cross-entropy of each logit against its label in [0, 1], element-wise (the terms
/// [`bce_with_logits`] averages).
pub fn bce_terms<const D: usize>(logits: Tensor<D>, labels: Tensor<D>) -> Tensor<D> {
    // max(x, 0) − x·y + log(1 + exp(−|x|)), the numerically stable form.
    let relu = logits.clone().clamp_min(0.0);
    let softplus = logits.clone().abs().neg().exp().add_scalar(1.0).log();
    relu - logits * labels + softplus
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::{block_on, read};

    #[test]
    fn scores_are_probabilities_for_each_grasp() {
        let dev = Device::flex();
        let cloud: Vec<[f32; 3]> = (0..200).map(|i| [0.001 * i as f32, 0.0, 0.0]).collect();
        let grasps = vec![
            Isometry3::translation(0.0, 0.0, -0.09),
            Isometry3::translation(0.1, 0.0, -0.09),
        ];
        for cfg in [EvaluatorConfig::lite(), EvaluatorConfig::paper()] {
            let net = Evaluator::new(&cfg, &dev);
            let s = block_on(net.score(&cfg, &cloud, &grasps, &dev));
            assert_eq!(s.len(), 2);
            assert!(s.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn scoring_in_chunks_gives_the_same_scores_in_the_same_order() {
        let dev = Device::flex();
        let cloud: Vec<[f32; 3]> = (0..200)
            .map(|i| [0.001 * i as f32, 0.0005 * (i % 7) as f32, 0.0])
            .collect();
        let grasps: Vec<Isometry3<f32>> = (0..5)
            .map(|i| Isometry3::translation(0.02 * i as f32, 0.0, -0.09))
            .collect();
        for cfg in [EvaluatorConfig::lite(), EvaluatorConfig::paper()] {
            let net = Evaluator::new(&cfg, &dev);
            let once = block_on(net.score_in_chunks(&cfg, &cloud, &grasps, 5, &dev));
            let parts = block_on(net.score_in_chunks(&cfg, &cloud, &grasps, 2, &dev));
            assert_eq!(once.len(), 5);
            for (a, b) in once.iter().zip(&parts) {
                assert!((a - b).abs() < 1e-5, "{once:?} vs {parts:?}");
            }
        }
    }

    #[test]
    fn the_lite_gripper_pooled_once_gives_the_joint_logits() {
        let dev = Device::flex();
        let mut rng = crate::rng::SplitMix64::new(3);
        let cloud: Vec<[f32; 3]> = (0..300)
            .map(|_| [0.05, 0.03, 0.04].map(|s| s * rng.normal() as f32))
            .collect();
        // Grasps about the cloud, turned every which way.
        let grasps: Vec<Isometry3<f32>> = (0..6)
            .map(|i| {
                let axis = nalgebra::Vector3::new(0.3, 1.0 - 0.2 * i as f32, 0.5);
                Isometry3::new(
                    nalgebra::Vector3::new(0.01 * i as f32, -0.02, -0.1 + 0.03 * i as f32),
                    axis.normalize() * (0.4 * i as f32),
                )
            })
            .collect();
        let cfg = EvaluatorConfig::lite();
        let net = Evaluator::new(&cfg, &dev);
        // The whole cloud (every grasp's 128 nearest points are real ones), then a small one
        // (every set padded by repeating its last point).
        for points in [&cloud[..], &cloud[..40]] {
            let split = block_on(read(net.logits(&cfg, points, &grasps, &dev)));
            let joint = block_on(read(net.logits_joint(&cfg, points, &grasps, &dev)));
            assert_eq!(split.len(), grasps.len());
            assert_eq!(joint.len(), grasps.len());
            for (a, b) in split.iter().zip(&joint) {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "{} points: {split:?} vs {joint:?}",
                    points.len()
                );
            }
        }
    }

    #[test]
    fn bce_matches_the_formula() {
        let dev = Device::flex();
        let x = Tensor::<1>::from_data(TensorData::new(vec![2.0f32, -1.0], [2]), &dev);
        let y = Tensor::<1>::from_data(TensorData::new(vec![1.0f32, 0.0], [2]), &dev);
        let got: f32 = bce_with_logits(x, y).into_scalar();
        let want = ((1.0 + (-2.0f32).exp()).ln() + (1.0 + (-1.0f32).exp()).ln() + 0.0) / 2.0;
        // second term: label 0, x = −1: relu 0 − 0 + log(1 + e^{−1}).
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    }
}
