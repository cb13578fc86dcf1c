//! tograsp-train: the native side of tograsp's data work.
//!
//! - [`data`]: the paper's dataset: AffordanceGrasp HDF5 grasp files, their meshes and splits.
//! - [`mesh`]: OBJ meshes, scaled, with area-weighted surface sampling.
//! - [`frames`]: which frame each grasp array lives in relative to its mesh, measured per array.
//! - [`render`]: partial views by ray casting the mesh from the paper's random viewpoints.
//! - [`affordance`]: per-point, per-task affordance ground truth from where good grasps touch.
//! - [`samples`]: training samples rendered on the fly — view, heatmap and grasps in one frame.
//! - [`detect`]: the whole pipeline on a cloud file, with the shipped weights.
//! - [`demo`]: the bundled demo cloud (a procedural mug) and the demo run.
//! - [`run`]: a training run's folder — resume, CSV log, checkpoints, loss curve.
//! - [`parallel`]: the devices a run trains on (flex, wgpu, several) and the data-parallel step.
//! - [`prefetch`]: training batches made on worker threads while the current step trains.
//! - [`eval_train`]: training and evaluating the grasp evaluation network.
//! - [`ien_train`]: training and evaluating the implicit estimation network.
//! - [`ranker_train`]: training the latent ranker on a trained IEN.
//! - [`average`]: the element-wise mean of several steps' weights of one network.
//! - [`heat_train`]: training and evaluating the visual affordance network.
//! - [`ablation`]: the affordance ablation's runs, their learning curves and equal-step comparison.
//! - [`cvae_train`]: training Baseline1, the conditional VAE.
//! - [`train_bench`]: seconds per training step of each network on synthetic batches (no
//!   dataset needed: `bench-train` on a GPU machine).
//! - [`report`]: the results page — the paper's tables and plots from the training runs.
//! - [`draw`] and [`inspect`]: PNG pictures of objects, views, grasps and heatmaps.

pub mod ablation;
pub mod affordance;
pub mod average;
pub mod cvae_train;
pub mod data;
pub mod demo;
pub mod detect;
pub mod draw;
pub mod eval_train;
pub mod frames;
pub mod handle;
pub mod heat_train;
pub mod ien_train;
pub mod inspect;
pub mod mesh;
pub mod parallel;
pub mod prefetch;
pub mod ranker_train;
pub mod render;
pub mod report;
pub mod run;
pub mod samples;
pub mod schedule;
pub mod train_bench;
