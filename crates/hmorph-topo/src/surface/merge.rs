//! Merging duplicate nodes and dropping unused ones.
//!
//! - **Exact** (no tolerance): nodes merge when their coordinates are bitwise equal after
//!   `-0.0` is read as `0.0`.
//! - **With a tolerance `t`**: nodes are visited in index order; each merges into the
//!   lowest-indexed earlier *kept* node within Euclidean distance `t` (found through a uniform grid
//!   of cell size `t`), or is kept. Merging is not transitive: a chain of nodes each `0.9 t` apart
//!   keeps every other one. The result depends only on the input order: deterministic.
//!
//! A merged node takes the coordinates of the node it merges into (the lowest index).

use super::{Face, SurfaceMesh};
use glam::DVec3;
use rustc_hash::FxHashMap;

/// The result of [`merge_and_compact`].
pub struct Merged {
    /// The mesh on the kept, used nodes (in input order), faces re-indexed.
    pub mesh: SurfaceMesh,
    /// For each node of `mesh`, its index in the input.
    pub original: Vec<usize>,
    /// How many input nodes were merged into another.
    pub merged: usize,
    /// How many kept nodes no face used.
    pub unused: usize,
}

fn key(p: DVec3) -> [u64; 3] {
    // Adding +0.0 turns -0.0 into +0.0 and leaves every other value alone.
    [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()]
}

/// For each node, the node it merges into (itself when kept). Coordinates must be finite and
/// `tol`, if given, positive and finite.
pub fn representatives(points: &[DVec3], tol: Option<f64>) -> Vec<usize> {
    let mut rep = Vec::with_capacity(points.len());
    match tol {
        None => {
            let mut seen: FxHashMap<[u64; 3], usize> = FxHashMap::default();
            for (i, &p) in points.iter().enumerate() {
                rep.push(*seen.entry(key(p)).or_insert(i));
            }
        }
        Some(t) => {
            let cell = |p: DVec3| -> [i64; 3] {
                // `as` saturates, so far-out coordinates land in the outermost cells (still
                // correct: the distance test below decides).
                [(p.x / t).floor() as i64, (p.y / t).floor() as i64, (p.z / t).floor() as i64]
            };
            let mut grid: FxHashMap<[i64; 3], Vec<usize>> = FxHashMap::default();
            for (i, &p) in points.iter().enumerate() {
                let c = cell(p);
                let mut best: Option<usize> = None;
                for dx in -1i64..=1 {
                    for dy in -1i64..=1 {
                        for dz in -1i64..=1 {
                            let k = [c[0].saturating_add(dx), c[1].saturating_add(dy), c[2].saturating_add(dz)];
                            for &j in grid.get(&k).map_or(&[][..], |v| v.as_slice()) {
                                if points[j].distance(p) <= t && best.is_none_or(|b| j < b) {
                                    best = Some(j);
                                }
                            }
                        }
                    }
                }
                match best {
                    Some(j) => rep.push(j),
                    None => {
                        grid.entry(c).or_default().push(i);
                        rep.push(i);
                    }
                }
            }
        }
    }
    rep
}

/// Merge duplicates (see the module documentation), re-index the faces and drop the nodes no face
/// uses. Face indices must already be in range.
pub fn merge_and_compact(mesh: SurfaceMesh, tol: Option<f64>) -> Merged {
    let rep = representatives(&mesh.points, tol);
    let merged = rep.iter().enumerate().filter(|&(i, &r)| i != r).count();
    let mut used = vec![false; mesh.points.len()];
    for f in &mesh.faces {
        for &n in f.nodes() {
            if let Some(&r) = rep.get(n as usize) {
                used[r] = true;
            }
        }
    }
    let kept = rep.iter().enumerate().filter(|&(i, &r)| i == r).count();
    let mut new_index = vec![u32::MAX; mesh.points.len()];
    let mut points = Vec::new();
    let mut original = Vec::new();
    for (i, &p) in mesh.points.iter().enumerate() {
        if used[i] {
            new_index[i] = points.len() as u32;
            points.push(p);
            original.push(i);
        }
    }
    let map = |n: u32| -> u32 { rep.get(n as usize).and_then(|&r| new_index.get(r)).copied().unwrap_or(u32::MAX) };
    let faces = mesh
        .faces
        .iter()
        .map(|f| match *f {
            Face::Tri(t) => Face::Tri(t.map(map)),
            Face::Quad(q) => Face::Quad(q.map(map)),
        })
        .collect();
    let unused = kept - points.len();
    Merged { mesh: SurfaceMesh { points, faces }, original, merged, unused }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_merge_treats_negative_zero_as_zero() {
        let pts =
            vec![DVec3::new(0.0, 1.0, 2.0), DVec3::new(-0.0, 1.0, 2.0), DVec3::new(0.0, 1.0, 2.0 + f64::EPSILON * 2.0)];
        assert_eq!(representatives(&pts, None), vec![0, 0, 2]);
        assert_eq!(representatives(&pts, Some(1e-9)), vec![0, 0, 0]);
    }

    #[test]
    fn tolerance_merge_keeps_lowest_and_is_not_transitive() {
        let pts: Vec<DVec3> = [0.0, 0.9, 1.8, 0.5].iter().map(|&x| DVec3::new(x, 0.0, 0.0)).collect();
        // 0.9 merges into 0; 1.8 is 1.8 from node 0 (kept); 0.5 is within 1 of 0 and of 1.8? no:
        // 1.3 from 1.8, so it merges into 0.
        assert_eq!(representatives(&pts, Some(1.0)), vec![0, 0, 2, 0]);
    }

    #[test]
    fn compaction_counts() {
        let m = SurfaceMesh {
            points: vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::Y,
                DVec3::Z, // unused
                DVec3::X, // duplicate of 1
            ],
            faces: vec![Face::Tri([0, 4, 2])],
        };
        let r = merge_and_compact(m, None);
        assert_eq!(r.merged, 1);
        assert_eq!(r.unused, 1);
        assert_eq!(r.mesh.points, vec![DVec3::ZERO, DVec3::X, DVec3::Y]);
        assert_eq!(r.mesh.faces, vec![Face::Tri([0, 1, 2])]);
        assert_eq!(r.original, vec![0, 1, 2]);
    }
}
