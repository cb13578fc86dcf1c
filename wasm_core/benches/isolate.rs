//! Isolating the object in a scene ([`tograsp_core::preprocess::isolate()`]): the bundled demo
//! scene (the demo mug on a table top with a box beside it, 46,891 points), and the same scene
//! made denser, 4× and 10× (each point with jittered copies, ±1 mm: up to 468,910 points, near
//! the API's `MAX_INPUT_POINTS`), with the default options (one plane, the largest cluster); and
//! looking for stray clumps in the same clouds ([`tograsp_core::preprocess::drop_strays`]), the
//! step every detection without isolation takes.
//! Run: `cargo bench -p tograsp-core --bench isolate`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::preprocess::{drop_strays, isolate, Isolation, Strays};
use tograsp_core::rng::SplitMix64;

/// The bundled demo scene.
fn demo_scene() -> Vec<[f32; 3]> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../static/demo/mug-on-table.pcd"
    );
    let bytes = std::fs::read(path).expect("static/demo/mug-on-table.pcd is in the repository");
    parse_cloud(&bytes, Some("mug-on-table.pcd"), &ParseLimits::default())
        .expect("the demo scene parses")
        .cloud
        .points
}

/// `points` and `copies − 1` copies of each, moved up to 1 mm along each axis.
fn denser(points: &[[f32; 3]], copies: usize) -> Vec<[f32; 3]> {
    let mut r = SplitMix64::new(1);
    let mut out = points.to_vec();
    for _ in 1..copies {
        out.extend(
            points
                .iter()
                .map(|p| p.map(|v| v + r.uniform(-0.001, 0.001) as f32)),
        );
    }
    out
}

/// A group of `run` on the demo scene and its 4× and 10× denser copies.
fn on_scene_sizes(c: &mut Criterion, name: &str, scene: &[[f32; 3]], run: impl Fn(&[[f32; 3]])) {
    let mut g = c.benchmark_group(name);
    g.sample_size(10);
    for copies in [1, 4, 10] {
        let cloud = denser(scene, copies);
        g.throughput(Throughput::Elements(cloud.len() as u64));
        g.bench_function(format!("{}_points", cloud.len()), |b| {
            b.iter(|| run(black_box(&cloud)))
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    let scene = demo_scene();
    on_scene_sizes(c, "isolate_demo_scene", &scene, |cloud| {
        isolate(cloud, &Isolation::default()).expect("isolates");
    });
    on_scene_sizes(c, "drop_strays_demo_scene", &scene, |cloud| {
        black_box(drop_strays(cloud, &Strays::default()));
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
