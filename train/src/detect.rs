//! `detect`: the whole pipeline on a cloud file with the shipped weights — ranked grasps as
//! `tograsp.grasps/v1` JSON and a picture of them on the cloud.

use crate::draw::{heat_color, Camera, Canvas, Rgb};
use anyhow::{Context, Result};
use burn::tensor::Device;
use nalgebra::UnitQuaternion;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tograsp_core::api::{
    object_points, ApproachRequest, BoxRequest, IsolateRequest, IsolationReport,
};
use tograsp_core::grasp::json::GraspSet;
use tograsp_core::grasp::{panda, transform_points, ApproachCone, Task};
use tograsp_core::io::units::{Units, UnitsCheck, UnitsHint};
use tograsp_core::io::{parse_cloud, ParseLimits, ParsedCloud};
use tograsp_core::nets::affordance::AffordanceNetConfig;
use tograsp_core::pipeline::{
    depth_search_from_mm, detect_among, heat_column, DetectOptions, Detection, FineRanking,
    ModelConfig, Models, VisualScore, Weights,
};
use tograsp_core::preprocess::{Isolation, StraysReport};
use tograsp_core::presence::Presence;
use tograsp_core::PointCloud;

/// Where the shipped weights are, relative to the repository root.
pub const MODELS_DIR: &str = "static/models";

/// The shipped lite weights as they were in [`MODELS_DIR`] when this binary was built (cargo
/// rebuilds it when they change), so that `detect` runs from any folder without the repository:
/// the IEN, the evaluator, the affordance network and Baseline1's VAE.
pub fn shipped_weights() -> Weights {
    Weights {
        ien: include_bytes!("../../static/models/ien-lite.bpk").to_vec(),
        evaluator: include_bytes!("../../static/models/evaluator-lite.bpk").to_vec(),
        affordance: Some(include_bytes!("../../static/models/affordance-lite.bpk").to_vec()),
        cvae: Some(include_bytes!("../../static/models/cvae-lite.bpk").to_vec()),
    }
}

/// The lite networks from `dir` (see [`load_models`]), or the shipped ones built into this
/// binary ([`shipped_weights`]) when `dir` is `None`; with the words that say which, for a
/// command's output.
pub fn load_models_or_shipped(dir: Option<&Path>, device: &Device) -> Result<(Models, String)> {
    match dir {
        Some(dir) => Ok((load_models(dir, device)?, dir.display().to_string())),
        None => Ok((
            Models::from_bytes(ModelConfig::lite(), shipped_weights(), device.clone())?,
            format!("built in ({MODELS_DIR} when this binary was built)"),
        )),
    }
}

/// Load the shipped lite weights from `dir`: `ien-lite.bpk`, `evaluator-lite.bpk` and, when
/// present, `affordance-lite.bpk` (without it grasps are ranked by `S_C` alone).
pub fn load_models(dir: &Path, device: &Device) -> Result<Models> {
    Ok(Models::from_bytes(
        ModelConfig::lite(),
        Weights::read_dir(dir)?,
        device.clone(),
    )?)
}

/// The sensor-noise options of the commands that paint heatmaps (`detect`, `eval-real`,
/// `eval-affordance`): see [`tograsp_core::nets::affordance::SensorNoise`].
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct SensorNoiseArgs {
    /// Sensor noise σ in millimetres added to the affordance network's input (0: none; for a
    /// camera smoother than the training renders); default the config's (what detection uses).
    #[arg(long)]
    pub sensor_noise_mm: Option<f32>,
    /// Noisy copies averaged per heatmap; default the config's.
    #[arg(long)]
    pub noise_passes: Option<usize>,
}

impl SensorNoiseArgs {
    /// `cfg` with these options applied.
    pub fn apply(&self, cfg: AffordanceNetConfig) -> AffordanceNetConfig {
        cfg.with_sensor_noise(self.sensor_noise_mm, self.noise_passes)
    }
}

/// The fine ranking's options of the commands that rank by `S_F` (`detect`, `eval-real`,
/// `report`): see [`FineRanking`]. Each defaults to the pipeline's.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct FineArgs {
    /// Weight α₁ of the evaluator's score `S_C` in the fine ranking [default: 0.5].
    #[arg(long)]
    pub alpha_coarse: Option<f32>,
    /// Weight α₂ of the vision-guided score `S_V` in the fine ranking [default: 0.5].
    #[arg(long)]
    pub alpha_visual: Option<f32>,
    /// `S_V = exp(−d / falloff)`, `d` the distance from a grasp's middle point to the task's
    /// hottest points: the distance in millimetres at which `S_V` has fallen to 0.37 [default: 20].
    #[arg(long)]
    pub falloff_mm: Option<f32>,
    /// What `S_V` measures: `nearest`, the paper's (the distance from a grasp's middle point
    /// to the task's hottest points), or `held`, the mean heat between the pads (not in the
    /// paper; `--falloff-mm` does not apply) [default: nearest].
    #[arg(long)]
    pub visual_score: Option<VisualScore>,
}

impl FineArgs {
    /// The fine ranking with these options.
    pub fn ranking(&self) -> Result<FineRanking> {
        let d = FineRanking::default();
        let r = FineRanking {
            alpha_coarse: self.alpha_coarse.unwrap_or(d.alpha_coarse),
            alpha_visual: self.alpha_visual.unwrap_or(d.alpha_visual),
            falloff: self.falloff_mm.map_or(d.falloff, |mm| mm / 1000.0),
            visual: self.visual_score.unwrap_or(d.visual),
            ..d
        };
        r.check()
            .map_err(|e| anyhow::anyhow!("fine ranking options: {e}"))?;
        Ok(r)
    }
}

/// `--depth-search-mm` of the commands that detect (`detect`, `eval-real`, `report`): see
/// [`DetectOptions::depth_search`].
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct DepthSearchArgs {
    /// How far (mm) each proposal the geometric checks would drop may move along its approach
    /// axis, either way, to a depth they keep (0: off, the generator's depths as they are)
    /// [default: 20].
    #[arg(long)]
    pub depth_search_mm: Option<f32>,
}

impl DepthSearchArgs {
    /// The reach in metres, the pipeline's default unless given; an error outside
    /// 0..=[`tograsp_core::pipeline::MAX_DEPTH_SEARCH`] ([`depth_search_from_mm`]).
    pub fn get(&self) -> Result<f32> {
        let Some(mm) = self.depth_search_mm else {
            return Ok(DetectOptions::default().depth_search);
        };
        depth_search_from_mm(mm).map_err(|e| anyhow::anyhow!("--depth-search-mm {e}"))
    }
}

/// `--rolls`, test-time camera roll, of the commands that propose grasps (`detect`, `eval-real`,
/// `bench-pipeline`, `eval-ien`): see [`tograsp_core::preprocess::roll`].
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct RollsArgs {
    /// Propose on this many copies of the cloud turned about the camera's optical axis
    /// (`360°/rolls` apart) and pool the proposals (1: the cloud as it is). Default: the
    /// pipeline's (2) for `detect`, `eval-real` and `bench-pipeline`, 1 for `eval-ien` (the paper's protocol).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=tograsp_core::preprocess::roll::MAX_ROLLS as u64))]
    pub rolls: Option<u64>,
}

impl RollsArgs {
    /// The number of rolled copies, `default` unless given.
    pub fn or(&self, default: usize) -> usize {
        self.rolls.map_or(default, |r| r as usize)
    }

    /// The number of rolled copies, the pipeline's default unless given.
    pub fn get(&self) -> usize {
        self.or(tograsp_core::pipeline::DetectOptions::default().rolls)
    }
}

/// `--isolate` and its options, of `detect`: the object isolated in a scene first
/// ([`tograsp_core::preprocess::isolate`](mod@tograsp_core::preprocess::isolate)), as a request's `"isolate"` asks.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct IsolateArgs {
    /// The cloud is a scene, not one object: take the table top away and keep the largest
    /// cluster of what is left before detecting.
    #[arg(long)]
    pub isolate: bool,
    /// Without `--isolate`, keep the cloud's stray clusters in (small clumps 40 mm or more from
    /// the object, under 5% of its points: flying pixels, specks of the background); by default
    /// they are left out of what the networks see, and kept as obstacles.
    #[arg(long, conflicts_with = "isolate")]
    pub keep_strays: bool,
    /// Planes to take away, most populous first (2: a wall behind the table too) [default: 1].
    #[arg(long, requires = "isolate")]
    pub planes: Option<usize>,
    /// Points this close to each other (mm) are one object [default: 20].
    #[arg(long, requires = "isolate")]
    pub gap_mm: Option<f32>,
    /// Keep the cluster nearest this point instead of the largest: "x,y,z" in the cloud's frame,
    /// metres ("0,0,0" in a camera's frame: the object nearest the camera).
    #[arg(long, requires = "isolate", value_parser = parse_floats::<3>, allow_hyphen_values = true)]
    pub near: Option<[f32; 3]>,
    /// Keep only the points inside this box first: "x0,y0,z0,x1,y1,z1" (its low and high
    /// corners, metres).
    #[arg(long, requires = "isolate", value_parser = parse_floats::<6>, allow_hyphen_values = true)]
    pub within: Option<[f32; 6]>,
}

/// `N` comma-separated numbers.
fn parse_floats<const N: usize>(text: &str) -> Result<[f32; N], String> {
    let v: Vec<f32> = text
        .split(',')
        .map(|t| t.trim().parse::<f32>().map_err(|e| format!("{t:?}: {e}")))
        .collect::<Result<_, _>>()?;
    v.try_into()
        .map_err(|v: Vec<f32>| format!("{N} comma-separated numbers, not {}", v.len()))
}

impl IsolateArgs {
    /// The isolation asked for (`None` without `--isolate`), checked as a request's is.
    pub fn get(&self) -> Result<Option<Isolation>> {
        if !self.isolate {
            return Ok(None);
        }
        let defaults = IsolateRequest::default();
        let request = IsolateRequest {
            planes: self.planes.unwrap_or(defaults.planes),
            gap_mm: self.gap_mm.unwrap_or(defaults.gap_mm),
            near: self.near,
            within: self.within.map(|b| BoxRequest {
                min: [b[0], b[1], b[2]],
                max: [b[3], b[4], b[5]],
            }),
            ..defaults
        };
        Ok(Some(request.isolation()?))
    }
}

/// `--approach` and `--approach-deg` of `detect`: only grasps that approach within a cone, as a
/// request's `"approach"` asks ([`tograsp_core::grasp::approach`]).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ApproachArgs {
    /// Keep only grasps whose approach axis lies within `--approach-deg` of this direction:
    /// "x,y,z" in the cloud's frame ("0,0,1" in a camera's frame: coming in the way the
    /// camera looks).
    #[arg(long, value_parser = parse_floats::<3>, allow_hyphen_values = true)]
    pub approach: Option<[f32; 3]>,
    /// The approach cone's half-angle in degrees, (0, 180] [default: 90].
    #[arg(long, requires = "approach")]
    pub approach_deg: Option<f32>,
}

impl ApproachArgs {
    /// The cone asked for (`None` without `--approach`), checked as a request's is.
    pub fn get(&self) -> Result<Option<ApproachCone>> {
        let Some(direction) = self.approach else {
            return Ok(None);
        };
        let request = ApproachRequest {
            direction,
            max_angle_deg: self
                .approach_deg
                .unwrap_or(ApproachRequest::default().max_angle_deg),
        };
        Ok(Some(request.cone()?))
    }
}

/// `--generator` of the commands that detect (`detect`, `eval-real`).
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct GeneratorArgs {
    /// The network that proposes the candidates: `ien` (the paper's method) or `vae`
    /// (Baseline1's conditional VAE, `cvae-lite.bpk` in the weights folder).
    #[arg(long, default_value = "ien")]
    pub generator: tograsp_core::pipeline::Generator,
}

/// What a detect run produced.
pub struct DetectReport {
    /// The detection.
    pub detection: Detection,
    /// Points read from the file.
    pub read: usize,
    /// Seconds the pipeline took (parse excluded).
    pub seconds: f64,
    /// The JSON written.
    pub json: PathBuf,
    /// The picture written.
    pub picture: PathBuf,
    /// What isolating the object did, when asked.
    pub isolation: Option<IsolationReport>,
    /// The stray clusters left out, when there were any (without `--isolate`).
    pub strays: Option<StraysReport>,
    /// Whether the cloud, in metres, is too big to be a depth camera's frame (other units?).
    pub units_hint: Option<UnitsHint>,
    /// Whether the cloud, scaled from other units, is too small to be an object (in metres
    /// already?): the warning's words.
    pub too_small: Option<String>,
    /// The heatmap's reading of which tasks the cloud affords (none without an affordance
    /// network).
    pub presence: Option<Presence>,
}

/// The cloud file at `path`, read and parsed in any format `detect` takes (the file's name breaks
/// ties between formats), with the default limits.
pub fn read_cloud(path: &Path) -> Result<ParsedCloud> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let name = path.file_name().and_then(|n| n.to_str());
    parse_cloud(&bytes, name, &ParseLimits::default())
        .with_context(|| format!("parsing {}", path.display()))
}

/// Run detection on the cloud file at `cloud`, its coordinates in `units` (on the object
/// `isolation` isolates in it, when given; else on the cloud less its strays, unless
/// `keep_strays`: [`object_points`]) and write `grasps.json` and `detect.png` to `out`; the
/// grasps and the picture are in metres.
pub fn run_detect(
    cloud: &Path,
    units: Units,
    opts: &DetectOptions,
    (isolation, keep_strays): (Option<&Isolation>, bool),
    models: &Models,
    out: &Path,
) -> Result<DetectReport> {
    let mut parsed = read_cloud(cloud)?;
    let UnitsCheck {
        too_big: units_hint,
        too_small,
    } = units.read(&mut parsed.cloud.points);
    let name = cloud.file_name().and_then(|n| n.to_str());
    let t = Instant::now();
    let look_at_scene = isolation.is_some();
    let found = object_points(parsed.cloud.points.clone(), isolation, keep_strays)?;
    let object = PointCloud::from_points(found.object);
    let detection =
        tograsp_core::nets::block_on(detect_among(models, &object, &found.obstacles, opts))?;
    let seconds = t.elapsed().as_secs_f64();
    let presence = detection.presence(opts.task);
    std::fs::create_dir_all(out)?;
    let json = out.join("grasps.json");
    std::fs::write(
        &json,
        GraspSet::from_grasps(&detection.grasps, None, None).to_json(),
    )?;
    let picture = out.join("detect.png");
    // A scene as its camera saw it (the table below, the object in front); one object from a
    // little above and to the side of the camera, where its shape shows better.
    let look = if look_at_scene {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_euler_angles(-0.5, 0.45, 0.0)
    };
    draw(
        &parsed.cloud.points,
        &detection,
        opts.task,
        look,
        name.unwrap_or("cloud"),
        &picture,
    )?;
    Ok(DetectReport {
        detection,
        read: parsed.cloud.len(),
        seconds,
        json,
        picture,
        isolation: found.isolation,
        strays: found.strays,
        units_hint,
        too_small,
        presence,
    })
}

/// Draw `points` and `d`'s grasps for `task`, seen from the camera turned by `look`, framed on
/// the networks' points.
fn draw(
    points: &[[f32; 3]],
    d: &Detection,
    task: Task,
    look: UnitQuaternion<f32>,
    name: &str,
    png: &Path,
) -> Result<()> {
    let size = 560u32;
    let segs: Vec<Vec<[[f32; 3]; 2]>> = d
        .grasps
        .iter()
        .map(|g| {
            panda::wireframe(g.width)
                .iter()
                .map(|s| transform_points(&g.pose, s))
                .collect()
        })
        .collect();
    let cam = Camera::framing(&d.sampled, look, size);
    let mut c =
        Canvas::new(size, size + 40, [250, 250, 252]).ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let step = (points.len() / 20_000).max(1);
    let pts: Vec<[f32; 3]> = points.iter().step_by(step).copied().collect();
    c.points(&cam, &pts, &[[170, 170, 180]], 1.0);
    // The network's points, coloured by the task's heatmap when there is one.
    if let Some(h) = &d.heat {
        let cols: Vec<Rgb> = heat_column(h, task)
            .iter()
            .map(|&v| heat_color(v))
            .collect();
        c.points(&cam, &d.sampled, &cols, 1.6);
    }
    // Worst first, so the best grasp is drawn on top; colour = rank (red is best).
    let k = segs.len().max(2) - 1;
    for (r, s) in segs.iter().enumerate().rev() {
        let col: Rgb = heat_color(1.0 - r as f32 / k as f32);
        c.segments(&cam, s, col, if r == 0 { 3.0 } else { 1.8 });
    }
    c.text(
        8.0,
        size as f32 + 8.0,
        &format!(
            "{name}  task {task}  best {} (red = best), score {:.2}{}",
            d.grasps.len(),
            d.grasps.first().map_or(0.0, |g| g.score),
            if d.heat.is_some() {
                "  cloud: heatmap"
            } else {
                ""
            }
        ),
        1.5,
        [30, 30, 40],
    );
    c.save_png(png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        fine: FineArgs,
    }

    fn ranking(args: &[&str]) -> Result<FineRanking> {
        let cli = Cli::try_parse_from(std::iter::once("t").chain(args.iter().copied()))?;
        cli.fine.ranking()
    }

    #[test]
    fn fine_options_default_to_the_pipeline_and_refuse_nonsense() {
        assert_eq!(ranking(&[]).unwrap(), FineRanking::default());
        let r = ranking(&["--falloff-mm", "5", "--alpha-visual", "0.8"]).unwrap();
        assert!((r.falloff - 0.005).abs() < 1e-7, "{}", r.falloff);
        assert_eq!(r.alpha_visual, 0.8);
        assert_eq!(r.alpha_coarse, FineRanking::default().alpha_coarse);
        assert_eq!(r.visual, VisualScore::Nearest, "the paper's S_V by default");
        let held = ranking(&["--visual-score", "held"]).unwrap();
        assert_eq!(held.visual, VisualScore::Held);
        for bad in [
            &["--visual-score", "closest"][..],
            &["--falloff-mm", "0"],
            &["--falloff-mm", "NaN"],
            &["--alpha-coarse", "-1"],
            &["--alpha-visual", "inf"],
        ] {
            assert!(ranking(bad).is_err(), "{bad:?} accepted");
        }
    }
}
