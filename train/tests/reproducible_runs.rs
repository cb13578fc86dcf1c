//! A training run is reproducible: two fresh runs with the same seed (the affordance network on
//! the paper's mug, one step) end with the same weights, and another seed with others. Alone in
//! its test binary, because burn's flex backend has one random generator for the whole process.

use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig};
use tograsp_core::nets::block_on;
use tograsp_train::heat_train::{heat_view, train_heat, HeatTrainConfig};
use tograsp_train::parallel::Devices;
use tograsp_train::run::load_module;
use tograsp_train::schedule::LearningRate;

mod common;

#[test]
fn fresh_runs_with_one_seed_write_the_same_weights() {
    let Some(mug) = common::dataset_mug("fresh_runs_with_one_seed_write_the_same_weights") else {
        return;
    };
    let sources = [mug];
    let devices = Devices::parse("flex").expect("flex");
    let cloud = heat_view(&sources[0], 512, 99).expect("view").cloud;
    let base = std::env::temp_dir().join(format!("tograsp-repro-{}", std::process::id()));
    let run = |name: &str, seed: u64| {
        let cfg = HeatTrainConfig {
            net: AffordanceNetConfig {
                points: 512,
                ..AffordanceNetConfig::lite()
            },
            steps: 1,
            batch: 2,
            lr: LearningRate::constant(1e-3),
            w_ce: 0.4,
            w_dice: 0.6,
            seed,
            checkpoint_every: 1,
            out: base.join(name),
            init: None,
            mask_unlabelled: false,
            unlabelled_pairs: Vec::new(),
            stray_clumps: None,
        };
        train_heat(&sources, &cfg, &devices).expect("train");
        // The weights, seen through the heat they paint on a fixed cloud (the burnpack file also
        // holds parameter ids, which are drawn afresh each run).
        let dev = burn::tensor::Device::flex();
        let net = load_module(
            AffordanceNet::new(&cfg.net, &dev),
            &base.join(name).join("affordance.bpk"),
        )
        .expect("weights");
        block_on(net.heat(&cfg.net, std::slice::from_ref(&cloud), &dev)).remove(0)
    };
    let (a, b, c) = (run("a", 3), run("b", 3), run("c", 4));
    assert_eq!(a, b, "two runs with seed 3 ended with different weights");
    assert_ne!(a, c, "seeds 3 and 4 ended with the same weights");
    std::fs::remove_dir_all(&base).expect("clean up");
}
