//! Drawing for pictures people look at: a canvas over a tiny-skia pixmap with a pinhole camera,
//! depth-sorted points, 3D line segments, colour maps and a built-in 5×7 bitmap font for labels.

use nalgebra::{Isometry3, Point3};
use std::path::Path;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};
use tograsp_core::grasp::Task;

/// An RGB colour.
pub use tograsp_core::colormap::Rgb;

/// A pinhole camera: world → camera pose, focal length and image centre, in pixels.
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    /// World (e.g. camera-of-the-view) frame → this camera's optical frame (x right, y down, z forward).
    pub world_to_camera: Isometry3<f32>,
    /// Focal length, pixels.
    pub focal: f32,
    /// Principal point, pixels.
    pub centre: [f32; 2],
}

impl Camera {
    /// A camera that frames `points` (world frame) from the direction of `world_to_camera`'s
    /// rotation: it is moved back along its z axis until everything fits in a `size`-pixel square.
    pub fn framing(
        points: &[[f32; 3]],
        rotation: nalgebra::UnitQuaternion<f32>,
        size: u32,
    ) -> Self {
        let rot_only = Isometry3::from_parts(Default::default(), rotation);
        let cam: Vec<Point3<f32>> = points.iter().map(|p| rot_only * Point3::from(*p)).collect();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in &cam {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if cam.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half = (0.5 * (hi[0] - lo[0])).max(0.5 * (hi[1] - lo[1])).max(1e-3) * 1.15;
        let focal = size as f32 * 0.5 / 0.6; // ~62° field of view
        let dist = half / 0.6 - lo[2] + half * 0.2;
        let shift = Isometry3::translation(-c[0], -c[1], dist);
        Self {
            world_to_camera: shift * rot_only,
            focal,
            centre: [size as f32 * 0.5; 2],
        }
    }

    /// Pixel coordinates and depth of a world point; `None` behind the camera.
    pub fn project(&self, p: &[f32; 3]) -> Option<(f32, f32, f32)> {
        let q = self.world_to_camera * Point3::from(*p);
        (q.z > 1e-4).then(|| {
            (
                self.centre[0] + self.focal * q.x / q.z,
                self.centre[1] + self.focal * q.y / q.z,
                q.z,
            )
        })
    }
}

/// A picture being drawn.
pub struct Canvas {
    /// The pixels.
    pub pixmap: Pixmap,
}

fn paint(c: Rgb) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c[0], c[1], c[2], 255));
    p.anti_alias = true;
    p
}

impl Canvas {
    /// A `w × h` canvas filled with `bg`.
    pub fn new(w: u32, h: u32, bg: Rgb) -> Option<Self> {
        let mut pixmap = Pixmap::new(w, h)?;
        pixmap.fill(Color::from_rgba8(bg[0], bg[1], bg[2], 255));
        Some(Self { pixmap })
    }

    /// Draw points as discs of `radius` pixels, far ones first so near ones stay on top.
    pub fn points(&mut self, cam: &Camera, pts: &[[f32; 3]], colors: &[Rgb], radius: f32) {
        let mut proj: Vec<(f32, f32, f32, Rgb)> = pts
            .iter()
            .zip(colors.iter().cycle())
            .filter_map(|(p, c)| cam.project(p).map(|(x, y, z)| (x, y, z, *c)))
            .collect();
        proj.sort_by(|a, b| b.2.total_cmp(&a.2));
        for (x, y, _, c) in proj {
            if let Some(path) = PathBuilder::from_circle(x, y, radius) {
                self.pixmap.fill_path(
                    &path,
                    &paint(c),
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
            }
        }
    }

    fn stroke(&mut self, pb: PathBuilder, color: Rgb, width: f32) {
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width,
                ..Stroke::default()
            };
            self.pixmap
                .stroke_path(&path, &paint(color), &stroke, Transform::identity(), None);
        }
    }

    /// Draw 3D segments.
    pub fn segments(&mut self, cam: &Camera, segs: &[[[f32; 3]; 2]], color: Rgb, width: f32) {
        let mut pb = PathBuilder::new();
        for s in segs {
            if let (Some(a), Some(b)) = (cam.project(&s[0]), cam.project(&s[1])) {
                pb.move_to(a.0, a.1);
                pb.line_to(b.0, b.1);
            }
        }
        self.stroke(pb, color, width);
    }

    /// Draw a 2D polyline in pixel coordinates.
    pub fn polyline(&mut self, pts: &[(f32, f32)], color: Rgb, width: f32) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        self.stroke(pb, color, width);
    }

    /// Fill a rectangle in pixel coordinates.
    pub fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, color: Rgb) {
        if let Some(r) = Rect::from_xywh(x, y, w, h) {
            self.pixmap
                .fill_rect(r, &paint(color), Transform::identity(), None);
        }
    }

    /// Write `text` with the built-in font, top-left at `(x, y)`, each font pixel `scale` pixels.
    pub fn text(&mut self, x: f32, y: f32, text: &str, scale: f32, color: Rgb) {
        let mut cx = x;
        for ch in text.chars() {
            let rows = glyph(ch);
            for (r, bits) in rows.iter().enumerate() {
                for c in 0..5 {
                    if bits >> (4 - c) & 1 == 1 {
                        self.rect(
                            cx + c as f32 * scale,
                            y + r as f32 * scale,
                            scale,
                            scale,
                            color,
                        );
                    }
                }
            }
            cx += 6.0 * scale;
        }
    }

    /// Copy `other` into this canvas at `(x, y)`.
    pub fn blit(&mut self, other: &Canvas, x: i32, y: i32) {
        self.pixmap.draw_pixmap(
            x,
            y,
            other.pixmap.as_ref(),
            &tiny_skia::PixmapPaint::default(),
            Transform::identity(),
            None,
        );
    }

    /// Save as PNG.
    pub fn save_png(&self, path: &Path) -> anyhow::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        self.pixmap.save_png(path)?;
        Ok(())
    }
}

/// Width in pixels of `text` at `scale`.
pub fn text_width(text: &str, scale: f32) -> f32 {
    text.chars().count() as f32 * 6.0 * scale
}

/// A colour per task, chosen to tell the seven apart.
pub fn task_color(t: Task) -> Rgb {
    match t {
        Task::Grasp => [230, 60, 50],
        Task::Wrap => [40, 150, 220],
        Task::Pour => [40, 170, 70],
        Task::Contain => [240, 170, 20],
        Task::Cut => [150, 70, 200],
        Task::Wear => [230, 100, 180],
        Task::Tooluse => [20, 180, 170],
    }
}

pub use tograsp_core::colormap::heat_color;

/// The 5×7 glyph of `c` (rows top to bottom, bit 4 leftmost); letters are drawn in capitals and
/// unknown characters as a box.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        'A' => [14, 17, 17, 31, 17, 17, 17],
        'B' => [30, 17, 17, 30, 17, 17, 30],
        'C' => [14, 17, 16, 16, 16, 17, 14],
        'D' => [28, 18, 17, 17, 17, 18, 28],
        'E' => [31, 16, 16, 30, 16, 16, 31],
        'F' => [31, 16, 16, 30, 16, 16, 16],
        'G' => [14, 17, 16, 23, 17, 17, 15],
        'H' => [17, 17, 17, 31, 17, 17, 17],
        'I' => [14, 4, 4, 4, 4, 4, 14],
        'J' => [7, 2, 2, 2, 2, 18, 12],
        'K' => [17, 18, 20, 24, 20, 18, 17],
        'L' => [16, 16, 16, 16, 16, 16, 31],
        'M' => [17, 27, 21, 21, 17, 17, 17],
        'N' => [17, 17, 25, 21, 19, 17, 17],
        'O' => [14, 17, 17, 17, 17, 17, 14],
        'P' => [30, 17, 17, 30, 16, 16, 16],
        'Q' => [14, 17, 17, 17, 21, 18, 13],
        'R' => [30, 17, 17, 30, 20, 18, 17],
        'S' => [15, 16, 16, 14, 1, 1, 30],
        'T' => [31, 4, 4, 4, 4, 4, 4],
        'U' => [17, 17, 17, 17, 17, 17, 14],
        'V' => [17, 17, 17, 17, 17, 10, 4],
        'W' => [17, 17, 17, 21, 21, 21, 10],
        'X' => [17, 17, 10, 4, 10, 17, 17],
        'Y' => [17, 17, 17, 10, 4, 4, 4],
        'Z' => [31, 1, 2, 4, 8, 16, 31],
        '0' => [14, 17, 19, 21, 25, 17, 14],
        '1' => [4, 12, 4, 4, 4, 4, 14],
        '2' => [14, 17, 1, 2, 4, 8, 31],
        '3' => [31, 2, 4, 2, 1, 17, 14],
        '4' => [2, 6, 10, 18, 31, 2, 2],
        '5' => [31, 16, 30, 1, 1, 17, 14],
        '6' => [6, 8, 16, 30, 17, 17, 14],
        '7' => [31, 1, 2, 4, 8, 8, 8],
        '8' => [14, 17, 17, 14, 17, 17, 14],
        '9' => [14, 17, 17, 15, 1, 2, 12],
        ' ' => [0; 7],
        '-' => [0, 0, 0, 31, 0, 0, 0],
        '_' => [0, 0, 0, 0, 0, 0, 31],
        '.' => [0, 0, 0, 0, 0, 12, 12],
        ',' => [0, 0, 0, 0, 12, 4, 8],
        ':' => [0, 12, 12, 0, 12, 12, 0],
        '%' => [24, 25, 2, 4, 8, 19, 3],
        '/' => [0, 1, 2, 4, 8, 16, 0],
        '(' => [2, 4, 8, 8, 8, 4, 2],
        ')' => [8, 4, 2, 2, 2, 4, 8],
        '=' => [0, 0, 31, 0, 31, 0, 0],
        '+' => [0, 4, 4, 31, 4, 4, 0],
        '#' => [10, 10, 31, 10, 31, 10, 10],
        '>' => [8, 4, 2, 1, 2, 4, 8],
        '<' => [2, 4, 8, 16, 8, 4, 2],
        '\'' => [4, 4, 8, 0, 0, 0, 0],
        _ => [31, 17, 17, 17, 17, 17, 31],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_marks_pixels_and_points_project() {
        let mut c = Canvas::new(64, 32, [255; 3]).unwrap();
        c.text(2.0, 2.0, "Mug 1", 2.0, [0; 3]);
        let dark = c.pixmap.pixels().iter().filter(|p| p.red() < 128).count();
        assert!(dark > 50);
        let cam = Camera::framing(&[[0.0, 0.0, 0.0], [0.1, 0.1, 0.0]], Default::default(), 100);
        let (x, y, _) = cam.project(&[0.05, 0.05, 0.0]).unwrap();
        assert!((x - 50.0).abs() < 1.0 && (y - 50.0).abs() < 1.0);
    }
}
