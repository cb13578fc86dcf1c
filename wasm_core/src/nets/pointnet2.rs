//! PointNet++ (single-scale grouping): set abstraction layers and a backbone.

use super::grouping::{Level, LevelSpec, Plan};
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
/// ⊕ their features), run the shared MLP, max-pool over the group.
#[derive(Module, Debug)]
pub struct SetAbstraction {
    mlp: SharedMlp,
}

impl SetAbstraction {
    /// A layer taking `features` channels per point (plus 3 for coordinates).
    pub fn new(features: usize, widths: &[usize], device: &Device) -> Self {
        Self {
            mlp: SharedMlp::new(features + 3, widths, device),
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
        let centres = index_tensor(&level.centres, &device);
        let members = index_tensor(&level.members, &device);
        let bs = level.centres.len();
        let k = level.samples;
        let centre_xyz = xyz.clone().select(0, centres);
        let grouped = xyz.select(0, members).reshape([bs, k, 3]);
        let local = (grouped - centre_xyz.clone().reshape([bs, 1, 3])).div_scalar(level.radius);
        let input = match features {
            Some(f) => {
                let c = f.dims()[1];
                let gf = f
                    .select(0, index_tensor(&level.members, &device))
                    .reshape([bs, k, c]);
                Tensor::cat(vec![local, gf], 2)
            }
            None => local,
        };
        let out = self.mlp.forward(input).max_dim(1);
        let c = out.dims()[2];
        (centre_xyz, out.reshape([bs, c]))
    }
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
        }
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
        for w in &spec.widths {
            levels.push(SetAbstraction::new(c, w, device));
            c = w.last().copied().unwrap_or(c);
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
