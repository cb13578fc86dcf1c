//! The visual affordance network: a per-point, per-task heatmap `H ∈ [0,1]^{N×7}` over a cloud.
//!
//! Three feature streams, each switchable for the paper's ablation (Table "visual ablation"):
//! - point features (PointNet): shared MLP `Conv(64, 128, 256)` per point ⊕ its max-pooled global;
//! - edge features (DGCNN): one `EdgeConv(64)` over each point's k nearest neighbours
//!   (`MLP([x_i, x_j − x_i])`, max over j), then `MLP(512)` max-pooled to a global, both kept;
//! - multi-head self-attention `MHSA(64, 128)`: a 64-d embedding of each point attends to the
//!   cloud. The paper's config attends to every point; lite attends to `keys` farthest-point
//!   samples of the cloud (queries stay every point), which makes it `N·K` instead of `N²`.
//!
//! The streams are concatenated per point and decoded by an MLP to one logit per task; the heatmap
//! is its sigmoid. Clouds enter centred (metres) and are scaled to unit radius inside, as 3D
//! AffordanceNet normalises its shapes. Training loss: `0.4·CE + 0.6·Dice` ([`affordance_loss`]).

use crate::grasp::Task;
use crate::preprocess::descriptors::{point_descriptors, principal_axes, DESCRIPTORS};
use crate::preprocess::{farthest_point_sampling, KdTree};
use crate::rng::SplitMix64;
use burn::module::Module;
use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::tensor::activation::{relu, sigmoid, softmax};
use burn::tensor::{Device, Int, Tensor, TensorData};

/// Tasks the heatmap has a column for, in [`Task::ALL`] order.
pub const TASKS: usize = Task::ALL.len();

/// Which feature streams the network has, and their sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct AffordanceNetConfig {
    /// Points per cloud.
    pub points: usize,
    /// PointNet widths (`None`: no point stream).
    pub point: Option<Vec<usize>>,
    /// EdgeConv stream (`None`: no edge stream).
    pub edge: Option<EdgeSpec>,
    /// Self-attention stream (`None`: no attention).
    pub attention: Option<AttentionSpec>,
    /// Decoder MLP widths (a final `TASKS`-wide layer follows).
    pub decoder: Vec<usize>,
    /// Turn each cloud into its principal axes (signs fixed by the third moment) before the
    /// network, so that the randomly rotated views all arrive in one pose family.
    pub principal_axes: bool,
    /// Also feed the point and attention streams each point's rotation-invariant shape
    /// descriptors ([`point_descriptors`] over this many neighbours); `None`: coordinates only,
    /// as the paper.
    pub descriptors: Option<usize>,
    /// Sensor noise added to a cloud before its heatmap is painted (inference only; training
    /// views carry the renderer's own noise). `None`: the cloud as it comes.
    pub sensor_noise: Option<SensorNoise>,
}

/// Matching a cloud's noise to the training views': the renderer jitters each view's depth by
/// `σ = 2 mm·u²`, and a network trained on such views reads an over-smooth capture (the Mech-Mind
/// camera's smoothed depth) as a different object; its heat goes cold. [`AffordanceNet::heat`]
/// therefore paints `passes` copies of each cloud, each with its own seeded Gaussian noise of
/// `sigma` metres per coordinate, and averages their heatmaps. Deterministic: the same cloud gets
/// the same heat, natively and in wasm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Standard deviation per coordinate, metres.
    pub sigma: f32,
    /// Noisy copies whose heatmaps are averaged (each costs one more cloud in the batch).
    pub passes: usize,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            sigma: 0.001,
            passes: 2,
            seed: 0x5e_4503,
        }
    }
}

impl SensorNoise {
    /// `self`, unless it adds nothing (σ = 0 or no copies).
    pub fn active(self) -> Option<Self> {
        (self.sigma > 0.0 && self.passes > 0).then_some(self)
    }

    /// `cloud` with this noise's copy `pass` added.
    pub fn apply(&self, cloud: &[[f32; 3]], pass: usize) -> Vec<[f32; 3]> {
        let mut rng =
            SplitMix64::new(self.seed ^ (pass as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let s = f64::from(self.sigma);
        cloud
            .iter()
            .map(|p| p.map(|v| v + (s * rng.normal()) as f32))
            .collect()
    }
}

/// The EdgeConv stream's sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeSpec {
    /// Neighbours per point.
    pub k: usize,
    /// EdgeConv output width.
    pub width: usize,
    /// The per-point MLP before the global max-pool.
    pub global: usize,
}

/// The attention stream's sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttentionSpec {
    /// Embedding width fed to the attention.
    pub embed: usize,
    /// Attention width (split across the heads).
    pub width: usize,
    /// Heads.
    pub heads: usize,
    /// Points attended to: `None` every point (paper), `Some(k)` k farthest-point samples.
    pub keys: Option<usize>,
}

impl AffordanceNetConfig {
    /// The paper's: 2048 points, Conv(64,128,256) ∥ EdgeConv(64)+MLP(512) ∥ MHSA(64,128) over every
    /// point, decoder 512-256-128.
    pub fn paper() -> Self {
        Self {
            points: 2048,
            point: Some(vec![64, 128, 256]),
            edge: Some(EdgeSpec {
                k: 20,
                width: 64,
                global: 512,
            }),
            attention: Some(AttentionSpec {
                embed: 64,
                width: 128,
                heads: 4,
                keys: None,
            }),
            decoder: vec![512, 256, 128],
            principal_axes: true,
            descriptors: None,
            sensor_noise: None,
        }
    }

    /// Lite: the same streams, 16 neighbours, attention to 256 farthest-point samples, decoder
    /// 256-128, and rotation-invariant shape descriptors (16 neighbours) beside the coordinates.
    pub fn lite() -> Self {
        Self {
            descriptors: Some(16),
            edge: Some(EdgeSpec {
                k: 16,
                width: 64,
                global: 512,
            }),
            attention: Some(AttentionSpec {
                embed: 64,
                width: 128,
                heads: 4,
                keys: Some(256),
            }),
            decoder: vec![256, 128],
            ..Self::paper()
        }
    }

    /// `self` with its sensor noise changed: `sigma_mm` millimetres (0 turns it off) and
    /// `passes` copies. `None` keeps that part as it is; when the config had no noise, the other
    /// part starts from [`SensorNoise::default`].
    pub fn with_sensor_noise(mut self, sigma_mm: Option<f32>, passes: Option<usize>) -> Self {
        if sigma_mm.is_none() && passes.is_none() {
            return self;
        }
        let mut n = self.sensor_noise.unwrap_or_default();
        if let Some(mm) = sigma_mm {
            n.sigma = mm / 1000.0;
        }
        if let Some(k) = passes {
            n.passes = k;
        }
        self.sensor_noise = n.active();
        self
    }

    /// `self` with only the chosen streams (the ablation's variants). With none chosen the point
    /// stream stays, as a network needs one.
    pub fn with_streams(mut self, point: bool, edge: bool, attention: bool) -> Self {
        if !point && (edge || attention) {
            self.point = None;
        }
        if !edge {
            self.edge = None;
        }
        if !attention {
            self.attention = None;
        }
        self
    }

    /// A short name of the streams present, e.g. `point+edge+mhsa`.
    pub fn streams_name(&self) -> String {
        let mut v = Vec::new();
        if self.point.is_some() {
            v.push("point");
        }
        if self.edge.is_some() {
            v.push("edge");
        }
        if self.attention.is_some() {
            v.push("mhsa");
        }
        v.join("+")
    }

    fn feature_width(&self) -> usize {
        let p = self
            .point
            .as_ref()
            .and_then(|w| w.last())
            .map_or(0, |w| 2 * w);
        let e = self.edge.map_or(0, |e| e.width + e.global);
        let a = self.attention.map_or(0, |a| a.width);
        p + e + a
    }
}

/// `points` expressed in their principal axes (largest variance first) about their mean, each
/// axis' sign chosen so the third moment along it is positive: the same shape in any rotation maps
/// to (nearly) the same coordinates.
pub fn principal_frame(points: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let Some((mean, axes)) = principal_axes(points) else {
        return Vec::new();
    };
    points
        .iter()
        .map(|p| {
            let d = nalgebra::Vector3::from(*p) - mean;
            [d.dot(&axes[0]), d.dot(&axes[1]), d.dot(&axes[2])]
        })
        .collect()
}

/// A per-point MLP with layer normalisation: `Linear → LayerNorm → ReLU` per layer. The
/// normalisation keeps every point's features on one scale, which the randomly rotated,
/// unit-scaled views need for the per-point pathway to learn (without it the heat collapses to
/// per-task base rates).
#[derive(Module, Debug)]
pub struct NormMlp {
    layers: Vec<(Linear, LayerNorm)>,
}

impl NormMlp {
    /// Layers `input → widths[0] → … → widths[last]`.
    pub fn new(input: usize, widths: &[usize], device: &Device) -> Self {
        let mut layers = Vec::with_capacity(widths.len());
        let mut d = input;
        for &w in widths {
            layers.push((
                LinearConfig::new(d, w).init(device),
                LayerNormConfig::new(w).init(device),
            ));
            d = w;
        }
        Self { layers }
    }

    /// Apply every layer.
    pub fn forward<const D: usize>(&self, x: Tensor<D>) -> Tensor<D> {
        self.forward_from(0, x)
    }

    /// Apply the layers from `first` on.
    fn forward_from<const D: usize>(&self, first: usize, mut x: Tensor<D>) -> Tensor<D> {
        for (l, n) in self.layers.iter().skip(first) {
            x = relu(n.forward(l.forward(x)));
        }
        x
    }

    /// [`NormMlp::forward`] of the channel concatenation of `parts` over `n` points, a
    /// [`Part::Cloud`] standing for its row repeated to every point, without building that
    /// concatenation: the first layer's weight is split by rows, and a per-cloud part's product
    /// is taken once per cloud and broadcast to the points. The same function, up to float
    /// summation order; with `B·N` points and wide per-cloud parts (the streams' max-pooled
    /// globals) it saves most of the first layer's work, forward and backward.
    pub fn forward_parts(&self, parts: Vec<Part>, b: usize, n: usize) -> Tensor<3> {
        let Some((first, norm)) = self.layers.first() else {
            let full = parts.into_iter().map(|p| p.at_points(n)).collect();
            return Tensor::cat(full, 2);
        };
        let w = first.weight.val();
        let out = w.dims()[1];
        let (mut row, mut per_point, mut per_cloud) = (0, None::<Tensor<3>>, None::<Tensor<3>>);
        for part in parts {
            let (t, acc) = match part {
                Part::Point(t) => (t, &mut per_point),
                Part::Cloud(t) => (t, &mut per_cloud),
            };
            let [tb, _, c] = t.dims();
            let wp = w.clone().slice(row..row + c).reshape([1, c, out]);
            row += c;
            let y = t.matmul(wp.expand([tb, c, out]));
            *acc = Some(match acc.take() {
                Some(a) => a + y,
                None => y,
            });
        }
        let mut x = match (per_point, per_cloud) {
            (Some(p), Some(c)) => {
                let dims = p.dims();
                p + c.expand(dims)
            }
            (Some(p), None) => p,
            (None, Some(c)) => c.expand([b, n, out]),
            // No input channels: the layer is its bias.
            (None, None) => Tensor::zeros([b, n, out], &w.device()),
        };
        if let Some(bias) = &first.bias {
            let dims = x.dims();
            x = x + bias.val().reshape([1, 1, out]).expand(dims);
        }
        self.forward_from(1, relu(norm.forward(x)))
    }
}

/// One part of a decoder's input ([`NormMlp::forward_parts`]).
#[derive(Debug, Clone)]
pub enum Part {
    /// Per point, `[B, N, C]`.
    Point(Tensor<3>),
    /// Per cloud, `[B, 1, C]`: the same row at every point.
    Cloud(Tensor<3>),
}

impl Part {
    /// The part at every one of `n` points, `[B, N, C]`.
    pub fn at_points(self, n: usize) -> Tensor<3> {
        match self {
            Part::Point(t) => t,
            Part::Cloud(t) => t.repeat_dim(1, n),
        }
    }
}

/// CPU-side indices for a batch: each point's neighbours and each cloud's attention keys, global
/// into the batch's flattened points.
#[derive(Debug, Clone, PartialEq)]
pub struct AffordancePlan {
    /// Clouds.
    pub batch: usize,
    /// Points per cloud.
    pub points: usize,
    /// Unit-radius clouds flattened, `B·N·3`.
    pub xyz: Vec<f32>,
    /// `B·N·k` neighbour indices (empty without an edge stream).
    pub neighbours: Vec<i64>,
    /// `B·K` key indices (empty when attending to every point).
    pub keys: Vec<i64>,
    /// `B·N·DESCRIPTORS` shape descriptors (empty without them).
    pub descriptors: Vec<f32>,
}

impl AffordancePlan {
    /// Plan `clouds` (centred, each `cfg.points` long).
    pub fn new(cfg: &AffordanceNetConfig, clouds: &[Vec<[f32; 3]>]) -> Self {
        let batch = clouds.len();
        let points = clouds.first().map_or(0, Vec::len);
        let mut xyz = Vec::with_capacity(batch * points * 3);
        let mut neighbours = Vec::new();
        let mut keys = Vec::new();
        let mut descriptors = Vec::new();
        for (b, cloud) in clouds.iter().enumerate() {
            let r = cloud
                .iter()
                .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
                .fold(0.0f32, f32::max);
            let s = if r > 0.0 { 1.0 / r } else { 1.0 };
            let scaled: Vec<[f32; 3]> = cloud.iter().map(|p| p.map(|v| v * s)).collect();
            if let Some(k) = cfg.descriptors {
                descriptors.extend(point_descriptors(&scaled, k).into_iter().flatten());
            }
            if cfg.principal_axes {
                xyz.extend(principal_frame(&scaled).into_iter().flatten());
            } else {
                xyz.extend(scaled.into_iter().flatten());
            }
            let base = (b * points) as i64;
            if let Some(e) = cfg.edge {
                let tree = KdTree::new(cloud);
                let k = e.k.min(points);
                for p in cloud {
                    let nn = tree.nearest(p, k);
                    neighbours.extend(nn.iter().map(|(i, _)| base + *i as i64));
                    // Pad (tiny clouds) by repeating the last neighbour.
                    let last = nn.last().map_or(base, |(i, _)| base + *i as i64);
                    neighbours.extend(std::iter::repeat_n(last, e.k - nn.len()));
                }
            }
            if let Some(AttentionSpec { keys: Some(k), .. }) = cfg.attention {
                let idx = farthest_point_sampling(cloud, k.min(points), 0);
                keys.extend(idx.iter().map(|&i| base + i as i64));
                let last = idx.last().map_or(base, |&i| base + i as i64);
                keys.extend(std::iter::repeat_n(last, k - idx.len()));
            }
        }
        Self {
            batch,
            points,
            xyz,
            neighbours,
            keys,
            descriptors,
        }
    }
}

impl AffordancePlan {
    /// Negate the chosen axes of cloud `b`'s network coordinates: the principal frame's axis signs
    /// are ambiguous for near-symmetric shapes, so training flips them at random and the network
    /// learns not to rely on them. Neighbourhoods are unchanged (a reflection keeps distances).
    pub fn flip_axes(&mut self, b: usize, flips: [bool; 3]) {
        let n = self.points;
        if let Some(rows) = self.xyz.get_mut(b * n * 3..(b + 1) * n * 3) {
            for p in rows.chunks_exact_mut(3) {
                for k in 0..3 {
                    if flips[k] {
                        p[k] = -p[k];
                    }
                }
            }
        }
    }
}

/// The EdgeConv stream.
#[derive(Module, Debug)]
pub struct EdgeStream {
    conv: NormMlp,
    global: NormMlp,
}

/// The attention stream.
#[derive(Module, Debug)]
pub struct AttentionStream {
    embed: Linear,
    query: Linear,
    key: Linear,
    value: Linear,
    out: Linear,
}

/// The visual affordance network.
#[derive(Module, Debug)]
pub struct AffordanceNet {
    point: Option<NormMlp>,
    edge: Option<EdgeStream>,
    attention: Option<AttentionStream>,
    decoder: NormMlp,
    head: Linear,
}

fn ints(v: &[i64], device: &Device) -> Tensor<1, Int> {
    Tensor::<1, Int>::from_data(TensorData::new(v.to_vec(), [v.len()]), device)
}

/// Max over the points of `[B, N, C]`: the cloud's global feature, `[B, 1, C]`.
fn global_of(x: Tensor<3>) -> Part {
    Part::Cloud(x.max_dim(1))
}

impl AffordanceNet {
    /// A freshly initialised network.
    pub fn new(cfg: &AffordanceNetConfig, device: &Device) -> Self {
        let input = 3 + cfg.descriptors.map_or(0, |_| DESCRIPTORS);
        let point = cfg.point.as_ref().map(|w| NormMlp::new(input, w, device));
        let edge = cfg.edge.map(|e| EdgeStream {
            conv: NormMlp::new(6, &[e.width], device),
            global: NormMlp::new(e.width, &[e.global], device),
        });
        let attention = cfg.attention.map(|a| AttentionStream {
            embed: LinearConfig::new(input, a.embed).init(device),
            query: LinearConfig::new(a.embed, a.width).init(device),
            key: LinearConfig::new(a.embed, a.width).init(device),
            value: LinearConfig::new(a.embed, a.width).init(device),
            out: LinearConfig::new(a.width, a.width).init(device),
        });
        let f = cfg.feature_width();
        let last = cfg.decoder.last().copied().unwrap_or(f);
        Self {
            point,
            edge,
            attention,
            decoder: NormMlp::new(f, &cfg.decoder, device),
            head: LinearConfig::new(last, TASKS).init(device),
        }
    }

    /// Logits `[B, N, TASKS]` for a planned batch.
    pub fn forward(
        &self,
        cfg: &AffordanceNetConfig,
        plan: &AffordancePlan,
        device: &Device,
    ) -> Tensor<3> {
        let (b, n) = (plan.batch, plan.points);
        let xyz = Tensor::<1>::from_data(TensorData::new(plan.xyz.clone(), [b * n * 3]), device)
            .reshape([b, n, 3]);
        // Per-point input of the point and attention streams: coordinates ⊕ descriptors.
        let input = if plan.descriptors.is_empty() {
            xyz.clone()
        } else {
            let d = Tensor::<1>::from_data(
                TensorData::new(plan.descriptors.clone(), [plan.descriptors.len()]),
                device,
            )
            .reshape([b, n, DESCRIPTORS]);
            Tensor::cat(vec![xyz.clone(), d], 2)
        };
        let mut feats = Vec::new();
        if let Some(p) = &self.point {
            let f = p.forward(input.clone());
            feats.push(global_of(f.clone()));
            feats.push(Part::Point(f));
        }
        if let (Some(e), Some(spec)) = (&self.edge, cfg.edge) {
            let flat = xyz.clone().reshape([b * n, 3]);
            let k = spec.k;
            let xj = flat
                .clone()
                .select(0, ints(&plan.neighbours, device))
                .reshape([b * n, k, 3]);
            let xi = flat.reshape([b * n, 1, 3]).repeat_dim(1, k);
            let edge = e
                .conv
                .forward(Tensor::cat(vec![xi.clone(), xj - xi], 2))
                .max_dim(1);
            let local = edge.reshape([b, n, spec.width]);
            feats.push(global_of(e.global.forward(local.clone())));
            feats.push(Part::Point(local));
        }
        if let (Some(a), Some(spec)) = (&self.attention, cfg.attention) {
            let emb = relu(a.embed.forward(input));
            let ctx = match spec.keys {
                Some(k) => emb
                    .clone()
                    .reshape([b * n, spec.embed])
                    .select(0, ints(&plan.keys, device))
                    .reshape([b, k, spec.embed]),
                None => emb.clone(),
            };
            let m = ctx.dims()[1];
            let (h, dh) = (spec.heads, spec.width / spec.heads.max(1));
            let split = |t: Tensor<3>, rows: usize| t.reshape([b, rows, h, dh]).swap_dims(1, 2);
            let q = split(a.query.forward(emb), n);
            let kk = split(a.key.forward(ctx.clone()), m);
            let v = split(a.value.forward(ctx), m);
            let att = softmax(
                q.matmul(kk.swap_dims(2, 3)).div_scalar((dh as f32).sqrt()),
                3,
            );
            let o = att.matmul(v).swap_dims(1, 2).reshape([b, n, h * dh]);
            feats.push(Part::Point(relu(a.out.forward(o))));
        }
        self.head.forward(self.decoder.forward_parts(feats, b, n))
    }

    /// Heatmaps for centred clouds (metres): per cloud, row-major `points × TASKS` in [0, 1];
    /// with [`AffordanceNetConfig::sensor_noise`], the mean over that many noisy copies.
    pub async fn heat(
        &self,
        cfg: &AffordanceNetConfig,
        clouds: &[Vec<[f32; 3]>],
        device: &Device,
    ) -> Vec<Vec<f32>> {
        if clouds.is_empty() || clouds[0].is_empty() {
            return vec![Vec::new(); clouds.len()];
        }
        let noise = cfg.sensor_noise.and_then(SensorNoise::active);
        let passes = noise.map_or(1, |n| n.passes);
        let inputs: Vec<Vec<[f32; 3]>> = match noise {
            Some(n) => (0..passes)
                .flat_map(|k| clouds.iter().map(move |c| n.apply(c, k)))
                .collect(),
            None => clouds.to_vec(),
        };
        let plan = AffordancePlan::new(cfg, &inputs);
        let flat = super::read(sigmoid(self.forward(cfg, &plan, device))).await;
        let per = plan.points * TASKS;
        // Copy k of cloud b sits at batch row k·B + b: average each cloud's copies.
        let mut heat = vec![vec![0f32; per]; clouds.len()];
        for (row, h) in flat.chunks(per).enumerate() {
            if let Some(acc) = heat.get_mut(row % clouds.len()) {
                for (a, v) in acc.iter_mut().zip(h) {
                    *a += v / passes as f32;
                }
            }
        }
        heat
    }
}

/// The paper's affordance loss, `w_ce·CE + w_dice·Dice`, on logits `[B, N, T]` against soft targets
/// in [0, 1]: CE is binary cross-entropy per point and task (mean), Dice is `1 − (2·Σpm + 1) /
/// (Σp + Σm + 1)` per cloud and task (mean), as 3D AffordanceNet trains.
pub fn affordance_loss(logits: Tensor<3>, target: Tensor<3>, w_ce: f32, w_dice: f32) -> Tensor<1> {
    let [b, _, t] = logits.dims();
    let known = Tensor::<3>::ones([b, 1, t], &logits.device());
    masked_affordance_loss(logits, target, known, w_ce, w_dice)
}

/// [`affordance_loss`] over the (cloud, task) pairs whose labels are known only: `known` is
/// `[B, 1, T]`, 1 where cloud `b`'s task `t` is labelled (hot or cold) and 0 where it is not (the
/// dataset's file has no grasp of that task at all, neither good nor bad). An unknown pair adds
/// nothing, and the means still divide by every pair, so a known pair's gradient is what the plain
/// loss gives it, and a batch split across devices sums to the same loss.
pub fn masked_affordance_loss(
    logits: Tensor<3>,
    target: Tensor<3>,
    known: Tensor<3>,
    w_ce: f32,
    w_dice: f32,
) -> Tensor<1> {
    let [b, n, t] = logits.dims();
    let pairs = (b * t) as f32;
    let bce = super::evaluator::bce_terms(logits.clone(), target.clone()) * known.clone();
    let ce = bce.sum().div_scalar(pairs * n as f32);
    let p = sigmoid(logits);
    let inter = (p.clone() * target.clone()).sum_dim(1);
    let card = p.sum_dim(1) + target.sum_dim(1);
    let dice = (inter.mul_scalar(2.0).add_scalar(1.0) / card.add_scalar(1.0))
        .neg()
        .add_scalar(1.0);
    let dice = (dice * known).sum().div_scalar(pairs);
    ce.mul_scalar(w_ce) + dice.mul_scalar(w_dice)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::block_on;

    fn blob(n: usize, seed: u64) -> Vec<[f32; 3]> {
        let mut r = crate::rng::SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                [
                    r.normal() as f32 * 0.05,
                    r.normal() as f32 * 0.03,
                    r.normal() as f32 * 0.02,
                ]
            })
            .collect()
    }

    /// A seeded `[B, M, C]` tensor.
    /// The largest element-wise difference of two heats.
    fn max_diff(a: &[f32], b: &[f32]) -> f32 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max)
    }

    fn seeded(dims: [usize; 3], seed: u64, dev: &Device) -> Tensor<3> {
        let mut r = crate::rng::SplitMix64::new(seed);
        let v: Vec<f32> = (0..dims.iter().product::<usize>())
            .map(|_| r.normal() as f32)
            .collect();
        let len = v.len();
        Tensor::<1>::from_data(TensorData::new(v, [len]), dev).reshape(dims)
    }

    #[test]
    fn the_split_decoder_is_the_decoder_of_the_concatenation() {
        // (The gradients are compared in tograsp-train's tests, which have autodiff.)
        let dev = Device::flex();
        let (b, n) = (2, 5);
        let mlp = NormMlp::new(4 + 3 + 2, &[6, 3], &dev);
        let parts = vec![
            Part::Cloud(seeded([b, 1, 4], 1, &dev)),
            Part::Point(seeded([b, n, 3], 2, &dev)),
            Part::Cloud(seeded([b, 1, 2], 3, &dev)),
        ];
        let split = mlp.forward_parts(parts.clone(), b, n);
        let full = mlp.forward(Tensor::cat(
            parts.into_iter().map(|p| p.at_points(n)).collect(),
            2,
        ));
        assert_eq!(split.dims(), [b, n, 3]);
        let diff = (split - full).abs().max().into_scalar::<f32>();
        assert!(diff < 1e-5, "outputs differ by {diff}");
        // Only per-cloud parts: broadcast to every point.
        let clouds = mlp
            .forward_parts(vec![Part::Cloud(seeded([b, 1, 9], 4, &dev))], b, n)
            .into_data()
            .try_to_vec::<f32>()
            .expect("floats");
        assert_eq!(clouds[..3], clouds[3..6], "every point of a cloud alike");
    }

    #[test]
    fn every_variant_gives_a_heat_per_point_and_task_in_unit_range() {
        let dev = Device::flex();
        let clouds = vec![blob(300, 1), blob(300, 2)];
        let described = AffordanceNetConfig {
            descriptors: Some(8),
            ..AffordanceNetConfig::lite()
        };
        for full in [
            AffordanceNetConfig::lite(),
            AffordanceNetConfig::paper(),
            described,
        ] {
            for (p, e, a) in [
                (true, true, true),
                (true, false, false),
                (false, true, false),
                (false, false, true),
            ] {
                let cfg = AffordanceNetConfig {
                    points: 300,
                    ..full.clone().with_streams(p, e, a)
                };
                let net = AffordanceNet::new(&cfg, &dev);
                let h = block_on(net.heat(&cfg, &clouds, &dev));
                assert_eq!(h.len(), 2, "{}", cfg.streams_name());
                assert!(h.iter().all(|c| c.len() == 300 * TASKS));
                assert!(h.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
            }
        }
    }

    #[test]
    fn the_principal_frame_undoes_a_rotation() {
        let c = blob(300, 7);
        let r = nalgebra::Rotation3::from_euler_angles(0.7, -1.1, 2.3);
        let turned: Vec<[f32; 3]> = c
            .iter()
            .map(|p| {
                let q = r * nalgebra::Point3::from(*p);
                [q.x, q.y, q.z]
            })
            .collect();
        let (a, b) = (principal_frame(&c), principal_frame(&turned));
        let d = a
            .iter()
            .zip(&b)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0, f32::max);
        assert!(d < 1e-4, "{d}");
    }

    #[test]
    fn flipping_an_axis_negates_only_that_cloud_and_axis() {
        let cfg = AffordanceNetConfig {
            points: 50,
            ..AffordanceNetConfig::lite()
        };
        let mut plan = AffordancePlan::new(&cfg, &[blob(50, 1), blob(50, 2)]);
        let before = plan.clone();
        plan.flip_axes(1, [true, false, false]);
        assert_eq!(plan.xyz[..150], before.xyz[..150]);
        for i in 0..50 {
            let (a, b) = (
                &plan.xyz[150 + 3 * i..153 + 3 * i],
                &before.xyz[150 + 3 * i..153 + 3 * i],
            );
            assert_eq!([a[0], a[1], a[2]], [-b[0], b[1], b[2]]);
        }
        assert_eq!(plan.neighbours, before.neighbours);
    }

    #[test]
    fn a_cloud_smaller_than_the_neighbourhoods_still_runs() {
        let dev = Device::flex();
        let cfg = AffordanceNetConfig {
            points: 5,
            ..AffordanceNetConfig::lite()
        };
        let net = AffordanceNet::new(&cfg, &dev);
        let h = block_on(net.heat(&cfg, &[blob(5, 3)], &dev));
        assert_eq!(h[0].len(), 5 * TASKS);
    }

    #[test]
    fn the_heat_does_not_depend_on_the_clouds_scale_or_point_order_of_others() {
        // Unit-radius normalisation inside: a cloud and the same cloud ×3 give the same heat
        // (without the sensor noise, which is in metres and so does not scale with the cloud).
        let dev = Device::flex();
        let cfg = AffordanceNetConfig {
            points: 200,
            sensor_noise: None,
            ..AffordanceNetConfig::lite()
        };
        let net = AffordanceNet::new(&cfg, &dev);
        let c = blob(200, 4);
        let big: Vec<[f32; 3]> = c.iter().map(|p| p.map(|v| v * 3.0)).collect();
        let h = block_on(net.heat(&cfg, &[c.clone(), big], &dev));
        let d = max_diff(&h[0], &h[1]);
        assert!(d < 1e-4, "{d}");
        // Batched with another cloud or alone: the same heat.
        let alone = block_on(net.heat(&cfg, &[c], &dev));
        let d = max_diff(&alone[0], &h[0]);
        assert!(d < 1e-4, "{d}");
    }

    #[test]
    fn sensor_noise_overrides() {
        let lite = AffordanceNetConfig::lite();
        assert_eq!(lite.sensor_noise, None, "off unless asked for");
        assert_eq!(lite.clone().with_sensor_noise(None, None), lite);
        let on = lite.clone().with_sensor_noise(Some(2.0), None).sensor_noise;
        assert_eq!(
            on,
            Some(SensorNoise {
                sigma: 0.002,
                ..SensorNoise::default()
            })
        );
        let more = lite.clone().with_sensor_noise(None, Some(4)).sensor_noise;
        assert_eq!(more.map(|n| n.passes), Some(4));
        assert_eq!(
            lite.clone()
                .with_sensor_noise(Some(0.0), Some(4))
                .sensor_noise,
            None
        );
        assert_eq!(
            lite.with_sensor_noise(Some(1.0), Some(0)).sensor_noise,
            None
        );
    }

    #[test]
    fn sensor_noise_is_seeded_per_copy_and_averaged() {
        let dev = Device::flex();
        let quiet = AffordanceNetConfig {
            points: 200,
            sensor_noise: None,
            ..AffordanceNetConfig::lite()
        };
        let net = AffordanceNet::new(&quiet, &dev);
        let c = blob(200, 4);
        let n = SensorNoise {
            sigma: 0.05,
            passes: 3,
            seed: 7,
        };
        // Each copy's noise has the stated size, and the copies differ.
        let copies: Vec<Vec<[f32; 3]>> = (0..n.passes).map(|k| n.apply(&c, k)).collect();
        for copy in &copies {
            let (mut s2, mut m) = (0.0f64, 0usize);
            for (p, q) in c.iter().zip(copy) {
                for k in 0..3 {
                    s2 += f64::from(q[k] - p[k]).powi(2);
                    m += 1;
                }
            }
            let sd = (s2 / m as f64).sqrt();
            assert!((sd - 0.05).abs() < 0.01, "{sd}");
        }
        assert_ne!(copies[0], copies[1]);
        // The heat with noise is the mean of the quiet heats of those exact copies.
        let noisy = AffordanceNetConfig {
            sensor_noise: Some(n),
            ..quiet.clone()
        };
        let got = block_on(net.heat(&noisy, std::slice::from_ref(&c), &dev)).remove(0);
        let each = block_on(net.heat(&quiet, &copies, &dev));
        let d = got
            .iter()
            .enumerate()
            .map(|(i, g)| (g - each.iter().map(|h| h[i]).sum::<f32>() / 3.0).abs())
            .fold(0.0, f32::max);
        assert!(d < 1e-5, "{d}");
        // Deterministic: the same cloud gets the same heat again.
        assert_eq!(got, block_on(net.heat(&noisy, &[c], &dev)).remove(0));
    }

    #[test]
    fn the_loss_is_low_for_the_right_heat_and_high_for_the_wrong_one() {
        let dev = Device::flex();
        let target = Tensor::<3>::from_data(
            TensorData::new(vec![1.0f32, 0.0, 1.0, 0.0], [1, 4, 1]),
            &dev,
        );
        let good = Tensor::<3>::from_data(
            TensorData::new(vec![8.0f32, -8.0, 8.0, -8.0], [1, 4, 1]),
            &dev,
        );
        let bad = good.clone().neg();
        let lg: f32 = affordance_loss(good, target.clone(), 0.4, 0.6).into_scalar();
        let lb: f32 = affordance_loss(bad, target, 0.4, 0.6).into_scalar();
        assert!(lg < 0.01, "{lg}");
        // CE ≈ softplus(8), Dice = 1 − (0 + 1)/(4 + 1) for the inverted heat.
        assert!((lb - (0.4 * 8.0003 + 0.6 * 0.8)).abs() < 0.01, "{lb}");
    }

    #[test]
    fn an_unlabelled_task_adds_nothing_to_the_loss() {
        let dev = Device::flex();
        // Task 0 is labelled and predicted right; task 1 is unlabelled (target 0) and predicted
        // hot, which the plain loss counts as wrong.
        let t3 =
            |v: Vec<f32>, dims: [usize; 3]| Tensor::<3>::from_data(TensorData::new(v, dims), &dev);
        let target = t3(vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [1, 4, 2]);
        let logits = t3(vec![8.0, 8.0, -8.0, 8.0, 8.0, 8.0, -8.0, 8.0], [1, 4, 2]);
        let known = t3(vec![1.0, 0.0], [1, 1, 2]);
        let masked: f32 =
            masked_affordance_loss(logits.clone(), target.clone(), known, 0.4, 0.6).into_scalar();
        let plain: f32 = affordance_loss(logits.clone(), target.clone(), 0.4, 0.6).into_scalar();
        assert!(masked < 0.01, "{masked}");
        assert!(plain > 1.0, "{plain}");
        // All known: the plain loss.
        let all: f32 =
            masked_affordance_loss(logits, target, t3(vec![1.0, 1.0], [1, 1, 2]), 0.4, 0.6)
                .into_scalar();
        assert!((all - plain).abs() < 1e-6, "{all} vs {plain}");
    }
}
