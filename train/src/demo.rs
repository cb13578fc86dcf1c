//! The bundled demo cloud: a procedural mug (this project's own geometry, so it can ship in the
//! repo) and its rendered partial view (`static/demo/mug.pcd`).

use crate::mesh::Mesh;
use crate::render::{Renderer, ViewConfig};
use std::f32::consts::TAU;
use tograsp_core::io::pcd;
use tograsp_core::PointCloud;

/// A mug: an open cylinder (outer and inner wall, rim ring, base) with a half-torus handle, y up,
/// radius 4 cm, height 10 cm, in metres.
pub fn synthetic_mug() -> Mesh {
    let mut m = Mesh::default();
    let seg = 48;
    let (r_out, r_in, h, base) = (0.04f32, 0.036f32, 0.1f32, 0.005f32);
    let ring = |m: &mut Mesh, r: f32, y: f32| -> u32 {
        let start = m.vertices.len() as u32;
        for i in 0..seg {
            let a = TAU * i as f32 / seg as f32;
            m.vertices.push([r * a.cos(), y, r * a.sin()]);
        }
        start
    };
    let band = |m: &mut Mesh, a: u32, b: u32| {
        for i in 0..seg as u32 {
            let j = (i + 1) % seg as u32;
            m.triangles.push([a + i, b + i, b + j]);
            m.triangles.push([a + i, b + j, a + j]);
        }
    };
    let bottom_out = ring(&mut m, r_out, 0.0);
    let top_out = ring(&mut m, r_out, h);
    let top_in = ring(&mut m, r_in, h);
    let bottom_in = ring(&mut m, r_in, base);
    band(&mut m, bottom_out, top_out);
    band(&mut m, top_out, top_in);
    band(&mut m, top_in, bottom_in);
    for (rim, y) in [(bottom_out, 0.0), (bottom_in, base)] {
        let c = m.vertices.len() as u32;
        m.vertices.push([0.0, y, 0.0]);
        for i in 0..seg as u32 {
            m.triangles.push([c, rim + i, rim + (i + 1) % seg as u32]);
        }
    }
    // Handle: half a torus in the x–y plane on the +x side, tube radius 6 mm.
    let (major, minor, cy) = (0.028f32, 0.006f32, 0.05f32);
    let (nu, nv) = (24usize, 12usize);
    let start = m.vertices.len() as u32;
    for i in 0..=nu {
        let u = -std::f32::consts::FRAC_PI_2 + std::f32::consts::PI * i as f32 / nu as f32;
        for j in 0..nv {
            let v = TAU * j as f32 / nv as f32;
            let rr = major + minor * v.cos();
            m.vertices.push([
                r_out - 0.004 + rr * u.cos(),
                cy + rr * u.sin(),
                minor * v.sin(),
            ]);
        }
    }
    for i in 0..nu as u32 {
        for j in 0..nv as u32 {
            let a = start + i * nv as u32 + j;
            let b = start + i * nv as u32 + (j + 1) % nv as u32;
            let (c, d) = (a + nv as u32, b + nv as u32);
            m.triangles.push([a, c, d]);
            m.triangles.push([a, d, b]);
        }
    }
    m
}

/// The demo cloud's viewpoint: Euler angles of [`Renderer::render`].
const DEMO_VIEW: [f32; 3] = [0.9, 0.6, 0.0];

/// The demo scene's viewpoint: the demo cloud's turned so the camera looks down on the table, on
/// the handle's side.
const SCENE_VIEW: [f32; 3] = [-0.9, 0.6, 0.0];

/// The demo cloud's camera: its resolution, no dropout, 1 mm of jitter in every view (the
/// renderer's default when the demo cloud was made).
fn demo_view_config(points: usize) -> ViewConfig {
    ViewConfig {
        resolution: 220,
        points,
        dropout_max: 0.0,
        jitter_sigma: 0.001,
        jitter_fixed: true,
        ..ViewConfig::default()
    }
}

/// Render the demo cloud: the synthetic mug seen from a fixed viewpoint, 20k points, as PCD
/// (binary_compressed). Deterministic: the bundled file is this function's output.
pub fn demo_cloud() -> anyhow::Result<Vec<u8>> {
    let r = Renderer::new(&synthetic_mug())?;
    let v = r.render(DEMO_VIEW, &demo_view_config(20_000), 1)?;
    Ok(pcd::write(&PointCloud::from_points(v.points), true))
}

/// The table top of [`demo_scene_mesh`]: a slab 60 cm square and 2 cm thick, its top 0.5 mm
/// below the mug's base (mesh frame, y up).
pub const TABLE_TOP: f32 = -0.0005;

/// Where the box of [`demo_scene_mesh`] stands: its low and high corners.
pub const SCENE_BOX: ([f32; 3], [f32; 3]) = ([-0.102, TABLE_TOP, -0.110], [-0.052, 0.05, -0.060]);

/// The demo mug on a table top, a 5 cm box standing 4 cm from it ([`TABLE_TOP`], [`SCENE_BOX`]).
pub fn demo_scene_mesh() -> Mesh {
    let mut m = synthetic_mug();
    m.append(&Mesh::cuboid(
        [-0.3, TABLE_TOP - 0.02, -0.3],
        [0.3, TABLE_TOP, 0.3],
    ));
    m.append(&Mesh::cuboid(SCENE_BOX.0, SCENE_BOX.1));
    m
}

/// The demo scene seen by the demo cloud's camera from above (`SCENE_VIEW`), aimed at the
/// mug: every ray's hit (no sampling), as a depth camera's frame gives it, and the camera pose.
pub fn demo_scene_view() -> anyhow::Result<crate::render::View> {
    Ok(scene_renderer()?.render(SCENE_VIEW, &demo_view_config(0), 1)?)
}

fn scene_renderer() -> anyhow::Result<Renderer> {
    let (centre, radius) = synthetic_mug().bounding_sphere();
    Ok(Renderer::framed(&demo_scene_mesh(), centre, radius)?)
}

/// [`demo_scene_view`]'s points as PCD (binary_compressed): the bundled demo scene.
pub fn demo_scene() -> anyhow::Result<Vec<u8>> {
    let v = demo_scene_view()?;
    Ok(pcd::write(&PointCloud::from_points(v.points), true))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_mug_is_mug_sized_and_renders() {
        let m = synthetic_mug();
        let (lo, hi) = m.bounds();
        assert!((hi[1] - lo[1] - 0.1).abs() < 1e-3);
        assert!(hi[0] > 0.06, "the handle sticks out on +x: {hi:?}");
        let r = Renderer::new(&m).unwrap();
        let v = r
            .render(
                DEMO_VIEW,
                &ViewConfig {
                    resolution: 64,
                    points: 256,
                    ..ViewConfig::default()
                },
                1,
            )
            .unwrap();
        assert!(v.hits > 300);
    }

    #[test]
    fn the_demo_cloud_is_the_bundled_file() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../static/demo/mug.pcd");
        assert!(demo_cloud().unwrap() == std::fs::read(path).unwrap());
    }

    #[test]
    fn the_demo_scene_is_the_bundled_file() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../static/demo/mug-on-table.pcd"
        );
        assert!(demo_scene().unwrap() == std::fs::read(path).unwrap());
    }

    #[test]
    fn isolating_the_demo_scene_keeps_the_mug_alone() {
        use tograsp_core::preprocess::{isolate, Isolation};
        // Without jitter, so each point's part is where it lies.
        let cfg = ViewConfig {
            jitter_sigma: 0.0,
            ..demo_view_config(0)
        };
        let v = scene_renderer()
            .unwrap()
            .render(SCENE_VIEW, &cfg, 1)
            .unwrap();
        let (lo, hi) = SCENE_BOX;
        let part: Vec<usize> = v
            .points_in_mesh_frame()
            .iter()
            .map(|p| {
                if p[1] <= TABLE_TOP + 1e-4 {
                    0
                } else if (0..3).all(|k| p[k] >= lo[k] - 1e-4 && p[k] <= hi[k] + 1e-4) {
                    2
                } else {
                    1
                }
            })
            .collect();
        let mut all = [0usize; 3];
        part.iter().for_each(|&p| all[p] += 1);
        let got = isolate(&v.points, &Isolation::default()).unwrap();
        let mut kept = [0usize; 3];
        got.indices.iter().for_each(|&i| kept[part[i]] += 1);
        assert!(all[0] > all[1] && all[2] > 500, "a scene: {all:?}");
        assert_eq!((kept[0], kept[2]), (0, 0), "{}", got.text());
        assert!(kept[1] * 100 >= all[1] * 95, "{kept:?} of {all:?}");
    }

    #[test]
    fn a_cuboid_is_closed_and_box_sized() {
        let b = Mesh::cuboid([0.0; 3], [1.0, 2.0, 3.0]);
        assert_eq!(b.bounds(), ([0.0; 3], [1.0, 2.0, 3.0]));
        let area: f32 = b.triangle_areas().iter().sum();
        assert!((area - 2.0 * (2.0 + 3.0 + 6.0)).abs() < 1e-5, "{area}");
        // Closed: every edge is shared by exactly two triangles.
        let mut edges = std::collections::HashMap::new();
        for t in &b.triangles {
            for k in 0..3 {
                let (a, c) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(c), a.max(c))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2), "{edges:?}");
    }
}
