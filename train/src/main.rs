//! `tograsp-data`: `detect` and `demo` (the pipeline on cloud files with the shipped weights), and
//! the dataset commands `frame-check` (which frame each grasp array is in, as a table) and
//! `inspect` (pictures of objects, views, grasps and heatmaps).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::fmt::Write as _;
use std::path::PathBuf;
use tograsp_train::data::DataRoot;
use tograsp_train::frames::{align_file, MIN_PLAUSIBLE};

#[derive(Parser)]
#[command(
    name = "tograsp-data",
    about = "The paper's dataset (frame checks, pictures), grasp detection on cloud files, and the demo"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

// Parsed once per run: `Detect`'s many options need no box.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Cmd {
    /// Measure, for every grasp file and array, which axis rotation puts the grasps on the mesh,
    /// and write the table (Markdown and CSV).
    FrameCheck {
        /// Where to write the Markdown table (a CSV is written beside it).
        #[arg(long, default_value = "docs/frame-check.md")]
        out: PathBuf,
    },
    /// The main job: detect grasps for two tasks on a cloud file (default: the bundled demo mug)
    /// with the shipped weights.
    Demo {
        /// The cloud (PLY, PCD, XYZ, NPY).
        #[arg(long, default_value = "static/demo/mug.pcd")]
        cloud: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
    /// Detect grasps on a cloud file with the shipped weights: writes grasps.json and detect.png.
    Detect {
        /// The cloud (PLY, PCD, XYZ, NPY).
        cloud: PathBuf,
        /// The task.
        #[arg(long, default_value = "grasp")]
        task: tograsp_core::Task,
        /// Coarse candidates.
        #[arg(long, default_value_t = 256)]
        candidates: usize,
        /// Grasps kept.
        #[arg(long, default_value_t = 10)]
        top: usize,
        #[command(flatten)]
        fine: tograsp_train::detect::FineArgs,
        #[command(flatten)]
        depth: tograsp_train::detect::DepthSearchArgs,
        /// Rank by the evaluator's score alone (the paper's Baseline2).
        #[arg(long)]
        coarse_only: bool,
        #[command(flatten)]
        noise: tograsp_train::detect::SensorNoiseArgs,
        #[command(flatten)]
        rolls: tograsp_train::detect::RollsArgs,
        /// While fewer than `--top` grasps pass, propose `--candidates` more, up to this many
        /// rounds in all (1: one round).
        #[arg(long, default_value_t = tograsp_core::pipeline::DRAWS,
              value_parser = clap::builder::RangedU64ValueParser::<usize>::new()
                  .range(1..=tograsp_core::pipeline::MAX_DRAWS as u64))]
        draws: usize,
        #[command(flatten)]
        generator: tograsp_train::detect::GeneratorArgs,
        #[command(flatten)]
        isolate: tograsp_train::detect::IsolateArgs,
        #[command(flatten)]
        approach: tograsp_train::detect::ApproachArgs,
        /// Folder with the weights (`ien-lite.bpk`, `evaluator-lite.bpk` and, optionally,
        /// `affordance-lite.bpk` and `cvae-lite.bpk`); default the shipped ones, built into
        /// this binary.
        #[arg(long)]
        models: Option<PathBuf>,
        /// Length unit of the cloud file's coordinates: m, cm or mm (the grasps come out in
        /// metres either way).
        #[arg(long, default_value = "m")]
        units: tograsp_core::io::units::Units,
        /// Output folder.
        #[arg(long, default_value = "out/detect")]
        out: PathBuf,
    },
    /// Write the bundled demo cloud (the procedural mug's rendered view) to a PCD file.
    MakeDemoCloud {
        /// Where to write it.
        #[arg(long, default_value = "static/demo/mug.pcd")]
        out: PathBuf,
    },
    /// Write the bundled demo scene (the demo mug on a table top with a box beside it, every
    /// ray's hit from the demo cloud's camera) to a PCD file: detect on it with `--isolate`.
    MakeDemoScene {
        /// Where to write it.
        #[arg(long, default_value = "static/demo/mug-on-table.pcd")]
        out: PathBuf,
    },
    /// Draw objects with a partial view, their grasps by task and each task's heatmap.
    Inspect {
        /// Substrings of grasp-file names to draw (default: one object per category).
        objects: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "out/inspect")]
        out: PathBuf,
        /// Seed of the rendered view.
        #[arg(long, default_value_t = 3)]
        seed: u64,
    },
}

fn bar(n: usize, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(n as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} {elapsed_precise} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb.set_prefix(what.to_string());
    pb
}

fn frame_check(out: PathBuf) -> Result<()> {
    let root = DataRoot::discover()?;
    let files = root.grasp_files()?;
    let pb = bar(files.len(), "frame-check");
    let mut md = String::from(
        "# Frame check: which frame each grasp array lives in\n\n\
Generated by `cargo run --release -p tograsp-train --bin tograsp-data -- frame-check`.\n\
For each array, the axis rotation of the mesh frame (images of x, y, z) that makes the most grasps\n\
plausible (surface between the pads, none inside the hand), and the share of up to 200 grasps that are\n\
plausible under it and as stored. `transforms` = `grasps/transforms` filtered to FleX successes.\n\n",
    );
    let mut csv =
        String::from("object,file,array,grasps,rotation,plausible_best,plausible_stored,aligned\n");
    let mut table = String::from("| object | array | grasps | rotation | plausible | as stored |\n|---|---|---:|---|---:|---:|\n");
    let mut left_out = Vec::new();
    let (mut arrays, mut good_arrays, mut good_sum, mut rotated) = (0usize, 0usize, 0f32, 0usize);
    for path in &files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        pb.set_message(name.clone());
        let obj = match align_file(&root, path) {
            Ok(o) => o,
            Err(e) => {
                left_out.push(format!("{name}: {e}"));
                pb.inc(1);
                continue;
            }
        };
        for c in &obj.checks {
            if c.grasps == 0 {
                continue;
            }
            arrays += 1;
            if !c.best.is_identity() {
                rotated += 1;
            }
            if c.good && c.task.is_some() {
                good_arrays += 1;
                good_sum += c.plausible_best;
            }
            let short = c.array.trim_start_matches("grasps/");
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{:.3},{:.3},{}",
                obj.file.id.short(),
                name,
                short,
                c.grasps,
                c.best.label(),
                c.plausible_best,
                c.plausible_stored,
                c.aligned()
            );
            let _ = writeln!(
                table,
                "| {} | {} | {} | {} | {:.0}% | {:.0}% |",
                obj.file.id.short(),
                short,
                c.grasps,
                c.best.label(),
                100.0 * c.plausible_best,
                100.0 * c.plausible_stored
            );
        }
        left_out.extend(obj.left_out());
        pb.inc(1);
    }
    pb.finish();
    let _ = writeln!(
        md,
        "Summary: {} files, {arrays} non-empty arrays, {rotated} needed a rotation; mean plausible share over \
good task arrays {:.1}%; arrays below {:.0}% are left out of training and evaluation.\n",
        files.len(),
        100.0 * good_sum / good_arrays.max(1) as f32,
        100.0 * MIN_PLAUSIBLE
    );
    md += "## Left out\n\n";
    if left_out.is_empty() {
        md += "None.\n";
    }
    for l in &left_out {
        let _ = writeln!(md, "- {l}");
    }
    md += "\n## All arrays\n\n";
    md += &table;
    if let Some(d) = out.parent() {
        std::fs::create_dir_all(d)?;
    }
    std::fs::write(&out, &md).with_context(|| format!("writing {}", out.display()))?;
    let csv_path = out.with_extension("csv");
    std::fs::write(&csv_path, csv)?;
    println!(
        "{}",
        md.lines().find(|l| l.starts_with("Summary")).unwrap_or("")
    );
    println!("left out: {}", left_out.len());
    for l in &left_out {
        println!("  {l}");
    }
    println!("wrote {} and {}", out.display(), csv_path.display());
    Ok(())
}

fn inspect(objects: Vec<String>, out: PathBuf, seed: u64) -> Result<()> {
    let root = DataRoot::discover()?;
    let files = root.grasp_files()?;
    let chosen: Vec<PathBuf> = if objects.is_empty() {
        let mut seen = Vec::new();
        files
            .into_iter()
            .filter(|p| {
                let cat = tograsp_train::data::ObjectId::from_path(p).map(|i| i.category);
                let new = cat.is_some() && !seen.contains(&cat);
                seen.push(cat);
                new
            })
            .collect()
    } else {
        files
            .into_iter()
            .filter(|p| {
                objects
                    .iter()
                    .any(|o| p.to_string_lossy().contains(o.as_str()))
            })
            .collect()
    };
    anyhow::ensure!(!chosen.is_empty(), "no grasp file matches {objects:?}");
    let pb = bar(chosen.len(), "inspect");
    for path in &chosen {
        let obj = align_file(&root, path)?;
        let png = tograsp_train::inspect::inspect_object(&obj, &out, seed)?;
        println!("wrote {}", png.display());
        pb.inc(1);
    }
    pb.finish();
    Ok(())
}

fn print_detect(cloud: &std::path::Path, r: &tograsp_train::detect::DetectReport) {
    println!("cloud: {} ({} points)", cloud.display(), r.read);
    if let Some(hint) = &r.units_hint {
        let flags: Vec<String> = hint
            .fitting
            .iter()
            .map(|u| format!("--units {u}"))
            .collect();
        let fix = if flags.is_empty() {
            String::new()
        } else {
            format!(" If so, pass {}", flags.join(" or "))
        };
        println!("warning: {hint}{fix}");
    }
    if let Some(small) = &r.too_small {
        println!("warning: {small} If so, leave out --units");
    }
    if let Some(iso) = &r.isolation {
        println!("isolated the object in {:.0} ms: {}", iso.ms, iso.text);
    }
    if let Some(strays) = &r.strays {
        println!("{} (--keep-strays keeps them)", strays.text);
    }
    let d = &r.detection;
    let t = d.timings;
    println!(
        "pipeline: {:.2} s for {} ranked grasps (FPS {:.0} ms, IEN {:.0}, evaluator {:.0}, affordance {:.0}, ranking {:.0})",
        r.seconds,
        d.grasps.len(),
        t.fps_ms,
        t.ien_ms,
        t.evaluator_ms,
        t.affordance_ms,
        t.ranking_ms
    );
    let c = d.candidates;
    // The checks' own words, then what the evaluator and the threshold made of the rest.
    let checks = tograsp_core::pipeline::CandidateCounts {
        below_threshold: 0,
        ..c
    };
    println!(
        "geometric checks: of {checks}; {} left for the evaluator{}",
        c.kept(),
        match c.below_threshold {
            0 => String::new(),
            n => format!(", {n} of them scored below the fine ranking's S_C threshold"),
        }
    );
    println!(
        "ranking: {}",
        match d.parts.first().map(|p| p.visual) {
            Some(Some(_)) => "S_F = α₁·S_C + α₂·S_V (evaluator and affordance heatmap)",
            Some(None) => "S_C (evaluator only; no affordance network loaded or --coarse-only)",
            None => "nothing ranked: no candidate passed the checks and the S_C threshold",
        }
    );
    if let Some(p) = &r.presence {
        let each: Vec<String> = tograsp_core::Task::ALL
            .iter()
            .map(|t| format!("{t} {:.2}", p.values[t.index()]))
            .collect();
        println!("affordance presence: {}", each.join(" · "));
        if let Some(text) = &p.text {
            println!("warning: {text}");
        }
    }
    for (i, (g, p)) in d.grasps.iter().zip(&d.parts).take(5).enumerate() {
        let t = g.pose.translation.vector;
        let v = p.visual.map_or(String::new(), |v| {
            format!(" (S_C {:.3}, S_V {v:.3})", p.coarse)
        });
        println!(
            "  #{i}: score {:.3}{v}, width {:.3} m, at ({:.3}, {:.3}, {:.3}) m",
            g.score, g.width, t.x, t.y, t.z
        );
    }
    println!("grasps: {}", r.json.display());
    println!("picture: {}", r.picture.display());
}

fn main() -> Result<()> {
    // Before anything allocates: huge pages for burn's large tensors (`hugepages`).
    tograsp_core::hugepages::reexec_with_huge_pages();
    match Cli::parse().cmd {
        Cmd::FrameCheck { out } => frame_check(out),
        Cmd::Inspect { objects, out, seed } => inspect(objects, out, seed),
        Cmd::Demo { cloud, out } => {
            let device = burn::tensor::Device::flex();
            let (m, weights) = tograsp_train::detect::load_models_or_shipped(None, &device)?;
            for task in [tograsp_core::Task::Grasp, tograsp_core::Task::Pour] {
                let opts = tograsp_core::pipeline::DetectOptions {
                    task,
                    ..Default::default()
                };
                let r = tograsp_train::detect::run_detect(
                    &cloud,
                    tograsp_core::io::units::Units::Metres,
                    &opts,
                    (None, false),
                    &m,
                    &out.join(task.name()),
                )?;
                println!("\n== task {task} (lite weights: {weights})");
                print_detect(&cloud, &r);
            }
            Ok(())
        }
        Cmd::Detect {
            cloud,
            task,
            candidates,
            top,
            fine,
            depth,
            coarse_only,
            noise,
            rolls,
            draws,
            generator,
            isolate,
            approach,
            models,
            units,
            out,
        } => {
            let device = burn::tensor::Device::flex();
            let (mut m, weights) =
                tograsp_train::detect::load_models_or_shipped(models.as_deref(), &device)?;
            println!("lite weights: {weights}");
            m.config.affordance = noise.apply(m.config.affordance);
            let opts = tograsp_core::pipeline::DetectOptions {
                task,
                generator: generator.generator,
                candidates,
                top_k: top,
                seed: 0,
                fine: if coarse_only {
                    None
                } else {
                    Some(fine.ranking()?)
                },
                rolls: rolls.get(),
                depth_search: depth.get()?,
                draws,
                approach: approach.get()?,
            };
            let r = tograsp_train::detect::run_detect(
                &cloud,
                units,
                &opts,
                (isolate.get()?.as_ref(), isolate.keep_strays),
                &m,
                &out,
            )?;
            print_detect(&cloud, &r);
            Ok(())
        }
        Cmd::MakeDemoCloud { out } => write_new(&out, &tograsp_train::demo::demo_cloud()?),
        Cmd::MakeDemoScene { out } => write_new(&out, &tograsp_train::demo::demo_scene()?),
    }
}

/// Write `bytes` to `out`, its folder made first, and say so.
fn write_new(out: &std::path::Path, bytes: &[u8]) -> Result<()> {
    if let Some(d) = out.parent() {
        std::fs::create_dir_all(d)?;
    }
    std::fs::write(out, bytes)?;
    println!("wrote {}", out.display());
    Ok(())
}
