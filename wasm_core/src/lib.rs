//! tograsp-core: the part of tograsp that runs everywhere, natively and in the browser (wasm32).
//!
//! It holds no I/O beyond bytes: callers hand it file contents and get typed values or typed errors.
//!
//! Entry points:
//! - [`io::parse_cloud`]: PLY, PCD, XYZ/TXT and NPY bytes → [`cloud::PointCloud`], with limits
//!   ([`io::ParseLimits`]) and a count of dropped NaN/Inf points.
//! - [`preprocess`]: statistical outlier removal, farthest point sampling, ball query, kNN, and
//!   centre + unit-scale normalisation with its inverse.
//! - [`grasp`]: the grasp model (SE(3) pose, width, score, task), Franka Panda geometry in the
//!   ACRONYM / 6-DOF GraspNet frame, control points, gripper clouds and wireframes, and the JSON schema.
//! - [`checks`]: the geometric checks on a candidate grasp against the cloud (held points,
//!   collisions) and the depth search, indexed for scene-sized clouds.
//! - `pipeline` (feature `nets`): the whole detection, cloud + task → ranked grasps, from weights
//!   given as bytes.
//! - `api` (feature `nets`): the app-facing calls in plain data (JSON requests, flat arrays), and
//!   `js` (wasm32): their wasm-bindgen bindings for the browser's Web Worker.
//! - [`colormap`]: the heat colour map the drawings and viewers share.
//! - [`generator`]: the choice of network that proposes the coarse candidates (IEN or VAE).
//! - `hugepages` (native): the native binaries turn on transparent huge pages for burn's large
//!   tensors by restarting themselves with glibc's tunable.
//! - [`metrics`]: the paper's ESM and the 3D AffordanceNet metrics (AP, ROC-AUC, aIOU, MSE).

#[cfg(feature = "nets")]
pub mod api;
pub mod checks;
pub mod cloud;
pub mod colormap;
pub mod generator;
pub mod grasp;
#[cfg(not(target_arch = "wasm32"))]
pub mod hugepages;
pub mod io;
#[cfg(all(feature = "nets", target_arch = "wasm32"))]
pub mod js;
pub mod metrics;
#[cfg(feature = "nets")]
pub mod nets;
#[cfg(feature = "nets")]
pub mod pipeline;
pub mod preprocess;
#[cfg(feature = "nets")]
pub mod presence;
pub mod rng;
pub mod visual_score;

pub use cloud::PointCloud;
pub use grasp::{Category, Grasp, Task};
