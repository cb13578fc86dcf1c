//! `tograsp-train`: training and evaluating the networks on the paper's dataset.
//!
//! `tograsp-train ien --config lite --out runs/ien-lite` trains (and resumes) the implicit
//! estimation network; `tograsp-train eval-ien --out runs/ien-lite` reports ESM per task on the
//! test split and on training objects (new views).

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use tograsp_core::nets::ien::IenConfig;
use tograsp_train::affordance::AffordanceConfig;
use tograsp_train::data::DataRoot;
use tograsp_train::frames::align_file;
use tograsp_train::ien_train::{evaluate_esm, train, TrainConfig};
use tograsp_train::samples::SampleSource;

#[derive(Parser)]
#[command(
    name = "tograsp-train",
    about = "Train and evaluate tograsp's networks"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum Size {
    /// Sized for a 2-core CPU.
    Lite,
    /// The paper's sizes.
    Paper,
}

impl Size {
    fn config(self) -> IenConfig {
        match self {
            Size::Lite => IenConfig::lite(),
            Size::Paper => IenConfig::paper(),
        }
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Train the implicit estimation network (resumes from the run folder's checkpoint).
    Ien {
        /// Network sizes.
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Total optimiser steps.
        #[arg(long, default_value_t = 3000)]
        steps: usize,
        /// Clouds per step.
        #[arg(long, default_value_t = 8)]
        batch: usize,
        /// Latent samples per cloud.
        #[arg(long, default_value_t = 32)]
        samples: usize,
        /// Ground-truth grasps per cloud.
        #[arg(long, default_value_t = 32)]
        truths: usize,
        /// Learning rate.
        #[arg(long, default_value_t = 1e-3)]
        lr: f64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/ien-lite")]
        out: PathBuf,
        /// Only these categories (default: all).
        #[arg(long, value_delimiter = ',')]
        categories: Vec<String>,
    },
    /// ESM of a trained IEN on the test split and on training objects' new views.
    EvalIen {
        /// Network sizes (must match the run).
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Run folder.
        #[arg(long, default_value = "runs/ien-lite")]
        out: PathBuf,
        /// Views per object.
        #[arg(long, default_value_t = 2)]
        views: usize,
    },
}

fn load(names: &[String], categories: &[String]) -> Result<Vec<SampleSource>> {
    let root = DataRoot::discover()?;
    let dir = root.grasps_dir().join("grasps");
    let pb = indicatif::ProgressBar::new(names.len() as u64);
    let mut out = Vec::new();
    for n in names {
        pb.inc(1);
        if !categories.is_empty() && !categories.iter().any(|c| n.starts_with(&format!("{c}_"))) {
            continue;
        }
        let obj = align_file(&root, &dir.join(n))?;
        out.push(SampleSource::new(obj, &AffordanceConfig::default())?);
    }
    pb.finish_and_clear();
    Ok(out)
}

fn main() -> Result<()> {
    let device = burn::tensor::Device::flex();
    match Cli::parse().cmd {
        Cmd::Ien {
            config,
            steps,
            batch,
            samples,
            truths,
            lr,
            seed,
            out,
            categories,
        } => {
            let split = DataRoot::discover()?.split()?;
            let sources = load(&split.train, &categories)?;
            println!("training on {} objects", sources.len());
            let cfg = TrainConfig {
                net: config.config(),
                steps,
                batch,
                samples,
                truths,
                lr,
                seed,
                checkpoint_every: 50,
                out,
            };
            train(&sources, &cfg, &device.autodiff())?;
            Ok(())
        }
        Cmd::EvalIen { config, out, views } => {
            let cfg = config.config();
            let rec = burn::store::ModuleRecord::load(out.join("ien.bpk"))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let net = tograsp_core::nets::ien::Ien::new(&cfg, &device);
            let net = burn::module::Module::try_load_record(net, rec)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let split = DataRoot::discover()?.split()?;
            for (label, names) in [
                ("test (held-out + novel)", split.test.clone()),
                ("train objects, new views", split.train.clone()),
            ] {
                let sources = load(&names, &[])?;
                println!("{label}: {} objects", sources.len());
                for (task, e, n) in evaluate_esm(&net, &cfg, &sources, views, 7, &device)? {
                    println!("  {task:>8}: ESM {e:.4} over {n} views");
                }
            }
            Ok(())
        }
    }
}
