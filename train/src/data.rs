//! The paper's dataset (`../shared/data/affordance_grasps`): grasp files, meshes and splits.
//!
//! Each grasp file is ACRONYM-format HDF5 with task labels (see `../shared/data/README.md`):
//! `object/file`, `object/scale`, `grasps/transforms` + `grasps/qualities/flex/object_in_gripper`,
//! `grasps/transforms_adjust`, and `grasps/good_<task>` / `grasps/bad_<task>`. Poses are 4×4 row-major
//! homogeneous matrices, gripper frame → mesh frame (after [`crate::frames`] has checked it).

use nalgebra::Isometry3;
use std::path::{Path, PathBuf};
use tograsp_core::grasp::{pose_from_matrix, Category, Task};

/// Errors reading the dataset.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The dataset directory is not where it was looked for.
    #[error(
        "dataset not found at {0} (set TOGRASP_DATA to the folder holding affordance_grasps/)"
    )]
    NotFound(PathBuf),
    /// An HDF5 read failed.
    #[error("{path}: {source}")]
    Hdf5 {
        /// File being read.
        path: PathBuf,
        /// The library's error.
        source: hdf5::Error,
    },
    /// A file whose content does not have the expected shape.
    #[error("{path}: {reason}")]
    Malformed {
        /// File being read.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A file-system error.
    #[error("{path}: {source}")]
    Io {
        /// File being read.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// The dataset's root folders.
#[derive(Debug, Clone)]
pub struct DataRoot {
    /// `…/data` (holds `affordance_grasps/`, `gripper/`, `real_captures/`).
    pub root: PathBuf,
}

/// The entries of `dir`, or a [`DataError::Io`] naming it.
fn list_dir(dir: &Path) -> Result<std::fs::ReadDir, DataError> {
    std::fs::read_dir(dir).map_err(|source| DataError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

impl DataRoot {
    /// `$TOGRASP_DATA`, else the first of `../shared/data` and `../../shared/data` (relative to
    /// the current directory) that exists.
    pub fn discover() -> Result<Self, DataError> {
        let candidates: Vec<PathBuf> = match std::env::var_os("TOGRASP_DATA") {
            Some(p) => vec![PathBuf::from(p)],
            None => vec!["../shared/data".into(), "../../shared/data".into()],
        };
        candidates
            .iter()
            .find(|p| p.join("affordance_grasps").is_dir())
            .map(|p| Self { root: p.clone() })
            .ok_or_else(|| DataError::NotFound(candidates[0].clone()))
    }

    /// `affordance_grasps/`.
    pub fn grasps_dir(&self) -> PathBuf {
        self.root.join("affordance_grasps")
    }

    /// All grasp files (`grasps/*.h5`) of the six categories, sorted by name.
    pub fn grasp_files(&self) -> Result<Vec<PathBuf>, DataError> {
        let dir = self.grasps_dir().join("grasps");
        let rd = list_dir(&dir)?;
        let mut v: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "h5"))
            .filter(|p| ObjectId::from_path(p).is_some())
            .collect();
        v.sort();
        Ok(v)
    }

    /// The authors' real camera captures (`real_captures/{grasp_mug,mechmind,mechmind2}/*`), sorted
    /// within each folder.
    pub fn real_captures(&self) -> Result<Vec<PathBuf>, DataError> {
        let mut all = Vec::new();
        for sub in ["grasp_mug", "mechmind", "mechmind2"] {
            let dir = self.root.join("real_captures").join(sub);
            let rd = list_dir(&dir)?;
            let mut v: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            v.sort();
            all.extend(v);
        }
        Ok(all)
    }

    /// The authors' split. Per-category files (`splits/<Category>.json`) list `train` and `test`
    /// files; `splits/test.json` lists the novel objects. As released, 7 of the 13 novel files also
    /// appear in per-category training lists; a novel object must be unseen, so every file whose
    /// mesh is a novel object's mesh is taken out of training (listed in
    /// [`Split::removed_from_train`]).
    pub fn split(&self) -> Result<Split, DataError> {
        let dir = self.grasps_dir().join("splits");
        let mut split = Split::default();
        let rd = list_dir(&dir)?;
        let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for path in files
            .into_iter()
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
        {
            let text = std::fs::read_to_string(&path).map_err(|source| DataError::Io {
                path: path.clone(),
                source,
            })?;
            let v: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| DataError::Malformed {
                    path: path.clone(),
                    reason: e.to_string(),
                })?;
            let novel = path.file_name().is_some_and(|n| n == "test.json");
            for (key, list) in [("train", &mut split.train), ("test", &mut split.test)] {
                let names = v.get(key).and_then(|x| x.as_array());
                for n in names.into_iter().flatten().filter_map(|x| x.as_str()) {
                    list.push(n.to_string());
                    if novel && key == "test" {
                        split.novel.push(n.to_string());
                    }
                }
            }
        }
        for l in [&mut split.train, &mut split.test, &mut split.novel] {
            l.sort();
            l.dedup();
        }
        let model = |n: &str| ObjectId::from_path(Path::new(n)).map(|i| i.model);
        let novel_models: Vec<_> = split.novel.iter().filter_map(|n| model(n)).collect();
        let (keep, removed): (Vec<String>, Vec<String>) = split
            .train
            .drain(..)
            .partition(|n| model(n).is_none_or(|m| !novel_models.contains(&m)));
        split.train = keep;
        split.removed_from_train = removed;
        Ok(split)
    }
}

/// The authors' train/test split, by grasp-file name.
#[derive(Debug, Clone, Default)]
pub struct Split {
    /// Training files.
    pub train: Vec<String>,
    /// Test files (per-category test lists and the novel objects).
    pub test: Vec<String>,
    /// The novel test objects (`splits/test.json`).
    pub novel: Vec<String>,
    /// Files listed for training whose mesh is a novel object's, taken out of `train`.
    pub removed_from_train: Vec<String>,
}

/// What a grasp file's name says: `<Category>_<shapenet id>_<scale>.h5`.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectId {
    /// Object category.
    pub category: Category,
    /// ShapeNet model id.
    pub model: String,
    /// The file stem, unique per file (a mesh may appear at two scales).
    pub stem: String,
}

impl ObjectId {
    /// Parse a grasp file's path; `None` for files that are not one of the six categories.
    pub fn from_path(path: &Path) -> Option<Self> {
        let stem = path.file_stem()?.to_str()?.to_string();
        let mut parts = stem.splitn(3, '_');
        let category: Category = parts.next()?.parse().ok()?;
        let model = parts.next()?.to_string();
        parts.next()?;
        Some(Self {
            category,
            model,
            stem,
        })
    }

    /// A short name for tables: category and the first 8 characters of the model id.
    pub fn short(&self) -> String {
        format!(
            "{}_{}",
            self.category,
            &self.model[..self.model.len().min(8)]
        )
    }
}

/// One named array of grasp poses read from a file.
#[derive(Debug, Clone)]
pub struct GraspArray {
    /// Dataset path inside the file, e.g. `grasps/good_pour`.
    pub name: String,
    /// The task, for `good_*` / `bad_*` arrays.
    pub task: Option<Task>,
    /// Whether the array holds successful grasps.
    pub good: bool,
    /// The poses, gripper → mesh frame as stored (before frame correction).
    pub poses: Vec<Isometry3<f32>>,
}

/// A grasp file's content.
#[derive(Debug, Clone)]
pub struct GraspFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// What its name says.
    pub id: ObjectId,
    /// Mesh path relative to `affordance_grasps/`.
    pub mesh_file: String,
    /// Scale to apply to the mesh's vertices.
    pub scale: f64,
    /// Finger opening (twice `gripper/configuration`), metres.
    pub width: f32,
    /// `grasps/transforms` filtered to FleX successes, `grasps/transforms_adjust` likewise, and
    /// every `good_*` / `bad_*` array.
    pub arrays: Vec<GraspArray>,
}

impl GraspFile {
    /// Read a grasp file. Poses that are not rigid transforms are dropped and counted in the
    /// returned `rejected` number.
    pub fn read(path: &Path) -> Result<(Self, usize), DataError> {
        let h5 = |source| DataError::Hdf5 {
            path: path.to_path_buf(),
            source,
        };
        let malformed = |reason: String| DataError::Malformed {
            path: path.to_path_buf(),
            reason,
        };
        let id = ObjectId::from_path(path)
            .ok_or_else(|| malformed("name is not <Category>_<id>_<scale>.h5".into()))?;
        let f = hdf5::File::open(path).map_err(h5)?;
        let mesh_file = read_string(&f, "object/file").map_err(h5)?;
        let scale: f64 = f
            .dataset("object/scale")
            .and_then(|d| d.read_scalar())
            .map_err(h5)?;
        let half: Vec<f64> = f
            .dataset("gripper/configuration")
            .and_then(|d| d.read_raw())
            .unwrap_or_else(|_| vec![0.04]);
        let width = 2.0 * half.first().copied().unwrap_or(0.04) as f32;
        let mut rejected = 0usize;
        let mut arrays = Vec::new();
        let success: Vec<i64> = f
            .dataset("grasps/qualities/flex/object_in_gripper")
            .and_then(|d| d.read_raw())
            .map_err(h5)?;
        for name in ["grasps/transforms", "grasps/transforms_adjust"] {
            let (poses, bad) = read_poses(&f, name, Some(&success)).map_err(h5)?;
            rejected += bad;
            arrays.push(GraspArray {
                name: name.into(),
                task: None,
                good: true,
                poses,
            });
        }
        let group = f.group("grasps").map_err(h5)?;
        let mut names = group.member_names().map_err(h5)?;
        names.sort();
        for member in names {
            let (good, task) = if let Some(t) = member.strip_prefix("good_") {
                (true, t)
            } else if let Some(t) = member.strip_prefix("bad_") {
                (false, t)
            } else {
                continue;
            };
            let task: Task = task
                .parse()
                .map_err(|e: tograsp_core::grasp::UnknownName| malformed(e.to_string()))?;
            let full = format!("grasps/{member}");
            let (poses, bad) = read_poses(&f, &full, None).map_err(h5)?;
            rejected += bad;
            arrays.push(GraspArray {
                name: full,
                task: Some(task),
                good,
                poses,
            });
        }
        if !(scale.is_finite() && scale > 0.0) {
            return Err(malformed(format!("object/scale is {scale}")));
        }
        Ok((
            Self {
                path: path.to_path_buf(),
                id,
                mesh_file,
                scale,
                width,
                arrays,
            },
            rejected,
        ))
    }

    /// The array named `name`, if present.
    pub fn array(&self, name: &str) -> Option<&GraspArray> {
        self.arrays.iter().find(|a| a.name == name)
    }

    /// The good grasps of `task`, as stored.
    pub fn good(&self, task: Task) -> &[Isometry3<f32>] {
        self.arrays
            .iter()
            .find(|a| a.good && a.task == Some(task))
            .map_or(&[], |a| &a.poses)
    }
}

fn read_string(f: &hdf5::File, name: &str) -> hdf5::Result<String> {
    let d = f.dataset(name)?;
    if let Ok(s) = d.read_scalar::<hdf5::types::VarLenUnicode>() {
        return Ok(s.as_str().to_string());
    }
    let s = d.read_scalar::<hdf5::types::VarLenAscii>()?;
    Ok(s.as_str().to_string())
}

/// Read an `(N, 4, 4)` array; keep rows where `mask` (if any) is 1; drop non-rigid matrices.
fn read_poses(
    f: &hdf5::File,
    name: &str,
    mask: Option<&[i64]>,
) -> hdf5::Result<(Vec<Isometry3<f32>>, usize)> {
    let d = f.dataset(name)?;
    let shape = d.shape();
    // Empty arrays are stored with shape (0,).
    if shape.iter().product::<usize>() == 0 {
        return Ok((Vec::new(), 0));
    }
    if shape.len() != 3 || shape[1] != 4 || shape[2] != 4 {
        return Err(hdf5::Error::from(format!(
            "{name} has shape {shape:?}, not (N, 4, 4)"
        )));
    }
    let raw: Vec<f64> = d.read_raw()?;
    let mut poses = Vec::with_capacity(shape[0]);
    let mut rejected = 0;
    for (i, m) in raw.chunks_exact(16).enumerate() {
        if mask.is_some_and(|mk| mk.get(i).copied().unwrap_or(0) != 1) {
            continue;
        }
        let mat: [[f64; 4]; 4] = std::array::from_fn(|r| std::array::from_fn(|c| m[r * 4 + c]));
        match pose_from_matrix(&mat) {
            Ok(p) => poses.push(p),
            Err(_) => rejected += 1,
        }
    }
    Ok((poses, rejected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_ids_from_file_names() {
        let id = ObjectId::from_path(Path::new(
            "x/Mug_24651c3767aa5089e19f4cee87249aca_0.0001694943312161994.h5",
        ))
        .unwrap();
        assert_eq!(id.category, Category::Mug);
        assert_eq!(id.model, "24651c3767aa5089e19f4cee87249aca");
        assert_eq!(id.short(), "Mug_24651c37");
        assert!(ObjectId::from_path(Path::new("Table_abc_1.0.h5")).is_none());
        assert!(ObjectId::from_path(Path::new("Mug_only.h5")).is_none());
    }
}
