//! Evaluation metrics: the paper's grasp similarity ([`mod@esm`]) and the 3D AffordanceNet heatmap
//! metrics ([`affordance`]).

pub mod affordance;
pub mod esm;

pub use affordance::{average_iou, average_precision, evaluate_heatmaps, roc_auc, HeatmapScores};
pub use esm::{control_point_distance, coverage, esm, esm_and_coverage, EsmConfig};
