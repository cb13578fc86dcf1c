//! The networks, in burn (its flex CPU backend natively and in wasm; wgpu where a GPU is).
//!
//! - [`grouping`]: the index work of PointNet++ (farthest point sampling, ball query) done on the
//!   CPU over plain `f32` data, for a whole batch, before any tensor exists.
//! - [`pointnet2`]: set abstraction layers and the backbone that turns a cloud into one feature.
//! - [`ien`]: the implicit estimation network — one stream per task, a latent vector per
//!   sample — that proposes coarse grasps.
//! - [`evaluator`]: the grasp evaluation network that scores grasps.
//! - [`affordance`]: the visual affordance network that paints a per-point heatmap per task.
//! - [`cvae`]: Baseline1, a conditional VAE grasp generator (6-DOF GraspNet style).
//! - [`geometry`]: quaternions to rotations, gripper control points and the IMLE control-point loss,
//!   on tensors.
//!
//! Clouds enter the networks centred on their mean and in metres (grasp geometry is metric), so
//! PointNet++ radii are metres too.

pub mod affordance;
pub mod cvae;
pub mod evaluator;
pub mod geometry;
pub mod grouping;
pub mod ien;
pub mod pointnet2;

pub use burn::tensor::{Device, Int, Tensor, TensorData};
