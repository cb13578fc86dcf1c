//! Where the dataset puts each mug task: for every mug in the paper's dataset, rendered from
//! random viewpoints as the affordance network's training views are, the share of its good grasps
//! per task whose middle point holds the handle, and the share of the view's points labelled hot
//! for the task (label heat ≥ 0.5: the heat the network trains on, `affordance::surface_affordance`,
//! is 1 on every surface point inside a good grasp's closing region and falls off within 5 mm)
//! that lie on the handle, and of those off it, how many lie beside it. The handle is found by the same geometry as on the real captures
//! (`handle::find_handle` on the view). Whether the trained heatmap's `grasp` heat on a real mug's
//! rim is the network misreading the capture or the labels teaching it.
//!
//! ```text
//! cargo run --release -p tograsp-train --example mug_labels -- [views per mug] [pad band, mm]
//! ```
//! Default: 4 views per mug, labels from the whole closing region (`AffordanceConfig::pad_band`).

use anyhow::Result;
use tograsp_core::grasp::middle_point;
use tograsp_core::preprocess::KdTree;
use tograsp_core::Category;
use tograsp_train::affordance::{AffordanceConfig, SurfaceAffordance};
use tograsp_train::data::DataRoot;
use tograsp_train::frames::align_file;
use tograsp_train::handle::{find_handle, HandleProbe};
use tograsp_train::render::ViewConfig;
use tograsp_train::samples::SampleSource;

/// Label heat at and above which a point counts as labelled hot.
const HOT: f32 = 0.5;

/// Per task, summed over the views: (good grasps, on the handle, hot points, on the handle).
type Sums = [(usize, usize, usize, usize); 4];

/// Of the hot points off the handle, whose heat sits beside it: within this distance (metres)
/// of a handle point (the mug's wall behind the handle, which the pads of a handle grasp also
/// enclose).
const BESIDE: f32 = 0.02;

fn main() -> Result<()> {
    let views: u64 = match std::env::args().nth(1) {
        Some(v) => v.parse()?,
        None => 4,
    };
    let labels = AffordanceConfig {
        pad_band: match std::env::args().nth(2) {
            Some(mm) => Some(mm.parse::<f32>()? / 1000.0),
            None => None,
        },
        ..AffordanceConfig::default()
    };
    let root = DataRoot::discover()?;
    let tasks = Category::Mug.tasks();
    let mut sums: Sums = [(0, 0, 0, 0); 4];
    let (mut mugs, mut seen, mut no_handle) = (0, 0, 0);
    // Per task: hot points off the handle, and of those within `BESIDE` of it.
    let mut off = [(0usize, 0usize); 4];
    let names: Vec<String> = tasks.iter().map(|t| t.to_string()).collect();
    println!(
        "| mug, view | handle points | {} |",
        names
            .iter()
            .map(|t| format!("{t}: grasps on the handle, of the points labelled hot on it"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---|---|{}", "---|".repeat(tasks.len()));
    for path in root.grasp_files()? {
        let obj = match align_file(&root, &path) {
            Ok(o) if o.file.id.category == Category::Mug => o,
            Ok(_) => continue,
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                continue;
            }
        };
        mugs += 1;
        let name = obj.file.id.short();
        let source = SampleSource::new(obj, &labels)?;
        for v in 0..views {
            seen += 1;
            let sample = source.sample(&ViewConfig::default(), v)?;
            let points = &sample.view.points;
            let Some(handle) = find_handle(points) else {
                no_handle += 1;
                println!("| {name}, {v} | none found | |");
                continue;
            };
            let probe = HandleProbe::new(points, &handle);
            let handle_points: Vec<[f32; 3]> = points
                .iter()
                .zip(&handle.mask)
                .filter(|(_, &m)| m)
                .map(|(p, _)| *p)
                .collect();
            let near_handle = KdTree::new(&handle_points);
            let cells: Vec<String> = tasks
                .iter()
                .zip(sums.iter_mut().zip(off.iter_mut()))
                .map(|(&task, (sum, off))| {
                    let good: &[_] = sample
                        .grasps
                        .iter()
                        .find(|g| g.task == task)
                        .map_or(&[], |g| &g.good[..]);
                    let on = good
                        .iter()
                        .filter(|g| probe.holds(&middle_point(g)))
                        .count();
                    let column = SurfaceAffordance::column(&sample.heat, task);
                    let hot: Vec<usize> = (0..column.len()).filter(|&i| column[i] >= HOT).collect();
                    let hot_on = hot.iter().filter(|&&i| handle.mask[i]).count();
                    for &i in hot.iter().filter(|&&i| !handle.mask[i]) {
                        let beside = near_handle
                            .nearest(&points[i], 1)
                            .first()
                            .is_some_and(|&(_, d2)| d2.sqrt() <= BESIDE);
                        *off = (off.0 + 1, off.1 + beside as usize);
                    }
                    *sum = (
                        sum.0 + good.len(),
                        sum.1 + on,
                        sum.2 + hot.len(),
                        sum.3 + hot_on,
                    );
                    cell(good.len(), on, hot.len(), hot_on)
                })
                .collect();
            println!(
                "| {name}, {v} | {} | {} |",
                handle.count(),
                cells.join(" | ")
            );
        }
    }
    let total: Vec<String> = sums
        .iter()
        .map(|&(n, on, hot, hot_on)| cell(n, on, hot, hot_on))
        .collect();
    println!(
        "| **all {} views with a handle found** | | {} |",
        seen - no_handle,
        total.join(" | ")
    );
    println!("\n{mugs} mug files, {seen} views, {no_handle} without a handle found.");
    for (task, (n, beside)) in tasks.iter().zip(off) {
        println!(
            "{task}: of the points labelled hot off the handle, {beside} of {n} lie within {:.0} mm of it",
            BESIDE * 1000.0
        );
    }
    Ok(())
}

/// "12 of 40 (30%), 55%": grasps on the handle, and the share of the hot points on it.
fn cell(n: usize, on: usize, hot: usize, hot_on: usize) -> String {
    let pct = |a: usize, b: usize| {
        if b == 0 {
            "–".to_string()
        } else {
            format!("{:.0}%", 100.0 * a as f64 / b as f64)
        }
    };
    format!("{on} of {n} ({}), {}", pct(on, n), pct(hot_on, hot))
}
