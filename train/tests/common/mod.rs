//! Fixtures the network-training tests share: a small IEN, a rendered view of the procedural mug,
//! and ground-truth grasps around its handle.

#![allow(dead_code)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use tograsp_core::nets::grouping::LevelSpec;
use tograsp_core::nets::ien::{IenConfig, LatentEntry};
use tograsp_core::nets::pointnet2::BackboneSpec;
use tograsp_train::render::{Renderer, View, ViewConfig};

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
        },
        latent: 2,
        entry: LatentEntry::AfterBackbone,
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
