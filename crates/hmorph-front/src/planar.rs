//! Planar faces: where a proto-hex's reused faces disagree on its split (`DiagonalMismatch`),
//! the faces on the wrong diagonal are made planar and their nodes pinned.
//!
//! The validator and the independent checker measure a hex on a fixed five-tet split, which
//! gives each of its faces one of the two diagonals (all six from one of the two alternating sets
//! of corners). A face shared with an element that splits it on the other diagonal is measured
//! differently from its two sides, off by the sliver between the two splits (`|orient3d| / 6`),
//! unless its four nodes are coplanar: then both splits cover the same plane region and the
//! volumes add up. So such a face is flattened once (each movable node projected onto one
//! plane), and its nodes are pinned ([`hmorph_topo::NodeTag::Pinned`]) so that nothing moves
//! them afterwards and the face stays planar for good.

use hmorph_tetops::{Hold, TetOps};
use hmorph_topo::mesh::NodeId;
use hmorph_topo::{DVec3, Mesh};

/// Largest move of a node onto the plane, as a share of the face's mean edge: a face warped more
/// than that is not bent flat (its hexes would change shape too much).
pub const MAX_FLATTEN_MOVE: f64 = 0.15;

/// Whether the four nodes of `q` are coplanar ([`hmorph_topo::geom::quad_is_planar`]).
pub fn is_planar(mesh: &Mesh, q: [NodeId; 4]) -> bool {
    hmorph_topo::geom::quad_is_planar(q.map(|n| mesh.pos(n)))
}

fn mean_edge(p: &[DVec3; 4]) -> f64 {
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
/// is: the sliver between its splits is below the tolerance, far under the validator's.
pub fn flatten_and_pin(mesh: &mut Mesh, ops: &mut TetOps, q: [NodeId; 4], hex_floor: f64) -> bool {
    if !is_planar(mesh, q) {
        let p = q.map(|n| mesh.pos(n));
        let Some((origin, normal)) = plane(mesh, q, &p) else { return false };
        let limit = MAX_FLATTEN_MOVE * mean_edge(&p);
        for (i, &n) in q.iter().enumerate() {
            if !mesh.node(n).tag.is_movable() {
                continue;
            }
            let target = p[i] - normal * (p[i] - origin).dot(normal);
            // The face's own hexes hold their floor; the front has no pyramids yet.
            let hold = Hold { whole: true, hex_floor, pyramid_floor: 0.0 };
            if target.distance(p[i]) > limit || !ops.relocate_holding(mesh, n, target, hold) {
                return false;
            }
        }
        if !is_planar(mesh, q) {
            return false;
        }
    }
    for n in q {
        mesh.pin_node(n);
    }
    true
}

/// The plane through the fixed nodes of `q` nearest its mean plane (Newell's normal through the
/// centroid): `None` when it is not defined.
fn plane(mesh: &Mesh, q: [NodeId; 4], p: &[DVec3; 4]) -> Option<(DVec3, DVec3)> {
    let mut newell = DVec3::ZERO;
    for i in 0..4 {
        newell += p[i].cross(p[(i + 1) % 4]);
    }
    let newell = newell.try_normalize()?;
    let fixed: Vec<DVec3> = (0..4).filter(|&i| !mesh.node(q[i]).tag.is_movable()).map(|i| p[i]).collect();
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
    use hmorph_topo::{validate, NodeTag};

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
    fn the_plane_holds_the_fixed_nodes() {
        let mut mesh = kuhn_grid(3);
        let q = warped_quad(&mut mesh, [[0., 1., 1.], [1., 1., 1.], [1., 2., 1.], [0., 2., 1.]], 0.05);
        let fixed = [q[0], q[3]].map(|n| mesh.pos(n));
        let mut ops = TetOps::default();
        assert!(flatten_and_pin(&mut mesh, &mut ops, q, 0.2));
        assert!(is_planar(&mesh, q));
        assert_eq!([q[0], q[3]].map(|n| mesh.pos(n)), fixed, "input nodes never move");
        assert_eq!(mesh.node(q[0]).tag, NodeTag::Boundary);
        assert_eq!(mesh.node(q[1]).tag, NodeTag::Pinned);
        assert!(validate(&mesh).is_empty());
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
