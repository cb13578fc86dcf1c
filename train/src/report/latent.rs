//! The latent-length sweep's section: each `ien-latent-<L>-s<seed>` run's ESM and coverage on
//! the test split, the lengths' means and seed-by-seed comparison, and their plot.

use super::{mean, read_record, recorded_note, steps_of, ReportConfig};
use crate::ablation::Measure;
use crate::draw::Canvas;
use crate::ien_train::{evaluate_esm, Generator};
use crate::render::ViewConfig;
use crate::run::load_module;
use crate::samples::SampleSource;
use anyhow::Result;
use burn::tensor::Device;
use std::fmt::Write as _;
use std::path::Path;
use tograsp_core::nets::ien::{Ien, IenConfig};

/// The heading of the latent sweep's section of the page.
pub const LATENT_HEADING: &str = "## Latent length (IEN lite, equal steps, test split ESM)";

/// The latent lengths the sweep trains (`tools/train-report-runs.sh`).
const LATENT_LENGTHS: [usize; 4] = [1, 2, 4, 8];

/// One run of the latent sweep, measured on the test split.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SweepPoint {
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
pub(super) fn latent_section(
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
pub(super) const LATENT_SEED: u64 = 7;

/// The page's record of the latent sweep's runs, beside `results.md`.
pub(super) const LATENT_RECORD: &str = "results-latent.csv";

/// The first line of [`LATENT_RECORD`].
const LATENT_RECORD_HEADER: &str = "latent,train_seed,steps,views,seed,esm,coverage";

/// The latent sweep's runs, measured with `m`, as the page's record.
pub(super) fn sweep_record(points: &[SweepPoint], m: Measure) -> String {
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
/// A measured run of the latent sweep.
pub(super) fn point(
    latent: usize,
    train_seed: u64,
    steps: &str,
    esm: f32,
    coverage: f32,
) -> SweepPoint {
    SweepPoint {
        latent,
        train_seed,
        steps: steps.into(),
        esm,
        coverage,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
