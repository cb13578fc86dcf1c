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
pub mod latent_ranker;
pub mod pointnet2;

pub use burn::tensor::{Device, Int, Tensor, TensorData};

/// A tensor's values as `f32`, awaited: ready at once on the CPU (flex); on a GPU (wgpu) the copy
/// back to the CPU, which a browser allows only asynchronously (DESIGN.md §3). Every read of a
/// network's output goes through here. Empty if the tensor cannot be read as `f32`.
pub async fn read<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    match t.into_data_async().await {
        Ok(d) => d.try_to_vec::<f32>().unwrap_or_default(),
        Err(_) => Vec::new(),
    }
}

/// Run an async network call to completion on this thread: for native callers (training,
/// evaluation, the bridge) on the CPU, where every read is ready at once.
#[cfg(not(target_arch = "wasm32"))]
pub fn block_on<F: std::future::Future>(f: F) -> F::Output {
    pollster::block_on(f)
}

/// In wasm32 a thread cannot wait: this runs a call whose reads are ready at once (flex) and
/// panics on one that would wait (WebGPU), which must be awaited instead.
#[cfg(target_arch = "wasm32")]
pub fn block_on<F: std::future::Future>(f: F) -> F::Output {
    use std::task::{Context, Poll, Waker};
    let mut f = std::pin::pin!(f);
    match f.as_mut().poll(&mut Context::from_waker(Waker::noop())) {
        Poll::Ready(v) => v,
        Poll::Pending => panic!("block_on in wasm32 is for CPU (flex) calls only: await this one"),
    }
}
