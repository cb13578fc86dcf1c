//! The grasp evaluator's section: the shipped evaluator's accuracy and ROC-AUC on the test split.

use crate::eval_train::{evaluate_evaluator, EvalTrainConfig, EVALUATOR_TEST_SEED};
use crate::samples::SampleSource;
use anyhow::Result;
use burn::tensor::Device;
use tograsp_core::pipeline::Models;

/// The evaluator's section's heading.
pub const EVALUATOR_HEADING: &str = "## Grasp evaluator (lite)";

/// The evaluator's section: the shipped evaluator's accuracy and ROC-AUC on `views` labelled
/// views of each test object.
pub(super) fn evaluator_section(
    models: &Models,
    test: &[SampleSource],
    views: usize,
    device: &Device,
) -> Result<String> {
    let ecfg =
        EvalTrainConfig::measuring(models.config.evaluator.clone(), models.config.ien.points);
    let (acc, auc, n) = evaluate_evaluator(
        models.evaluator(),
        &ecfg,
        test,
        views,
        EVALUATOR_TEST_SEED,
        device,
    )?;
    if n == 0 {
        return Ok(format!(
            "{EVALUATOR_HEADING}\n\nNot measured: no labelled test views.\n\n"
        ));
    }
    Ok(format!("{EVALUATOR_HEADING}\n\nTest split, {n} grasps (half the dataset's successes; half its failures and successes knocked 2–5 cm or 30–70° off): \
accuracy at 0.5 **{acc:.3}**, ROC-AUC **{auc:.3}**.\n\n"))
}
