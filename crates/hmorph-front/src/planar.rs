//! Planar faces: where a proto-hex's reused faces disagree on its split (`DiagonalMismatch`),
//! the faces on the wrong diagonal are made planar and their nodes pinned.
//!
//! The validator and the independent checker measure a hex on a fixed five-tet split, which
//! gives each of its faces one of the two diagonals (all six from one of the two alternating sets
//! of corners). A face shared with an element that splits it on the other diagonal is measured
//! differently from its two sides, off by the sliver between the two splits (`|orient3d| / 6`),
//! unless its four nodes are coplanar: then both splits cover the same plane region and the
//! volumes add up. So such a face is flattened once (each movable node projected onto one
//! plane), and its nodes are pinned ([`hmorph_topo::NodeTag::Pinned`]) so that no
//! transformation moves them afterwards and the face stays planar for good. A pinned node may
//! still move within the planes of every planar hex face at it ([`HeldPlanes`]): here, where a
//! later face cannot be flattened with it held fixed, and in the local smoothing.

use hmorph_tetops::{Hold, TetOps};
use hmorph_topo::mesh::{HeldPlanes, NodeId};
use hmorph_topo::NodeTag;
use hmorph_topo::{DVec3, Mesh};

/// Largest move of a node onto the plane, as a share of the face's mean edge: a face warped more
/// than that is not bent flat (its hexes would change shape too much).
pub const MAX_FLATTEN_MOVE: f64 = 0.15;

/// [`MAX_FLATTEN_MOVE`] for the faces of a proto-hex's other numbering, tried only where those
/// of the first could not be made planar (`FrontOptions::flatten_either_numbering`): the proto-hex
/// fails otherwise, so a larger move is worth it there. 0.3 against 0.15, final share over 72 tet
/// meshes: blocky +0.14 (0.06), cutblock -0.06 (0.10), cube_cyls +0.36 (0.23), plate +0.07
/// (0.03); 0.5 over 36 was no better (docs/front.md).
pub const MAX_FLATTEN_MOVE_OTHER_NUMBERING: f64 = 0.3;

/// [`MAX_FLATTEN_MOVE`] for [`flatten_leaving_free`], the fronts left at the end: their nodes
/// stay free, so the later smoothing can give back what a larger move costs. Final share over
/// 36 tet meshes against 0.15: cutblock +0.20 (0.11), cube_cyls +0.23 (0.15), cutblock_qs
/// +0.04, blocky, the plate and the 8-cube unchanged (docs/front.md).
pub const MAX_FLATTEN_MOVE_LEFT: f64 = 0.3;

/// Whether the four nodes of `q` are coplanar ([`hmorph_topo::geom::quad_is_planar`]).
pub fn is_planar(mesh: &Mesh, q: [NodeId; 4]) -> bool {
    hmorph_topo::geom::quad_is_planar(q.map(|n| mesh.pos(n)))
}

/// The mean length of a quad's four edges.
pub(crate) fn mean_edge(p: &[DVec3; 4]) -> f64 {
    (0..4).map(|i| p[i].distance(p[(i + 1) % 4])).sum::<f64>() / 4.0
}

/// Makes quad `q` planar and pins its nodes, inside the caller's checkpoint: the plane holds its
/// fixed nodes (input or pinned) and is otherwise as near the quad's mean plane as they allow;
/// each movable node is relocated onto it, keeping every element positive by the exact predicate
/// and every hex at its nodes at scaled Jacobian `hex_floor` or at its own, if lower. Returns
/// `false` (the mesh then part-way, to be rolled back) where four fixed nodes are not coplanar, a
/// node would move more than [`MAX_FLATTEN_MOVE`] or a move is refused. A quad already planar to
/// the tolerance is only pinned; one of four input nodes that is planar to the tolerance but not
/// exactly (where `faces::diagonal_matters` still says its diagonal matters) is accepted as it
/// is: the sliver between its splits is below the tolerance, far under the validator's. Where the
/// flattening with pinned nodes held fixed fails (for any reason), it is tried once more, from the
/// mesh as it was, with each pinned node free to move within the planes of the planar hex faces
/// at it ([`HeldPlanes`]), and kept only if those faces are all still planar.
pub fn flatten_and_pin(mesh: &mut Mesh, ops: &mut TetOps, q: [NodeId; 4], hex_floor: f64) -> bool {
    flatten_and_pin_within(mesh, ops, q, hex_floor, MAX_FLATTEN_MOVE)
}

/// [`flatten_and_pin`] with `max_move` in place of [`MAX_FLATTEN_MOVE`].
pub fn flatten_and_pin_within(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    q: [NodeId; 4],
    hex_floor: f64,
    max_move: f64,
) -> bool {
    if !is_planar(mesh, q) {
        let cp = mesh.checkpoint();
        let counters = ops.counters;
        if flatten(mesh, ops, q, hex_floor, Pins::Fixed, max_move) {
            mesh.commit(cp);
        } else {
            mesh.rollback(cp);
            ops.counters = counters;
            // Whatever stopped it (most often pinned nodes held as fixed leave no plane, or one too
            // far), once more with them moving within the planes they are pinned for.
            let pinned = q.iter().any(|&n| mesh.node(n).tag == NodeTag::Pinned);
            if !pinned || !flatten(mesh, ops, q, hex_floor, Pins::InTheirPlanes, max_move) {
                return false;
            }
        }
    }
    for n in q {
        mesh.pin_node(n);
    }
    true
}

/// [`flatten_and_pin`] with the bound [`MAX_FLATTEN_MOVE_LEFT`], after which the nodes that were
/// free to move before are free again (pinned ones stay pinned): the face is planar now, and
/// later smoothing may warp it again.
/// For a face whose diagonal does not matter, such as a front left at the end, whose tets
/// split it on its hex's diagonal: a planar base gives the pyramid on it room above both
/// splits, and nodes left free keep the global smoothing's and the pyramid stage's moves
/// (pinned, they cost cutblock 4 points on one tet mesh). `false` as `flatten_and_pin`, the
/// mesh then part-way, to be rolled back.
pub fn flatten_leaving_free(mesh: &mut Mesh, ops: &mut TetOps, q: [NodeId; 4], hex_floor: f64) -> bool {
    let free = q.map(|n| mesh.node(n).tag.is_movable());
    if !flatten_and_pin_within(mesh, ops, q, hex_floor, MAX_FLATTEN_MOVE_LEFT) {
        return false;
    }
    for (&n, was_free) in q.iter().zip(free) {
        if was_free {
            mesh.unpin_node(n);
        }
    }
    true
}

/// How [`flatten`] treats the pinned nodes of a face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pins {
    /// As fixed: they stay where they are.
    Fixed,
    /// Free within every planar hex face at them (the faces they were pinned for are among
    /// those, so those stay planar); fixed where those faces leave them no freedom.
    InTheirPlanes,
}

/// One flattening of `q` (see [`flatten_and_pin`]), inside the caller's checkpoint; `false` where
/// it cannot be done.
fn flatten(mesh: &mut Mesh, ops: &mut TetOps, q: [NodeId; 4], hex_floor: f64, pins: Pins, max_move: f64) -> bool {
    let p = q.map(|n| mesh.pos(n));
    // Each node is fixed, movable, or (a pinned node with `Pins::InTheirPlanes`) held to the
    // planes of the planar hex faces at it.
    let mut held: [Option<HeldPlanes>; 4] = Default::default();
    let mut fixed = [false; 4];
    for i in 0..4 {
        let tag = mesh.node(q[i]).tag;
        if tag.is_movable() {
            continue;
        }
        if pins == Pins::InTheirPlanes && tag == NodeTag::Pinned {
            let planes = HeldPlanes::at(mesh, q[i], &[q]);
            if planes.rank() < 3 {
                held[i] = Some(planes);
                continue;
            }
        }
        fixed[i] = true;
    }
    let Some((origin, normal)) = plane(&p, fixed) else { return false };
    let limit = max_move * mean_edge(&p);
    // Every target first (each from the positions before any move), so that a node that would
    // go too far refuses the face before any other has moved.
    let mut targets = [None; 4];
    for i in (0..4).filter(|&i| !fixed[i]) {
        let target = match &held[i] {
            None => p[i] - normal * (p[i] - origin).dot(normal),
            // The nearest point on the new plane that stays on the held ones.
            Some(planes) => match planes.nearest(p[i], Some((normal, origin)), 1e-12 * limit) {
                Some(t) => t,
                None => return false,
            },
        };
        if target.distance(p[i]) > limit {
            return false;
        }
        targets[i] = Some(target);
    }
    // The face's own hexes hold their floor; the front has no pyramids yet.
    let hold = Hold { whole: true, hex_floor, pyramid_floor: 0.0 };
    for (i, &n) in q.iter().enumerate() {
        let Some(target) = targets[i] else { continue };
        let pinned = held[i].is_some();
        if pinned {
            mesh.unpin_node(n);
        }
        let moved = ops.relocate_holding(mesh, n, target, hold);
        if pinned {
            mesh.pin_node(n);
        }
        if !moved {
            return false;
        }
    }
    is_planar(mesh, q) && held.iter().flatten().all(|h| h.hold(mesh))
}

/// The unit Newell normal of a quad, if defined.
fn newell(p: &[DVec3; 4]) -> Option<DVec3> {
    let mut n = DVec3::ZERO;
    for i in 0..4 {
        n += p[i].cross(p[(i + 1) % 4]);
    }
    n.try_normalize()
}

/// The plane through the nodes of `p` marked `fixed` nearest the quad's mean plane (Newell's
/// normal through the centroid): `None` when it is not defined (four fixed nodes, or fixed ones
/// that leave no plane).
fn plane(p: &[DVec3; 4], fixed: [bool; 4]) -> Option<(DVec3, DVec3)> {
    let newell = newell(p)?;
    let fixed: Vec<DVec3> = (0..4).filter(|&i| fixed[i]).map(|i| p[i]).collect();
    match fixed.len() {
        0 => Some(((p[0] + p[1] + p[2] + p[3]) / 4.0, newell)),
        1 => Some((fixed[0], newell)),
        2 => {
            let e = (fixed[1] - fixed[0]).try_normalize()?;
            Some((fixed[0], (newell - e * newell.dot(e)).try_normalize()?))
        }
        3 => {
            let n = (fixed[1] - fixed[0]).cross(fixed[2] - fixed[0]).try_normalize()?;
            Some((fixed[0], if n.dot(newell) < 0.0 { -n } else { n }))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::build::kuhn_grid;
    use hmorph_topo::validate;

    fn node_at(mesh: &Mesh, p: [f64; 3]) -> NodeId {
        mesh.node_ids().find(|&n| mesh.pos(n) == DVec3::from(p)).unwrap()
    }

    fn warped_quad(mesh: &mut Mesh, q: [[f64; 3]; 4], lift: f64) -> [NodeId; 4] {
        let q = q.map(|p| node_at(mesh, p));
        mesh.set_pos(q[2], mesh.pos(q[2]) + DVec3::Z * lift);
        assert!(validate(mesh).is_empty());
        assert!(!is_planar(mesh, q));
        q
    }

    #[test]
    fn a_warped_face_of_interior_nodes_is_made_planar_and_pinned() {
        let mut mesh = kuhn_grid(3);
        let q = warped_quad(&mut mesh, [[1., 1., 1.], [2., 1., 1.], [2., 2., 1.], [1., 2., 1.]], 0.05);
        let mut ops = TetOps::default();
        assert!(flatten_and_pin(&mut mesh, &mut ops, q, 0.2));
        assert!(is_planar(&mesh, q));
        assert!(q.iter().all(|&n| mesh.node(n).tag == NodeTag::Pinned));
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
    }

    #[test]
    fn flattened_leaving_free_is_planar_with_its_free_nodes_free_and_the_fixed_ones_unmoved() {
        let (mut mesh, q, fixed) = grid_with_a_warped_face();
        let mut ops = TetOps::default();
        assert!(flatten_leaving_free(&mut mesh, &mut ops, q, 0.2));
        assert!(is_planar(&mesh, q));
        assert_eq!([q[0], q[3]].map(|n| mesh.pos(n)), fixed, "input nodes never move");
        assert_eq!([q[0], q[3]].map(|n| mesh.node(n).tag), [NodeTag::Boundary; 2]);
        assert!([q[1], q[2]].iter().all(|&n| mesh.node(n).tag.is_movable()), "free nodes stay free");
        assert!(validate(&mesh).is_empty());
        // A face whose free nodes would move more than `MAX_FLATTEN_MOVE_LEFT` of an edge is refused.
        let far = warped_quad(&mut mesh, [[0., 1., 2.], [1., 1., 2.], [1., 2., 2.], [0., 2., 2.]], 0.9);
        let cp = mesh.checkpoint();
        assert!(!flatten_leaving_free(&mut mesh, &mut ops, far, 0.2));
        mesh.rollback(cp);
        assert!(!is_planar(&mesh, far));
    }

    #[test]
    fn the_plane_holds_the_fixed_nodes() {
        let (mut mesh, q, fixed) = grid_with_a_warped_face();
        let mut ops = TetOps::default();
        assert!(flatten_and_pin(&mut mesh, &mut ops, q, 0.2));
        assert!(is_planar(&mesh, q));
        assert_eq!([q[0], q[3]].map(|n| mesh.pos(n)), fixed, "input nodes never move");
        assert_eq!(mesh.node(q[0]).tag, NodeTag::Boundary);
        assert_eq!(mesh.node(q[1]).tag, NodeTag::Pinned);
        assert!(validate(&mesh).is_empty());
    }

    /// `kuhn_grid(3)` with the face at `z = 1` over `0 <= x <= 1, 1 <= y <= 2` warped by 0.05,
    /// its nodes at `x = 0` fixed, and the positions of those two.
    fn grid_with_a_warped_face() -> (Mesh, [NodeId; 4], [DVec3; 2]) {
        let mut mesh = kuhn_grid(3);
        let q = warped_quad(&mut mesh, [[0., 1., 1.], [1., 1., 1.], [1., 2., 1.], [0., 2., 1.]], 0.05);
        let fixed = [q[0], q[3]].map(|n| mesh.pos(n));
        (mesh, q, fixed)
    }

    /// Cell `(1, 1, 1)` of `kuhn_grid(3)` as a hex (its six tets removed), and its corners in the
    /// order `x + 2y + 4z`.
    fn grid_with_a_hex() -> (Mesh, [NodeId; 8]) {
        let mut mesh = kuhn_grid(3);
        let c: [NodeId; 8] = std::array::from_fn(|i| {
            node_at(&mesh, [1.0 + (i & 1) as f64, 1.0 + ((i >> 1) & 1) as f64, 1.0 + ((i >> 2) & 1) as f64])
        });
        let inside: Vec<_> = mesh.tet_ids().filter(|&t| mesh.tet(t).v.iter().all(|n| c.contains(n))).collect();
        assert_eq!(inside.len(), 6);
        for t in inside {
            mesh.remove_tet(t).unwrap();
        }
        mesh.add_hex([c[0], c[1], c[3], c[2], c[4], c[5], c[7], c[6]], 1).unwrap();
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
        (mesh, c)
    }

    #[test]
    fn pinned_nodes_move_within_the_planes_they_are_pinned_for() {
        let (mut mesh, c) = grid_with_a_hex();
        // The hex's top face, planar and pinned as an earlier flattening leaves it. c[7] moves
        // along x: the top and the side y = 2 stay planar, and the side x = 2 it warps is split
        // alike by the hex and by the tets beside it (the volumes still add up).
        let top = [c[4], c[5], c[7], c[6]];
        mesh.set_pos(c[7], mesh.pos(c[7]) + DVec3::X * 0.05);
        for n in top {
            mesh.pin_node(n);
        }
        // The face above the side x = 2: two input nodes and the two pinned c[5], c[7].
        let above = [c[5], c[7], node_at(&mesh, [2., 2., 3.]), node_at(&mesh, [2., 1., 3.])];
        assert!(is_planar(&mesh, top) && !is_planar(&mesh, above));
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
        let input = [above[2], above[3]].map(|n| mesh.pos(n));
        let mut ops = TetOps::default();
        // Held fixed, the four nodes leave no plane; moving along x, the only direction the
        // planar hex faces at them leave (the top and y = 2 at c[7], the top and y = 1 at
        // c[5]), the two pinned ones reach one.
        assert!(flatten_and_pin(&mut mesh, &mut ops, above, 0.2));
        assert!(is_planar(&mesh, above), "the face is made planar");
        assert!(is_planar(&mesh, top), "the face the nodes were pinned for stays planar");
        assert!(is_planar(&mesh, [c[2], c[3], c[7], c[6]]), "so does the hex's side y = 2");
        assert!(is_planar(&mesh, [c[0], c[1], c[5], c[4]]), "and its side y = 1");
        assert_eq!([above[2], above[3]].map(|n| mesh.pos(n)), input, "input nodes never move");
        assert!(mesh.pos(c[7]).x < 2.05 && mesh.pos(c[5]).x > 2.0, "both pinned nodes moved along x");
        assert!(above.iter().all(|&n| !mesh.node(n).tag.is_movable()));
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
    }

    #[test]
    fn a_pinned_node_with_no_freedom_left_stays() {
        let (mut mesh, c) = grid_with_a_hex();
        // c[7] is on three planar hex faces (top, x = 2, y = 2): fixed even in its planes.
        for n in [c[4], c[5], c[6], c[7]] {
            mesh.pin_node(n);
        }
        let at7 = HeldPlanes::at(&mesh, c[7], &[]);
        assert_eq!((at7.rank(), at7.faces.len()), (3, 3));
        let at4 = HeldPlanes::at(&mesh, c[4], &[[c[4], c[5], c[7], c[6]]]);
        assert_eq!(at4.rank(), 2, "the top face itself is the one being flattened, not held");
        // The face above the hex's side x = 2, warped by moving its node c[5] (unpinned for
        // that) along x: flattened, the face goes onto a plane through c[7], which stays.
        let above = [c[5], c[7], node_at(&mesh, [2., 2., 3.]), node_at(&mesh, [2., 1., 3.])];
        mesh.unpin_node(c[5]);
        mesh.set_pos(c[5], mesh.pos(c[5]) + DVec3::X * 0.05);
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
        assert!(!is_planar(&mesh, above));
        let at7 = mesh.pos(c[7]);
        let mut ops = TetOps::default();
        assert!(flatten_and_pin(&mut mesh, &mut ops, above, 0.2));
        assert!(is_planar(&mesh, above));
        assert_eq!(mesh.pos(c[7]), at7, "held to three planes, c[7] does not move");
        assert!(validate(&mesh).is_empty(), "{:?}", validate(&mesh));
    }

    #[test]
    fn a_face_too_warped_to_bend_flat_is_refused() {
        let mut mesh = kuhn_grid(3);
        // A saddle: two opposite corners 0.4 up; the nearest plane is 0.2 from every corner.
        let q = warped_quad(&mut mesh, [[1., 1., 1.], [2., 1., 1.], [2., 2., 1.], [1., 2., 1.]], 0.4);
        mesh.set_pos(q[0], mesh.pos(q[0]) + DVec3::Z * 0.4);
        assert!(validate(&mesh).is_empty());
        let mut ops = TetOps::default();
        assert!(!flatten_and_pin(&mut mesh, &mut ops, q, 0.2));
    }
}
