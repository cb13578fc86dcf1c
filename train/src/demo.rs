//! The bundled demo: a procedural mug (this project's own geometry, so it can ship in the repo),
//! its rendered partial view (`static/demo/mug.pcd`), and the `demo` run that takes a cloud file
//! through the pipeline's preprocessing and draws it.

use crate::draw::{heat_color, Camera, Canvas, Rgb};
use crate::mesh::Mesh;
use crate::render::{Renderer, ViewConfig};
use nalgebra::UnitQuaternion;
use std::f32::consts::TAU;
use std::path::{Path, PathBuf};
use tograsp_core::io::{parse_cloud, pcd, ParseLimits};
use tograsp_core::preprocess::{sample_exactly, statistical_outlier_removal, Normalization};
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
    let v = r.render([0.9, 0.6], &cfg, 1)?;
    Ok(pcd::write(&PointCloud::from_points(v.points), true))
}

/// What a demo run measured.
#[derive(Debug, Clone)]
pub struct DemoReport {
    /// Points read.
    pub read: usize,
    /// Points dropped for NaN/Inf.
    pub dropped_non_finite: usize,
    /// Points left after outlier removal.
    pub after_outliers: usize,
    /// The normalisation applied to the network input.
    pub normalization: Normalization,
    /// The picture written.
    pub picture: PathBuf,
}

/// Take a cloud file through the preprocessing the networks get (clean, outlier removal, FPS to
/// 2048, centre and unit scale) and draw the raw and the sampled cloud side by side.
pub fn run_demo(cloud_path: &Path, out_dir: &Path) -> anyhow::Result<DemoReport> {
    let bytes = std::fs::read(cloud_path)?;
    let name = cloud_path.file_name().and_then(|n| n.to_str());
    let parsed = parse_cloud(&bytes, name, &ParseLimits::default())?;
    let raw = parsed.cloud;
    let kept = statistical_outlier_removal(&raw.points, 16, 2.0);
    let clean = raw.select(&kept);
    let idx = sample_exactly(&clean.points, 2048);
    let sampled = clean.select(&idx);
    let norm = Normalization::fit(&sampled.points);

    let size = 420;
    let rot = UnitQuaternion::identity();
    let cam = Camera::framing(&raw.points, rot, size);
    let depth_colors = |c: &PointCloud| -> Vec<Rgb> {
        let (lo, hi) = c.bounds().unwrap_or(([0.0; 3], [1.0; 3]));
        let span = (hi[2] - lo[2]).max(1e-6);
        c.points
            .iter()
            .map(|p| heat_color(1.0 - (p[2] - lo[2]) / span))
            .collect()
    };
    let mut sheet = Canvas::new(2 * size + 12, size + 40, [225, 225, 230])
        .ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let title = format!(
        "{} - {} points read, {} after outliers, 2048 sampled",
        name.unwrap_or("cloud"),
        raw.len(),
        clean.len()
    );
    sheet.text(8.0, 10.0, &title, 2.0, [30, 30, 40]);
    for (k, (label, cloud, r)) in [
        ("input (colour = depth)", &raw, 0.9f32),
        ("network input: fps 2048", &sampled, 1.8),
    ]
    .into_iter()
    .enumerate()
    {
        let mut p =
            Canvas::new(size, size, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
        p.points(&cam, &cloud.points, &depth_colors(cloud), r);
        p.text(8.0, 8.0, label, 2.0, [30, 30, 40]);
        sheet.blit(&p, 4 + k as i32 * (size as i32 + 4), 36);
    }
    let picture = out_dir.join("demo.png");
    sheet.save_png(&picture)?;
    Ok(DemoReport {
        read: raw.len(),
        dropped_non_finite: parsed.dropped_non_finite,
        after_outliers: clean.len(),
        normalization: norm,
        picture,
    })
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
                [0.9, 0.6],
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
