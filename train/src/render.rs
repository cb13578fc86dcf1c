//! Partial views: ray-cast a mesh through a pinhole camera from the paper's random viewpoints.
//!
//! The object is turned by Euler angles `(x, y, 0)` (x ∈ [0, 2π), y ∈ [−π/2, π/2]) about the centre
//! of its bounding box and placed in front of the camera at a distance where its bounding sphere
//! fills the field of view. The camera follows the optical convention (x right, y down, z forward).
//! Each pixel's ray is cast against the mesh's BVH (parry3d); hits become points in the camera
//! frame. Then Gaussian jitter (its σ drawn per view), random dropout and farthest point sampling
//! to a fixed size.
//! Everything is deterministic for a given seed.

use crate::mesh::Mesh;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;
use tograsp_core::preprocess::sample_exactly;
use tograsp_core::rng::SplitMix64;

/// How views are rendered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewConfig {
    /// Image width and height in pixels (rays per view = width · height).
    pub resolution: usize,
    /// Field of view, degrees.
    pub fov_deg: f32,
    /// Largest standard deviation of the per-point jitter, metres: each view draws its own σ in
    /// `[0, jitter_sigma)`, weighted towards smooth (`σ = jitter_sigma·u²`, u uniform), because
    /// real depth cameras range from sub-millimetre noise (the Mech-Mind captures in the shared
    /// data) to a few millimetres, and a network trained at one fixed σ reads smooth real surfaces
    /// as another kind of object.
    pub jitter_sigma: f32,
    /// Every view at σ = `jitter_sigma` instead of drawing its σ: the renders before
    /// 2026-12-14, on which the shipped IEN was trained (at 1 mm).
    pub jitter_fixed: bool,
    /// Jitter is clipped to ± this, metres.
    pub jitter_clip: f32,
    /// Largest share of points dropped (each view draws a share in [0, this)).
    pub dropout_max: f32,
    /// Points per view after farthest point sampling (0: every hit as it is, a depth camera's
    /// whole frame).
    pub points: usize,
    /// Also roll the camera about its optical axis by a uniform angle. The paper's protocol
    /// (Euler x ∈ [0, 2π), y ∈ [−π/2, π/2], z = 0) reaches every viewing direction, but each with one
    /// roll only: an upright mug seen from the side shows up upright from half the azimuths and
    /// upside down from the other half. A real camera can sit at any roll.
    pub camera_roll: bool,
}

impl Default for ViewConfig {
    fn default() -> Self {
        Self {
            resolution: 160,
            fov_deg: 40.0,
            jitter_sigma: 0.002,
            jitter_fixed: false,
            jitter_clip: 0.005,
            dropout_max: 0.3,
            points: 2048,
            camera_roll: false,
        }
    }
}

/// A rendered partial view.
#[derive(Debug, Clone)]
pub struct View {
    /// Points in the camera frame, metres (`points` of them; repeated when fewer rays hit).
    pub points: Vec<[f32; 3]>,
    /// Mesh frame → camera frame.
    pub object_to_camera: Isometry3<f32>,
    /// Rays that hit the mesh, before dropout and sampling.
    pub hits: usize,
    /// The Euler angles used (x, y, and the camera's roll z), radians.
    pub euler: [f32; 3],
    /// Focal length in pixels and the resolution, for drawing from the same camera.
    pub focal_px: f32,
}

impl View {
    /// The view's points in the mesh frame.
    pub fn points_in_mesh_frame(&self) -> Vec<[f32; 3]> {
        self.to_mesh_frame(&self.points)
    }

    /// Camera-frame `points` (this view's, or some of them) in the mesh frame.
    pub fn to_mesh_frame(&self, points: &[[f32; 3]]) -> Vec<[f32; 3]> {
        let inv = self.object_to_camera.inverse();
        points
            .iter()
            .map(|p| {
                let q = inv * Point3::from(*p);
                [q.x, q.y, q.z]
            })
            .collect()
    }
}

/// Why a view could not be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The mesh could not be turned into a BVH.
    #[error("mesh rejected by the ray caster: {0}")]
    BadMesh(String),
    /// No ray hit the object.
    #[error("no ray hit the object")]
    NoHits,
}

/// A mesh prepared for ray casting.
pub struct Renderer {
    shape: TriMesh,
    centre: [f32; 3],
    radius: f32,
}

impl Renderer {
    /// Build the BVH of `mesh`; views are framed on its bounding sphere.
    pub fn new(mesh: &Mesh) -> Result<Self, RenderError> {
        let (centre, radius) = mesh.bounding_sphere();
        Self::framed(mesh, centre, radius)
    }

    /// Build the BVH of `mesh`, with views framed on the sphere at `centre` of `radius` (mesh
    /// frame, metres): a camera aimed at one object of a scene, the rest in the background.
    pub fn framed(mesh: &Mesh, centre: [f32; 3], radius: f32) -> Result<Self, RenderError> {
        let verts: Vec<Point3<f32>> = mesh.vertices.iter().map(|v| Point3::from(*v)).collect();
        let shape = TriMesh::new(verts, mesh.triangles.clone())
            .map_err(|e| RenderError::BadMesh(format!("{e:?}")))?;
        Ok(Self {
            shape,
            centre,
            radius,
        })
    }

    /// The object's pose in the camera for Euler angles `(x, y, z)` (z: the camera's roll).
    pub fn object_to_camera(&self, euler: [f32; 3], cfg: &ViewConfig) -> Isometry3<f32> {
        let half = (cfg.fov_deg.to_radians() * 0.5).max(1e-3);
        let distance = self.radius / half.sin() * 1.05;
        let rot = UnitQuaternion::from_euler_angles(euler[0], euler[1], euler[2]);
        let c = Vector3::from(self.centre);
        Isometry3::from_parts(Translation3::new(0.0, 0.0, distance), rot)
            * Isometry3::from_parts(Translation3::from(-c), UnitQuaternion::identity())
    }

    /// Render the view at Euler angles `euler` with noise drawn from `seed`.
    pub fn render(
        &self,
        euler: [f32; 3],
        cfg: &ViewConfig,
        seed: u64,
    ) -> Result<View, RenderError> {
        let pose = self.object_to_camera(euler, cfg);
        let inv = pose.inverse();
        let n = cfg.resolution.max(1);
        let f = n as f32 * 0.5 / (cfg.fov_deg.to_radians() * 0.5).tan();
        let c = n as f32 * 0.5;
        let origin = inv * Point3::origin();
        let mut hits = Vec::with_capacity(n * n / 2);
        for v in 0..n {
            for u in 0..n {
                let d = Vector3::new((u as f32 + 0.5 - c) / f, (v as f32 + 0.5 - c) / f, 1.0);
                let ray = Ray::new(origin, inv * d);
                if let Some(t) = self.shape.cast_local_ray(&ray, f32::MAX, true) {
                    hits.push([d.x * t, d.y * t, d.z * t]);
                }
            }
        }
        if hits.is_empty() {
            return Err(RenderError::NoHits);
        }
        let total = hits.len();
        let mut rng = SplitMix64::new(seed);
        let drop = rng.uniform(0.0, f64::from(cfg.dropout_max)) as f32;
        // σ = max·u², u uniform: a third of the views under a tenth of the largest σ (near-smooth
        // sensors), the rest spread up to it.
        let sigma = if cfg.jitter_fixed {
            cfg.jitter_sigma
        } else {
            (rng.next_f64().powi(2) * f64::from(cfg.jitter_sigma)) as f32
        };
        let mut kept: Vec<[f32; 3]> = Vec::with_capacity(total);
        for p in hits {
            if (rng.next_f64() as f32) < drop {
                continue;
            }
            kept.push(p.map(|x| {
                let j = (rng.normal() as f32 * sigma).clamp(-cfg.jitter_clip, cfg.jitter_clip);
                x + j
            }));
        }
        let kept = if kept.is_empty() {
            vec![[0.0, 0.0, pose.translation.vector.z]]
        } else {
            kept
        };
        let points = match cfg.points {
            0 => kept,
            k => sample_exactly(&kept, k).iter().map(|&i| kept[i]).collect(),
        };
        Ok(View {
            points,
            object_to_camera: pose,
            hits: total,
            euler,
            focal_px: f,
        })
    }

    /// Render a view from the paper's random viewpoint distribution (with a random camera roll
    /// when [`ViewConfig::camera_roll`] asks for it).
    pub fn random_view(&self, cfg: &ViewConfig, seed: u64) -> Result<View, RenderError> {
        let mut r = SplitMix64::new(seed ^ 0x9e37_79b9);
        let ex = r.uniform(0.0, std::f64::consts::TAU) as f32;
        let ey = r.uniform(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2) as f32;
        let ez = r.uniform(0.0, std::f64::consts::TAU) as f32;
        self.render([ex, ey, if cfg.camera_roll { ez } else { 0.0 }], cfg, seed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed unit cube centred at the origin, 12 triangles.
    fn cube() -> Mesh {
        let mut text = String::new();
        for i in 0..8 {
            let p = [i & 1, i >> 1 & 1, i >> 2 & 1].map(|b| b as f32 - 0.5);
            text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        for f in [
            "1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6",
        ] {
            text += &format!("f {f}\n");
        }
        Mesh::parse_obj(&text, 0.1).unwrap()
    }

    #[test]
    fn view_points_lie_on_the_visible_surface() {
        let r = Renderer::new(&cube()).unwrap();
        let cfg = ViewConfig {
            jitter_sigma: 0.0,
            dropout_max: 0.0,
            points: 256,
            resolution: 64,
            ..ViewConfig::default()
        };
        let v = r.render([0.3, 0.2, 0.0], &cfg, 1).unwrap();
        assert_eq!(v.points.len(), 256);
        assert!(v.hits > 500);
        for p in v.points_in_mesh_frame() {
            // On the cube's surface: one coordinate at ±0.05.
            let m = p.iter().map(|x| x.abs()).fold(0.0, f32::max);
            assert!((m - 0.05).abs() < 1e-4, "{p:?}");
        }
        // Only faces that face the camera are seen: every point is on the camera side of the centre.
        let centre_depth = v.object_to_camera.translation.vector.z;
        let mean_depth: f32 = v.points.iter().map(|p| p[2]).sum::<f32>() / 256.0;
        assert!(mean_depth < centre_depth);
    }

    #[test]
    fn camera_roll_turns_the_view_about_the_optical_axis_only() {
        let r = Renderer::new(&cube()).unwrap();
        let paper = ViewConfig::default();
        let rolled = ViewConfig {
            camera_roll: true,
            ..ViewConfig::default()
        };
        for seed in 0..8 {
            let a = r.random_view(&paper, seed).unwrap().euler;
            let b = r.random_view(&rolled, seed).unwrap().euler;
            // The paper's protocol keeps z at 0; the roll leaves x and y as they were.
            assert_eq!(a[2], 0.0);
            assert_eq!([a[0], a[1]], [b[0], b[1]]);
            assert!((0.0..std::f32::consts::TAU).contains(&b[2]));
            // The rolled pose is the paper's pose turned about the camera's z axis.
            let roll = Isometry3::rotation(Vector3::z() * b[2]);
            let want = roll * r.object_to_camera(a, &paper);
            let got = r.object_to_camera(b, &rolled);
            assert!((want.to_homogeneous() - got.to_homogeneous()).abs().max() < 1e-5);
        }
        let rolls: Vec<f32> = (0..8)
            .map(|s| r.random_view(&rolled, s).unwrap().euler[2])
            .collect();
        assert!(rolls.iter().any(|&z| z > 1.0), "{rolls:?}");
    }

    /// The jitter's σ in each of eight views of the cube's front face (off the face's plane).
    fn jitter_sigmas(cfg: &ViewConfig) -> Vec<f32> {
        let r = Renderer::new(&cube()).unwrap();
        (0..8)
            .map(|seed| {
                let v = r.render([0.0, 0.0, 0.0], cfg, seed).unwrap();
                let off: Vec<f32> = v
                    .points_in_mesh_frame()
                    .iter()
                    .filter(|p| p[0].abs() < 0.04 && p[1].abs() < 0.04)
                    .map(|p| p[2].abs() - 0.05)
                    .collect();
                (off.iter().map(|d| d * d).sum::<f32>() / off.len() as f32).sqrt()
            })
            .collect()
    }

    #[test]
    fn fixed_jitter_gives_every_view_one_sigma_and_per_view_jitter_spreads_it() {
        let base = ViewConfig {
            dropout_max: 0.0,
            points: 1024,
            resolution: 64,
            jitter_sigma: 0.001,
            jitter_clip: 0.01,
            ..ViewConfig::default()
        };
        // Farthest point sampling favours the points jitter pushed out, so the σ measured on
        // the sampled points reads about 10% high; what matters is one σ for every view.
        let spread = |s: &[f32]| {
            s.iter()
                .fold((f32::MAX, 0.0f32), |(l, h), &x| (l.min(x), h.max(x)))
        };
        let fixed = jitter_sigmas(&ViewConfig {
            jitter_fixed: true,
            ..base
        });
        let (lo, hi) = spread(&fixed);
        assert!(
            lo > 0.0009 && hi < 0.0013 && hi - lo < 1e-4,
            "fixed σ = 1 mm: {fixed:?}"
        );
        let drawn = jitter_sigmas(&base);
        let (lo, hi) = spread(&drawn);
        assert!(hi < 0.0013, "drawn σ ≤ 1 mm: {drawn:?}");
        assert!(hi - lo > 3e-4, "per-view σ does not vary: {drawn:?}");
    }

    #[test]
    fn same_seed_same_view() {
        let r = Renderer::new(&cube()).unwrap();
        let cfg = ViewConfig {
            resolution: 48,
            points: 128,
            ..ViewConfig::default()
        };
        let a = r.random_view(&cfg, 9).unwrap();
        let b = r.random_view(&cfg, 9).unwrap();
        assert_eq!(a.points, b.points);
        assert_ne!(a.points, r.random_view(&cfg, 10).unwrap().points);
    }
}
