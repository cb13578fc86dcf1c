//! The results page (`docs/results.md` + CSV tables + pictures): the paper's evaluation on the
//! authors' splits, of the shipped networks (`static/models`) and of the baseline, ablation and
//! sweep runs training wrote.
//!
//! - Table II: ESM of the raw generators, IEN vs the VAE (Baseline1's generator), per category;
//!   coverage and empty proposals beside it, and both generators on views with a random camera
//!   roll, with and without test-time roll.
//! - Tables III/IV: ESM of the 100 best-ranked grasps per view and task — Baseline1 (VAE +
//!   evaluator), Baseline2 (IEN + evaluator), Ours (IEN + evaluator + affordance re-ranking) — on
//!   existing objects (training objects, new views), held-out objects and novel objects.
//! - The affordance ablation (the paper's leave-one-stream-out variants, and coordinates only, at
//!   equal steps; the shipped network beside them): AP, AUC, aIOU, MSE.
//! - The latent-length sweep: ESM against latent length, drawn.
//! - The grasp evaluator's accuracy and ROC-AUC.
//!
//! A section whose runs are missing says so instead of a number; the ablation's runs whose folders
//! are gone keep the points the page's `results-ablation.csv` recorded for them.

use crate::ablation::{
    ablation_table, draw_runs, fill_from_record, measure_runs, parse_record, stage_means,
    streams_cells, tick, CurvePoint, Measure, ABLATION, MEAN_STAGES, PAPER_ABLATION,
};
use crate::draw::Canvas;
use crate::eval_train::{evaluate_evaluator, EvalTrainConfig, EVALUATOR_TEST_SEED};
use crate::heat_train::{evaluate_heat, predict_views};
use crate::ien_train::{evaluate_esm, EsmRow, Generator};
use crate::render::ViewConfig;
use crate::run::checkpoint_step;
use crate::run::load_module;
use crate::samples::SampleSource;
use anyhow::{Context, Result};
use burn::tensor::Device;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tograsp_core::grasp::{Category, Task};
use tograsp_core::metrics::{esm, EsmConfig};
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig};
use tograsp_core::nets::block_on;
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::nets::ien::{Ien, IenConfig};
use tograsp_core::pipeline::{
    coarse_scores, heat_points, rank_scored, view_heat, DetectOptions, Detection, FineRanking,
    ModelConfig, Models, Prepared, VisualScore, Weights, MAX_COLLISION_POINTS, MIN_HELD_POINTS,
};
use tograsp_core::PointCloud;

/// Where the weights and runs are and how much to measure.
#[derive(Debug, Clone)]
pub struct ReportConfig {
    /// Folder of the shipped networks (`ien-lite.bpk`, `evaluator-lite.bpk`,
    /// `affordance-lite.bpk`): the IEN, evaluator and affordance network measured.
    pub models: PathBuf,
    /// Baseline1's VAE weights: the shipped `static/models/cvae-lite.bpk`, or the `cvae.bpk` of a
    /// `tograsp-train cvae` run (whose folder then gives its steps and training curve).
    pub vae: PathBuf,
    /// Folder holding the run folders of the ablation (see [`ABLATION`]) and the latent sweep
    /// (`ien-latent-<L>`).
    pub runs: PathBuf,
    /// Views per test object.
    pub views: usize,
    /// Views per training object (existing objects).
    pub train_views: usize,
    /// Coarse candidates ranked per view and task (the best 100 are measured).
    pub candidates: usize,
    /// Where to write the page; CSVs and the sweep plot go beside it.
    pub out: PathBuf,
    /// The real captures whose mug handles the page's last table measures (none: no such
    /// table).
    pub real_captures: Vec<PathBuf>,
    /// How "Ours" (and "VAE + affordance") rank: the paper's `S_F` with the pipeline's defaults
    /// unless changed.
    pub fine: FineRanking,
    /// The depth search of every method's candidates (metres; 0: off):
    /// [`DetectOptions::depth_search`].
    pub depth_search: f32,
    /// Which draw of views and latent samples Tables II–IV, the camera roll and the real
    /// captures measure: 0 is the page's own; any other draw shares none of its views (see
    /// [`drawn`]), to check a finding on views it was not made on.
    pub draw: u64,
}

/// The seed of draw `draw` of a measurement whose own seed is `base`: draws differ above bit
/// 32, so they share no view ([`crate::samples::view_seed`]).
pub fn drawn(base: u64, draw: u64) -> u64 {
    base ^ (draw << 32)
}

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

/// [`checkpoint_step`] for a table cell: "–" without a checkpoint.
fn steps_of(dir: &Path) -> String {
    checkpoint_step(dir).map_or("–".into(), |s| s.to_string())
}

fn mean(v: &[f32]) -> Option<f32> {
    (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
}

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

fn cell(v: Option<f32>) -> String {
    v.map_or("–".into(), |x| format!("{x:.3}"))
}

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
fn held_out_names(split: &crate::data::Split) -> Vec<String> {
    split
        .test
        .iter()
        .filter(|n| !split.novel.contains(n))
        .cloned()
        .collect()
}

/// The shipped networks in `cfg.models` (an affordance network among them: ours re-ranks with
/// it) and Baseline1's VAE at `cfg.vae` (none, said on stderr, when it does not load).
fn load_networks(cfg: &ReportConfig, device: &Device) -> Result<(Models, Option<Cvae>)> {
    // The page's VAE is the one at `cfg.vae` (a run's, or the shipped one), loaded below; the
    // folder's own `cvae-lite.bpk` would be a second, unused copy in `models`.
    let weights = Weights {
        cvae: None,
        ..Weights::read_dir(&cfg.models)?
    };
    anyhow::ensure!(
        weights.affordance.is_some(),
        "{}: no affordance-lite.bpk, which Ours re-ranks with",
        cfg.models.display()
    );
    let models = Models::from_bytes(ModelConfig::lite(), weights, device.clone())?;
    let cvae = match load_module(Cvae::new(&CvaeConfig::lite(), device), &cfg.vae) {
        Ok(net) => Some(net),
        Err(e) => {
            eprintln!("the page leaves out the VAE: {e:#}");
            None
        }
    };
    Ok((models, cvae))
}

/// Tables III/IV's section (existing, held-out and novel objects) and its rows of
/// `results-methods.csv` (without the header).
fn methods_section(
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

/// The heading of Table II's section of the page.
pub const GENERATORS_HEADING: &str =
    "## Table II: generators, IEN vs VAE (100 raw proposals per view, test split)";

/// The heading of the camera-roll section.
pub const ROLL_HEADING: &str = "## Camera roll (test split, 100 raw proposals per view)";

/// Table II's section (ESM, coverage, empty and colliding proposals of the raw generators, per
/// category) and the camera-roll section, on `views` views of each `test` object.
fn generator_sections(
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

/// What the page says of a depth search's reach (metres).
fn depth_search_words(reach: f32) -> String {
    if reach > 0.0 {
        format!(
            "move each candidate that the checks would drop along its approach axis, up to {:.0} mm either way, to the nearest depth they keep (`--depth-search-mm`)",
            1000.0 * reach
        )
    } else {
        "take the candidates at the generator's depths (`--depth-search-mm 0`)".to_string()
    }
}

/// The page's words for S_V `v`.
fn visual_words(v: VisualScore) -> &'static str {
    match v {
        VisualScore::Nearest => "the paper's S_V",
        VisualScore::Held => "the heat held as S_V",
    }
}

/// The command line's words for draw `draw`: none for the page's own.
fn draw_flag(draw: u64) -> String {
    if draw == 0 {
        String::new()
    } else {
        format!(" --draw {draw}")
    }
}

/// The seed of Table II's and the camera roll's views (draw 0).
const GENERATORS_SEED: u64 = 7;

/// The seed of Tables III/IV's views (draw 0).
const METHODS_SEED: u64 = 21;

/// The heading of the real captures' section.
pub const REAL_HEADING: &str = "## Real captures (task `grasp`, the authors' Mech-Mind clouds)";

/// The real captures' section: `cfg.real_captures` detected with `models`, the handle counts
/// and a picture of each capture in `out_dir/img`.
fn real_captures_section(cfg: &ReportConfig, models: &Models, out_dir: &Path) -> Result<String> {
    let rows = crate::handle::evaluate_real_mugs(
        models,
        &cfg.real_captures,
        &DetectOptions {
            candidates: cfg.candidates,
            fine: Some(cfg.fine),
            depth_search: cfg.depth_search,
            // `eval-real --seed <draw> --candidates <the page's>` detects the same.
            seed: cfg.draw,
            ..Default::default()
        },
        Some(&out_dir.join("img")),
    )?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "{REAL_HEADING}\n\n\
The paper's goal: the best grasps on the mug's handle. The captures have no labels, so each mug's handle is found by geometry \
(`train/src/handle.rs`: the body's circle seen along its axis, the handle what sticks out of it; captures where none is found, the knives, are left out). \
A grasp holds the handle when the cloud point nearest its middle point is a handle point within 2 cm. \
{} candidates, the same for every ranking, which alike {}; \"all ranked\" counts what is left after the geometric checks (and, for S_F, the S_C ≥ 0.5 threshold). \
S_F ranks with {} (`--visual-score {}`). \
`cargo run --release -p tograsp-train --bin tograsp-train -- eval-real` prints these tables alone.\n\n{}\n\
The same candidates ranked each way: S_F with the S_V above, S_F with the other S_V, and S_C alone (Baseline2's ranking).\n\n{}",
        cfg.candidates,
        depth_search_words(cfg.depth_search),
        visual_words(cfg.fine.visual),
        cfg.fine.visual.name(),
        crate::handle::real_mug_table(&rows),
        crate::handle::real_mug_summary(&rows, cfg.fine.visual)
    );
    let pics = |file: fn(&str) -> String| -> String {
        rows.iter()
            .map(|r| format!("![{}](img/{})", r.name, file(&r.name)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(
        md,
        "{}\n\nEach capture's candidates, drawn as the line between the open pads (green kept, blue \
closing on nothing, magenta colliding; the handle in orange):\n\n{}\n",
        pics(crate::handle::picture_file),
        pics(crate::handle::proposals_file)
    );
    Ok(md)
}

/// The sources of `names` (loaded by the caller's loader).
pub type Loader<'a> = dyn Fn(&[String]) -> Result<Vec<SampleSource>> + 'a;

/// Write the page. `load` turns grasp-file names into sample sources.
pub fn write_report(
    cfg: &ReportConfig,
    split: &crate::data::Split,
    load: &Loader,
    device: &Device,
) -> Result<String> {
    let runs = &cfg.runs;
    let dir = |n: &str| runs.join(n);
    let out_dir = cfg.out.parent().unwrap_or(Path::new(".")).to_path_buf();
    std::fs::create_dir_all(&out_dir)?;
    let mut md = String::new();
    let mut csv = format!("{METHODS_CSV_HEADER}\n");
    let novel: Vec<String> = split.novel.clone();
    let held = held_out_names(split);
    let test = load(&split.test)?;
    let novel_src = load(&novel)?;
    let held_src = load(&held)?;
    let train_src = load(&split.train)?;
    // The VAE's run folder: its checkpoint's steps and its training curve.
    let vae_run = cfg.vae.parent().unwrap_or(Path::new("."));
    let models_dir = &cfg.models;
    let _ = writeln!(
        md,
        "# Results\n\nGenerated by `cargo run --release -p tograsp-train --bin tograsp-train -- report --views {} --train-views {} --candidates {}{}` \
from the shipped lite networks in `{}` (IEN, evaluator, affordance; `static/models/README.md` says how each was trained), Baseline1's VAE `{}` ({}) \
and the run folders under `{}` (the ablation's and the latent sweep's steps are in their tables). \
Objects: {} training (existing), {} held-out (per-category test lists), {} novel (`splits/test.json`). \
ESM: mean over predicted grasps of the L1 distance (mean over the 7 control points: origin, palm, finger bases, fingertips, middle; metres) \
to the nearest ground-truth grasp of the task on that view; lower is better.\n",
        cfg.views,
        cfg.train_views,
        cfg.candidates,
        draw_flag(cfg.draw),
        models_dir.display(),
        cfg.vae.display(),
        checkpoint_step(vae_run).map_or_else(
            || format!("trained as `{}/README.md` says", vae_run.display()),
            |s| format!("{s} steps")
        ),
        runs.display(),
        train_src.len(),
        held_src.len(),
        novel_src.len()
    );

    // Networks.
    let (models, cvae) = load_networks(cfg, device)?;

    // Table II and the camera roll: the paper's view protocol.
    let (table2, roll) =
        generator_sections(&models, cvae.as_ref(), &test, cfg.views, cfg.draw, device)?;
    md.push_str(&table2);
    md.push_str(&roll);

    // Tables III/IV.
    let sources = MethodSources {
        existing: &train_src,
        held_out: &held_src,
        novel: &novel_src,
    };
    let (methods_md, methods_csv) = methods_section(cfg, &models, cvae.as_ref(), &sources, device)?;
    md.push_str(&methods_md);
    csv.push_str(&methods_csv);
    std::fs::write(out_dir.join("results-methods.csv"), &csv)?;

    let ablation_at = md.len();

    md.push('\n');
    md.push_str(&latent_section(cfg, &test, &out_dir, device)?);

    md.push_str(&evaluator_section(&models, &test, cfg.views, device)?);

    // Affordance ablation, measured last (its runs may still be training while the tables above
    // are measured) and put in its place in the page.
    let abl = ablation_section(cfg, &test, &out_dir, device)?;
    md.insert_str(ablation_at, &abl);

    // Curves: the shipped networks' (drawn when they were trained, kept in docs/img; the VAE's
    // too, unless `vae` sits in a run folder) and those of the runs measured here.
    std::fs::create_dir_all(out_dir.join("img"))?;
    let runs_measured = [("cvae-lite", vae_run.to_path_buf())].into_iter().chain(
        std::iter::once("affordance-ft2")
            .chain(ABLATION.iter().map(|a| a.name))
            .map(|n| (n, dir(n))),
    );
    let mut copied = Vec::new();
    for (n, run) in runs_measured {
        let src = run.join("loss.png");
        if src.exists() {
            std::fs::copy(&src, out_dir.join(format!("img/loss-{n}.png")))?;
            copied.push(n);
        }
    }
    // The real captures: the paper's goal there, measured against handles found by geometry.
    if !cfg.real_captures.is_empty() {
        md.push_str(&real_captures_section(cfg, &models, &out_dir)?);
    }
    md.push_str(&training_curves(&out_dir, &copied));
    std::fs::write(&cfg.out, &md)?;
    Ok(md)
}

/// The heading of the page's training curves.
const CURVES_HEADING: &str = "## Training curves";

/// The page's training curves: the shipped networks' (drawn when they were trained, kept in
/// `out_dir/img`) and those of the ablation runs in `measured`, each where its picture exists.
fn training_curves(out_dir: &Path, measured: &[&str]) -> String {
    let mut md = format!("{CURVES_HEADING}\n\n");
    let curves = [
        (
            "IEN (shipped: first 20,000 steps, `--pool 8`)",
            "loss-ien-pool8.png".to_string(),
        ),
        (
            "IEN (shipped: 6,000 more steps, a fresh Adam)",
            "loss-ien-pool8-perview.png".to_string(),
        ),
        (
            "IEN (shipped: 3,000 steps on, cosine rate, seed 5; `static/models/pooled-ien`)",
            "loss-ien-pool8-cos.png".to_string(),
        ),
        (
            "IEN (shipped: 3,000 steps on, `--visible-truths` at lr 3e-4, cosine rate, seed 6)",
            "loss-ien-vis-lr3e4.png".to_string(),
        ),
        (
            "IEN (shipped: last 10,000 steps, `--visible-truths` at lr 5e-4, cosine rate, seed 14)",
            "loss-ien-ft10k-vis.png".to_string(),
        ),
        (
            "IEN shipped until 2026-12-21 (`static/models/previous-ien`)",
            "ien-loss.png".to_string(),
        ),
        ("evaluator (shipped)", "evaluator-loss.png".to_string()),
        (
            "affordance (shipped: first 4,250 steps)",
            "loss-affordance-lite.png".to_string(),
        ),
        (
            "affordance (shipped: fine-tune on per-view jitter)",
            "loss-affordance-ft.png".to_string(),
        ),
        (
            "affordance (shipped: second fine-tune at lr 2e-4, `tools/affordance-finetune.sh`; its 750-step copy)",
            "loss-affordance-ft2.png".to_string(),
        ),
        (
            "affordance (shipped: third fine-tune, `grasp` in a 10 mm pad band, unlabelled tasks masked)",
            "loss-affordance-shipped-ft3.png".to_string(),
        ),
        ("Baseline1's VAE", "loss-cvae-lite.png".to_string()),
    ]
    .into_iter()
    // The ablation's curves only for the runs measured above: an older copy in docs/img would
    // sit beside a table that has no row for it.
    .chain(
        ABLATION
            .iter()
            .filter(|a| measured.contains(&a.name))
            .map(|a| (a.name, format!("loss-{}.png", a.name))),
    );
    for (label, file) in curves {
        if out_dir.join("img").join(&file).exists() {
            let _ = writeln!(md, "![{label}](img/{file})");
        }
    }
    md
}

/// The heading of the latent sweep's section of the page.
pub const LATENT_HEADING: &str = "## Latent length (IEN lite, equal steps, test split ESM)";

/// The latent lengths the sweep trains (`tools/train-report-runs.sh`).
const LATENT_LENGTHS: [usize; 4] = [1, 2, 4, 8];

/// One run of the latent sweep, measured on the test split.
#[derive(Clone, Debug, PartialEq)]
struct SweepPoint {
    /// Latent vector length.
    latent: usize,
    /// The run's training seed.
    train_seed: u64,
    /// The run's checkpoint step ("–" when it has none).
    steps: String,
    /// Mean ESM over the (category, task) cells.
    esm: f32,
    /// Mean coverage over the same cells.
    coverage: f32,
}

/// The run folder of latent length `l` trained with seed `seed`, as
/// `tools/train-report-runs.sh` names it.
fn sweep_run(l: usize, seed: u64) -> String {
    format!("ien-latent-{l}-s{seed}")
}

/// The training seeds of the latent-length-`l` runs under `runs` that hold weights, ascending.
fn sweep_seeds(runs: &Path, l: usize) -> Vec<u64> {
    let prefix = format!("ien-latent-{l}-s");
    let mut seeds: Vec<u64> = std::fs::read_dir(runs)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("ien.bpk").exists())
        .filter_map(|e| e.file_name().to_str()?.strip_prefix(&prefix)?.parse().ok())
        .collect();
    seeds.sort_unstable();
    seeds
}

/// The latent sweep's section of the page (the `ien-latent-<L>-s<seed>` runs under
/// `cfg.runs`, on `test`), drawing `img/latent-sweep.png` into `out_dir`.
fn latent_section(
    cfg: &ReportConfig,
    test: &[SampleSource],
    out_dir: &Path,
    device: &Device,
) -> Result<String> {
    let runs = &cfg.runs;
    let measure = Measure {
        views: cfg.views,
        seed: LATENT_SEED,
    };
    let record_path = out_dir.join(LATENT_RECORD);
    // The page's own record: a run whose folder is gone keeps the row measured while it was here.
    let record = read_record(&record_path, |t| parse_sweep_record(t, measure));
    let mut md = String::new();
    let _ = writeln!(md, "{LATENT_HEADING}\n");
    let mut sweep = Vec::new();
    let mut recorded = Vec::new();
    for l in LATENT_LENGTHS {
        let c = IenConfig {
            latent: l,
            ..IenConfig::lite()
        };
        let here = sweep_seeds(runs, l);
        for &train_seed in &here {
            let dir = runs.join(sweep_run(l, train_seed));
            let net = match load_module(Ien::new(&c, device), &dir.join("ien.bpk")) {
                Ok(net) => net,
                Err(e) => {
                    eprintln!(
                        "report: {} left out of the latent sweep: {e:#}",
                        dir.display()
                    );
                    continue;
                }
            };
            let rows = evaluate_esm(
                Generator::Ien(&net, &c),
                1,
                &ViewConfig::default(),
                test,
                cfg.views,
                measure.seed,
                device,
            )?;
            let esm = mean(&rows.iter().map(|r| r.esm).collect::<Vec<_>>());
            let coverage = mean(&rows.iter().map(|r| r.coverage).collect::<Vec<_>>());
            if let (Some(esm), Some(coverage)) = (esm, coverage) {
                sweep.push(SweepPoint {
                    latent: l,
                    train_seed,
                    steps: steps_of(&dir),
                    esm,
                    coverage,
                });
            }
        }
        for p in record
            .iter()
            .filter(|p| p.latent == l && !here.contains(&p.train_seed))
        {
            sweep.push(p.clone());
            recorded.push(sweep_run(l, p.train_seed));
        }
    }
    if sweep.is_empty() {
        let _ = writeln!(
            md,
            "Not measured: no `ien-latent-<L>-s<seed>` runs in `{}`.\n",
            runs.display()
        );
        return Ok(md);
    }
    let _ = writeln!(
        md,
        "Each run: `tograsp-train ien --latent L --seed S --pool 8 --lr-schedule cosine` \
(`tools/train-report-runs.sh`): a pool of 8 latent samples per ground truth as the shipped IEN \
has, and a rate decaying to zero at the run's last step, so that every run ends settled rather than wherever its loss swung. ESM and \
coverage: means over the test split's (category, task) cells, 100 raw proposals per view.\n"
    );
    let _ = writeln!(
        md,
        "| latent length | seeds | steps | ESM, each seed | ESM, mean | coverage, mean |\n|---|---|---|---|---|---|"
    );
    let lengths = sweep_means(&sweep);
    for m in &lengths {
        let runs = runs_of(&sweep, m.latent);
        let seeds: Vec<String> = runs.iter().map(|p| p.train_seed.to_string()).collect();
        let mut steps: Vec<&str> = runs.iter().map(|p| p.steps.as_str()).collect();
        steps.dedup();
        let each: Vec<String> = runs.iter().map(|p| format!("{:.4}", p.esm)).collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.4} | {:.4} |",
            m.latent,
            seeds.join(", "),
            steps.join(", "),
            each.join(" / "),
            m.esm,
            m.coverage
        );
    }
    md += &sweep_verdict(&lengths);
    md += &sweep_paired(&sweep, &lengths);
    if !recorded.is_empty() {
        md += &recorded_note(&recorded, runs, LATENT_RECORD, measure);
    }
    let png = out_dir.join("img/latent-sweep.png");
    draw_sweep(&sweep, &lengths, &png)?;
    let _ = writeln!(md, "\n![ESM and coverage against latent length, each seed and their mean](img/latent-sweep.png)\n\nThe paper finds length 2 best (its Fig. 5).\n");
    std::fs::write(&record_path, sweep_record(&sweep, measure))?;
    Ok(md)
}

/// One latent length's runs of the sweep, summed up.
#[derive(Clone, Debug, PartialEq)]
struct SweepMean {
    /// Latent vector length.
    latent: usize,
    /// How many runs (seeds) it has.
    runs: usize,
    /// Their mean ESM.
    esm: f32,
    /// Their mean coverage.
    coverage: f32,
    /// The largest minus the smallest of their ESMs (0 for one run).
    spread: f32,
}

/// The runs of `sweep` with latent length `l`, in their order there.
fn runs_of(sweep: &[SweepPoint], l: usize) -> Vec<&SweepPoint> {
    sweep.iter().filter(|p| p.latent == l).collect()
}

/// Each latent length's mean over its runs in `sweep`, in [`LATENT_LENGTHS`]' order; lengths
/// without runs are left out.
fn sweep_means(sweep: &[SweepPoint]) -> Vec<SweepMean> {
    LATENT_LENGTHS
        .iter()
        .filter_map(|&l| {
            let runs = runs_of(sweep, l);
            let esm: Vec<f32> = runs.iter().map(|p| p.esm).collect();
            let cov: Vec<f32> = runs.iter().map(|p| p.coverage).collect();
            let hi = esm.iter().copied().fold(f32::MIN, f32::max);
            let lo = esm.iter().copied().fold(f32::MAX, f32::min);
            Some(SweepMean {
                latent: l,
                runs: esm.len(),
                esm: mean(&esm)?,
                coverage: mean(&cov)?,
                spread: hi - lo,
            })
        })
        .collect()
}

/// What the sweep says about the latent length: the lowest mean ESM, whether it leads the next
/// lowest by more than one length's seeds differ (then the sweep picks it), and which lengths are
/// behind it by more than that.
fn sweep_verdict(lengths: &[SweepMean]) -> String {
    let mut ranked: Vec<&SweepMean> = lengths.iter().collect();
    ranked.sort_by(|a, b| a.esm.total_cmp(&b.esm));
    let Some(best) = ranked.first() else {
        return String::new();
    };
    let mut s = format!("\nLowest mean ESM: length {}", best.latent);
    if let Some(next) = ranked.get(1) {
        let _ = write!(
            s,
            ", {:.4} below the next (length {})",
            next.esm - best.esm,
            next.latent
        );
    }
    let Some(seeds) = lengths
        .iter()
        .filter(|m| m.runs > 1)
        .max_by(|a, b| a.spread.total_cmp(&b.spread))
    else {
        s.push_str(
            ". One seed per length: how much the seeds alone move a length is not measured.\n",
        );
        return s;
    };
    let w = seeds.spread;
    let _ = write!(
        s,
        ". One length's seeds differ by up to {w:.4} (length {}): ",
        seeds.latent
    );
    let behind: Vec<String> = ranked[1..]
        .iter()
        .filter(|m| m.esm - best.esm > w)
        .map(|m| m.latent.to_string())
        .collect();
    if behind.len() == ranked.len() - 1 {
        s.push_str("the sweep picks it, every other length behind by more than that.");
    } else {
        match behind.split_last() {
            None => s.push_str("the sweep does not pick a length, every other within that of it."),
            Some((last, first)) => {
                let (named, verb) = if first.is_empty() {
                    (format!("length {last}"), "is")
                } else {
                    (format!("lengths {} and {last}", first.join(", ")), "are")
                };
                let _ = write!(
                    s,
                    "the sweep does not pick one length; {named} {verb} behind by more than that."
                );
            }
        }
    }
    s.push('\n');
    s
}

/// Seed by seed, how often the lowest-mean length of `lengths` ([`sweep_means`] of `sweep`) has
/// the lower ESM than each other length, and by how much on the mean. The runs of one training
/// seed train on the same batches (each step's drawn from the seed and the step), so within a
/// seed two lengths differ in their networks alone, and a length that wins with every seed
/// wins more surely than the means say. Nothing where no seed has the best length and another.
fn sweep_paired(sweep: &[SweepPoint], lengths: &[SweepMean]) -> String {
    let Some(best) = lengths.iter().min_by(|a, b| a.esm.total_cmp(&b.esm)) else {
        return String::new();
    };
    let mut parts = Vec::new();
    let best_runs = runs_of(sweep, best.latent);
    for other in lengths.iter().filter(|m| m.latent != best.latent) {
        let other_runs = runs_of(sweep, other.latent);
        let gaps: Vec<f32> = best_runs
            .iter()
            .filter_map(|b| {
                let o = other_runs.iter().find(|o| o.train_seed == b.train_seed)?;
                Some(o.esm - b.esm)
            })
            .collect();
        let Some(gap) = mean(&gaps) else {
            continue;
        };
        let below = gaps.iter().filter(|&&g| g > 0.0).count();
        let n = gaps.len();
        let seeds = if n == 1 { "seed" } else { "seeds" };
        parts.push(format!(
            "length {}'s with {below} of {n} {seeds} ({gap:+.4} on the mean)",
            other.latent
        ));
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        "\nSeed by seed (the runs of one training seed train on the same batches, so within a \
seed the lengths differ in their networks alone), length {}'s ESM is below {}.\n",
        best.latent,
        parts.join(", ")
    )
}

/// Seed of the latent sweep's test views.
const LATENT_SEED: u64 = 7;

/// The page's record of the latent sweep's runs, beside `results.md`.
const LATENT_RECORD: &str = "results-latent.csv";

/// The first line of [`LATENT_RECORD`].
const LATENT_RECORD_HEADER: &str = "latent,train_seed,steps,views,seed,esm,coverage";

/// The latent sweep's runs, measured with `m`, as the page's record.
fn sweep_record(points: &[SweepPoint], m: Measure) -> String {
    let mut s = format!("{LATENT_RECORD_HEADER}\n");
    for p in points {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            p.latent, p.train_seed, p.steps, m.views, m.seed, p.esm, p.coverage
        );
    }
    s
}

/// The runs of the latent sweep's record ([`sweep_record`]) measured with `m`; lines measured
/// otherwise, or that do not parse (an older record's among them), are left out.
fn parse_sweep_record(text: &str, m: Measure) -> Vec<SweepPoint> {
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let [l, train_seed, steps, views, seed, esm, coverage] =
                line.split(',').collect::<Vec<_>>()[..]
            else {
                return None;
            };
            let m_line = Measure {
                views: views.parse().ok()?,
                seed: seed.parse().ok()?,
            };
            (m_line == m).then_some(())?;
            Some(SweepPoint {
                latent: l.parse().ok()?,
                train_seed: train_seed.parse().ok()?,
                steps: steps.to_string(),
                esm: esm.parse().ok()?,
                coverage: coverage.parse().ok()?,
            })
        })
        .collect()
}

/// The page's record of a run section at `path`, parsed; nothing recorded where it is missing
/// or unreadable.
fn read_record<T: Default>(path: &Path, parse: impl Fn(&str) -> T) -> T {
    std::fs::read_to_string(path)
        .map(|t| parse(&t))
        .unwrap_or_default()
}

/// The page's record of the ablation's points, beside `results.md`.
const ABLATION_RECORD: &str = "results-ablation.csv";

/// The sentence a section adds when some of its runs' figures came from the page's record
/// (`file`, beside the page) because their folders are not under `runs` here.
fn recorded_note(names: &[impl AsRef<str>], runs: &Path, file: &str, m: Measure) -> String {
    let names: Vec<String> = names.iter().map(|n| format!("`{}`", n.as_ref())).collect();
    format!(
        "\nNo weights of {} are under `{}` on the machine that measured this section: their \
figures are the ones `{file}` recorded when their weights were measured, the same way ({} views \
of each test object, seed {}).\n",
        names.join(", "),
        runs.display(),
        m.views,
        m.seed
    )
}

/// Title of the ablation's section in the page.
pub const ABLATION_HEADING: &str =
    "## Affordance network ablation (test split, 3D AffordanceNet metrics)";

/// The ablation's section of the page (its runs under `cfg.runs` and the shipped network, on
/// `test`), writing `results-ablation.csv` and `img/ablation-curves.png` into `out_dir`.
fn ablation_section(
    cfg: &ReportConfig,
    test: &[SampleSource],
    out_dir: &Path,
    device: &Device,
) -> Result<String> {
    let runs = &cfg.runs;
    let models_dir = &cfg.models;
    let mut abl = String::new();
    let _ = writeln!(abl, "{ABLATION_HEADING}\n");
    let _ = writeln!(abl, "Ground truth: the surface held between the pads of each task's good grasps (5 mm falloff), binarised at 0.5 for AP/AUC/aIOU. \
Tasks an object lacks have no positive point and drop out of the means.\n");
    let _ = writeln!(abl, "Descriptors: the lite network's rotation-invariant per-point shape descriptors beside the coordinates (`preprocess::descriptors`; the paper's network sees coordinates only).\n");
    let measure = Measure::test_split(cfg.views);
    let record_path = out_dir.join(ABLATION_RECORD);
    // The page's own record of the runs' points: a run whose folder is gone from this machine
    // keeps the figures measured while it was here, rather than leaving the page empty-handed.
    let record = read_record(&record_path, |t| parse_record(t, measure));
    let mut curves = measure_runs(runs, test, measure, device);
    let recorded = fill_from_record(&mut curves, &record);
    let (table, ablation_csv) = ablation_table(&curves, runs, measure);
    abl += &table;
    let shipped_cfg = AffordanceNetConfig::lite();
    let row = streams_cells("shipped", true, true, true, true);
    match load_module(
        AffordanceNet::new(&shipped_cfg, device),
        &models_dir.join("affordance-lite.bpk"),
    ) {
        Ok(net) => {
            match evaluate_heat(&predict_views(
                &net,
                &shipped_cfg,
                test,
                cfg.views,
                measure.seed,
                device,
            )?) {
                Some(s) => {
                    let cells = CurvePoint::from_scores(0, &s).metric_cells();
                    let _ = writeln!(abl, "{row} see `static/models` | {cells}");
                }
                None => {
                    let _ = writeln!(abl, "{row} see `static/models` | no views | | | |");
                }
            }
        }
        Err(e) => {
            let _ = writeln!(
                abl,
                "{row} does not load: {} | | | | |",
                format!("{e:#}").replace('|', "/")
            );
        }
    }
    if !recorded.is_empty() {
        abl += &recorded_note(&recorded, runs, ABLATION_RECORD, measure);
    }
    let means = stage_means(&curves, MEAN_STAGES);
    if !means.is_empty() {
        let _ = write!(abl, "\n{means}");
    }
    std::fs::write(&record_path, &ablation_csv)?;
    if draw_runs(&curves, &out_dir.join("img/ablation-curves.png"))? {
        let _ = writeln!(
            abl,
            "\n![The ablation's learning curves: test AP, AUC and aIOU of each run's weights at every stage](img/ablation-curves.png)\n\n\
Every point: {} views of each test object (seed {}), as in the table; all points are in `results-ablation.csv`.",
            measure.views, measure.seed
        );
    }
    let _ = writeln!(abl, "\nThe paper's (on 3D AffordanceNet, not this data):\n\n| point | edge | MHSA | AP | AUC | aIOU |\n|---|---|---|---|---|---|");
    for (p, e, a, ap, auc, iou) in PAPER_ABLATION {
        let _ = writeln!(
            abl,
            "| {} | {} | {} | {ap:.4} | {auc:.4} | {iou:.4} |",
            tick(p),
            tick(e),
            tick(a)
        );
    }

    Ok(abl)
}

/// The evaluator's section's heading.
pub const EVALUATOR_HEADING: &str = "## Grasp evaluator (lite)";

/// The evaluator's section: the shipped evaluator's accuracy and ROC-AUC on `views` labelled
/// views of each test object.
fn evaluator_section(
    models: &Models,
    test: &[SampleSource],
    views: usize,
    device: &Device,
) -> Result<String> {
    let ecfg =
        EvalTrainConfig::measuring(models.config.evaluator.clone(), models.config.ien.points);
    let (acc, auc, n) = evaluate_evaluator(
        models.evaluator(),
        &ecfg,
        test,
        views,
        EVALUATOR_TEST_SEED,
        device,
    )?;
    if n == 0 {
        return Ok(format!(
            "{EVALUATOR_HEADING}\n\nNot measured: no labelled test views.\n\n"
        ));
    }
    Ok(format!("{EVALUATOR_HEADING}\n\nTest split, {n} grasps (half the dataset's successes; half its failures and successes knocked 2–5 cm or 30–70° off): \
accuracy at 0.5 **{acc:.3}**, ROC-AUC **{auc:.3}**.\n\n"))
}

/// A section of the results page that can be measured again on its own, in place of its old
/// self (`report --section`): its runs go on training after the rest of the page is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PageSection {
    /// The affordance ablation.
    Ablation,
    /// The latent-length sweep.
    Latent,
    /// Tables III/IV (Baseline1, Baseline2, ours and the VAE + affordance), with
    /// `results-methods.csv`.
    Methods,
    /// Table II (the raw generators' ESM, coverage, empty and colliding proposals) and the
    /// camera-roll table after it.
    Generators,
    /// The real captures (handle counts and pictures).
    Real,
    /// The grasp evaluator's accuracy and ROC-AUC.
    Evaluator,
}

impl PageSection {
    /// The heading lines, in the page, of the sections it measures.
    pub fn headings(self) -> &'static [&'static str] {
        match self {
            PageSection::Ablation => &[ABLATION_HEADING],
            PageSection::Latent => &[LATENT_HEADING],
            PageSection::Methods => &[METHODS_HEADING],
            PageSection::Generators => &[GENERATORS_HEADING, ROLL_HEADING],
            PageSection::Real => &[REAL_HEADING],
            PageSection::Evaluator => &[EVALUATOR_HEADING],
        }
    }

    /// Its name on the command line (`--section <name>`).
    pub fn name(self) -> String {
        use clap::ValueEnum;
        self.to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_owned())
    }
}

/// Measure `section` again and replace it in the existing page `cfg.out` (the rest of the page,
/// measured when it was written, is kept): for its runs' new steps, or new shipped weights,
/// without re-measuring the rest, which takes most of an hour here. Each replaced part says it
/// was measured on its own. An error when the page lacks one of its headings.
pub fn refresh_section(
    cfg: &ReportConfig,
    section: PageSection,
    split: &crate::data::Split,
    load: &Loader,
    device: &Device,
) -> Result<String> {
    let mut page = std::fs::read_to_string(&cfg.out)
        .with_context(|| format!("reading the page to refresh, {}", cfg.out.display()))?;
    let out_dir = cfg.out.parent().unwrap_or(Path::new(".")).to_path_buf();
    // Fail on a page without the section before measuring anything.
    for heading in section.headings() {
        anyhow::ensure!(
            splice_section(&page, heading, "").is_some(),
            "{} has no section \"{heading}\"",
            cfg.out.display()
        );
    }
    let parts: Vec<String> = match section {
        PageSection::Ablation => vec![ablation_section(
            cfg,
            &load(&split.test)?,
            &out_dir,
            device,
        )?],
        PageSection::Latent => vec![latent_section(cfg, &load(&split.test)?, &out_dir, device)?],
        PageSection::Methods => {
            let (existing, held_out, novel) = (
                load(&split.train)?,
                load(&held_out_names(split))?,
                load(&split.novel)?,
            );
            let sources = MethodSources {
                existing: &existing,
                held_out: &held_out,
                novel: &novel,
            };
            let (models, cvae) = load_networks(cfg, device)?;
            let (md, csv) = methods_section(cfg, &models, cvae.as_ref(), &sources, device)?;
            std::fs::write(
                out_dir.join("results-methods.csv"),
                format!("{METHODS_CSV_HEADER}\n{csv}"),
            )?;
            vec![md]
        }
        PageSection::Generators => {
            let (models, cvae) = load_networks(cfg, device)?;
            let test = load(&split.test)?;
            let (table2, roll) =
                generator_sections(&models, cvae.as_ref(), &test, cfg.views, cfg.draw, device)?;
            vec![table2, roll]
        }
        PageSection::Real => {
            anyhow::ensure!(
                !cfg.real_captures.is_empty(),
                "no real captures to measure (../shared/data/real_captures)"
            );
            let (models, _) = load_networks(cfg, device)?;
            vec![real_captures_section(cfg, &models, &out_dir)?]
        }
        PageSection::Evaluator => {
            let (models, _) = load_networks(cfg, device)?;
            vec![evaluator_section(
                &models,
                &load(&split.test)?,
                cfg.views,
                device,
            )?]
        }
    };
    for (heading, mut md) in section.headings().iter().zip(parts) {
        // One blank line before the note, however the section ends.
        md.truncate(md.trim_end().len());
        let _ = writeln!(
            md,
            "\n\n*This section was measured again on its own, after the rest of the page \
(`report --section {} --views {} --train-views {}{}`).*\n",
            section.name(),
            cfg.views,
            cfg.train_views,
            draw_flag(cfg.draw)
        );
        page = splice_section(&page, heading, &md)
            .ok_or_else(|| anyhow::anyhow!("{} has no section \"{heading}\"", cfg.out.display()))?;
    }
    // The curves follow the shipped networks' list; the ablation runs' stay as the page had them.
    let listed: Vec<&str> = ABLATION
        .iter()
        .map(|a| a.name)
        .filter(|n| page.contains(&format!("](img/loss-{n}.png)")))
        .collect();
    if let Some(p) = splice_section(&page, CURVES_HEADING, &training_curves(&out_dir, &listed)) {
        page = p;
    }
    std::fs::write(&cfg.out, &page)?;
    Ok(page)
}

/// `page` with the section that starts at the line `heading` (up to the next `## ` heading or
/// the end) replaced by `section`; `None` when no line is `heading`.
pub fn splice_section(page: &str, heading: &str, section: &str) -> Option<String> {
    let start = if page.starts_with(&format!("{heading}\n")) || page == heading {
        0
    } else {
        page.find(&format!("\n{heading}\n")).map(|i| i + 1)?
    };
    let rest = &page[start + heading.len()..];
    let end = rest
        .find("\n## ")
        .map_or(page.len(), |i| start + heading.len() + i + 1);
    let mut section = section.to_string();
    if !section.ends_with('\n') {
        section.push('\n');
    }
    Some(format!("{}{}{}", &page[..start], section, &page[end..]))
}

/// Draws the latent sweep: each run's ESM (grey), each length's mean ESM (blue) and mean
/// coverage (orange), against the latent length.
fn draw_sweep(sweep: &[SweepPoint], lengths: &[SweepMean], png: &Path) -> Result<()> {
    let (w, h) = (600u32, 340u32);
    let mut c = Canvas::new(w, h, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let values = sweep.iter().flat_map(|p| [p.esm, p.coverage]);
    let hi = values.clone().fold(f32::MIN, f32::max) * 1.05;
    let lo = values.fold(f32::MAX, f32::min) * 0.95;
    // Margins wide enough for the scale, the first point's seeds and the last point's label.
    let (x0, y0, x1, y1) = (90.0, 50.0, w as f32 - 60.0, h as f32 - 40.0);
    let n = lengths.len().max(2) - 1;
    let slot = |l: usize| lengths.iter().position(|m| m.latent == l).unwrap_or(0);
    let pt = |i: usize, v: f32| {
        (
            x0 + (x1 - x0) * i as f32 / n as f32,
            y1 - (y1 - y0) * (v - lo) / (hi - lo).max(1e-9),
        )
    };
    c.polyline(&[(x0, y0), (x0, y1), (x1, y1)], [60, 60, 70], 1.0);
    // The vertical scale, in metres.
    for v in [lo, (lo + hi) / 2.0, hi] {
        let (_, y) = pt(0, v);
        c.polyline(&[(x0 - 4.0, y), (x0, y)], [60, 60, 70], 1.0);
        c.text(4.0, y - 5.0, &format!("{v:.3}"), 1.5, [60, 60, 70]);
    }
    let (esm_color, cov_color, run_color) = ([30, 70, 180], [220, 120, 30], [150, 150, 160]);
    // Each seed's mark left of its length's mean, clear of the means' labels.
    for p in sweep {
        let (x, y) = pt(slot(p.latent), p.esm);
        c.rect(x - 24.0, y - 2.0, 4.0, 4.0, run_color);
    }
    let esm: Vec<(f32, f32)> = lengths
        .iter()
        .enumerate()
        .map(|(i, m)| pt(i, m.esm))
        .collect();
    let cov: Vec<(f32, f32)> = lengths
        .iter()
        .enumerate()
        .map(|(i, m)| pt(i, m.coverage))
        .collect();
    c.polyline(&esm, esm_color, 2.0);
    c.polyline(&cov, cov_color, 2.0);
    for (i, m) in lengths.iter().enumerate() {
        let (x, _) = pt(i, m.esm);
        c.text(
            x - 10.0,
            y1 + 8.0,
            &format!("L={}", m.latent),
            1.5,
            [30, 30, 40],
        );
        // Each mean's mark, the value of the higher of the two above it, the lower's below.
        let esm_dy = if m.esm >= m.coverage { -18.0 } else { 8.0 };
        for (v, color, dy) in [
            (m.esm, esm_color, esm_dy),
            (m.coverage, cov_color, -10.0 - esm_dy),
        ] {
            let (x, y) = pt(i, v);
            c.rect(x - 3.0, y - 3.0, 6.0, 6.0, color);
            c.text(x - 14.0, y + dy, &format!("{v:.3}"), 1.5, color);
        }
    }
    c.text(
        x0,
        8.0,
        "IEN lite: test split (m) vs latent length",
        2.0,
        [30, 30, 40],
    );
    c.text(x0, 28.0, "ESM mean", 1.5, esm_color);
    c.text(x0 + 90.0, 28.0, "coverage mean", 1.5, cov_color);
    c.text(x0 + 220.0, 28.0, "ESM of each seed", 1.5, run_color);
    if let Some(d) = png.parent() {
        std::fs::create_dir_all(d)?;
    }
    c.save_png(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_draws_its_own_views_and_other_draws_share_none() {
        // Every view of the split's objects (the data holds 194 grasp files).
        let views = |seed: u64| -> std::collections::HashSet<u64> {
            (0..200)
                .flat_map(|k| (0..20).map(move |v| crate::samples::view_seed(seed, k, v)))
                .collect()
        };
        assert_eq!(drawn(METHODS_SEED, 0), 21, "the page's own views");
        assert_eq!(drawn(GENERATORS_SEED, 0), 7, "the page's own views");
        let page = views(drawn(METHODS_SEED, 0));
        for d in 1..4 {
            let other = views(drawn(METHODS_SEED, d));
            assert!(
                page.is_disjoint(&other),
                "draw {d} shares views with the page"
            );
            assert!(
                views(drawn(METHODS_SEED, d + 1)).is_disjoint(&other),
                "draws {d} and {} share views",
                d + 1
            );
        }
        assert_eq!(draw_flag(0), "");
        assert_eq!(draw_flag(2), " --draw 2");
    }

    #[test]
    fn the_latent_sweep_record_reads_back_only_what_was_measured_the_same_way() {
        let m = Measure { views: 3, seed: 7 };
        let rows = vec![
            point(1, 1, "6000", 0.1262, 0.081),
            point(8, 2, "–", 0.13845, 0.07),
        ];
        let text = sweep_record(&rows, m);
        assert_eq!(parse_sweep_record(&text, m), rows);
        assert!(parse_sweep_record(&text, Measure { views: 2, seed: 7 }).is_empty());
        // Short lines, bad numbers and an older record's five-field lines are left out.
        let damaged = format!("{text}4,1,6000,3,7\nx,1,6000,3,7,0.1,0.1\n2,6000,3,7,0.13\n");
        assert_eq!(parse_sweep_record(&damaged, m), rows);
        let note = recorded_note(&["ien-latent-1-s1"], Path::new("runs"), LATENT_RECORD, m);
        assert!(
            note.contains("`ien-latent-1-s1`") && note.contains("3 views"),
            "{note}"
        );
    }

    /// A measured run of the latent sweep.
    fn point(latent: usize, train_seed: u64, steps: &str, esm: f32, coverage: f32) -> SweepPoint {
        SweepPoint {
            latent,
            train_seed,
            steps: steps.into(),
            esm,
            coverage,
        }
    }

    /// Runs of the latent sweep at 6,000 steps from (length, seed, ESM), all of one coverage.
    fn esm_runs(runs: &[(usize, u64, f32)]) -> Vec<SweepPoint> {
        runs.iter()
            .map(|&(l, seed, esm)| point(l, seed, "6000", esm, 0.08))
            .collect()
    }

    #[test]
    fn the_latent_sweep_names_a_length_only_when_the_lengths_differ_more_than_the_seeds() {
        // Lengths 1 and 2 two seeds each, 4 one: the means, and each length's spread.
        let sweep = [
            point(2, 1, "6000", 0.10, 0.08),
            point(1, 1, "6000", 0.12, 0.09),
            point(2, 2, "6000", 0.11, 0.07),
            point(1, 2, "6000", 0.13, 0.09),
            point(4, 1, "6000", 0.20, 0.10),
        ];
        let means = sweep_means(&sweep);
        let lengths: Vec<usize> = means.iter().map(|m| m.latent).collect();
        assert_eq!(lengths, [1, 2, 4], "in length order, 8 left out");
        assert!((means[0].esm - 0.125).abs() < 1e-6 && (means[0].spread - 0.01).abs() < 1e-6);
        assert!((means[1].coverage - 0.075).abs() < 1e-6 && means[1].runs == 2);
        assert_eq!(means[2].spread, 0.0);
        // Length 2 leads 1 by 0.02, more than either's seeds (0.01); 4 is far behind.
        let verdict = sweep_verdict(&means);
        assert!(
            verdict.contains("Lowest mean ESM: length 2, 0.0200 below the next (length 1)"),
            "{verdict}"
        );
        assert!(verdict.contains("the sweep picks it"), "{verdict}");
        // Seeds as far apart as lengths 1 and 2 are, 4 still behind: no length picked, 4 named.
        let noisy = esm_runs(&[(1, 1, 0.10), (1, 2, 0.14), (2, 1, 0.11), (4, 1, 0.30)]);
        let verdict = sweep_verdict(&sweep_means(&noisy));
        assert!(verdict.contains("Lowest mean ESM: length 2"), "{verdict}");
        assert!(
            verdict.contains("does not pick one length; length 4 is behind"),
            "{verdict}"
        );
        // All within the seeds' spread.
        let verdict = sweep_verdict(&sweep_means(&noisy[..3]));
        assert!(
            verdict.contains("does not pick a length, every other within"),
            "{verdict}"
        );
        // One seed per length: it says the seeds' spread is not measured.
        let verdict = sweep_verdict(&sweep_means(&noisy[1..]));
        assert!(verdict.contains("not measured"), "{verdict}");
        assert!(sweep_verdict(&[]).is_empty());
    }

    #[test]
    fn the_latent_sweep_compares_the_lengths_seed_by_seed() {
        // Seed 2 is harder for every length: the means of 2 and 4 are close, yet 2 wins with
        // both seeds; length 8 has only seed 1, length 1 a seed the best lacks.
        let sweep = esm_runs(&[
            (2, 1, 0.100),
            (4, 1, 0.104),
            (2, 2, 0.120),
            (4, 2, 0.121),
            (8, 1, 0.110),
            (1, 3, 0.300),
        ]);
        let paired = sweep_paired(&sweep, &sweep_means(&sweep));
        assert!(paired.contains("length 2's ESM is below"), "{paired}");
        assert!(
            paired.contains("length 4's with 2 of 2 seeds (+0.0025 on the mean)"),
            "{paired}"
        );
        assert!(
            paired.contains("length 8's with 1 of 1 seed (+0.0100"),
            "{paired}"
        );
        assert!(!paired.contains("length 1's"), "no seed shared: {paired}");
        // A length that loses with a seed says so.
        let split = esm_runs(&[(2, 1, 0.100), (4, 1, 0.104), (2, 2, 0.120), (4, 2, 0.119)]);
        let paired = sweep_paired(&split, &sweep_means(&split));
        assert!(paired.contains("length 4's with 1 of 2 seeds"), "{paired}");
        // One length alone, or no runs: nothing to compare.
        assert!(sweep_paired(&sweep[..1], &sweep_means(&sweep[..1])).is_empty());
        assert!(sweep_paired(&[], &[]).is_empty());
    }

    #[test]
    fn the_latent_sweep_finds_its_runs_by_length_and_seed() {
        let dir = std::env::temp_dir().join(format!("tograsp-sweep-{}", std::process::id()));
        for name in [
            "ien-latent-2-s3",
            "ien-latent-2-s1",
            "ien-latent-2-sx",
            "ien-latent-4-s1",
        ] {
            std::fs::create_dir_all(dir.join(name)).expect("dir");
            std::fs::write(dir.join(name).join("ien.bpk"), b"").expect("weights");
        }
        // A run without weights yet is not among them.
        std::fs::create_dir_all(dir.join("ien-latent-2-s5")).expect("dir");
        assert_eq!(sweep_seeds(&dir, 2), [1, 3]);
        assert_eq!(sweep_seeds(&dir, 4), [1]);
        assert!(sweep_seeds(&dir, 8).is_empty());
        assert!(sweep_seeds(&dir.join("absent"), 2).is_empty());
        assert_eq!(sweep_run(2, 3), "ien-latent-2-s3");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_section_is_replaced_up_to_the_next_heading_and_the_rest_kept() {
        let page = "# Results\n\nintro\n\n## A\n\nold a\n\n## B\n\nold b\n";
        assert_eq!(
            splice_section(page, "## A", "## A\n\nnew a\n\n").as_deref(),
            Some("# Results\n\nintro\n\n## A\n\nnew a\n\n## B\n\nold b\n")
        );
        // The last section runs to the end of the page.
        assert_eq!(
            splice_section(page, "## B", "## B\n\nnew b").as_deref(),
            Some("# Results\n\nintro\n\n## A\n\nold a\n\n## B\n\nnew b\n")
        );
        // A heading must be a whole line.
        assert_eq!(splice_section(page, "## C", "x"), None);
        assert_eq!(splice_section("## AB\n", "## A", "x"), None);
    }

    /// A report writing `out` from a folder with no networks, runs or data: what the sections
    /// that need none can be refreshed with.
    fn page_without_data(dir: &Path, out: &Path) -> (ReportConfig, crate::data::Split) {
        let cfg = ReportConfig {
            models: dir.join("models"),
            vae: dir.join("cvae.bpk"),
            runs: dir.join("no-runs"),
            views: 2,
            train_views: 1,
            candidates: 100,
            out: out.to_path_buf(),
            real_captures: Vec::new(),
            fine: FineRanking::default(),
            depth_search: tograsp_core::pipeline::DEPTH_SEARCH,
            draw: 0,
        };
        let split = crate::data::Split {
            train: Vec::new(),
            test: Vec::new(),
            novel: Vec::new(),
            removed_from_train: Vec::new(),
        };
        (cfg, split)
    }

    #[test]
    fn a_refresh_brings_the_training_curves_up_to_the_shipped_list() {
        let dir = std::env::temp_dir().join(format!("tograsp-curves-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("img")).expect("dir");
        for f in [
            "loss-ien-ft10k-vis.png",
            "loss-affordance-all.png",
            "loss-affordance-coords.png",
        ] {
            std::fs::write(dir.join("img").join(f), b"png").expect("picture");
        }
        let out = dir.join("results.md");
        // The page lists one ablation run's curve and a curve no longer shipped.
        let page = format!(
            "# Results\n\n{LATENT_HEADING}\n\nold\n\n{CURVES_HEADING}\n\n![gone](img/gone.png)\n![all](img/loss-affordance-all.png)\n"
        );
        std::fs::write(&out, &page).expect("page");
        let (cfg, split) = page_without_data(&dir, &out);
        let refreshed = refresh_section(
            &cfg,
            PageSection::Latent,
            &split,
            &|_| Ok(Vec::new()),
            &Device::flex(),
        )
        .expect("refreshed");
        let curves = &refreshed[refreshed.find(CURVES_HEADING).expect("curves kept")..];
        assert!(curves.contains("](img/loss-ien-ft10k-vis.png)"), "{curves}");
        assert!(
            curves.contains("](img/loss-affordance-all.png)"),
            "{curves}"
        );
        assert!(!curves.contains("gone.png"), "{curves}");
        // An ablation run's picture on disk that the page did not list stays out.
        assert!(!curves.contains("loss-affordance-coords.png"), "{curves}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_section_measured_again_replaces_its_old_self_and_says_so() {
        let dir = std::env::temp_dir().join(format!("tograsp-refresh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let out = dir.join("results.md");
        let page = format!(
            "# Results\n\nintro\n\n{LATENT_HEADING}\n\n| 1 | 1000 | 0.1317 |\n\n## Grasp evaluator (lite)\n\nkept\n"
        );
        std::fs::write(&out, &page).expect("page");
        let (cfg, split) = page_without_data(&dir, &out);
        let refresh = |cfg: &ReportConfig, section| {
            refresh_section(cfg, section, &split, &|_| Ok(Vec::new()), &Device::flex())
                .expect("refreshed")
        };
        let refreshed = refresh(&cfg, PageSection::Latent);
        assert_eq!(std::fs::read_to_string(&out).expect("written"), refreshed);
        assert!(
            !refreshed.contains("0.1317"),
            "the old table is gone: {refreshed}"
        );
        assert!(refreshed.contains("Not measured: no `ien-latent-<L>-s<seed>` runs"));
        assert!(refreshed.contains("`report --section latent --views 2 --train-views 1`"));
        assert!(refreshed.starts_with("# Results\n\nintro\n\n"));
        assert!(refreshed.ends_with("## Grasp evaluator (lite)\n\nkept\n"));
        // With the page's record beside it, the runs gone from here keep their recorded rows
        // (those measured on these views), and the section says where they came from.
        let record = sweep_record(
            &[
                point(1, 1, "1000", 0.1317, 0.09),
                point(4, 1, "1000", 0.125, 0.08),
            ],
            Measure {
                views: 2,
                seed: LATENT_SEED,
            },
        );
        let other_views = "8,1,1000,3,7,0.1,0.1\n";
        std::fs::write(dir.join(LATENT_RECORD), format!("{record}{other_views}")).expect("record");
        let refreshed = refresh(&cfg, PageSection::Latent);
        assert!(
            refreshed.contains("| 1 | 1 | 1000 | 0.1317 | 0.1317 | 0.0900 |\n| 4 | 1 | 1000 | 0.1250 | 0.1250 | 0.0800 |\n"),
            "{refreshed}"
        );
        assert!(
            refreshed.contains("Lowest mean ESM: length 4"),
            "{refreshed}"
        );
        assert!(
            refreshed.contains("No weights of `ien-latent-1-s1`, `ien-latent-4-s1` are under"),
            "{refreshed}"
        );
        assert!(!refreshed.contains("| 8 |"), "{refreshed}");
        assert!(dir.join("img/latent-sweep.png").exists());
        // The record is written again with what the section shows.
        assert_eq!(
            std::fs::read_to_string(dir.join(LATENT_RECORD)).expect("record"),
            record
        );
        // Tables III/IV are measured again with the shipped networks (no objects here, so only
        // their average rows), and their CSV is written again beside the page.
        let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../static/models");
        let page = format!(
            "# Results\n\n{METHODS_HEADING}\n\n| Mug | grasp | 0.0581 |\n\n### Table IV: novel objects\n\nold\n\n## Grasp evaluator (lite)\n\nkept\n"
        );
        std::fs::write(&out, &page).expect("page");
        let methods_cfg = ReportConfig {
            vae: models.join("cvae-lite.bpk"),
            models,
            ..cfg.clone()
        };
        let refreshed = refresh(&methods_cfg, PageSection::Methods);
        assert!(!refreshed.contains("0.0581"), "{refreshed}");
        for part in [
            "### Table III: existing objects",
            "### Held-out objects",
            "### Table IV: novel objects",
            "| VAE + affordance |",
            "`report --section methods --views 2 --train-views 1`",
        ] {
            assert!(refreshed.contains(part), "{part}: {refreshed}");
        }
        assert_eq!(refreshed.matches("### Table IV").count(), 1, "{refreshed}");
        assert!(refreshed.ends_with("## Grasp evaluator (lite)\n\nkept\n"));
        let csv = std::fs::read_to_string(dir.join("results-methods.csv")).expect("csv");
        assert_eq!(csv, format!("{METHODS_CSV_HEADER}\n"));
        // Table II and the camera roll go together: both are replaced, each with its note.
        let page = format!(
            "# Results\n\n{GENERATORS_HEADING}\n\n| IEN (lite, ours) | 0.1093 |\n\n{ROLL_HEADING}\n\n| IEN | 1 | 0.1334 |\n\n{METHODS_HEADING}\n\nkept\n"
        );
        std::fs::write(&out, &page).expect("page");
        let refreshed = refresh(&methods_cfg, PageSection::Generators);
        assert!(!refreshed.contains("0.1093") && !refreshed.contains("0.1334"));
        for part in [
            "| IEN (lite, ours) |",
            "| VAE (lite, ours) |",
            "| IEN (paper) |",
            "| VAE | 4 |",
        ] {
            assert!(refreshed.contains(part), "{part}: {refreshed}");
        }
        assert_eq!(
            refreshed
                .matches("`report --section generators --views 2 --train-views 1`")
                .count(),
            2,
            "{refreshed}"
        );
        let roll_at = refreshed.find(ROLL_HEADING).expect("camera roll");
        assert!(refreshed
            .find(GENERATORS_HEADING)
            .is_some_and(|t| t < roll_at));
        assert!(refreshed.ends_with(&format!("{METHODS_HEADING}\n\nkept\n")));
        // The evaluator's figures are measured again with the shipped evaluator (no objects
        // here, so none to measure) and the sections around them kept.
        let page = format!(
            "# Results\n\n{EVALUATOR_HEADING}\n\nTest split: accuracy at 0.5 **0.738**.\n\n{REAL_HEADING}\n\nkept\n"
        );
        std::fs::write(&out, &page).expect("page");
        let refreshed = refresh(&methods_cfg, PageSection::Evaluator);
        assert!(!refreshed.contains("0.738"), "{refreshed}");
        assert!(refreshed.contains(&format!(
            "{EVALUATOR_HEADING}\n\nNot measured: no labelled test views.\n\n*This section was measured again on its own, after the rest of the page (`report --section evaluator --views 2 --train-views 1`).*\n\n{REAL_HEADING}\n\nkept\n"
        )), "{refreshed}");
        // Refused, the page left as it was: without the second of Table II's headings (before
        // anything is measured), without real captures, without the section at all.
        let refused = |cfg: &ReportConfig, section: PageSection, page: &str| {
            std::fs::write(&out, page).expect("page");
            let result =
                refresh_section(cfg, section, &split, &|_| Ok(Vec::new()), &Device::flex());
            assert!(result.is_err(), "{}", section.name());
            assert_eq!(std::fs::read_to_string(&out).expect("page"), page);
        };
        refused(
            &methods_cfg,
            PageSection::Generators,
            &format!("# Results\n\n{GENERATORS_HEADING}\n\nold\n"),
        );
        refused(
            &methods_cfg,
            PageSection::Real,
            &format!("# Results\n\n{REAL_HEADING}\n\nold\n"),
        );
        refused(&cfg, PageSection::Ablation, "# Results\n");
        let _ = std::fs::remove_dir_all(&dir);
    }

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
