//! Tables III/IV: Baseline1 (VAE + evaluator), Baseline2 (IEN + evaluator), ours (IEN +
//! evaluator + affordance re-ranking) and the columns beside them, per (category, task) cell on
//! existing, held-out and novel objects, with `results-methods.csv`.

use super::{cell, depth_search_words, drawn, mean, visual_words, ReportConfig};
use crate::render::ViewConfig;
use crate::samples::SampleSource;
use anyhow::{Context, Result};
use burn::tensor::Device;
use std::fmt::Write as _;
use tograsp_core::grasp::{Category, Task};
use tograsp_core::metrics::{esm, EsmConfig};
use tograsp_core::nets::block_on;
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::pipeline::{
    coarse_scores, heat_points, rank_scored, view_heat, DetectOptions, Detection, FineRanking,
    Models, Prepared, VisualScore,
};
use tograsp_core::PointCloud;

/// The columns of `results-methods.csv` (Tables III/IV's rows, beside the page).
pub const METHODS_CSV_HEADER: &str =
    "group,category,task,baseline1,baseline2,ours,ours_heat_held,vae_affordance,ours_true_heat,views,\
kept_vae,kept_ien,baseline1_best10,baseline2_best10,ours_best10,ours_heat_held_best10,\
vae_affordance_best10,ours_true_heat_best10";

/// How many of each method's best grasps the ranking-sensitive ESM takes ([`MethodRow::best`]).
pub const BEST: usize = 10;

/// The methods of Tables III/IV, in column order: the paper's three (ours with the paper's
/// `S_V`, [`VisualScore::Nearest`]), then ours with the heat held between the pads for `S_V`
/// ([`VisualScore::Held`]), then Baseline1's VAE re-ranked by the heatmap as ours is (whether
/// the fine ranking helps whichever generator proposes), then ours ranked with the ground-truth
/// heatmap in place of the network's (what the fine ranking could give with a perfect heatmap;
/// not a method a robot can run).
pub const METHODS: [&str; 6] = [
    "Baseline1 (VAE)",
    "Baseline2 (IEN)",
    "Ours (IEN + affordance)",
    "Ours, heat held",
    "VAE + affordance",
    "Ours, true heatmap",
];

/// How many methods Tables III/IV compare.
pub const N_METHODS: usize = METHODS.len();

/// The methods of [`METHODS`] a robot can run (the first ones): the tables mark the best of
/// these; the last column, with the ground truth's heatmap, is a yardstick for them.
pub const RUNNABLE_METHODS: usize = 5;

/// One (category, task) cell of Tables III/IV: mean ESM per method over views.
#[derive(Debug, Clone)]
pub struct MethodRow {
    /// Category.
    pub category: Category,
    /// Task.
    pub task: Task,
    /// Per method of [`METHODS`]: summed ESM and views counted.
    pub sums: [(f32, usize); N_METHODS],
    /// Per method: summed ESM of its [`BEST`] best grasps alone, over the same views. The 100
    /// measured are the same set for two rankings of the same candidates wherever fewer than 100
    /// pass; the best ten are where the rankings differ.
    pub best: [f32; N_METHODS],
    /// Per method: grasps kept, summed over the views counted (at most 100 a view: fewer when
    /// fewer candidates pass the checks and `S_C ≥ 0.5`).
    pub kept: [usize; N_METHODS],
}

impl MethodRow {
    /// Mean ESM of method `m`.
    pub fn mean(&self, m: usize) -> Option<f32> {
        let (s, n) = self.sums[m];
        (n > 0).then(|| s / n as f32)
    }

    /// Mean ESM of method `m`'s [`BEST`] best grasps.
    pub fn mean_best(&self, m: usize) -> Option<f32> {
        let n = self.sums[m].1;
        (n > 0).then(|| self.best[m] / n as f32)
    }

    /// Mean grasps kept per view by method `m`.
    pub fn kept(&self, m: usize) -> Option<f32> {
        let n = self.sums[m].1;
        (n > 0).then(|| self.kept[m] as f32 / n as f32)
    }
}

/// The networks the methods of Tables III/IV are made of.
#[derive(Clone, Copy)]
pub struct Methods<'a> {
    /// IEN, evaluator and affordance network.
    pub models: &'a Models,
    /// Baseline1's generator.
    pub cvae: &'a Cvae,
    /// Its sizes.
    pub cvae_cfg: &'a CvaeConfig,
    /// Where they run.
    pub device: &'a Device,
    /// How ours ranks.
    pub fine: FineRanking,
    /// The depth search of both generators' candidates (metres; 0: off).
    pub depth_search: f32,
}

/// Tables III/IV on `sources`: per view and task, each method's 100 best grasps (of
/// `candidates`) against the view's ground truth.
pub fn compare_methods(
    methods: &Methods,
    sources: &[SampleSource],
    views: usize,
    candidates: usize,
    seed: u64,
) -> Result<Vec<MethodRow>> {
    let Methods {
        models,
        cvae,
        cvae_cfg,
        device,
        fine,
        depth_search,
    } = *methods;
    let view_cfg = ViewConfig::default();
    let mut rows: Vec<MethodRow> = Vec::new();
    let bar = indicatif::ProgressBar::new((sources.len() * views) as u64);
    for (k, src) in sources.iter().enumerate() {
        let category = src.object.file.id.category;
        for v in 0..views {
            bar.inc(1);
            let s = src.sample(&view_cfg, crate::samples::view_seed(seed, k, v))?;
            let prepared = Prepared::new(
                &models.config,
                &PointCloud::from_points(s.view.points.clone()),
            );
            let cloud = prepared.ien_cloud().to_vec();
            let heat = block_on(view_heat(models, &prepared));
            let true_heat = Some(src.heat_at(&s.view, heat_points(models, &prepared)));
            for tg in &s.grasps {
                let opts = DetectOptions {
                    task: tg.task,
                    generator: tograsp_core::pipeline::Generator::Ien,
                    candidates,
                    top_k: 100,
                    seed: seed ^ v as u64,
                    fine: None,
                    rolls: 1,
                    depth_search,
                    // The paper's fixed budget: the report proposes once per view and task.
                    draws: 1,
                    // The paper's grasps come from every side.
                    approach: None,
                };
                let ien = block_on(tograsp_core::pipeline::propose(models, &prepared, &opts))?;
                let vae_poses = block_on(cvae.propose(
                    cvae_cfg,
                    std::slice::from_ref(&cloud),
                    candidates,
                    tg.task,
                    opts.seed,
                    device,
                ))
                .remove(0);
                let vae = prepared.settle(vae_poses, depth_search);
                // Every method ranks the same successful coarse candidates (S_C ≥ 0.5): the
                // baselines by S_C alone (α₂ = 0), ours by S_F.
                let coarse = DetectOptions {
                    fine: Some(FineRanking {
                        alpha_coarse: 1.0,
                        alpha_visual: 0.0,
                        ..Default::default()
                    }),
                    ..opts
                };
                // Ours with the paper's S_V and with the heat held; the yardstick with the S_V
                // the page was asked for.
                let with = |visual| DetectOptions {
                    fine: Some(FineRanking { visual, ..fine }),
                    ..opts
                };
                let (paper, held) = (with(VisualScore::Nearest), with(VisualScore::Held));
                let fine = with(fine.visual);
                let vae_sc = block_on(coarse_scores(models, &prepared, &vae));
                let ien_sc = block_on(coarse_scores(models, &prepared, &ien));
                let rank = |proposals, sc, heat: &Option<Vec<f32>>, opts| {
                    rank_scored(models, &prepared, proposals, sc, heat.clone(), opts)
                };
                let picks: [Detection; N_METHODS] = [
                    rank(&vae, &vae_sc, &heat, &coarse),
                    rank(&ien, &ien_sc, &heat, &coarse),
                    rank(&ien, &ien_sc, &heat, &paper),
                    rank(&ien, &ien_sc, &heat, &held),
                    rank(&vae, &vae_sc, &heat, &paper),
                    rank(&ien, &ien_sc, &true_heat, &fine),
                ];
                let row = match rows
                    .iter()
                    .position(|r| r.category == category && r.task == tg.task)
                {
                    Some(i) => &mut rows[i],
                    None => {
                        rows.push(MethodRow {
                            category,
                            task: tg.task,
                            sums: [(0.0, 0); N_METHODS],
                            best: [0.0; N_METHODS],
                            kept: [0; N_METHODS],
                        });
                        rows.last_mut().context("row")?
                    }
                };
                for (m, d) in picks.iter().enumerate() {
                    let poses: Vec<_> = d.grasps.iter().map(|g| g.pose).collect();
                    let cfg = EsmConfig::default();
                    let best = &poses[..poses.len().min(BEST)];
                    if let (Some(e), Some(b)) =
                        (esm(&poses, &tg.good, &cfg), esm(best, &tg.good, &cfg))
                    {
                        row.sums[m].0 += e;
                        row.sums[m].1 += 1;
                        row.best[m] += b;
                        row.kept[m] += poses.len();
                    }
                }
            }
        }
    }
    bar.finish_and_clear();
    rows.sort_by_key(|r| (r.category, r.task));
    Ok(rows)
}

fn methods_table(md: &mut String, csv: &mut String, group: &str, rows: &[MethodRow]) {
    let _ = writeln!(
        md,
        "| category | task | {} | views | kept per view, VAE / IEN |\n|---|---|{}---|---|",
        METHODS.join(" | "),
        "---|".repeat(N_METHODS)
    );
    let mut avg: [Vec<f32>; N_METHODS] = Default::default();
    let mut avg_best: [Vec<f32>; N_METHODS] = Default::default();
    let mut all_vals: Vec<Vec<Option<f32>>> = Vec::new();
    let mut kept: [Vec<f32>; 2] = Default::default();
    let count = |v: Option<f32>| v.map_or("–".into(), |x| format!("{x:.0}"));
    for r in rows {
        for (m, k) in kept.iter_mut().enumerate() {
            k.extend(r.kept(m));
        }
        let vals: Vec<Option<f32>> = (0..N_METHODS).map(|m| r.mean(m)).collect();
        let best = vals[..RUNNABLE_METHODS]
            .iter()
            .flatten()
            .copied()
            .fold(f32::INFINITY, f32::min);
        let cells: Vec<String> = vals
            .iter()
            .enumerate()
            .map(|(m, v)| match v {
                Some(x) if *x == best && m < RUNNABLE_METHODS => format!("**{x:.3}**"),
                _ => cell(*v),
            })
            .collect();
        let best: Vec<Option<f32>> = (0..N_METHODS).map(|m| r.mean_best(m)).collect();
        // The averages compare like with like: only the cells every method measured.
        if vals.iter().chain(&best).all(Option::is_some) {
            for m in 0..N_METHODS {
                avg[m].extend(vals[m]);
                avg_best[m].extend(best[m]);
            }
        }
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} / {} |",
            r.category,
            r.task,
            cells.join(" | "),
            r.sums[1].1,
            count(r.kept(0)),
            count(r.kept(1))
        );
        all_vals.push(vals.clone());
        let plain: Vec<String> = vals.iter().map(|v| cell(*v)).collect();
        let plain_best: Vec<String> = best.iter().map(|v| cell(*v)).collect();
        let _ = writeln!(
            csv,
            "{group},{},{},{},{},{},{},{}",
            r.category,
            r.task,
            plain.join(","),
            r.sums[1].1,
            count(r.kept(0)),
            count(r.kept(1)),
            plain_best.join(",")
        );
    }
    let means: Vec<String> = avg.iter().map(|a| cell(mean(a))).collect();
    // Every method has a figure in each averaged row, so any method's count is theirs.
    let common = avg[0].len();
    let _ = writeln!(
        md,
        "| **average** | {common} of {} | {} | | {} / {} |",
        rows.len(),
        means.join(" | "),
        count(mean(&kept[0])),
        count(mean(&kept[1]))
    );
    let best: Vec<String> = avg_best.iter().map(|a| cell(mean(a))).collect();
    let _ = writeln!(
        md,
        "| **average, the best {BEST} alone** | | {} | | |",
        best.join(" | "),
    );
    let against: Vec<String> = (0..N_METHODS)
        .map(|m| match against_baseline2(&all_vals, m) {
            Some((below, above)) => format!("{below} / {above}"),
            None => "–".into(),
        })
        .collect();
    let _ = writeln!(
        md,
        "| **cells below / above Baseline2** | | {} | | |\n",
        against.join(" | "),
    );
}

/// Column of Baseline2 in [`METHODS`].
const BASELINE2: usize = 1;

/// In how many of the cells `rows` (each row's ESM per method, in [`METHODS`] order) method `m`
/// is below and above Baseline2 at the table's three decimals, over the cells both have a figure
/// in; `None` for Baseline2 itself.
fn against_baseline2(rows: &[Vec<Option<f32>>], m: usize) -> Option<(usize, usize)> {
    if m == BASELINE2 {
        return None;
    }
    // The table's precision, so that the counts agree with what a reader sees.
    let shown = |v: f32| (v * 1000.0).round() as i64;
    Some(
        rows.iter()
            .filter_map(|v| Some((shown((*v.get(m)?)?), shown((*v.get(BASELINE2)?)?))))
            .fold((0, 0), |(below, above), (x, b)| {
                (below + usize::from(x < b), above + usize::from(x > b))
            }),
    )
}

/// The heading of Tables III/IV's section of the page.
pub const METHODS_HEADING: &str = "## Tables III/IV: Baseline1, Baseline2 and ours";

/// The objects of Tables III/IV.
pub struct MethodSources<'a> {
    /// Training objects, new views (Table III).
    pub existing: &'a [SampleSource],
    /// The per-category test lists' objects that are not novel.
    pub held_out: &'a [SampleSource],
    /// The novel objects (Table IV).
    pub novel: &'a [SampleSource],
}

/// The test split's objects that are not novel: the per-category test lists' own.
pub(super) fn held_out_names(split: &crate::data::Split) -> Vec<String> {
    split
        .test
        .iter()
        .filter(|n| !split.novel.contains(n))
        .cloned()
        .collect()
}

/// Tables III/IV's section (existing, held-out and novel objects) and its rows of
/// `results-methods.csv` (without the header).
pub(super) fn methods_section(
    cfg: &ReportConfig,
    models: &Models,
    cvae: Option<&Cvae>,
    sources: &MethodSources,
    device: &Device,
) -> Result<(String, String)> {
    let (mut md, mut csv) = (String::new(), String::new());
    let _ = writeln!(
        md,
        "{METHODS_HEADING}\n\nThe 100 best of {} candidates per view and task. All methods alike {}, drop grasps that hold no points or collide and keep the successful ones (evaluator S_C ≥ 0.5); the baselines rank those by S_C, ours by S_F = {}·S_C + {}·S_V, with the paper's S_V = exp(−d / {} mm) for the distance d from a grasp's middle point to the task's {} hottest points. \
\"Ours, heat held\" is not in the paper: the same S_F with S_V the mean heat of the heatmap's points between the pads at the grasp's opening (`--visual-score held`). A grasp around a part wider than a few millimetres (a bottle's body, a mug's wall from rim to base) has its middle point inside the part, a radius from every surface point, so the paper's S_V scores it as off the task's region and favours pinches of thin parts; the heat held scores what the pads close on. \
\"VAE + affordance\" is not in the paper either: Baseline1's candidates ranked by S_F as ours are (the paper's S_V), which says whether the heatmap's re-ranking helps whichever generator proposes. \
Nor is \"Ours, true heatmap\": our candidates ranked by S_F ({}) with the view's ground-truth heatmap (the surface the task's good grasps hold, as the affordance network is trained on) in place of the network's. No robot has that heatmap; the column is a yardstick for what the fine ranking could give with a perfect one, and the bold marks the best of the other five. \
The average rows take the rows every method has a figure in (\"n of m\": a method that leaves no grasp on a task's views has none there), so that each compares the methods on the same cells; the kept counts average every row. \
The column \"kept\" is how many grasps each generator's candidates leave per view: where the IEN's leave fewer than 100, Baseline2 and ours keep the same grasps and score the same. \
The row \"average, the best {BEST} alone\" measures each method's {BEST} best grasps alone, the ones a robot would try first: there the rankings differ whatever the count. The last row counts, cell by cell at the table's three decimals, where each method is below and above Baseline2 (the rest are level): an average can hide a method that wins a few cells by much and loses many by little.\n",
        cfg.candidates,
        depth_search_words(cfg.depth_search),
        cfg.fine.alpha_coarse,
        cfg.fine.alpha_visual,
        1000.0 * cfg.fine.falloff,
        cfg.fine.top_points,
        visual_words(cfg.fine.visual),
    );
    let Some(net) = cvae else {
        let _ = writeln!(md, "Not measured: no VAE at `{}`.\n", cfg.vae.display());
        return Ok((md, csv));
    };
    let cvae_cfg = CvaeConfig::lite();
    let methods = Methods {
        models,
        cvae: net,
        cvae_cfg: &cvae_cfg,
        device,
        fine: cfg.fine,
        depth_search: cfg.depth_search,
    };
    for (title, group, src, views) in [
        (
            "Table III: existing objects (training objects, new views)",
            "existing",
            sources.existing,
            cfg.train_views,
        ),
        (
            "Held-out objects (per-category test lists)",
            "held-out",
            sources.held_out,
            cfg.views,
        ),
        ("Table IV: novel objects", "novel", sources.novel, cfg.views),
    ] {
        let _ = writeln!(md, "### {title}\n");
        let rows = compare_methods(
            &methods,
            src,
            views,
            cfg.candidates,
            drawn(METHODS_SEED, cfg.draw),
        )?;
        methods_table(&mut md, &mut csv, group, &rows);
    }
    let _ = writeln!(md, "Paper (their objects, their Table III, task grasp): Baseline1 0.107–0.321, Baseline2 0.048–0.248, Ours 0.032–0.179.\n");
    Ok((md, csv))
}

/// The seed of Tables III/IV's views (draw 0).
pub(super) const METHODS_SEED: u64 = 21;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_methods_table_is_well_formed_and_marks_the_best() {
        let rows = [
            MethodRow {
                category: Category::Mug,
                task: Task::Grasp,
                // The true heatmap's column (the last) is the lowest and is not marked.
                sums: [
                    (0.3, 3),
                    (0.24, 3),
                    (0.21, 3),
                    (0.24, 3),
                    (0.27, 3),
                    (0.15, 3),
                ],
                best: [0.24, 0.18, 0.12, 0.15, 0.21, 0.09],
                kept: [90, 300, 300, 300, 90, 300],
            },
            MethodRow {
                category: Category::Knife,
                task: Task::Cut,
                sums: [(0.2, 1), (0.0, 0), (0.0, 0), (0.0, 0), (0.09, 1), (0.0, 0)],
                best: [0.12, 0.0, 0.0, 0.0, 0.05, 0.0],
                kept: [12, 0, 0, 0, 12, 0],
            },
        ];
        let (mut md, mut csv) = (String::new(), String::new());
        methods_table(&mut md, &mut csv, "novel", &rows);
        let lines: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
        let cols = |l: &str| l.matches('|').count();
        assert!(lines.iter().all(|l| cols(l) == cols(lines[0])), "{md}");
        assert!(
            lines[2].contains("| **0.070** | 0.080 | 0.090 | 0.050 |")
                && lines[2].contains("| 30 / 100 |"),
            "{md}"
        );
        assert!(
            lines[3].contains("| 0.200 | – | – | – | **0.090** | – |")
                && lines[3].contains("12 / –"),
            "{md}"
        );
        // The average row: each method's mean over the cells every method has (the mug's
        // alone: the knife's Baseline1 0.2 would make its mean 0.15), and the mean of the kept
        // counts over every row.
        assert!(
            lines[4].contains("| 1 of 2 | 0.100 | 0.080 | 0.070 | 0.080 | 0.090 | 0.050 |"),
            "{md}"
        );
        assert!(lines[4].contains("| 21 / 100 |"), "{md}");
        // The best ten's row: the means of the same rows' best-ten ESMs (mug: 0.08 / 0.06 /
        // 0.04 / 0.05 / 0.07 / 0.03 over its three views; the knife's 0.12 and 0.05 left out).
        assert!(
            lines[5].contains("the best 10 alone")
                && lines[5].contains("| 0.080 | 0.060 | 0.040 | 0.050 | 0.070 | 0.030 |"),
            "{md}"
        );
        // Cell by cell against Baseline2 (0.080 on the mug, none on the knife): Baseline1
        // above, ours below, the heat held level, the VAE re-ranked above, the truth below.
        assert!(
            lines[6].contains("| **cells below / above Baseline2** | | 0 / 1 | – | 1 / 0 | 0 / 0 | 0 / 1 | 1 / 0 | | |"),
            "{md}"
        );
        assert_eq!(
            csv.lines()
                .next()
                .map(|l| l.ends_with(",0.080,0.060,0.040,0.050,0.070,0.030")),
            Some(true),
            "{csv}"
        );
        let header = METHODS_CSV_HEADER;
        for l in csv.lines() {
            assert_eq!(l.split(',').count(), header.split(',').count(), "{l}");
        }
    }
}
