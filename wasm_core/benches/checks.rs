//! The geometric checks on coarse candidates, per candidate, on the bundled demo mug: `fit` alone
//! (points between the pads, none in the hand), the depth search with its verdicts
//! (`settle_depths`, what `propose` runs), and the search followed by `fit` of every candidate
//! again (what detection did before the search's verdicts were kept, 2026-12-21).
//! Run: `cargo bench -p tograsp-core --bench checks`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;
use tograsp_core::grasp::panda;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::pipeline::{fit, settle_depths, ModelConfig, Prepared, DEPTH_SEARCH};
use tograsp_core::rng::SplitMix64;

/// Candidates per measurement: the paper's count of coarse grasps at detection.
const CANDIDATES: usize = 3000;

/// The demo mug as the networks see it (lite config, centred).
fn demo_cloud() -> Vec<[f32; 3]> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../static/demo/mug.pcd");
    let bytes = std::fs::read(path).expect("static/demo/mug.pcd is in the repository");
    let cloud = parse_cloud(&bytes, Some("mug.pcd"), &ParseLimits::default())
        .expect("the demo cloud parses")
        .cloud;
    Prepared::new(&ModelConfig::lite(), &cloud)
        .ien_cloud()
        .to_vec()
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
    let cloud = demo_cloud();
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
}

criterion_group!(benches, bench);
criterion_main!(benches);
