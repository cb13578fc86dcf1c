//! Views among stray clumps, as training and `eval-affordance --stray-clumps` make them, on the
//! paper's mug: clumps close to the object stay in with no heat for any task, clumps far off
//! are left out by detection's stray rule, the view as rendered is the view without clumps, and
//! a view always holds the points asked for.

use tograsp_core::nets::affordance::TASKS;
use tograsp_train::heat_train::{heat_view, view_among_strays, StrayClumps};

mod common;

#[test]
fn clumps_close_by_stay_in_cold_and_clumps_far_off_are_left_out() {
    let Some(mug) =
        common::dataset_mug("clumps_close_by_stay_in_cold_and_clumps_far_off_are_left_out")
    else {
        return;
    };
    let (points, seed) = (1024, 5);
    let plain = view_among_strays(&mug, points, seed, &StrayClumps::NONE, true).expect("view");
    assert!(plain.object.iter().all(|&o| o), "no clumps, all object");
    assert_eq!(
        plain.view.cloud,
        heat_view(&mug, points, seed).expect("view").cloud,
        "the view as rendered"
    );
    // Five clumps 20–30 mm off, closer than the 40 mm at which detection leaves strays out.
    let close = StrayClumps {
        count: 5,
        share: 0.05,
        near: 0.02,
        far: 0.03,
    };
    for drop in [false, true] {
        let v = view_among_strays(&mug, points, seed, &close, drop).expect("view");
        assert_eq!(v.view.cloud.len(), points);
        let clumped: Vec<usize> = (0..points).filter(|&j| !v.object[j]).collect();
        assert!(
            clumped.len() >= points / 50,
            "drop {drop}: {} clump points sampled",
            clumped.len()
        );
        for j in clumped {
            let heat = &v.view.heat[j * TASKS..(j + 1) * TASKS];
            assert!(heat.iter().all(|&h| h == 0.0), "a clump point is cold");
        }
    }
    // Far off (30–50 cm from an object point, so at least 15 cm from all of a mug), they are
    // sampled when kept and left out as detection leaves them out.
    let far = StrayClumps {
        near: 0.3,
        far: 0.5,
        ..close
    };
    let kept = view_among_strays(&mug, points, seed, &far, false).expect("view");
    assert!(kept.object.iter().filter(|&&o| !o).count() >= points / 50);
    let dropped = view_among_strays(&mug, points, seed, &far, true).expect("view");
    let left = dropped.object.iter().filter(|&&o| !o).count();
    assert_eq!(left, 0, "all left out");
    // A view left with fewer points than the network takes still gives it exactly that many,
    // some repeated, as detection samples (the rendered mug has fewer than 40,000).
    let many = view_among_strays(&mug, 40_000, seed, &far, true).expect("view");
    assert_eq!(many.view.cloud.len(), 40_000);
    assert_eq!(many.view.heat.len(), 40_000 * TASKS);
    assert_eq!(many.object.len(), 40_000);
    let mut distinct: Vec<[u32; 3]> = many
        .view
        .cloud
        .iter()
        .map(|p| p.map(f32::to_bits))
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() < 40_000, "{} distinct", distinct.len());
}
