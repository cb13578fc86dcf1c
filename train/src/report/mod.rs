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
//!
//! One module per section: [`generators`] (Table II, camera roll), [`methods`] (Tables
//! III/IV), [`ablation`], [`latent`], [`evaluator`] and [`real`]; this one writes the page,
//! measures a section again in place of its old self, and holds what the sections share.

pub mod ablation;
pub mod evaluator;
pub mod generators;
pub mod latent;
pub mod methods;
pub mod real;

use crate::ablation::{Measure, ABLATION};
use crate::run::checkpoint_step;
use crate::run::load_module;
use crate::samples::SampleSource;
use ablation::{ablation_section, ABLATION_HEADING};
use anyhow::{Context, Result};
use burn::tensor::Device;
use evaluator::{evaluator_section, EVALUATOR_HEADING};
use generators::{generator_sections, GENERATORS_HEADING, ROLL_HEADING};
use latent::{latent_section, LATENT_HEADING};
use methods::{
    held_out_names, methods_section, MethodSources, METHODS_CSV_HEADER, METHODS_HEADING,
};
use real::{real_captures_section, REAL_HEADING};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::pipeline::{FineRanking, ModelConfig, Models, VisualScore, Weights};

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
    /// [`DetectOptions::depth_search`](tograsp_core::pipeline::DetectOptions::depth_search).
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

/// [`checkpoint_step`] for a table cell: "–" without a checkpoint.
fn steps_of(dir: &Path) -> String {
    checkpoint_step(dir).map_or("–".into(), |s| s.to_string())
}

fn mean(v: &[f32]) -> Option<f32> {
    (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32)
}

fn cell(v: Option<f32>) -> String {
    v.map_or("–".into(), |x| format!("{x:.3}"))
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

/// The page's record of a run section at `path`, parsed; nothing recorded where it is missing
/// or unreadable.
fn read_record<T: Default>(path: &Path, parse: impl Fn(&str) -> T) -> T {
    std::fs::read_to_string(path)
        .map(|t| parse(&t))
        .unwrap_or_default()
}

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

#[cfg(test)]
mod tests {
    use super::generators::GENERATORS_SEED;
    use super::latent::{point, sweep_record, LATENT_RECORD, LATENT_SEED};
    use super::methods::METHODS_SEED;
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
}
