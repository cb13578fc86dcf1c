//! The affordance network's ablation: the paper's leave-one-stream-out variants, the full network
//! and the full network on coordinates only, trained side by side (`tools/train-report-runs.sh`)
//! for equal steps and seed. Each run folder keeps a copy of its weights at every stage
//! (`affordance-step<N>.bpk`); each copy and the run's latest checkpoint are measured on the test
//! split once (cached in the run's `curve.csv`), compared at the largest step every run reached,
//! and drawn as learning curves (AP, AUC, aIOU against steps).

use crate::draw::Canvas;
use crate::heat_train::{evaluate_heat, predict_views, TEST_VIEWS_SEED};
use crate::run::load_module;
use crate::samples::SampleSource;
use anyhow::{Context, Result};
use burn::tensor::Device;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tograsp_core::metrics::HeatmapScores;
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig};

/// One variant of the ablation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant {
    /// Run folder name (under the runs folder).
    pub name: &'static str,
    /// Point (PointNet) stream.
    pub point: bool,
    /// Edge (EdgeConv) stream.
    pub edge: bool,
    /// Multi-head self-attention stream.
    pub mhsa: bool,
    /// The lite config's shape descriptors beside the coordinates.
    pub descriptors: bool,
}

impl Variant {
    /// Its table row's first five cells ([`streams_cells`] under its run folder's name).
    pub fn row_cells(&self) -> String {
        streams_cells(
            &format!("`{}`", self.name),
            self.point,
            self.edge,
            self.mhsa,
            self.descriptors,
        )
    }

    const fn new(name: &'static str, point: bool, edge: bool, mhsa: bool, d: bool) -> Self {
        Self {
            name,
            point,
            edge,
            mhsa,
            descriptors: d,
        }
    }

    /// The lite network with this variant's streams and inputs.
    pub fn config(&self) -> AffordanceNetConfig {
        let lite = AffordanceNetConfig::lite();
        AffordanceNetConfig {
            descriptors: if self.descriptors {
                lite.descriptors
            } else {
                None
            },
            ..lite.with_streams(self.point, self.edge, self.mhsa)
        }
    }
}

/// The ablation's runs, in the order of the tables and the legend.
pub const ABLATION: [Variant; 5] = [
    Variant::new("affordance-edge-mhsa", false, true, true, true),
    Variant::new("affordance-point-mhsa", true, false, true, true),
    Variant::new("affordance-point-edge", true, true, false, true),
    Variant::new("affordance-all", true, true, true, true),
    Variant::new("affordance-coords", true, true, true, false),
];

/// The paper's affordance ablation (on 3D AffordanceNet): (point, edge, MHSA, AP, AUC, aIOU).
pub const PAPER_ABLATION: [(bool, bool, bool, f64, f64, f64); 4] = [
    (false, true, true, 0.4201, 0.8325, 0.1098),
    (true, false, true, 0.3737, 0.7982, 0.1473),
    (true, true, false, 0.4241, 0.8249, 0.1618),
    (true, true, true, 0.4281, 0.8360, 0.1628),
];

/// A run's weights at one step, measured on the test split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Optimiser steps the weights had.
    pub step: u64,
    /// Mean average precision over tasks.
    pub ap: f64,
    /// Mean ROC-AUC over tasks.
    pub auc: f64,
    /// Mean aIOU over tasks.
    pub aiou: f64,
    /// Sum of the per-task MSEs.
    pub mse: f64,
}

impl CurvePoint {
    /// The point of weights at `step` that scored `s`.
    pub fn from_scores(step: u64, s: &HeatmapScores) -> Self {
        Self {
            step,
            ap: s.mean_ap(),
            auc: s.mean_auc(),
            aiou: s.mean_aiou(),
            mse: s.total_mse(),
        }
    }

    /// The table's last four cells: AP, AUC, aIOU and MSE.
    pub fn metric_cells(&self) -> String {
        format!(
            "{:.4} | {:.4} | {:.4} | {:.4} |",
            self.ap, self.auc, self.aiou, self.mse
        )
    }
}

/// How the ablation's weights are measured: test-split views per object and their seed. A cached
/// measurement counts only when both match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Measure {
    /// Views per test object.
    pub views: usize,
    /// Seed of the views.
    pub seed: u64,
}

impl Measure {
    /// `views` views of each test object, drawn with [`TEST_VIEWS_SEED`].
    pub fn test_split(views: usize) -> Self {
        Self {
            views,
            seed: TEST_VIEWS_SEED,
        }
    }
}

/// A run's measured weights by step.
pub type Curve = BTreeMap<u64, CurvePoint>;

/// A run's [`Curve`], or why it could not be measured.
pub type Measured = Result<Curve, String>;

const CURVE_HEADER: &str = "step,views,seed,ap,auc,aiou,mse";

/// A weights file of a run folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Weights {
    /// The file.
    pub path: PathBuf,
    /// A stage copy (`affordance-step<N>.bpk`, never written again; its measurement is cached),
    /// or the run's latest checkpoint (`affordance.bpk`, which a training run rewrites: measured
    /// every time). A running run writes its weights just before the `state.json` that gives
    /// their step, so a measurement taken in that moment labels the new weights with the old
    /// step; stage copies are written only after their run has stopped.
    pub stage_copy: bool,
}

/// The weights of `dir` by step: its stage copies (`affordance-step<N>.bpk`) and its latest
/// checkpoint (`affordance.bpk`, at the step `state.json` says) where no copy has that step.
pub fn weights_by_step(dir: &Path) -> BTreeMap<u64, Weights> {
    let mut out = BTreeMap::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name();
            let Some(step) = name
                .to_str()
                .and_then(|n| n.strip_prefix("affordance-step"))
                .and_then(|n| n.strip_suffix(".bpk"))
                .and_then(|n| n.parse::<u64>().ok())
            else {
                continue;
            };
            out.insert(
                step,
                Weights {
                    path: e.path(),
                    stage_copy: true,
                },
            );
        }
    }
    if let Some(step) = crate::run::checkpoint_step(dir) {
        let path = dir.join("affordance.bpk");
        if path.exists() {
            out.entry(step).or_insert(Weights {
                path,
                stage_copy: false,
            });
        }
    }
    out
}

/// One point from the fields of a `step,views,seed,ap,auc,aiou,mse` line, when they parse and
/// were measured with `m`.
fn parse_point(f: &[&str], m: Measure) -> Option<CurvePoint> {
    let [step, views, seed, ap, auc, aiou, mse] = f else {
        return None;
    };
    let (Ok(step), Ok(views), Ok(seed)) = (step.parse(), views.parse(), seed.parse()) else {
        return None;
    };
    if (Measure { views, seed }) != m {
        return None;
    }
    let (Ok(ap), Ok(auc), Ok(aiou), Ok(mse)) = (ap.parse(), auc.parse(), aiou.parse(), mse.parse())
    else {
        return None;
    };
    Some(CurvePoint {
        step,
        ap,
        auc,
        aiou,
        mse,
    })
}

/// `p` as a `step,views,seed,ap,auc,aiou,mse` line (shortest round-trip decimals: it reads back
/// equal).
fn point_line(p: &CurvePoint, m: Measure) -> String {
    format!(
        "{},{},{},{},{},{},{}\n",
        p.step, m.views, m.seed, p.ap, p.auc, p.aiou, p.mse
    )
}

/// Parse a run's `curve.csv`: the points measured with `m`. Lines that do not parse (or were
/// measured otherwise) are left out, so a damaged cache costs a re-measurement, not an error.
pub fn parse_curve(text: &str, m: Measure) -> Curve {
    text.lines()
        .skip(1)
        .filter_map(|l| parse_point(&l.split(',').collect::<Vec<_>>(), m))
        .map(|p| (p.step, p))
        .collect()
}

/// `points` as `curve.csv` text, measured with `m`.
pub fn curve_csv(points: &Curve, m: Measure) -> String {
    let mut s = format!("{CURVE_HEADER}\n");
    for p in points.values() {
        s += &point_line(p, m);
    }
    s
}

/// The first line of the page's record of every run's points (`results-ablation.csv`, which
/// [`ablation_table`] writes).
const RECORD_HEADER: &str = "network,step,views,seed,ap,auc,aiou,mse";

/// Parse the page's record (`results-ablation.csv`): each variant's points measured with `m`, by
/// run name. Lines of other measurements, of names not in [`ABLATION`] or that do not parse are
/// left out.
pub fn parse_record(text: &str, m: Measure) -> BTreeMap<&'static str, Curve> {
    let mut out: BTreeMap<&'static str, Curve> = BTreeMap::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let Some((name, rest)) = f.split_first() else {
            continue;
        };
        let (Some(v), Some(p)) = (
            ABLATION.iter().find(|v| v.name == *name),
            parse_point(rest, m),
        ) else {
            continue;
        };
        out.entry(v.name).or_default().insert(p.step, p);
    }
    out
}

/// Runs of `curves` ([`measure_runs`], in [`ABLATION`] order) with no point at all (their folder
/// has neither weights nor a `curve.csv` here) take the points `record` ([`parse_record`]) holds
/// for them: what the page measured, the same way, while their weights were at hand. A run with
/// any point of its own, or one that failed, keeps what it has, so a run trained again is never
/// mixed with its predecessor's figures. Returns the runs filled so.
pub fn fill_from_record(
    curves: &mut [Measured],
    record: &BTreeMap<&'static str, Curve>,
) -> Vec<&'static str> {
    let mut filled = Vec::new();
    for (v, c) in ABLATION.iter().zip(curves.iter_mut()) {
        if let (Ok(c), Some(r)) = (c, record.get(v.name)) {
            if c.is_empty() && !r.is_empty() {
                *c = r.clone();
                filled.push(v.name);
            }
        }
    }
    filled
}

/// Every weights file of `variant`'s run folder `dir` measured on `test`, by step: stage copies
/// already in `curve.csv` are read from it, the others measured and added to it; the latest
/// checkpoint is measured afresh (a training run may be rewriting it). Weights that do not load as
/// this variant's architecture are an error naming the file.
pub fn measure_run(
    variant: &Variant,
    dir: &Path,
    test: &[SampleSource],
    m: Measure,
    device: &Device,
) -> Result<Curve> {
    let cache = dir.join("curve.csv");
    let mut points = std::fs::read_to_string(&cache)
        .map(|t| parse_curve(&t, m))
        .unwrap_or_default();
    let cfg = variant.config();
    let mut latest = None;
    for (step, w) in weights_by_step(dir) {
        if w.stage_copy && points.contains_key(&step) {
            continue;
        }
        let net = load_module(AffordanceNet::new(&cfg, device), &w.path)
            .with_context(|| format!("{} as {}", w.path.display(), cfg.streams_name()))?;
        let Some(s) = evaluate_heat(&predict_views(&net, &cfg, test, m.views, m.seed, device)?)
        else {
            anyhow::bail!("no test views to measure {} on", w.path.display());
        };
        let p = CurvePoint::from_scores(step, &s);
        if w.stage_copy {
            // Written as each copy is measured, so a cut measurement keeps what it did.
            points.insert(step, p);
            std::fs::write(&cache, curve_csv(&points, m))?;
        } else {
            latest = Some(p);
        }
    }
    if let Some(p) = latest {
        points.insert(p.step, p);
    }
    Ok(points)
}

/// The largest step at which every curve has a point (`None` when a curve is empty or they share
/// no step).
pub fn common_step(curves: &[&Curve]) -> Option<u64> {
    shared_steps(curves).last().copied()
}

/// Each variant's run (its folder under `runs`) measured by [`measure_run`], in [`ABLATION`]
/// order; a run that cannot be measured gives the reason instead.
pub fn measure_runs(
    runs: &Path,
    test: &[SampleSource],
    m: Measure,
    device: &Device,
) -> Vec<Measured> {
    ABLATION
        .iter()
        .map(|v| measure_run(v, &runs.join(v.name), test, m, device).map_err(|e| format!("{e:#}")))
        .collect()
}

/// "✓" or "–".
pub fn tick(b: bool) -> &'static str {
    if b {
        "✓"
    } else {
        "–"
    }
}

/// A table row's first five cells: the network's label and its streams.
pub fn streams_cells(
    label: &str,
    point: bool,
    edge: bool,
    mhsa: bool,
    descriptors: bool,
) -> String {
    format!(
        "| {label} | {} | {} | {} | {} |",
        tick(point),
        tick(edge),
        tick(mhsa),
        tick(descriptors)
    )
}

/// The ablation's Markdown table of `curves` ([`measure_runs`] of `runs`): a sentence on the step
/// they are compared at, the header, and one row per variant at the last step all measured runs
/// reached (each at its latest when they share none); and every measured point (measured with
/// `m`) as the page's record (`network,step,views,seed,ap,auc,aiou,mse`, which [`parse_record`]
/// reads back). Rows can be added after the table (its header has 10 columns).
pub fn ablation_table(curves: &[Measured], runs: &Path, m: Measure) -> (String, String) {
    let measured: Vec<&Curve> = with_points(curves).into_iter().map(|(_, c)| c).collect();
    let at = common_step(&measured);
    let mut md = match at {
        Some(s) if measured.len() == ABLATION.len() => format!(
            "The {} runs are compared at step {s}, the last stage all of them reached \
(`tools/train-report-runs.sh` trains them side by side in stages and keeps each stage's weights); \
their learning curves, every stage measured the same way, are drawn below.\n\n",
            ABLATION.len()
        ),
        Some(s) => format!(
            "The runs measured are compared at step {s}, the last stage all of them reached; a run \
with no weights says so in its row.\n\n"
        ),
        None if measured.is_empty() => "No run of the ablation has weights yet \
(`tools/train-report-runs.sh` trains them).\n\n"
            .to_string(),
        None => "The runs share no step, so each is measured at its latest checkpoint (the steps \
column).\n\n"
            .to_string(),
    };
    md += &recipes(runs);
    md += TABLE_HEAD;
    let mut csv = format!("{RECORD_HEADER}\n");
    for (v, curve) in ABLATION.iter().zip(curves) {
        let row = v.row_cells();
        let curve = match curve {
            Err(e) => {
                md += &format!("{row} not measured: {} | | | | |\n", e.replace('|', "/"));
                continue;
            }
            Ok(c) => c,
        };
        match at
            .and_then(|s| curve.get(&s))
            .or_else(|| curve.values().last())
        {
            Some(p) => md += &format!("{row} {} | {}\n", p.step, p.metric_cells()),
            None => {
                md += &format!(
                    "{row} no weights in `{}` | | | | |\n",
                    runs.join(v.name).display()
                )
            }
        }
        for p in curve.values() {
            csv += &format!("{},{}", v.name, point_line(p, m));
        }
    }
    (md, csv)
}

/// The training arguments run folder `dir` was started with: its `args.txt`, which
/// `tools/train-report-runs.sh` writes when it starts a run and checks when it takes one on.
pub fn run_args(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("args.txt")).ok()?;
    let args = text.trim();
    (!args.is_empty()).then(|| args.to_string())
}

/// The sentence naming how each ablation run under `runs` was trained (its [`run_args`]), for
/// the runs that say; nothing when none does (their folders are gone, or predate `args.txt`).
fn recipes(runs: &Path) -> String {
    let named: Vec<String> = ABLATION
        .iter()
        .filter_map(|v| Some(format!("`{}`", run_args(&runs.join(v.name))?)))
        .collect();
    if named.is_empty() {
        return String::new();
    }
    format!(
        "Training arguments (each run folder's `args.txt`, beside `--steps` and `--out`): {}.\n\n",
        named.join(", ")
    )
}

/// The variants of `curves` ([`measure_runs`], in [`ABLATION`] order) measured at one step or
/// more, with their curves.
fn with_points(curves: &[Measured]) -> Vec<(&'static Variant, &Curve)> {
    ABLATION
        .iter()
        .zip(curves)
        .filter_map(|(v, c)| c.as_ref().ok().filter(|c| !c.is_empty()).map(|c| (v, c)))
        .collect()
}

/// The header of the ablation's tables (10 columns).
const TABLE_HEAD: &str =
    "| network | point | edge | MHSA | descriptors | steps | AP | AUC | aIOU | MSE |\n\
|---|---|---|---|---|---|---|---|---|---|\n";

/// Stages [`stage_means`] averages over in the report.
pub const MEAN_STAGES: usize = 4;

/// The steps every measured run of `curves` has, ascending (empty when none is measured).
fn shared_steps(curves: &[&Curve]) -> Vec<u64> {
    let Some((first, rest)) = curves.split_first() else {
        return Vec::new();
    };
    first
        .keys()
        .filter(|s| rest.iter().all(|c| c.contains_key(s)))
        .copied()
        .collect()
}

/// The runs of `curves` ([`measure_runs`]) compared by their mean over the last `stages` steps
/// they all reached, as a sentence and a Markdown table shaped like [`ablation_table`]'s: one
/// stage's figures move a lot from the stage before, and a mean over several is less at the
/// mercy of where training happened to stop. Empty unless every run has been measured and they
/// share at least two steps (with one there is nothing to average that the main table lacks).
/// A second table follows: at how many of those stages the full network is above each other run
/// in AP, AUC and aIOU. The runs share one seed and so train on the same batches, so a run that
/// stays below the full network stage after stage differs from it more surely than the means say.
pub fn stage_means(curves: &[Measured], stages: usize) -> String {
    let measured = with_points(curves);
    let steps = shared_steps(&measured.iter().map(|(_, c)| *c).collect::<Vec<_>>());
    let take = &steps[steps.len().saturating_sub(stages)..];
    let (Some(first), Some(last)) = (take.first(), take.last()) else {
        return String::new();
    };
    if measured.len() != ABLATION.len() || take.len() < 2 {
        return String::new();
    }
    let mut md = format!(
        "One stage's figures depend on where training happened to stop; averaged over more \
stages they depend on it less. Each run's mean over the last {} stages they all reached (steps \
{first}–{last}):\n\n{TABLE_HEAD}",
        take.len()
    );
    for &(v, curve) in &measured {
        let n = take.len() as f64;
        let mean = |f: Metric| take.iter().map(|s| f(&curve[s])).sum::<f64>() / n;
        let p = CurvePoint {
            step: *last,
            ap: mean(|p| p.ap),
            auc: mean(|p| p.auc),
            aiou: mean(|p| p.aiou),
            mse: mean(|p| p.mse),
        };
        let row = v.row_cells();
        md += &format!("{row} {first}–{last} | {}\n", p.metric_cells());
    }
    md + &stage_wins(&measured, take)
}

/// At how many of the steps `take` the full network of `measured` (every variant, measured at
/// each of them) is above each other variant in AP, AUC and aIOU, as a sentence and a table;
/// empty without the full network.
fn stage_wins(measured: &[(&'static Variant, &Curve)], take: &[u64]) -> String {
    let Some((full, full_curve)) = measured
        .iter()
        .find(|(v, _)| v.point && v.edge && v.mhsa && v.descriptors)
    else {
        return String::new();
    };
    let names: Vec<&str> = METRICS.iter().map(|(name, _)| *name).collect();
    let mut md = format!(
        "\nStage by stage at those steps (the runs share one seed, so they train on the same \
batches): at how many the full network (`{}`) is above each other run.\n\n\
| network | {} |\n|---|{}\n",
        full.name,
        names.join(" | "),
        "---|".repeat(METRICS.len())
    );
    for (v, curve) in measured.iter().filter(|(v, _)| v.name != full.name) {
        let cells: Vec<String> = METRICS
            .iter()
            .map(|(_, f)| {
                let above = take
                    .iter()
                    .filter(|s| f(&full_curve[*s]) > f(&curve[*s]))
                    .count();
                format!("{above} of {}", take.len())
            })
            .collect();
        md += &format!("| `{}` | {} |\n", v.name, cells.join(" | "));
    }
    md
}

/// Draw the measured runs of `curves` ([`measure_runs`]) with [`draw_curves`]; `false` (and no
/// file) when none has a point.
pub fn draw_runs(curves: &[Measured], png: &Path) -> Result<bool> {
    let drawn: Vec<(&str, &Curve)> = with_points(curves)
        .into_iter()
        .map(|(v, c)| (v.name, c))
        .collect();
    if drawn.is_empty() {
        return Ok(false);
    }
    draw_curves(&drawn, png)?;
    Ok(true)
}

/// Line colours of the variants, in [`ABLATION`] order.
const COLOURS: [[u8; 3]; 5] = [
    [200, 60, 40],
    [40, 120, 200],
    [220, 150, 20],
    [30, 150, 70],
    [140, 70, 170],
];

/// One of a [`CurvePoint`]'s metrics.
type Metric = fn(&CurvePoint) -> f64;

/// The metrics the ablation compares runs by, with their names as the page writes them:
/// the learning curves' panels and the stage-by-stage table's columns.
const METRICS: [(&str, Metric); 3] = [("AP", |p| p.ap), ("AUC", |p| p.auc), ("aIOU", |p| p.aiou)];

/// Draw the learning curves: one panel per metric (AP, AUC, aIOU), one line per run, a legend.
pub fn draw_curves(curves: &[(&str, &Curve)], png: &Path) -> Result<()> {
    // Each panel's metric (in METRICS' order) has the value of a heatmap that ranks at random
    // drawn as a grey line: AUC's 0.5; AP and aIOU depend on each shape's share of positives.
    let chances: [Option<f64>; METRICS.len()] = [None, Some(0.5), None];
    // A run keeps its colour whichever runs are drawn.
    let colour = |name: &str, i: usize| {
        let k = ABLATION.iter().position(|v| v.name == name).unwrap_or(i);
        COLOURS[k % COLOURS.len()]
    };
    let (pw, ph) = (300u32, 260u32);
    let legend_h = 22 * curves.len().max(1) as u32 + 16;
    let (w, h) = (pw * METRICS.len() as u32, ph + legend_h);
    let mut c = Canvas::new(w, h, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let max_step = curves
        .iter()
        .flat_map(|(_, p)| p.keys())
        .max()
        .copied()
        .unwrap_or(1)
        .max(1) as f32;
    let ink = [30, 30, 40];
    for (k, (&(label, metric), chance)) in METRICS.iter().zip(chances).enumerate() {
        let vals: Vec<f64> = curves
            .iter()
            .flat_map(|(_, p)| p.values().map(metric))
            .chain(chance)
            .collect();
        let lo = vals.iter().copied().fold(f64::MAX, f64::min).min(1.0) as f32;
        let hi = vals.iter().copied().fold(f64::MIN, f64::max).max(0.0) as f32;
        let (lo, hi) = if hi - lo < 0.02 {
            (lo - 0.01, hi + 0.01)
        } else {
            (lo, hi)
        };
        let x0 = k as f32 * pw as f32 + 48.0;
        let (x1, y0, y1) = (x0 + pw as f32 - 64.0, 36.0, ph as f32 - 34.0);
        let at = |s: u64, v: f64| {
            (
                x0 + (x1 - x0) * s as f32 / max_step,
                y1 - (y1 - y0) * (v as f32 - lo) / (hi - lo),
            )
        };
        c.polyline(&[(x0, y0), (x0, y1), (x1, y1)], [60, 60, 70], 1.0);
        c.text(x0, 10.0, &format!("TEST {label}"), 2.0, ink);
        c.text(x0 - 44.0, y0 - 6.0, &format!("{hi:.3}"), 1.2, ink);
        c.text(x0 - 44.0, y1 - 6.0, &format!("{lo:.3}"), 1.2, ink);
        c.text(
            x1 - 30.0,
            y1 + 8.0,
            &format!("{}", max_step as u64),
            1.2,
            ink,
        );
        c.text(x0, y1 + 8.0, "STEP 0", 1.2, ink);
        if let Some(v) = chance {
            let (_, y) = at(0, v);
            c.polyline(&[(x0, y), (x1, y)], [170, 170, 180], 1.0);
            c.text(x1 - 44.0, y - 14.0, "CHANCE", 1.2, [120, 120, 130]);
        }
        for (i, (name, pts)) in curves.iter().enumerate() {
            let colour = colour(name, i);
            let line: Vec<(f32, f32)> = pts.values().map(|p| at(p.step, metric(p))).collect();
            c.polyline(&line, colour, 2.0);
            for &(x, y) in &line {
                c.rect(x - 2.5, y - 2.5, 5.0, 5.0, colour);
            }
        }
    }
    for (i, (name, _)) in curves.iter().enumerate() {
        let y = ph as f32 + 8.0 + 22.0 * i as f32;
        c.rect(48.0, y + 4.0, 24.0, 6.0, colour(name, i));
        c.text(80.0, y, name, 1.5, ink);
    }
    if let Some(d) = png.parent() {
        std::fs::create_dir_all(d)?;
    }
    c.save_png(png)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(step: u64, auc: f64) -> CurvePoint {
        CurvePoint {
            step,
            ap: auc - 0.1,
            auc,
            aiou: auc / 2.0,
            mse: 0.5,
        }
    }

    #[test]
    fn the_curve_cache_reads_back_only_what_was_measured_the_same_way() {
        let m = Measure { views: 3, seed: 13 };
        let pts: Curve = [(250, point(250, 0.61)), (500, point(500, 0.7))].into();
        let text = curve_csv(&pts, m);
        assert_eq!(parse_curve(&text, m), pts);
        // Another view count or seed: nothing is reused.
        assert!(parse_curve(&text, Measure { views: 2, seed: 13 }).is_empty());
        assert!(parse_curve(&text, Measure { views: 3, seed: 1 }).is_empty());
        // A cut or garbled line is dropped, the others kept.
        let damaged = format!("{text}750,3,13,0.5,0.\nnot,a,line\n");
        assert_eq!(parse_curve(&damaged, m), pts);
    }

    #[test]
    fn the_table_compares_the_runs_at_their_common_step_and_says_why_a_row_is_empty() {
        let two: Curve = [250, 500]
            .map(|s| (s, point(s, 0.6 + s as f64 / 1e4)))
            .into();
        let one: Curve = [(250, point(250, 0.55))].into();
        let curves = vec![
            Ok(two.clone()),
            Ok(one.clone()),
            Err("bad | file".to_string()),
            Ok(Curve::new()),
            Ok(two),
        ];
        let m = Measure { views: 3, seed: 13 };
        let (md, csv) = ablation_table(&curves, Path::new("runs"), m);
        assert!(md.contains("compared at step 250"), "{md}");
        let rows: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(rows.len(), 2 + ABLATION.len(), "{md}");
        let cols = |l: &str| l.matches('|').count();
        assert!(rows.iter().all(|l| cols(l) == cols(rows[0])), "{md}");
        assert!(rows[2].contains("| 250 | 0.5250 | 0.6250 |"), "{}", rows[2]);
        assert!(rows[4].contains("not measured: bad / file"), "{}", rows[4]);
        assert!(rows[5].contains("no weights in `runs/"), "{}", rows[5]);
        // Every measured point is in the CSV, the 500-step ones too.
        assert_eq!(csv.lines().count(), 1 + 2 + 1 + 2, "{csv}");
        // Nothing trained: said once, every row empty.
        let none = vec![Ok(Curve::new()); ABLATION.len()];
        let (md, _) = ablation_table(&none, Path::new("runs"), m);
        assert!(
            md.starts_with("No run of the ablation has weights yet"),
            "{md}"
        );
    }

    #[test]
    fn the_table_names_the_arguments_each_run_folder_was_started_with() {
        let runs = std::env::temp_dir().join(format!("tograsp-recipes-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&runs);
        let m = Measure { views: 3, seed: 13 };
        let none = vec![Ok(Curve::new()); ABLATION.len()];
        // No folder says how it was trained: no sentence.
        assert!(!ablation_table(&none, &runs, m).0.contains("args.txt"));
        for (v, args) in [
            (
                &ABLATION[0],
                "affordance --streams edge,mhsa --lr-schedule cosine\n",
            ),
            (&ABLATION[3], "  \n"),
        ] {
            std::fs::create_dir_all(runs.join(v.name)).unwrap();
            std::fs::write(runs.join(v.name).join("args.txt"), args).unwrap();
        }
        let (md, _) = ablation_table(&none, &runs, m);
        let _ = std::fs::remove_dir_all(&runs);
        // The one that says is named; a blank args.txt says nothing.
        assert!(
            md.contains("`args.txt`, beside `--steps` and `--out`): `affordance --streams edge,mhsa --lr-schedule cosine`.\n"),
            "{md}"
        );
    }

    #[test]
    fn the_page_record_gives_back_its_points_to_runs_whose_folders_are_gone() {
        let m = Measure { views: 3, seed: 13 };
        let curve = |bump: f64| -> Curve {
            [250, 500]
                .map(|s| (s, point(s, 0.6 + bump + s as f64 / 1e4)))
                .into()
        };
        let measured: Vec<Measured> = (0..ABLATION.len())
            .map(|i| Ok(curve(0.01 * i as f64)))
            .collect();
        let (_, csv) = ablation_table(&measured, Path::new("runs"), m);
        let record = parse_record(&csv, m);
        // Every run's every point reads back equal.
        for (v, c) in ABLATION.iter().zip(&measured) {
            assert_eq!(Some(c.as_ref().unwrap()), record.get(v.name), "{}", v.name);
        }
        // Measured another way, or by a run the ablation does not have: not reused.
        assert!(parse_record(&csv, Measure { views: 2, seed: 13 }).is_empty());
        let foreign = format!("{csv}affordance-other,750,3,13,0.5,0.6,0.2,0.7\nbroken,line\n");
        assert_eq!(parse_record(&foreign, m), record);
        // This machine: run 1's folder gone, run 2 retrained to step 250 only, run 3 failing.
        let mut here = measured.clone();
        here[1] = Ok(Curve::new());
        here[2] = Ok([(250, point(250, 0.4))].into());
        here[3] = Err("does not load".into());
        let filled = fill_from_record(&mut here, &record);
        assert_eq!(filled, vec![ABLATION[1].name]);
        assert_eq!(here[1], measured[1]);
        // A run with a point of its own is never mixed with the record's older ones.
        assert_eq!(here[2].as_ref().unwrap().len(), 1);
        assert_eq!(here[2].as_ref().unwrap()[&250].auc, 0.4);
        assert!(here[3].is_err());
        // An empty record fills nothing.
        let mut gone = vec![Ok(Curve::new()); ABLATION.len()];
        assert!(fill_from_record(&mut gone, &BTreeMap::new()).is_empty());
    }

    #[test]
    fn the_stage_means_average_the_last_steps_every_run_reached() {
        // Every run at 250, 500 and 750; the first also at 1,000 (a latest checkpoint).
        let curve = |bump: f64, extra: bool| -> Curve {
            let mut steps = vec![250, 500, 750];
            if extra {
                steps.push(1000);
            }
            steps
                .into_iter()
                .map(|s| (s, point(s, 0.5 + bump + s as f64 / 1e4)))
                .collect()
        };
        let curves: Vec<Measured> = (0..ABLATION.len())
            .map(|i| Ok(curve(0.01 * i as f64, i == 0)))
            .collect();
        let md = stage_means(&curves, 2);
        assert!(
            md.contains("last 2 stages they all reached (steps 500–750)"),
            "{md}"
        );
        let rows: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
        // The means' table, then the stage-by-stage one (every run but the full network).
        assert_eq!(
            rows.len(),
            2 + ABLATION.len() + 2 + ABLATION.len() - 1,
            "{md}"
        );
        // Run i's AUC is 0.01·i above run 0's at every stage: the full network (run 3) is
        // above runs 0–2 at both stages and below run 4 at both.
        assert!(
            md.contains("the full network (`affordance-all`) is above"),
            "{md}"
        );
        assert!(
            rows[9].starts_with("| `affordance-edge-mhsa` | 2 of 2 | 2 of 2 | 2 of 2 |"),
            "{md}"
        );
        assert!(
            rows[12].starts_with("| `affordance-coords` | 0 of 2 | 0 of 2 | 0 of 2 |"),
            "{md}"
        );
        // Run 0: AUC (0.55 + 0.575) / 2; the 1,000-step point is not shared and not averaged.
        assert!(
            rows[2].contains("| 500–750 | 0.4625 | 0.5625 |"),
            "{}",
            rows[2]
        );
        assert!(rows[3].contains("| 0.5725 |"), "{}", rows[3]);
        // More stages asked than shared: all the shared ones.
        assert!(stage_means(&curves, 10).contains("last 3 stages they all reached (steps 250–750)"));
        // One shared step, or a run missing: nothing to add.
        let one: Vec<Measured> = (0..ABLATION.len())
            .map(|_| Ok([(250, point(250, 0.6))].into()))
            .collect();
        assert_eq!(stage_means(&one, 4), "");
        let mut missing = curves.clone();
        missing[1] = Err("no weights".into());
        assert_eq!(stage_means(&missing, 4), "");
    }

    #[test]
    fn runs_are_compared_at_the_last_step_they_all_reached() {
        let a: Curve = [250, 500, 750].map(|s| (s, point(s, 0.6))).into();
        let b: Curve = [250, 500].map(|s| (s, point(s, 0.6))).into();
        let none = BTreeMap::new();
        assert_eq!(common_step(&[&a, &b]), Some(500));
        assert_eq!(common_step(&[&a]), Some(750));
        assert_eq!(common_step(&[&a, &none]), None);
        assert_eq!(common_step(&[]), None);
    }

    #[test]
    fn a_run_folder_lists_its_stage_copies_and_its_latest_checkpoint() {
        let dir = std::env::temp_dir().join(format!("tograsp-ablation-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for f in [
            "affordance-step250.bpk",
            "affordance-step500.bpk",
            "affordance-step500.bpk.part",
            "affordance.bpk",
            "adam.bpk",
        ] {
            std::fs::write(dir.join(f), b"").unwrap();
        }
        std::fs::write(dir.join("state.json"), r#"{"step":620}"#).unwrap();
        let w = weights_by_step(&dir);
        assert_eq!(w.keys().copied().collect::<Vec<_>>(), vec![250, 500, 620]);
        assert_eq!(w[&620].path, dir.join("affordance.bpk"));
        assert!(!w[&620].stage_copy);
        assert_eq!(w[&250].path, dir.join("affordance-step250.bpk"));
        assert!(w[&250].stage_copy);
        // The latest checkpoint at a stage's step is that stage's copy.
        std::fs::write(dir.join("state.json"), r#"{"step":500}"#).unwrap();
        let w = weights_by_step(&dir);
        assert_eq!(w.keys().copied().collect::<Vec<_>>(), vec![250, 500]);
        assert!(w[&500].stage_copy);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_variants_have_the_streams_their_names_say() {
        for v in ABLATION {
            let cfg = v.config();
            let name = cfg.streams_name();
            assert_eq!(name.contains("point"), v.point, "{}", v.name);
            assert_eq!(name.contains("edge"), v.edge, "{}", v.name);
            assert_eq!(name.contains("mhsa"), v.mhsa, "{}", v.name);
            assert_eq!(cfg.descriptors.is_some(), v.descriptors, "{}", v.name);
        }
    }

    #[test]
    fn the_curves_are_drawn() {
        let a: Curve = [250, 500].map(|s| (s, point(s, 0.6))).into();
        let b: Curve = [(250, point(250, 0.55))].into();
        let png = std::env::temp_dir().join(format!("tograsp-curves-{}.png", std::process::id()));
        draw_curves(&[("a", &a), ("b", &b)], &png).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_file(&png).unwrap();
    }
}
