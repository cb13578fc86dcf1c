//! Test-time camera roll: propose grasps on several copies of a view, each turned about the
//! camera's optical axis, and turn the proposals back.
//!
//! The paper renders its training views with the camera's roll fixed by the viewing direction
//! (Euler z = 0), so a generator trained that way sees each direction under one roll only and does
//! worse on a camera turned about its axis (a wrist camera, a tilted tripod). Rolling the centred
//! cloud by `2πk/K` for `k = 0..K` and pooling the proposals makes the candidate set cover every
//! roll the same way, whatever the camera's: a cloud turned by a multiple of `2π/K` gets the same
//! rolled copies, in another order.
//!
//! The clouds are centred (the pipeline's frame), so a turn about the z axis through the origin is
//! exactly the camera's roll: rolling the camera by `θ` maps a point `p` to `R_z(−θ)·p`, and its
//! centroid with it.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// The largest number of rolled copies the pipeline takes.
pub const MAX_ROLLS: usize = 36;

/// The turn of copy `k` of `rolls`: `2πk/rolls` about z.
pub fn roll_angle(k: usize, rolls: usize) -> f32 {
    std::f32::consts::TAU * k as f32 / rolls.max(1) as f32
}

/// `cloud` turned by `angle` about the z axis through the origin.
pub fn roll_points(cloud: &[[f32; 3]], angle: f32) -> Vec<[f32; 3]> {
    let (s, c) = angle.sin_cos();
    cloud
        .iter()
        .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
        .collect()
}

/// Proposals per rolled copy so that `rolls` copies give at least `samples` in all.
pub fn samples_per_copy(samples: usize, rolls: usize) -> usize {
    samples.div_ceil(rolls.max(1))
}

/// The proposals of each rolled copy (`per_copy[k]` on the cloud turned by
/// [`roll_angle`]`(k, rolls)`) turned back into the cloud's frame and pooled, `samples` at most:
/// the copies take turns (copy 0's first proposal, copy 1's first, …) so that a cut-off pool still
/// covers every roll.
pub fn pool(per_copy: Vec<Vec<Isometry3<f32>>>, samples: usize) -> Vec<Isometry3<f32>> {
    let rolls = per_copy.len();
    let back: Vec<UnitQuaternion<f32>> = (0..rolls)
        .map(|k| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -roll_angle(k, rolls)))
        .collect();
    let longest = per_copy.iter().map(Vec::len).max().unwrap_or(0);
    (0..longest)
        .flat_map(|j| {
            per_copy
                .iter()
                .zip(&back)
                .filter_map(move |(g, b)| g.get(j).map(|p| b * p))
        })
        .take(samples)
        .collect()
}

/// Run `propose` (a generator: a centred cloud and a count in, proposals out) on `rolls` copies of
/// `cloud` turned about the camera's axis, and pool `samples` proposals turned back into the
/// cloud's frame. Every copy gets the same call, latent seed included, so when `rolls` divides
/// `samples` a cloud rolled by a multiple of `2π/rolls` gets the same proposals, turned with it.
/// `rolls = 1` is `propose(cloud, samples)`.
pub async fn propose_rolled<F, Fut>(
    cloud: &[[f32; 3]],
    samples: usize,
    rolls: usize,
    mut propose: F,
) -> Vec<Isometry3<f32>>
where
    F: FnMut(Vec<[f32; 3]>, usize) -> Fut,
    Fut: std::future::Future<Output = Vec<Isometry3<f32>>>,
{
    let rolls = rolls.max(1);
    if rolls == 1 {
        return propose(cloud.to_vec(), samples).await;
    }
    let n = samples_per_copy(samples, rolls);
    let mut per_copy = Vec::with_capacity(rolls);
    for k in 0..rolls {
        per_copy.push(propose(roll_points(cloud, roll_angle(k, rolls)), n).await);
    }
    pool(per_copy, samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::block_on;
    use nalgebra::{Point3, Translation3};

    /// A "generator" that grasps the cloud's first point, tilted by the proposal's index.
    async fn grasp_first(c: Vec<[f32; 3]>, n: usize) -> Vec<Isometry3<f32>> {
        (0..n)
            .map(|j| {
                let tilt = UnitQuaternion::from_euler_angles(0.3, 0.2 * j as f32, 0.1);
                Isometry3::from_parts(Translation3::new(c[0][0], c[0][1], c[0][2]), tilt)
            })
            .collect()
    }

    #[test]
    fn a_roll_is_a_turn_about_the_optical_axis() {
        let p = roll_points(&[[1.0, 0.0, 0.5]], std::f32::consts::FRAC_PI_2);
        assert!((p[0][0]).abs() < 1e-6 && (p[0][1] - 1.0).abs() < 1e-6 && p[0][2] == 0.5);
        assert_eq!(roll_angle(0, 4), 0.0);
        assert!((roll_angle(3, 4) - 1.5 * std::f32::consts::PI).abs() < 1e-6);
    }

    #[test]
    fn proposals_on_rolled_copies_come_back_in_the_cloud_frame() {
        let cloud = vec![[0.03f32, -0.01, 0.4], [0.0, 0.0, 0.0]];
        let pooled = block_on(propose_rolled(&cloud, 5, 3, grasp_first));
        assert_eq!(pooled.len(), 5, "samples cap the pool");
        for g in &pooled {
            let at = g * Point3::origin();
            assert!((at.coords - Vector3::from(cloud[0])).norm() < 1e-6, "{at}");
        }
        // The copies take turns: the first three come from the three rolls, so their
        // orientations differ although the generator gave each copy the same tilt.
        let a = pooled[0].rotation.angle_to(&pooled[1].rotation);
        assert!((a - std::f32::consts::TAU / 3.0).abs() < 1e-4, "{a}");
    }

    #[test]
    fn one_roll_changes_nothing() {
        let cloud = vec![[0.1f32, 0.2, 0.3]];
        assert_eq!(
            block_on(propose_rolled(&cloud, 4, 1, grasp_first)),
            block_on(grasp_first(cloud, 4))
        );
        assert_eq!(samples_per_copy(10, 4), 3);
        assert_eq!(samples_per_copy(10, 1), 10);
    }

    #[test]
    fn a_camera_rolled_by_a_step_gets_the_same_grasps_turned() {
        // A generator that depends on the cloud's roll (it grasps the point furthest along x):
        // on its own, turning the cloud changes what it proposes; pooled over 4 rolls, a quarter
        // turn of the cloud turns the proposals with it.
        async fn along_x(c: Vec<[f32; 3]>, n: usize) -> Vec<Isometry3<f32>> {
            let p = c
                .iter()
                .copied()
                .fold([f32::MIN, 0.0, 0.0], |a, p| if p[0] > a[0] { p } else { a });
            grasp_first(vec![p], n).await
        }
        let cloud = vec![
            [0.05f32, 0.0, 0.3],
            [0.0, 0.02, 0.3],
            [-0.01, 0.0, 0.3],
            [0.0, -0.03, 0.3],
        ];
        let quarter = std::f32::consts::FRAC_PI_2;
        let turned = roll_points(&cloud, quarter);
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), quarter);
        // Every grasp of `a`, turned by `turn`, is one of `b`'s.
        let same = |a: &[Isometry3<f32>], b: &[Isometry3<f32>], turn: UnitQuaternion<f32>| {
            a.iter().all(|g| {
                let g = Isometry3::from_parts(Default::default(), turn) * g;
                b.iter().any(|h| {
                    (g.translation.vector - h.translation.vector).norm() < 1e-5
                        && g.rotation.angle_to(&h.rotation) < 1e-3
                })
            })
        };
        let plain = (
            block_on(along_x(cloud.clone(), 8)),
            block_on(along_x(turned.clone(), 8)),
        );
        assert!(
            !same(&plain.0, &plain.1, turn),
            "the generator alone is roll-sensitive"
        );
        let pooled = (
            block_on(propose_rolled(&cloud, 8, 4, along_x)),
            block_on(propose_rolled(&turned, 8, 4, along_x)),
        );
        assert_eq!((pooled.0.len(), pooled.1.len()), (8, 8));
        assert!(same(&pooled.0, &pooled.1, turn));
        assert!(same(&pooled.1, &pooled.0, turn.inverse()));
    }
}
