//! Room for a pyramid by pushing its quad into the hex behind it.
//!
//! Where no way gives a quad its pyramid, the tets over it are too thin for an apex: most often
//! the front left another front at a small angle beside it (docs/pyramid.md), a wedge no pyramid
//! fits in. Before the hex behind the quad is given back to tets, its quad's movable nodes are
//! moved into the hex, along the hex edges that leave the quad, which thins the hex (a box stays
//! a box) and opens the wedge; the quad is then tried again. All in one checkpoint, kept only if
//! the quad gets its pyramid; the moves keep every element positive, the hexes at the moved nodes
//! at the bar below and their pyramids above the stage's floor (the tets only positive: a flat
//! one left is the rescues' business, as anywhere in the stage).

use crate::dissolve::hex_with_face;
use crate::form::{form_pyramid, PyramidOutcome, HEX_SJ_KEPT, PYRAMID_SJ_FLOOR};
use hmorph_tetops::{Hold, TetOps};
use hmorph_topo::mesh::{ConstraintId, NodeId, HEX_EDGES};
use hmorph_topo::surface::Face;
use hmorph_topo::Mesh;

/// The pushes tried, in order: which of the quad's four corners move (bit `i`: corner `i`) and
/// how far, as a share of each one's hex edge. All four first (the quad moves into its hex), then
/// the two ends of each edge (the quad turns about the opposite edge, away from a front that
/// meets it there).
pub const PUSHES: [(u8, f64); 6] =
    [(0b1111, 0.2), (0b1111, 0.35), (0b0011, 0.35), (0b0110, 0.35), (0b1100, 0.35), (0b1001, 0.35)];

/// What a pushed corner's move keeps: it may back off, its hexes keep [`HEX_SJ_KEPT`] (or their
/// own), its pyramids stay above [`PYRAMID_SJ_FLOOR`].
const HOLD: Hold = Hold { whole: false, hex_floor: HEX_SJ_KEPT, pyramid_floor: PYRAMID_SJ_FLOOR };

/// Tries the [`PUSHES`] on quad constraint `id` (a quad facing tets with a hex behind it), each in
/// a checkpoint: its movable corners relocated towards their targets (backing off where an
/// element would invert, so every element stays positive by the exact predicate), every hex at
/// them left at scaled Jacobian [`HEX_SJ_KEPT`] or its own, if lower, every pyramid at them above
/// [`PYRAMID_SJ_FLOOR`]; then [`form_pyramid`]. The first that forms the pyramid is kept;
/// otherwise the mesh is exactly as it was.
pub fn push_and_form(mesh: &mut Mesh, ops: &mut TetOps, id: ConstraintId) -> Option<PyramidOutcome> {
    if !mesh.constraint_exists(id) {
        return None;
    }
    let Face::Quad(q) = mesh.constraint(id).face else { return None };
    let h = hex_with_face(mesh, q, None)?;
    let v = mesh.hex(h).v;
    // Each quad corner's hex edge that leaves the quad: its other end.
    let away: Vec<NodeId> = q
        .iter()
        .map(|&n| {
            HEX_EDGES.iter().find_map(|&[i, j]| match (v[i] == n, v[j] == n) {
                (true, _) if !q.contains(&v[j]) => Some(v[j]),
                (_, true) if !q.contains(&v[i]) => Some(v[i]),
                _ => None,
            })
        })
        .collect::<Option<Vec<_>>>()?;
    if !q.iter().any(|&n| mesh.node(n).tag.is_movable()) {
        return None;
    }
    for (mask, share) in PUSHES {
        let movers: Vec<usize> = (0..4).filter(|&i| mask & (1 << i) != 0 && mesh.node(q[i]).tag.is_movable()).collect();
        if movers.is_empty() {
            continue;
        }
        let cp = mesh.checkpoint();
        let counters = ops.counters;
        let moved = movers.iter().all(|&i| {
            let target = mesh.pos(q[i]).lerp(mesh.pos(away[i]), share);
            ops.relocate_holding(mesh, q[i], target, HOLD)
        });
        if moved {
            if let Ok(o) = form_pyramid(mesh, ops, id) {
                mesh.commit(cp);
                return Some(o);
            }
        }
        mesh.rollback(cp);
        ops.counters = counters;
    }
    None
}
