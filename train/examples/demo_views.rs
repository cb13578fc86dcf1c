//! How a generator does on an object it never trained on, from many viewpoints: the bundled demo
//! mug's mesh (`tograsp_train::demo::synthetic_mug`, this project's own procedural geometry)
//! rendered from random viewpoints, each camera also at a random roll, and for each view and task
//! the share of the generator's candidates that the geometric checks keep (points between the pads,
//! none to speak of in the hand), and the median distance from a candidate's middle point (between
//! the pads) to the nearest cloud point: whether the candidates the checks drop are off the object
//! or on it at a bad angle or depth. The bundled `static/demo/mug.pcd` is one such view; this says
//! whether a weights folder that keeps few candidates there does so on the mug or on that view.
//! Counts are after the pipeline's depth search (`DetectOptions::depth_search`), with the count
//! without it beside them.
//!
//! ```text
//! cargo run --release -p tograsp-train --example demo_views -- [views] [models folder…]
//! ```
//! Defaults: 24 views, the shipped weights (`static/models`).

use anyhow::{Context, Result};
use std::path::PathBuf;
use tograsp_core::grasp::middle_point;
use tograsp_core::nets::block_on;
use tograsp_core::pipeline::{
    coarse_scores, fit, propose, settle_depths, DetectOptions, Prepared, DEPTH_SEARCH,
};
use tograsp_core::preprocess::KdTree;
use tograsp_core::{PointCloud, Task};
use tograsp_train::demo::synthetic_mug;
use tograsp_train::detect::load_models;
use tograsp_train::render::{Renderer, ViewConfig};

/// A candidate whose middle point is further than this from every point of the view (mm) is off
/// the object: the mug's walls are 4 mm thick and its body 8 cm across, so a grasp that holds any
/// of it has its middle point within about 4 cm of what the camera sees.
const OFF_MM: f32 = 40.0;

/// The tasks counted: the ones the demo runs.
const TASKS: [Task; 2] = [Task::Grasp, Task::Pour];

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let views: usize = match args.next() {
        Some(v) => v
            .parse()
            .context("the first argument is the number of views")?,
        None => 24,
    };
    let mut folders: Vec<PathBuf> = args.map(PathBuf::from).collect();
    if folders.is_empty() {
        folders.push(PathBuf::from("static/models"));
    }
    let renderer = Renderer::new(&synthetic_mug())?;
    let cfg = ViewConfig {
        camera_roll: true,
        ..ViewConfig::default()
    };
    let clouds = (0..views as u64)
        .map(|seed| renderer.random_view(&cfg, seed).map(|v| v.points))
        .collect::<Result<Vec<_>, _>>()?;
    let device = burn::tensor::Device::flex();
    println!(
        "| weights | task | kept of {}, per view | views with none kept | kept in all | without the depth search | middle point to the cloud, median (mm) | middle point over {OFF_MM} mm from the cloud |",
        DetectOptions::default().candidates
    );
    println!("|---|---|---|---|---|---|---|---|");
    for dir in &folders {
        let models = load_models(dir, &device)?;
        // Each view prepared and indexed once, for both tasks.
        let prepared: Vec<Prepared> = clouds
            .iter()
            .map(|points| Prepared::new(&models.config, &PointCloud::from_points(points.clone())))
            .collect();
        let trees: Vec<KdTree> = prepared
            .iter()
            .map(|p| KdTree::new(p.ien_cloud()))
            .collect();
        for task in TASKS {
            // Proposed at the generator's depths, searched below.
            let opts = DetectOptions {
                task,
                depth_search: 0.0,
                ..DetectOptions::default()
            };
            let mut gaps = Vec::new();
            let mut raw = 0;
            let kept: Vec<usize> = prepared
                .iter()
                .zip(&trees)
                .map(|(prepared, tree)| {
                    let mut poses = block_on(propose(&models, prepared, &opts))?;
                    let cloud = prepared.ien_cloud();
                    raw += poses.iter().filter(|p| fit(cloud, p).is_kept()).count();
                    settle_depths(cloud, &mut poses, DEPTH_SEARCH);
                    gaps.extend(poses.iter().filter_map(|p| {
                        let nearest = tree.nearest(&middle_point(p), 1);
                        nearest.first().map(|&(_, d2)| d2.sqrt())
                    }));
                    Ok(block_on(coarse_scores(&models, prepared, &poses))
                        .counts()
                        .kept())
                })
                .collect::<Result<_>>()?;
            gaps.sort_by(f32::total_cmp);
            let off = gaps.iter().filter(|&&g| g > OFF_MM / 1000.0).count();
            let list: Vec<String> = kept.iter().map(usize::to_string).collect();
            println!(
                "| {} | {task} | {} | {} | {} of {} | {raw} | {:.1} | {:.0}% |",
                dir.display(),
                list.join(" "),
                kept.iter().filter(|&&k| k == 0).count(),
                kept.iter().sum::<usize>(),
                opts.candidates * kept.len(),
                1000.0 * gaps.get(gaps.len() / 2).copied().unwrap_or(f32::NAN),
                100.0 * off as f64 / gaps.len().max(1) as f64
            );
        }
    }
    Ok(())
}
