//! The real captures' section: task `grasp` on the authors' mug captures, counted against the
//! handles that `crate::handle` finds by geometry, with a picture of each.

use super::{depth_search_words, visual_words, ReportConfig};
use anyhow::Result;
use std::fmt::Write as _;
use std::path::Path;
use tograsp_core::pipeline::{DetectOptions, Models};

/// The heading of the real captures' section.
pub const REAL_HEADING: &str = "## Real captures (task `grasp`, the authors' Mech-Mind clouds)";

/// The real captures' section: `cfg.real_captures` detected with `models`, the handle counts
/// and a picture of each capture in `out_dir/img`.
pub(super) fn real_captures_section(
    cfg: &ReportConfig,
    models: &Models,
    out_dir: &Path,
) -> Result<String> {
    let rows = crate::handle::evaluate_real_mugs(
        models,
        &cfg.real_captures,
        &DetectOptions {
            candidates: cfg.candidates,
            fine: Some(cfg.fine),
            depth_search: cfg.depth_search,
            // `eval-real --seed <draw> --candidates <the page's>` detects the same.
            seed: cfg.draw,
            ..Default::default()
        },
        Some(&out_dir.join("img")),
    )?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "{REAL_HEADING}\n\n\
The paper's goal: the best grasps on the mug's handle. The captures have no labels, so each mug's handle is found by geometry \
(`train/src/handle.rs`: the body's circle seen along its axis, the handle what sticks out of it; captures where none is found, the knives, are left out). \
A grasp holds the handle when the cloud point nearest its middle point is a handle point within 2 cm. \
{} candidates, the same for every ranking, which alike {}; \"all ranked\" counts what is left after the geometric checks (and, for S_F, the S_C ≥ 0.5 threshold). \
S_F ranks with {} (`--visual-score {}`). \
`cargo run --release -p tograsp-train --bin tograsp-train -- eval-real` prints these tables alone.\n\n{}\n\
The same candidates ranked each way: S_F with the S_V above, S_F with the other S_V, and S_C alone (Baseline2's ranking).\n\n{}",
        cfg.candidates,
        depth_search_words(cfg.depth_search),
        visual_words(cfg.fine.visual),
        cfg.fine.visual.name(),
        crate::handle::real_mug_table(&rows),
        crate::handle::real_mug_summary(&rows, cfg.fine.visual)
    );
    let pics = |file: fn(&str) -> String| -> String {
        rows.iter()
            .map(|r| format!("![{}](img/{})", r.name, file(&r.name)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(
        md,
        "{}\n\nEach capture's candidates, drawn as the line between the open pads (green kept, blue \
closing on nothing, magenta colliding; the handle in orange):\n\n{}\n",
        pics(crate::handle::picture_file),
        pics(crate::handle::proposals_file)
    );
    Ok(md)
}
