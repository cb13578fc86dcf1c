//! Per-point affordance ground truth for each task, from where that task's good grasps touch the
//! object (the dataset has no 3D AffordanceNet labels, so they are derived; DESIGN.md §2).
//!
//! 1. Contacts: for each good grasp of a task (mesh frame), the mesh surface samples that lie in the
//!    gripper's closing region ([`panda::in_closing_region`]) — the part of the object the grasp holds.
//! 2. Surface heat: each surface sample gets `max over contacts c of exp(−|p − c|² / 2σ²)`, with
//!    σ = [`AffordanceConfig::sigma`] (5 mm): 1 on held surface, falling smoothly to 0 about 3σ away.
//!    The falloff is Euclidean, so it also reaches through walls thinner than about σ (a mug's
//!    inner wall behind its handle); a geodesic falloff would not.
//! 3. A view's points take the heat of their nearest surface sample.
//!
//! Heatmaps are row-major `points × 7`, one column per task in [`Task::ALL`] order; columns of
//! tasks the category does not have are 0.

use crate::frames::{AlignedObject, Surface};
use tograsp_core::grasp::{panda, Task};
use tograsp_core::preprocess::KdTree;

/// How the ground truth is derived.
#[derive(Debug, Clone, PartialEq)]
pub struct AffordanceConfig {
    /// Falloff of the heat around contact points, metres.
    pub sigma: f32,
    /// Most good grasps used per task (spread evenly over the array).
    pub max_grasps: usize,
    /// Label only the surface within this distance (metres) of the pads' middle along the
    /// approach axis, instead of the whole closing region ([`contacts`]); `None`, the default,
    /// is what the shipped weights trained on.
    pub pad_band: Option<f32>,
    /// The tasks whose labels [`Self::pad_band`] narrows; `None`: every task. (The band was
    /// made for `grasp`, whose closing regions on a mug's handle reach the wall behind it;
    /// narrowing `pour` and `contain` to the rim's band paints real mugs cold.)
    pub pad_band_tasks: Option<Vec<Task>>,
}

impl Default for AffordanceConfig {
    fn default() -> Self {
        Self {
            sigma: 0.005,
            max_grasps: 400,
            pad_band: None,
            pad_band_tasks: None,
        }
    }
}

/// Heat over an object's surface samples, per task.
#[derive(Debug, Clone)]
pub struct SurfaceAffordance {
    /// Surface samples, mesh frame.
    pub points: Vec<[f32; 3]>,
    /// Row-major `points × 7`.
    pub heat: Vec<f32>,
}

/// Contact points of `grasps` (mesh frame) on the surface: the samples in each grasp's closing
/// region, the part of the object the pads hold; with `band`, only those within that distance of
/// the pads' middle along the approach axis. The closing region is as deep as the fingers (46
/// mm), and at the full opening it takes in more than the pads hold: for a grasp on a mug's handle
/// it reaches the wall behind it (`examples/mug_labels.rs` measures how much). (Taking only the samples each finger reaches
/// first was tried: with the gripper's box model the fingertips graze neighbouring surface, e.g. a
/// mug's wall behind its handle, and those grazes would win; the held part is the better label.)
pub fn contacts(
    surface: &Surface,
    grasps: &[nalgebra::Isometry3<f32>],
    width: f32,
    band: Option<f32>,
) -> Vec<[f32; 3]> {
    let in_band = |l: &[f32; 3]| band.is_none_or(|b| (l[2] - panda::MIDDLE_POINT[2]).abs() <= b);
    let mut idx = Vec::new();
    let mut out = Vec::new();
    for g in grasps {
        let local = surface.near_gripper(g, &mut idx);
        out.extend(
            idx.iter()
                .zip(&local)
                .filter(|(_, l)| panda::in_closing_region(l, width) && in_band(l))
                .map(|(&i, _)| surface.points()[i]),
        );
    }
    out
}

/// Heat of each of `points` from the `contacts`, `exp(−d²/2σ²)` to the nearest contact.
pub fn heat_from_contacts(points: &[[f32; 3]], contacts: &[[f32; 3]], sigma: f32) -> Vec<f32> {
    if contacts.is_empty() {
        return vec![0.0; points.len()];
    }
    let tree = KdTree::new(contacts);
    points
        .iter()
        .map(|p| {
            let d2 = tree.nearest(p, 1).first().map_or(f32::INFINITY, |x| x.1);
            (-d2 / (2.0 * sigma * sigma)).exp()
        })
        .collect()
}

impl AffordanceConfig {
    /// The pad band that narrows `task`'s labels, if any.
    pub fn band_of(&self, task: Task) -> Option<f32> {
        let narrowed = self
            .pad_band_tasks
            .as_ref()
            .is_none_or(|tasks| tasks.contains(&task));
        self.pad_band.filter(|_| narrowed)
    }
}

/// Surface heat for every task of an aligned object.
pub fn surface_affordance(obj: &AlignedObject, cfg: &AffordanceConfig) -> SurfaceAffordance {
    let surface = Surface::new(&obj.surface);
    let n = obj.surface.len();
    let mut heat = vec![0.0f32; n * Task::ALL.len()];
    for task in obj.tasks() {
        let good = obj.good(task);
        let step = good.len().div_ceil(cfg.max_grasps.max(1)).max(1);
        let used: Vec<_> = good.iter().step_by(step).copied().collect();
        let c = contacts(&surface, &used, obj.file.width, cfg.band_of(task));
        let h = heat_from_contacts(&obj.surface, &c, cfg.sigma);
        for (i, v) in h.into_iter().enumerate() {
            heat[i * Task::ALL.len() + task.index()] = v;
        }
    }
    SurfaceAffordance {
        points: obj.surface.clone(),
        heat,
    }
}

impl SurfaceAffordance {
    /// Heat for arbitrary points (mesh frame): each takes its nearest surface sample's row.
    pub fn at(&self, points: &[[f32; 3]]) -> Vec<f32> {
        let tree = KdTree::new(&self.points);
        let m = Task::ALL.len();
        let mut out = Vec::with_capacity(points.len() * m);
        for p in points {
            let i = tree.nearest(p, 1).first().map_or(0, |x| x.0);
            out.extend_from_slice(&self.heat[i * m..(i + 1) * m]);
        }
        out
    }

    /// One task's column.
    pub fn column(heat: &[f32], task: Task) -> Vec<f32> {
        heat.iter()
            .skip(task.index())
            .step_by(Task::ALL.len())
            .copied()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_is_one_at_contacts_and_falls_off() {
        let pts = [[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.05, 0.0, 0.0]];
        let h = heat_from_contacts(&pts, &[[0.0, 0.0, 0.0]], 0.01);
        assert_eq!(h[0], 1.0);
        assert!((h[1] - (-0.5f32).exp()).abs() < 1e-6);
        assert!(h[2] < 1e-5);
        assert_eq!(heat_from_contacts(&pts, &[], 0.01), vec![0.0; 3]);
    }

    #[test]
    fn contacts_are_the_surface_between_the_pads() {
        // Samples along x at z = 0.09 (between the pads) and at z = 0.2 (beyond the fingertips).
        let mut pts: Vec<[f32; 3]> = (0..21)
            .map(|i| [-0.05 + i as f32 * 0.005, 0.0, 0.09])
            .collect();
        pts.push([0.0, 0.0, 0.2]);
        let s = Surface::new(&pts);
        let c = contacts(&s, &[nalgebra::Isometry3::identity()], 0.08, None);
        // The samples strictly between the pads (|x| < 0.04) at z = 0.09; not the one beyond the tips.
        assert!((15..=17).contains(&c.len()), "{}", c.len());
        assert!(c.iter().all(|p| p[0].abs() < 0.04 && p[2] == 0.09));
    }

    #[test]
    fn a_pad_band_keeps_only_the_surface_level_with_the_pads() {
        // A handle at the pads' middle (z = 0.09) and a wall behind it, deeper (z = 0.108), both
        // inside the closing region.
        let mut pts: Vec<[f32; 3]> = (0..9)
            .map(|i| [-0.004 + i as f32 * 0.001, 0.0, 0.09])
            .collect();
        pts.extend((0..9).map(|i| [-0.03 + i as f32 * 0.0075, 0.0, 0.108]));
        let s = Surface::new(&pts);
        let id = [nalgebra::Isometry3::identity()];
        let all = contacts(&s, &id, 0.08, None);
        assert_eq!(all.len(), 18, "the whole region takes the wall too");
        let band = contacts(&s, &id, 0.08, Some(0.01));
        assert_eq!(band.len(), 9);
        assert!(
            band.iter().all(|p| p[2] == 0.09),
            "only the handle: {band:?}"
        );
    }

    #[test]
    fn the_pad_band_narrows_only_the_tasks_it_names() {
        let every = AffordanceConfig {
            pad_band: Some(0.01),
            ..AffordanceConfig::default()
        };
        assert_eq!(every.band_of(Task::Pour), Some(0.01));
        let grasp_only = AffordanceConfig {
            pad_band_tasks: Some(vec![Task::Grasp]),
            ..every.clone()
        };
        assert_eq!(grasp_only.band_of(Task::Grasp), Some(0.01));
        assert_eq!(grasp_only.band_of(Task::Pour), None);
        let no_band = AffordanceConfig {
            pad_band: None,
            ..grasp_only
        };
        assert_eq!(no_band.band_of(Task::Grasp), None);
    }

    #[test]
    fn column_extracts_one_task() {
        let m = Task::ALL.len();
        let mut heat = vec![0.0; 2 * m];
        heat[Task::Pour.index()] = 0.5;
        heat[m + Task::Pour.index()] = 0.25;
        assert_eq!(
            SurfaceAffordance::column(&heat, Task::Pour),
            vec![0.5, 0.25]
        );
    }
}
