//! Table II and the camera-roll table: the raw generators (the IEN and Baseline1's VAE) on the
//! test split's views, ESM and coverage per category, beside the paper's figures.

use super::{cell, drawn, mean};
use crate::ien_train::{evaluate_esm, EsmRow, Generator};
use crate::render::ViewConfig;
use crate::samples::SampleSource;
use anyhow::Result;
use burn::tensor::Device;
use std::fmt::Write as _;
use tograsp_core::grasp::Category;
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::pipeline::{Models, MAX_COLLISION_POINTS, MIN_HELD_POINTS};

/// The paper's Table II, per category in [`PAPER_CATEGORIES`] order: (IEN, VAE).
pub const PAPER_TABLE2: [(f32, f32); 6] = [
    (0.062, 0.106),
    (0.058, 0.112),
    (0.081, 0.142),
    (0.122, 0.186),
    (0.157, 0.211),
    (0.071, 0.147),
];

/// The categories in the paper's column order.
pub const PAPER_CATEGORIES: [Category; 6] = [
    Category::Mug,
    Category::Bottle,
    Category::Bowl,
    Category::Hat,
    Category::Scissors,
    Category::Knife,
];

/// The mean over category `c`'s cells of `field` (ESM or coverage).
fn cat_mean(rows: &[EsmRow], c: Category, field: fn(&EsmRow) -> f32) -> Option<f32> {
    mean(
        &rows
            .iter()
            .filter(|r| r.category == c)
            .map(field)
            .collect::<Vec<_>>(),
    )
}

/// Table II's verdict on IEN ESM `ien` against VAE ESM `vae`, either way round.
fn margin_sentence(ien: f32, vae: f32) -> String {
    if ien <= vae {
        format!(
            "IEN's margin over the VAE: {:.0}% lower ESM here;",
            100.0 * (1.0 - ien / vae)
        )
    } else {
        format!(
            "No margin here: the IEN's ESM is {:.0}% higher than the VAE's;",
            100.0 * (ien / vae - 1.0)
        )
    }
}

/// Test-time rolls of the camera-roll table: none, and enough for roll invariance.
const ROLL_TABLE_ROLLS: [usize; 2] = [1, 4];

/// The camera-roll table: each generator (a label, the generator, its Table II rows: 1 roll, the
/// paper's views) with 1 and 4 test-time rolls, ESM and coverage averaged over the categories, on
/// the paper's views and on views given a random camera roll.
fn camera_roll_table(
    md: &mut String,
    generators: &[(&str, Generator, &[EsmRow])],
    test: &[SampleSource],
    views: usize,
    seed: u64,
    device: &Device,
) -> Result<()> {
    let avg = |rows: &[EsmRow], field: fn(&EsmRow) -> f32| {
        let cats: Vec<f32> = PAPER_CATEGORIES
            .iter()
            .filter_map(|c| cat_mean(rows, *c, field))
            .collect();
        cell(mean(&cats))
    };
    let rolled = ViewConfig {
        camera_roll: true,
        ..ViewConfig::default()
    };
    let _ = writeln!(
        md,
        "{ROLL_HEADING}\n\n\
The paper's views roll the camera with the viewing direction; here each view's camera is also turned \
about its optical axis by a random angle (`eval-ien --camera-roll`), and the generators propose on \
{} copies of the cloud turned 360°/N apart (`--rolls N`; detection's default is 2). Averages over \
the categories of Table II.\n\n\
| generator | test-time rolls | ESM, paper's views | ESM, rolled views | coverage, paper's views | coverage, rolled views |\n\
|---|---|---|---|---|---|",
        ROLL_TABLE_ROLLS.map(|r| r.to_string()).join(" and ")
    );
    for &(label, g, paper_rows) in generators {
        for rolls in ROLL_TABLE_ROLLS {
            let paper = match rolls {
                1 => paper_rows.to_vec(),
                _ => evaluate_esm(g, rolls, &ViewConfig::default(), test, views, seed, device)?,
            };
            let turned = evaluate_esm(g, rolls, &rolled, test, views, seed, device)?;
            let _ = writeln!(
                md,
                "| {label} | {rolls} | {} | {} | {} | {} |",
                avg(&paper, |r| r.esm),
                avg(&turned, |r| r.esm),
                avg(&paper, |r| r.coverage),
                avg(&turned, |r| r.coverage),
            );
        }
    }
    let _ = writeln!(md);
    Ok(())
}

/// The heading of Table II's section of the page.
pub const GENERATORS_HEADING: &str =
    "## Table II: generators, IEN vs VAE (100 raw proposals per view, test split)";

/// The heading of the camera-roll section.
pub const ROLL_HEADING: &str = "## Camera roll (test split, 100 raw proposals per view)";

/// Table II's section (ESM, coverage, empty and colliding proposals of the raw generators, per
/// category) and the camera-roll section, on `views` views of each `test` object.
pub(super) fn generator_sections(
    models: &Models,
    cvae: Option<&Cvae>,
    test: &[SampleSource],
    views: usize,
    draw: u64,
    device: &Device,
) -> Result<(String, String)> {
    let seed = drawn(GENERATORS_SEED, draw);
    let ien_cfg = models.config.ien.clone();
    let ien = models.ien();
    let cvae_cfg = CvaeConfig::lite();
    let view_cfg = ViewConfig::default();
    let mut md = format!("{GENERATORS_HEADING}\n\n");
    let ien_rows = evaluate_esm(
        Generator::Ien(ien, &ien_cfg),
        1,
        &view_cfg,
        test,
        views,
        seed,
        device,
    )?;
    let vae_rows = match cvae {
        Some(net) => Some(evaluate_esm(
            Generator::Vae(net, &cvae_cfg),
            1,
            &view_cfg,
            test,
            views,
            seed,
            device,
        )?),
        None => None,
    };
    let header = "| | Mug | Bottle | Bowl | Hat | Scissors | Knife | Average |\n|---|---|---|---|---|---|---|---|";
    let _ = writeln!(md, "{header}");
    let table2 = |md: &mut String, label: &str, vals: Vec<Option<f32>>| {
        let avg = mean(&vals.iter().flatten().copied().collect::<Vec<_>>());
        let cells: Vec<String> = vals.iter().map(|v| cell(*v)).collect();
        let _ = writeln!(md, "| {label} | {} | {} |", cells.join(" | "), cell(avg));
        avg
    };
    // Our IEN's and VAE's rows of one field (ESM or coverage), with their averages.
    let ours = |md: &mut String, field: fn(&EsmRow) -> f32| {
        let per_category = |rows: Option<&Vec<EsmRow>>| -> Vec<Option<f32>> {
            PAPER_CATEGORIES
                .iter()
                .map(|c| rows.and_then(|r| cat_mean(r, *c, field)))
                .collect()
        };
        (
            table2(md, "IEN (lite, ours)", per_category(Some(&ien_rows))),
            table2(md, "VAE (lite, ours)", per_category(vae_rows.as_ref())),
        )
    };
    let (ours_ien, ours_vae) = ours(&mut md, |r| r.esm);
    table2(
        &mut md,
        "IEN (paper)",
        PAPER_TABLE2.iter().map(|p| Some(p.0)).collect(),
    );
    table2(
        &mut md,
        "VAE (paper)",
        PAPER_TABLE2.iter().map(|p| Some(p.1)).collect(),
    );
    if let (Some(i), Some(v)) = (ours_ien, ours_vae) {
        let _ = writeln!(
            md,
            "\n{} the paper's IEN: 39% lower than its VAE (0.092 against 0.151).\n",
            margin_sentence(i, v)
        );
    }
    let _ = writeln!(
        md,
        "Coverage, ESM's other direction (each ground truth's distance to its nearest proposal, \
same samples; lower is better; the paper does not report it): a generator whose proposals crowd \
onto a few good grasps scores a low ESM and a high coverage.\n\n{header}"
    );
    ours(&mut md, |r| r.coverage);
    let _ = writeln!(
        md,
        "\nEmpty proposals (share of the 100 that hold fewer than {MIN_HELD_POINTS} of the view's \
points between the pads, the ones the ranking drops as closing on nothing: grasps on the object's \
unseen side, or off it; ESM does not see them, because the ground truth covers the whole mesh).\n\n{header}"
    );
    ours(&mut md, |r| r.empty);
    let _ = writeln!(
        md,
        "\nColliding proposals (share of the 100 that hold points but put more than \
{MAX_COLLISION_POINTS} of the view's points inside the hand or a finger, the ones the ranking \
drops as colliding; ESM does not see them either: a grasp a few millimetres too deep scores \
almost as well as the ground truth beside it).\n\n{header}"
    );
    ours(&mut md, |r| r.colliding);
    let _ = writeln!(md);
    let mut roll_rows = vec![("IEN", Generator::Ien(ien, &ien_cfg), &ien_rows[..])];
    if let (Some(net), Some(rows)) = (cvae, &vae_rows) {
        roll_rows.push(("VAE", Generator::Vae(net, &cvae_cfg), &rows[..]));
    }
    let mut roll = String::new();
    camera_roll_table(&mut roll, &roll_rows, test, views, seed, device)?;
    Ok((md, roll))
}

/// The seed of Table II's and the camera roll's views (draw 0).
pub(super) const GENERATORS_SEED: u64 = 7;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_margin_is_said_either_way_round() {
        assert_eq!(
            margin_sentence(0.09, 0.15),
            "IEN's margin over the VAE: 40% lower ESM here;"
        );
        assert_eq!(
            margin_sentence(0.11, 0.1),
            "No margin here: the IEN's ESM is 10% higher than the VAE's;"
        );
    }
}
