//! node_relocation (paper 3.7): move an interior node; where a neighbour would invert, back off
//! along the segment from the old to the new position.
//!
//! Every element at the node is positive exactly when the node lies in the intersection of open
//! half-spaces (one per corner tet), a convex set containing the old position. Along the segment
//! old -> new the feasible positions are therefore an interval `[0, t*)`, which bisection finds.

use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use glam::DVec3;
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::*;
use hmorph_topo::Mesh;

/// Bisection steps when backing off (the fraction found is within `2^-BISECTION_STEPS` of the
/// largest feasible one).
pub const BISECTION_STEPS: u32 = 20;

/// Whether every element at `n` (tets, and every corner of hexes and pyramids) would be positive
/// with `n` at `p`, ignoring the tets in `skip`.
pub fn star_positive_at(mesh: &Mesh, n: NodeId, p: DVec3, skip: &[TetId]) -> bool {
    let at = |m: NodeId| if m == n { p } else { mesh.pos(m) };
    mesh.star(n).iter().all(|&e| {
        let v = mesh.elem_nodes(e);
        let corners: &[[usize; 4]] = match e.kind() {
            ElemKind::Tet => {
                if skip.contains(&e.slot()) {
                    return true;
                }
                &[[0, 1, 2, 3]]
            }
            ElemKind::Hex => &HEX_CORNERS,
            ElemKind::Pyramid => &PYRAMID_CORNERS,
        };
        corners.iter().all(|c| orient3d(at(v[c[0]]), at(v[c[1]]), at(v[c[2]]), at(v[c[3]])) > 0.0)
    })
}

/// A planned relocation of `n` towards `target`, and the fraction of the way it goes (1 when the
/// whole move is valid). Refused for a fixed node, a non-finite target, or when no fraction above
/// `2^-BISECTION_STEPS` keeps every element positive.
pub fn plan_relocate(mesh: &Mesh, n: NodeId, target: DVec3) -> Result<(Plan, f64), Refusal> {
    if !mesh.node_exists(n) {
        return Err(Refusal::NotApplicable("no such node"));
    }
    if !mesh.node(n).tag.is_movable() {
        return Err(Refusal::FixedNode(n));
    }
    if !target.is_finite() {
        return Err(Refusal::NotApplicable("target is not finite"));
    }
    let old = mesh.pos(n);
    let at = |t: f64| old + (target - old) * t;
    let mut fraction = 1.0;
    if !star_positive_at(mesh, n, target, &[]) {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if star_positive_at(mesh, n, at(mid), &[]) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if lo == 0.0 {
            return Err(Refusal::InvertedElement(n));
        }
        fraction = lo;
    }
    let mut plan = Plan::new(OpKind::Relocate);
    plan.moves.push((n, at(fraction)));
    Ok((plan.check(mesh)?, fraction))
}
