//! The shipped lite weights (`static/models`) load and put grasps on the bundled demo mug: ranked,
//! with high scores, and with the object between the fingers.

use burn::tensor::Device;
use nalgebra::Point3;
use std::path::PathBuf;
use tograsp_core::grasp::{panda, Task};
use tograsp_core::io::{parse_cloud, ParseLimits};
use tograsp_core::pipeline::{detect, DetectOptions};
use tograsp_core::preprocess::KdTree;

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
    let tree = KdTree::new(&cloud.points);
    for task in [Task::Grasp, Task::Pour] {
        let d = detect(
            &models,
            &cloud,
            &DetectOptions {
                task,
                ..Default::default()
            },
        )
        .expect("detect");
        assert_eq!(d.grasps.len(), 10);
        assert!(d.grasps.windows(2).all(|w| w[0].score >= w[1].score));
        assert!(
            d.grasps[0].score > 0.5,
            "{task}: best score {}",
            d.grasps[0].score
        );
        // The five best grasps hold the object: their middle point is within 3 cm of the cloud.
        for g in &d.grasps[..5] {
            let m = g.pose * Point3::from(panda::MIDDLE_POINT);
            let dist = tree.nearest(&[m.x, m.y, m.z], 1)[0].1.sqrt();
            assert!(
                dist < 0.03,
                "{task}: grasp middle {dist:.3} m from the cloud"
            );
        }
    }
}
