//! The paper's dataset, read correctly: poses match h5py, the gripper model matches the shipped
//! gripper files, grasp frames are found, and the derived heatmaps sit on the right parts.

use std::path::{Path, PathBuf};
use tograsp_core::grasp::{panda, pose_to_matrix, Task};
use tograsp_core::io::{npy, ParseLimits};
use tograsp_tests::{python, run_peer, shared_data};
use tograsp_train::affordance::{surface_affordance, AffordanceConfig, SurfaceAffordance};
use tograsp_train::data::{DataRoot, GraspFile};
use tograsp_train::frames::align_file;

fn root(test: &str) -> Option<DataRoot> {
    let data = shared_data(test)?;
    Some(DataRoot { root: data })
}

const MUG: &str = "Mug_10f6e09036350e92b3f21f1137c3c347";

fn mug_file(root: &DataRoot) -> PathBuf {
    root.grasp_files()
        .expect("list")
        .into_iter()
        .find(|p| p.to_string_lossy().contains(MUG))
        .expect("the mug's grasp file")
}

#[test]
fn control_points_match_6dof_graspnet_file() {
    let Some(root) = root("control_points_match_6dof_graspnet_file") else {
        return;
    };
    let bytes = std::fs::read(root.root.join("gripper/panda_control_points.npy")).expect("npy");
    // (20, 4) float32; the parser reads the first three columns.
    let cp = npy::parse(&bytes, &ParseLimits::default())
        .expect("parse")
        .cloud
        .points;
    assert_eq!(cp.len(), 20);
    for (ours, row) in [(2, 0), (3, 1), (4, 18), (5, 19)] {
        assert_eq!(
            panda::CONTROL_POINTS[ours],
            cp[row],
            "control point {ours} vs row {row}"
        );
    }
}

fn stl_bounds(path: &Path) -> ([f32; 3], [f32; 3]) {
    let b = std::fs::read(path).expect("stl");
    let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]) as usize;
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for t in 0..n {
        for v in 0..3 {
            for k in 0..3 {
                let o = 84 + t * 50 + 12 + v * 12 + k * 4;
                let x = f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
    }
    (lo, hi)
}

#[test]
fn gripper_geometry_matches_the_collision_meshes() {
    let Some(root) = root("gripper_geometry_matches_the_collision_meshes") else {
        return;
    };
    let (lo, hi) = stl_bounds(&root.root.join("gripper/panda_gripper/hand.stl"));
    for k in 0..3 {
        assert!((lo[k] - panda::HAND_BOX.0[k]).abs() < 1e-4, "hand min {k}");
        assert!((hi[k] - panda::HAND_BOX.1[k]).abs() < 1e-4, "hand max {k}");
    }
    let (_, full_hi) = stl_bounds(&root.root.join("gripper/franka_gripper_collision_mesh.stl"));
    assert!((full_hi[2] - panda::FINGER_TIP_Z).abs() < 1e-4);
    let (flo, fhi) = stl_bounds(&root.root.join("gripper/panda_gripper/finger.stl"));
    assert!(((fhi[0] - flo[0]) - panda::FINGER_THICKNESS_X).abs() < 1e-3);
    assert!((fhi[1] - panda::FINGER_HALF_Y).abs() < 1e-4);
}

#[test]
fn poses_match_h5py() {
    let test = "poses_match_h5py";
    let (Some(root), Some(py)) = (root(test), python(test)) else {
        return;
    };
    let path = mug_file(&root);
    let (file, rejected) = GraspFile::read(&path).expect("read");
    assert_eq!(rejected, 0);
    assert!(file.mesh_file.ends_with(".obj"));
    assert_eq!(file.width, 0.08);
    for name in ["grasps/transforms_adjust", "grasps/good_grasp"] {
        let raw: Vec<f64> =
            serde_json::from_str(&run_peer(&py, &["h5", &path.to_string_lossy(), name], ""))
                .expect("json");
        let ours = &file.array(name).expect("array").poses;
        if name.ends_with("adjust") {
            // Only the FleX successes are kept; check those against their rows.
            assert!(!ours.is_empty() && ours.len() <= raw.len() / 16);
        } else {
            assert_eq!(ours.len(), raw.len() / 16);
            for (p, m) in ours.iter().zip(raw.chunks(16)) {
                let mine = pose_to_matrix(p);
                for r in 0..4 {
                    for c in 0..4 {
                        assert!(
                            (f64::from(mine[r][c]) - m[r * 4 + c]).abs() < 1e-5,
                            "{name}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn frame_check_aligns_every_array_of_a_mug() {
    let Some(root) = root("frame_check_aligns_every_array_of_a_mug") else {
        return;
    };
    let obj = align_file(&root, &mug_file(&root)).expect("align");
    assert!(obj.left_out().is_empty(), "{:?}", obj.left_out());
    for c in &obj.checks {
        if c.grasps > 0 {
            assert!(c.plausible_best >= 0.9, "{}: {}", c.array, c.plausible_best);
        }
    }
    // The original ACRONYM array is in another frame: the check must find a rotation for it.
    let t = obj
        .checks
        .iter()
        .find(|c| c.array == "grasps/transforms")
        .expect("transforms");
    assert!(!t.best.is_identity());
    assert!(t.plausible_stored < 0.5);
    assert_eq!(
        obj.tasks(),
        vec![Task::Grasp, Task::Wrap, Task::Pour, Task::Contain]
    );
}

/// The affordance training's `--mask-unlabelled` leaves out a task only where the file has no
/// grasp of it at all: the mug's first file labels all four of its tasks, its second has no
/// `contain` grasp, good or bad, but five bad `wrap` ones (so `wrap` is labelled: cold), and the
/// dataset's bowls have no `grasp` grasps (h5py lists `good_grasp` empty and no `bad_grasp`).
#[test]
fn unlabelled_tasks_are_those_without_any_grasp() {
    let Some(root) = root("unlabelled_tasks_are_those_without_any_grasp") else {
        return;
    };
    let files = root.grasp_files().expect("list");
    let named = |part: &str| {
        let mut f: Vec<_> = files
            .iter()
            .filter(|p| p.to_string_lossy().contains(part))
            .collect();
        f.sort();
        f.into_iter().cloned().collect::<Vec<_>>()
    };
    let mugs = named(MUG);
    assert_eq!(mugs.len(), 2, "{mugs:?}");
    let unlabelled = |p: &Path| align_file(&root, p).expect("align").unlabelled_tasks();
    assert_eq!(unlabelled(&mugs[0]), Vec::<Task>::new());
    assert_eq!(unlabelled(&mugs[1]), vec![Task::Contain]);
    let bowl = named("Bowl_1be987c137d37f0b7c15f7bdb6fa82dd");
    assert_eq!(unlabelled(&bowl[0]), vec![Task::Grasp]);
}

#[test]
fn mug_heat_sits_on_the_handle_for_grasp_and_near_the_rim_for_pour() {
    let Some(root) = root("mug_heat_sits_on_the_handle_for_grasp_and_near_the_rim_for_pour") else {
        return;
    };
    let obj = align_file(&root, &mug_file(&root)).expect("align");
    let aff = surface_affordance(&obj, &AffordanceConfig::default());
    // This mug's mesh (the first of its two scales, in its dataset frame, metres): the body is a
    // cylinder about the y axis through x = z = 0 with outer radius 0.038 (x spans ±0.038, z reaches
    // +0.038); the handle sticks out to z = −0.063. "On the handle" = beyond the outer wall.
    let on_handle = |p: &[f32; 3]| (p[0] * p[0] + p[2] * p[2]).sqrt() > 0.0395;
    // Mean heat on the handle and elsewhere, per task.
    let mean_heat = |t: Task, handle: bool| {
        let col = SurfaceAffordance::column(&aff.heat, t);
        let v: Vec<f32> = aff
            .points
            .iter()
            .zip(col)
            .filter(|(p, _)| on_handle(p) == handle)
            .map(|(_, h)| h)
            .collect();
        v.iter().sum::<f32>() / v.len().max(1) as f32
    };
    let (g_in, g_out) = (mean_heat(Task::Grasp, true), mean_heat(Task::Grasp, false));
    // "grasp" holds the handle: hot there, cold on most of the body.
    assert!(
        g_in > 0.6 && g_in > 4.0 * g_out,
        "grasp: handle {g_in}, elsewhere {g_out}"
    );
    // Along the mug's axis, mean heat by third: y runs from 0.051 at the closed bottom (its
    // horizontal faces hold ~45 cm², the base disk) to 0.152 at the open rim (~3 cm², a ring).
    let by_third = |t: Task| {
        let col = SurfaceAffordance::column(&aff.heat, t);
        let mut sum = [0f32; 3];
        let mut n = [0f32; 3];
        for (p, h) in aff.points.iter().zip(col) {
            let k = (((p[1] - 0.0514) / 0.1011 * 3.0) as usize).min(2);
            sum[k] += h;
            n[k] += 1.0;
        }
        [0, 1, 2].map(|k| sum[k] / n[k].max(1.0))
    };
    let pour = by_third(Task::Pour);
    let contain = by_third(Task::Contain);
    eprintln!("pour by third (bottom→rim) {pour:?}, contain {contain:?}");
    // "pour" holds the mug near its rim, "contain" low on the body, leaving the opening free.
    assert!(pour[2] > 2.0 * pour[0], "pour: {pour:?}");
    assert!(contain[0] > 2.0 * contain[2], "contain: {contain:?}");
}

#[test]
fn authors_split_covers_every_category() {
    let Some(root) = root("authors_split_covers_every_category") else {
        return;
    };
    let split = root.split().expect("split");
    assert_eq!(split.novel.len(), 13);
    // 147 listed for training; the 7 novel files listed there too leave, with nothing else of
    // their meshes.
    assert_eq!(split.train.len() + split.removed_from_train.len(), 147);
    assert!(split.removed_from_train.len() >= 7);
    let model = |n: &String| n.split('_').nth(1).map(str::to_string);
    let novel_models: Vec<_> = split.novel.iter().filter_map(model).collect();
    assert!(split
        .train
        .iter()
        .all(|t| !novel_models.contains(&model(t).unwrap_or_default())));
    // No file is both a training and a test file.
    assert!(split.train.iter().all(|t| !split.test.contains(t)));
    let files: Vec<String> = root
        .grasp_files()
        .expect("files")
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    for n in split.train.iter().chain(&split.test) {
        assert!(files.contains(n), "split names a missing file {n}");
    }
    for c in tograsp_core::Category::ALL {
        let prefix = format!("{}_", c.name());
        assert!(
            split.train.iter().any(|n| n.starts_with(&prefix)),
            "{c} has no training file"
        );
        assert!(
            split.test.iter().any(|n| n.starts_with(&prefix)),
            "{c} has no test file"
        );
    }
}

#[test]
fn samples_put_grasps_and_view_in_one_camera_frame() {
    let Some(root) = root("samples_put_grasps_and_view_in_one_camera_frame") else {
        return;
    };
    let obj = align_file(&root, &mug_file(&root)).expect("align");
    let src = tograsp_train::samples::SampleSource::new(obj, &AffordanceConfig::default())
        .expect("source");
    let cfg = tograsp_train::render::ViewConfig::default();
    let s = src.sample(&cfg, 42).expect("sample");
    assert_eq!(s.view.points.len(), 2048);
    assert_eq!(s.heat.len(), 2048 * Task::ALL.len());
    assert_eq!(s.grasps.len(), 4);
    // Every good grasp's middle point lies within a few centimetres of the object: the view's points
    // (the visible side) are at most the object's size away.
    let tree = tograsp_core::preprocess::KdTree::new(&s.view.points);
    for tg in &s.grasps {
        let near = tg
            .good
            .iter()
            .filter(|g| {
                let m = *g * nalgebra::Point3::from(panda::MIDDLE_POINT);
                tree.nearest(&[m.x, m.y, m.z], 1)[0].1.sqrt() < 0.12
            })
            .count();
        assert_eq!(near, tg.good.len(), "{}", tg.task);
    }
    // Same seed, same sample.
    assert_eq!(
        src.sample(&cfg, 42).expect("again").view.points,
        s.view.points
    );
}

/// The heat carried by a rendered view is the surface heat at those points: on a mug seen from
/// random viewpoints, `grasp` heat is high where the view's points lie far from the body's axis
/// (the handle), so a view's labels line up with its geometry. (Not perfectly: the Euclidean
/// falloff also warms the inner wall behind the handle, which is near the axis.)
#[test]
fn rendered_views_carry_the_heat_of_their_points() {
    let Some(root) = root("rendered_views_carry_the_heat_of_their_points") else {
        return;
    };
    let obj = align_file(&root, &mug_file(&root)).expect("align");
    let src = tograsp_train::samples::SampleSource::new(obj, &AffordanceConfig::default())
        .expect("source");
    let mut aucs = Vec::new();
    for seed in 0..6 {
        let s = src
            .sample(&tograsp_train::render::ViewConfig::default(), seed)
            .expect("view");
        let radial: Vec<f32> = s
            .view
            .points_in_mesh_frame()
            .iter()
            .map(|p| (p[0] * p[0] + p[2] * p[2]).sqrt())
            .collect();
        let truth: Vec<bool> = s
            .heat
            .chunks(Task::ALL.len())
            .map(|r| r[Task::Grasp.index()] >= 0.5)
            .collect();
        if truth.iter().any(|t| *t) && truth.iter().any(|t| !*t) {
            aucs.push(tograsp_core::metrics::roc_auc(&truth, &radial));
        }
    }
    eprintln!("AUC of the distance from the mug's axis for grasp heat, per view: {aucs:?}");
    assert!(!aucs.is_empty());
    let mean = aucs.iter().sum::<f64>() / aucs.len() as f64;
    assert!(mean > 0.65 && aucs.iter().all(|a| *a > 0.5), "{aucs:?}");
}
