//! The shipped lite weights (`static/models`) load and put grasps on the bundled demo mug: ranked,
//! with high scores, and with the object between the fingers.

use burn::tensor::Device;
use nalgebra::Point3;
use std::path::PathBuf;
use tograsp_core::grasp::{panda, Task};
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::pipeline::{detect, DetectOptions, VisualScore};

mod common;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The generator seed the tests build their networks with ([`common::seeded`]).
const SEED: u64 = 7;

/// The shipped networks, built under [`common::seeded`].
fn shipped_models(device: &Device) -> tograsp_core::pipeline::Models {
    common::exclusive(|| {
        tograsp_train::detect::load_models(&root().join("static/models"), device)
            .expect("shipped weights load")
    })
}

/// The bundled demo cloud (`static/demo/mug.pcd`).
fn demo_cloud() -> tograsp_core::PointCloud {
    bundled("mug.pcd")
}

/// A bundled cloud of `static/demo`.
fn bundled(name: &str) -> tograsp_core::PointCloud {
    let bytes = std::fs::read(root().join("static/demo").join(name)).expect("bundled cloud");
    parse_cloud(&bytes, Some(name), &ParseLimits::default())
        .expect("parse")
        .cloud
}

/// On the bundled demo scene (the demo mug on a table top, a box beside it: a depth camera's
/// whole frame), detection with the object isolated puts all ten grasps on the mug, and no grasp
/// the checks keep has its hand or fingers in the table top, though the networks never saw the
/// table. Checked on the object alone, some of the same candidates would reach into it.
#[test]
fn on_the_demo_scene_the_isolated_mugs_grasps_clear_the_table() {
    use tograsp_core::api::isolate_points;
    use tograsp_core::pipeline::detect_among;
    use tograsp_core::preprocess::Isolation;
    use tograsp_train::demo::{demo_scene_view, TABLE_TOP};
    let device = Device::flex();
    let models = shipped_models(&device);
    let cloud = bundled("mug-on-table.pcd");
    let view = demo_scene_view().expect("the scene renders");
    let scene = isolate_points(&cloud.points, &Isolation::default()).expect("isolate");
    assert!(
        scene.obstacles.len() > scene.object.len(),
        "{}",
        scene.report.text
    );
    let object = tograsp_core::PointCloud::from_points(scene.object);
    let run = |obstacles: &[[f32; 3]], opts: &DetectOptions| {
        tograsp_core::nets::block_on(detect_among(&models, &object, obstacles, opts))
            .expect("detect")
    };
    // The table top itself, 40 cm square about the mug on a 2 mm grid, in the camera frame:
    // where the hand and fingers must not be, seen by the camera or not.
    let table: Vec<Point3<f32>> = (0..200)
        .flat_map(|i| (0..200).map(move |j| (i, j)))
        .map(|(i, j)| {
            let p = [-0.2 + 0.002 * i as f32, TABLE_TOP, -0.2 + 0.002 * j as f32];
            view.object_to_camera * Point3::from(p)
        })
        .collect();
    let in_table = |g: &tograsp_core::grasp::Grasp| {
        let inv = g.pose.inverse();
        table
            .iter()
            .filter(|p| panda::in_gripper_body(&(inv * *p).coords.into(), g.width))
            .count()
    };
    for task in [Task::Grasp, Task::Pour] {
        let d = run(
            &scene.obstacles,
            &DetectOptions {
                task,
                ..Default::default()
            },
        );
        assert_eq!(d.grasps.len(), 10, "{task}: {}", d.candidates);
        for (k, g) in d.grasps.iter().enumerate() {
            let middle = g.pose * Point3::from(panda::MIDDLE_POINT);
            let m = view.to_mesh_frame(&[[middle.x, middle.y, middle.z]])[0];
            // The mug: 4 cm in radius about the y axis, its handle out to x = 7 cm, 10 cm tall.
            assert!(
                m[0].hypot(m[2]) < 0.08 && (0.0..0.12).contains(&m[1]),
                "{task} #{k}: its middle at {m:?} (mesh frame) is off the mug"
            );
        }
    }
    // Every candidate the checks keep, ranked by S_C alone.
    let every = DetectOptions {
        fine: None,
        top_k: 256,
        draws: 1,
        ..Default::default()
    };
    let among = run(&scene.obstacles, &every);
    let alone = run(&[], &every);
    assert!(among.grasps.len() > 20, "{}", among.candidates);
    let hits =
        |d: &tograsp_core::pipeline::Detection| d.grasps.iter().filter(|g| in_table(g) > 0).count();
    assert_eq!(
        hits(&among),
        0,
        "of {} kept grasps, some have the table top in the hand or fingers",
        among.grasps.len()
    );
    assert!(
        hits(&alone) > 0 && alone.candidates.colliding < among.candidates.colliding,
        "on the object alone {} of {} kept grasps reach into the table ({} against {})",
        hits(&alone),
        alone.grasps.len(),
        alone.candidates,
        among.candidates
    );
}

/// On the bundled demo scene, a robot that can only reach down onto the table asks for grasps
/// within 45° of straight down (the table's downward normal, in the camera's frame): it gets ten
/// grasps on the mug, every one coming down inside the cone, and the detection says how many
/// candidates the cone dropped. Without the cone some of the ten come in from the side.
#[test]
fn an_approach_cone_from_above_keeps_the_scenes_grasps_coming_down() {
    use tograsp_core::api::isolate_points;
    use tograsp_core::grasp::ApproachCone;
    use tograsp_core::pipeline::detect_among;
    use tograsp_core::preprocess::Isolation;
    let device = Device::flex();
    let models = shipped_models(&device);
    let cloud = bundled("mug-on-table.pcd");
    let view = tograsp_train::demo::demo_scene_view().expect("the scene renders");
    let scene = isolate_points(&cloud.points, &Isolation::default()).expect("isolate");
    let object = tograsp_core::PointCloud::from_points(scene.object);
    // Mesh frame y up: down is −y, turned into the camera's frame.
    let down = view.object_to_camera.rotation * nalgebra::Vector3::new(0.0, -1.0, 0.0);
    let cone = ApproachCone::new(down.into(), 45.0).expect("a cone");
    let run = |approach| {
        let opts = DetectOptions {
            approach,
            ..Default::default()
        };
        tograsp_core::nets::block_on(detect_among(&models, &object, &scene.obstacles, &opts))
            .expect("detect")
    };
    let free = run(None);
    assert_eq!(free.candidates.off_approach, 0);
    assert!(
        free.grasps.iter().any(|g| !cone.admits(&g.pose)),
        "without the cone every grasp already comes down: the test would show nothing"
    );
    let coned = run(Some(cone));
    assert_eq!(coned.grasps.len(), 10, "{}", coned.candidates);
    assert!(coned.candidates.off_approach > 0, "{}", coned.candidates);
    for (k, g) in coned.grasps.iter().enumerate() {
        let angle = cone.angle_deg(&g.pose);
        assert!(
            angle <= 45.0 + 1e-3,
            "#{k} comes in {angle:.1}° from straight down"
        );
        let middle = g.pose * Point3::from(panda::MIDDLE_POINT);
        let m = view.to_mesh_frame(&[[middle.x, middle.y, middle.z]])[0];
        assert!(
            m[0].hypot(m[2]) < 0.08 && (0.0..0.12).contains(&m[1]),
            "#{k}: its middle at {m:?} (mesh frame) is off the mug"
        );
    }
}

#[test]
fn shipped_weights_grasp_the_demo_mug() {
    let device = Device::flex();
    let models = shipped_models(&device);
    let cloud = demo_cloud();
    for task in [Task::Grasp, Task::Pour] {
        let d = tograsp_core::nets::block_on(detect(
            &models,
            &cloud,
            &DetectOptions {
                task,
                ..Default::default()
            },
        ))
        .expect("detect");
        assert_eq!(d.grasps.len(), 10);
        assert!(d.grasps.windows(2).all(|w| w[0].score >= w[1].score));
        assert!(
            d.parts[0].coarse > 0.5,
            "{task}: the evaluator's score of the best grasp {}",
            d.parts[0].coarse
        );
        // The five best grasps hold the object: cloud points between the pads at the chosen
        // opening, and few inside the hand or fingers.
        for g in &d.grasps[..5] {
            let inv = g.pose.inverse();
            let local: Vec<[f32; 3]> = cloud
                .points
                .iter()
                .map(|p| {
                    let q = inv * Point3::from(*p);
                    [q.x, q.y, q.z]
                })
                .collect();
            let held = local
                .iter()
                .filter(|q| panda::in_closing_region(q, g.width))
                .count();
            let inside = local
                .iter()
                .filter(|q| panda::in_gripper_body(q, g.width))
                .count();
            eprintln!("{task}: held {held}, inside {inside}");
            assert!(held >= 20, "{task}: only {held} points between the pads");
            assert!(
                inside * 4 <= held,
                "{task}: {inside} points inside the gripper, {held} held"
            );
        }
    }
}

/// A detection that gets fewer than `top_k` grasps from its first `candidates` proposals draws
/// more, up to `draws` rounds, and ranks them all together: on the demo mug, 192 candidates a
/// round for 5 grasps (measured with the shipped networks: 2 grasps from one round, 5 after three;
/// with the IEN shipped before, 3 and 5 after two, and before the depth search checked the dense
/// cloud, 1 from one round and 5 after five. The IEN shipped until 2026-12-21,
/// `static/models/previous-ien`, has its 5 in the first round, so with it this test has nothing
/// to draw for and says so).
#[test]
fn detection_draws_more_candidates_until_enough_grasps_pass() {
    use tograsp_core::pipeline::MAX_DRAWS;
    const CANDIDATES: usize = 192;
    let device = Device::flex();
    let models = shipped_models(&device);
    let cloud = demo_cloud();
    let run = |draws: usize, top_k: usize| {
        tograsp_core::nets::block_on(detect(
            &models,
            &cloud,
            &DetectOptions {
                candidates: CANDIDATES,
                top_k,
                draws,
                ..Default::default()
            },
        ))
        .expect("detect")
    };
    let once = run(1, 5);
    assert_eq!(once.candidates.proposed, CANDIDATES);
    let first = once.grasps.len();
    assert!((1..5).contains(&first), "{first} grasps from one round");
    let more = run(MAX_DRAWS, 5);
    let rounds = more.candidates.proposed / CANDIDATES;
    eprintln!(
        "one round: {first} grasps; {rounds} rounds: {} grasps ({})",
        more.grasps.len(),
        more.candidates
    );
    assert_eq!(more.candidates.proposed % CANDIDATES, 0);
    assert!(rounds > 1 && rounds < MAX_DRAWS, "{rounds} rounds");
    assert_eq!(more.grasps.len(), 5);
    // It stopped at the first round that had enough.
    assert!(run(rounds - 1, 5).grasps.len() < 5);
    // The first round's candidates are among them all, so each rank is at least as good.
    for (a, b) in once.grasps.iter().zip(&more.grasps) {
        assert!(b.score >= a.score, "{} then {}", a.score, b.score);
    }
    // As many grasps as the first round gives: no second round, the same grasps.
    let enough = run(MAX_DRAWS, first);
    assert_eq!(enough.candidates.proposed, CANDIDATES);
    assert_eq!(enough.grasps, once.grasps);
}

/// The depth search turns proposals the checks would drop into grasps they keep, on the demo mug
/// with the shipped IEN, the checks made on the whole input on a 3 mm grid: each one moved only
/// along its own approach axis, by no more than the reach, and the number kept well up over the
/// two tasks (measured at seed 0: `grasp` 5 → 31 of 256, `pour` 1 → 84; with the IEN shipped
/// before, 0 → 33 and 5 → 99, and when the search checked the networks' 1,024 samples, 0 → 34
/// and 9 → 110, with the IEN before that, `static/models/pooled-ien`, 1 → 28 and 3 → 105, with
/// the one shipped until 2026-12-21, `previous-ien`, 83 → 167 and 62 → 169; the bound asks for
/// 1.5 times as many and 60 more).
#[test]
fn the_depth_search_saves_demo_mug_proposals_by_moving_them_along_their_approach() {
    use tograsp_core::pipeline::{fit, propose, settle_depth, Fit, Prepared, DEPTH_SEARCH};
    let device = Device::flex();
    let models = shipped_models(&device);
    let cloud = demo_cloud();
    let prepared = Prepared::new(&models.config, &cloud);
    // The cloud the checks and the search see: the whole input on a 3 mm grid.
    let checked = &prepared.dense;
    let (mut before, mut after) = (0, 0);
    for task in [Task::Grasp, Task::Pour] {
        let raw = tograsp_core::nets::block_on(propose(
            &models,
            &prepared,
            &DetectOptions {
                task,
                depth_search: 0.0,
                ..Default::default()
            },
        ))
        .expect("propose");
        let settled = tograsp_core::nets::block_on(propose(
            &models,
            &prepared,
            &DetectOptions {
                task,
                ..Default::default()
            },
        ))
        .expect("propose");
        // Each proposal comes with what the checks make of it where it ends up: the verdict of
        // checking it again, the opening up to float rounding (the search moves the points, a
        // check again moves the gripper).
        for p in [&raw, &settled] {
            assert_eq!(p.fits.len(), p.poses.len());
            for (f, pose) in p.fits.iter().zip(&p.poses) {
                match (f, fit(checked, pose)) {
                    (Fit::Kept { width: a }, Fit::Kept { width: b }) => {
                        assert!((a - b).abs() < 1e-5, "opening {a} against {b}")
                    }
                    (f, again) => assert_eq!(*f, again),
                }
            }
        }
        let (raw, settled) = (raw.poses, settled.poses);
        assert_eq!(raw.len(), settled.len());
        let (mut kept_before, mut kept_after) = (0, 0);
        for (r, s) in raw.iter().zip(&settled) {
            let kept_raw = fit(checked, r).is_kept();
            kept_before += kept_raw as usize;
            kept_after += fit(checked, s).is_kept() as usize;
            // Same orientation; the offset lies along the approach axis, within reach.
            assert!(r.rotation.angle_to(&s.rotation) < 1e-5);
            let offset = r.inverse() * s;
            let t = offset.translation.vector;
            assert!(t.x.abs() < 1e-5 && t.y.abs() < 1e-5, "{t:?}");
            assert!(t.z.abs() <= DEPTH_SEARCH + 1e-5, "{t:?}");
            if kept_raw {
                assert_eq!(r, s, "a proposal the checks keep is left where it is");
            }
            assert_eq!(
                settle_depth(checked, r, DEPTH_SEARCH).map(|(p, _)| p),
                fit(checked, s).is_kept().then_some(*s),
            );
        }
        eprintln!(
            "{task}: {kept_before} of {} kept at the IEN's depths, {kept_after} after the search",
            raw.len()
        );
        assert!(
            kept_after >= kept_before,
            "{task}: the search lost candidates"
        );
        before += kept_before;
        after += kept_after;
    }
    assert!(
        2 * after >= 3 * before && after >= before + 60,
        "{before} kept before the search, {after} after"
    );
}

/// The shipped affordance network must read the authors' real captures (Mech-Mind, nearly
/// noise-free) as mugs, as it reads rendered ones: the mug's tasks (grasp, pour, contain) clearly
/// warmer than the tasks mugs lack (cut, wear, tooluse), and `grasp` hot on a part, not on the whole
/// cloud. (Weights trained at one fixed render noise painted every real capture cold, so the fine
/// ranking could not move a grasp.)
#[test]
fn shipped_affordance_network_reads_real_mugs_as_mugs() {
    let Some(data) =
        tograsp_tests::shared_data("shipped_affordance_network_reads_real_mugs_as_mugs")
    else {
        return;
    };
    let device = Device::flex();
    let models = shipped_models(&device);
    for name in ["mug1_real.pcd", "mug2_real.pcd"] {
        let path = data.join("real_captures/grasp_mug").join(name);
        let bytes = std::fs::read(&path).expect("real capture");
        let cloud = parse_cloud(&bytes, Some(name), &ParseLimits::default())
            .expect("parse")
            .cloud;
        let d = tograsp_core::nets::block_on(detect(
            &models,
            &cloud,
            &DetectOptions {
                task: Task::Grasp,
                ..Default::default()
            },
        ))
        .expect("detect");
        let heat = d.heat.as_ref().expect("a heatmap");
        let mean = |tasks: &[Task]| {
            let cols: Vec<f32> = tasks
                .iter()
                .flat_map(|&t| tograsp_core::pipeline::heat_column(heat, t))
                .collect();
            cols.iter().sum::<f32>() / cols.len() as f32
        };
        let mug = mean(&[Task::Grasp, Task::Pour, Task::Contain]);
        let other = mean(&[Task::Cut, Task::Wear, Task::Tooluse]);
        let grasp = tograsp_core::pipeline::heat_column(heat, Task::Grasp);
        let hot = grasp.iter().filter(|&&v| v >= 0.5).count() as f32 / grasp.len() as f32;
        eprintln!(
            "{name}: mean heat of the mug's tasks {mug:.3}, of the others {other:.3}; grasp hot on {:.1}%",
            hot * 100.0
        );
        assert!(mug > 0.1 && mug > 10.0 * other, "{name}: not read as a mug");
        assert!(
            (0.005..=0.6).contains(&hot),
            "{name}: grasp hot on {:.1}% of the points",
            hot * 100.0
        );
    }
}

/// On the authors' five real knife captures (`real_captures/mechmind2`), 4–6% of the points lie in
/// small clumps 5–28 cm from the blade (flying pixels, specks of the background). Left in, the
/// shipped affordance network reads no `cut` on any knife (presence 0.00 on all five: the clumps
/// take a share of the sampled points and pull the cloud's centre off the knife); left out, as
/// detection does by default ([`tograsp_core::api::object_points`]), it reads `cut` present on
/// four of them (0.51–0.94), and the clumps stay in as obstacles.
#[test]
fn leaving_out_stray_clumps_lets_the_network_read_the_real_knives_as_knives() {
    use tograsp_core::api::object_points;
    use tograsp_core::pipeline::detect_among;
    use tograsp_core::presence::{presence_threshold, Presence};
    let Some(data) = tograsp_tests::shared_data(
        "leaving_out_stray_clumps_lets_the_network_read_the_real_knives_as_knives",
    ) else {
        return;
    };
    let device = Device::flex();
    let models = shipped_models(&device);
    let opts = DetectOptions {
        task: Task::Cut,
        draws: 1,
        ..Default::default()
    };
    let (mut read_cut, mut read_cut_kept) = (0, 0);
    for k in 1..=5 {
        let name = format!("knife{k}.xyz");
        let bytes = std::fs::read(data.join("real_captures/mechmind2").join(&name)).expect("knife");
        let points = parse_cloud(&bytes, Some(&name), &ParseLimits::default())
            .expect("parse")
            .cloud
            .points;
        let mut cut = [0.0; 2];
        for (keep, presence) in [false, true].into_iter().zip(&mut cut) {
            let found = object_points(points.clone(), None, keep).expect("object");
            assert_eq!(found.strays.is_some(), !keep, "{name}");
            assert_eq!(found.object.len() + found.obstacles.len(), points.len());
            let cloud = tograsp_core::PointCloud::from_points(found.object);
            let d = tograsp_core::nets::block_on(detect_among(
                &models,
                &cloud,
                &found.obstacles,
                &opts,
            ))
            .expect("detect");
            let heat = d.heat.as_deref().expect("a heatmap");
            *presence =
                Presence::read(heat, Task::Cut).expect("a reading").values[Task::Cut.index()];
        }
        eprintln!(
            "{name}: cut presence {:.2} without the strays, {:.2} with them",
            cut[0], cut[1]
        );
        read_cut += usize::from(cut[0] >= presence_threshold(Task::Cut));
        read_cut_kept += usize::from(cut[1] >= presence_threshold(Task::Cut));
    }
    assert!(read_cut >= 4, "cut read present on {read_cut} of 5 knives");
    assert!(
        read_cut_kept <= 1,
        "with the strays in, cut read present on {read_cut_kept} of 5"
    );
}

/// The paper's real-capture goal: on the authors' two mug captures and on Mech-Mind's p3, task
/// `grasp` with the fine ranking puts the best grasp on the handle (found by geometry), and at
/// least as many of the ten best as the evaluator alone does. One seed's latent samples move those
/// counts (on these three mugs the shipped IEN's best grasp misses a handle in one of nine
/// detections over seeds 0–2, at a different capture for different weights; on mug1 one seed's
/// ten best by `S_F` hold its handle 4 times where `S_C`'s do 5), so the test counts over seeds
/// 0, 1 and 2: the best grasp on the handle in at least 7 of the 9 detections, more of the ten
/// best there by `S_F` than by `S_C` in all, and on each capture at least as many, or at least 24
/// of the 30 where `S_C` has more. (Since the depth search checks the dense cloud, `S_C` alone
/// puts all 30 of mug1's on its handle and `S_F` 28: a heatmap can only lose where the evaluator
/// is perfect, and this allows it to lose a little there, not to undo it.) (p3 needs the default
/// test-time roll: proposing on the cloud as it is, none of the ten best reach its handle.) The
/// candidates counted on the handle agree with the ranking, and both pictures of each capture are
/// drawn. All of it holds for both of the fine ranking's `S_V`s, the paper's and the heat held.
#[test]
fn the_fine_ranking_puts_the_best_grasp_on_the_real_mugs_handles() {
    let Some(data) =
        tograsp_tests::shared_data("the_fine_ranking_puts_the_best_grasp_on_the_real_mugs_handles")
    else {
        return;
    };
    let device = Device::flex();
    let models = shipped_models(&device);
    let dir = data.join("real_captures/grasp_mug");
    let clouds = [
        dir.join("mug1_real.pcd"),
        dir.join("mug2_real.pcd"),
        data.join("real_captures/mechmind/p3.xyz"),
    ];
    let pictures = std::env::temp_dir().join(format!("tograsp-real-mugs-{}", std::process::id()));
    let mut rows = Vec::new();
    for seed in 0..3 {
        let opts = DetectOptions {
            seed,
            ..DetectOptions::default()
        };
        let drawn = (seed == 0).then_some(pictures.as_path());
        let seeded = tograsp_train::handle::evaluate_real_mugs(&models, &clouds, &opts, drawn)
            .expect("evaluate");
        eprintln!("seed {seed}");
        eprint!("{}", tograsp_train::handle::real_mug_table(&seeded));
        assert_eq!(seeded.len(), 3, "seed {seed}: a handle found on every mug");
        rows.extend(seeded);
    }
    eprint!(
        "{}",
        tograsp_train::handle::real_mug_summary(&rows, VisualScore::default())
    );
    // Both vision scores, ranking the same candidates: the paper's and the heat held.
    for visual in VisualScore::ALL {
        handles_over_seeds(&rows, &pictures, visual);
    }
    let _ = std::fs::remove_dir_all(&pictures);
}

/// [`the_fine_ranking_puts_the_best_grasp_on_the_real_mugs_handles`]'s checks of the ranking
/// with `S_V` `visual` over `rows` (the three captures, seeds 0–2).
fn handles_over_seeds(
    rows: &[tograsp_train::handle::RealMugRow],
    pictures: &std::path::Path,
    visual: VisualScore,
) {
    let fine_of =
        |r: &tograsp_train::handle::RealMugRow| *r.fine_with(visual).expect("every S_V measured");
    for (i, r) in rows.iter().enumerate() {
        let fine = fine_of(r);
        // The candidates on the handle are a part of all of them, and every ranked grasp on the
        // handle is one of those the checks kept.
        let (all, on) = (r.candidates, r.on_handle);
        assert!(
            on.proposed <= all.proposed && on.empty <= all.empty,
            "{}",
            r.name
        );
        assert!(on.colliding <= all.colliding, "{}", r.name);
        let kept = on.proposed - on.empty - on.colliding;
        assert!(
            r.coarse.ranked_on_handle <= kept && fine.ranked_on_handle <= kept,
            "{}: {kept} kept on the handle, {} / {} ranked there",
            r.name,
            fine.ranked_on_handle,
            r.coarse.ranked_on_handle
        );
        // The first grasp on the handle is the best one exactly when the best holds it.
        assert_eq!(
            fine.first_on_handle.map(|f| f.rank) == Some(1),
            fine.best_on_handle,
            "{}",
            r.name
        );
        if i < 3 {
            for file in [
                tograsp_train::handle::picture_file(&r.name),
                tograsp_train::handle::proposals_file(&r.name),
            ] {
                let png = std::fs::read(pictures.join(&file)).expect("picture written");
                assert!(png.starts_with(b"\x89PNG"), "{file} is not a PNG");
            }
        }
        let share = r.handle_points as f64 / r.points as f64;
        assert!(r.body.1 > 0.85, "{}: {} on the body", r.name, r.body.1);
        assert!((0.02..0.1).contains(&share), "{}: handle {share}", r.name);
    }
    let best = rows.iter().filter(|r| fine_of(r).best_on_handle).count();
    assert!(
        best >= 7,
        "{visual:?}: the best grasp on the handle in {best} of 9"
    );
    let (fine, coarse) = rows.iter().fold((0, 0), |(f, c), r| {
        (f + fine_of(r).top_on_handle, c + r.coarse.top_on_handle)
    });
    assert!(
        fine > coarse,
        "{visual:?}: of the best ten on the handle: S_F {fine}, S_C {coarse}"
    );
    for capture in &rows[..3] {
        let seeds = rows.iter().filter(|r| r.name == capture.name);
        let (fine, coarse) = seeds.fold((0, 0), |(f, c), r| {
            (f + fine_of(r).top_on_handle, c + r.coarse.top_on_handle)
        });
        assert!(
            fine >= coarse.min(24),
            "{visual:?}, {}, seeds 0-2: S_F {fine} vs S_C {coarse} of the best ten on the handle",
            capture.name
        );
    }
}

/// Baseline1's shipped VAE (`static/models/cvae-lite.bpk`, the Baseline1 of `docs/results.md`)
/// loads with the lite config and, on the demo mug, proposes for each of the mug's tasks many more
/// grasps that the geometric checks keep (points between the pads, none to speak of in the hand)
/// than the same network untrained does.
#[test]
fn shipped_baseline1_vae_proposes_grasps_that_hold_the_demo_mug() {
    use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
    use tograsp_core::pipeline::{fit, Fit, ModelConfig, Prepared};
    let device = Device::flex();
    let cfg = CvaeConfig::lite();
    let untrained = common::seeded(&device, SEED, || Cvae::new(&cfg, &device));
    let shipped = common::exclusive(|| {
        tograsp_train::run::load_module(
            Cvae::new(&cfg, &device),
            &root().join("static/models/cvae-lite.bpk"),
        )
    })
    .expect("the shipped VAE loads");
    let cloud = demo_cloud();
    let prepared = Prepared::new(&ModelConfig::lite(), &cloud);
    let kept = |vae: &Cvae, task: Task| {
        let poses = tograsp_core::nets::block_on(vae.propose(
            &cfg,
            &[prepared.ien_cloud().to_vec()],
            PROPOSALS,
            task,
            7,
            &device,
        ))
        .pop()
        .expect("one cloud's proposals");
        assert_eq!(poses.len(), PROPOSALS);
        poses
            .iter()
            .filter(|p| matches!(fit(&prepared.dense, p), Fit::Kept { .. }))
            .count()
    };
    const PROPOSALS: usize = 1000;
    // Measured (proposal seed 7, generator seed 7): 64, 19, 58 and 6 kept, untrained 0 each.
    // The bounds are half of that, with the untrained network's count as a floor.
    let mut total = 0;
    for task in [Task::Grasp, Task::Wrap, Task::Pour, Task::Contain] {
        let (trained, random) = (kept(&shipped, task), kept(&untrained, task));
        eprintln!("{task}: {trained} of {PROPOSALS} kept, untrained {random}");
        assert!(
            trained >= 3 && trained > 2 * random,
            "{task}: {trained} of {PROPOSALS} kept, untrained {random}"
        );
        total += trained;
    }
    assert!(
        total >= 70,
        "{total} of 4 × {PROPOSALS} kept over the tasks"
    );
}
