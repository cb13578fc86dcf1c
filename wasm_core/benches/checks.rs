//! The geometric checks on coarse candidates, per candidate, on the bundled demo mug's 3 mm grid
//! (`Prepared::dense`, what detection checks on): `fit` alone
//! (points between the pads, none in the hand), the depth search with its verdicts
//! (`settle_depths`, what `propose` runs), and the search followed by `fit` of every candidate
//! again (what detection did before the search's verdicts were kept, 2026-12-21). Then the same
//! mug on a table top 60 cm square (a scene wider than the gripper's reach), each check pose by
//! pose over the whole cloud (`fit`, `settle_depth`) against the batch forms, which index the
//! cloud once (`fits`, `settle_depths`, [`tograsp_core::checks::ReachIndex`]), and the same on
//! the real captures wider than that reach (a knife among clutter, a wide object), where the
//! dataset is at hand (`TOGRASP_DATA`, else `../shared/data`).
//! Run: `cargo bench -p tograsp-core --bench checks`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use tograsp_core::grasp::panda;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::pipeline::{
    fit, fits, settle_depth, settle_depths, ModelConfig, Prepared, DEPTH_SEARCH,
};
use tograsp_core::rng::SplitMix64;

/// Candidates per measurement: the paper's count of coarse grasps at detection.
const CANDIDATES: usize = 3000;

/// The demo mug, prepared for detection (lite config).
fn demo_prepared() -> Prepared {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../static/demo/mug.pcd");
    let bytes = std::fs::read(path).expect("static/demo/mug.pcd is in the repository");
    let cloud = parse_cloud(&bytes, Some("mug.pcd"), &ParseLimits::default())
        .expect("the demo cloud parses")
        .cloud;
    Prepared::new(&ModelConfig::lite(), &cloud)
}

/// The demo mug's whole input on the checks' grid (centred) standing on a table top 60 cm
/// square, also on a 3 mm grid, level with the mug's lowest point.
fn mug_on_a_table() -> Vec<[f32; 3]> {
    let mut cloud = demo_prepared().dense;
    let floor = cloud.iter().map(|p| p[2]).fold(f32::INFINITY, f32::min);
    for i in 0..200 {
        for j in 0..200 {
            cloud.push([-0.3 + 0.003 * i as f32, -0.3 + 0.003 * j as f32, floor]);
        }
    }
    cloud
}

/// Candidates like a generator's: each grasp's middle point within 2 cm of a cloud point, any
/// orientation, so that some pass the checks as they are, some after the search, some never.
fn candidates(cloud: &[[f32; 3]], n: usize) -> Vec<Isometry3<f32>> {
    let mut r = SplitMix64::new(7);
    let mid = Vector3::from(panda::MIDDLE_POINT);
    (0..n)
        .map(|_| {
            let p = cloud[r.below(cloud.len())];
            let jitter = Vector3::new(r.normal(), r.normal(), r.normal()) * 0.01;
            let target = Vector3::new(p[0], p[1], p[2]) + jitter.cast::<f32>();
            let axis = Vector3::new(r.normal(), r.normal(), r.normal()).cast::<f32>();
            let rotation = UnitQuaternion::from_scaled_axis(axis);
            // The middle point (gripper frame) lands on the target.
            let origin = target - rotation * mid;
            Isometry3::from_parts(Translation3::from(origin), rotation)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    // What detection checks on: the whole input on the 3 mm grid (3,529 points).
    let cloud = demo_prepared().dense;
    let poses = candidates(&cloud, CANDIDATES);
    let mut g = c.benchmark_group("checks_demo_mug_3000_candidates");
    g.sample_size(20);
    g.throughput(Throughput::Elements(CANDIDATES as u64));
    g.bench_function("fit", |b| {
        b.iter(|| {
            black_box(&poses)
                .iter()
                .filter(|p| fit(&cloud, p).is_kept())
                .count()
        })
    });
    g.bench_function("settle_depths", |b| {
        b.iter_batched(
            || poses.clone(),
            |mut p| settle_depths(&cloud, &mut p, DEPTH_SEARCH),
            BatchSize::LargeInput,
        )
    });
    g.bench_function("settle_depths_then_fit_again", |b| {
        b.iter_batched(
            || poses.clone(),
            |mut p| {
                settle_depths(&cloud, &mut p, DEPTH_SEARCH);
                p.iter().filter(|q| fit(&cloud, q).is_kept()).count()
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();

    bench_scene(c, "mug_on_a_table", &mug_on_a_table());
    // Real captures wider than the gripper's reach, where the dataset is at hand.
    let data = std::env::var_os("TOGRASP_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/data").into());
    for name in ["mechmind2/knife2.xyz", "mechmind/p2.xyz"] {
        let path = data.join("real_captures").join(name);
        match std::fs::read(&path) {
            Ok(bytes) => {
                let cloud = parse_cloud(&bytes, Some(name), &ParseLimits::default())
                    .expect("the capture parses")
                    .cloud;
                let dense = Prepared::new(&ModelConfig::lite(), &cloud).dense;
                bench_scene(c, &name.replace(['/', '.'], "_"), &dense);
            }
            Err(e) => eprintln!("skipping {}: {e} (set TOGRASP_DATA)", path.display()),
        }
    }
}

/// The checks on a cloud wider than the gripper's reach: pose by pose over the whole cloud
/// against the batch forms, which index it.
fn bench_scene(c: &mut Criterion, name: &str, scene: &[[f32; 3]]) {
    let poses = candidates(scene, CANDIDATES);
    let mut g = c.benchmark_group(format!(
        "checks_{name}_{}_points_3000_candidates",
        scene.len()
    ));
    g.sample_size(10);
    g.throughput(Throughput::Elements(CANDIDATES as u64));
    g.bench_function("fit_pose_by_pose", |b| {
        b.iter(|| {
            black_box(&poses)
                .iter()
                .filter(|p| fit(scene, p).is_kept())
                .count()
        })
    });
    g.bench_function("fits_indexed", |b| {
        b.iter(|| fits(scene, black_box(&poses)))
    });
    g.bench_function("settle_depth_pose_by_pose", |b| {
        b.iter(|| {
            black_box(&poses)
                .iter()
                .filter_map(|p| settle_depth(scene, p, DEPTH_SEARCH))
                .count()
        })
    });
    g.bench_function("settle_depths_indexed", |b| {
        b.iter_batched(
            || poses.clone(),
            |mut p| settle_depths(scene, &mut p, DEPTH_SEARCH),
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
