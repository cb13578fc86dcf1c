//! Partial-view rendering speed: 2048-point views of a dataset mesh (or, without `../shared`, the
//! procedural demo mug), 160×160 rays each. Run: `cargo bench -p tograsp-train --bench render`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use tograsp_train::data::DataRoot;
use tograsp_train::frames::align_file;
use tograsp_train::render::{Renderer, ViewConfig};

fn bench(c: &mut Criterion) {
    let mesh = DataRoot::discover()
        .ok()
        .and_then(|root| {
            let path = root
                .grasp_files()
                .ok()?
                .into_iter()
                .find(|p| p.to_string_lossy().contains("Mug_"))?;
            Some(("dataset mug", align_file(&root, &path).ok()?.mesh))
        })
        .unwrap_or_else(|| {
            eprintln!("../shared/data not found: benchmarking the procedural demo mug");
            ("demo mug", tograsp_train::demo::synthetic_mug())
        });
    let r = Renderer::new(&mesh.1).expect("mesh");
    let cfg = ViewConfig::default();
    let mut g = c.benchmark_group(format!(
        "render_view_2048 ({}, {} triangles)",
        mesh.0,
        mesh.1.triangles.len()
    ));
    g.throughput(Throughput::Elements(1));
    g.sample_size(20);
    let mut seed = 0u64;
    g.bench_function("random_view", |b| {
        b.iter(|| {
            seed += 1;
            black_box(r.random_view(&cfg, seed).expect("view"))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
