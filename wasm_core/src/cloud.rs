//! The point cloud type shared by the parsers, the preprocessing and the pipeline.

use serde::{Deserialize, Serialize};

/// A point cloud: positions in metres (any frame the caller chose) and optional per-point colours.
///
/// Invariant kept by every constructor in this crate: all coordinates are finite, and `colors`,
/// when present, has one entry per point.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointCloud {
    /// Point positions, `[x, y, z]`.
    pub points: Vec<[f32; 3]>,
    /// Optional 8-bit RGB colour per point.
    pub colors: Option<Vec<[u8; 3]>>,
}

impl PointCloud {
    /// A cloud from positions alone.
    pub fn from_points(points: Vec<[f32; 3]>) -> Self {
        Self {
            points,
            colors: None,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The sub-cloud at `indices` (colours follow their points). Indices must be in range.
    pub fn select(&self, indices: &[usize]) -> Self {
        Self {
            points: indices.iter().map(|&i| self.points[i]).collect(),
            colors: self
                .colors
                .as_ref()
                .map(|c| indices.iter().map(|&i| c[i]).collect()),
        }
    }

    /// Axis-aligned bounds `(min, max)`, or `None` for an empty cloud.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        bounds_of(&self.points)
    }

    /// Mean of the points, or `None` for an empty cloud.
    pub fn centroid(&self) -> Option<[f32; 3]> {
        if self.points.is_empty() {
            return None;
        }
        let mut s = [0f64; 3];
        for p in &self.points {
            for k in 0..3 {
                s[k] += f64::from(p[k]);
            }
        }
        let n = self.points.len() as f64;
        Some([(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32])
    }
}

/// Squared Euclidean distance between two points.
#[inline]
pub fn dist2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dz = a[2] - b[2];
    dx * dx + dy * dy + dz * dz
}

/// Axis-aligned bounds `(min, max)` of `points`, or `None` when there are none.
pub fn bounds_of(points: &[[f32; 3]]) -> Option<([f32; 3], [f32; 3])> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(mut lo, mut hi), p| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
        (lo, hi)
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_keeps_colours_aligned() {
        let c = PointCloud {
            points: vec![[0.0; 3], [1.0; 3], [2.0; 3]],
            colors: Some(vec![[0; 3], [10; 3], [20; 3]]),
        };
        let s = c.select(&[2, 0]);
        assert_eq!(s.points, vec![[2.0; 3], [0.0; 3]]);
        assert_eq!(s.colors, Some(vec![[20; 3], [0; 3]]));
    }

    #[test]
    fn bounds_and_centroid() {
        let c = PointCloud::from_points(vec![[0.0, -1.0, 2.0], [2.0, 1.0, 4.0]]);
        assert_eq!(c.bounds(), Some(([0.0, -1.0, 2.0], [2.0, 1.0, 4.0])));
        assert_eq!(c.centroid(), Some([1.0, 0.0, 3.0]));
        assert_eq!(PointCloud::default().bounds(), None);
    }
}
