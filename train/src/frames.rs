//! Which frame each grasp array lives in, relative to its mesh — measured, not assumed.
//!
//! A grasp is geometrically plausible when mesh surface lies between the finger pads
//! ([`panda::in_closing_region`]) and not inside the hand or fingers ([`panda::in_gripper_body`]).
//! For every array of every file, [`check_array`] tries the 24 axis-aligned rotations of the mesh
//! frame on a sample of grasps, keeps the one with the most plausible grasps, and measures the
//! share of plausible grasps under it. [`align_file`] applies the result, and leaves out (with the
//! reason) any array that no rotation aligns.

use crate::data::{GraspArray, GraspFile};
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion};
use tograsp_core::grasp::{panda, Task};
use tograsp_core::preprocess::KdTree;

/// The least share of plausible grasps for an array to count as aligned.
pub const MIN_PLAUSIBLE: f32 = 0.5;
/// Surface points sampled per mesh for the check.
pub const SURFACE_SAMPLES: usize = 3000;
/// Grasps tried per rotation when searching, and grasps measured for the reported share.
pub const SEARCH_GRASPS: usize = 24;
/// Grasps measured for the reported share.
pub const MEASURE_GRASPS: usize = 200;
/// At least this many surface samples must lie between the pads.
pub const MIN_CLOSING_HITS: usize = 2;
/// At most this many surface samples may lie inside the gripper's boxes (they over-approximate it).
pub const MAX_BODY_HITS: usize = 2;

/// An axis-aligned rotation (a signed permutation matrix with determinant +1) and its name,
/// written as the images of x, y, z: `"+x+y+z"` is the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisRotation {
    /// The rotation.
    pub rotation: Rotation3<f32>,
    /// Rows of the matrix as signed axes, e.g. `"+y+z+x"`.
    pub name: [u8; 6],
}

impl AxisRotation {
    /// The name as text.
    pub fn label(&self) -> String {
        String::from_utf8_lossy(&self.name).into_owned()
    }

    /// Whether this is the identity.
    pub fn is_identity(&self) -> bool {
        &self.name == b"+x+y+z"
    }
}

/// The 24 proper axis-aligned rotations, identity first.
pub fn axis_rotations() -> Vec<AxisRotation> {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut out = Vec::with_capacity(24);
    for p in perms {
        for signs in 0..8u8 {
            let s = [0, 1, 2].map(|k| if signs >> k & 1 == 1 { -1.0f32 } else { 1.0 });
            let m = Matrix3::from_fn(|r, c| if c == p[r] { s[r] } else { 0.0 });
            if m.determinant() > 0.0 {
                let mut name = [0u8; 6];
                for r in 0..3 {
                    name[2 * r] = if s[r] < 0.0 { b'-' } else { b'+' };
                    name[2 * r + 1] = b"xyz"[p[r]];
                }
                out.push(AxisRotation {
                    rotation: Rotation3::from_matrix_unchecked(m),
                    name,
                });
            }
        }
    }
    out
}

/// Counts of surface samples in the two regions of one grasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contact {
    /// Samples between the finger pads.
    pub closing: usize,
    /// Samples inside the hand or fingers.
    pub body: usize,
}

impl Contact {
    /// Surface between the pads, none (within tolerance) inside the gripper.
    pub fn plausible(&self) -> bool {
        self.closing >= MIN_CLOSING_HITS && self.body <= MAX_BODY_HITS
    }
}

/// A mesh's surface samples with a k-d tree for range queries.
pub struct Surface<'a> {
    points: &'a [[f32; 3]],
    tree: KdTree<'a>,
}

/// Radius around the gripper's centre that holds all of its boxes.
const GRIPPER_REACH: f32 = 0.16;
const GRIPPER_CENTRE: [f32; 3] = [0.0, 0.0, 0.043];

impl<'a> Surface<'a> {
    /// Index `points` (surface samples, mesh frame).
    pub fn new(points: &'a [[f32; 3]]) -> Self {
        Self {
            points,
            tree: KdTree::new(points),
        }
    }

    /// The samples (mesh frame).
    pub fn points(&self) -> &[[f32; 3]] {
        self.points
    }

    /// Surface samples near `pose`'s gripper, as indices, with their gripper-frame coordinates.
    pub fn near_gripper(&self, pose: &Isometry3<f32>, out: &mut Vec<usize>) -> Vec<[f32; 3]> {
        let c = pose * Point3::from(GRIPPER_CENTRE);
        self.tree.within(&[c.x, c.y, c.z], GRIPPER_REACH, out);
        let inv = pose.inverse();
        out.iter()
            .map(|&i| {
                let q = inv * Point3::from(self.points[i]);
                [q.x, q.y, q.z]
            })
            .collect()
    }

    /// Region counts for the grasp `pose` at opening `width`.
    pub fn contact(&self, pose: &Isometry3<f32>, width: f32) -> Contact {
        let mut idx = Vec::new();
        let local = self.near_gripper(pose, &mut idx);
        Contact {
            closing: local
                .iter()
                .filter(|p| panda::in_closing_region(p, width))
                .count(),
            body: local
                .iter()
                .filter(|p| panda::in_gripper_body(p, width))
                .count(),
        }
    }
}

/// The result of checking one array.
#[derive(Debug, Clone)]
pub struct ArrayCheck {
    /// The array's name in the file.
    pub array: String,
    /// Its task (for good_/bad_ arrays).
    pub task: Option<Task>,
    /// Whether it holds good grasps.
    pub good: bool,
    /// Grasps in the array.
    pub grasps: usize,
    /// The rotation that aligns it best.
    pub best: AxisRotation,
    /// Share of measured grasps that are plausible under `best`.
    pub plausible_best: f32,
    /// Share plausible as stored (identity).
    pub plausible_stored: f32,
}

impl ArrayCheck {
    /// Whether the array is aligned well enough to use.
    pub fn aligned(&self) -> bool {
        self.grasps == 0 || self.plausible_best >= MIN_PLAUSIBLE
    }
}

fn spread(n: usize, k: usize) -> impl Iterator<Item = usize> {
    let k = k.min(n);
    (0..k).map(move |i| i * n / k)
}

fn share(
    surface: &Surface,
    poses: &[Isometry3<f32>],
    rot: &Rotation3<f32>,
    width: f32,
    k: usize,
) -> f32 {
    let r = Isometry3::from_parts(
        Default::default(),
        UnitQuaternion::from_rotation_matrix(rot),
    );
    let idx: Vec<usize> = spread(poses.len(), k).collect();
    if idx.is_empty() {
        return 0.0;
    }
    let ok = idx
        .iter()
        .filter(|&&i| surface.contact(&(r * poses[i]), width).plausible())
        .count();
    ok as f32 / idx.len() as f32
}

/// Check one array against the mesh surface (see the module docs).
pub fn check_array(surface: &Surface, array: &GraspArray, width: f32) -> ArrayCheck {
    let rots = axis_rotations();
    let scores: Vec<f32> = rots
        .iter()
        .map(|r| share(surface, &array.poses, &r.rotation, width, SEARCH_GRASPS))
        .collect();
    // Prefer the identity on ties: a stored frame that works is not second-guessed.
    let best = (0..rots.len())
        .max_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(b.cmp(&a)))
        .unwrap_or(0);
    let measure =
        |r: &AxisRotation| share(surface, &array.poses, &r.rotation, width, MEASURE_GRASPS);
    let plausible_stored = measure(&rots[0]);
    let plausible_best = if best == 0 {
        plausible_stored
    } else {
        measure(&rots[best])
    };
    let (best, plausible_best) = if plausible_best > plausible_stored {
        (rots[best], plausible_best)
    } else {
        (rots[0], plausible_stored)
    };
    ArrayCheck {
        array: array.name.clone(),
        task: array.task,
        good: array.good,
        grasps: array.poses.len(),
        best,
        plausible_best,
        plausible_stored,
    }
}

/// A grasp file with its mesh and the grasp arrays in the mesh frame.
#[derive(Debug, Clone)]
pub struct AlignedObject {
    /// The file it came from.
    pub file: GraspFile,
    /// The mesh, scaled to metres.
    pub mesh: Mesh,
    /// Surface samples used for the check (mesh frame).
    pub surface: Vec<[f32; 3]>,
    /// One check per array.
    pub checks: Vec<ArrayCheck>,
}

impl AlignedObject {
    /// Good grasps for `task` in the mesh frame, or empty when the array was left out.
    pub fn good(&self, task: Task) -> Vec<Isometry3<f32>> {
        self.poses(|a| a.good && a.task == Some(task))
    }

    /// Bad (failed) grasps for `task` in the mesh frame, or empty when left out.
    pub fn bad(&self, task: Task) -> Vec<Isometry3<f32>> {
        self.poses(|a| !a.good && a.task == Some(task))
    }

    /// The tasks this object has aligned good grasps for.
    pub fn tasks(&self) -> Vec<Task> {
        self.category_tasks(|t| !self.good(t).is_empty())
    }

    /// The tasks of the object's category that this file leaves unlabelled: no aligned grasp of
    /// the task at all, good or bad. (Most of the dataset's bowls have no `grasp` grasps, and some
    /// mugs no `wrap` ones; a task with bad grasps only is labelled: nothing there serves it.)
    pub fn unlabelled_tasks(&self) -> Vec<Task> {
        self.category_tasks(|t| self.good(t).is_empty() && self.bad(t).is_empty())
    }

    /// The tasks of the object's category for which `pick` holds.
    fn category_tasks(&self, pick: impl Fn(Task) -> bool) -> Vec<Task> {
        let tasks = self.file.id.category.tasks().iter().copied();
        tasks.filter(|&t| pick(t)).collect()
    }

    fn poses(&self, pick: impl Fn(&GraspArray) -> bool) -> Vec<Isometry3<f32>> {
        let Some((a, c)) = self
            .file
            .arrays
            .iter()
            .zip(&self.checks)
            .find(|(a, _)| pick(a))
        else {
            return Vec::new();
        };
        if !c.aligned() {
            return Vec::new();
        }
        let r = Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_rotation_matrix(&c.best.rotation),
        );
        a.poses.iter().map(|p| r * p).collect()
    }

    /// Arrays left out because no rotation aligns them, with the reason.
    pub fn left_out(&self) -> Vec<String> {
        self.checks
            .iter()
            .filter(|c| !c.aligned())
            .map(|c| {
                format!(
                    "{}: {} — best rotation {} makes only {:.0}% of grasps plausible",
                    self.file.id.short(),
                    c.array,
                    c.best.label(),
                    100.0 * c.plausible_best
                )
            })
            .collect()
    }
}

/// Errors loading an aligned object.
#[derive(Debug, thiserror::Error)]
pub enum AlignError {
    /// Reading the grasp file failed.
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    /// Reading the mesh failed.
    #[error("{path}: {source}")]
    Mesh {
        /// Mesh path.
        path: std::path::PathBuf,
        /// The error.
        source: crate::mesh::MeshError,
    },
}

/// Read a grasp file and its mesh, check every array, and return the aligned object.
pub fn align_file(
    root: &crate::data::DataRoot,
    path: &std::path::Path,
) -> Result<AlignedObject, AlignError> {
    let (file, _rejected) = GraspFile::read(path)?;
    let mesh_path = root.grasps_dir().join(&file.mesh_file);
    let mesh = Mesh::read_obj(&mesh_path, file.scale).map_err(|source| AlignError::Mesh {
        path: mesh_path.clone(),
        source,
    })?;
    let surface_pts = mesh.sample_surface(SURFACE_SAMPLES, 0x5eed);
    let checks = {
        let surface = Surface::new(&surface_pts);
        file.arrays
            .iter()
            .map(|a| check_array(&surface, a, file.width))
            .collect()
    };
    Ok(AlignedObject {
        file,
        mesh,
        surface: surface_pts,
        checks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, Vector3};

    #[test]
    fn there_are_24_distinct_proper_rotations() {
        let r = axis_rotations();
        assert_eq!(r.len(), 24);
        assert!(r[0].is_identity());
        for (i, a) in r.iter().enumerate() {
            assert!((a.rotation.matrix().determinant() - 1.0).abs() < 1e-6);
            for b in &r[i + 1..] {
                assert!(a.rotation.angle_to(&b.rotation) > 0.1);
            }
        }
    }

    /// A slab of surface samples: the plane z = 0.09 between x ∈ [−0.02, 0.02].
    fn slab() -> Vec<[f32; 3]> {
        let mut v = Vec::new();
        for i in 0..41 {
            for j in 0..21 {
                v.push([-0.02 + i as f32 * 0.001, -0.01 + j as f32 * 0.001, 0.09]);
            }
        }
        v
    }

    #[test]
    fn grasp_around_a_slab_is_plausible_and_a_rotated_one_is_not() {
        let pts = slab();
        let s = Surface::new(&pts);
        let ok = s.contact(&Isometry3::identity(), 0.08);
        assert!(ok.plausible(), "{ok:?}");
        // Turned 90° about y the slab cuts through a finger and the palm region instead.
        let turned = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f32::consts::FRAC_PI_2),
        );
        assert!(!s.contact(&turned, 0.08).plausible());
        // Pulled back 8 cm, the slab sits in the palm.
        assert!(!s
            .contact(&Isometry3::translation(0.0, 0.0, 0.06), 0.08)
            .plausible());
    }

    #[test]
    fn check_finds_the_rotation_that_undoes_a_rotated_array() {
        let pts = slab();
        let s = Surface::new(&pts);
        let rot = axis_rotations()[7];
        let inv = Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_rotation_matrix(&rot.rotation.inverse()),
        );
        let poses: Vec<_> = (0..10)
            .map(|i| inv * Isometry3::translation(i as f32 * 0.001, 0.0, 0.0))
            .collect();
        let arr = GraspArray {
            name: "t".into(),
            task: None,
            good: true,
            poses,
        };
        let c = check_array(&s, &arr, 0.08);
        assert_eq!(c.plausible_stored, 0.0);
        assert_eq!(c.plausible_best, 1.0);
        assert!(!c.best.is_identity());
    }
}
