//! Diagnostic: compare the affordance network's input and output on rendered test-split views
//! against the real captures, to find what makes the real ones cold.

use anyhow::Result;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig, AffordancePlan, TASKS};
use tograsp_core::preprocess::farthest_point_sampling;
use tograsp_core::preprocess::Normalization;
use tograsp_train::affordance::AffordanceConfig;
use tograsp_train::data::DataRoot;
use tograsp_train::frames::align_file;
use tograsp_train::heat_train::heat_view;
use tograsp_train::run::load_module;
use tograsp_train::samples::SampleSource;

fn stats(name: &str, cfg: &AffordanceNetConfig, net: &AffordanceNet, cloud: &[[f32; 3]]) {
    let device = burn::tensor::Device::default();
    let plan = AffordancePlan::new(cfg, &[cloud.to_vec()]);
    let d = tograsp_core::preprocess::descriptors::DESCRIPTORS;
    let n = plan.points;
    let mut dm = vec![0f32; d];
    for r in plan.descriptors.chunks_exact(d) {
        for k in 0..d {
            dm[k] += r[k] / n as f32;
        }
    }
    let mut sd = [0f32; 3];
    for p in plan.xyz.chunks_exact(3) {
        for k in 0..3 {
            sd[k] += p[k] * p[k] / n as f32;
        }
    }
    let h = tograsp_core::nets::block_on(net.heat(cfg, &[cloud.to_vec()], &device)).remove(0);
    let mut line = String::new();
    for t in 0..TASKS {
        let col: Vec<f32> = h.chunks_exact(TASKS).map(|r| r[t]).collect();
        let mx = col.iter().copied().fold(0.0f32, f32::max);
        let mean = col.iter().sum::<f32>() / col.len() as f32;
        line += &format!(" {mx:.2}/{mean:.2}");
    }
    println!(
        "{name:28} heat max/mean{line} | xyz sd {:.2} {:.2} {:.2} | desc {}",
        sd[0].sqrt(),
        sd[1].sqrt(),
        sd[2].sqrt(),
        dm.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
}

fn centred(points: &[[f32; 3]], k: usize) -> Vec<[f32; 3]> {
    let idx = farthest_point_sampling(points, k, 0);
    let pts: Vec<[f32; 3]> = idx.iter().map(|&i| points[i]).collect();
    Normalization::centre_only(&pts).apply_all(&pts)
}

fn main() -> Result<()> {
    let cfg = AffordanceNetConfig::lite();
    let device = burn::tensor::Device::default();
    let path = std::env::args()
        .nth(1)
        .unwrap_or("static/models/affordance-lite.bpk".into());
    let net = load_module(AffordanceNet::new(&cfg, &device), path.as_ref())?;
    let root = DataRoot::discover()?;
    for f in [
        "grasp_mug/mug1_real.pcd",
        "grasp_mug/mug2_real.pcd",
        "mechmind/p.xyz",
        "mechmind/p2.xyz",
        "mechmind/p3.xyz",
        "mechmind/p4.xyz",
        "mechmind/test2.xyz",
    ] {
        let p = std::path::Path::new("../shared/data/real_captures").join(f);
        let bytes = std::fs::read(&p)?;
        let parsed = parse_cloud(&bytes, Some(f), &ParseLimits::default())?;
        stats(f, &cfg, &net, &centred(&parsed.cloud.points, cfg.points));
        let pts = &parsed.cloud.points;
        let kept: Vec<[f32; 3]> =
            tograsp_core::preprocess::statistical_outlier_removal(pts, 16, 1.0)
                .iter()
                .map(|&i| pts[i])
                .collect();
        stats(&format!("{f} sor"), &cfg, &net, &centred(&kept, cfg.points));
        let mut rng = tograsp_core::rng::SplitMix64::new(5);
        for sigma in [0.0005f32, 0.001, 0.0015] {
            let noisy: Vec<[f32; 3]> = pts
                .iter()
                .map(|p| p.map(|v| v + sigma * rng.normal() as f32))
                .collect();
            stats(
                &format!("{f} +{sigma}"),
                &cfg,
                &net,
                &centred(&noisy, cfg.points),
            );
        }
    }
    let split = root.split()?;
    let dir = root.grasps_dir().join("grasps");
    for n in split
        .test
        .iter()
        .chain(split.train.iter())
        .filter(|n| n.starts_with("Mug_"))
        .step_by(3)
        .take(5)
    {
        let src = SampleSource::new(
            align_file(&root, &dir.join(n))?,
            &AffordanceConfig::default(),
        )?;
        for s in 0..2 {
            let hv = heat_view(&src, cfg.points, 100 + s)?;
            stats(&format!("{n:.20} v{s}"), &cfg, &net, &hv.cloud);
            let smooth = tograsp_train::render::ViewConfig {
                jitter_sigma: 0.0,
                ..Default::default()
            };
            let v = src.sample(&smooth, 100 + s)?.view.points;
            stats(
                &format!("{n:.20} v{s} smooth"),
                &cfg,
                &net,
                &centred(&v, cfg.points),
            );
        }
    }
    Ok(())
}
