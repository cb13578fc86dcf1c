//! Training the visual affordance network on rendered views and their surface heat (the grasp
//! contacts of each task, [`crate::affordance`]), with the paper's `0.4·CE + 0.6·Dice`; and its
//! evaluation with 3D AffordanceNet's metrics (AP, ROC-AUC, aIOU, MSE). With the principal-axes
//! input, each view's axis signs are flipped at random during training.

use crate::ien_train::centred_at;
use crate::parallel::Devices;
use crate::render::ViewConfig;
use crate::run::Run;
use crate::samples::SampleSource;
use crate::schedule::LearningRate;
use anyhow::Result;
use burn::tensor::{Device, Tensor, TensorData};
use std::path::PathBuf;
use tograsp_core::metrics::{evaluate_heatmaps, roc_auc, HeatmapScores};
use tograsp_core::nets::affordance::{
    masked_affordance_loss, AffordanceNet, AffordanceNetConfig, AffordancePlan, TASKS,
};
use tograsp_core::preprocess::{drop_strays, sample_exactly, Strays};
use tograsp_core::presence::task_presence;
use tograsp_core::rng::SplitMix64;
use tograsp_core::{Category, Task};

/// How the affordance network trains.
#[derive(Debug, Clone)]
pub struct HeatTrainConfig {
    /// Network sizes and streams.
    pub net: AffordanceNetConfig,
    /// Total steps.
    pub steps: usize,
    /// Views per step.
    pub batch: usize,
    /// Learning rate.
    pub lr: LearningRate,
    /// Weight of the cross-entropy term.
    pub w_ce: f32,
    /// Weight of the Dice term.
    pub w_dice: f32,
    /// Seed.
    pub seed: u64,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
    /// Run folder.
    pub out: PathBuf,
    /// Weights to start from when the run folder has no checkpoint yet (fine-tuning, e.g. the
    /// shipped `static/models/affordance-lite.bpk`); `None`: fresh weights.
    pub init: Option<PathBuf>,
    /// Leave out of the loss the tasks a view's file has no grasps of
    /// ([`crate::frames::AlignedObject::unlabelled_tasks`]) instead of training them cold.
    pub mask_unlabelled: bool,
    /// Also leave out these tasks of these categories, which the dataset does not label for the
    /// category at all (a bowl's `pour` and `contain`: the dataset gives bowls only `grasp` and
    /// `wrap`, but a bowl does hold and pour), instead of training them cold.
    pub unlabelled_pairs: Vec<(Category, Task)>,
    /// Stray clumps added to training views ([`StrayAugment`]); `None`: the views as rendered.
    pub stray_clumps: Option<StrayAugment>,
}

/// Stray clumps in training (`affordance --stray-clumps`): each view, with probability `rate`,
/// gets 1 to `most.count` clumps holding 1% to `most.share` of its points together,
/// `most.near`–`most.far` metres off the object. Detection's stray rule then leaves out what it
/// would leave out ([`view_among_strays`] with `drop`), so the network trains on the clouds
/// detection gives it, and learns the clumps that stay in as cold for every task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrayAugment {
    /// The share of views that get clumps.
    pub rate: f32,
    /// The most clumps, and the largest share of a view's points they take.
    pub most: StrayClumps,
}

impl StrayAugment {
    /// The clumps of one view, or `None` for a view left as rendered.
    fn draw(&self, rng: &mut SplitMix64) -> Option<StrayClumps> {
        if self.most.count == 0 || rng.next_f64() >= f64::from(self.rate) {
            return None;
        }
        let share = f64::from(self.most.share);
        Some(StrayClumps {
            count: 1 + rng.below(self.most.count),
            share: rng.uniform(share.min(0.01), share) as f32,
            ..self.most
        })
    }
}

/// A view subsampled to the network's size, centred, with its heat rows (`points × TASKS`).
#[derive(Debug, Clone)]
pub struct HeatView {
    /// Centred points.
    pub cloud: Vec<[f32; 3]>,
    /// Ground-truth heat, row-major `points × TASKS`.
    pub heat: Vec<f32>,
    /// Per task, whether the view's file labels it (see [`HeatTrainConfig::mask_unlabelled`]).
    pub labelled: [bool; TASKS],
    /// The object's category.
    pub category: Category,
}

/// Render one view of `src` for `seed` and subsample it to `points`.
pub fn heat_view(src: &SampleSource, points: usize, seed: u64) -> Result<HeatView> {
    Ok(view_among_strays(src, points, seed, &StrayClumps::NONE, false)?.view)
}

/// A view of [`view_among_strays`]: what the network sees, and which of it is the object.
#[derive(Debug, Clone)]
pub struct ClumpedView {
    /// The view subsampled and centred, clumps' points included (their heat 0 for every task).
    pub view: HeatView,
    /// Whether each of the view's points is the object's (not a clump's).
    pub object: Vec<bool>,
}

/// View `seed` of `src` with `clumps` added (no heat for any task: they are not the object)
/// and, when `drop`, the cloud's strays then left out as detection leaves them out
/// ([`tograsp_core::preprocess::strays`]), subsampled to `points` and centred.
pub fn view_among_strays(
    src: &SampleSource,
    points: usize,
    seed: u64,
    clumps: &StrayClumps,
    drop: bool,
) -> Result<ClumpedView> {
    let s = src.sample(&ViewConfig::default(), seed)?;
    let object = s.view.points.len();
    let mut dense = s.view.points;
    dense.extend(clumps.points(&dense[..object], seed));
    let mut heat = s.heat;
    heat.resize(dense.len() * TASKS, 0.0);
    let among: Vec<usize> = if drop {
        drop_strays(&dense, &Strays::default()).kept
    } else {
        (0..dense.len()).collect()
    };
    let (view, idx) = sampled_view(src, &dense, &heat, &among, points);
    Ok(ClumpedView {
        view,
        object: idx.iter().map(|&i| i < object).collect(),
    })
}

/// `src`'s view `dense` (with its heat rows) subsampled to exactly `points` among the points `among`
/// (indices into `dense`) and centred; with the indices into `dense` it took.
fn sampled_view(
    src: &SampleSource,
    dense: &[[f32; 3]],
    heat: &[f32],
    among: &[usize],
    points: usize,
) -> (HeatView, Vec<usize>) {
    let candidates: Vec<[f32; 3]> = among.iter().map(|&i| dense[i]).collect();
    // Exactly `points`, as detection samples: a view that strays leave with fewer repeats some.
    let idx: Vec<usize> = sample_exactly(&candidates, points)
        .into_iter()
        .map(|j| among[j])
        .collect();
    let (cloud, _, _) = centred_at(dense, &idx, &[]);
    let heat = idx
        .iter()
        .flat_map(|&i| heat[i * TASKS..(i + 1) * TASKS].iter().copied())
        .collect();
    let mut labelled = [true; TASKS];
    for t in src.unlabelled_tasks() {
        labelled[t.index()] = false;
    }
    let view = HeatView {
        cloud,
        heat,
        labelled,
        category: src.object.file.id.category,
    };
    (view, idx)
}

/// Stray clumps added to a view ([`view_among_strays`]): `count` blobs 2 cm across holding
/// `share` of the view's points together, each centred `near`–`far` metres from a random point
/// of the object in a random direction (a depth camera's flying pixels, specks of the background
/// a segmentation left in, as the real knife captures have).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrayClumps {
    /// How many clumps.
    pub count: usize,
    /// Their points together, as a share of the view's.
    pub share: f32,
    /// The least distance of a clump's centre from the object point it is placed off, metres.
    pub near: f32,
    /// The greatest, metres.
    pub far: f32,
}

impl StrayClumps {
    /// No clumps: the views as rendered.
    pub const NONE: Self = Self {
        count: 0,
        share: 0.0,
        near: 0.05,
        far: 0.25,
    };

    /// `count` clumps holding `share` of a view's points, 5–25 cm off the object: most of them
    /// beyond the 40 mm at which detection leaves strays out ([`Strays::min_distance`]).
    pub fn apart(count: usize, share: f32) -> Self {
        Self {
            count,
            share,
            ..Self::NONE
        }
    }

    /// The clumps' points for a view of the object `object`, drawn from `seed`.
    fn points(&self, object: &[[f32; 3]], seed: u64) -> Vec<[f32; 3]> {
        let mut rng = SplitMix64::new(seed ^ 0x0057_a4c1_u64);
        if object.is_empty() || self.count == 0 {
            return Vec::new();
        }
        let each = ((self.share * object.len() as f32) / self.count as f32).ceil() as usize;
        (0..self.count)
            .flat_map(|_| {
                let at = object[rng.below(object.len())];
                let dir = loop {
                    let d = [0; 3].map(|_| rng.uniform(-1.0, 1.0) as f32);
                    let n = d.iter().map(|v| v * v).sum::<f32>().sqrt();
                    if n > 0.1 && n <= 1.0 {
                        break d.map(|v| v / n);
                    }
                };
                let off = rng.uniform(f64::from(self.near), f64::from(self.far)) as f32;
                let centre: [f32; 3] = std::array::from_fn(|k| at[k] + dir[k] * off);
                (0..each)
                    .map(|_| std::array::from_fn(|k| centre[k] + rng.uniform(-0.01, 0.01) as f32))
                    .collect::<Vec<[f32; 3]>>()
            })
            .collect()
    }
}

/// Predicted views with the share of their sampled points that were clumps
/// ([`predict_views_among_strays`]).
pub type ViewsAmongStrays = (Vec<(HeatView, Vec<f32>)>, f32);

/// [`predict_views`]' views with `clumps` added to each rendered view before it is subsampled,
/// and, when `drop`, the cloud's strays left out first as detection leaves them out
/// ([`tograsp_core::preprocess::strays`]). The network sees whatever points are sampled, clumps
/// included; each pair keeps only the object's points (the clumps have no ground truth), so the
/// metrics say how well the object's heat survives them. With each view's share of sampled
/// points that were clumps.
#[allow(clippy::too_many_arguments)]
pub fn predict_views_among_strays(
    net: &AffordanceNet,
    cfg: &AffordanceNetConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    clumps: &StrayClumps,
    drop: bool,
    device: &Device,
) -> Result<ViewsAmongStrays> {
    let mut out = Vec::with_capacity(sources.len() * views);
    let (mut sampled, mut clumped) = (0usize, 0usize);
    for (k, src) in sources.iter().enumerate() {
        for v in 0..views {
            let view_seed = crate::samples::view_seed(seed, k, v);
            let ClumpedView { view, object } =
                view_among_strays(src, cfg.points, view_seed, clumps, drop)?;
            let pred = tograsp_core::nets::block_on(net.heat(
                cfg,
                std::slice::from_ref(&view.cloud),
                device,
            ))
            .remove(0);
            // The object's sampled points alone, in the truth and the prediction.
            let mine: Vec<usize> = (0..object.len()).filter(|&j| object[j]).collect();
            sampled += object.len();
            clumped += object.len() - mine.len();
            let rows = |h: &[f32]| -> Vec<f32> {
                mine.iter()
                    .flat_map(|&j| h[j * TASKS..(j + 1) * TASKS].iter().copied())
                    .collect()
            };
            let pred = rows(&pred);
            let view = HeatView {
                cloud: mine.iter().map(|&j| view.cloud[j]).collect(),
                heat: rows(&view.heat),
                ..view
            };
            out.push((view, pred));
        }
    }
    Ok((out, clumped as f32 / sampled.max(1) as f32))
}

/// Train (or resume) the affordance network in `cfg.out` on `devices` (the step's views shared
/// out among them).
pub fn train_heat(
    sources: &[SampleSource],
    cfg: &HeatTrainConfig,
    devices: &Devices,
) -> Result<AffordanceNet> {
    anyhow::ensure!(!sources.is_empty(), "no training objects");
    anyhow::ensure!(cfg.batch > 0, "--batch must be at least 1");
    let run = Run::open(
        &cfg.out,
        "affordance",
        AffordanceNet::new(&cfg.net, devices.main_seeded(cfg.seed)),
        cfg.steps,
        cfg.init.as_deref(),
    )?;
    let make = |step: usize| {
        let mut rng = SplitMix64::new(cfg.seed ^ (step as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let views = (0..cfg.batch)
            .map(|_| {
                let src = &sources[rng.below(sources.len())];
                let seed = rng.next_u64();
                match cfg.stray_clumps.and_then(|a| a.draw(&mut rng)) {
                    Some(clumps) => {
                        Ok(view_among_strays(src, cfg.net.points, seed, &clumps, true)?.view)
                    }
                    None => heat_view(src, cfg.net.points, seed),
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let flips: Vec<[bool; 3]> = (0..views.len())
            .map(|_| {
                [
                    rng.next_f64() < 0.5,
                    rng.next_f64() < 0.5,
                    rng.next_f64() < 0.5,
                ]
            })
            .collect();
        Ok((views, flips))
    };
    run.train(
        cfg.steps,
        cfg.checkpoint_every,
        &make,
        |net, optim, step, (views, flips)| {
            let lr = cfg.lr.at(step, cfg.steps);
            let (net, value) = devices.step(net, optim, lr, views.len(), |n, r, d| {
                heat_loss(n, cfg, &views[r.clone()], &flips[r], d)
            });
            (net, "ce+dice", value)
        },
    )
}

/// The paper's `0.4·CE + 0.6·Dice` of `net` on `views` (mean over views; with
/// [`HeatTrainConfig::mask_unlabelled`] and [`HeatTrainConfig::unlabelled_pairs`], the tasks
/// left unlabelled add nothing, [`masked_affordance_loss`]); with the
/// principal-axes input, view `b`'s axis signs are flipped by `flips[b]`.
pub fn heat_loss(
    net: &AffordanceNet,
    cfg: &HeatTrainConfig,
    views: &[HeatView],
    flips: &[[bool; 3]],
    device: &Device,
) -> Tensor<1> {
    let clouds: Vec<Vec<[f32; 3]>> = views.iter().map(|v| v.cloud.clone()).collect();
    let mut plan = AffordancePlan::new(&cfg.net, &clouds);
    if cfg.net.principal_axes {
        for (b, f) in flips.iter().enumerate().take(plan.batch) {
            plan.flip_axes(b, *f);
        }
    }
    let target: Vec<f32> = views.iter().flat_map(|v| v.heat.iter().copied()).collect();
    let target = Tensor::<1>::from_data(
        TensorData::new(target, [plan.batch * plan.points * TASKS]),
        device,
    )
    .reshape([plan.batch, plan.points, TASKS]);
    let known: Vec<f32> = views
        .iter()
        .flat_map(|v| known_tasks(cfg, v).map(|k| f32::from(u8::from(k))))
        .collect();
    let known = Tensor::<1>::from_data(TensorData::new(known, [plan.batch * TASKS]), device)
        .reshape([plan.batch, 1, TASKS]);
    masked_affordance_loss(
        net.forward(&cfg.net, &plan, device),
        target,
        known,
        cfg.w_ce,
        cfg.w_dice,
    )
}

/// Per task, whether `view`'s labels count in the loss under `cfg`'s masks
/// ([`HeatTrainConfig::mask_unlabelled`], [`HeatTrainConfig::unlabelled_pairs`]).
pub fn known_tasks(cfg: &HeatTrainConfig, view: &HeatView) -> [bool; TASKS] {
    Task::ALL.map(|t| {
        let file_labels = view.labelled[t.index()] || !cfg.mask_unlabelled;
        file_labels && !cfg.unlabelled_pairs.contains(&(view.category, t))
    })
}

/// Seed of the test-split views the affordance network is measured on (`eval-affordance`,
/// `eval-ablation`, the results page), so that their figures and cached measurements agree.
pub const TEST_VIEWS_SEED: u64 = 13;

/// `views` fresh views of each of `sources` (seeded by `seed`) and `net`'s heatmap of each
/// (row-major `points × TASKS`): [`predict_views_among_strays`] with no clumps.
pub fn predict_views(
    net: &AffordanceNet,
    cfg: &AffordanceNetConfig,
    sources: &[SampleSource],
    views: usize,
    seed: u64,
    device: &Device,
) -> Result<Vec<(HeatView, Vec<f32>)>> {
    let none = StrayClumps::NONE;
    Ok(predict_views_among_strays(net, cfg, sources, views, seed, &none, false, device)?.0)
}

/// 3D AffordanceNet's metrics of predicted views ([`predict_views`]): every view is one shape;
/// tasks an object lacks have no positive point and drop out of the nan-means.
pub fn evaluate_heat(predicted: &[(HeatView, Vec<f32>)]) -> Option<HeatmapScores> {
    let refs: Vec<(&[f32], &[f32])> = predicted
        .iter()
        .map(|(hv, p)| (hv.heat.as_slice(), p.as_slice()))
        .collect();
    evaluate_heatmaps(&refs, TASKS)
}

/// The presence of a view's ground-truth heat from which [`presence_report`] counts the task as
/// shown: 3D AffordanceNet's binarisation of the truth.
const SHOWN: f32 = 0.5;

/// The thresholds [`presence_report`] sweeps.
pub const PRESENCE_SWEEP: [f32; 7] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];

/// The share of the (view, task) pairs that show a task which [`presence_report`]'s chosen
/// thresholds may warn of (a warning that is seldom wrong): how
/// [`tograsp_core::presence::PRESENCE_THRESHOLDS`] were chosen, on the training objects.
pub const CALIBRATION_WARN_SHARE: f64 = 0.03;

/// One (view, task) pair: the task, whether the view shows it (its ground truth's presence is at
/// least [`SHOWN`]), and the presence read off the predicted heatmap.
type PresencePair = (Task, bool, f32);

/// Every (view, task) pair of predicted views.
fn presence_pairs(predicted: &[(HeatView, Vec<f32>)]) -> Vec<PresencePair> {
    predicted
        .iter()
        .flat_map(|(hv, pred)| {
            let p = task_presence(pred);
            let truth = task_presence(&hv.heat);
            Task::ALL
                .iter()
                .map(move |&t| (t, truth[t.index()] >= SHOWN, p[t.index()]))
        })
        .collect()
}

/// Per task, the highest threshold (rounded down to 0.01) at which at most `share` of the pairs
/// that show the task read absent: the presence of the shown pair at that rank. `None` where no
/// pair shows the task.
fn calibrate_pairs(pairs: &[PresencePair], share: f64) -> [Option<f32>; TASKS] {
    Task::ALL.map(|t| {
        let mut shown: Vec<f32> = pairs
            .iter()
            .filter(|x| x.0 == t && x.1)
            .map(|x| x.2)
            .collect();
        shown.sort_by(f32::total_cmp);
        // At most `allowed` shown pairs fall strictly below `shown[allowed]`.
        let allowed = (share * shown.len() as f64).floor() as usize;
        shown
            .get(allowed)
            .map(|&p| (p * 100.0).floor().max(0.0) / 100.0)
    })
}

/// How well the heatmap says which tasks an object affords
/// ([`tograsp_core::presence::task_presence`]): over every (view, task) pair of predicted views,
/// the ROC-AUC of presence against "the view shows a part for the task" (the presence of its
/// ground-truth heat, the surface the task's good grasps hold, is at least `SHOWN`), and
/// at each task's threshold in `thresholds` the share of the tasks a view shows read as present
/// and of the others read as absent, per task and overall (over the tasks whose threshold is
/// above 0: one at 0 is never read); then those two shares overall at each
/// of [`PRESENCE_SWEEP`] for every task alike; then the thresholds these views would choose
/// (the highest at which at most [`CALIBRATION_WARN_SHARE`] of the views that show
/// a task are warned of). As Markdown.
pub fn presence_report(predicted: &[(HeatView, Vec<f32>)], thresholds: [f32; TASKS]) -> String {
    use std::fmt::Write;
    let pairs = presence_pairs(predicted);
    // Of `of`, those read right at `threshold` (per task): above it when `present`, else below.
    let shares = |of: &[&PresencePair], present: bool, threshold: &dyn Fn(Task) -> f32| {
        let all = of.iter().filter(|(_, h, _)| *h == present).count();
        let right = of
            .iter()
            .filter(|(t, h, p)| *h == present && (*p >= threshold(*t)) == present)
            .count();
        match all {
            0 => "–".to_string(),
            n => format!("{right} of {n} ({:.0}%)", 100.0 * right as f64 / n as f64),
        }
    };
    // NaN (written "–") where `of` holds one class only.
    let auc = |of: &[&PresencePair]| -> String {
        let truth: Vec<bool> = of.iter().map(|x| x.1).collect();
        let score: Vec<f32> = of.iter().map(|x| x.2).collect();
        match roc_auc(&truth, &score) {
            a if a.is_nan() => "–".to_string(),
            a => format!("{a:.3}"),
        }
    };
    let mut md = "| task | presence ROC-AUC | threshold | shown, read present | not shown, read absent |\n|---|---|---|---|---|\n".to_string();
    let all: Vec<&PresencePair> = pairs.iter().collect();
    let each = |t: Task| thresholds[t.index()];
    // A row per task, then one for every pair.
    let rows = Task::ALL
        .map(|t| {
            (
                t.name(),
                format!("{}", thresholds[t.index()]),
                all.iter().copied().filter(|x| x.0 == t).collect::<Vec<_>>(),
            )
        })
        .into_iter()
        // A task at 0 is never read (never warned of), so it leaves the overall row.
        .chain([(
            "**all** read",
            "each task's".to_string(),
            all.iter()
                .copied()
                .filter(|x| thresholds[x.0.index()] > 0.0)
                .collect(),
        )]);
    for (label, threshold, of) in rows {
        let _ = writeln!(
            md,
            "| {label} | {} | {threshold} | {} | {} |",
            auc(&of),
            shares(&of, true, &each),
            shares(&of, false, &each)
        );
    }
    md.push_str("\n| threshold | shown, read present | not shown, read absent |\n|---|---|---|\n");
    for th in PRESENCE_SWEEP {
        let _ = writeln!(
            md,
            "| {th} | {} | {} |",
            shares(&all, true, &|_| th),
            shares(&all, false, &|_| th)
        );
    }
    let _ = write!(
        md,
        "\nThe thresholds these views would choose (the highest at which at most {:.0}% of the \
         views that show a task are warned of):\n\n| task | threshold | shown, read present | not \
         shown, read absent |\n|---|---|---|---|\n",
        100.0 * CALIBRATION_WARN_SHARE
    );
    for (t, chosen) in Task::ALL
        .iter()
        .zip(calibrate_pairs(&pairs, CALIBRATION_WARN_SHARE))
    {
        let Some(th) = chosen else {
            let _ = writeln!(md, "| {} | – | – | – |", t.name());
            continue;
        };
        let of: Vec<&PresencePair> = all.iter().copied().filter(|x| x.0 == *t).collect();
        let _ = writeln!(
            md,
            "| {} | {th} | {} | {} |",
            t.name(),
            shares(&of, true, &|_| th),
            shares(&of, false, &|_| th)
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_masks_leave_out_unlabelled_tasks_and_named_pairs_only() {
        let mut cfg = HeatTrainConfig {
            net: AffordanceNetConfig::lite(),
            steps: 0,
            batch: 1,
            lr: crate::schedule::LearningRate::constant(1e-3),
            w_ce: 0.4,
            w_dice: 0.6,
            seed: 0,
            checkpoint_every: 1,
            out: PathBuf::new(),
            init: None,
            mask_unlabelled: false,
            unlabelled_pairs: Vec::new(),
            stray_clumps: None,
        };
        let mut labelled = [true; TASKS];
        labelled[Task::Grasp.index()] = false;
        let bowl = HeatView {
            cloud: Vec::new(),
            heat: Vec::new(),
            labelled,
            category: Category::Bowl,
        };
        let mug = HeatView {
            category: Category::Mug,
            ..bowl.clone()
        };
        assert_eq!(
            known_tasks(&cfg, &bowl),
            [true; TASKS],
            "no mask: all count"
        );
        cfg.mask_unlabelled = true;
        let known = known_tasks(&cfg, &bowl);
        assert!(!known[Task::Grasp.index()]);
        assert_eq!(known.iter().filter(|&&k| k).count(), TASKS - 1);
        cfg.unlabelled_pairs = vec![(Category::Bowl, Task::Pour)];
        assert!(!known_tasks(&cfg, &bowl)[Task::Pour.index()]);
        assert!(
            known_tasks(&cfg, &mug)[Task::Pour.index()],
            "a mug's pour still counts"
        );
        assert!(known_tasks(&cfg, &bowl)[Task::Contain.index()]);
    }

    #[test]
    fn the_presence_table_counts_the_tasks_each_view_shows_and_reads() {
        // 200 points a view, every task cold but `grasp`: hot on half of view A's points in
        // truth and prediction; cold in view B's truth, and lukewarm (0.2) in its prediction.
        let view = |truth: f32, pred: f32| {
            let mut heat = vec![0.0; 200 * TASKS];
            let mut p = heat.clone();
            for i in 0..100 {
                heat[i * TASKS + Task::Grasp.index()] = truth;
                p[i * TASKS + Task::Grasp.index()] = pred;
            }
            let hv = HeatView {
                cloud: vec![[0.0; 3]; 200],
                heat,
                labelled: [true; TASKS],
                category: Category::Mug,
            };
            (hv, p)
        };
        let mut thresholds = [0.3; TASKS];
        thresholds[Task::Cut.index()] = 0.0;
        let md = presence_report(&[view(1.0, 0.9), view(0.0, 0.2)], thresholds);
        assert!(
            md.contains("| grasp | 1.000 | 0.3 | 1 of 1 (100%) | 1 of 1 (100%) |"),
            "{md}"
        );
        // No view shows `cut`: no AUC; at a threshold of 0 both views read it present, and it
        // leaves the overall row.
        assert!(md.contains("| cut | – | 0 | – | 0 of 2 (0%) |"), "{md}");
        assert!(
            md.contains("| **all** read | 1.000 | each task's | 1 of 1 (100%) | 11 of 11 (100%) |"),
            "{md}"
        );
        // At 0.1 view B's lukewarm `grasp` reads present.
        assert!(
            md.contains("| 0.1 | 1 of 1 (100%) | 12 of 13 (92%) |"),
            "{md}"
        );
        // The threshold these views choose for `grasp` is the one showing view's presence
        // (0.9, rounded down); no view shows `cut`, so it has none.
        assert!(
            md.contains("| grasp | 0.9 | 1 of 1 (100%) | 1 of 1 (100%) |"),
            "{md}"
        );
        assert!(md.contains("| cut | – | – | – |"), "{md}");
    }

    #[test]
    fn training_gives_clumps_to_the_share_of_views_asked_for_within_the_bounds() {
        let aug = StrayAugment {
            rate: 0.25,
            most: StrayClumps {
                count: 4,
                share: 0.08,
                near: 0.02,
                far: 0.2,
            },
        };
        let mut rng = SplitMix64::new(9);
        let drawn: Vec<StrayClumps> = (0..4000).filter_map(|_| aug.draw(&mut rng)).collect();
        assert!((900..1100).contains(&drawn.len()), "{}", drawn.len());
        assert!(drawn
            .iter()
            .all(|c| (1..=4).contains(&c.count) && (0.01..=0.08).contains(&c.share)));
        assert!(drawn.iter().all(|c| c.near == 0.02 && c.far == 0.2));
        assert!((1..=4).all(|n| drawn.iter().any(|c| c.count == n)));
        let none = StrayAugment { rate: 0.0, ..aug };
        assert!((0..100).all(|_| none.draw(&mut rng).is_none()));
    }

    #[test]
    fn stray_clumps_are_small_blobs_apart_that_detection_leaves_out() {
        // A 10 cm square of 2,500 points.
        let object: Vec<[f32; 3]> = (0..2500)
            .map(|i| [(i % 50) as f32 * 0.002, (i / 50) as f32 * 0.002, 0.5])
            .collect();
        let clumps = StrayClumps::apart(5, 0.05);
        let pts = clumps.points(&object, 3);
        assert_eq!(pts.len(), 5 * 25);
        assert_eq!(pts, clumps.points(&object, 3), "the same for a seed");
        // Each blob is 2 cm across.
        for blob in pts.chunks(25) {
            let lo = (0..3).map(|k| blob.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min));
            let hi = (0..3).map(|k| blob.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max));
            assert!(lo.zip(hi).all(|(l, h)| h - l <= 0.02));
        }
        let mut all = object.clone();
        all.extend(&pts);
        let split = drop_strays(&all, &Strays::default());
        assert!(split.clusters > 0);
        assert!(
            split.dropped.iter().all(|&i| i >= object.len()),
            "only clump points go"
        );
    }

    #[test]
    fn the_chosen_threshold_warns_of_at_most_the_share_asked_for() {
        // 100 views show `grasp`, with presences 0.005, 0.015, …, 0.995.
        let pairs: Vec<PresencePair> = (0..100)
            .map(|i| (Task::Grasp, true, (i as f32 + 0.5) / 100.0))
            .chain([(Task::Grasp, false, 0.9)])
            .collect();
        let chosen = calibrate_pairs(&pairs, 0.03);
        // 3 of the 100 fall below 0.03; the pair that does not show it does not count.
        let th = chosen[Task::Grasp.index()].expect("a threshold");
        assert!((th - 0.03).abs() < 1e-6, "{th}");
        let warned = pairs.iter().filter(|x| x.1 && x.2 < th).count();
        assert_eq!(warned, 3);
        assert_eq!(chosen[Task::Wear.index()], None);
        assert_eq!(calibrate_pairs(&pairs, 0.0)[Task::Grasp.index()], Some(0.0));
    }
}
