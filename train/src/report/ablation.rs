//! The affordance ablation's section: the leave-one-stream-out runs and the coordinates-only run
//! at equal steps, their stage means and learning curves, the shipped network beside them.

use super::{read_record, recorded_note, ReportConfig};
use crate::ablation::{
    ablation_table, draw_runs, fill_from_record, measure_runs, parse_record, stage_means,
    streams_cells, tick, CurvePoint, Measure, MEAN_STAGES, PAPER_ABLATION,
};
use crate::heat_train::{evaluate_heat, predict_views};
use crate::run::load_module;
use crate::samples::SampleSource;
use anyhow::Result;
use burn::tensor::Device;
use std::fmt::Write as _;
use std::path::Path;
use tograsp_core::nets::affordance::{AffordanceNet, AffordanceNetConfig};

/// The page's record of the ablation's points, beside `results.md`.
const ABLATION_RECORD: &str = "results-ablation.csv";

/// Title of the ablation's section in the page.
pub const ABLATION_HEADING: &str =
    "## Affordance network ablation (test split, 3D AffordanceNet metrics)";

/// The ablation's section of the page (its runs under `cfg.runs` and the shipped network, on
/// `test`), writing `results-ablation.csv` and `img/ablation-curves.png` into `out_dir`.
pub(super) fn ablation_section(
    cfg: &ReportConfig,
    test: &[SampleSource],
    out_dir: &Path,
    device: &Device,
) -> Result<String> {
    let runs = &cfg.runs;
    let models_dir = &cfg.models;
    let mut abl = String::new();
    let _ = writeln!(abl, "{ABLATION_HEADING}\n");
    let _ = writeln!(abl, "Ground truth: the surface held between the pads of each task's good grasps (5 mm falloff), binarised at 0.5 for AP/AUC/aIOU. \
Tasks an object lacks have no positive point and drop out of the means.\n");
    let _ = writeln!(abl, "Descriptors: the lite network's rotation-invariant per-point shape descriptors beside the coordinates (`preprocess::descriptors`; the paper's network sees coordinates only).\n");
    let measure = Measure::test_split(cfg.views);
    let record_path = out_dir.join(ABLATION_RECORD);
    // The page's own record of the runs' points: a run whose folder is gone from this machine
    // keeps the figures measured while it was here, rather than leaving the page empty-handed.
    let record = read_record(&record_path, |t| parse_record(t, measure));
    let mut curves = measure_runs(runs, test, measure, device);
    let recorded = fill_from_record(&mut curves, &record);
    let (table, ablation_csv) = ablation_table(&curves, runs, measure);
    abl += &table;
    let shipped_cfg = AffordanceNetConfig::lite();
    let row = streams_cells("shipped", true, true, true, true);
    match load_module(
        AffordanceNet::new(&shipped_cfg, device),
        &models_dir.join("affordance-lite.bpk"),
    ) {
        Ok(net) => {
            match evaluate_heat(&predict_views(
                &net,
                &shipped_cfg,
                test,
                cfg.views,
                measure.seed,
                device,
            )?) {
                Some(s) => {
                    let cells = CurvePoint::from_scores(0, &s).metric_cells();
                    let _ = writeln!(abl, "{row} see `static/models` | {cells}");
                }
                None => {
                    let _ = writeln!(abl, "{row} see `static/models` | no views | | | |");
                }
            }
        }
        Err(e) => {
            let _ = writeln!(
                abl,
                "{row} does not load: {} | | | | |",
                format!("{e:#}").replace('|', "/")
            );
        }
    }
    if !recorded.is_empty() {
        abl += &recorded_note(&recorded, runs, ABLATION_RECORD, measure);
    }
    let means = stage_means(&curves, MEAN_STAGES);
    if !means.is_empty() {
        let _ = write!(abl, "\n{means}");
    }
    std::fs::write(&record_path, &ablation_csv)?;
    if draw_runs(&curves, &out_dir.join("img/ablation-curves.png"))? {
        let _ = writeln!(
            abl,
            "\n![The ablation's learning curves: test AP, AUC and aIOU of each run's weights at every stage](img/ablation-curves.png)\n\n\
Every point: {} views of each test object (seed {}), as in the table; all points are in `results-ablation.csv`.",
            measure.views, measure.seed
        );
    }
    let _ = writeln!(abl, "\nThe paper's (on 3D AffordanceNet, not this data):\n\n| point | edge | MHSA | AP | AUC | aIOU |\n|---|---|---|---|---|---|");
    for (p, e, a, ap, auc, iou) in PAPER_ABLATION {
        let _ = writeln!(
            abl,
            "| {} | {} | {} | {ap:.4} | {auc:.4} | {iou:.4} |",
            tick(p),
            tick(e),
            tick(a)
        );
    }

    Ok(abl)
}
