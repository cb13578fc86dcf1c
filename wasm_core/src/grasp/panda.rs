//! Franka Panda gripper geometry in the ACRONYM / 6-DOF GraspNet frame.
//!
//! Origin at the hand base (the flange side of the hand), +z the approach direction, fingers
//! opening along ±x, y across the fingers' thickness. Dimensions are the bounds of the collision
//! meshes that ship with 6-DOF GraspNet (`franka_gripper_collision_mesh.stl`, `hand.stl`,
//! `finger.stl`); a test checks them against those files when `../shared` is present.

use crate::rng::SplitMix64;

/// Largest finger opening, metres.
pub const MAX_WIDTH: f32 = 0.08;

/// Bounds of the hand body (without fingers): `(min, max)` corners.
pub const HAND_BOX: ([f32; 3], [f32; 3]) = (
    [-0.100_43, -0.031_64, -0.025_92],
    [0.103_99, 0.031_62, 0.065_96],
);

/// z of the hand's face the fingers stick out of.
pub const HAND_TOP_Z: f32 = 0.065_96;

/// z of the fingertips.
pub const FINGER_TIP_Z: f32 = 0.112_25;

/// Finger thickness along x (from its pad outwards).
pub const FINGER_THICKNESS_X: f32 = 0.026_4;

/// Half the finger's extent along y.
pub const FINGER_HALF_Y: f32 = 0.010_5;

/// The gripper's control points: origin, palm centre, the two finger bases, the two fingertips and
/// the middle point between the fingertips' centres. The finger points are 6-DOF GraspNet's
/// (`panda_control_points.npy` rows 0, 1, 18, 19). Used by the IEN loss and the ESM metric.
pub const CONTROL_POINTS: [[f32; 3]; 7] = [
    [0.0, 0.0, 0.0],
    [0.0, 0.0, HAND_TOP_Z],
    [0.052_687_433, -5.995_531_3e-5, 0.075_273_14],
    [-0.052_687_433, 5.995_531_3e-5, 0.075_273_14],
    [0.052_687_433, -5.995_531_3e-5, 0.105_273_14],
    [-0.052_687_433, 5.995_531_3e-5, 0.105_273_14],
    MIDDLE_POINT,
];

/// The middle control point: between the fingers, halfway along the control points' finger span.
/// The fine ranking's vision score measures from here to the heatmap's hot points.
pub const MIDDLE_POINT: [f32; 3] = [0.0, 0.0, 0.090_273_14];

/// Whether `p` (gripper frame) lies in the closing region between the finger pads at opening
/// `width`: where object surface must be for the grasp to hold.
pub fn in_closing_region(p: &[f32; 3], width: f32) -> bool {
    p[0].abs() < width * 0.5
        && p[1].abs() <= FINGER_HALF_Y
        && p[2] > HAND_TOP_Z
        && p[2] <= FINGER_TIP_Z
}

/// Whether `p` (gripper frame) lies inside the hand body or a finger at opening `width`: where
/// object surface must not be.
pub fn in_gripper_body(p: &[f32; 3], width: f32) -> bool {
    let (lo, hi) = HAND_BOX;
    let in_hand = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
    let ax = p[0].abs();
    let in_finger = ax >= width * 0.5
        && ax <= width * 0.5 + FINGER_THICKNESS_X
        && p[1].abs() <= FINGER_HALF_Y
        && p[2] >= HAND_TOP_Z
        && p[2] <= FINGER_TIP_Z;
    in_hand || in_finger
}

/// Whether `p` (gripper frame) lies in the box around the hand, the fingers at full opening and
/// the closing region between them: outside it no point is held or collides at any opening up to
/// [`MAX_WIDTH`].
pub fn within_reach(p: &[f32; 3]) -> bool {
    within_reach_along(p, 0.0)
}

/// Whether `p` (gripper frame) is [`within_reach`] of the gripper moved along its approach axis
/// by up to `slack` metres either way: the points that matter to a search over depths.
pub fn within_reach_along(p: &[f32; 3], slack: f32) -> bool {
    let (lo, hi) = reach_box(slack);
    (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k])
}

/// The box (min, max corners, gripper frame) of [`within_reach_along`] with `slack`: the hand,
/// the fingers at full opening and the closing region between them, stretched by `slack` either
/// way along the approach axis.
pub fn reach_box(slack: f32) -> ([f32; 3], [f32; 3]) {
    let (lo, hi) = HAND_BOX;
    let x = (MAX_WIDTH * 0.5 + FINGER_THICKNESS_X)
        .max(-lo[0])
        .max(hi[0]);
    let y = FINGER_HALF_Y.max(-lo[1]).max(hi[1]);
    (
        [-x, -y, lo[2].min(HAND_TOP_Z) - slack],
        [x, y, FINGER_TIP_Z.max(hi[2]) + slack],
    )
}

/// The boxes (min, max) that make up the gripper at opening `width`: hand, +x finger, −x finger.
pub fn boxes(width: f32) -> [([f32; 3], [f32; 3]); 3] {
    let h = width * 0.5;
    [
        HAND_BOX,
        (
            [h, -FINGER_HALF_Y, HAND_TOP_Z],
            [h + FINGER_THICKNESS_X, FINGER_HALF_Y, FINGER_TIP_Z],
        ),
        (
            [-h - FINGER_THICKNESS_X, -FINGER_HALF_Y, HAND_TOP_Z],
            [-h, FINGER_HALF_Y, FINGER_TIP_Z],
        ),
    ]
}

/// `n` points on the gripper's surface at opening `width`, spread by area over the boxes of
/// [`boxes`]; deterministic for a given `seed`. This is the gripper cloud the grasp evaluator sees.
pub fn gripper_cloud(width: f32, n: usize, seed: u64) -> Vec<[f32; 3]> {
    let mut faces: Vec<([f32; 3], [f32; 3], usize)> = Vec::new(); // (min, max, fixed axis)
    for (lo, hi) in boxes(width) {
        for axis in 0..3 {
            for side in [lo[axis], hi[axis]] {
                let (mut a, mut b) = (lo, hi);
                a[axis] = side;
                b[axis] = side;
                faces.push((a, b, axis));
            }
        }
    }
    let area = |f: &([f32; 3], [f32; 3], usize)| {
        let d: Vec<f32> = (0..3)
            .filter(|&k| k != f.2)
            .map(|k| f.1[k] - f.0[k])
            .collect();
        d[0] * d[1]
    };
    let total: f32 = faces.iter().map(area).sum();
    let mut r = SplitMix64::new(seed);
    (0..n)
        .map(|_| {
            let mut t = r.next_f64() as f32 * total;
            let face = faces
                .iter()
                .find(|f| {
                    t -= area(f);
                    t <= 0.0
                })
                .unwrap_or(&faces[faces.len() - 1]);
            std::array::from_fn(|k| face.0[k] + (face.1[k] - face.0[k]) * r.next_f64() as f32)
        })
        .collect()
}

/// Line segments that draw the gripper the way 6-DOF GraspNet does: a stem from the origin to the
/// palm, a palm bar across the opening, and the two fingers.
pub fn wireframe(width: f32) -> [[[f32; 3]; 2]; 4] {
    let h = width * 0.5;
    [
        [[0.0, 0.0, 0.0], [0.0, 0.0, HAND_TOP_Z]],
        [[-h, 0.0, HAND_TOP_Z], [h, 0.0, HAND_TOP_Z]],
        [[h, 0.0, HAND_TOP_Z], [h, 0.0, FINGER_TIP_Z]],
        [[-h, 0.0, HAND_TOP_Z], [-h, 0.0, FINGER_TIP_Z]],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_do_not_overlap() {
        // The gripper's own surface never lies inside its closing region.
        for p in gripper_cloud(0.06, 2000, 1) {
            assert!(!in_closing_region(&p, 0.06), "{p:?}");
        }
        assert!(in_closing_region(&MIDDLE_POINT, 0.08));
        assert!(!in_gripper_body(&MIDDLE_POINT, 0.08));
        assert!(in_gripper_body(&[0.0, 0.0, 0.01], 0.08));
        assert!(in_gripper_body(&[0.05, 0.0, 0.1], 0.08));
    }

    #[test]
    fn gripper_cloud_lies_on_the_boxes() {
        let pts = gripper_cloud(0.08, 500, 3);
        assert_eq!(pts.len(), 500);
        assert_eq!(pts, gripper_cloud(0.08, 500, 3));
        for p in &pts {
            assert!(boxes(0.08)
                .iter()
                .any(|(lo, hi)| (0..3).all(|k| p[k] >= lo[k] - 1e-6 && p[k] <= hi[k] + 1e-6)));
        }
    }

    #[test]
    fn wireframe_spans_the_opening() {
        let w = wireframe(0.05);
        assert!((w[1][1][0] - w[1][0][0] - 0.05).abs() < 1e-6);
        assert_eq!(w[2][1][2], FINGER_TIP_Z);
    }
}
