//! The shipped lite weights (`static/models`) load and put grasps on the bundled demo mug: ranked,
//! with high scores, and with the object between the fingers.

use burn::tensor::Device;
use nalgebra::Point3;
use std::path::PathBuf;
use tograsp_core::grasp::{panda, Task};
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::pipeline::{detect, DetectOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn shipped_weights_grasp_the_demo_mug() {
    let device = Device::flex();
    let models = tograsp_train::detect::load_models(&root().join("static/models"), &device)
        .expect("shipped weights load");
    let bytes = std::fs::read(root().join("static/demo/mug.pcd")).expect("demo cloud");
    let cloud = parse_cloud(&bytes, Some("mug.pcd"), &ParseLimits::default())
        .expect("parse")
        .cloud;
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
