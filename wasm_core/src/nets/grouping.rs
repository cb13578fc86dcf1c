//! PointNet++'s neighbourhoods, computed on the CPU for a batch of clouds.
//!
//! Every cloud in a batch has the same number of points. Indices are global into the batch's
//! flattened point list (`b · N + i`), so a layer gathers with one `select` over `[B·N, C]` rows.

use crate::preprocess::{ball_query, farthest_point_sampling};

/// One set-abstraction level's shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelSpec {
    /// Centres kept (FPS).
    pub centres: usize,
    /// Ball radius, metres.
    pub radius: f32,
    /// Points gathered per centre.
    pub samples: usize,
}

/// Another ball around a level's centres (multi-scale grouping, MSG): its radius and the points
/// it gathers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Ball radius, metres.
    pub radius: f32,
    /// Points gathered per centre.
    pub samples: usize,
}

/// The members of one extra scale's groups, for a batch (the level's centres).
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// `B · S · K` global indices of the grouped points into the level's input points.
    pub members: Vec<i64>,
    /// Points per group.
    pub samples: usize,
    /// The radius, to scale local coordinates.
    pub radius: f32,
}

/// The indices of one level, for a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    /// `B · S` global indices of the centres into the level's input points.
    pub centres: Vec<i64>,
    /// `B · S · K` global indices of the grouped points into the level's input points.
    pub members: Vec<i64>,
    /// Centres per cloud.
    pub per_cloud: usize,
    /// Points per group.
    pub samples: usize,
    /// The radius, to scale local coordinates.
    pub radius: f32,
    /// The extra scales' groups around the same centres (none: single-scale grouping).
    pub extra: Vec<Group>,
}

/// All levels' indices for a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Clouds in the batch.
    pub batch: usize,
    /// Points per cloud at the input.
    pub points: usize,
    /// One entry per level, first to last.
    pub levels: Vec<Level>,
}

/// Plan the levels for `clouds` (each of the same length); `extra[l]` are level `l`'s extra
/// scales (shorter or empty: single-scale grouping there).
pub fn plan(clouds: &[Vec<[f32; 3]>], specs: &[LevelSpec], extra: &[Vec<Scale>]) -> Plan {
    let batch = clouds.len();
    let points = clouds.first().map_or(0, Vec::len);
    let mut current: Vec<Vec<[f32; 3]>> = clouds.to_vec();
    let mut levels = Vec::with_capacity(specs.len());
    for (l, spec) in specs.iter().enumerate() {
        let scales = extra.get(l).map_or(&[][..], Vec::as_slice);
        let n = current.first().map_or(0, Vec::len);
        let s = spec.centres.min(n);
        let mut centres = Vec::with_capacity(batch * s);
        let mut members = Vec::with_capacity(batch * s * spec.samples);
        let mut groups: Vec<Group> = scales
            .iter()
            .map(|sc| Group {
                members: Vec::with_capacity(batch * s * sc.samples),
                samples: sc.samples,
                radius: sc.radius,
            })
            .collect();
        let mut next = Vec::with_capacity(batch);
        for (b, cloud) in current.iter().enumerate() {
            let idx = farthest_point_sampling(cloud, s, 0);
            let cxyz: Vec<[f32; 3]> = idx.iter().map(|&i| cloud[i]).collect();
            let off = (b * n) as i64;
            let global = |g: Vec<usize>| g.into_iter().map(move |i| off + i as i64);
            members.extend(global(ball_query(cloud, &cxyz, spec.radius, spec.samples)));
            for g in &mut groups {
                g.members
                    .extend(global(ball_query(cloud, &cxyz, g.radius, g.samples)));
            }
            centres.extend(idx.iter().map(|&i| off + i as i64));
            next.push(cxyz);
        }
        levels.push(Level {
            centres,
            members,
            per_cloud: s,
            samples: spec.samples,
            radius: spec.radius,
            extra: groups,
        });
        current = next;
    }
    Plan {
        batch,
        points,
        levels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_global_and_in_range() {
        let a: Vec<[f32; 3]> = (0..64).map(|i| [i as f32 * 0.01, 0.0, 0.0]).collect();
        let b: Vec<[f32; 3]> = (0..64).map(|i| [0.0, i as f32 * 0.01, 0.0]).collect();
        let specs = [
            LevelSpec {
                centres: 16,
                radius: 0.05,
                samples: 8,
            },
            LevelSpec {
                centres: 4,
                radius: 0.2,
                samples: 4,
            },
        ];
        let p = plan(&[a.clone(), b.clone()], &specs, &[]);
        assert_eq!(p.levels[0].centres.len(), 32);
        assert_eq!(p.levels[0].members.len(), 32 * 8);
        // Cloud 1's first-level indices point into its own half of the batch.
        assert!(p.levels[0].centres[16..]
            .iter()
            .all(|&i| (64..128).contains(&i)));
        assert!(p.levels[0].members[16 * 8..]
            .iter()
            .all(|&i| (64..128).contains(&i)));
        // The second level indexes the first level's centres (16 per cloud).
        assert!(p.levels[1].members[..16]
            .iter()
            .all(|&i| (0..16).contains(&i)));
        assert!(p.levels[1].members[16..]
            .iter()
            .all(|&i| (16..32).contains(&i)));
        assert!(p.levels.iter().all(|l| l.extra.is_empty()));
        // A second, wider ball on the first level: the same centres, its own members.
        let wide = Scale {
            radius: 0.2,
            samples: 12,
        };
        let m = plan(&[a, b], &specs, &[vec![wide]]);
        assert_eq!(m.levels[0].centres, p.levels[0].centres);
        assert_eq!(m.levels[0].members, p.levels[0].members);
        let g = &m.levels[0].extra[0];
        assert_eq!((g.members.len(), g.samples, g.radius), (32 * 12, 12, 0.2));
        assert!(g.members[16 * 12..].iter().all(|&i| (64..128).contains(&i)));
        assert!(m.levels[1].extra.is_empty());
    }
}
