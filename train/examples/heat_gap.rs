//! Domain-gap check for the visual affordance network: its heat per task (max / mean) and its
//! input statistics (spread of the principal-frame coordinates, mean of each shape descriptor) on
//! real captures, next to rendered views of dataset mugs — noisy as training renders them and
//! perfectly smooth — and on the real captures with Gaussian noise added.
//!
//! A network whose heat goes cold on smooth renders and comes back with added noise has learnt the
//! training renderer's noise, not the object. This is how that was found for the 4,250-step
//! weights (every real capture cold, descriptor "scattering" 0.02–0.05 on real clouds against
//! 0.17–0.30 on renders).
//!
//! ```text
//! cargo run --release -p tograsp-train --example heat_gap -- [weights.bpk] [cloud files…]
//! ```
//! Defaults: the shipped weights and the real captures in `../shared/data/real_captures`.

use anyhow::{Context, Result};
use std::path::PathBuf;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig, AffordancePlan, TASKS};
use tograsp_core::preprocess::descriptors::DESCRIPTORS;
use tograsp_core::preprocess::sample_exactly;
use tograsp_core::rng::SplitMix64;
use tograsp_core::Task;
use tograsp_train::affordance::AffordanceConfig;
use tograsp_train::data::DataRoot;
use tograsp_train::frames::align_file;
use tograsp_train::ien_train::centred_at;
use tograsp_train::render::ViewConfig;
use tograsp_train::run::load_module;
use tograsp_train::samples::SampleSource;

/// One table row: the heat per task and the input statistics of `cloud` (centred, network-sized).
fn row(name: &str, cfg: &AffordanceNetConfig, net: &AffordanceNet, cloud: &[[f32; 3]]) {
    let device = burn::tensor::Device::flex();
    let plan = AffordancePlan::new(cfg, &[cloud.to_vec()]);
    let n = plan.points.max(1) as f32;
    let mut desc = vec![0f32; DESCRIPTORS];
    for r in plan.descriptors.chunks_exact(DESCRIPTORS) {
        for (m, v) in desc.iter_mut().zip(r) {
            *m += v / n;
        }
    }
    let mut spread = [0f32; 3];
    for p in plan.xyz.chunks_exact(3) {
        for (s, v) in spread.iter_mut().zip(p) {
            *s += v * v / n;
        }
    }
    let heat = tograsp_core::nets::block_on(net.heat(cfg, &[cloud.to_vec()], &device)).remove(0);
    let cells: Vec<String> = (0..TASKS)
        .map(|t| {
            let col = heat.chunks_exact(TASKS).map(|r| r[t]);
            let (max, sum) = col.fold((0f32, 0f32), |(m, s), v| (m.max(v), s + v));
            format!("{max:.2}/{:.2}", sum / n)
        })
        .collect();
    let fmt = |v: &[f32]| {
        v.iter()
            .map(|x| format!("{x:.2}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!(
        "| {name} | {} | {} | {} |",
        cells.join(" | "),
        fmt(&spread.map(f32::sqrt)),
        fmt(&desc)
    );
}

/// `points` sampled to the network's size and centred, as training and the pipeline feed them.
fn prepared(points: &[[f32; 3]], k: usize) -> Vec<[f32; 3]> {
    centred_at(points, &sample_exactly(points, k), &[]).0
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let weights = args
        .next()
        .map_or_else(|| "static/models/affordance-lite.bpk".into(), PathBuf::from);
    let mut clouds: Vec<PathBuf> = args.map(PathBuf::from).collect();
    let root = DataRoot::discover().ok();
    if clouds.is_empty() {
        let Some(root) = &root else {
            println!("no cloud files given and ../shared/data is not at hand: nothing to compare");
            return Ok(());
        };
        clouds = root.real_captures()?;
    }
    let cfg = AffordanceNetConfig::lite();
    let net = load_module(
        AffordanceNet::new(&cfg, &burn::tensor::Device::flex()),
        &weights,
    )?;
    println!("weights {}; heat max/mean per task", weights.display());
    let tasks: Vec<String> = Task::ALL.iter().map(|t| t.to_string()).collect();
    println!(
        "| cloud | {} | xyz spread | descriptor means |\n|---|{}---|---|",
        tasks.join(" | "),
        "---|".repeat(TASKS)
    );
    let mut rng = SplitMix64::new(5);
    for path in &clouds {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("cloud");
        let pts = parse_cloud(&bytes, Some(name), &ParseLimits::default())?
            .cloud
            .points;
        row(name, &cfg, &net, &prepared(&pts, cfg.points));
        for sigma in [0.0005f32, 0.001] {
            let noisy: Vec<[f32; 3]> = pts
                .iter()
                .map(|p| p.map(|v| v + sigma * rng.normal() as f32))
                .collect();
            let label = format!("{name} + {:.1} mm noise", sigma * 1000.0);
            row(&label, &cfg, &net, &prepared(&noisy, cfg.points));
        }
    }
    let Some(root) = root else {
        println!("../shared/data is not at hand: no rendered views to compare with");
        return Ok(());
    };
    let split = root.split()?;
    let dir = root.grasps_dir().join("grasps");
    for name in split.test.iter().filter(|n| n.starts_with("Mug_")).take(3) {
        let src = SampleSource::new(
            align_file(&root, &dir.join(name))?,
            &AffordanceConfig::default(),
        )?;
        let short = &name[..name.len().min(16)];
        for (label, jitter) in [
            ("rendered", ViewConfig::default().jitter_sigma),
            ("smooth", 0.0),
        ] {
            let view = ViewConfig {
                jitter_sigma: jitter,
                ..ViewConfig::default()
            };
            let v = src.sample(&view, 100)?.view.points;
            row(
                &format!("{short} {label}"),
                &cfg,
                &net,
                &prepared(&v, cfg.points),
            );
        }
    }
    Ok(())
}
