//! Triangle meshes: a Wavefront OBJ reader (vertices and faces; polygons fanned into triangles),
//! scaling, and area-weighted surface sampling.

use std::path::Path;
use tograsp_core::rng::SplitMix64;

/// A triangle mesh in metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

/// Why an OBJ file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// File-system error.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// A line that does not parse.
    #[error("OBJ line {line}: {reason}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// No triangle.
    #[error("mesh has no faces")]
    Empty,
}

impl Mesh {
    /// Read an OBJ file and multiply its vertices by `scale`.
    pub fn read_obj(path: &Path, scale: f64) -> Result<Self, MeshError> {
        let text = std::fs::read_to_string(path)?;
        Self::parse_obj(&text, scale)
    }

    /// Parse OBJ text and multiply its vertices by `scale`.
    pub fn parse_obj(text: &str, scale: f64) -> Result<Self, MeshError> {
        let mut m = Mesh::default();
        for (ln, line) in text.lines().enumerate() {
            let err = |reason: String| MeshError::Syntax {
                line: ln + 1,
                reason,
            };
            let mut toks = line.split_whitespace();
            match toks.next() {
                Some("v") => {
                    let mut p = [0f32; 3];
                    for v in p.iter_mut() {
                        let t = toks
                            .next()
                            .ok_or_else(|| err("vertex needs 3 values".into()))?;
                        let x: f64 = t
                            .parse()
                            .map_err(|_| err(format!("'{t}' is not a number")))?;
                        *v = (x * scale) as f32;
                    }
                    if p.iter().any(|v| !v.is_finite()) {
                        return Err(err("non-finite vertex".into()));
                    }
                    m.vertices.push(p);
                }
                Some("f") => {
                    let n = m.vertices.len() as i64;
                    let idx: Vec<u32> = toks
                        .map(|t| {
                            let first = t.split('/').next().unwrap_or("");
                            let i: i64 = first
                                .parse()
                                .map_err(|_| err(format!("bad face index '{t}'")))?;
                            let i = if i < 0 { n + i } else { i - 1 };
                            if i < 0 || i >= n {
                                return Err(err(format!("face index {t} out of range")));
                            }
                            Ok(i as u32)
                        })
                        .collect::<Result<_, _>>()?;
                    if idx.len() < 3 {
                        return Err(err("face with fewer than 3 vertices".into()));
                    }
                    for k in 1..idx.len() - 1 {
                        m.triangles.push([idx[0], idx[k], idx[k + 1]]);
                    }
                }
                _ => {}
            }
        }
        if m.triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        Ok(m)
    }

    fn corners(&self, t: &[u32; 3]) -> [[f32; 3]; 3] {
        t.map(|i| self.vertices[i as usize])
    }

    /// Area of each triangle.
    pub fn triangle_areas(&self) -> Vec<f32> {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
                let x = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
            })
            .collect()
    }

    /// `n` points spread uniformly over the surface (area-weighted), deterministic for `seed`.
    pub fn sample_surface(&self, n: usize, seed: u64) -> Vec<[f32; 3]> {
        let areas = self.triangle_areas();
        let mut cdf = Vec::with_capacity(areas.len());
        let mut acc = 0f64;
        for a in &areas {
            acc += f64::from(*a);
            cdf.push(acc);
        }
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let x = r.next_f64() * acc;
                let ti = cdf
                    .partition_point(|&c| c < x)
                    .min(self.triangles.len() - 1);
                let [a, b, c] = self.corners(&self.triangles[ti]);
                let (mut u, mut v) = (r.next_f64() as f32, r.next_f64() as f32);
                if u + v > 1.0 {
                    u = 1.0 - u;
                    v = 1.0 - v;
                }
                std::array::from_fn(|k| a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]))
            })
            .collect()
    }

    /// Add `other`'s triangles to this mesh: one mesh of both, as a scene of several objects.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.vertices.len() as u32;
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// The closed axis-aligned box from `lo` to `hi`: 8 vertices, 12 triangles.
    pub fn cuboid(lo: [f32; 3], hi: [f32; 3]) -> Self {
        // Vertex `i` takes axis k's high side where bit k of i is set.
        let vertices = (0..8u32)
            .map(|i| std::array::from_fn(|k| if i >> k & 1 == 1 { hi[k] } else { lo[k] }))
            .collect();
        let mut triangles = Vec::with_capacity(12);
        for k in 0..3 {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            for side in 0..2u32 {
                let corner = |u: u32, v: u32| side << k | u << a | v << b;
                triangles.push([corner(0, 0), corner(1, 0), corner(1, 1)]);
                triangles.push([corner(0, 0), corner(1, 1), corner(0, 1)]);
            }
        }
        Self {
            vertices,
            triangles,
        }
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }

    /// Centre of the bounding box and the radius of the sphere about it that holds every vertex.
    pub fn bounding_sphere(&self) -> ([f32; 3], f32) {
        let (lo, hi) = self.bounds();
        let c = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let r = self
            .vertices
            .iter()
            .map(|v| tograsp_core::cloud::dist2(v, &c))
            .fold(0.0f32, f32::max)
            .sqrt();
        (c, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "# unit square in z=0\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n";

    #[test]
    fn parses_polygons_and_scales() {
        let m = Mesh::parse_obj(QUAD, 2.0).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.vertices[2], [2.0, 2.0, 0.0]);
        let total: f32 = m.triangle_areas().iter().sum();
        assert!((total - 4.0).abs() < 1e-6);
    }

    #[test]
    fn negative_indices_and_errors() {
        let m = Mesh::parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", 1.0).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert!(matches!(
            Mesh::parse_obj("v 0 0\n", 1.0),
            Err(MeshError::Syntax { line: 1, .. })
        ));
        assert!(matches!(
            Mesh::parse_obj("v 0 0 0\nf 1 2 3\n", 1.0),
            Err(MeshError::Syntax { line: 2, .. })
        ));
        assert!(matches!(
            Mesh::parse_obj("v 0 0 0\n", 1.0),
            Err(MeshError::Empty)
        ));
    }

    #[test]
    fn surface_samples_lie_on_the_surface() {
        let m = Mesh::parse_obj(QUAD, 1.0).unwrap();
        let pts = m.sample_surface(1000, 1);
        assert!(pts
            .iter()
            .all(|p| p[2] == 0.0 && (0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1])));
        // Uniform by area: about half the samples in each half of the square.
        let left = pts.iter().filter(|p| p[0] < 0.5).count();
        assert!((400..600).contains(&left), "{left}");
    }
}
