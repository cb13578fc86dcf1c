//! Grasp geometry on tensors: quaternions to rotations, control points, and the IMLE loss.

use crate::grasp::panda::CONTROL_POINTS;
use burn::tensor::{Device, Tensor, TensorData};

/// Quaternions `[R, 4]` as `(w, x, y, z)`, normalised here, to rotation matrices `[R, 3, 3]`.
pub fn quat_to_matrix(q: Tensor<2>) -> Tensor<3> {
    let r = q.dims()[0];
    let norm = q
        .clone()
        .powf_scalar(2.0)
        .sum_dim(1)
        .add_scalar(1e-8)
        .sqrt();
    let q = q / norm;
    let c = |i: usize| q.clone().narrow(1, i, 1);
    let (w, x, y, z) = (c(0), c(1), c(2), c(3));
    let two = |t: Tensor<2>| t.mul_scalar(2.0);
    let one_minus = |t: Tensor<2>| t.mul_scalar(-2.0).add_scalar(1.0);
    let entries = vec![
        one_minus(y.clone() * y.clone() + z.clone() * z.clone()),
        two(x.clone() * y.clone() - w.clone() * z.clone()),
        two(x.clone() * z.clone() + w.clone() * y.clone()),
        two(x.clone() * y.clone() + w.clone() * z.clone()),
        one_minus(x.clone() * x.clone() + z.clone() * z.clone()),
        two(y.clone() * z.clone() - w.clone() * x.clone()),
        two(x.clone() * z.clone() - w.clone() * y.clone()),
        two(y.clone() * z.clone() + w.clone() * x.clone()),
        one_minus(x.clone() * x + y.clone() * y),
    ];
    Tensor::cat(entries, 1).reshape([r, 3, 3])
}

/// The gripper's control points as a `[3, 7]` tensor (columns are points).
pub fn control_point_matrix(device: &Device) -> Tensor<2> {
    let mut v = Vec::with_capacity(21);
    for axis in 0..3 {
        for p in &CONTROL_POINTS {
            v.push(p[axis]);
        }
    }
    Tensor::<2>::from_data(TensorData::new(v, [3, CONTROL_POINTS.len()]), device)
}

/// Control points `[R, 7, 3]` of poses given by rotations `[R, 3, 3]` and translations `[R, 3]`.
pub fn control_points(rot: Tensor<3>, t: Tensor<2>) -> Tensor<3> {
    let [r, _, _] = rot.dims();
    let k = CONTROL_POINTS.len();
    let c = control_point_matrix(&rot.device())
        .unsqueeze_dim::<3>(0)
        .expand([r, 3, k]);
    rot.matmul(c).swap_dims(1, 2) + t.reshape([r, 1, 3])
}

/// The control-point distance of every (ground truth, prediction) pair: `pred` `[B, M, 7, 3]`,
/// `truth` `[B, G, 7, 3]` → `[B, G, M, 1, 1]`, the mean over control points of the L1 distance
/// (the ESM distance).
fn pair_distances(pred: Tensor<4>, truth: Tensor<4>) -> Tensor<5> {
    let [b, m, k, _] = pred.dims();
    let g = truth.dims()[1];
    let p = pred.unsqueeze_dim::<5>(1).expand([b, g, m, k, 3]);
    let t = truth.unsqueeze_dim::<5>(2).expand([b, g, m, k, 3]);
    grasp_distances(p, t)
}

/// The ESM distance of grasps given as control points `[.., .., .., 7, 3]` of equal shape: the
/// mean over control points of the L1 distance, `[.., .., .., 1, 1]`.
fn grasp_distances(p: Tensor<5>, t: Tensor<5>) -> Tensor<5> {
    let k = p.dims()[3];
    (p - t).abs().sum_dims(&[3, 4]).div_scalar(k as f32)
}

/// The IMLE objective on control points: each ground-truth grasp is pulled to its nearest
/// prediction. `pred`: `[B, M, 7, 3]` (M latent samples per cloud), `truth`: `[B, G, 7, 3]`. The
/// distance between two grasps is the mean over control points of the L1 distance (the ESM
/// distance); the loss is the mean over clouds and ground truths of the minimum over predictions.
pub fn imle_loss(pred: Tensor<4>, truth: Tensor<4>) -> Tensor<1> {
    pair_distances(pred, truth).min_dim(2).mean()
}

/// IMLE with a pool of its own for each ground truth: `pred` `[B, G · K, 7, 3]` holds, for
/// ground truth `g` of `truth` `[B, G, 7, 3]`, its `K = pool` samples at rows `g·K .. (g+1)·K`;
/// each ground truth is pulled to the nearest of its own samples only. With one pool shared by
/// all ([`imle_loss`]), two ground truths that claim the same sample pull it to a point between
/// them; here no sample serves two. The distance and the mean are [`imle_loss`]'s.
pub fn pooled_imle_loss(pred: Tensor<4>, truth: Tensor<4>, pool: usize) -> Tensor<1> {
    let [b, g, k, _] = truth.dims();
    let p = pred.reshape([b, g, pool, k, 3]);
    let t = truth.unsqueeze_dim::<5>(2).expand([b, g, pool, k, 3]);
    grasp_distances(p, t).min_dim(2).mean()
}

/// The other direction: each prediction pulled to its nearest ground truth, the mean over clouds
/// and predictions of the minimum over ground truths (ESM itself, on the batch). Alone it
/// collapses the samples onto a few grasps; as a small extra term beside [`imle_loss`] it pulls
/// in the samples that no ground truth claims. Shapes as [`imle_loss`].
pub fn precision_loss(pred: Tensor<4>, truth: Tensor<4>) -> Tensor<1> {
    nearest_truth_distances(pred, truth).mean()
}

/// Each prediction's distance to its nearest ground truth (ESM's per-prediction term): `pred`
/// `[B, M, 7, 3]`, `truth` `[B, G, 7, 3]` → `[B, M]`.
pub fn nearest_truth_distances(pred: Tensor<4>, truth: Tensor<4>) -> Tensor<2> {
    let [b, m, _, _] = pred.dims();
    pair_distances(pred, truth).min_dim(1).reshape([b, m])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::transform_points;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn dev() -> Device {
        Device::flex()
    }

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32 data")
    }

    #[test]
    fn control_points_match_nalgebra() {
        let poses: Vec<Isometry3<f32>> = (0..5)
            .map(|i| {
                let f = i as f32;
                Isometry3::from_parts(
                    Translation3::new(0.1 * f, -0.05, 0.3),
                    UnitQuaternion::from_euler_angles(0.3 * f, -0.7 + f, 1.1 * f),
                )
            })
            .collect();
        let q: Vec<f32> = poses
            .iter()
            .flat_map(|p| {
                let q = p.rotation.into_inner();
                // Scale by 2 to check the normalisation.
                [2.0 * q.w, 2.0 * q.i, 2.0 * q.j, 2.0 * q.k]
            })
            .collect();
        let t: Vec<f32> = poses
            .iter()
            .flat_map(|p| p.translation.vector.iter().copied().collect::<Vec<_>>())
            .collect();
        let rot = quat_to_matrix(Tensor::<2>::from_data(TensorData::new(q, [5, 4]), &dev()));
        let cp = values(control_points(
            rot,
            Tensor::<2>::from_data(TensorData::new(t, [5, 3]), &dev()),
        ));
        for (i, p) in poses.iter().enumerate() {
            let want = transform_points(p, &CONTROL_POINTS);
            for (k, w) in want.iter().enumerate() {
                for a in 0..3 {
                    let got = cp[(i * 7 + k) * 3 + a];
                    assert!(
                        (got - w[a]).abs() < 1e-5,
                        "pose {i} point {k} axis {a}: {got} vs {}",
                        w[a]
                    );
                }
            }
        }
    }

    #[test]
    fn imle_loss_takes_the_nearest_prediction() {
        // One cloud, two predictions at offsets 0 and 0.1 (every coordinate), one truth at 0.
        let mut pred = vec![0.0f32; 2 * 7 * 3];
        for v in &mut pred[21..] {
            *v = 0.1;
        }
        let p = Tensor::<4>::from_data(TensorData::new(pred, [1, 2, 7, 3]), &dev());
        let t = Tensor::<4>::zeros([1, 1, 7, 3], &dev());
        assert!(values(imle_loss(p.clone(), t))[0].abs() < 1e-7);
        // A truth at 0.1 + 0.05 is 0.05·3 (L1 over xyz) from the second prediction.
        let t = Tensor::<4>::from_data(TensorData::new(vec![0.15f32; 21], [1, 1, 7, 3]), &dev());
        assert!((values(imle_loss(p, t))[0] - 0.15).abs() < 1e-6);
    }

    #[test]
    fn precision_loss_takes_each_predictions_nearest_truth() {
        // Two predictions at 0 and 0.1, truths at 0 and 0.15: the first prediction is 0 from its
        // nearest truth, the second 0.05·3; the mean is 0.075. IMLE, for contrast, pulls only the
        // nearest prediction to each truth: (0 + 0.15) / 2.
        let mut pred = vec![0.0f32; 2 * 7 * 3];
        for v in &mut pred[21..] {
            *v = 0.1;
        }
        let p = Tensor::<4>::from_data(TensorData::new(pred, [1, 2, 7, 3]), &dev());
        let mut truth = vec![0.0f32; 2 * 7 * 3];
        for v in &mut truth[21..] {
            *v = 0.15;
        }
        let t = Tensor::<4>::from_data(TensorData::new(truth, [1, 2, 7, 3]), &dev());
        assert!((values(precision_loss(p.clone(), t.clone()))[0] - 0.075).abs() < 1e-6);
        assert!((values(imle_loss(p.clone(), t))[0] - 0.075).abs() < 1e-6);
        // One truth at 0: the far prediction counts for precision, not for IMLE.
        let t = Tensor::<4>::zeros([1, 1, 7, 3], &dev());
        assert!((values(precision_loss(p.clone(), t.clone()))[0] - 0.15).abs() < 1e-6);
        assert!(values(imle_loss(p, t))[0].abs() < 1e-7);
    }

    #[test]
    fn pooled_imle_keeps_each_truth_to_its_own_samples() {
        // Truths at 0 and 0.02 (every coordinate); pools of two samples each: truth 0's pool at
        // 0.01 and 0.5, truth 1's at 0.3 and 0.5. Shared, both truths claim the sample at 0.01:
        // (0.01 + 0.01)·3 / 2. Pooled, truth 1 must take its own 0.3: (0.01 + 0.28)·3 / 2.
        let at = |offsets: &[f32]| -> Vec<f32> { offsets.iter().flat_map(|o| [*o; 21]).collect() };
        let n = 4;
        let p = Tensor::<4>::from_data(
            TensorData::new(at(&[0.01, 0.5, 0.3, 0.5]), [1, n, 7, 3]),
            &dev(),
        );
        let t = Tensor::<4>::from_data(TensorData::new(at(&[0.0, 0.02]), [1, 2, 7, 3]), &dev());
        assert!((values(imle_loss(p.clone(), t.clone()))[0] - 0.03).abs() < 1e-6);
        assert!((values(pooled_imle_loss(p.clone(), t.clone(), 2))[0] - 0.435).abs() < 1e-5);
        // Pools of one are a fixed pairing: the mean distance of each pair.
        let p2 = p.narrow(1, 0, 2);
        let want = (0.01 * 3.0 + 0.48 * 3.0) / 2.0;
        assert!((values(pooled_imle_loss(p2, t, 1))[0] - want).abs() < 1e-5);
    }
}
