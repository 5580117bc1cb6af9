//! node_relocation (paper 3.7): move an interior node; where a neighbour would invert, back off
//! along the segment from the old to the new position.
//!
//! Every element at the node is positive exactly when the node lies in the intersection of open
//! half-spaces (one per corner tet), a convex set containing the old position. Along the segment
//! old -> new the feasible positions are therefore an interval `[0, t*)`, which bisection finds.

use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use glam::DVec3;
use hmorph_topo::geom::{orient3d, orient3d_filter};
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

/// A corner (tet, or corner tet of a hex or pyramid) at the relocated node that the bisection of
/// [`plan_relocate`] has to look at, with the fractions below which it is surely positive and
/// above which it surely is not: only between the two does a step test it exactly.
#[derive(Clone, Copy, Debug)]
struct OpenCorner {
    ids: [NodeId; 4],
    /// For `t` below this, positive by the exact predicate at the bisection's point for `t`.
    positive_below: f64,
    /// For `t` above this, negative by the exact predicate there.
    negative_above: f64,
}

/// The corners of the elements at `n` for a move from `old` to `target`, each with where along
/// the segment it is surely positive or surely negative at the points the bisection computes
/// (`old + (target - old) * t`, rounded); the corners surely positive all along are left out.
///
/// Why the bounds hold: a corner's orientation is affine in `n`'s position, so on the exact
/// segment it is `(1 - t) o0 + t o1`, between the values at the two ends. Each end's value lies
/// within the floating-point filter's error bound (Shewchuk's, which `orient3d` uses; twice it
/// here) of the filter's value. A rounded point lies within `delta` of the exact segment in each
/// coordinate (three roundings, each at most half an ulp of values below `|old| + |target -
/// old|`), which moves the orientation by at most `sum |g_i| delta_i` (`drift`), `g` its gradient
/// in `n` (the other three points' face normal, bounded by absolute products). So where the
/// lower bound of `(1 - t) o0 + t o1` exceeds the drift the exact test passes, and where its upper
/// bound is below minus the drift it fails; the fractions are widened by a relative 1e-9 for
/// their own rounding. Every test a step skips would have given the answer it assumes, so the
/// bisection finds the same fraction.
fn open_corners(mesh: &Mesh, n: NodeId, old: DVec3, target: DVec3) -> Vec<OpenCorner> {
    let delta = ((old.abs() + (target - old).abs()) * (2.0 * f64::EPSILON)).map(|x| x + f64::MIN_POSITIVE);
    let mut open = Vec::new();
    for &e in mesh.star(n) {
        let v = mesh.elem_nodes(e);
        let corners: &[[usize; 4]] = match e.kind() {
            ElemKind::Tet => &[[0, 1, 2, 3]],
            ElemKind::Hex => &HEX_CORNERS,
            ElemKind::Pyramid => &PYRAMID_CORNERS,
        };
        for c in corners {
            let ids = c.map(|i| v[i]);
            let here = ids.map(|m| mesh.pos(m));
            let mut slots = (0..4).filter(|&i| ids[i] == n);
            let (positive_below, negative_above) = match (slots.next(), slots.next()) {
                // Not a node of this corner: its orientation is the same everywhere.
                (None, _) => {
                    let (lo, hi) = orient3d_bounds(here);
                    if lo > 0.0 {
                        continue;
                    }
                    if hi < 0.0 {
                        (f64::NEG_INFINITY, f64::NEG_INFINITY)
                    } else {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    }
                }
                (Some(k), None) => {
                    let [q1, q2, q3] = [(k + 1) % 4, (k + 2) % 4, (k + 3) % 4].map(|i| here[i]);
                    let (u, w) = (q2 - q1, q3 - q1);
                    let g = DVec3::new(
                        (u.y * w.z).abs() + (u.z * w.y).abs(),
                        (u.z * w.x).abs() + (u.x * w.z).abs(),
                        (u.x * w.y).abs() + (u.y * w.x).abs(),
                    ) * (1.0 + 1e-12);
                    let drift = g.dot(delta) * (1.0 + 1e-12) + f64::MIN_POSITIVE;
                    let (mut from, mut to) = (here, here);
                    from[k] = old;
                    to[k] = target;
                    let ((l0, u0), (l1, u1)) = (orient3d_bounds(from), orient3d_bounds(to));
                    if l0 > drift && l1 > drift {
                        continue;
                    }
                    let below = if l0 > drift { (l0 - drift) / (l0 - l1) * (1.0 - 1e-9) } else { f64::NEG_INFINITY };
                    let above = if u1 < -drift {
                        if u0 < -drift {
                            f64::NEG_INFINITY
                        } else {
                            (u0 + drift) / (u0 - u1) * (1.0 + 1e-9) + f64::MIN_POSITIVE
                        }
                    } else {
                        f64::INFINITY
                    };
                    (below, above)
                }
                // `n` twice in one corner: no such element is valid; test it every time.
                _ => (f64::NEG_INFINITY, f64::INFINITY),
            };
            open.push(OpenCorner { ids, positive_below, negative_above });
        }
    }
    open
}

/// Whether every corner of `open` is positive by the exact predicate with `n` at `p`, the
/// bisection's point for fraction `t`: by its bounds where they decide, by the exact test where
/// they do not. The one at `*first` goes first, and `*first` is left at the one that fails (the
/// answer does not depend on the order).
fn open_corners_positive(mesh: &Mesh, n: NodeId, open: &[OpenCorner], t: f64, p: DVec3, first: &mut usize) -> bool {
    let positive = |c: &OpenCorner| {
        if t < c.positive_below {
            return true;
        }
        if t > c.negative_above {
            return false;
        }
        let q = c.ids.map(|m| if m == n { p } else { mesh.pos(m) });
        orient3d(q[0], q[1], q[2], q[3]) > 0.0
    };
    if let Some(c) = open.get(*first) {
        if !positive(c) {
            return false;
        }
    }
    match open.iter().position(|c| !positive(c)) {
        Some(i) => {
            *first = i;
            false
        }
        None => true,
    }
}

/// Bounds of the exact value of [`orient3d`] of these points: the floating-point filter's value
/// less and plus twice its error bound (`orient3d_filter`; twice, for margin).
fn orient3d_bounds([a, b, c, d]: [DVec3; 4]) -> (f64, f64) {
    let (value, bound) = orient3d_filter(a, b, c, d);
    let err = 2.0 * bound * (1.0 + 1e-12);
    (value - err, value + err)
}

/// A planned relocation of `n` towards `target`, and the fraction of the way it goes (1 when the
/// whole move is valid). Refused for a fixed node, a non-finite target, or when no fraction above
/// `2^-BISECTION_STEPS` keeps every element positive.
pub fn plan_relocate(mesh: &Mesh, n: NodeId, target: DVec3) -> Result<(Plan, f64), Refusal> {
    relocatable(mesh, n, target)?;
    if star_positive_at(mesh, n, target, &[]) {
        return relocation(mesh, n, target, 1.0);
    }
    let old = mesh.pos(n);
    // The corners provably positive all along the segment need no test at any step.
    let open = open_corners(mesh, n, old, target);
    let mut first = 0;
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (lo + hi);
        if open_corners_positive(mesh, n, &open, mid, along(old, target, mid), &mut first) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    if lo == 0.0 {
        return Err(Refusal::InvertedElement(n));
    }
    relocation(mesh, n, target, lo)
}

/// The refusals of [`plan_relocate`] that do not depend on where the node goes.
fn relocatable(mesh: &Mesh, n: NodeId, target: DVec3) -> Result<(), Refusal> {
    if !mesh.node_exists(n) {
        return Err(Refusal::NotApplicable("no such node"));
    }
    if !mesh.node(n).tag.is_movable() {
        return Err(Refusal::FixedNode(n));
    }
    if !target.is_finite() {
        return Err(Refusal::NotApplicable("target is not finite"));
    }
    Ok(())
}

/// The point a fraction `t` of the way from `old` to `target`, as the bisection computes it (the
/// rounding [`open_corners`] bounds).
fn along(old: DVec3, target: DVec3, t: f64) -> DVec3 {
    old + (target - old) * t
}

/// The checked plan moving `n` the fraction `fraction` of the way to `target`.
fn relocation(mesh: &Mesh, n: NodeId, target: DVec3, fraction: f64) -> Result<(Plan, f64), Refusal> {
    let mut plan = Plan::new(OpKind::Relocate);
    plan.moves.push((n, along(mesh.pos(n), target, fraction)));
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
        // Where only the whole move counts, the bisection that would find the fraction to back
        // off to is not needed: `plan_relocate` goes the whole way exactly when the star is
        // positive at the target.
        let planned = if hold.whole {
            relocatable(mesh, n, target).and_then(|()| {
                if star_positive_at(mesh, n, target, &[]) {
                    relocation(mesh, n, target, 1.0)
                } else {
                    Err(Refusal::InvertedElement(n))
                }
            })
        } else {
            plan_relocate(mesh, n, target)
        };
        let Ok((plan, _)) = planned else { return false };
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

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::build::kuhn_grid;

    /// The bisection as it was before the open corners: every element tested exactly at every
    /// step.
    fn reference_fraction(mesh: &Mesh, n: NodeId, target: DVec3) -> Option<f64> {
        let old = mesh.pos(n);
        let at = |t: f64| old + (target - old) * t;
        if star_positive_at(mesh, n, target, &[]) {
            return Some(1.0);
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..BISECTION_STEPS {
            let mid = 0.5 * (lo + hi);
            if star_positive_at(mesh, n, at(mid), &[]) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (lo > 0.0).then_some(lo)
    }

    /// The open corners' bounds leave the bisection's answer as it was: every interior node of a
    /// jittered grid moved towards far, near and nearly degenerate targets (along its star's
    /// edges and faces, where corners turn flat exactly at dyadic fractions).
    #[test]
    fn the_bisection_with_open_corners_finds_the_same_fraction() {
        let mut mesh = kuhn_grid(4);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let interior: Vec<NodeId> =
            mesh.node_ids().filter(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Interior).collect();
        for &n in &interior {
            let p = mesh.pos(n);
            mesh.set_pos(n, p + DVec3::new(next(), next(), next()) * 0.3);
        }
        let (mut whole, mut part) = (0, 0);
        for &n in &interior {
            let old = mesh.pos(n);
            let neighbours: Vec<DVec3> =
                mesh.tets_around(n).flat_map(|t| mesh.tet(t).v).filter(|&m| m != n).map(|m| mesh.pos(m)).collect();
            let mut targets: Vec<DVec3> = (0..12).map(|_| old + DVec3::new(next(), next(), next()) * 3.0).collect();
            // Through a neighbour, and to twice and exactly four times past it: corners turn
            // flat at fractions 1/2 and 1/4.
            for &q in neighbours.iter().take(6) {
                targets.push(old + (q - old) * 2.0);
                targets.push(old + (q - old) * 4.0);
                targets.push(q);
            }
            for target in targets {
                let want = reference_fraction(&mesh, n, target);
                let got = plan_relocate(&mesh, n, target).ok().map(|(_, f)| f);
                assert_eq!(got, want, "node {n} towards {target}");
                match want {
                    Some(1.0) => whole += 1,
                    Some(_) => part += 1,
                    None => {}
                }
            }
        }
        assert!(whole > 0 && part > 100, "{whole} whole, {part} partial");
    }
}
