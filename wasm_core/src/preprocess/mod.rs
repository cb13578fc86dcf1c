//! Cloud preprocessing: the steps between a parsed cloud and the networks' input.
//!
//! - [`outlier::statistical_outlier_removal`] (PCL's method) and [`outlier::crop_box`]
//! - [`sampling::farthest_point_sampling`] (bucketed, exact) and its naive reference
//!   [`sampling::farthest_point_sampling_naive`]; [`sampling::sample_exactly`] pads small clouds
//! - [`neighbors::KdTree`], [`neighbors::knn`] and [`neighbors::ball_query`] (PointNet++ semantics)
//! - [`descriptors::point_descriptors`]: rotation-invariant per-point shape descriptors, and
//!   [`descriptors::principal_axes`]
//! - [`normalize::Normalization`]: centre on the mean, scale to unit radius, and back again
//! - [`voxel::voxel_downsample`]: one point per occupied voxel, whatever the capture's density
//! - [`roll::propose_rolled`]: test-time camera roll, proposals pooled over turned copies of a view
//! - [`isolate::isolate`]: the object in a scene, its table top and walls taken away (RANSAC
//!   planes, then Euclidean clusters)
//! - [`strays::drop_strays`]: small clusters apart from an object (flying pixels, specks of the
//!   background) left out of a cloud of one object
//!
//! All of them work on `&[[f32; 3]]` and return indices, so colours, labels and heatmaps can follow
//! the points with [`crate::PointCloud::select`] or a plain gather.

pub mod descriptors;
pub mod isolate;
pub mod neighbors;
pub mod normalize;
pub mod outlier;
pub mod roll;
pub mod sampling;
pub mod strays;
pub mod voxel;

pub use isolate::{isolate, IsolateError, Isolated, Isolation, Pick};
pub use neighbors::{ball_query, knn, KdTree};
pub use normalize::Normalization;
pub use outlier::{crop_box, statistical_outlier_removal};
pub use sampling::{farthest_point_sampling, farthest_point_sampling_naive, sample_exactly};
pub use strays::{drop_strays, Strays, StraysDropped, StraysReport};
pub use voxel::voxel_downsample;
