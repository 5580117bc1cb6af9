//! State classification (3.5): the angle alpha of eq. 1 at each edge of a front to the adjacent
//! front, and the 4-bit state field of the edges where alpha is below `3 pi / 4`.

use crate::front::FrontId;
use crate::store::Adjacents;
use crate::store::Fronts;
use hmorph_topo::geom::front_alpha;
use hmorph_topo::{DVec3, Mesh};
use std::f64::consts::PI;

/// The angle below which an adjacent front counts as a face of the proto-hex (3.5).
pub const STATE_ANGLE: f64 = 3.0 * PI / 4.0;

/// The adjacent front of `f` across its edge `i` (`quad[i]-quad[i+1]`) and the angle alpha to it.
///
/// Only fronts that run along the edge the other way (`b -> a`) qualify: the fronts round one
/// region of tets are oriented consistently, so a front with the edge the same way bounds
/// another wedge of tets at a non-manifold edge. Where more than one qualifies (the tets meet
/// the edge in more than one wedge), the one with the smallest alpha is taken: turning from `f`
/// through the tets, it is the first front met, so the one that bounds the same wedge as `f`.
pub fn adjacent(mesh: &Mesh, fronts: &Fronts, f: FrontId, i: usize) -> Option<(FrontId, f64)> {
    let front = fronts.get(f)?;
    adjacent_with_normal(mesh, fronts, f, front.normal(mesh), i)
}

/// [`adjacent`] with front `f`'s normal already computed (it is the same at all four edges).
fn adjacent_with_normal(mesh: &Mesh, fronts: &Fronts, f: FrontId, n: DVec3, i: usize) -> Option<(FrontId, f64)> {
    let front = fronts.get(f)?;
    let (a, b) = (front.quad[i % 4], front.quad[(i + 1) % 4]);
    // The edge a -> b runs counterclockwise about the inward normal, as eq. 1 wants.
    let e = mesh.pos(b) - mesh.pos(a);
    let mut best: Option<(FrontId, f64)> = None;
    // The live fronts at `a`, ascending (as `Fronts::with_edge` lists them), without the list.
    for &g in fronts.at_node(a) {
        if g == f {
            continue;
        }
        let Some(other) = fronts.get(g) else { continue };
        if other.reversed_edge(a, b).is_none() {
            continue;
        }
        let alpha = front_alpha(n, other.normal(mesh), e);
        if best.is_none_or(|(_, b)| alpha < b) {
            best = Some((g, alpha));
        }
    }
    best
}

/// The adjacent front and alpha at each of the four edges of front `f` (see [`adjacent`]).
pub fn adjacents(mesh: &Mesh, fronts: &Fronts, f: FrontId) -> Adjacents {
    let Some(front) = fronts.get(f) else { return [None; 4] };
    let n = front.normal(mesh);
    [0, 1, 2, 3].map(|i| adjacent_with_normal(mesh, fronts, f, n, i))
}

/// The state bit field from the adjacent fronts at the four edges (eq. 1 at each).
pub fn state_from(adj: &Adjacents) -> u8 {
    let mut s = 0u8;
    for (i, a) in adj.iter().enumerate() {
        if a.is_some_and(|(_, alpha)| alpha < STATE_ANGLE) {
            s |= 1 << i;
        }
    }
    s
}

/// The state bit field of front `f` (eq. 1 at each of its four edges).
pub fn state_of(mesh: &Mesh, fronts: &Fronts, f: FrontId) -> u8 {
    state_from(&adjacents(mesh, fronts, f))
}

/// Recomputes the state of every live front and pushes every active one on its list, in id
/// order (so the last boundary quad is the first tried among equals).
pub fn classify_all(mesh: &Mesh, fronts: &mut Fronts) {
    for f in 0..fronts.len() as FrontId {
        if fronts.get(f).is_some_and(|fr| fr.is_live()) {
            let s = state_of(mesh, fronts, f);
            if let Some(fr) = fronts.get_mut(f) {
                fr.state = s;
            }
            fronts.push(f);
        }
    }
}
