//! The affordance ablation's learning curves on the paper's dataset: a run folder's stage copies
//! are measured once and read back from `curve.csv`, the latest checkpoint is measured afresh
//! and not cached, and weights of another architecture are an error naming the file.

use burn::tensor::Device;
use tograsp_core::nets::affordance::AffordanceNet;
use tograsp_train::ablation::{measure_run, Measure, ABLATION};
use tograsp_train::run::save_module;

mod common;

#[test]
fn stage_copies_are_measured_once_and_the_latest_checkpoint_every_time() {
    let Some(src) =
        common::dataset_mug("stage_copies_are_measured_once_and_the_latest_checkpoint_every_time")
    else {
        return;
    };
    let test = [src];
    let device = Device::flex();
    let all = ABLATION
        .iter()
        .find(|v| v.point && v.edge && v.mhsa && v.descriptors)
        .expect("the full network's run");
    let other = ABLATION
        .iter()
        .find(|v| !v.point)
        .expect("a run without the point stream");
    let dir = std::env::temp_dir().join(format!("tograsp-ablation-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("run folder");
    for step in [250, 500] {
        let net = AffordanceNet::new(&all.config(), &device);
        save_module(&net, &dir.join(format!("affordance-step{step}.bpk"))).expect("save");
    }
    let latest = AffordanceNet::new(&all.config(), &device);
    save_module(&latest, &dir.join("affordance.bpk")).expect("save");
    std::fs::write(dir.join("state.json"), r#"{"step":620}"#).expect("state");
    let m = Measure { views: 1, seed: 13 };

    let first = measure_run(all, &dir, &test, m, &device).expect("measure");
    assert_eq!(
        first.keys().copied().collect::<Vec<_>>(),
        vec![250, 500, 620]
    );
    for p in first.values() {
        for v in [p.ap, p.auc, p.aiou] {
            assert!((0.0..=1.0).contains(&v), "{p:?}");
        }
    }
    // Two networks with their own fresh weights paint different heat.
    assert_ne!(first[&250].auc, first[&500].auc);
    let cache = std::fs::read_to_string(dir.join("curve.csv")).expect("curve.csv");
    assert_eq!(
        cache.lines().count(),
        3,
        "header and the two stage copies:\n{cache}"
    );

    // The copies' files gone, their measurements still come back, from the cache; the latest
    // checkpoint, which a training run rewrites, is measured again.
    for step in [250, 500] {
        std::fs::remove_file(dir.join(format!("affordance-step{step}.bpk"))).expect("rm");
    }
    let other_latest = AffordanceNet::new(&all.config(), &device);
    save_module(&other_latest, &dir.join("affordance.bpk")).expect("save");
    let again = measure_run(all, &dir, &test, m, &device).expect("measure");
    assert_eq!(again[&250], first[&250]);
    assert_eq!(again[&500], first[&500]);
    assert_ne!(
        again[&620].auc, first[&620].auc,
        "the new latest weights were measured"
    );
    // Measured another way (more views): nothing cached counts.
    let two_views =
        measure_run(all, &dir, &test, Measure { views: 2, seed: 13 }, &device).expect("measure");
    assert_eq!(two_views.keys().copied().collect::<Vec<_>>(), vec![620]);

    // A copy of another architecture is an error that names it.
    let wrong = AffordanceNet::new(&other.config(), &device);
    save_module(&wrong, &dir.join("affordance-step750.bpk")).expect("save");
    let err = measure_run(all, &dir, &test, m, &device).expect_err("wrong architecture");
    assert!(
        format!("{err:#}").contains("affordance-step750.bpk"),
        "{err:#}"
    );
    std::fs::remove_dir_all(&dir).expect("clean up");
}
