//! ESM, the paper's "evaluated similarity metric" between predicted and ground-truth grasps.
//!
//! Distance between two grasps: the mean, over the gripper's 7 control points
//! ([`crate::grasp::panda::CONTROL_POINTS`]: origin, palm, finger bases, fingertips, middle), of
//! the L1 distance between the two placements of each point (metres). ESM: sample up to 100
//! predicted grasps and up to 100 ground-truth grasps at random; for each sampled prediction take
//! the distance to its closest sampled ground truth; ESM is the mean of those minima. Lower is
//! better. With `symmetric`, a grasp also matches its copy turned 180° about the approach axis
//! (the same physical parallel-jaw grasp); the paper's numbers use the plain distance.

use crate::grasp::{panda::CONTROL_POINTS, transform_points};
use crate::rng::SplitMix64;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// How ESM samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EsmConfig {
    /// Predictions and ground truths sampled (the paper: 100).
    pub samples: usize,
    /// Seed of the sampling.
    pub seed: u64,
    /// Count a grasp turned 180° about its approach axis as the same grasp.
    pub symmetric: bool,
}

impl Default for EsmConfig {
    fn default() -> Self {
        Self {
            samples: 100,
            seed: 0,
            symmetric: false,
        }
    }
}

type Cp = [[f32; 3]; CONTROL_POINTS.len()];

fn cp_l1(a: &Cp, b: &Cp) -> f32 {
    let s: f32 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).abs() + (p[1] - q[1]).abs() + (p[2] - q[2]).abs())
        .sum();
    s / CONTROL_POINTS.len() as f32
}

/// Mean L1 distance between the control points of two grasp poses, metres.
pub fn control_point_distance(a: &Isometry3<f32>, b: &Isometry3<f32>) -> f32 {
    cp_l1(
        &transform_points(a, &CONTROL_POINTS),
        &transform_points(b, &CONTROL_POINTS),
    )
}

/// The sampled control points of one comparison: the predictions, the ground truths and, with
/// `symmetric`, each ground truth turned 180° about its approach axis (same order).
struct Sampled {
    preds: Vec<Cp>,
    truths: Vec<Cp>,
    flipped: Vec<Cp>,
}

impl Sampled {
    fn new(
        predicted: &[Isometry3<f32>],
        truth: &[Isometry3<f32>],
        cfg: &EsmConfig,
    ) -> Option<Self> {
        if predicted.is_empty() || truth.is_empty() {
            return None;
        }
        let mut rng = SplitMix64::new(cfg.seed);
        let pi = rng.sample_indices(predicted.len(), cfg.samples);
        let ti = rng.sample_indices(truth.len(), cfg.samples);
        let flip = Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI),
        );
        let cps =
            |idx: &[usize], set: &[Isometry3<f32>], turn: Option<&Isometry3<f32>>| -> Vec<Cp> {
                idx.iter()
                    .map(|&i| {
                        let g = turn.map_or(set[i], |f| set[i] * f);
                        transform_points(&g, &CONTROL_POINTS)
                    })
                    .collect()
            };
        Some(Self {
            preds: cps(&pi, predicted, None),
            truths: cps(&ti, truth, None),
            flipped: if cfg.symmetric {
                cps(&ti, truth, Some(&flip))
            } else {
                Vec::new()
            },
        })
    }
}

/// The distance from `a` to the nearest of `set`.
fn nearest<'a>(a: &Cp, set: impl IntoIterator<Item = &'a Cp>) -> f32 {
    set.into_iter()
        .map(|g| cp_l1(a, g))
        .fold(f32::INFINITY, f32::min)
}

impl Sampled {
    /// ESM: each sampled prediction's distance to its nearest sampled truth, averaged.
    fn esm(&self) -> f32 {
        let total: f32 = self
            .preds
            .iter()
            .map(|p| nearest(p, self.truths.iter().chain(&self.flipped)))
            .sum();
        total / self.preds.len() as f32
    }

    /// Coverage: each sampled truth's distance to its nearest sampled prediction, averaged.
    fn coverage(&self) -> f32 {
        let total: f32 = self
            .truths
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let plain = nearest(g, &self.preds);
                self.flipped
                    .get(i)
                    .map_or(plain, |f| plain.min(nearest(f, &self.preds)))
            })
            .sum();
        total / self.truths.len() as f32
    }
}

/// ESM of `predicted` against `truth`; `None` when either is empty.
pub fn esm(predicted: &[Isometry3<f32>], truth: &[Isometry3<f32>], cfg: &EsmConfig) -> Option<f32> {
    Sampled::new(predicted, truth, cfg).map(|s| s.esm())
}

/// Coverage, ESM's other direction: for each sampled ground truth, the distance to its closest
/// sampled prediction, averaged (same samples and distance as [`esm`]). ESM alone rewards
/// proposals that all sit on one good grasp; coverage grows when whole groups of the task's
/// grasps get no proposal near them. Lower is better; `None` when either set is empty.
pub fn coverage(
    predicted: &[Isometry3<f32>],
    truth: &[Isometry3<f32>],
    cfg: &EsmConfig,
) -> Option<f32> {
    Sampled::new(predicted, truth, cfg).map(|s| s.coverage())
}

/// [`esm`] and [`coverage`] together, from one sampling.
pub fn esm_and_coverage(
    predicted: &[Isometry3<f32>],
    truth: &[Isometry3<f32>],
    cfg: &EsmConfig,
) -> Option<(f32, f32)> {
    Sampled::new(predicted, truth, cfg).map(|s| (s.esm(), s.coverage()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn identical_sets_score_zero() {
        let g: Vec<_> = (0..10)
            .map(|i| Isometry3::translation(i as f32 * 0.1, 0.0, 0.0))
            .collect();
        assert_eq!(esm(&g, &g, &EsmConfig::default()), Some(0.0));
        assert_eq!(esm(&[], &g, &EsmConfig::default()), None);
    }

    #[test]
    fn pure_translation_gives_its_l1_length() {
        // Every control point moves by (0.01, 0.02, -0.03): L1 = 0.06.
        let a = Isometry3::identity();
        let b = Isometry3::from_parts(
            Translation3::new(0.01, 0.02, -0.03),
            UnitQuaternion::identity(),
        );
        assert!((control_point_distance(&a, &b) - 0.06).abs() < 1e-6);
        assert!((esm(&[b], &[a], &EsmConfig::default()).unwrap() - 0.06).abs() < 1e-6);
    }

    #[test]
    fn hand_computed_rotation_case() {
        // 180° about z maps (x, y, z) → (−x, −y, z): origin, palm and middle stay; the four finger
        // points move by 2·(|x| + |y|) each. Mean over 7 points.
        let a = Isometry3::identity();
        let b = Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI),
        );
        let per_finger = 2.0 * (0.052_687_433 + 5.995_531_3e-5);
        let expected = 4.0 * per_finger / 7.0;
        assert!((control_point_distance(&a, &b) - expected).abs() < 1e-5);
        let sym = EsmConfig {
            symmetric: true,
            ..EsmConfig::default()
        };
        assert!(esm(&[b], &[a], &sym).unwrap() < 1e-5);
    }

    #[test]
    fn esm_takes_the_closest_truth() {
        let truth = [
            Isometry3::translation(0.0, 0.0, 0.0),
            Isometry3::translation(1.0, 0.0, 0.0),
        ];
        let pred = [Isometry3::translation(0.9, 0.0, 0.0)];
        assert!((esm(&pred, &truth, &EsmConfig::default()).unwrap() - 0.1).abs() < 1e-6);
    }

    #[test]
    fn coverage_sees_the_truths_no_prediction_reaches() {
        // Both predictions on the first truth: ESM 0, coverage (0 + 1) / 2.
        let truth = [
            Isometry3::translation(0.0, 0.0, 0.0),
            Isometry3::translation(1.0, 0.0, 0.0),
        ];
        let pred = [Isometry3::identity(), Isometry3::identity()];
        let cfg = EsmConfig::default();
        assert_eq!(esm(&pred, &truth, &cfg), Some(0.0));
        assert!((coverage(&pred, &truth, &cfg).unwrap() - 0.5).abs() < 1e-6);
        assert_eq!(esm_and_coverage(&pred, &truth, &cfg), Some((0.0, 0.5)));
        assert_eq!(coverage(&[], &truth, &cfg), None);
        // A truth turned 180° about its approach axis is covered only when symmetric.
        let turned = [Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f32::consts::PI),
        )];
        let sym = EsmConfig {
            symmetric: true,
            ..cfg
        };
        assert!(coverage(&pred, &turned, &cfg).unwrap() > 0.05);
        assert!(coverage(&pred, &turned, &sym).unwrap() < 1e-5);
    }
}
