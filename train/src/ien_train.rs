//! Training the implicit estimation network on views rendered on the fly, with the IMLE
//! control-point loss; CSV log, PNG loss curve, checkpoints and resume; ESM evaluation.

use crate::parallel::Devices;
use crate::render::ViewConfig;
use crate::run::Run;
use crate::samples::SampleSource;
use crate::schedule::LearningRate;
use anyhow::Result;
use burn::optim::ModuleOptimizer;
use burn::tensor::{Device, Tensor, TensorData};
use nalgebra::{Isometry3, Translation3, Vector3};
use std::ops::Range;
use std::path::PathBuf;
use tograsp_core::grasp::{panda::CONTROL_POINTS, transform_points, Task};
use tograsp_core::metrics::{esm_and_coverage, EsmConfig};
use tograsp_core::nets::block_on;
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::nets::geometry::{control_points, imle_loss, pooled_imle_loss, precision_loss};
use tograsp_core::nets::ien::{Ien, IenConfig};
use tograsp_core::nets::latent_ranker::{LatentRanker, Rankable};
use tograsp_core::pipeline::{fit, held, CandidateCounts, Fit, MIN_HELD_POINTS};
use tograsp_core::preprocess::roll::propose_rolled;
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
    /// Latent samples per cloud, one pool that every ground truth draws its nearest from (with
    /// `pool` at 0).
    pub samples: usize,
    /// Ground-truth grasps per cloud.
    pub truths: usize,
    /// Latent samples drawn for each ground truth on its own ([`pooled_imle_loss`]; `samples`
    /// is then ignored); 0: one pool of `samples` shared by the cloud's ground truths, the
    /// paper's IMLE.
    pub pool: usize,
    /// Adam learning rate.
    pub lr: LearningRate,
    /// Weight of the precision term ([`precision_loss`]: each sample pulled to its nearest
    /// ground truth) beside the IMLE loss; 0: IMLE alone, as the paper trains.
    pub precision: f32,
    /// Train against the ground truths the view can support only: those holding at least
    /// [`MIN_HELD_POINTS`] of the view's points between the pads (a view with none keeps them
    /// all). `false`: every grasp of the mesh, seen or not, as the paper trains.
    pub visible_truths: bool,
    /// How the training views are rendered: [`ViewConfig::default`] is the paper's protocol with
    /// a jitter σ per view; [`ViewConfig::camera_roll`] rolls each camera by a random angle.
    pub view: ViewConfig,
    /// Seed of the whole run.
    pub seed: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Run folder (log, curve, checkpoint).
    pub out: PathBuf,
    /// Weights to start from when the run folder has no checkpoint yet (fine-tuning);
    /// `None`: fresh weights.
    pub init: Option<PathBuf>,
}

impl TrainConfig {
    /// A run of `net` into `out` with the `ien` command's defaults: 3,000 steps of 8 clouds ×
    /// 32 latent samples against 32 ground truths, Adam at 1e-3, IMLE alone on every grasp of the
    /// mesh (one shared pool), the paper's views, seed 1, a checkpoint every 50 steps, fresh
    /// weights.
    pub fn new(net: IenConfig, out: PathBuf) -> Self {
        Self {
            net,
            steps: 3000,
            batch: 8,
            samples: 32,
            truths: 32,
            pool: 0,
            lr: LearningRate::constant(1e-3),
            precision: 0.0,
            visible_truths: false,
            view: ViewConfig::default(),
            seed: 1,
            checkpoint_every: 50,
            out,
            init: None,
        }
    }

    /// Latent samples drawn per cloud at each step: `truths · pool` with pools, else `samples`.
    pub fn latents_per_cloud(&self) -> usize {
        if self.pool > 0 {
            self.truths * self.pool
        } else {
            self.samples
        }
    }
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

impl Batch {
    /// The ground-truth control points of the clouds in `clouds` (`truths` grasps each).
    pub fn truth_of(&self, clouds: Range<usize>, truths: usize) -> &[f32] {
        let per = truths * CONTROL_POINTS.len() * 3;
        &self.truth[clouds.start * per..clouds.end * per]
    }
}

/// Centre a sample's view and its grasps, subsample to `points`.
pub fn centred(
    view: &[[f32; 3]],
    grasps: &[Isometry3<f32>],
    points: usize,
) -> (Vec<[f32; 3]>, Vec<Isometry3<f32>>, Normalization) {
    centred_at(view, &farthest_point_sampling(view, points, 0), grasps)
}

/// Centre the points `idx` of a view, and its grasps with them.
pub fn centred_at(
    view: &[[f32; 3]],
    idx: &[usize],
    grasps: &[Isometry3<f32>],
) -> (Vec<[f32; 3]>, Vec<Isometry3<f32>>, Normalization) {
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

/// The grasps of `grasps` that the view `pts` (same frame) can support: those holding at least
/// [`MIN_HELD_POINTS`] of its points between the pads. A grasp on the side the camera does not
/// see holds none. When no grasp qualifies, all of them are returned, so a view always has
/// ground truths.
pub fn supported_truths(pts: &[[f32; 3]], grasps: Vec<Isometry3<f32>>) -> Vec<Isometry3<f32>> {
    let seen: Vec<Isometry3<f32>> = grasps
        .iter()
        .filter(|g| holds_seen(pts, g))
        .copied()
        .collect();
    if seen.is_empty() {
        grasps
    } else {
        seen
    }
}

/// Whether `grasp` holds at least [`MIN_HELD_POINTS`] of `pts` between its pads.
fn holds_seen(pts: &[[f32; 3]], grasp: &Isometry3<f32>) -> bool {
    held(pts, grasp).0 >= MIN_HELD_POINTS
}

/// What the ranking's geometric checks ([`fit`]) make of a set of grasps on a view, as shares of
/// the set (0 for no grasps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitShares {
    /// Holding fewer than [`MIN_HELD_POINTS`] of the view's points between the pads.
    pub empty: f32,
    /// Holding some, with more than `MAX_COLLISION_POINTS` inside the hand or fingers.
    pub colliding: f32,
}

/// [`FitShares`] of `grasps` on the view `pts` (same frame).
pub fn fit_shares(pts: &[[f32; 3]], grasps: &[Isometry3<f32>]) -> FitShares {
    let fits: Vec<Fit> = grasps.iter().map(|g| fit(pts, g)).collect();
    let c = CandidateCounts::of(&fits);
    let share = |n: usize| n as f32 / c.proposed.max(1) as f32;
    FitShares {
        empty: share(c.empty),
        colliding: share(c.colliding),
    }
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
    let mut clouds = Vec::with_capacity(cfg.batch);
    let mut truth = Vec::with_capacity(cfg.batch * cfg.truths * 21);
    for _ in 0..cfg.batch {
        let src = with[rng.below(with.len())];
        let sample = src.sample(&cfg.view, rng.next_u64())?;
        let good = sample
            .grasps
            .iter()
            .find(|g| g.task == task)
            .map(|g| g.good.clone())
            .unwrap_or_default();
        let (pts, mut grasps, _) = centred(&sample.view.points, &good, cfg.net.points);
        if cfg.visible_truths {
            grasps = supported_truths(&pts, grasps);
        }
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

/// Train (or resume) a run in `cfg.out` on `devices` (the batch's clouds shared out among them);
/// returns the trained network.
pub fn train(sources: &[SampleSource], cfg: &TrainConfig, devices: &Devices) -> Result<Ien> {
    anyhow::ensure!(
        cfg.batch > 0 && cfg.latents_per_cloud() > 0 && cfg.truths > 0,
        "--batch, --samples (or --pool) and --truths must be at least 1"
    );
    let run = Run::open(
        &cfg.out,
        "ien",
        Ien::new(&cfg.net, devices.main_seeded(cfg.seed)),
        cfg.steps,
        cfg.init.as_deref(),
    )?;
    let make = |step| make_batch(sources, cfg, step);
    run.train(
        cfg.steps,
        cfg.checkpoint_every,
        &make,
        |net, optim, step, batch| {
            let z = cfg.net.draw_latents(
                batch.clouds.len() * cfg.latents_per_cloud(),
                cfg.seed ^ step as u64,
            );
            let lr = cfg.lr.at(step, cfg.steps);
            let (net, value) = train_step(net, optim, cfg, lr, &batch, &z, devices);
            (net, batch.task.name(), value)
        },
    )
}

/// One optimiser step at rate `lr` on `batch` with latents `z` (`samples · latent` per cloud),
/// its clouds shared out among `devices`; returns the updated network and the loss.
pub fn train_step(
    net: Ien,
    optim: &mut ModuleOptimizer,
    cfg: &TrainConfig,
    lr: f64,
    batch: &Batch,
    z: &[f32],
    devices: &Devices,
) -> (Ien, f32) {
    let per_z = cfg.latents_per_cloud() * cfg.net.latent;
    devices.step(net, optim, lr, batch.clouds.len(), |net, r, device| {
        imle_batch_loss(
            net,
            cfg,
            batch.task,
            &batch.clouds[r.clone()],
            batch.truth_of(r.clone(), cfg.truths),
            &z[r.start * per_z..r.end * per_z],
            device,
        )
    })
}

/// The IMLE control-point loss of `clouds` (mean over clouds and their ground truths; with
/// `cfg.pool`, each ground truth against its own samples), plus `cfg.precision` times the
/// precision term.
fn imle_batch_loss(
    net: &Ien,
    cfg: &TrainConfig,
    task: Task,
    clouds: &[Vec<[f32; 3]>],
    truth: &[f32],
    z: &[f32],
    device: &Device,
) -> Tensor<1> {
    let b = clouds.len();
    let m = cfg.latents_per_cloud();
    let pred = net.forward(&cfg.net, clouds, z, m, task, device);
    let cp = control_points(pred.rotation, pred.translation).reshape([b, m, 7, 3]);
    let truth = truth_tensor(truth, b, cfg.truths, device);
    let recall = if cfg.pool > 0 {
        pooled_imle_loss(cp.clone(), truth.clone(), cfg.pool)
    } else {
        imle_loss(cp.clone(), truth.clone())
    };
    if cfg.precision > 0.0 {
        recall + precision_loss(cp, truth).mul_scalar(cfg.precision)
    } else {
        recall
    }
}

/// Ground-truth control points (`clouds · truths · 7 · 3` values, [`Batch::truth_of`]) as a
/// `[clouds, truths, 7, 3]` tensor.
pub fn truth_tensor(truth: &[f32], clouds: usize, truths: usize, device: &Device) -> Tensor<4> {
    Tensor::<4>::from_data(
        TensorData::new(truth.to_vec(), [clouds, truths, CONTROL_POINTS.len(), 3]),
        device,
    )
}

/// ESM of one (category, task) cell.
#[derive(Debug, Clone)]
pub struct EsmRow {
    /// Object category.
    pub category: tograsp_core::Category,
    /// Task.
    pub task: Task,
    /// Mean ESM over the views.
    pub esm: f32,
    /// Mean coverage over the views ([`tograsp_core::metrics::coverage`]: each ground truth's
    /// distance to its nearest proposal).
    pub coverage: f32,
    /// Mean share of the proposals that close on nothing the view shows (fewer than
    /// [`MIN_HELD_POINTS`] of its points between the pads, the grasps `pipeline::rank` drops as
    /// empty): proposals on the object's unseen side, or off it.
    pub empty: f32,
    /// Mean share of the proposals that hold points and collide with the view (the grasps
    /// `pipeline::rank` drops as colliding).
    pub colliding: f32,
    /// Views measured.
    pub views: usize,
}

/// A generator of coarse grasps, as [`evaluate_esm`] measures it.
#[derive(Clone, Copy)]
pub enum Generator<'a> {
    /// The implicit estimation network.
    Ien(&'a Ien, &'a IenConfig),
    /// Baseline1's conditional VAE.
    Vae(&'a Cvae, &'a CvaeConfig),
    /// The IEN with its latent ranker: `oversample` times the latents drawn, the ones ranked
    /// nearest kept ([`LatentRanker::propose`]).
    RankedIen {
        /// The IEN.
        ien: &'a Ien,
        /// Its config.
        cfg: Rankable<'a>,
        /// The ranker trained on it.
        ranker: &'a LatentRanker,
        /// Latents drawn per proposal kept.
        oversample: usize,
    },
}

impl Generator<'_> {
    /// Points per input cloud.
    pub fn points(&self) -> usize {
        match self {
            Generator::Ien(_, c) => c.points,
            Generator::RankedIen { cfg, .. } => cfg.config().points,
            Generator::Vae(_, c) => c.ien.points,
        }
    }

    /// `samples` proposals (centred frame) for one centred `cloud`, pooled over `rolls` copies
    /// of it turned about the camera's axis ([`propose_rolled`]; 1: the cloud as it is).
    pub fn propose(
        &self,
        cloud: &[[f32; 3]],
        samples: usize,
        task: Task,
        seed: u64,
        rolls: usize,
        device: &Device,
    ) -> Vec<Isometry3<f32>> {
        block_on(propose_rolled(cloud, samples, rolls, |c, n| async move {
            let clouds = [c];
            let mut out = match self {
                Generator::Ien(net, cfg) => net.propose(cfg, &clouds, n, task, seed, device).await,
                Generator::Vae(net, cfg) => net.propose(cfg, &clouds, n, task, seed, device).await,
                Generator::RankedIen {
                    ien,
                    cfg,
                    ranker,
                    oversample,
                } => {
                    ranker
                        .propose(ien, *cfg, &clouds, n, *oversample, task, seed, device)
                        .await
                }
            };
            out.pop().unwrap_or_default()
        }))
    }
}

/// ESM of `generator`'s proposals on `sources`, `views` views per object (rendered with
/// `view_cfg`), per (category, task): 100 proposals against up to 100 ground-truth grasps of that
/// task on that view. `rolls` is the test-time roll ([`Generator::propose`]; 1: none).
pub fn evaluate_esm(
    generator: Generator,
    rolls: usize,
    view_cfg: &ViewConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    device: &Device,
) -> Result<Vec<EsmRow>> {
    evaluate_esm_with(
        generator.points(),
        view_cfg,
        sources,
        views,
        seed,
        |cloud, task, s| generator.propose(cloud, 100, task, s, rolls, device),
    )
}

/// ESM of any generator: `propose(centred cloud, task, seed)` returns its grasps (centred frame)
/// for one view; per (category, task), the mean over views of ESM against the view's ground truth.
pub fn evaluate_esm_with(
    points: usize,
    view_cfg: &ViewConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    mut propose: impl FnMut(&[[f32; 3]], Task, u64) -> Vec<Isometry3<f32>>,
) -> Result<Vec<EsmRow>> {
    let mut rows: Vec<EsmRow> = Vec::new();
    for (k, src) in sources.iter().enumerate() {
        let category = src.object.file.id.category;
        for v in 0..views {
            let s = src.sample(view_cfg, crate::samples::view_seed(seed, k, v))?;
            for tg in &s.grasps {
                let (pts, grasps, _) = centred(&s.view.points, &tg.good, points);
                let pred = propose(&pts, tg.task, seed ^ v as u64);
                let Some((e, c)) = esm_and_coverage(&pred, &grasps, &EsmConfig::default()) else {
                    continue;
                };
                let shares = fit_shares(&pts, &pred);
                match rows
                    .iter_mut()
                    .find(|r| r.category == category && r.task == tg.task)
                {
                    Some(r) => {
                        r.esm += e;
                        r.coverage += c;
                        r.empty += shares.empty;
                        r.colliding += shares.colliding;
                        r.views += 1;
                    }
                    None => rows.push(EsmRow {
                        category,
                        task: tg.task,
                        esm: e,
                        coverage: c,
                        empty: shares.empty,
                        colliding: shares.colliding,
                        views: 1,
                    }),
                }
            }
        }
    }
    for r in &mut rows {
        r.esm /= r.views as f32;
        r.coverage /= r.views as f32;
        r.empty /= r.views as f32;
        r.colliding /= r.views as f32;
    }
    rows.sort_by_key(|r| (r.category, r.task));
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 cm bar of points where an identity grasp's pads close.
    fn bar() -> Vec<[f32; 3]> {
        (0..41)
            .map(|i| [-0.02 + 0.001 * i as f32, 0.0, 0.09])
            .collect()
    }

    #[test]
    fn supported_truths_keep_the_grasps_that_hold_seen_points() {
        // A grasp on the bar; a second grasp 30 cm off.
        let bar = bar();
        let on = Isometry3::identity();
        let off = Isometry3::translation(0.0, 0.3, 0.0);
        let kept = supported_truths(&bar, vec![on, off, on]);
        assert_eq!(kept, vec![on, on]);
        // Nothing seen under any grasp: all are kept, so the view still has ground truths.
        assert_eq!(supported_truths(&[], vec![on, off]), vec![on, off]);
    }

    #[test]
    fn the_fit_shares_count_the_grasps_that_hold_nothing_and_those_that_collide() {
        let bar = bar();
        let on = Isometry3::identity();
        let off = Isometry3::translation(0.0, 0.3, 0.0);
        // Shifted 4 cm along the closing direction: half the bar between the pads, half in a
        // finger.
        let deep = Isometry3::translation(0.04, 0.0, 0.0);
        let shares = |g: &[Isometry3<f32>]| {
            let s = fit_shares(&bar, g);
            (s.empty, s.colliding)
        };
        assert_eq!(shares(&[on, off, off, on]), (0.5, 0.0));
        assert_eq!(shares(&[on]), (0.0, 0.0));
        assert_eq!(shares(&[on, deep, off, deep]), (0.25, 0.5));
        assert_eq!(shares(&[]), (0.0, 0.0));
        let none = fit_shares(&[], &[on]);
        assert_eq!((none.empty, none.colliding), (1.0, 0.0));
    }
}
