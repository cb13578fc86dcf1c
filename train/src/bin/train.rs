//! `tograsp-train`: training and evaluating the networks on the paper's dataset.
//!
//! `tograsp-train ien --config lite --out runs/ien-lite` trains (and resumes) the implicit
//! estimation network; `tograsp-train eval-ien --out runs/ien-lite` reports ESM per task on the
//! test split and on training objects (new views).

use anyhow::Result;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig};
use tograsp_core::nets::cvae::{Cvae, CvaeConfig};
use tograsp_core::nets::evaluator::EvaluatorConfig;
use tograsp_core::nets::ien::{Ien, IenConfig, LatentDist, LatentEntry};
use tograsp_core::nets::latent_ranker::{LatentRanker, LatentRankerConfig, Rankable};
use tograsp_train::affordance::AffordanceConfig;
use tograsp_train::cvae_train::train_cvae;
use tograsp_train::data::DataRoot;
use tograsp_train::detect::{DepthSearchArgs, FineArgs, GeneratorArgs, RollsArgs, SensorNoiseArgs};
use tograsp_train::eval_train::{
    evaluate_evaluator, train_evaluator, EvalTrainConfig, EVALUATOR_TEST_SEED,
};
use tograsp_train::frames::align_file;
use tograsp_train::heat_train::{
    evaluate_heat, predict_views, presence_report, train_heat, HeatTrainConfig, TEST_VIEWS_SEED,
};
use tograsp_train::ien_train::{evaluate_esm, train, Generator, TrainConfig};
use tograsp_train::parallel::Devices;
use tograsp_train::ranker_train::{train_ranker, RankerTrainConfig};
use tograsp_train::render::ViewConfig;
use tograsp_train::run::load_module;
use tograsp_train::samples::SampleSource;
use tograsp_train::schedule::{LearningRate, LrArgs};

#[derive(Parser)]
#[command(
    name = "tograsp-train",
    about = "Train and evaluate tograsp's networks"
)]
struct Cli {
    /// Where to train and evaluate: `flex` (the CPU), `wgpu` (the preferred GPU), `wgpu:N` (the
    /// N-th discrete GPU), `wgpu:integrated:N`, `wgpu:cpu`; a comma-separated list trains
    /// data-parallel on all of them (each step's batch shared out, gradients summed on the first).
    /// wgpu needs the build with `--features wgpu`.
    #[arg(long, global = true, default_value = "flex")]
    device: String,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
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

    /// Baseline1's VAE on these sizes.
    fn vae(self) -> CvaeConfig {
        match self {
            Size::Lite => CvaeConfig::lite(),
            Size::Paper => CvaeConfig::paper(),
        }
    }

    fn affordance(self, streams: &[String], coords_only: bool) -> Result<AffordanceNetConfig> {
        let has = |s: &str| streams.iter().any(|x| x == s);
        if let Some(bad) = streams
            .iter()
            .find(|s| !["point", "edge", "mhsa"].contains(&s.as_str()))
        {
            anyhow::bail!("unknown stream {bad:?}: choose from point, edge, mhsa");
        }
        anyhow::ensure!(!streams.is_empty(), "choose at least one stream");
        let base = match self {
            Size::Lite => AffordanceNetConfig::lite(),
            Size::Paper => AffordanceNetConfig::paper(),
        };
        let cfg = base.with_streams(has("point"), has("edge"), has("mhsa"));
        Ok(if coords_only {
            AffordanceNetConfig {
                descriptors: None,
                ..cfg
            }
        } else {
            cfg
        })
    }

    /// The grasp evaluator on these sizes.
    fn evaluator_net(self) -> EvaluatorConfig {
        match self {
            Size::Lite => EvaluatorConfig::lite(),
            Size::Paper => EvaluatorConfig::paper(),
        }
    }

    fn evaluator(
        self,
        out: PathBuf,
        steps: usize,
        views: usize,
        grasps: usize,
        lr: LearningRate,
        seed: u64,
    ) -> EvalTrainConfig {
        EvalTrainConfig {
            net: self.evaluator_net(),
            points: self.config().points,
            steps,
            views,
            grasps,
            lr,
            seed,
            checkpoint_every: 50,
            out,
            init: None,
        }
    }
}

/// Where the IEN's latent enters (`--latent-entry`).
#[derive(Clone, Copy, ValueEnum)]
enum Entry {
    /// The config's own choice (lite: after the backbone; paper: per point).
    Config,
    /// Joined to the backbone's feature: the backbone runs once per cloud (lite).
    AfterBackbone,
    /// Concatenated to every point: PointNet++ runs once per latent sample (the paper).
    PerPoint,
}

/// What the IEN's latents are drawn from (`--latent-dist`).
#[derive(Clone, Copy, ValueEnum)]
enum Dist {
    /// The config's own choice (uniform in [0, 1), as the authors' code draws them).
    Config,
    /// Uniform in [0, 1)^L.
    Uniform,
    /// Standard normal, N(0, I), as the paper's text writes it.
    Normal,
}

/// The IEN's latent and grouping, shared by `ien` and `eval-ien` (which must match the run).
#[derive(clap::Args)]
struct LatentArgs {
    /// Multi-scale grouping: each PointNet++ level also groups a ball of twice its radius and
    /// samples, through its own MLP (`BackboneSpec::with_msg`; default: single-scale).
    #[arg(long)]
    msg: bool,
    /// Widen the backbone: every PointNet++ level's MLP and the global abstraction's hidden
    /// layers this many times as wide (the feature the streams read keeps its length).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=8))]
    backbone_width: u16,
    /// This many times as many centres in every PointNet++ level.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=8))]
    backbone_centres: u16,
    /// Latent vector length (the paper: 2).
    #[arg(long, default_value_t = 2)]
    latent: usize,
    /// Where the latent enters; `per-point` on the lite sizes isolates the paper's architecture
    /// from its sizes.
    #[arg(long, value_enum, default_value = "config")]
    latent_entry: Entry,
    /// What the latents are drawn from, in training and when proposing (a run's evaluation must
    /// name the distribution it was trained with).
    #[arg(long, value_enum, default_value = "config")]
    latent_dist: Dist,
}

impl LatentArgs {
    /// `size`'s IEN with this latent and grouping.
    fn ien(&self, size: Size) -> IenConfig {
        let mut base = size.config();
        if self.msg {
            base.backbone = base.backbone.with_msg();
        }
        base.backbone = base.backbone.widened(
            usize::from(self.backbone_width),
            usize::from(self.backbone_centres),
        );
        IenConfig {
            latent: self.latent,
            entry: match self.latent_entry {
                Entry::Config => base.entry,
                Entry::AfterBackbone => LatentEntry::AfterBackbone,
                Entry::PerPoint => LatentEntry::PerPoint,
            },
            dist: match self.latent_dist {
                Dist::Config => base.dist,
                Dist::Uniform => LatentDist::Uniform,
                Dist::Normal => LatentDist::Normal,
            },
            ..base
        }
    }
}

/// `--camera-roll` and `--fixed-jitter`: how views are rendered, shared by `ien`, `cvae` and
/// `eval-ien`.
#[derive(clap::Args)]
struct ViewArgs {
    /// Roll each view's camera about its optical axis by a random angle (the paper's protocol
    /// gives each viewing direction a single roll; a real camera may sit at any).
    #[arg(long)]
    camera_roll: bool,
    /// Jitter every view's points at this one σ (metres; the shipped IEN trained at 0.001)
    /// instead of a σ drawn per view up to 2 mm.
    #[arg(long, value_parser = non_negative_metres)]
    fixed_jitter: Option<f32>,
}

impl ViewArgs {
    /// The views these flags ask for.
    fn view(&self) -> ViewConfig {
        let base = ViewConfig::default();
        ViewConfig {
            camera_roll: self.camera_roll,
            jitter_sigma: self.fixed_jitter.unwrap_or(base.jitter_sigma),
            jitter_fixed: self.fixed_jitter.is_some(),
            ..base
        }
    }
}

/// A length in metres, 0 or more and under 5 cm.
fn non_negative_metres(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|e| format!("{s:?}: {e}"))?;
    if (0.0..0.05).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} m is not in [0, 0.05)"))
    }
}

/// `--init`: fine-tuning, shared by the training commands.
#[derive(clap::Args)]
struct InitArg {
    /// Start from these weights (e.g. `static/models/ien-lite.bpk`) when the run folder has no
    /// checkpoint yet; a resumed run goes on from its checkpoint.
    #[arg(long)]
    init: Option<PathBuf>,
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
        #[command(flatten)]
        latent: LatentArgs,
        /// Latent samples drawn for each ground truth on its own, which it alone is pulled to
        /// the nearest of (`--samples` is then ignored); 0: one pool of `--samples` per cloud
        /// that all its ground truths share, the paper's IMLE.
        #[arg(long, default_value_t = 0)]
        pool: usize,
        #[command(flatten)]
        lr: LrArgs,
        /// Weight of an extra precision term (each latent sample pulled to its nearest ground
        /// truth) beside the IMLE loss; 0 trains with IMLE alone, as the paper does.
        #[arg(long, default_value_t = 0.0)]
        precision: f32,
        /// Train against the ground truths each view can support (at least 3 of its points
        /// between the pads) rather than every grasp of the mesh, the unseen side's included.
        #[arg(long)]
        visible_truths: bool,
        #[command(flatten)]
        render: ViewArgs,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/ien-lite")]
        out: PathBuf,
        /// Only these categories (default: all).
        #[arg(long, value_delimiter = ',')]
        categories: Vec<String>,
        #[command(flatten)]
        init: InitArg,
    },
    /// Train the latent ranker on a trained IEN (frozen): for each latent sample, the distance
    /// from its grasp to the task's nearest ground truth (resumes from the run folder's
    /// checkpoint). `eval-ien --ranker` measures it.
    Ranker {
        /// The trained IEN (lite sizes, the latent after the backbone).
        #[arg(long, default_value = "static/models/ien-lite.bpk")]
        ien: PathBuf,
        /// Total optimiser steps.
        #[arg(long, default_value_t = 2000)]
        steps: usize,
        /// Clouds per step.
        #[arg(long, default_value_t = 8)]
        batch: usize,
        /// Latent samples per cloud.
        #[arg(long, default_value_t = 64)]
        samples: usize,
        /// Ground-truth grasps per cloud.
        #[arg(long, default_value_t = 64)]
        truths: usize,
        #[command(flatten)]
        lr: LrArgs,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/ranker-lite")]
        out: PathBuf,
        #[command(flatten)]
        init: InitArg,
    },
    /// Train the grasp evaluation network (resumes from the run folder's checkpoint).
    Evaluator {
        /// Network sizes.
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Total optimiser steps.
        #[arg(long, default_value_t = 3000)]
        steps: usize,
        /// Views per step.
        #[arg(long, default_value_t = 4)]
        views: usize,
        /// Grasps per view.
        #[arg(long, default_value_t = 32)]
        grasps: usize,
        #[command(flatten)]
        lr: LrArgs,
        /// Seed.
        #[arg(long, default_value_t = 2)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/evaluator-lite")]
        out: PathBuf,
        #[command(flatten)]
        init: InitArg,
    },
    /// Train Baseline1, the conditional VAE (resumes from the run folder's checkpoint).
    Cvae {
        /// Decoder sizes.
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Total optimiser steps.
        #[arg(long, default_value_t = 6000)]
        steps: usize,
        /// Clouds per step.
        #[arg(long, default_value_t = 8)]
        batch: usize,
        /// Ground-truth grasps encoded per cloud.
        #[arg(long, default_value_t = 32)]
        truths: usize,
        /// Weight of the KL term.
        #[arg(long, default_value_t = 0.01)]
        kl_weight: f32,
        #[command(flatten)]
        lr: LrArgs,
        /// Seed.
        #[arg(long, default_value_t = 4)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/cvae-lite")]
        out: PathBuf,
        #[command(flatten)]
        init: InitArg,
        #[command(flatten)]
        render: ViewArgs,
    },
    /// Train the visual affordance network (resumes from the run folder's checkpoint).
    Affordance {
        #[command(flatten)]
        net: AffordanceNetArgs,
        /// Total optimiser steps.
        #[arg(long, default_value_t = 3000)]
        steps: usize,
        /// Views per step.
        #[arg(long, default_value_t = 8)]
        batch: usize,
        #[command(flatten)]
        lr: LrArgs,
        /// Seed.
        #[arg(long, default_value_t = 3)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/affordance-lite")]
        out: PathBuf,
        #[command(flatten)]
        init: InitArg,
        #[command(flatten)]
        labels: LabelArgs,
        /// Leave out of the loss each view's tasks that its file has no grasps of, good or bad
        /// (most bowls' `grasp`, some mugs' `wrap`), instead of training them cold.
        #[arg(long)]
        mask_unlabelled: bool,
        /// Also leave out of the loss these tasks of these categories, comma-separated
        /// `category:task` pairs (e.g. `bowl:pour,bowl:contain`: the dataset labels neither for
        /// bowls), instead of training them cold.
        #[arg(long, value_delimiter = ',', value_parser = parse_category_task)]
        unlabel: Vec<(tograsp_core::Category, tograsp_core::Task)>,
        /// Stray clumps in training: a view that gets clumps gets 1 to `--stray-clumps` of them,
        /// holding 1% to `--stray-share` of its points, and detection's stray rule then leaves
        /// out what it would leave out; the clumps that stay in are labelled cold for every task.
        #[command(flatten)]
        strays: StrayArgs,
        /// The share of training views that get stray clumps (with `--stray-clumps`).
        #[arg(long, default_value_t = 0.5)]
        stray_rate: f32,
    },
    /// The affordance ablation's runs (`tools/train-report-runs.sh`) on the test split: every
    /// stage's weights measured once (cached in each run's `curve.csv`, shared with `report`), the
    /// table at the last step all runs reached, and the learning curves drawn. For watching the
    /// runs while they train; `report` puts the same table in the results page.
    EvalAblation {
        /// Folder of the run folders.
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// Views per test object: the results page's ablation section is measured on 9
        /// (`report --section ablation --views 9`), so the two share measurements.
        #[arg(long, default_value_t = 9)]
        views: usize,
        /// Where to draw the learning curves.
        #[arg(long, default_value = "runs/ablation-curves.png")]
        png: PathBuf,
    },
    /// 3D AffordanceNet metrics (AP, ROC-AUC, aIOU, MSE) of a trained affordance network on the
    /// test split.
    EvalAffordance {
        /// The network (must match the run).
        #[command(flatten)]
        net: AffordanceNetArgs,
        /// Run folder.
        #[arg(long, default_value = "runs/affordance-lite")]
        out: PathBuf,
        /// Views per object.
        #[arg(long, default_value_t = 2)]
        views: usize,
        /// Measure on the training objects (new views) instead of the test split: under-fitting
        /// shows on both, poor generalisation only on the test split.
        #[arg(long)]
        train_objects: bool,
        #[command(flatten)]
        noise: SensorNoiseArgs,
        /// The labels measured against.
        #[command(flatten)]
        labels: LabelArgs,
        /// The presence below which a task is read as absent from an object, for the table of
        /// which tasks each object affords, for every task alike (default: each task's own,
        /// `tograsp_core::presence::PRESENCE_THRESHOLDS`).
        #[arg(long)]
        presence_threshold: Option<f32>,
        /// Also measure each view with `--stray-clumps` stray clumps added, holding
        /// `--stray-share` of its points, kept in and left out as detection leaves them out, and
        /// print the three side by side.
        #[command(flatten)]
        strays: StrayArgs,
    },
    /// The paper's real-capture goal, measured: on each real capture of a mug (the authors'
    /// Mech-Mind clouds, or the files given), find the handle by geometry and say whether task
    /// `grasp` puts the best grasps on it, with the fine ranking and with the evaluator alone.
    EvalReal {
        /// Cloud files (default: every capture in ../shared/data/real_captures).
        clouds: Vec<PathBuf>,
        /// Folder with the weights.
        #[arg(long, default_value = "static/models")]
        models: PathBuf,
        /// Coarse candidates.
        #[arg(long, default_value_t = 256)]
        candidates: usize,
        #[command(flatten)]
        noise: SensorNoiseArgs,
        #[command(flatten)]
        rolls: RollsArgs,
        #[command(flatten)]
        generator: GeneratorArgs,
        #[command(flatten)]
        fine: FineArgs,
        #[command(flatten)]
        depth: DepthSearchArgs,
        /// Seeds of the generator's latent samples (`--seed 0,1,2`): each capture is detected
        /// once per seed, each seed's table printed, and the summary counts them all.
        #[arg(long, value_delimiter = ',', default_value = "0")]
        seed: Vec<u64>,
        /// Also draw each capture's handle, as found, into this folder (the first seed's
        /// detections).
        #[arg(long)]
        pictures: Option<PathBuf>,
    },
    /// Accuracy and ROC-AUC of a trained evaluator on the test split.
    EvalEvaluator {
        /// Network sizes (must match the run).
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Run folder.
        #[arg(long, default_value = "runs/evaluator-lite")]
        out: PathBuf,
        /// Views per object.
        #[arg(long, default_value_t = 2)]
        views: usize,
    },
    /// Write the results page: Table II (IEN vs VAE), Tables III/IV (Baseline1, Baseline2, Ours
    /// on existing, held-out and novel objects), the affordance ablation, the latent sweep plot
    /// and the evaluator's accuracy, next to the paper's numbers.
    Report {
        /// Folder of the shipped networks measured (IEN, evaluator, affordance).
        #[arg(long, default_value = "static/models")]
        models: PathBuf,
        /// Baseline1's VAE: the shipped one, or a `cvae` run's `cvae.bpk`.
        #[arg(long, default_value = "static/models/cvae-lite.bpk")]
        vae: PathBuf,
        /// Folder of the run folders (the ablation, the latent sweep).
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// Views per test object.
        #[arg(long, default_value_t = 3)]
        views: usize,
        /// Views per training object.
        #[arg(long, default_value_t = 1)]
        train_views: usize,
        /// Coarse candidates ranked per view and task (the best 100 are measured; the paper's
        /// robot runs rank over 3,000). Enough that more than 100 pass the evaluator, or the
        /// re-ranking has nothing to choose.
        #[arg(long, default_value_t = 1000)]
        candidates: usize,
        /// Where to write the page.
        #[arg(long, default_value = "docs/results.md")]
        out: PathBuf,
        /// Measure only this section again and put it in place of its old self in the existing
        /// page (the rest of the page is kept as it was measured).
        #[arg(long, value_enum)]
        section: Option<tograsp_train::report::PageSection>,
        /// How "Ours" ranks (Tables III/IV and the real captures).
        #[command(flatten)]
        fine: FineArgs,
        /// The depth search of every method's candidates (Tables III/IV and the real captures).
        #[command(flatten)]
        depth: DepthSearchArgs,
        /// Which draw of views and latent samples Tables II–IV, the camera roll and the real
        /// captures measure: 0, the page's own; any other shares none of its views (write it
        /// to a copy of the page with `--out`).
        #[arg(long, default_value_t = 0)]
        draw: u64,
    },
    /// Per-stage pipeline timings (FPS, IEN, evaluator, affordance, ranking) for both configs on
    /// the demo cloud, printed as a table. The evaluator scores only the candidates that pass the
    /// geometric checks ("kept"), so the lite config runs the shipped weights (`static/models`);
    /// the paper config has none and runs fresh networks. The last column times the evaluator on
    /// every candidate, kept or not (what it costs without the checks, and the paper evaluator's
    /// cost, whose fresh IEN's proposals the checks all drop).
    BenchPipeline {
        /// The cloud timed (any format `detect` reads).
        #[arg(long, default_value = "static/demo/mug.pcd")]
        cloud: PathBuf,
        /// Candidate counts.
        #[arg(long, value_delimiter = ',', default_value = "64,256,1024,3000")]
        candidates: Vec<usize>,
        /// Skip the paper config above this many candidates (its IEN runs PointNet++ per sample).
        #[arg(long, default_value_t = 256)]
        paper_max: usize,
        #[command(flatten)]
        rolls: RollsArgs,
        #[command(flatten)]
        generator: GeneratorArgs,
        #[command(flatten)]
        depth: DepthSearchArgs,
    },
    /// Seconds per training step of each network, lite and paper sizes, on `--device`, on
    /// synthetic batches of the training commands' default shapes (the demo cloud, random grasps
    /// and heat; the lite IEN with the shipped `--pool 8`): no dataset needed, so it runs on any
    /// machine the binary reaches. Prints a table with the shipped lite runs' steps at each rate.
    BenchTrain {
        /// The cloud the batches are made of (any format `detect` reads).
        #[arg(long, default_value = "static/demo/mug.pcd")]
        cloud: PathBuf,
        /// Sizes timed, comma-separated.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "lite,paper")]
        sizes: Vec<Size>,
        /// Networks timed, comma-separated: ien, evaluator, affordance, vae.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "ien,evaluator,affordance,vae"
        )]
        nets: Vec<String>,
        /// Steps timed per network and size (the first, which compiles a GPU's kernels, apart).
        #[arg(long, default_value_t = 4)]
        steps: usize,
    },
    /// Average several IEN weight files of one architecture (steps of one run, say) into one:
    /// each parameter the element-wise mean (stochastic weight averaging without its schedule).
    AverageIen {
        /// Network sizes (must match the files).
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        #[command(flatten)]
        latent: LatentArgs,
        /// The weights averaged (`ien.bpk` files, two or more).
        #[arg(required = true, num_args = 2..)]
        files: Vec<PathBuf>,
        /// Where to write the mean (a `.bpk` file).
        #[arg(long)]
        out: PathBuf,
    },
    /// Average several affordance weight files of one architecture (the full network: point,
    /// edge and attention streams) into one, each parameter the element-wise mean. A file
    /// listed twice counts twice, so `a a b` weighs `a` two to one.
    AverageAffordance {
        /// Network sizes (must match the files).
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// The weights averaged (`affordance.bpk` files, two or more).
        #[arg(required = true, num_args = 2..)]
        files: Vec<PathBuf>,
        /// Where to write the mean (a `.bpk` file).
        #[arg(long)]
        out: PathBuf,
    },
    /// ESM, coverage, empty and colliding proposals of a trained generator (the IEN, or
    /// Baseline1's VAE with `--generator vae`) on the test split and on training objects' new
    /// views.
    EvalIen {
        /// Network sizes (must match the run).
        #[arg(long, value_enum, default_value = "lite")]
        config: Size,
        /// Which generator the run folder holds: `ien` (its `ien.bpk`) or `vae` (its `cvae.bpk`,
        /// from `cvae`; `--latent` is then ignored).
        #[arg(long, default_value = "ien")]
        generator: tograsp_core::pipeline::Generator,
        #[command(flatten)]
        latent: LatentArgs,
        /// Run folder.
        #[arg(long, default_value = "runs/ien-lite")]
        out: PathBuf,
        /// Keep the IEN's proposals this latent ranker (`ranker.bpk` of a `ranker` run) ranks
        /// nearest to the task's grasps, of `--oversample` times as many drawn.
        #[arg(long)]
        ranker: Option<PathBuf>,
        /// Latents drawn per proposal kept, with `--ranker`.
        #[arg(long, default_value_t = 4)]
        oversample: usize,
        /// Views per object.
        #[arg(long, default_value_t = 2)]
        views: usize,
        #[command(flatten)]
        render: ViewArgs,
        #[command(flatten)]
        rolls: RollsArgs,
    },
}

fn load(names: &[String], categories: &[String]) -> Result<Vec<SampleSource>> {
    load_labelled(names, categories, &AffordanceConfig::default())
}

/// [`load`] with affordance labels made under `labels`.
fn load_labelled(
    names: &[String],
    categories: &[String],
    labels: &AffordanceConfig,
) -> Result<Vec<SampleSource>> {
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
        out.push(SampleSource::new(obj, labels)?);
    }
    pb.finish_and_clear();
    Ok(out)
}

/// The affordance network's architecture options of the commands that build one (`affordance`,
/// `eval-affordance`).
#[derive(Debug, Clone, clap::Args)]
struct AffordanceNetArgs {
    /// Network sizes.
    #[arg(long, value_enum, default_value = "lite")]
    config: Size,
    /// Feature streams (the ablation): any of point, edge, mhsa.
    #[arg(long, value_delimiter = ',', default_value = "point,edge,mhsa")]
    streams: Vec<String>,
    /// Feed the point and attention streams coordinates only, without the lite config's
    /// shape descriptors (the paper's input; the ablation's coordinates-only row).
    #[arg(long)]
    coords_only: bool,
}

impl AffordanceNetArgs {
    /// The network these options ask for.
    fn config(&self) -> Result<AffordanceNetConfig> {
        self.config.affordance(&self.streams, self.coords_only)
    }
}

/// `--label-band-mm` of the commands that make affordance labels (`affordance`,
/// `eval-affordance`): see [`AffordanceConfig::pad_band`].
#[derive(Debug, Clone, clap::Args)]
struct LabelArgs {
    /// Label only the surface within this many millimetres of the pads' middle, along the
    /// approach, as each good grasp's contact (default: the whole closing region, what the
    /// shipped weights trained on).
    #[arg(long)]
    label_band_mm: Option<f32>,
    /// The tasks `--label-band-mm` narrows, comma-separated (default: every task).
    #[arg(long, value_delimiter = ',', requires = "label_band_mm")]
    label_band_tasks: Option<Vec<tograsp_core::Task>>,
}

impl LabelArgs {
    /// The label settings these options ask for.
    fn config(&self) -> AffordanceConfig {
        AffordanceConfig {
            pad_band: self.label_band_mm.map(|mm| mm / 1000.0),
            pad_band_tasks: self.label_band_tasks.clone(),
            ..AffordanceConfig::default()
        }
    }
}

/// Stray clumps added to views (`affordance`, `eval-affordance`):
/// [`tograsp_train::heat_train::StrayClumps`].
#[derive(Debug, Clone, clap::Args)]
struct StrayArgs {
    /// Stray clumps added to views: blobs 2 cm across, as a depth camera's flying pixels or
    /// specks of background (0: none).
    #[arg(long, default_value_t = 0)]
    stray_clumps: usize,
    /// The clumps' points together, as a share of a view's.
    #[arg(long, default_value_t = 0.05)]
    stray_share: f32,
    /// The least distance of a clump's centre from the object, millimetres (detection leaves
    /// out strays 40 mm or more from it).
    #[arg(long, default_value_t = 50.0)]
    stray_near_mm: f32,
    /// The greatest, millimetres.
    #[arg(long, default_value_t = 250.0)]
    stray_far_mm: f32,
}

impl StrayArgs {
    /// The clumps these options ask for; an error for a share outside (0, 1] or distances
    /// that are not `0 ≤ near < far < ∞`.
    fn clumps(&self) -> Result<tograsp_train::heat_train::StrayClumps> {
        anyhow::ensure!(
            self.stray_share > 0.0 && self.stray_share <= 1.0,
            "--stray-share must be above 0 and at most 1, not {}",
            self.stray_share
        );
        anyhow::ensure!(
            self.stray_near_mm >= 0.0
                && self.stray_near_mm < self.stray_far_mm
                && self.stray_far_mm.is_finite(),
            "--stray-near-mm must be at least 0 and below a finite --stray-far-mm ({} and {})",
            self.stray_near_mm,
            self.stray_far_mm
        );
        Ok(tograsp_train::heat_train::StrayClumps {
            count: self.stray_clumps,
            share: self.stray_share,
            near: self.stray_near_mm / 1000.0,
            far: self.stray_far_mm / 1000.0,
        })
    }
}

/// A `category:task` pair of `--unlabel`.
fn parse_category_task(s: &str) -> Result<(tograsp_core::Category, tograsp_core::Task), String> {
    let (c, t) = s
        .split_once(':')
        .ok_or_else(|| format!("{s:?}: expected category:task, e.g. bowl:pour"))?;
    Ok((
        c.parse().map_err(|e| format!("{e}"))?,
        t.parse().map_err(|e| format!("{e}"))?,
    ))
}

/// Write the element-wise mean of `files` (weights of `net`'s architecture) to `out`.
fn save_average<M: burn::module::Module + Clone>(
    net: M,
    files: &[PathBuf],
    out: &std::path::Path,
) -> Result<()> {
    let mean = tograsp_train::average::average_files(net, files)?;
    tograsp_train::run::save_module(&mean, out)?;
    println!(
        "wrote the mean of {} files to {}",
        files.len(),
        out.display()
    );
    Ok(())
}

/// The shipped lite networks' training steps (`static/models/README.md`), for `bench-train`'s
/// projection: IEN, evaluator, affordance network, VAE.
const SHIPPED_STEPS: [(&str, usize); 4] = [
    ("ien", 42_000),
    ("evaluator", 20_000),
    ("affordance", 6_250),
    ("vae", 20_000),
];

fn bench_train(
    cloud: &Path,
    sizes: &[Size],
    nets: &[String],
    steps: usize,
    devices: &Devices,
) -> Result<()> {
    use tograsp_train::train_bench::{time_affordance, time_cvae, time_evaluator, time_ien};
    if let Some(bad) = nets
        .iter()
        .find(|n| !SHIPPED_STEPS.iter().any(|(k, _)| k == n))
    {
        anyhow::bail!("unknown network {bad:?}: choose from ien, evaluator, affordance, vae");
    }
    let pts = tograsp_train::detect::read_cloud(cloud)?.cloud.points;
    anyhow::ensure!(!pts.is_empty(), "{} holds no points", cloud.display());
    println!(
        "training steps on {} ({} points), devices {}, synthetic batches, {steps} steps each\n",
        cloud.display(),
        pts.len(),
        devices
    );
    println!("| network | size | batch | first step (s) | s/step after it | the shipped lite run's steps | at this rate (h) | last loss |");
    println!("|---|---|---|---|---|---|---|---|");
    let out = std::env::temp_dir();
    for &size in sizes {
        let size_name = format!("{size:?}").to_lowercase();
        for (name, shipped) in SHIPPED_STEPS {
            if !nets.iter().any(|n| n == name) {
                continue;
            }
            let (batch, t) = match name {
                "ien" => {
                    let cfg = TrainConfig {
                        // The shipped lite IEN trains with pools of 8; the paper's IMLE has one.
                        pool: if matches!(size, Size::Lite) { 8 } else { 0 },
                        ..TrainConfig::new(size.config(), out.clone())
                    };
                    (
                        format!("{} clouds × {} latents", cfg.batch, cfg.latents_per_cloud()),
                        time_ien(&pts, &cfg, devices, steps),
                    )
                }
                "evaluator" => {
                    let cfg =
                        size.evaluator(out.clone(), 0, 4, 32, LearningRate::constant(1e-3), 2);
                    (
                        format!("{} views × {} grasps", cfg.views, cfg.grasps),
                        time_evaluator(&pts, &cfg, devices, steps),
                    )
                }
                "affordance" => {
                    let cfg = HeatTrainConfig {
                        net: size
                            .affordance(&["point".into(), "edge".into(), "mhsa".into()], false)?,
                        steps: 0,
                        batch: 8,
                        lr: LearningRate::constant(1e-3),
                        w_ce: 0.4,
                        w_dice: 0.6,
                        seed: 3,
                        checkpoint_every: 50,
                        out: out.clone(),
                        init: None,
                        mask_unlabelled: false,
                        unlabelled_pairs: Vec::new(),
                        stray_clumps: None,
                    };
                    (
                        format!("{} views × {} points", cfg.batch, cfg.net.points),
                        time_affordance(&pts, &cfg, devices, steps),
                    )
                }
                _ => {
                    let cvae = size.vae();
                    let base = TrainConfig {
                        samples: 0,
                        ..TrainConfig::new(cvae.ien.clone(), out.clone())
                    };
                    (
                        format!("{} clouds × {} truths", base.batch, base.truths),
                        time_cvae(&pts, &base, &cvae, devices, steps),
                    )
                }
            };
            println!(
                "| {name} | {size_name} | {batch} | {:.3} | {:.3} | {shipped} | {:.1} | {:.4} |",
                t.first,
                t.per_step(),
                t.per_step() * shipped as f64 / 3600.0,
                t.loss
            );
        }
    }
    Ok(())
}

fn bench_pipeline(
    path: &std::path::Path,
    candidates: &[usize],
    paper_max: usize,
    rolls: usize,
    generator: tograsp_core::pipeline::Generator,
    depth_search: f32,
    device: &burn::tensor::Device,
) -> Result<()> {
    use std::time::Instant;
    use tograsp_core::nets::block_on;
    use tograsp_core::pipeline::{
        detect, propose, DetectOptions, ModelConfig, Models, Prepared, Weights,
    };
    let cloud = tograsp_train::detect::read_cloud(path)?.cloud;
    println!(
        "pipeline stages on {} ({} points), flex backend, {} rayon threads, task grasp, \
         fine ranking on, {rolls} camera roll(s), the {} proposing; ms, the faster of 2 runs",
        path.display(),
        cloud.len(),
        std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into()),
        generator.name().to_uppercase()
    );
    println!(
        "| config | points | candidates | kept | FPS | {} | evaluator | affordance | ranking | total | evaluator, every candidate |\n|---|---|---|---|---|---|---|---|---|---|---|",
        generator.name().to_uppercase()
    );
    for (label, config) in [
        ("lite", ModelConfig::lite()),
        ("paper", ModelConfig::paper()),
    ] {
        let points = config.ien.points;
        let models = if label == "lite" {
            let weights = Weights::read_dir(std::path::Path::new("static/models"))?;
            Models::from_bytes(config, weights, device.clone())?
        } else {
            Models::untrained(config, device.clone())
        };
        for &n in candidates {
            if label == "paper" && n > paper_max {
                println!("| {label} | {points} | {n} | skipped (over --paper-max) | | | | | | | |");
                continue;
            }
            // One round of `n` candidates, however few grasps pass: the row's figures are n's.
            let opts = DetectOptions {
                candidates: n,
                rolls,
                generator,
                depth_search,
                draws: 1,
                ..Default::default()
            };
            let mut best: Option<tograsp_core::pipeline::StageTimings> = None;
            let mut kept = 0;
            for _ in 0..2 {
                let d = block_on(detect(&models, &cloud, &opts))?;
                let t = d.timings;
                kept = d.candidates.kept();
                if best.is_none_or(|b| t.total_ms() < b.total_ms()) {
                    best = Some(t);
                }
            }
            let t = best.unwrap_or_default();
            let prepared = Prepared::new(&models.config, &cloud);
            let poses = block_on(propose(&models, &prepared, &opts))?.poses;
            let every = (0..2)
                .map(|_| {
                    let t = Instant::now();
                    let scores = block_on(models.evaluator().score(
                        &models.config.evaluator,
                        prepared.ien_cloud(),
                        &poses,
                        device,
                    ));
                    std::hint::black_box(scores);
                    t.elapsed().as_secs_f64() * 1e3
                })
                .fold(f64::INFINITY, f64::min);
            println!(
                "| {label} | {points} | {n} | {kept} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {every:.1} |",
                t.fps_ms,
                t.ien_ms,
                t.evaluator_ms,
                t.affordance_ms,
                t.ranking_ms,
                t.total_ms()
            );
        }
    }
    Ok(())
}

/// The authors' training split (novel objects removed), limited to `categories` when given.
fn training_sources(categories: &[String]) -> Result<Vec<SampleSource>> {
    let split = DataRoot::discover()?.split()?;
    let sources = load(&split.train, categories)?;
    println!("training on {} objects", sources.len());
    Ok(sources)
}

fn main() -> Result<()> {
    // Before anything allocates: huge pages for burn's large tensors (`hugepages`).
    tograsp_core::hugepages::reexec_with_huge_pages();
    let cli = Cli::parse();
    let devices = Devices::parse(&cli.device)?;
    let device = devices.main().clone().without_autodiff();
    if cli.device != "flex" {
        println!("devices: {devices}");
    }
    match cli.cmd {
        Cmd::Ien {
            config,
            steps,
            batch,
            samples,
            truths,
            pool,
            latent,
            lr,
            precision,
            visible_truths,
            render,
            seed,
            out,
            categories,
            init,
        } => {
            // Before the dataset loads: a bad rate is refused at once.
            let lr = lr.rate()?;
            let sources = training_sources(&categories)?;
            let cfg = TrainConfig {
                net: latent.ien(config),
                steps,
                batch,
                samples,
                truths,
                pool,
                lr,
                precision,
                visible_truths,
                view: render.view(),
                seed,
                checkpoint_every: 50,
                out,
                init: init.init,
            };
            train(&sources, &cfg, &devices)?;
            Ok(())
        }
        Cmd::Ranker {
            ien,
            steps,
            batch,
            samples,
            truths,
            lr,
            seed,
            out,
            init,
        } => {
            let lr = lr.rate()?;
            let sources = training_sources(&[])?;
            let cfg = RankerTrainConfig {
                batches: TrainConfig {
                    steps,
                    batch,
                    samples,
                    truths,
                    lr,
                    seed,
                    init: init.init,
                    ..TrainConfig::new(IenConfig::lite(), out)
                },
                ranker: LatentRankerConfig::lite(),
                ien,
            };
            train_ranker(&sources, &cfg, &devices)?;
            Ok(())
        }
        Cmd::Evaluator {
            config,
            steps,
            views,
            grasps,
            lr,
            seed,
            out,
            init,
        } => {
            let lr = lr.rate()?;
            let sources = training_sources(&[])?;
            let cfg = EvalTrainConfig {
                init: init.init,
                ..config.evaluator(out, steps, views, grasps, lr, seed)
            };
            train_evaluator(&sources, &cfg, &devices)?;
            Ok(())
        }
        Cmd::Cvae {
            config,
            steps,
            batch,
            truths,
            kl_weight,
            lr,
            seed,
            out,
            init,
            render,
        } => {
            let lr = lr.rate()?;
            let sources = training_sources(&[])?;
            let cvae = CvaeConfig {
                kl_weight,
                ..config.vae()
            };
            let base = TrainConfig {
                net: cvae.ien.clone(),
                steps,
                batch,
                samples: 0,
                truths,
                pool: 0,
                lr,
                precision: 0.0,
                visible_truths: false,
                view: render.view(),
                seed,
                checkpoint_every: 50,
                out,
                init: init.init,
            };
            train_cvae(&sources, &base, &cvae, &devices)?;
            Ok(())
        }
        Cmd::Affordance {
            net,
            steps,
            batch,
            lr,
            seed,
            out,
            init,
            labels,
            mask_unlabelled,
            unlabel,
            strays,
            stray_rate,
        } => {
            let lr = lr.rate()?;
            let split = DataRoot::discover()?.split()?;
            let sources = load_labelled(&split.train, &[], &labels.config())?;
            println!("training on {} objects", sources.len());
            let cfg = HeatTrainConfig {
                init: init.init,
                net: net.config()?,
                steps,
                batch,
                lr,
                w_ce: 0.4,
                w_dice: 0.6,
                seed,
                checkpoint_every: 50,
                out,
                mask_unlabelled,
                unlabelled_pairs: unlabel,
                stray_clumps: (strays.stray_clumps > 0)
                    .then(|| {
                        anyhow::ensure!(
                            (0.0..=1.0).contains(&stray_rate),
                            "--stray-rate must be within 0 to 1"
                        );
                        Ok(tograsp_train::heat_train::StrayAugment {
                            rate: stray_rate,
                            most: strays.clumps()?,
                        })
                    })
                    .transpose()?,
            };
            println!("affordance streams: {}", cfg.net.streams_name());
            train_heat(&sources, &cfg, &devices)?;
            Ok(())
        }
        Cmd::EvalAblation { runs, views, png } => {
            use tograsp_train::ablation::{
                ablation_table, draw_runs, measure_runs, stage_means, Measure, MEAN_STAGES,
            };
            let split = DataRoot::discover()?.split()?;
            let test = load(&split.test, &[])?;
            let curves = measure_runs(&runs, &test, Measure::test_split(views), &device);
            let (table, _) = ablation_table(&curves, &runs, Measure::test_split(views));
            println!("{table}");
            let means = stage_means(&curves, MEAN_STAGES);
            if !means.is_empty() {
                println!("{means}");
            }
            if draw_runs(&curves, &png)? {
                println!("learning curves: {}", png.display());
            }
            Ok(())
        }
        Cmd::EvalAffordance {
            net,
            out,
            views,
            train_objects,
            noise,
            labels,
            presence_threshold,
            strays,
        } => {
            // Checked before anything is measured, not after the clean views.
            let clumps = (strays.stray_clumps > 0)
                .then(|| strays.clumps())
                .transpose()?;
            let cfg = noise.apply(net.config()?);
            let net = load_module(
                AffordanceNet::new(&cfg, &device),
                &out.join("affordance.bpk"),
            )?;
            let split = DataRoot::discover()?.split()?;
            let sources = load_labelled(
                if train_objects {
                    &split.train
                } else {
                    &split.test
                },
                &[],
                &labels.config(),
            )?;
            let predicted = predict_views(&net, &cfg, &sources, views, TEST_VIEWS_SEED, &device)?;
            let s =
                evaluate_heat(&predicted).ok_or_else(|| anyhow::anyhow!("no views to evaluate"))?;
            println!(
                "{}, {} objects × {views} views ({}, {}): AP {:.4}, AUC {:.4}, aIOU {:.4}, MSE {:.4}",
                if train_objects {
                    "training objects, new views"
                } else {
                    "test split"
                },
                sources.len(),
                cfg.streams_name(),
                cfg.sensor_noise.map_or("no sensor noise".to_string(), |n| format!(
                    "sensor noise {} mm × {}",
                    n.sigma * 1000.0,
                    n.passes
                )),
                s.mean_ap(),
                s.mean_auc(),
                s.mean_aiou(),
                s.total_mse()
            );
            for (i, t) in tograsp_core::Task::ALL.iter().enumerate() {
                println!(
                    "  {:>8}: AP {:.4} AUC {:.4} aIOU {:.4}",
                    t.name(),
                    s.ap[i],
                    s.auc[i],
                    s.aiou[i]
                );
            }
            println!(
                "\nWhich tasks each view's object affords, read off its heatmap (presence: the \
                 mean heat of a task's {} hottest points):\n\n{}",
                tograsp_core::pipeline::TOP_POINTS,
                presence_report(
                    &predicted,
                    presence_threshold.map_or(tograsp_core::presence::PRESENCE_THRESHOLDS, |t| {
                        [t; tograsp_core::nets::affordance::TASKS]
                    })
                )
            );
            if let Some(clumps) = clumps {
                println!(
                    "\nWith {} stray clumps ({:.0}% of each view's points, {:.0}–{:.0} mm off the \
                     object) added, the object's points alone measured:\n\n| views | sampled \
                     points that are clumps | AP | AUC | aIOU |\n|---|---|---|---|---|\n| as \
                     rendered | 0% | {:.3} | {:.3} | {:.3} |",
                    clumps.count,
                    100.0 * clumps.share,
                    1000.0 * clumps.near,
                    1000.0 * clumps.far,
                    s.mean_ap(),
                    s.mean_auc(),
                    s.mean_aiou()
                );
                for (drop, label) in [
                    (false, "clumps kept in"),
                    (true, "clumps left out (detection's default)"),
                ] {
                    let (views_among, share) =
                        tograsp_train::heat_train::predict_views_among_strays(
                            &net,
                            &cfg,
                            &sources,
                            views,
                            TEST_VIEWS_SEED,
                            &clumps,
                            drop,
                            &device,
                        )?;
                    let m = evaluate_heat(&views_among)
                        .ok_or_else(|| anyhow::anyhow!("no views to evaluate"))?;
                    println!(
                        "| {label} | {:.1}% | {:.3} | {:.3} | {:.3} |",
                        100.0 * share,
                        m.mean_ap(),
                        m.mean_auc(),
                        m.mean_aiou()
                    );
                }
            }
            Ok(())
        }
        Cmd::EvalReal {
            mut clouds,
            models,
            candidates,
            noise,
            rolls,
            generator,
            fine,
            depth,
            seed: seeds,
            pictures,
        } => {
            if clouds.is_empty() {
                clouds = DataRoot::discover()?.real_captures()?;
            }
            let mut m = tograsp_train::detect::load_models(&models, &device)?;
            m.config.affordance = noise.apply(m.config.affordance);
            let ranking = fine.ranking()?;
            // Checked once, before any seed is detected.
            let opts = tograsp_core::pipeline::DetectOptions {
                candidates,
                generator: generator.generator,
                rolls: rolls.get(),
                fine: Some(ranking),
                depth_search: depth.get()?,
                ..Default::default()
            };
            let mut all = Vec::new();
            for (i, &seed) in seeds.iter().enumerate() {
                let rows = tograsp_train::handle::evaluate_real_mugs(
                    &m,
                    &clouds,
                    &tograsp_core::pipeline::DetectOptions { seed, ..opts },
                    pictures.as_deref().filter(|_| i == 0),
                )?;
                if seeds.len() > 1 {
                    println!("Seed {seed}:\n");
                }
                println!("{}", tograsp_train::handle::real_mug_table(&rows));
                all.extend(rows);
            }
            if seeds.len() > 1 {
                let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
                println!("Seeds {}, every detection:\n", list.join(", "));
            }
            print!(
                "{}",
                tograsp_train::handle::real_mug_summary(&all, ranking.visual)
            );
            Ok(())
        }
        Cmd::EvalEvaluator { config, out, views } => {
            let cfg = EvalTrainConfig::measuring(config.evaluator_net(), config.config().points);
            let net = load_module(
                tograsp_core::nets::evaluator::Evaluator::new(&cfg.net, &device),
                &out.join("evaluator.bpk"),
            )?;
            let split = DataRoot::discover()?.split()?;
            let sources = load(&split.test, &[])?;
            let (acc, auc, n) =
                evaluate_evaluator(&net, &cfg, &sources, views, EVALUATOR_TEST_SEED, &device)?;
            println!(
                "test split, {} objects, {n} grasps: accuracy {acc:.3}, ROC-AUC {auc:.3}",
                sources.len()
            );
            Ok(())
        }
        Cmd::BenchTrain {
            cloud,
            sizes,
            nets,
            steps,
        } => bench_train(&cloud, &sizes, &nets, steps, &devices),
        Cmd::BenchPipeline {
            cloud,
            candidates,
            paper_max,
            rolls,
            generator,
            depth,
        } => bench_pipeline(
            &cloud,
            &candidates,
            paper_max,
            rolls.get(),
            generator.generator,
            depth.get()?,
            &device,
        ),
        Cmd::Report {
            models,
            vae,
            runs,
            views,
            train_views,
            candidates,
            out,
            section,
            fine,
            depth,
            draw,
        } => {
            let root = DataRoot::discover()?;
            let real_captures = root.real_captures().unwrap_or_else(|e| {
                eprintln!("the page leaves out the real captures: {e}");
                Vec::new()
            });
            let cfg = tograsp_train::report::ReportConfig {
                models,
                vae,
                runs,
                views,
                train_views,
                candidates,
                out,
                real_captures,
                fine: fine.ranking()?,
                depth_search: depth.get()?,
                draw,
            };
            let split = root.split()?;
            let md = match section {
                Some(section) => tograsp_train::report::refresh_section(
                    &cfg,
                    section,
                    &split,
                    &|n| load(n, &[]),
                    &device,
                )?,
                None => {
                    tograsp_train::report::write_report(&cfg, &split, &|n| load(n, &[]), &device)?
                }
            };
            println!("{md}");
            Ok(())
        }
        Cmd::AverageIen {
            config,
            latent,
            files,
            out,
        } => {
            let cfg = latent.ien(config);
            save_average(Ien::new(&cfg, &device), &files, &out)
        }
        Cmd::AverageAffordance { config, files, out } => {
            let streams = ["point", "edge", "mhsa"].map(String::from);
            let cfg = config.affordance(&streams, false)?;
            save_average(AffordanceNet::new(&cfg, &device), &files, &out)
        }
        Cmd::EvalIen {
            config,
            generator,
            latent,
            out,
            ranker,
            oversample,
            views,
            render,
            rolls,
        } => {
            let cfg = latent.ien(config);
            let view_cfg = render.view();
            let vae_cfg = config.vae();
            let (ien, vae, latent_ranker);
            let generator = match generator {
                tograsp_core::pipeline::Generator::Ien => {
                    ien = load_module(Ien::new(&cfg, &device), &out.join("ien.bpk"))?;
                    match ranker {
                        Some(path) => {
                            let rankable = Rankable::new(&cfg).ok_or_else(|| {
                                anyhow::anyhow!("--ranker needs the latent after the backbone")
                            })?;
                            latent_ranker = load_module(
                                LatentRanker::new(&cfg, &LatentRankerConfig::lite(), &device),
                                &path,
                            )?;
                            Generator::RankedIen {
                                ien: &ien,
                                cfg: rankable,
                                ranker: &latent_ranker,
                                oversample,
                            }
                        }
                        None => Generator::Ien(&ien, &cfg),
                    }
                }
                tograsp_core::pipeline::Generator::Vae => {
                    anyhow::ensure!(
                        ranker.is_none(),
                        "--ranker ranks the IEN's latents, not the VAE's"
                    );
                    vae = load_module(Cvae::new(&vae_cfg, &device), &out.join("cvae.bpk"))?;
                    Generator::Vae(&vae, &vae_cfg)
                }
            };
            let split = DataRoot::discover()?.split()?;
            for (label, names) in [
                ("test (held-out + novel)", split.test.clone()),
                ("train objects, new views", split.train.clone()),
            ] {
                let sources = load(&names, &[])?;
                println!("{label}: {} objects", sources.len());
                for r in evaluate_esm(
                    generator,
                    rolls.or(1),
                    &view_cfg,
                    &sources,
                    views,
                    7,
                    &device,
                )? {
                    println!(
                        "  {:>8} {:>8}: ESM {:.4}, coverage {:.4}, empty {:.1}%, colliding {:.1}% over {} views",
                        r.category,
                        r.task,
                        r.esm,
                        r.coverage,
                        100.0 * r.empty,
                        100.0 * r.colliding,
                        r.views
                    );
                }
            }
            Ok(())
        }
    }
}
