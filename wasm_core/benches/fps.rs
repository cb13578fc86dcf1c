//! Farthest point sampling: 2048 points from a 50k-point cloud, bucketed vs the naive O(N·k) loop.
//! Run: `cargo bench -p tograsp-core --bench fps`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tograsp_core::preprocess::{farthest_point_sampling, farthest_point_sampling_naive};
use tograsp_core::rng::SplitMix64;

/// A 50k-point partial view of a mug-sized shape: a noisy cylinder wall seen from one side.
fn cloud(n: usize) -> Vec<[f32; 3]> {
    let mut r = SplitMix64::new(42);
    (0..n)
        .map(|_| {
            let a = r.uniform(-1.4, 1.4);
            let h = r.uniform(0.0, 0.1);
            let rad = 0.04 + r.normal() * 0.0005;
            [(rad * a.cos()) as f32, (rad * a.sin()) as f32, h as f32]
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let pts = cloud(50_000);
    let mut g = c.benchmark_group("fps_50k_to_2048");
    g.sample_size(10);
    g.bench_function("naive", |b| {
        b.iter(|| farthest_point_sampling_naive(black_box(&pts), 2048, 0))
    });
    g.bench_function("bucketed", |b| {
        b.iter(|| farthest_point_sampling(black_box(&pts), 2048, 0))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
