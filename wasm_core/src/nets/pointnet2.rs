//! PointNet++: set abstraction layers and a backbone, with single-scale grouping (SSG) and,
//! where [`BackboneSpec::extra_scales`] names more balls around a level's centres, multi-scale
//! grouping (MSG: each ball its own MLP, the pooled features concatenated).

use super::grouping::{plan, Level, LevelSpec, Plan, Scale};
use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Int, Tensor, TensorData};

/// A shared MLP: Linear + ReLU layers applied to the last dimension.
#[derive(Module, Debug)]
pub struct SharedMlp {
    layers: Vec<Linear>,
}

impl SharedMlp {
    /// Layers `input → widths[0] → … → widths[last]`.
    pub fn new(input: usize, widths: &[usize], device: &Device) -> Self {
        let mut layers = Vec::with_capacity(widths.len());
        let mut d = input;
        for &w in widths {
            layers.push(LinearConfig::new(d, w).init(device));
            d = w;
        }
        Self { layers }
    }

    /// Apply every layer with ReLU after each.
    pub fn forward<const D: usize>(&self, mut x: Tensor<D>) -> Tensor<D> {
        for l in &self.layers {
            x = relu(l.forward(x));
        }
        x
    }
}

fn index_tensor(idx: &[i64], device: &Device) -> Tensor<1, Int> {
    Tensor::<1, Int>::from_data(TensorData::new(idx.to_vec(), [idx.len()]), device)
}

/// One set abstraction: group each centre's neighbours (local coordinates, scaled by the radius,
/// ⊕ their features), run the shared MLP, max-pool over the group; with multi-scale grouping,
/// the same for each extra ball with its own MLP, the pooled features concatenated.
#[derive(Module, Debug)]
pub struct SetAbstraction {
    mlp: SharedMlp,
    /// One MLP per extra scale (none: single-scale grouping, the shipped networks).
    extra: Vec<SharedMlp>,
}

impl SetAbstraction {
    /// A layer taking `features` channels per point (plus 3 for coordinates), with MLP widths
    /// `widths` and one MLP of widths `extra[i]` per extra scale.
    pub fn new(features: usize, widths: &[usize], extra: &[Vec<usize>], device: &Device) -> Self {
        Self {
            mlp: SharedMlp::new(features + 3, widths, device),
            extra: extra
                .iter()
                .map(|w| SharedMlp::new(features + 3, w, device))
                .collect(),
        }
    }

    /// `xyz`: `[B·N, 3]`, `features`: `[B·N, C]` (or none). Returns the centres' `[B·S, 3]` and
    /// their features `[B·S, C']`.
    pub fn forward(
        &self,
        xyz: Tensor<2>,
        features: Option<Tensor<2>>,
        level: &Level,
    ) -> (Tensor<2>, Tensor<2>) {
        let device = xyz.device();
        let centre_xyz = xyz.clone().select(0, index_tensor(&level.centres, &device));
        let bs = level.centres.len();
        let pool = |mlp: &SharedMlp, members: &[i64], k: usize, radius: f32| {
            let members = index_tensor(members, &device);
            let grouped = xyz.clone().select(0, members.clone()).reshape([bs, k, 3]);
            let local = (grouped - centre_xyz.clone().reshape([bs, 1, 3])).div_scalar(radius);
            let input = match &features {
                Some(f) => {
                    let c = f.dims()[1];
                    let gf = f.clone().select(0, members).reshape([bs, k, c]);
                    Tensor::cat(vec![local, gf], 2)
                }
                None => local,
            };
            let out = mlp.forward(input).max_dim(1);
            let c = out.dims()[2];
            out.reshape([bs, c])
        };
        let mut pooled = vec![pool(&self.mlp, &level.members, level.samples, level.radius)];
        for (mlp, g) in self.extra.iter().zip(&level.extra) {
            pooled.push(pool(mlp, &g.members, g.samples, g.radius));
        }
        let out = if pooled.len() == 1 {
            pooled.remove(0)
        } else {
            Tensor::cat(pooled, 1)
        };
        (centre_xyz, out)
    }
}

/// One extra ball of a level (multi-scale grouping).
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleSpec {
    /// Ball radius, metres.
    pub radius: f32,
    /// Points gathered per centre.
    pub samples: usize,
    /// Its MLP's widths.
    pub widths: Vec<usize>,
}

/// Sizes of a backbone.
#[derive(Debug, Clone, PartialEq)]
pub struct BackboneSpec {
    /// The grouped levels.
    pub levels: Vec<LevelSpec>,
    /// MLP widths of each grouped level.
    pub widths: Vec<Vec<usize>>,
    /// MLP widths of the final global abstraction.
    pub global: Vec<usize>,
    /// Per grouped level, its extra balls (multi-scale grouping); empty, or shorter than
    /// `levels`: single-scale grouping there.
    pub extra_scales: Vec<Vec<ScaleSpec>>,
}

impl BackboneSpec {
    /// The authors' PointNet++ (SA1: 128 centres, r 2 cm, 64 samples, [64, 64, 128]; SA2: 32
    /// centres, r 4 cm, 128 samples, [128, 128, 256]) with a `global` abstraction of the given widths.
    pub fn authors(global: Vec<usize>) -> Self {
        Self {
            levels: vec![
                LevelSpec {
                    centres: 128,
                    radius: 0.02,
                    samples: 64,
                },
                LevelSpec {
                    centres: 32,
                    radius: 0.04,
                    samples: 128,
                },
            ],
            widths: vec![vec![64, 64, 128], vec![128, 128, 256]],
            global,
            extra_scales: Vec::new(),
        }
    }

    /// The same with multi-scale grouping: each level also groups a ball of twice its radius
    /// and twice its samples, through an MLP of the level's widths (PointNet++'s MSG doubles
    /// its radii the same way).
    pub fn with_msg(self) -> Self {
        let extra_scales = self
            .levels
            .iter()
            .zip(&self.widths)
            .map(|(l, w)| {
                vec![ScaleSpec {
                    radius: 2.0 * l.radius,
                    samples: 2 * l.samples,
                    widths: w.clone(),
                }]
            })
            .collect();
        Self {
            extra_scales,
            ..self
        }
    }

    /// The same levels `width` times as wide (every grouped level's MLP and the global
    /// abstraction's hidden layers; the global feature keeps its length, so what reads it is
    /// unchanged) and with `centres` times as many centres per level. `widened(1, 1)` is `self`.
    pub fn widened(self, width: usize, centres: usize) -> Self {
        let scale = |w: &[usize]| w.iter().map(|&c| c * width).collect::<Vec<_>>();
        let last = self.global.len().saturating_sub(1);
        Self {
            levels: self
                .levels
                .iter()
                .map(|l| LevelSpec {
                    centres: l.centres * centres,
                    ..*l
                })
                .collect(),
            widths: self.widths.iter().map(|w| scale(w)).collect(),
            global: self
                .global
                .iter()
                .enumerate()
                .map(|(i, &c)| if i < last { c * width } else { c })
                .collect(),
            extra_scales: self
                .extra_scales
                .iter()
                .map(|s| {
                    s.iter()
                        .map(|e| ScaleSpec {
                            widths: scale(&e.widths),
                            ..e.clone()
                        })
                        .collect()
                })
                .collect(),
        }
    }

    /// Whether any level groups at more than one scale.
    pub fn is_msg(&self) -> bool {
        self.extra_scales.iter().any(|s| !s.is_empty())
    }

    /// The grouping of `clouds` (each of the same length) for this backbone.
    pub fn plan(&self, clouds: &[Vec<[f32; 3]>]) -> Plan {
        let extra: Vec<Vec<Scale>> = self
            .extra_scales
            .iter()
            .map(|s| {
                s.iter()
                    .map(|sc| Scale {
                        radius: sc.radius,
                        samples: sc.samples,
                    })
                    .collect()
            })
            .collect();
        plan(clouds, &self.levels, &extra)
    }

    /// Level `l`'s extra scales' MLP widths.
    fn extra_widths(&self, l: usize) -> Vec<Vec<usize>> {
        self.extra_scales
            .get(l)
            .map_or_else(Vec::new, |s| s.iter().map(|sc| sc.widths.clone()).collect())
    }

    /// The feature length the backbone outputs.
    pub fn out_features(&self) -> usize {
        self.global.last().copied().unwrap_or(0)
    }
}

/// PointNet++ backbone: grouped levels, then a global abstraction over the last centres.
#[derive(Module, Debug)]
pub struct Backbone {
    levels: Vec<SetAbstraction>,
    global: SharedMlp,
}

impl Backbone {
    /// A backbone for points with `in_features` extra channels each.
    pub fn new(spec: &BackboneSpec, in_features: usize, device: &Device) -> Self {
        let mut c = in_features;
        let mut levels = Vec::new();
        for (l, w) in spec.widths.iter().enumerate() {
            let extra = spec.extra_widths(l);
            levels.push(SetAbstraction::new(c, w, &extra, device));
            // The pooled features of every scale, concatenated.
            c = w.last().copied().unwrap_or(c)
                + extra
                    .iter()
                    .map(|e| e.last().copied().unwrap_or(c))
                    .sum::<usize>();
        }
        Self {
            levels,
            global: SharedMlp::new(c + 3, &spec.global, device),
        }
    }

    /// `xyz`: `[B·N, 3]`, optional per-point `features` `[B·N, C]`; `plan` from
    /// [`super::grouping::plan`]. Returns `[B, F]`.
    pub fn forward(&self, xyz: Tensor<2>, features: Option<Tensor<2>>, plan: &Plan) -> Tensor<2> {
        let (mut x, mut f) = (xyz, features);
        for (layer, level) in self.levels.iter().zip(&plan.levels) {
            let (nx, nf) = layer.forward(x, f, level);
            x = nx;
            f = Some(nf);
        }
        let input = match f {
            Some(f) => Tensor::cat(vec![x, f], 1),
            None => x,
        };
        let rows = input.dims()[0];
        let per = rows / plan.batch.max(1);
        let c = input.dims()[1];
        let out = self.pool_points(input.reshape([plan.batch, per, c]));
        let f = out.dims()[2];
        out.reshape([plan.batch, f])
    }

    /// The global abstraction alone: its MLP over each set's points `[B, N, C]` (coordinates ⊕
    /// features, as the last level leaves them), max-pooled over the points to `[B, 1, F]`. For
    /// a backbone without grouped levels this is the whole backbone on the raw points, and since
    /// it is a max over points, sets can be pooled in parts and the parts' maxima combined.
    pub fn pool_points(&self, points: Tensor<3>) -> Tensor<3> {
        self.global.forward(points).max_dim(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    fn clouds(b: usize, n: usize) -> Vec<Vec<[f32; 3]>> {
        let mut r = SplitMix64::new(2);
        (0..b)
            .map(|_| {
                (0..n)
                    .map(|_| {
                        [
                            r.normal() as f32 * 0.03,
                            r.normal() as f32 * 0.03,
                            r.normal() as f32 * 0.03,
                        ]
                    })
                    .collect()
            })
            .collect()
    }

    fn flat(c: &[Vec<[f32; 3]>], device: &Device) -> Tensor<2> {
        let v: Vec<f32> = c.iter().flatten().flatten().copied().collect();
        let n = v.len() / 3;
        Tensor::from_data(TensorData::new(v, [n, 3]), device)
    }

    fn small() -> BackboneSpec {
        BackboneSpec {
            levels: vec![
                LevelSpec {
                    centres: 16,
                    radius: 0.02,
                    samples: 8,
                },
                LevelSpec {
                    centres: 4,
                    radius: 0.05,
                    samples: 4,
                },
            ],
            widths: vec![vec![8, 16], vec![24]],
            global: vec![32],
            extra_scales: Vec::new(),
        }
    }

    #[test]
    fn a_widened_backbone_keeps_its_feature_length_and_runs() {
        let device = Device::flex();
        let base = BackboneSpec {
            global: vec![12, 32],
            ..small()
        }
        .with_msg();
        assert_eq!(base.clone().widened(1, 1), base);
        let wide = base.clone().widened(2, 2);
        assert_eq!(wide.widths, vec![vec![16, 32], vec![48]]);
        assert_eq!(wide.global, vec![24, 32]);
        assert_eq!(wide.extra_scales[0][0].widths, vec![16, 32]);
        assert_eq!(
            wide.extra_scales[1][0].radius,
            base.extra_scales[1][0].radius
        );
        assert_eq!(
            wide.levels.iter().map(|l| l.centres).collect::<Vec<_>>(),
            vec![32, 8]
        );
        assert_eq!(wide.out_features(), base.out_features());
        let c = clouds(2, 96);
        let net = Backbone::new(&wide, 0, &device);
        let out = net.forward(flat(&c, &device), None, &wide.plan(&c));
        assert_eq!(out.dims(), [2, 32]);
    }

    #[test]
    fn multi_scale_grouping_adds_a_ball_per_level_and_keeps_the_feature_size() {
        let device = Device::flex();
        let ssg = small();
        let msg = ssg.clone().with_msg();
        assert!(!ssg.is_msg() && msg.is_msg());
        assert_eq!(msg.extra_scales[0][0].radius, 0.04);
        assert_eq!(msg.extra_scales[1][0].samples, 8);
        let c = clouds(3, 64);
        let plan = msg.plan(&c);
        assert_eq!(plan.levels[0].extra[0].members.len(), 3 * 16 * 16);
        for spec in [&ssg, &msg] {
            let net = Backbone::new(spec, 0, &device);
            let out = net.forward(flat(&c, &device), None, &spec.plan(&c));
            assert_eq!(out.dims(), [3, spec.out_features()]);
        }
        // The second level reads both of the first level's scales: 16 + 16 channels (+ 3).
        let net = Backbone::new(&msg, 0, &device);
        let (_, f) = net.levels[0].forward(flat(&c, &device), None, &msg.plan(&c).levels[0]);
        assert_eq!(f.dims(), [3 * 16, 32]);
        // Without extra scales the level gives its one ball's 16 channels.
        let one = Backbone::new(&ssg, 0, &device);
        let (_, g) = one.levels[0].forward(flat(&c, &device), None, &ssg.plan(&c).levels[0]);
        assert_eq!(g.dims(), [3 * 16, 16]);
    }
}
