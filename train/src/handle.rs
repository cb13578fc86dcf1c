//! A mug's handle in a real capture, found by geometry: the real captures have no labels, and the
//! paper's goal on them ("task `grasp` puts the best grasps on the handle") needs one to be
//! measured rather than looked at.
//!
//! A mug's body is a cylinder, so seen along its axis its points lie on a circle. [`find_handle`]
//! tries the cloud's principal axes and the camera's axes as that axis, fits a circle to the
//! projected points by RANSAC (radius 2–7 cm, inliers within 3 mm) and keeps the axis with the most
//! inliers, then searches tilts of up to 15° around it. The handle is what sticks out of the body: points more than [`HANDLE_MARGIN`] outside
//! the circle, within the body's height. [`HandleScores`] then says how a detection treats it:
//! whether the best grasp holds the handle, how many of the kept ones do, and how well the task's
//! heat separates handle from body (ROC-AUC over the network's points). Each row also says how
//! many candidates the geometric checks dropped, and why (`pipeline::Fit`): a generator can place
//! its grasps well on rendered views and still miss a real capture.

use nalgebra::{Matrix3, Vector2, Vector3};
use std::path::{Path, PathBuf};
use tograsp_core::grasp::{middle_point, panda, transform_points, Task};
use tograsp_core::metrics::affordance::roc_auc;
use tograsp_core::nets::block_on;
use tograsp_core::pipeline::{
    coarse_scores, heat_column, hottest, propose, rank_scored, view_heat, CandidateCounts,
    DetectOptions, Detection, FineRanking, Fit, Models, Prepared, ScoreParts, VisualScore,
};
use tograsp_core::preprocess::descriptors::principal_axes;
use tograsp_core::preprocess::KdTree;
use tograsp_core::rng::SplitMix64;

/// How far outside the body's circle a point must lie to be the handle (metres).
pub const HANDLE_MARGIN: f32 = 0.008;
/// Share of the points that must lie on the body's circle (the real mugs: 87–95%).
const MIN_ON_BODY: f32 = 0.6;
/// How far outside the body a handle may reach (metres).
pub const HANDLE_REACH: f32 = 0.05;
/// Inlier band of the circle fit (metres).
const INLIER: f32 = 0.003;
/// 10° bins of the body's circle its points must reach (a side view shows about 180°).
const MIN_ARC_BINS: usize = 10;
/// Radii a mug's body may have (metres).
const RADIUS: (f32, f32) = (0.02, 0.07);
/// A grasp holds the handle when the cloud point nearest its middle point is a handle point no
/// further than this (metres).
pub const HOLD_DISTANCE: f32 = 0.02;

/// The body's fitted cylinder and the handle's points.
#[derive(Debug, Clone)]
pub struct Handle {
    /// The body's axis (unit).
    pub axis: Vector3<f32>,
    /// The body's radius (metres).
    pub radius: f32,
    /// Share of the (fitting) points on the body's circle, less those well inside it.
    pub inliers: f32,
    /// Per input point: part of the handle.
    pub mask: Vec<bool>,
}

impl Handle {
    /// Handle points.
    pub fn count(&self) -> usize {
        self.mask.iter().filter(|&&m| m).count()
    }
}

/// The handle of the mug in `points` (metres), or `None` when no axis gives a mug-sized circle
/// holding most of the points, or nothing sticks out of it (between 0.5% and 30% of the points
/// must, and hardly any further than [`HANDLE_REACH`]).
pub fn find_handle(points: &[[f32; 3]]) -> Option<Handle> {
    if points.len() < 50 || !points.iter().flatten().all(|v| v.is_finite()) {
        return None;
    }
    let finite: Vec<Vector3<f32>> = points.iter().map(|p| Vector3::from(*p)).collect();
    let mut axes = vec![Vector3::x(), Vector3::y(), Vector3::z()];
    axes.extend(principal_axes(points).map_or(Vec::new(), |(_, a)| a.to_vec()));
    // Fit on at most 4,000 points; label every point.
    let step = (finite.len() / 4000).max(1);
    let fit_pts: Vec<Vector3<f32>> = finite.iter().step_by(step).copied().collect();
    let (coarse, ..) = axes
        .iter()
        .filter_map(|a| fit_circle(&fit_pts, a, 1000).map(|(c, r, n)| (*a, c, r, n)))
        .max_by_key(|f| f.3)?;
    // A mug stands a little tilted to the camera: search tilts of up to 15° around that axis.
    let (tu, tv) = basis(&coarse);
    let tilts = (-5..=5).flat_map(|i| (-5..=5).map(move |j| (i as f32, j as f32)));
    let (axis, centre, radius, inliers) = tilts
        .map(|(i, j)| (coarse + tu * (i * 0.052) + tv * (j * 0.052)).normalize())
        .filter_map(|a| fit_circle(&fit_pts, &a, 300).map(|(c, r, n)| (a, c, r, n)))
        .max_by_key(|f| f.3)?;
    let (u, v) = basis(&axis);
    let along: Vec<f32> = finite.iter().map(|p| p.dot(&axis)).collect();
    let radial: Vec<f32> = finite
        .iter()
        .map(|p| (Vector2::new(p.dot(&u), p.dot(&v)) - centre).norm())
        .collect();
    let on_body: Vec<f32> = along
        .iter()
        .zip(&radial)
        .filter(|(_, r)| (**r - radius).abs() < INLIER)
        .map(|(a, _)| *a)
        .collect();
    let lo = on_body.iter().copied().fold(f32::INFINITY, f32::min) - 0.005;
    let hi = on_body.iter().copied().fold(f32::NEG_INFINITY, f32::max) + 0.005;
    // A handle reaches at most a few centimetres out; a cloud with much beyond that is not a
    // lone mug (or the fit found some other curve, such as a curved knife blade).
    let reach = radius + HANDLE_REACH;
    if radial.iter().filter(|&&r| r > reach).count() * 50 > finite.len() {
        return None;
    }
    let mask: Vec<bool> = along
        .iter()
        .zip(&radial)
        .map(|(a, r)| (radius + HANDLE_MARGIN..=reach).contains(r) && (lo..=hi).contains(a))
        .collect();
    let handle = Handle {
        axis,
        radius,
        inliers: inliers as f32 / fit_pts.len() as f32,
        mask,
    };
    let share = handle.count() as f32 / points.len() as f32;
    ((0.005..=0.3).contains(&share) && handle.inliers >= MIN_ON_BODY).then_some(handle)
}

/// Two unit vectors completing `axis` to an orthonormal frame.
fn basis(axis: &Vector3<f32>) -> (Vector3<f32>, Vector3<f32>) {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = axis.cross(&helper).normalize();
    (u, axis.cross(&u))
}

/// RANSAC circle of the points projected along `axis`: centre, radius, and its score (points on
/// the circle less points well inside it).
fn fit_circle(
    points: &[Vector3<f32>],
    axis: &Vector3<f32>,
    tries: usize,
) -> Option<(Vector2<f32>, f32, usize)> {
    let (u, v) = basis(axis);
    let flat: Vec<Vector2<f32>> = points
        .iter()
        .map(|p| Vector2::new(p.dot(&u), p.dot(&v)))
        .collect();
    let mut rng = SplitMix64::new(11);
    let mut best: Option<(Vector2<f32>, f32, usize)> = None;
    for _ in 0..tries {
        let [a, b, c] = [0; 3].map(|_| flat[rng.below(flat.len())]);
        let Some((centre, r)) = circumcircle(a, b, c) else {
            continue;
        };
        if !(RADIUS.0..=RADIUS.1).contains(&r) {
            continue;
        }
        let on: Vec<&Vector2<f32>> = flat
            .iter()
            .filter(|p| ((*p - centre).norm() - r).abs() < INLIER)
            .collect();
        // Seen along its axis a cylinder is a thin ring, not a filled disc: points well inside
        // the circle count against it (a flat object's outline is filled).
        let inside = flat
            .iter()
            .filter(|p| (*p - centre).norm() < r - 2.0 * INLIER)
            .count();
        let score = on.len().saturating_sub(inside);
        if best.is_some_and(|b| score <= b.2) {
            continue;
        }
        // A body seen from one side shows a wide arc of its circle; a flat or straight object
        // (a knife, a box's face) lies on a short arc of a large circle at best.
        let mut bins = [false; 36];
        for p in &on {
            let a = (p.y - centre.y).atan2(p.x - centre.x);
            let k = ((a + std::f32::consts::PI) / std::f32::consts::TAU * 36.0) as usize;
            bins[k.min(35)] = true;
        }
        if bins.iter().filter(|&&b| b).count() >= MIN_ARC_BINS {
            best = Some((centre, r, score));
        }
    }
    // Refine the winner by least squares on its inliers (Kåsa fit), twice.
    let (mut centre, mut r, score) = best?;
    for _ in 0..2 {
        let on: Vec<Vector2<f32>> = flat
            .iter()
            .filter(|p| ((*p - centre).norm() - r).abs() < INLIER)
            .copied()
            .collect();
        match least_squares_circle(&on) {
            Some((c, rr)) if (RADIUS.0..=RADIUS.1).contains(&rr) => (centre, r) = (c, rr),
            _ => break,
        }
    }
    Some((centre, r, score))
}

/// The algebraic least-squares circle through `points`: solve `2cx·x + 2cy·y + k = x² + y²`.
fn least_squares_circle(points: &[Vector2<f32>]) -> Option<(Vector2<f32>, f32)> {
    if points.len() < 3 {
        return None;
    }
    let (mut ata, mut atb) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
    for p in points {
        let row = Vector3::new(2.0 * f64::from(p.x), 2.0 * f64::from(p.y), 1.0);
        ata += row * row.transpose();
        atb += row * f64::from(p.norm_squared());
    }
    let sol = ata.lu().solve(&atb)?;
    let r2 = sol.z + sol.x * sol.x + sol.y * sol.y;
    (r2 > 0.0).then(|| (Vector2::new(sol.x as f32, sol.y as f32), r2.sqrt() as f32))
}

/// The circle through three points, if they are not (nearly) collinear.
fn circumcircle(a: Vector2<f32>, b: Vector2<f32>, c: Vector2<f32>) -> Option<(Vector2<f32>, f32)> {
    let d = 2.0 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
    if d.abs() < 1e-9 {
        return None;
    }
    let (a2, b2, c2) = (a.norm_squared(), b.norm_squared(), c.norm_squared());
    let centre = Vector2::new(
        (a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
        (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d,
    );
    Some((centre, (a - centre).norm()))
}

/// The file `eval-real` and the report draw capture `name`'s handle into (`handle-<stem>.png`).
pub fn picture_file(name: &str) -> String {
    capture_png("handle", name)
}

/// `<what>-<stem of name>.png`: the picture files of one capture.
fn capture_png(what: &str, name: &str) -> String {
    format!("{what}-{}.png", name.split('.').next().unwrap_or(name))
}

/// Draw `points` with the handle's in red (a check that the geometry found the handle).
pub fn draw_handle(
    points: &[[f32; 3]],
    handle: &Handle,
    title: &str,
    png: &Path,
) -> anyhow::Result<()> {
    let size = 420;
    let (mut c, _) = capture_canvas(
        points,
        handle,
        size,
        30,
        [[220, 40, 40], [150, 160, 180]],
        1.2,
    )?;
    c.text(8.0, size as f32 + 6.0, title, 1.5, [30, 30, 40]);
    c.save_png(png)
}

/// A `size`-pixel square view of `points` (and `below` pixels under it for text), seen from a
/// little above and to the side, the handle's points in `colors[0]` and the rest in `colors[1]`.
fn capture_canvas(
    points: &[[f32; 3]],
    handle: &Handle,
    size: u32,
    below: u32,
    colors: [crate::draw::Rgb; 2],
    radius: f32,
) -> anyhow::Result<(crate::draw::Canvas, crate::draw::Camera)> {
    use crate::draw::{Camera, Canvas, Rgb};
    let cam = Camera::framing(
        points,
        nalgebra::UnitQuaternion::from_euler_angles(-0.5, 0.45, 0.0),
        size,
    );
    let mut c = Canvas::new(size, size + below, [250, 250, 252])
        .ok_or_else(|| anyhow::anyhow!("canvas"))?;
    let cols: Vec<Rgb> = handle
        .mask
        .iter()
        .map(|&m| if m { colors[0] } else { colors[1] })
        .collect();
    c.points(&cam, points, &cols, radius);
    Ok((c, cam))
}

/// The file `eval-real` draws capture `name`'s proposals into (`proposals-<stem>.png`).
pub fn proposals_file(name: &str) -> String {
    capture_png("proposals", name)
}

/// Proposals of each kind [`draw_proposals`] draws at most (evenly spaced in the list).
const DRAWN_PER_FIT: usize = 40;

/// Draw `points` (the handle's in orange) with the generator's proposals `poses` (the cloud's
/// frame), each as its closing line, coloured by what the geometric checks made of them
/// (`fits`): kept green, closing on nothing blue, colliding magenta. This is where a generator
/// that misses the handle shows whether it proposed there at all.
pub fn draw_proposals(
    points: &[[f32; 3]],
    handle: &Handle,
    poses: &[nalgebra::Isometry3<f32>],
    fits: &[Fit],
    title: &str,
    png: &Path,
) -> anyhow::Result<()> {
    use crate::draw::Rgb;
    let size = 520;
    let (mut c, cam) = capture_canvas(
        points,
        handle,
        size,
        64,
        [[240, 150, 40], [170, 175, 190]],
        1.0,
    )?;
    // Drawn in this order, so the kept ones lie on top.
    let kinds: [(&str, Rgb); 3] = [
        ("blue: empty", [60, 120, 230]),
        ("magenta: colliding", [200, 40, 160]),
        ("green: kept", [30, 160, 60]),
    ];
    let kind = |f: &Fit| match f {
        Fit::Empty => 0,
        Fit::Colliding => 1,
        Fit::Kept { .. } => 2,
    };
    let mut legend = Vec::new();
    for (k, (label, col)) in kinds.into_iter().enumerate() {
        let these: Vec<&nalgebra::Isometry3<f32>> = poses
            .iter()
            .zip(fits)
            .filter(|(_, f)| kind(f) == k)
            .map(|(p, _)| p)
            .collect();
        let step = these.len().div_ceil(DRAWN_PER_FIT).max(1);
        for pose in these.iter().step_by(step) {
            c.segments(&cam, &closing_lines(pose), col, 1.4);
        }
        legend.push(format!("{label} {}", these.len()));
    }
    c.text(8.0, size as f32 + 6.0, title, 1.5, [30, 30, 40]);
    c.text(
        8.0,
        size as f32 + 26.0,
        &legend.join(", "),
        1.3,
        [30, 30, 40],
    );
    c.text(
        8.0,
        size as f32 + 44.0,
        &format!("({DRAWN_PER_FIT} of each drawn at most)"),
        1.3,
        [30, 30, 40],
    );
    c.save_png(png)
}

/// A grasp drawn small enough to see where it closes: the line between its open pads through
/// its middle point, and a 2 cm stub towards the palm.
fn closing_lines(pose: &nalgebra::Isometry3<f32>) -> [[[f32; 3]; 2]; 2] {
    let [_, _, z] = panda::MIDDLE_POINT;
    let h = panda::MAX_WIDTH * 0.5;
    let local = [
        [[-h, 0.0, z], [h, 0.0, z]],
        [[0.0, 0.0, z], [0.0, 0.0, z - 0.02]],
    ];
    local.map(|s| transform_points(pose, &s))
}

/// How one detection treats the handle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandleScores {
    /// The best grasp holds the handle.
    pub best_on_handle: bool,
    /// Of the [`TOP`] best grasps, those holding the handle.
    pub top_on_handle: usize,
    /// Of every ranked grasp (the candidates that survive the geometric checks, and with the fine
    /// ranking the evaluator's `S_C` threshold), those holding the handle.
    pub ranked_on_handle: usize,
    /// Grasps ranked.
    pub ranked: usize,
    /// The best-ranked grasp on the handle; `None` when no ranked grasp holds the handle. How far
    /// the ranking passed over the handle where the best grasp misses it.
    pub first_on_handle: Option<FirstOnHandle>,
    /// The best grasp's scores (`None` when nothing was ranked).
    pub best: Option<ScoreParts>,
    /// ROC-AUC of the task's heat for "handle" over the network's points (`None` without a
    /// heatmap).
    pub heat_auc: Option<f64>,
    /// Share of the task's [`HOT_POINTS`] hottest points that are handle points: where `S_V`
    /// pulls the grasps (`None` without a heatmap).
    pub hot_on_handle: Option<f64>,
}

/// The best-ranked grasp that holds the handle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOnHandle {
    /// Its rank (1 is the best).
    pub rank: usize,
    /// Its ranking score (`S_F` or `S_C`, as ranked).
    pub score: f32,
    /// The best grasp's ranking score.
    pub best_score: f32,
    /// Its `S_C` and `S_V`.
    pub parts: ScoreParts,
}

/// The hottest points [`HandleScores::hot_on_handle`] looks at: the fine ranking's default
/// `top_points` (the paper's 100).
pub const HOT_POINTS: usize = tograsp_core::pipeline::TOP_POINTS;

/// The best grasps [`HandleScores::top_on_handle`] counts.
pub const TOP: usize = 10;

/// A capture's cloud with its handle, indexed once for the questions asked of it.
pub struct HandleProbe<'a> {
    tree: KdTree<'a>,
    handle: &'a Handle,
}

impl<'a> HandleProbe<'a> {
    /// Index `points` (the cloud `handle` was found in).
    pub fn new(points: &'a [[f32; 3]], handle: &'a Handle) -> Self {
        Self {
            tree: KdTree::new(points),
            handle,
        }
    }

    /// Whether the cloud point nearest `p` is a handle point within `reach`.
    fn nearest_on_handle(&self, p: &[f32; 3], reach: f32) -> bool {
        self.tree
            .nearest(p, 1)
            .first()
            .is_some_and(|&(i, dist)| self.handle.mask[i] && dist.sqrt() <= reach)
    }

    /// Whether a grasp whose middle point is `p` (the cloud's frame) holds the handle.
    pub fn holds(&self, p: &[f32; 3]) -> bool {
        self.nearest_on_handle(p, HOLD_DISTANCE)
    }
}

/// Score detection `d` (task `task`; every ranked grasp kept) of the probe's cloud against its
/// handle.
pub fn score_handle(probe: &HandleProbe<'_>, d: &Detection, task: Task) -> HandleScores {
    let on: Vec<bool> = d
        .grasps
        .iter()
        .map(|g| probe.holds(&g.middle_point()))
        .collect();
    let heat = d.heat.as_ref().map(|h| {
        let col = heat_column(h, task);
        let truth: Vec<bool> = d.sampled[..col.len()]
            .iter()
            .map(|p| probe.nearest_on_handle(p, f32::INFINITY))
            .collect();
        let hot = hottest(&col, HOT_POINTS);
        let hot = hot.iter().filter(|&&i| truth[i]).count() as f64 / hot.len().max(1) as f64;
        (roc_auc(&truth, &col), hot)
    });
    let count = |v: &[bool]| v.iter().filter(|&&o| o).count();
    HandleScores {
        best_on_handle: on.first().copied().unwrap_or(false),
        top_on_handle: count(&on[..on.len().min(TOP)]),
        ranked_on_handle: count(&on),
        ranked: on.len(),
        first_on_handle: on.iter().position(|&o| o).map(|i| FirstOnHandle {
            rank: i + 1,
            score: d.grasps[i].score,
            best_score: d.grasps.first().map_or(0.0, |g| g.score),
            parts: d.parts[i],
        }),
        best: d.parts.first().copied(),
        heat_auc: heat.map(|h| h.0),
        hot_on_handle: heat.map(|h| h.1),
    }
}

/// One real capture's row: its handle and how the fine ranking and the evaluator alone treat it.
#[derive(Debug, Clone)]
pub struct RealMugRow {
    /// File name.
    pub name: String,
    /// Points read.
    pub points: usize,
    /// Handle points found.
    pub handle_points: usize,
    /// The body's radius (metres) and the share of points on its circle.
    pub body: (f32, f32),
    /// The `S_V` of the fine ranking asked for.
    pub visual: VisualScore,
    /// With the fine ranking (`S_F`) asked for.
    pub fine: HandleScores,
    /// With the same fine ranking and each other `S_V` (in [`VisualScore::ALL`] order), on the
    /// same candidates: which `S_V` puts the grasps on the handle.
    pub other_visual: Vec<(VisualScore, HandleScores)>,
    /// With the evaluator alone (`S_C`, Baseline2).
    pub coarse: HandleScores,
    /// The candidates, and those the geometric checks dropped as closing on nothing or colliding.
    pub candidates: CandidateCounts,
    /// The same for the candidates that hold the handle (their middle point within
    /// [`HOLD_DISTANCE`] of a handle point): whether a generator that misses the handle never
    /// proposes it or proposes it and loses it to the checks.
    pub on_handle: CandidateCounts,
}

/// Detect task `grasp` on each cloud file in `clouds` that holds a mug with a handle, once with
/// the fine ranking and once by `S_C` alone (same candidates: same seed). Clouds without a handle
/// found are skipped. `detect` gives the candidates, seed, test-time roll and fine ranking
/// (the default one when it has none); its task and `top_k` are set here.
pub fn evaluate_real_mugs(
    models: &Models,
    clouds: &[PathBuf],
    detect: &DetectOptions,
    pictures: Option<&Path>,
) -> anyhow::Result<Vec<RealMugRow>> {
    let mut rows = Vec::new();
    for path in clouds {
        let cloud = crate::detect::read_cloud(path)?.cloud;
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("cloud");
        let Some(handle) = find_handle(&cloud.points) else {
            continue;
        };
        if let Some(dir) = pictures {
            std::fs::create_dir_all(dir)?;
            draw_handle(
                &cloud.points,
                &handle,
                &format!("{name}: handle (red), found by geometry"),
                &dir.join(picture_file(name)),
            )?;
        }
        // One set of candidates, ranked every way.
        let ranking = detect.fine.unwrap_or_default();
        let fine = DetectOptions {
            task: Task::Grasp,
            top_k: detect.candidates,
            fine: Some(ranking),
            ..*detect
        };
        let coarse = DetectOptions { fine: None, ..fine };
        let prepared = Prepared::new(&models.config, &cloud);
        let proposals = block_on(propose(models, &prepared, &fine))?;
        let sc = block_on(coarse_scores(models, &prepared, &proposals));
        let poses = &proposals.poses;
        let heat = block_on(view_heat(models, &prepared));
        let probe = HandleProbe::new(&cloud.points, &handle);
        let score = |opts: &DetectOptions| {
            let d = rank_scored(models, &prepared, &proposals, &sc, heat.clone(), opts);
            score_handle(&probe, &d, Task::Grasp)
        };
        let in_cloud: Vec<_> = poses
            .iter()
            .map(|p| prepared.normalization.invert_pose(p))
            .collect();
        if let Some(dir) = pictures {
            draw_proposals(
                &cloud.points,
                &handle,
                &in_cloud,
                &proposals.fits,
                &format!("{name}: the generator's {} proposals", poses.len()),
                &dir.join(proposals_file(name)),
            )?;
        }
        let on_handle = CandidateCounts::of(
            in_cloud
                .iter()
                .zip(&proposals.fits)
                .filter_map(|(p, f)| probe.holds(&middle_point(p)).then_some(f)),
        );
        rows.push(RealMugRow {
            name: name.to_string(),
            points: cloud.len(),
            handle_points: handle.count(),
            body: (handle.radius, handle.inliers),
            visual: ranking.visual,
            fine: score(&fine),
            other_visual: VisualScore::ALL
                .into_iter()
                .filter(|v| *v != ranking.visual)
                .map(|visual| {
                    let opts = DetectOptions {
                        fine: Some(FineRanking { visual, ..ranking }),
                        ..fine
                    };
                    (visual, score(&opts))
                })
                .collect(),
            coarse: score(&coarse),
            candidates: proposals.counts(),
            on_handle,
        });
    }
    Ok(rows)
}

impl RealMugRow {
    /// The scores of the fine ranking with `S_V` `visual` (`None` if it was not measured).
    pub fn fine_with(&self, visual: VisualScore) -> Option<&HandleScores> {
        if visual == self.visual {
            return Some(&self.fine);
        }
        self.other_visual
            .iter()
            .find_map(|(v, h)| (*v == visual).then_some(h))
    }
}

/// `rows` as a Markdown table.
pub fn real_mug_table(rows: &[RealMugRow]) -> String {
    let mut s = format!(
        "| capture | points | body radius, points on it | handle points | best grasp on the handle, S_F / S_C | of the best {TOP} on the handle, S_F / S_C | of all ranked on the handle, S_F / S_C | first S_F grasp on the handle: rank, S_F (S_C, S_V) / the best's | candidates dropped: empty / colliding | on the handle: proposed, dropped empty / colliding | `grasp` heat AUC, handle vs rest | of the {HOT_POINTS} hottest points on the handle |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let yes = |b: bool| if b { "yes" } else { "no" };
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {:.1} cm, {:.0}% | {} ({:.1}%) | {} / {} | {} / {} | {}/{} / {}/{} | {} | {} / {} of {} | {}, {} / {} | {} | {} |\n",
            r.name,
            r.points,
            100.0 * r.body.0,
            100.0 * r.body.1,
            r.handle_points,
            100.0 * r.handle_points as f64 / r.points.max(1) as f64,
            yes(r.fine.best_on_handle),
            yes(r.coarse.best_on_handle),
            r.fine.top_on_handle,
            r.coarse.top_on_handle,
            r.fine.ranked_on_handle,
            r.fine.ranked,
            r.coarse.ranked_on_handle,
            r.coarse.ranked,
            r.fine.first_on_handle.map_or("none".to_string(), |f| format!(
                "{}, {:.3} {} / {:.3} {}",
                f.rank,
                f.score,
                parts_text(&f.parts),
                f.best_score,
                r.fine.best.as_ref().map_or(String::new(), parts_text)
            )),
            r.candidates.empty,
            r.candidates.colliding,
            r.candidates.proposed,
            r.on_handle.proposed,
            r.on_handle.empty,
            r.on_handle.colliding,
            r.fine
                .heat_auc
                .map_or("–".to_string(), |a| format!("{a:.3}")),
            r.fine
                .hot_on_handle
                .map_or("–".to_string(), |h| format!("{:.0}%", 100.0 * h)),
        ));
    }
    s
}

/// Over `rows` (one detection each), how often each ranking puts the best grasp, and the
/// [`TOP`] best, on the handle: `S_F` with the `S_V` asked for (`visual`), with each other
/// `S_V`, and `S_C` alone, as a Markdown table.
pub fn real_mug_summary(rows: &[RealMugRow], visual: VisualScore) -> String {
    let mut s = format!(
        "| ranking | best grasp on the handle | of the best {TOP} on the handle |\n|---|---|---|\n"
    );
    let mut line = |label: String, scores: &mut dyn Iterator<Item = &HandleScores>| {
        let (n, best, top) = scores.fold((0, 0, 0), |(n, b, t), h| {
            (
                n + 1,
                b + usize::from(h.best_on_handle),
                t + h.top_on_handle,
            )
        });
        s.push_str(&format!(
            "| {label} | {best} of {n} | {top} of {} |\n",
            TOP * n
        ));
    };
    let others = VisualScore::ALL.into_iter().filter(|v| *v != visual);
    for v in std::iter::once(visual).chain(others) {
        line(
            format!("S_F, S_V {}", v.name()),
            &mut rows.iter().filter_map(|r| r.fine_with(v)),
        );
    }
    line("S_C alone".into(), &mut rows.iter().map(|r| &r.coarse));
    s
}

/// A grasp's `S_C` and `S_V` as "(0.912, 0.034)".
fn parts_text(p: &ScoreParts) -> String {
    match p.visual {
        Some(v) => format!("({:.3}, {v:.3})", p.coarse),
        None => format!("({:.3})", p.coarse),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mug seen from the side: half a cylinder (radius 4 cm, axis y) and a handle loop on its
    /// left, 1.2–4 cm out.
    fn mug() -> (Vec<[f32; 3]>, usize) {
        let mut pts = Vec::new();
        for i in 0..60 {
            let y = -0.05 + 0.1 * i as f32 / 59.0;
            for j in 0..40 {
                let t = std::f32::consts::PI * (j as f32 / 39.0);
                pts.push([0.04 * t.cos(), y, 0.3 - 0.04 * t.sin()]);
            }
        }
        let body = pts.len();
        for i in 0..80 {
            let t = std::f32::consts::TAU * i as f32 / 80.0;
            pts.push([-0.066 - 0.014 * t.cos(), 0.025 * t.sin(), 0.3]);
        }
        (pts, body)
    }

    #[test]
    fn the_handle_of_a_synthetic_mug_is_what_sticks_out() {
        let (pts, body) = mug();
        let h = find_handle(&pts).expect("a mug");
        assert!(h.axis.y.abs() > 0.99, "axis {:?}", h.axis);
        assert!((h.radius - 0.04).abs() < 0.002, "radius {}", h.radius);
        assert!(h.mask[..body].iter().all(|m| !m), "body points marked");
        let handle = h.mask[body..].iter().filter(|&&m| m).count();
        assert!(handle >= 70, "{handle} of 80 handle points found");
    }

    #[test]
    fn a_tilted_mug_is_found_too() {
        // Tilted 10° about the camera's x axis.
        let (pts, body) = mug();
        let (c, s) = (10f32.to_radians().cos(), 10f32.to_radians().sin());
        let tilted: Vec<[f32; 3]> = pts
            .iter()
            .map(|p| {
                [
                    p[0],
                    c * p[1] - s * (p[2] - 0.3),
                    s * p[1] + c * (p[2] - 0.3) + 0.3,
                ]
            })
            .collect();
        let h = find_handle(&tilted).expect("a mug");
        assert!(h.inliers > 0.9, "{} on the body", h.inliers);
        assert!(h.mask[..body].iter().all(|m| !m), "body points marked");
        assert!(h.mask[body..].iter().filter(|&&m| m).count() >= 70);
    }

    /// A detection's handle scores: best grasp on the handle or not, `top` of the best ten.
    fn scores(best: bool, top: usize) -> HandleScores {
        HandleScores {
            best_on_handle: best,
            top_on_handle: top,
            ranked_on_handle: top,
            ranked: 50,
            first_on_handle: None,
            best: None,
            heat_auc: None,
            hot_on_handle: None,
        }
    }

    #[test]
    fn the_summary_counts_each_ranking_over_the_detections() {
        let row = |fine, held, coarse| RealMugRow {
            name: "mug.pcd".into(),
            points: 1000,
            handle_points: 100,
            body: (0.04, 0.8),
            visual: VisualScore::Nearest,
            fine,
            other_visual: vec![(VisualScore::Held, held)],
            coarse,
            candidates: CandidateCounts::default(),
            on_handle: CandidateCounts::default(),
        };
        let rows = [
            row(scores(true, 7), scores(true, 9), scores(false, 2)),
            row(scores(false, 3), scores(true, 8), scores(true, 5)),
        ];
        let table = real_mug_summary(&rows, VisualScore::Nearest);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 5, "{table}");
        assert_eq!(lines[2], "| S_F, S_V nearest | 1 of 2 | 10 of 20 |");
        assert_eq!(lines[3], "| S_F, S_V held | 2 of 2 | 17 of 20 |");
        assert_eq!(lines[4], "| S_C alone | 1 of 2 | 7 of 20 |");
        assert_eq!(rows[1].fine_with(VisualScore::Held), Some(&scores(true, 8)));
        assert_eq!(
            rows[1].fine_with(VisualScore::Nearest),
            Some(&scores(false, 3))
        );
    }

    #[test]
    fn no_handle_in_a_plane_or_bad_input() {
        let plane: Vec<[f32; 3]> = (0..400)
            .map(|i| [(i % 20) as f32 * 0.005, (i / 20) as f32 * 0.005, 0.3])
            .collect();
        assert!(find_handle(&plane).is_none());
        assert!(find_handle(&[]).is_none());
        let (mut pts, _) = mug();
        pts[3] = [f32::NAN, 0.0, 0.0];
        assert!(find_handle(&pts).is_none());
    }
}
