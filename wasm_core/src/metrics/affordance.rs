//! The 3D AffordanceNet heatmap metrics, computed as its evaluation script does.
//!
//! Per shape and task, the ground truth is binarised at `≥ 0.5`; shapes with no positive point for
//! a task are left out of that task's means (NaN, then nan-mean). AP is scikit-learn's
//! `average_precision_score` (step-wise, no interpolation), ROC-AUC is `roc_auc_score`
//! (trapezoidal, ties averaged), aIOU is the mean IoU of `score ≥ t` against the truth over
//! `t = linspace(0, 1, 20)`. MSE is the mean squared error against the unbinarised ground truth, per
//! task; the total is their sum, as 3D AffordanceNet reports it.

/// Positives and negatives in each group of equal scores, highest score first: the points where
/// a threshold sweep changes the curve (ties move together, as scikit-learn treats them).
fn tie_groups(truth: &[bool], score: &[f32]) -> Vec<(usize, usize)> {
    let order = descending(score);
    let mut groups: Vec<(usize, usize)> = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        if k == 0 || score[i] != score[order[k - 1]] {
            groups.push((0, 0));
        }
        if let Some(g) = groups.last_mut() {
            if truth[i] {
                g.0 += 1;
            } else {
                g.1 += 1;
            }
        }
    }
    groups
}

/// AP of scores against binary truth; NaN when there is no positive.
pub fn average_precision(truth: &[bool], score: &[f32]) -> f64 {
    let p = truth.iter().filter(|&&t| t).count();
    if p == 0 {
        return f64::NAN;
    }
    let (mut tp, mut fp, mut ap, mut last_recall) = (0usize, 0usize, 0.0f64, 0.0f64);
    for (dp, dn) in tie_groups(truth, score) {
        tp += dp;
        fp += dn;
        let recall = tp as f64 / p as f64;
        ap += (recall - last_recall) * tp as f64 / (tp + fp) as f64;
        last_recall = recall;
    }
    ap
}

/// ROC-AUC of scores against binary truth; NaN when only one class is present.
pub fn roc_auc(truth: &[bool], score: &[f32]) -> f64 {
    let p = truth.iter().filter(|&&t| t).count();
    let n = truth.len() - p;
    if p == 0 || n == 0 {
        return f64::NAN;
    }
    let (mut tp, mut area) = (0usize, 0.0f64);
    for (dp, dn) in tie_groups(truth, score) {
        // Trapezoid between (fp, tp) before and after the group.
        area += dn as f64 * (2 * tp + dp) as f64 / 2.0;
        tp += dp;
    }
    area / (p as f64 * n as f64)
}

/// Mean IoU over `thresholds` evenly spaced thresholds in [0, 1] (3D AffordanceNet: 20); NaN when
/// there is no positive.
pub fn average_iou(truth: &[bool], score: &[f32], thresholds: usize) -> f64 {
    if !truth.iter().any(|&t| t) || thresholds == 0 {
        return f64::NAN;
    }
    let sum: f64 = (0..thresholds)
        .map(|k| {
            let t = if thresholds == 1 {
                0.0
            } else {
                k as f64 / (thresholds - 1) as f64
            };
            let (mut inter, mut union) = (0usize, 0usize);
            for (&y, &s) in truth.iter().zip(score) {
                let m = f64::from(s) >= t;
                inter += usize::from(m && y);
                union += usize::from(m || y);
            }
            inter as f64 / union as f64
        })
        .sum();
    sum / thresholds as f64
}

fn descending(score: &[f32]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..score.len()).collect();
    order.sort_by(|&a, &b| score[b].total_cmp(&score[a]));
    order
}

/// Per-task and mean heatmap metrics over a set of shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapScores {
    /// Per task: nan-mean AP over shapes.
    pub ap: Vec<f64>,
    /// Per task: nan-mean ROC-AUC over shapes.
    pub auc: Vec<f64>,
    /// Per task: nan-mean aIOU over shapes.
    pub aiou: Vec<f64>,
    /// Per task: mean squared error over all points of all shapes.
    pub mse: Vec<f64>,
}

fn nan_mean(v: impl IntoIterator<Item = f64>) -> f64 {
    let (s, n) = v
        .into_iter()
        .filter(|x| !x.is_nan())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

impl HeatmapScores {
    /// Mean AP over tasks (tasks with no defined value left out).
    pub fn mean_ap(&self) -> f64 {
        nan_mean(self.ap.iter().copied())
    }
    /// Mean ROC-AUC over tasks.
    pub fn mean_auc(&self) -> f64 {
        nan_mean(self.auc.iter().copied())
    }
    /// Mean aIOU over tasks.
    pub fn mean_aiou(&self) -> f64 {
        nan_mean(self.aiou.iter().copied())
    }
    /// Sum of the per-task MSEs (3D AffordanceNet's reported MSE).
    pub fn total_mse(&self) -> f64 {
        self.mse.iter().sum()
    }
}

/// Evaluate heatmaps. Each shape is `(truth, prediction)`, both row-major `points × tasks` with the
/// same shape. Returns `None` when the shapes disagree in size or no shape is given.
pub fn evaluate_heatmaps(shapes: &[(&[f32], &[f32])], tasks: usize) -> Option<HeatmapScores> {
    if shapes.is_empty() || tasks == 0 {
        return None;
    }
    if shapes
        .iter()
        .any(|(t, p)| t.len() != p.len() || t.len() % tasks != 0)
    {
        return None;
    }
    let mut per: Vec<[Vec<f64>; 3]> = (0..tasks).map(|_| [vec![], vec![], vec![]]).collect();
    let mut sq = vec![0.0f64; tasks];
    let mut count = 0usize;
    for (t, p) in shapes {
        let n = t.len() / tasks;
        count += n;
        for j in 0..tasks {
            let truth_v: Vec<f32> = (0..n).map(|i| t[i * tasks + j]).collect();
            let score: Vec<f32> = (0..n).map(|i| p[i * tasks + j]).collect();
            sq[j] += truth_v
                .iter()
                .zip(&score)
                .map(|(a, b)| f64::from(a - b).powi(2))
                .sum::<f64>();
            let truth: Vec<bool> = truth_v.iter().map(|&v| v >= 0.5).collect();
            per[j][0].push(average_precision(&truth, &score));
            per[j][1].push(roc_auc(&truth, &score));
            per[j][2].push(average_iou(&truth, &score, 20));
        }
    }
    let col = |k: usize| per.iter().map(|m| nan_mean(m[k].iter().copied())).collect();
    Some(HeatmapScores {
        ap: col(0),
        auc: col(1),
        aiou: col(2),
        mse: sq.iter().map(|s| s / count as f64).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_ap_and_auc() {
        // Scores 0.9(+) 0.8(−) 0.7(+) 0.1(−): precision at the positives 1 and 2/3 → AP = (1 + 2/3)/2.
        let t = [true, false, true, false];
        let s = [0.9, 0.8, 0.7, 0.1];
        assert!((average_precision(&t, &s) - (1.0 + 2.0 / 3.0) / 2.0).abs() < 1e-12);
        // Pairs (pos, neg) ranked right: (0.9>0.8), (0.9>0.1), (0.7>0.1); wrong: (0.7<0.8) → 3/4.
        assert!((roc_auc(&t, &s) - 0.75).abs() < 1e-12);
    }

    #[test]
    fn ties_count_half() {
        let t = [true, false];
        let s = [0.5, 0.5];
        assert!((roc_auc(&t, &s) - 0.5).abs() < 1e-12);
        assert!((average_precision(&t, &s) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn undefined_cases_are_nan() {
        assert!(average_precision(&[false, false], &[0.1, 0.2]).is_nan());
        assert!(roc_auc(&[true, true], &[0.1, 0.2]).is_nan());
        assert!(average_iou(&[false], &[0.3], 20).is_nan());
    }

    #[test]
    fn perfect_heatmap_iou() {
        // Truth 1 where score is 1, 0 elsewhere: IoU = 1 at every t > 0; at t = 0 everything is
        // predicted, IoU = 2/4. Mean = (0.5 + 19)/20.
        let t = [true, true, false, false];
        let s = [1.0, 1.0, 0.0, 0.0];
        assert!((average_iou(&t, &s, 20) - 19.5 / 20.0).abs() < 1e-12);
    }

    #[test]
    fn evaluate_follows_the_reference_protocol() {
        // Two shapes, two tasks; task 1 has no positives in shape 0, so only shape 1 counts there.
        let t0 = [1.0, 0.0, 0.0, 0.0, 0.6, 0.0];
        let p0 = [0.9, 0.1, 0.2, 0.0, 0.8, 0.3];
        let t1 = [0.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let p1 = [0.1, 0.7, 0.8, 0.2, 0.4, 0.1];
        let r = evaluate_heatmaps(&[(&t0, &p0), (&t1, &p1)], 2).unwrap();
        assert!((r.ap[0] - 1.0).abs() < 1e-12);
        assert!((r.ap[1] - 1.0).abs() < 1e-12);
        let sq0: f64 = [0.1f64, 0.2, 0.2, 0.1, 0.2, 0.4]
            .iter()
            .map(|d| d * d)
            .sum();
        assert!((r.mse[0] - sq0 / 6.0).abs() < 1e-6);
        assert!(evaluate_heatmaps(&[(&t0, &p1[..4])], 2).is_none());
    }
}
