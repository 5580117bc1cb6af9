//! Deterministic test surfaces: all-quad, outward, closed, genus 0, with exact coordinates
//! wherever the shape allows (grid shapes are built on integer lattices and scaled once).

use super::{Face, SurfaceMesh};
use glam::DVec3;
use rustc_hash::{FxHashMap, FxHashSet};
use std::f64::consts::TAU;

/// Collects lattice points into nodes in order of first use, so that equal lattice points are one
/// node and the numbering is deterministic.
struct Lattice {
    index: FxHashMap<[i64; 3], u32>,
    points: Vec<DVec3>,
    scale: f64,
}

impl Lattice {
    fn new(scale: f64) -> Self {
        Lattice {
            index: FxHashMap::default(),
            points: Vec::new(),
            scale,
        }
    }

    fn node(&mut self, p: [i64; 3], divisor: f64) -> u32 {
        let next = self.points.len() as u32;
        let scale = self.scale;
        *self.index.entry(p).or_insert_with(|| {
            self.points
                .push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64) * scale / divisor);
            next
        })
    }

    /// The outward unit face of lattice cell `cell` on the side `positive` of axis `axis`.
    fn cell_face(&mut self, cell: [i64; 3], axis: usize, positive: bool, divisor: f64) -> Face {
        let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
        let corner = |du: i64, dv: i64| {
            let mut p = cell;
            // Saturating: absurd cell coordinates must not panic.
            p[axis] = p[axis].saturating_add(i64::from(positive));
            p[b] = p[b].saturating_add(du);
            p[c] = p[c].saturating_add(dv);
            p
        };
        // (0,0) (1,0) (1,1) (0,1) in (b, c) turns about +axis, since e_b x e_c = e_axis.
        let order = if positive {
            [(0, 0), (1, 0), (1, 1), (0, 1)]
        } else {
            [(0, 0), (0, 1), (1, 1), (1, 0)]
        };
        Face::Quad(order.map(|(u, v)| self.node(corner(u, v), divisor)))
    }
}

/// The cube `[0, size]^3`, each side meshed `n x n`: `6 n^2` quads and `6 n^2 + 2` nodes, shared
/// edge and corner nodes merged. Coordinates are `i * size / n` (exact when that is representable,
/// e.g. `size` and `n` powers of two). `n = 0` gives the empty surface.
pub fn cube(n: usize, size: f64) -> SurfaceMesh {
    let mut lat = Lattice::new(size);
    let n = n as i64;
    let mut faces = Vec::with_capacity((6 * n * n) as usize);
    for axis in 0..3 {
        for positive in [false, true] {
            for u in 0..n {
                for v in 0..n {
                    let mut cell = [0i64; 3];
                    cell[axis] = if positive { n - 1 } else { 0 };
                    cell[(axis + 1) % 3] = u;
                    cell[(axis + 2) % 3] = v;
                    faces.push(lat.cell_face(cell, axis, positive, n as f64));
                }
            }
        }
    }
    SurfaceMesh {
        points: lat.points,
        faces,
    }
}

/// The boundary of a set of unit lattice cells (`cell` = `[i, i+1] x [j, j+1] x [k, k+1]`): one
/// outward quad for each cell side facing an empty cell, nodes merged, integer coordinates.
/// Duplicate cells are ignored. The surface is a 2-manifold when no two cells meet only at an edge
/// or a node across empty space (the caller's responsibility; [`super::prepare_surface`] checks it).
pub fn voxel_surface(cells: &[[i64; 3]]) -> SurfaceMesh {
    let mut sorted = cells.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let occupied: FxHashSet<[i64; 3]> = sorted.iter().copied().collect();
    let mut lat = Lattice::new(1.0);
    let mut faces = Vec::new();
    for &c in &sorted {
        for axis in 0..3 {
            for positive in [false, true] {
                let mut nb = c;
                nb[axis] = nb[axis].saturating_add(if positive { 1 } else { -1 });
                if !occupied.contains(&nb) {
                    faces.push(lat.cell_face(c, axis, positive, 1.0));
                }
            }
        }
    }
    SurfaceMesh {
        points: lat.points,
        faces,
    }
}

fn boxes(bs: &[([i64; 3], [i64; 3])]) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for &(lo, hi) in bs {
        for i in lo[0]..hi[0] {
            for j in lo[1]..hi[1] {
                for k in lo[2]..hi[2] {
                    out.push([i, j, k]);
                }
            }
        }
    }
    out
}

/// The unit cells of [`blocky`]: a slab `12 x 11 x 3`, a step `6 x 11 x 3` on it, a second step
/// `3 x 11 x 3` on that (a stepped L in the x-z section), a boss `3 x 5 x 3` on the slab beside
/// the steps and a small boss `2 x 3 x 2` on the top step: 750 cells, sorted, no duplicates.
pub fn blocky_cells() -> Vec<[i64; 3]> {
    let mut c = boxes(&[
        ([0, 0, 0], [12, 11, 3]),
        ([0, 0, 3], [6, 11, 6]),
        ([0, 0, 6], [3, 11, 9]),
        ([8, 3, 3], [11, 8, 6]),
        ([1, 4, 9], [3, 7, 11]),
    ]);
    c.sort_unstable();
    c.dedup();
    c
}

/// The surface of [`blocky_cells`] on the unit grid: encloses exactly 750.
pub fn blocky() -> SurfaceMesh {
    voxel_surface(&blocky_cells())
}

/// [`penta_with`] with height 1 in 4 layers of 0.25.
///
/// The cap's quads are about 0.29-0.40 across, so layers of 0.25 make hexes of comparable sides.
pub fn penta() -> SurfaceMesh {
    penta_with(1.0, 4)
}

/// A prism on the regular pentagon of circumradius 1 centred on the z axis (a vertex on +x),
/// from `z = 0` to `z = height`.
///
/// Each cap is cut into 5 quads (centre, an edge midpoint, the vertex after it, the next edge
/// midpoint), each split 2 x 2: 20 quads and 31 nodes per cap, 20 of them on its boundary. The
/// sides have `layers` rows of 20 quads. With 4 layers: 120 quads, 122 nodes; the hex mesh that
/// sweeps a cap through the layers has 80 hexes and 155 nodes (the paper's Table 2, Penta).
/// `layers = 0` gives the empty surface.
pub fn penta_with(height: f64, layers: usize) -> SurfaceMesh {
    if layers == 0 {
        return SurfaceMesh::default();
    }
    let vert: Vec<DVec3> = (0..5)
        .map(|i| {
            let a = TAU * i as f64 / 5.0;
            DVec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let mid: Vec<DVec3> = (0..5)
        .map(|i| (vert[i] + vert[(i + 1) % 5]) * 0.5)
        .collect();
    // The 2D cap: nodes and quads (counterclockwise seen from +z) and the boundary ring.
    let mut cap: Vec<DVec3> = vec![DVec3::ZERO];
    let add = |p: DVec3, cap: &mut Vec<DVec3>| {
        cap.push(p);
        (cap.len() - 1) as u32
    };
    let v: Vec<u32> = vert.iter().map(|&p| add(p, &mut cap)).collect();
    let m: Vec<u32> = mid.iter().map(|&p| add(p, &mut cap)).collect();
    let cm: Vec<u32> = mid.iter().map(|&p| add(p * 0.5, &mut cap)).collect();
    // A[i]: midpoint of M[i-1] V[i]; B[i]: midpoint of V[i] M[i].
    let a: Vec<u32> = (0..5)
        .map(|i| add((mid[(i + 4) % 5] + vert[i]) * 0.5, &mut cap))
        .collect();
    let b: Vec<u32> = (0..5)
        .map(|i| add((vert[i] + mid[i]) * 0.5, &mut cap))
        .collect();
    let f: Vec<u32> = (0..5)
        .map(|i| add((mid[(i + 4) % 5] + vert[i] + mid[i]) * 0.25, &mut cap))
        .collect();
    let mut cap_quads: Vec<[u32; 4]> = Vec::with_capacity(20);
    let mut ring: Vec<u32> = Vec::with_capacity(20);
    for i in 0..5 {
        let p = (i + 4) % 5;
        // g[s][t]: s from C toward M[i-1], t from C toward M[i].
        let g = [[0, cm[i], m[i]], [cm[p], f[i], b[i]], [m[p], a[i], v[i]]];
        for s in 0..2 {
            for t in 0..2 {
                cap_quads.push([g[s][t], g[s + 1][t], g[s + 1][t + 1], g[s][t + 1]]);
            }
        }
        ring.extend([m[p], a[i], v[i], b[i]]);
    }
    let nc = cap.len() as u32;
    let mut points: Vec<DVec3> = Vec::with_capacity(2 * cap.len() + 20 * (layers - 1));
    points.extend(cap.iter().copied());
    points.extend(cap.iter().map(|p| DVec3::new(p.x, p.y, height)));
    let z = |k: usize| height * k as f64 / layers as f64;
    let mut ring_at: Vec<Vec<u32>> = vec![ring.clone()];
    for k in 1..layers {
        let first = points.len() as u32;
        points.extend(ring.iter().map(|&r| {
            let p = cap[r as usize];
            DVec3::new(p.x, p.y, z(k))
        }));
        ring_at.push((first..first + 20).collect());
    }
    ring_at.push(ring.iter().map(|&r| r + nc).collect());
    let mut faces: Vec<Face> = Vec::with_capacity(40 + 20 * layers);
    faces.extend(
        cap_quads
            .iter()
            .map(|&[p, q, r, s]| Face::Quad([p, s, r, q])),
    );
    faces.extend(cap_quads.iter().map(|q| Face::Quad(q.map(|n| n + nc))));
    for k in 0..layers {
        for j in 0..20 {
            let jn = (j + 1) % 20;
            faces.push(Face::Quad([
                ring_at[k][j],
                ring_at[k][jn],
                ring_at[k + 1][jn],
                ring_at[k + 1][j],
            ]));
        }
    }
    SurfaceMesh { points, faces }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_counts() {
        let c = cube(3, 1.0);
        assert_eq!(c.faces.len(), 54);
        assert_eq!(c.points.len(), 6 * 9 + 2);
    }

    #[test]
    fn blocky_has_750_cells() {
        assert_eq!(blocky_cells().len(), 750);
    }

    #[test]
    fn penta_counts() {
        let p = penta();
        assert_eq!(p.faces.len(), 120);
        assert_eq!(p.points.len(), 122);
    }
}
