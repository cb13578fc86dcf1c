//! Fixtures the network-training tests share: a small IEN, a rendered view of the procedural mug,
//! ground-truth grasps around its handle, the paper's dataset's mug as a sample source, and fresh
//! networks built from a seeded generator; and, for the tests that run a command, a scratch folder
//! and the command's output as text.

#![allow(dead_code)]

use burn::module::{Module, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::sync::Mutex;
use tograsp_core::nets::grouping::LevelSpec;
use tograsp_core::nets::ien::{IenConfig, LatentDist, LatentEntry};
use tograsp_core::nets::pointnet2::BackboneSpec;
use tograsp_train::render::{Renderer, View, ViewConfig};

/// The lock on burn-flex's random generator: it is one for the whole process and the tests run on
/// parallel threads.
static GENERATOR: Mutex<()> = Mutex::new(());

/// Runs `build` with no other test of the binary drawing from burn-flex's random generator
/// meanwhile (see [`seeded`]).
pub fn exclusive<T>(build: impl FnOnce() -> T) -> T {
    let _only_us = GENERATOR
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    build()
}

/// Runs `build`, which makes networks, with burn-flex's random generator seeded to `seed` and no
/// other test of the binary drawing from it meanwhile, and draws every parameter before it lets
/// go: burn initialises a parameter when it is first used, so a network built here and used
/// after the lock would take its weights from whatever the other tests had drawn by then (a
/// Baseline1 test's untrained VAE kept 0 of 1,000 candidates in one run and 23 in another). Built
/// here, a fresh network has the same weights in every run.
pub fn seeded<M: Module>(device: &Device, seed: u64, build: impl FnOnce() -> M) -> M {
    struct Draw;
    impl ModuleVisitor for Draw {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let _ = p.val();
        }
    }
    exclusive(|| {
        device.seed(seed);
        let m = build();
        m.visit(&mut Draw);
        m
    })
}

/// An IEN small enough to train for a few dozen steps in a test.
pub fn small_ien() -> IenConfig {
    IenConfig {
        points: 256,
        backbone: BackboneSpec {
            levels: vec![LevelSpec {
                centres: 32,
                radius: 0.03,
                samples: 8,
            }],
            widths: vec![vec![32]],
            global: vec![64],
            extra_scales: Vec::new(),
        },
        latent: 2,
        entry: LatentEntry::AfterBackbone,
        dist: LatentDist::Uniform,
        head: vec![64],
    }
}

/// The procedural mug seen from a fixed viewpoint (96×96 rays), `points` points.
pub fn mug_view(points: usize) -> View {
    Renderer::new(&tograsp_train::demo::synthetic_mug())
        .expect("mesh")
        .render(
            [0.9, 0.6, 0.0],
            &ViewConfig {
                resolution: 96,
                points,
                ..ViewConfig::default()
            },
            1,
        )
        .expect("view")
}

/// `n` grasps around the mug's handle side, approaching along −x in the camera frame.
pub fn handle_grasps(view: &View, n: usize) -> Vec<Isometry3<f32>> {
    (0..n)
        .map(|i| {
            let c =
                view.object_to_camera * nalgebra::Point3::new(0.06, 0.03 + 0.01 * i as f32, 0.0);
            Isometry3::from_parts(
                Translation3::new(c.x - 0.09, c.y, c.z),
                UnitQuaternion::from_euler_angles(0.0, std::f32::consts::FRAC_PI_2, 0.2 * i as f32),
            )
        })
        .collect()
}

/// The paper's mug (`Mug_10f6e…`) as a training sample source, or `None` (with the skip message
/// naming `test`) when the dataset is absent.
pub fn dataset_mug(test: &str) -> Option<tograsp_train::samples::SampleSource> {
    let root = tograsp_train::data::DataRoot {
        root: tograsp_tests::shared_data(test)?,
    };
    let file = root
        .grasp_files()
        .expect("list")
        .into_iter()
        .find(|p| {
            p.to_string_lossy()
                .contains("Mug_10f6e09036350e92b3f21f1137c3c347")
        })
        .expect("the mug's grasp file");
    let obj = tograsp_train::frames::align_file(&root, &file).expect("align");
    Some(
        tograsp_train::samples::SampleSource::new(
            obj,
            &tograsp_train::affordance::AffordanceConfig::default(),
        )
        .expect("source"),
    )
}

/// An empty scratch folder outside the repository, for test `name` of this process.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tograsp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// A finished command's standard output and error, as text for an assertion's message.
pub fn output_text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}
