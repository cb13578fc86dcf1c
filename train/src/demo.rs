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

/// Render the demo cloud: the synthetic mug seen from a fixed viewpoint, 20k points, as PCD
/// (binary_compressed). Deterministic: the bundled file is this function's output.
pub fn demo_cloud() -> anyhow::Result<Vec<u8>> {
    let r = Renderer::new(&synthetic_mug())?;
    let cfg = ViewConfig {
        resolution: 220,
        points: 20_000,
        dropout_max: 0.0,
        ..ViewConfig::default()
    };
    let v = r.render([0.9, 0.6, 0.0], &cfg, 1)?;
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
                [0.9, 0.6, 0.0],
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
}
