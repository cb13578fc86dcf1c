//! `inspect`: one PNG per object so a person can see the data is right — the mesh and a rendered
//! partial view, the good grasps coloured by task, and each task's affordance heatmap on the view.

use crate::affordance::{surface_affordance, AffordanceConfig, SurfaceAffordance};
use crate::draw::{heat_color, task_color, Camera, Canvas, Rgb};
use crate::frames::AlignedObject;
use crate::render::{Renderer, ViewConfig};
use nalgebra::Isometry3;
use std::path::{Path, PathBuf};
use tograsp_core::grasp::{panda, transform_points};

const PANEL: u32 = 360;
const HEADER: u32 = 34;
const GREY: Rgb = [190, 190, 195];
const INK: Rgb = [30, 30, 40];

fn wireframes(grasps: &[Isometry3<f32>], width: f32, max: usize) -> Vec<[[f32; 3]; 2]> {
    let step = grasps.len().div_ceil(max.max(1)).max(1);
    grasps
        .iter()
        .step_by(step)
        .flat_map(|g| panda::wireframe(width).map(|s| transform_points(g, &s)))
        .collect()
}

fn panel(title: &str) -> anyhow::Result<Canvas> {
    let mut c =
        Canvas::new(PANEL, PANEL, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    c.text(8.0, 8.0, title, 2.0, INK);
    Ok(c)
}

/// Draw the picture of `obj` with the best-covering of the views from seeds `seed..seed + 8`;
/// returns the PNG's path.
pub fn inspect_object(obj: &AlignedObject, out_dir: &Path, seed: u64) -> anyhow::Result<PathBuf> {
    let renderer = Renderer::new(&obj.mesh)?;
    let cfg = ViewConfig::default();
    // Of a few random viewpoints, show the one that sees most of the object.
    let mut view = renderer.random_view(&cfg, seed)?;
    for s in seed + 1..seed + 8 {
        let v = renderer.random_view(&cfg, s)?;
        if v.hits > view.hits {
            view = v;
        }
    }
    let view_pts = view.points_in_mesh_frame();
    let aff = surface_affordance(obj, &AffordanceConfig::default());
    let heat = aff.at(&view_pts);
    let tasks = obj.tasks();
    // Frame the surface and every drawn gripper, so no wireframe comes close to the camera.
    let mut framed = obj.surface.clone();
    for &t in &tasks {
        framed.extend(
            wireframes(&obj.good(t), obj.file.width, 12)
                .iter()
                .flatten(),
        );
    }
    let cam_all = Camera::framing(&framed, view.object_to_camera.rotation, PANEL);
    // The other panels are framed on the object alone, so it fills them.
    let cam = Camera::framing(&obj.surface, view.object_to_camera.rotation, PANEL);
    let width = obj.file.width;

    let mut panels = Vec::new();
    let mut p = panel("mesh + view")?;
    p.points(&cam, &obj.surface, &[GREY], 1.2);
    p.points(&cam, &view_pts, &[[40, 90, 200]], 1.6);
    p.text(
        8.0,
        PANEL as f32 - 22.0,
        &format!("{} pts, {} hits", view_pts.len(), view.hits),
        2.0,
        INK,
    );
    panels.push(p);

    let mut p = panel("good grasps")?;
    p.points(&cam_all, &obj.surface, &[GREY], 1.2);
    for (k, &t) in tasks.iter().enumerate() {
        p.segments(
            &cam_all,
            &wireframes(&obj.good(t), width, 12),
            task_color(t),
            1.6,
        );
        let y = PANEL as f32 - 22.0 - 18.0 * (tasks.len() - 1 - k) as f32;
        p.rect(8.0, y, 12.0, 12.0, task_color(t));
        p.text(26.0, y, t.name(), 2.0, INK);
    }
    panels.push(p);

    for &t in &tasks {
        let col = SurfaceAffordance::column(&heat, t);
        let colors: Vec<Rgb> = col.iter().map(|&v| heat_color(v)).collect();
        let mut p = panel(&format!("{} heatmap", t.name()))?;
        p.points(&cam, &view_pts, &colors, 2.0);
        p.segments(&cam, &wireframes(&obj.good(t), width, 5), [20, 20, 20], 1.2);
        let hot = col.iter().filter(|&&v| v >= 0.5).count();
        p.text(
            8.0,
            PANEL as f32 - 22.0,
            &format!(
                "{:.0}% pts >= 0.5",
                100.0 * hot as f32 / col.len().max(1) as f32
            ),
            2.0,
            INK,
        );
        panels.push(p);
    }

    let cols = panels.len().min(3) as u32;
    let rows = (panels.len() as u32).div_ceil(cols);
    let mut sheet = Canvas::new(
        cols * PANEL + (cols + 1) * 4,
        HEADER + rows * (PANEL + 4),
        [225, 225, 230],
    )
    .ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let title = format!(
        "{}  scale {:.3e}  view seed {seed}",
        obj.file.id.short(),
        obj.file.scale
    );
    sheet.text(8.0, 8.0, &title, 3.0, INK);
    for (i, p) in panels.iter().enumerate() {
        let (r, c) = (i as u32 / cols, i as u32 % cols);
        sheet.blit(
            p,
            (4 + c * (PANEL + 4)) as i32,
            (HEADER + r * (PANEL + 4)) as i32,
        );
    }
    let path = out_dir.join(format!("{}.png", obj.file.id.short()));
    sheet.save_png(&path)?;
    Ok(path)
}
