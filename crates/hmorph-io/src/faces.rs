//! The boundary of a volume mesh: the faces used by exactly one cell, oriented outward from it.
//!
//! Local faces in VTK node order, each listed counterclockwise seen from outside the cell (so its
//! right-hand normal points out of a positively oriented cell). The MSH writer emits these as the
//! boundary elements of the mesh.

use hmorph_topo::{Cell, Face};
use rustc_hash::FxHashMap;

const TET: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
const PYR_BASE: [usize; 4] = [0, 3, 2, 1];
const PYR_SIDES: [[usize; 3]; 4] = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
const HEX: [[usize; 4]; 6] = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];

/// The faces of a cell, outward, in a fixed local order.
pub fn cell_faces(cell: &Cell) -> Vec<Face> {
    let n = cell.nodes();
    let tri = |f: &[usize; 3]| Face::Tri([n[f[0]], n[f[1]], n[f[2]]]);
    let quad = |f: &[usize; 4]| Face::Quad([n[f[0]], n[f[1]], n[f[2]], n[f[3]]]);
    match cell {
        Cell::Tet(_) => TET.iter().map(tri).collect(),
        Cell::Pyramid(_) => std::iter::once(quad(&PYR_BASE)).chain(PYR_SIDES.iter().map(tri)).collect(),
        Cell::Hex(_) => HEX.iter().map(quad).collect(),
    }
}

/// An orientation-free key of a face: its sorted nodes, padded for triangles so that a triangle
/// never matches a quad.
fn key(f: &Face) -> [u32; 4] {
    let mut k = [u32::MAX; 4];
    for (slot, &v) in k.iter_mut().zip(f.nodes()) {
        *slot = v;
    }
    k.sort_unstable();
    k
}

/// The faces used by exactly one cell, each oriented outward from that cell, in the order of
/// their cells and then of the local faces (deterministic: the hash map only counts).
pub fn boundary_faces(cells: &[Cell]) -> Vec<Face> {
    let mut count: FxHashMap<[u32; 4], u32> = FxHashMap::default();
    for c in cells {
        for f in cell_faces(c) {
            *count.entry(key(&f)).or_insert(0) += 1;
        }
    }
    let mut out = Vec::new();
    for c in cells {
        for f in cell_faces(c) {
            if count.get(&key(&f)) == Some(&1) {
                out.push(f);
            }
        }
    }
    out
}
