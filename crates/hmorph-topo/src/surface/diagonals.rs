//! The warped quads' diagonals made to agree, for the hexes on them (not in the paper).
//!
//! The volume a quad surface encloses is defined on each quad's `0-2` split (here, in the tet
//! stage and in the independent checker), and a warped quad keeps that split wherever it is a
//! face: so the hex the front builds on a warped input quad must split it on its `0-2`
//! diagonal, which fixes which of its two five-tet splits the hex takes. Two such hexes side by
//! side split the face between them alike only where their base quads' `0-2` diagonals end at
//! the same node of the shared edge; where they do not, that face must be made planar or one of
//! the two stays a hole (docs/front.md, "Warped input quads and the hexes' parity"). Which node
//! a quad lists first is an accident of the file, so on a curved surface about half the edges
//! between warped quads disagree.
//!
//! [`orient_diagonals`] lists some quads from their second node instead (the same quad, the same
//! orientation, the other diagonal as its `0-2`) so that those edges agree (all of them where
//! each patch of warped quads is two-colourable, as on every bundled fixture). It changes the
//! volume the surface encloses by the slivers between the two splits of the quads it turns,
//! which it reports: it is a change of the input's definition that the caller opts into, never
//! made by the pipeline itself.

use super::{Face, SurfaceMesh};
use crate::geom::quad_diagonal_is_free;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// What [`orient_diagonals`] found and did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagonalReport {
    /// Quads whose diagonal is not free (`crate::geom::quad_diagonal_is_free`).
    pub warped_quads: usize,
    /// Edges shared by two warped quads.
    pub warped_edges: usize,
    /// Of those, the ones whose two quads' `0-2` diagonals end at different nodes, before.
    pub disagreeing_before: usize,
    /// The same after.
    pub disagreeing_after: usize,
    /// Quads now listed from their second node.
    pub turned_quads: usize,
    /// The volume the surface encloses on the `0-2` splits, before and after (the divergence
    /// theorem over the triangles, summed over the components with their signs).
    pub volume_before: f64,
    /// See `volume_before`.
    pub volume_after: f64,
}

/// How many quads are warped, how many edges two warped quads share, and on how many of those
/// the two quads' `0-2` diagonals end at different nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DiagonalCounts {
    /// Quads whose diagonal is not free (each keeps its 0-2 split).
    pub warped_quads: usize,
    /// Edges shared by two warped quads.
    pub warped_edges: usize,
    /// Of those, the ones whose two quads' `0-2` diagonals end at different nodes.
    pub disagreeing: usize,
}

/// The counts of [`DiagonalCounts`] for `surface`, as it stands.
pub fn diagonal_counts(surface: &SurfaceMesh) -> DiagonalCounts {
    let warped = warped_quads(surface);
    let constraints = constraints(surface, &warped);
    DiagonalCounts {
        warped_quads: warped.iter().filter(|&&w| w).count(),
        warped_edges: constraints.len(),
        disagreeing: constraints.iter().filter(|c| c.differ).count(),
    }
}

/// Turns warped quads (lists them from their second node) so that the edges between two warped
/// quads have both quads' `0-2` diagonals ending at the same node: every such edge where each
/// patch of warped quads is two-colourable, else those a breadth-first assignment and single
/// turns that lower the count reach; of a patch's two equivalent assignments, the one that turns
/// fewer quads. Triangles, quads whose diagonal is free and every node stay as they are; so does
/// each face's orientation. Deterministic (face order decides every tie). Where no edge
/// disagrees afterwards (every patch two-colourable), a second call turns nothing.
pub fn orient_diagonals(surface: &mut SurfaceMesh) -> DiagonalReport {
    let warped = warped_quads(surface);
    let cons = constraints(surface, &warped);
    let volume_before = enclosed_volume(surface);
    let disagreeing_before = cons.iter().filter(|c| c.differ).count();
    let turn = choose_turns(surface.faces.len(), &warped, &cons);
    let mut turned_quads = 0;
    for (f, face) in surface.faces.iter_mut().enumerate() {
        if let (true, Face::Quad([a, b, c, d])) = (turn[f], *face) {
            *face = Face::Quad([b, c, d, a]);
            turned_quads += 1;
        }
    }
    let disagreeing_after = constraints(surface, &warped).iter().filter(|c| c.differ).count();
    DiagonalReport {
        warped_quads: warped.iter().filter(|&&w| w).count(),
        warped_edges: cons.len(),
        disagreeing_before,
        disagreeing_after,
        turned_quads,
        volume_before,
        volume_after: enclosed_volume(surface),
    }
}

/// Per face: a quad whose diagonal is not free.
fn warped_quads(surface: &SurfaceMesh) -> Vec<bool> {
    let p = |i: u32| surface.points.get(i as usize).copied().unwrap_or(DVec3::ZERO);
    surface.faces.iter().map(|f| matches!(f, Face::Quad(q) if !quad_diagonal_is_free(q.map(p)))).collect()
}

/// An edge between warped quads `a` and `b`: `differ` when their `0-2` diagonals end at
/// different nodes of it (turning one of the two quads flips that).
struct Constraint {
    a: usize,
    b: usize,
    differ: bool,
}

/// The edges shared by exactly two warped quads, in the order of their node pairs.
fn constraints(surface: &SurfaceMesh, warped: &[bool]) -> Vec<Constraint> {
    // (edge) -> the warped quads on it, each with the edge's smaller node's place in the quad.
    let mut by_edge: BTreeMap<(u32, u32), Vec<(usize, usize)>> = BTreeMap::new();
    for (f, face) in surface.faces.iter().enumerate() {
        let Face::Quad(q) = face else { continue };
        if !warped[f] {
            continue;
        }
        for k in 0..4 {
            let (u, v) = (q[k], q[(k + 1) % 4]);
            let (lo, at) = if u < v { (u, k) } else { (v, (k + 1) % 4) };
            by_edge.entry((lo, u.max(v))).or_default().push((f, at));
        }
    }
    by_edge
        .into_values()
        .filter(|on| on.len() == 2)
        // The smaller node is on quad f's 0-2 diagonal exactly when its place is even.
        .map(|on| Constraint { a: on[0].0, b: on[1].0, differ: (on[0].1 + on[1].1) % 2 == 1 })
        .collect()
}

/// Which warped quads to turn: per connected patch of warped quads (across the constraint
/// edges), a breadth-first assignment that satisfies each quad's edge to the quad it was reached
/// from, then single-quad turns while one lowers the count of disagreeing edges, and last the
/// whole patch turned back if that turns fewer quads (turning a whole patch changes no edge).
fn choose_turns(faces: usize, warped: &[bool], cons: &[Constraint]) -> Vec<bool> {
    let mut nbrs: Vec<Vec<(usize, bool)>> = vec![Vec::new(); faces];
    for c in cons {
        nbrs[c.a].push((c.b, c.differ));
        nbrs[c.b].push((c.a, c.differ));
    }
    let mut turn = vec![false; faces];
    let mut patch = vec![usize::MAX; faces];
    let mut patches: Vec<Vec<usize>> = Vec::new();
    let mut queue = VecDeque::new();
    for start in 0..faces {
        if !warped[start] || patch[start] != usize::MAX {
            continue;
        }
        let id = patches.len();
        let mut members = vec![start];
        patch[start] = id;
        queue.push_back(start);
        while let Some(f) = queue.pop_front() {
            for &(g, differ) in &nbrs[f] {
                if patch[g] == usize::MAX {
                    patch[g] = id;
                    // Agree with f: turned alike unless they differ now.
                    turn[g] = turn[f] ^ differ;
                    members.push(g);
                    queue.push_back(g);
                }
            }
        }
        patches.push(members);
    }
    // An edge disagrees when exactly one of its quads is turned xor they differ now.
    let disagreeing_at = |turn: &[bool], f: usize| nbrs[f].iter().filter(|&&(g, d)| turn[f] ^ turn[g] ^ d).count();
    // Each pass turns only quads with more disagreeing edges than agreeing ones, so the total
    // falls at every turn and this ends; the bound is a guard.
    for _ in 0..64 {
        let mut changed = false;
        for f in 0..faces {
            if warped[f] && 2 * disagreeing_at(&turn, f) > nbrs[f].len() {
                turn[f] = !turn[f];
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    for members in &patches {
        if 2 * members.iter().filter(|&&f| turn[f]).count() > members.len() {
            for &f in members {
                turn[f] = !turn[f];
            }
        }
    }
    turn
}

/// The volume the faces enclose on their `0-2` splits (fans from node 0), by the divergence
/// theorem relative to the first point: positive for an outward surface.
fn enclosed_volume(surface: &SurfaceMesh) -> f64 {
    let r = surface.points.first().copied().unwrap_or(DVec3::ZERO);
    let p = |i: u32| surface.points.get(i as usize).copied().unwrap_or(r) - r;
    let mut six = 0.0;
    for face in &surface.faces {
        let n = face.nodes();
        for k in 1..n.len() - 1 {
            six += p(n[0]).dot(p(n[k]).cross(p(n[k + 1])));
        }
    }
    six / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::generate;

    /// The warped quads' 0-2 diagonals, turned back to front at random (a deterministic hash of
    /// the face index), so that about half the edges between them disagree.
    fn scrambled(mut s: SurfaceMesh) -> SurfaceMesh {
        for (i, f) in s.faces.iter_mut().enumerate() {
            if let Face::Quad([a, b, c, d]) = *f {
                if (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 63 == 1 {
                    *f = Face::Quad([b, c, d, a]);
                }
            }
        }
        s
    }

    /// The same quad, listed from another node in the same cyclic order.
    fn same_quad(a: &Face, b: &Face) -> bool {
        match (a, b) {
            (Face::Quad(x), Face::Quad(y)) => (0..4).any(|k| (0..4).all(|i| x[i] == y[(i + k) % 4])),
            _ => a == b,
        }
    }

    #[test]
    fn a_flat_surface_is_left_alone() {
        let mut s = scrambled(generate::cube(4, 1.0));
        let before = s.clone();
        let r = orient_diagonals(&mut s);
        assert_eq!(s, before);
        assert_eq!((r.warped_quads, r.warped_edges, r.turned_quads), (0, 0, 0));
    }

    #[test]
    fn on_the_cube_sphere_every_warped_edge_comes_to_agree_and_the_quads_stay() {
        // The cube-sphere's quads are all warped but for the faces' centre rows, and its quad
        // graph is bipartite (a sphere of quads), so every edge between warped quads can agree.
        let mut s = scrambled(generate::sphere(6).unwrap());
        let before = s.clone();
        let DiagonalCounts { warped_edges: edges, disagreeing: disagree, .. } = diagonal_counts(&s);
        assert!(edges > 100 && disagree > edges / 4, "the scramble must leave work: {disagree} of {edges}");
        let r = orient_diagonals(&mut s);
        assert_eq!((r.warped_edges, r.disagreeing_before), (edges, disagree));
        assert_eq!(r.disagreeing_after, 0);
        let again = diagonal_counts(&s);
        assert_eq!(
            (again.warped_quads, again.warped_edges, again.disagreeing),
            (r.warped_quads, edges, 0),
            "counted again"
        );
        assert_eq!(s.points, before.points, "no node moves");
        assert!(s.faces.iter().zip(&before.faces).all(|(a, b)| same_quad(a, b)));
        let turned = s.faces.iter().zip(&before.faces).filter(|(a, b)| a != b).count();
        assert_eq!(turned, r.turned_quads);
        assert!(2 * turned <= r.warped_quads, "the patch turned back if that turns fewer");
        assert!(r.volume_after != r.volume_before && (r.volume_after - r.volume_before).abs() < 1e-2 * r.volume_before);
        // A fixed point: a second call turns nothing.
        let again = orient_diagonals(&mut s);
        assert_eq!((again.turned_quads, again.disagreeing_after), (0, 0));
    }

    #[test]
    fn on_a_random_star_every_warped_edge_comes_to_agree() {
        // The torus of revolution has planar quads only; a star-shaped surface's are warped.
        let mut s = scrambled(generate::star_shaped(7, 5).unwrap());
        let DiagonalCounts { warped_edges: edges, disagreeing: disagree, .. } = diagonal_counts(&s);
        assert!(edges > 100 && disagree > edges / 4, "{disagree} of {edges}");
        let r = orient_diagonals(&mut s);
        assert_eq!(r.disagreeing_after, 0, "{r:?}");
        assert_eq!((diagonal_counts(&s).warped_edges, diagonal_counts(&s).disagreeing), (edges, 0));
    }
}
