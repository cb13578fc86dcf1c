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
//! cargo run --release -p tograsp-train --example demo_views -- [views] [models folder…] [--picture=PNG] [--rolls=N] [--detect] [--write-views=DIR]
//! ```
//! Defaults: 24 views, the shipped weights (`static/models`), detection's default test-time rolls
//! (`--rolls`: the cloud proposed on N copies turned about the camera axis). `--picture` also draws
//! each folder's `grasp` candidates on the bundled `static/demo/mug.pcd` (after the depth search),
//! one row per folder, from the camera and from two sides: each candidate's middle point with a
//! 3 cm line back along its approach, green where the checks keep it, red where it closes on
//! nothing, blue where it collides. `--detect` also runs the whole detection on each view
//! (`tograsp_core::pipeline::detect`, its defaults: up to `DetectOptions::draws` rounds of
//! candidates while fewer than `top_k` grasps pass) and prints, per folder and task, how many
//! rounds each view took and how many views got their `top_k` grasps. `--write-views=DIR` writes
//! each view to `DIR/view-<seed>.pcd`, for `tograsp-data detect` and the app.

use anyhow::{Context, Result};
use nalgebra::UnitQuaternion;
use std::path::PathBuf;
use tograsp_core::grasp::middle_point;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::nets::block_on;
use tograsp_core::pipeline::{
    detect, propose, CandidateCounts, DetectOptions, Fit, Prepared, Proposals, DEPTH_SEARCH,
};
use tograsp_core::preprocess::KdTree;
use tograsp_core::{PointCloud, Task};
use tograsp_train::demo::synthetic_mug;
use tograsp_train::detect::load_models;
use tograsp_train::draw::{Camera, Canvas};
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
    let (options, folders): (Vec<String>, Vec<String>) = args.partition(|a| a.starts_with("--"));
    let mut picture = None;
    let mut rolls = DetectOptions::default().rolls;
    let mut detections = false;
    let mut write_views = None;
    for option in &options {
        if let Some(png) = option.strip_prefix("--picture=") {
            picture = Some(PathBuf::from(png));
        } else if let Some(n) = option.strip_prefix("--rolls=") {
            rolls = n.parse().context("--rolls=N takes a whole number")?;
        } else if option == "--detect" {
            detections = true;
        } else if let Some(dir) = option.strip_prefix("--write-views=") {
            write_views = Some(PathBuf::from(dir));
        } else {
            anyhow::bail!(
                "unknown option {option}: the options are --picture=PNG, --rolls=N, --detect and \
                 --write-views=DIR"
            );
        }
    }
    let mut folders: Vec<PathBuf> = folders.into_iter().map(PathBuf::from).collect();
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
    if let Some(dir) = &write_views {
        std::fs::create_dir_all(dir)?;
        for (seed, points) in clouds.iter().enumerate() {
            let pcd = tograsp_core::io::pcd::write(&PointCloud::from_points(points.clone()), true);
            std::fs::write(dir.join(format!("view-{seed}.pcd")), pcd)?;
        }
        println!("{} views written to {}", clouds.len(), dir.display());
    }
    let device = burn::tensor::Device::flex();
    if let Some(png) = &picture {
        draw_demo_candidates(&folders, png, rolls, &device)?;
        println!("candidates on the demo cloud: {}", png.display());
    }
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
                rolls,
                ..DetectOptions::default()
            };
            let mut gaps = Vec::new();
            let mut raw = 0;
            let kept: Vec<usize> = prepared
                .iter()
                .zip(&trees)
                .map(|(prepared, tree)| {
                    let proposed = block_on(propose(&models, prepared, &opts))?;
                    raw += proposed.counts().kept();
                    let settled = prepared.settle(proposed.poses, DEPTH_SEARCH);
                    gaps.extend(settled.poses.iter().filter_map(|p| {
                        let nearest = tree.nearest(&middle_point(p), 1);
                        nearest.first().map(|&(_, d2)| d2.sqrt())
                    }));
                    Ok(settled.counts().kept())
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
    if detections {
        detection_rounds(&folders, &clouds, rolls, &device)?;
    }
    Ok(())
}

/// `--detect`: the whole detection on each view, at its defaults but `rolls`, per folder and task:
/// the rounds of candidates each view took ([`DetectOptions::draws`]), the views that got their
/// `top_k` grasps, and the time.
fn detection_rounds(
    folders: &[PathBuf],
    clouds: &[Vec<[f32; 3]>],
    rolls: usize,
    device: &burn::tensor::Device,
) -> Result<()> {
    let d = DetectOptions::default();
    println!(
        "\n| weights | task | rounds of {} per view (at most {}) | views with {} grasps | fewest grasps | rounds, mean | ms per detection, mean |",
        d.candidates, d.draws, d.top_k
    );
    println!("|---|---|---|---|---|---|---|");
    for dir in folders {
        let models = load_models(dir, device)?;
        for task in TASKS {
            let opts = DetectOptions { task, rolls, ..d };
            let (mut rounds, mut full, mut fewest, mut ms) = (Vec::new(), 0, opts.top_k, 0.0);
            for points in clouds {
                let cloud = PointCloud::from_points(points.clone());
                let found = block_on(detect(&models, &cloud, &opts))?;
                rounds.push(found.candidates.proposed / opts.candidates.max(1));
                full += usize::from(found.grasps.len() >= opts.top_k);
                fewest = fewest.min(found.grasps.len());
                ms += found.timings.total_ms();
            }
            let list: Vec<String> = rounds.iter().map(usize::to_string).collect();
            println!(
                "| {} | {task} | {} | {full} of {} | {fewest} | {:.2} | {:.0} |",
                dir.display(),
                list.join(" "),
                clouds.len(),
                rounds.iter().sum::<usize>() as f64 / rounds.len().max(1) as f64,
                ms / clouds.len().max(1) as f64
            );
        }
    }
    Ok(())
}

/// Side of each panel of the picture (pixels).
const PANEL: u32 = 480;

/// The picture `--picture` asks for: each folder's `grasp` candidates on `static/demo/mug.pcd`.
fn draw_demo_candidates(
    folders: &[PathBuf],
    png: &std::path::Path,
    rolls: usize,
    device: &burn::tensor::Device,
) -> Result<()> {
    let bytes = std::fs::read("static/demo/mug.pcd").context("static/demo/mug.pcd")?;
    let cloud = parse_cloud(&bytes, Some("mug.pcd"), &ParseLimits::default())?.cloud;
    let sides = [
        UnitQuaternion::identity(),
        UnitQuaternion::from_euler_angles(0.0, std::f32::consts::FRAC_PI_2, 0.0),
        UnitQuaternion::from_euler_angles(std::f32::consts::FRAC_PI_2, 0.0, 0.0),
    ];
    let rows = folders.len().max(1) as u32;
    let mut sheet =
        Canvas::new(PANEL * sides.len() as u32, PANEL * rows, [255; 3]).context("picture size")?;
    for (row, dir) in folders.iter().enumerate() {
        let models = load_models(dir, device)?;
        let prepared = Prepared::new(&models.config, &cloud);
        let points = prepared.ien_cloud();
        let Proposals { poses, fits, .. } = block_on(propose(
            &models,
            &prepared,
            &DetectOptions {
                rolls,
                ..DetectOptions::default()
            },
        ))?;
        let counts = CandidateCounts::of(&fits);
        for (col, side) in sides.iter().enumerate() {
            let cam = Camera::framing(points, *side, PANEL);
            let mut c = Canvas::new(PANEL, PANEL, [255; 3]).context("panel size")?;
            c.points(&cam, points, &[[120, 120, 130]], 1.5);
            for (pose, f) in poses.iter().zip(&fits) {
                let color = match f {
                    Fit::Kept { .. } => [0, 160, 0],
                    Fit::Empty => [220, 0, 0],
                    Fit::Colliding => [0, 0, 220],
                };
                let m = middle_point(pose);
                let a = pose.rotation * nalgebra::Vector3::z();
                let back = [m[0] - 0.03 * a.x, m[1] - 0.03 * a.y, m[2] - 0.03 * a.z];
                c.segments(&cam, &[[back, m]], color, 0.8);
                c.points(&cam, &[m], &[color], 2.5);
            }
            if col == 0 {
                let label = format!(
                    "{}: {} kept, {} empty, {} colliding",
                    dir.display(),
                    counts.kept(),
                    counts.empty,
                    counts.colliding
                );
                c.text(6.0, 6.0, &label, 1.1, [0; 3]);
            }
            sheet.blit(&c, (col as u32 * PANEL) as i32, (row as u32 * PANEL) as i32);
        }
    }
    sheet.save_png(png)
}
