//! Training the implicit estimation network on views rendered on the fly, with the IMLE
//! control-point loss; CSV log, PNG loss curve, checkpoints and resume; ESM evaluation.

use crate::draw::Canvas;
use crate::render::ViewConfig;
use crate::samples::SampleSource;
use anyhow::{Context, Result};
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Isometry3, Translation3, Vector3};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Task};
use tograsp_core::metrics::{esm, EsmConfig};
use tograsp_core::nets::geometry::{control_points, imle_loss};
use tograsp_core::nets::ien::{sample_latents, Ien, IenConfig};
use tograsp_core::preprocess::{farthest_point_sampling, Normalization};
use tograsp_core::rng::SplitMix64;

/// How a run trains.
#[derive(Debug, Clone)]
pub struct TrainConfig {
    /// Network sizes.
    pub net: IenConfig,
    /// Optimiser steps to reach (a resumed run continues to this count).
    pub steps: usize,
    /// Clouds per step.
    pub batch: usize,
    /// Latent samples per cloud.
    pub samples: usize,
    /// Ground-truth grasps per cloud.
    pub truths: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Seed of the whole run.
    pub seed: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Run folder (log, curve, checkpoint).
    pub out: PathBuf,
}

/// One training cloud: centred points and centred ground-truth control points.
pub struct Batch {
    /// Task of every cloud in the batch.
    pub task: Task,
    /// Centred clouds, `net.points` each.
    pub clouds: Vec<Vec<[f32; 3]>>,
    /// `B · G · 7 · 3` control-point coordinates.
    pub truth: Vec<f32>,
}

/// Centre a sample's view and its grasps, subsample to `points`.
pub fn centred(
    view: &[[f32; 3]],
    grasps: &[Isometry3<f32>],
    points: usize,
) -> (Vec<[f32; 3]>, Vec<Isometry3<f32>>, Normalization) {
    let idx = farthest_point_sampling(view, points, 0);
    let pts: Vec<[f32; 3]> = idx.iter().map(|&i| view[i]).collect();
    let norm = Normalization::centre_only(&pts);
    let shift = Isometry3::from_parts(
        Translation3::from(-Vector3::from(norm.centre)),
        Default::default(),
    );
    (
        norm.apply_all(&pts),
        grasps.iter().map(|g| shift * g).collect(),
        norm,
    )
}

/// Draw a batch: a task, then `batch` objects that have it, each with a fresh view.
pub fn make_batch(sources: &[SampleSource], cfg: &TrainConfig, step: usize) -> Result<Batch> {
    let mut rng = SplitMix64::new(cfg.seed ^ (step as u64).wrapping_mul(0x2545_f491_4f6c_dd1d));
    let tasks: Vec<Task> = Task::ALL
        .into_iter()
        .filter(|t| sources.iter().any(|s| s.object.tasks().contains(t)))
        .collect();
    anyhow::ensure!(!tasks.is_empty(), "no training object has grasps");
    let task = tasks[rng.below(tasks.len())];
    let with: Vec<&SampleSource> = sources
        .iter()
        .filter(|s| s.object.tasks().contains(&task))
        .collect();
    let view_cfg = ViewConfig::default();
    let mut clouds = Vec::with_capacity(cfg.batch);
    let mut truth = Vec::with_capacity(cfg.batch * cfg.truths * 21);
    for _ in 0..cfg.batch {
        let src = with[rng.below(with.len())];
        let sample = src.sample(&view_cfg, rng.next_u64())?;
        let good = sample
            .grasps
            .iter()
            .find(|g| g.task == task)
            .map(|g| g.good.clone())
            .unwrap_or_default();
        let (pts, grasps, _) = centred(&sample.view.points, &good, cfg.net.points);
        for _ in 0..cfg.truths {
            let g = &grasps[rng.below(grasps.len())];
            truth.extend(transform_points(g, &CONTROL_POINTS).iter().flatten());
        }
        clouds.push(pts);
    }
    Ok(Batch {
        task,
        clouds,
        truth,
    })
}

fn checkpoint_path(out: &Path) -> PathBuf {
    out.join("ien.bpk")
}

fn optimizer_path(out: &Path) -> PathBuf {
    out.join("adam.bpk")
}

fn state_path(out: &Path) -> PathBuf {
    out.join("state.json")
}

/// Train (or resume) a run; returns the trained network.
pub fn train(sources: &[SampleSource], cfg: &TrainConfig, device: &Device) -> Result<Ien> {
    std::fs::create_dir_all(&cfg.out)?;
    let mut net = Ien::new(&cfg.net, device);
    let mut start = 0usize;
    if let (Ok(rec), Ok(state)) = (
        ModuleRecord::load(checkpoint_path(&cfg.out)),
        std::fs::read_to_string(state_path(&cfg.out)),
    ) {
        net = net
            .try_load_record(rec)
            .map_err(|e| anyhow::anyhow!("checkpoint does not fit this config: {e}"))?;
        let v: serde_json::Value = serde_json::from_str(&state)?;
        start = v["step"].as_u64().unwrap_or(0) as usize;
        println!("resuming {} at step {start}", cfg.out.display());
    }
    let mut optim = AdamConfig::new().init();
    if start > 0 {
        if let Ok(o) = optim.clone().load(optimizer_path(&cfg.out)) {
            optim = o;
        }
    }
    let log_path = cfg.out.join("log.csv");
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)?;
    if start == 0 {
        writeln!(log, "step,task,loss,seconds")?;
    }
    let pb = indicatif::ProgressBar::new(cfg.steps as u64);
    pb.set_position(start as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "ien [{bar:30}] {pos}/{len} {elapsed_precise} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let t0 = Instant::now();
    for step in start..cfg.steps {
        let batch = make_batch(sources, cfg, step)?;
        let task = batch.task;
        let z = sample_latents(
            batch.clouds.len() * cfg.samples,
            cfg.net.latent,
            cfg.seed ^ step as u64,
        );
        let (next, value) = train_step(net, &mut optim, cfg, &batch, &z, device);
        net = next;
        writeln!(
            log,
            "{},{},{:.6},{:.1}",
            step + 1,
            task,
            value,
            t0.elapsed().as_secs_f64()
        )?;
        pb.set_message(format!("loss {value:.4} ({task})"));
        pb.inc(1);
        if (step + 1) % cfg.checkpoint_every == 0 || step + 1 == cfg.steps {
            save(&net, &optim, &cfg.out, step + 1)?;
            draw_curve(&log_path, &cfg.out.join("loss.png"))?;
        }
    }
    pb.finish();
    Ok(net)
}

/// One optimiser step on `batch` with latents `z`; returns the updated network and the loss.
pub fn train_step(
    net: Ien,
    optim: &mut ModuleOptimizer,
    cfg: &TrainConfig,
    batch: &Batch,
    z: &[f32],
    device: &Device,
) -> (Ien, f32) {
    let b = batch.clouds.len();
    let pred = net.forward(&cfg.net, &batch.clouds, z, cfg.samples, batch.task, device);
    let cp = control_points(pred.rotation, pred.translation).reshape([b, cfg.samples, 7, 3]);
    let truth = Tensor::<4>::from_data(
        TensorData::new(batch.truth.clone(), [b, cfg.truths, 7, 3]),
        device,
    );
    let loss = imle_loss(cp, truth);
    let value: f32 = loss.clone().into_scalar();
    let grads = GradientsParams::from_grads(loss.backward(), &net);
    (optim.step(cfg.lr, net, grads), value)
}

/// Write the network and optimiser checkpoints, then the step they hold (the state goes last, so
/// a cut run resumes from the last complete checkpoint, Adam moments included).
pub fn save(net: &Ien, optim: &ModuleOptimizer, out: &Path, step: usize) -> Result<()> {
    let tmp = out.join("ien.bpk.tmp");
    net.clone()
        .into_record()
        .save(&tmp)
        .map_err(|e| anyhow::anyhow!("saving checkpoint: {e}"))?;
    std::fs::rename(&tmp, checkpoint_path(out))?;
    let tmp = out.join("adam.bpk.tmp");
    optim
        .save(&tmp)
        .map_err(|e| anyhow::anyhow!("saving optimiser: {e}"))?;
    std::fs::rename(&tmp, optimizer_path(out))?;
    std::fs::write(
        state_path(out),
        serde_json::json!({ "step": step }).to_string(),
    )?;
    Ok(())
}

/// Draw the loss curve of a run's log (raw and a 50-step moving average).
pub fn draw_curve(log: &Path, png: &Path) -> Result<()> {
    let text =
        std::fs::read_to_string(log).with_context(|| format!("reading {}", log.display()))?;
    let loss: Vec<f32> = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(2)?.parse().ok())
        .collect();
    if loss.len() < 2 {
        return Ok(());
    }
    let (w, h) = (720u32, 360u32);
    let mut c = Canvas::new(w, h, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let hi = loss.iter().copied().fold(f32::MIN, f32::max);
    let lo = loss.iter().copied().fold(f32::MAX, f32::min).min(0.0);
    let (x0, y0, x1, y1) = (50.0, 30.0, w as f32 - 10.0, h as f32 - 30.0);
    let pt = |i: usize, v: f32| {
        (
            x0 + (x1 - x0) * i as f32 / (loss.len() - 1) as f32,
            y1 - (y1 - y0) * (v - lo) / (hi - lo).max(1e-9),
        )
    };
    c.polyline(&[(x0, y0), (x0, y1), (x1, y1)], [60, 60, 70], 1.0);
    c.polyline(
        &loss
            .iter()
            .enumerate()
            .map(|(i, &v)| pt(i, v))
            .collect::<Vec<_>>(),
        [170, 190, 230],
        1.0,
    );
    let avg: Vec<(f32, f32)> = (0..loss.len())
        .map(|i| {
            let a = i.saturating_sub(49);
            pt(i, loss[a..=i].iter().sum::<f32>() / (i - a + 1) as f32)
        })
        .collect();
    c.polyline(&avg, [30, 70, 180], 2.0);
    c.text(
        x0,
        8.0,
        &format!(
            "IEN training loss (control-point L1, m): {hi:.3} max, last avg {:.4}",
            avg.last().map_or(0.0, |_| {
                let a = loss.len().saturating_sub(50);
                loss[a..].iter().sum::<f32>() / (loss.len() - a) as f32
            })
        ),
        2.0,
        [30, 30, 40],
    );
    c.text(
        x0,
        h as f32 - 22.0,
        &format!("steps 1..{}", loss.len()),
        2.0,
        [30, 30, 40],
    );
    c.save_png(png)
}

/// ESM of the network's proposals on `sources` (one view each, `views` seeds) per task: the mean
/// ESM over objects and views, with 100 proposals against up to 100 ground truths.
pub fn evaluate_esm(
    net: &Ien,
    cfg: &IenConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    device: &Device,
) -> Result<Vec<(Task, f32, usize)>> {
    let view_cfg = ViewConfig::default();
    let mut rows = Vec::new();
    for task in Task::ALL {
        let (mut sum, mut n) = (0.0f32, 0usize);
        for (k, src) in sources
            .iter()
            .enumerate()
            .filter(|(_, s)| s.object.tasks().contains(&task))
        {
            for v in 0..views {
                let s = src.sample(&view_cfg, seed ^ ((k * 1000 + v) as u64))?;
                let good = s
                    .grasps
                    .iter()
                    .find(|g| g.task == task)
                    .map(|g| g.good.clone())
                    .unwrap_or_default();
                let (pts, grasps, _) = centred(&s.view.points, &good, cfg.points);
                let pred = net.propose(cfg, &[pts], 100, task, seed ^ v as u64, device);
                if let Some(e) = esm(&pred[0], &grasps, &EsmConfig::default()) {
                    sum += e;
                    n += 1;
                }
            }
        }
        if n > 0 {
            rows.push((task, sum / n as f32, n));
        }
    }
    Ok(rows)
}
