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
    let mut hint = usize::MAX;
    star_positive_hinted(mesh, n, p, skip, &mut hint)
}

/// [`star_positive_at`], testing first the element of the star at index `*hint` (the one that
/// failed last), and leaving there the index of the element that fails, if one does. The answer
/// is the same in any order (every test is exact); a bisection asks about the same star twenty
/// times, and its failing halves mostly fail on the same element.
fn star_positive_hinted(mesh: &Mesh, n: NodeId, p: DVec3, skip: &[TetId], hint: &mut usize) -> bool {
    let at = |m: NodeId| if m == n { p } else { mesh.pos(m) };
    let positive = |e: ElemRef| {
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
    };
    let star = mesh.star(n);
    if let Some(&e) = star.get(*hint) {
        if !positive(e) {
            return false;
        }
    }
    match star.iter().position(|&e| !positive(e)) {
        Some(i) => {
            *hint = i;
            false
        }
        None => true,
    }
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
    let mut hint = usize::MAX;
    if !star_positive_hinted(mesh, n, target, &[], &mut hint) {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if star_positive_hinted(mesh, n, at(mid), &[], &mut hint) {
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

/// What [`TetOps::relocate_holding`](crate::TetOps::relocate_holding) keeps besides positivity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hold {
    /// Only the whole move counts: a relocation that would have to back off is refused.
    pub whole: bool,
    /// Every hex at the node keeps this scaled Jacobian, or its own from before if that is lower.
    pub hex_floor: f64,
    /// Every pyramid at the node stays above this scaled Jacobian.
    pub pyramid_floor: f64,
}

impl crate::TetOps {
    /// Relocates node `n` towards `target` (backing off where an element would invert, or not at
    /// all with `hold.whole`), every element at it positive by the exact predicate; `true` if the
    /// move was made and its hexes and pyramids then meet `hold`. On `false` the node may have
    /// moved: the caller, inside a checkpoint, rolls back.
    pub fn relocate_holding(&mut self, mesh: &mut Mesh, n: NodeId, target: DVec3, hold: Hold) -> bool {
        use hmorph_topo::quality::{hex_scaled_jacobian, pyramid_scaled_jacobian};
        let quality = |mesh: &Mesh, e: ElemRef| match e.kind() {
            ElemKind::Hex => hex_scaled_jacobian(&mesh.hex(e.slot()).v.map(|m| mesh.pos(m))),
            ElemKind::Pyramid => pyramid_scaled_jacobian(&mesh.pyramid(e.slot()).v.map(|m| mesh.pos(m))),
            ElemKind::Tet => 0.0,
        };
        // Only the whole move counts: where it inverts an element, the bisection that would find
        // the fraction to back off to is not needed (`plan_relocate` goes the whole way exactly
        // when this holds).
        if hold.whole && target.is_finite() && mesh.node_exists(n) && !star_positive_at(mesh, n, target, &[]) {
            return false;
        }
        let Ok((plan, fraction)) = plan_relocate(mesh, n, target) else { return false };
        if hold.whole && fraction < 1.0 {
            return false;
        }
        // A pyramid is held to the floor alone, so only the hexes' values before are needed.
        let before: Vec<(ElemRef, f64)> = mesh
            .star(n)
            .iter()
            .filter(|e| e.kind() != ElemKind::Tet)
            .map(|&e| (e, if e.kind() == ElemKind::Hex { quality(mesh, e) } else { 0.0 }))
            .collect();
        if self.apply(mesh, &plan).is_err() {
            return false;
        }
        before.iter().all(|&(e, b)| {
            let a = quality(mesh, e);
            match e.kind() {
                ElemKind::Hex => a >= hold.hex_floor.min(b),
                _ => a > hold.pyramid_floor,
            }
        })
    }
}
