//! Voxel-grid downsampling: one point per occupied cube of a fixed size, so that a count of points
//! in a region means the same on a dense capture and on a sparse one.

use std::collections::HashSet;

/// Indices of one point per occupied voxel of edge `size` (the first point, in input order, that
/// falls in it), in input order. Non-finite points and a non-positive `size` give no voxel.
pub fn voxel_downsample(points: &[[f32; 3]], size: f32) -> Vec<usize> {
    if !(size > 0.0 && size.is_finite()) {
        return Vec::new();
    }
    let mut seen: HashSet<[i32; 3]> = HashSet::with_capacity(points.len() / 4 + 1);
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.iter().all(|c| c.is_finite()))
        .filter_map(|(i, p)| {
            let key = p.map(|c| (c / size).floor().clamp(i32::MIN as f32, i32::MAX as f32) as i32);
            seen.insert(key).then_some(i)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_point_per_voxel_in_input_order() {
        let pts = [
            [0.0005, 0.0, 0.0],
            [0.0010, 0.0005, 0.0], // same 3 mm voxel as the first
            [0.0040, 0.0, 0.0],    // the next voxel along x
            [-0.0005, 0.0, 0.0],   // below zero: its own voxel
            [f32::NAN, 0.0, 0.0],
        ];
        assert_eq!(voxel_downsample(&pts, 0.003), vec![0, 2, 3]);
        assert!(voxel_downsample(&pts, 0.0).is_empty());
    }

    #[test]
    fn density_no_longer_matters() {
        // The same 3 cm square seen at 0.5 mm and at 1.5 mm spacing: the same voxels.
        let square = |step: f32| -> Vec<[f32; 3]> {
            let n = (0.03 / step) as usize;
            (0..n)
                .flat_map(|i| (0..n).map(move |j| [i as f32 * step, j as f32 * step, 0.0]))
                .collect()
        };
        let fine = voxel_downsample(&square(0.0005), 0.003).len();
        let coarse = voxel_downsample(&square(0.0015), 0.003).len();
        assert_eq!(fine, 100);
        assert_eq!(coarse, 100);
    }
}
