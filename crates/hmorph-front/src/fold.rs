//! Folded faces: a new hex face that would lie folded onto a live front over three shared nodes,
//! or, with four fixed nodes, onto an input quad along a shared edge.
//!
//! Two quads that share three nodes and face each other (their normals nearly opposite) enclose
//! a wedge of tets whose thickness is zero along their two shared edges. No pair of pyramids fits
//! there (every apex is flat at the shared corner), so the pyramid stage gives one of the two
//! hexes back to tets; a seam (3.12, case 2) closes the wedge only where the two unshared nodes
//! can be merged, which on cutblock is refused for most such pairs (their unshared nodes are half
//! an edge or more apart). With `FrontOptions::refuse_folds` the front refuses the hex that
//! would make the fold (`FailReason::Fold`): its base stays a front, to be tried again or to take
//! a pyramid (on by default). See docs/front.md, "Folded faces", for what that gains.
//!
//! The same goes for a new face whose four nodes are fixed (input or pinned nodes) and that meets
//! a live input quad across a shared edge at an angle below the seam angle ([`edge_folded_onto`]):
//! no node of either may ever move, so the wedge of tets between them stays as thin as it is, no
//! seam can close it, and the pyramids cannot fit in it. On a plate two quads thick the front
//! builds such hexes out of the surface's own nodes at its rims (docs/front.md).

use crate::front::FrontId;
use crate::store::Fronts;
use hmorph_topo::geom::front_alpha;
use hmorph_topo::mesh::{ConstraintKind, NodeId};
use hmorph_topo::{DVec3, Mesh};

/// The unit normal of quad `q` from its two diagonals (`geom::quad_diagonal_normal`): for a quad
/// with its right-hand normal into the tets, it points into them, as a front's normal does.
fn diagonal_normal(mesh: &Mesh, q: [NodeId; 4]) -> DVec3 {
    hmorph_topo::geom::quad_diagonal_normal(q.map(|n| mesh.pos(n)))
}

/// The first live front that quad `quad` (oriented into the tets it faces) would fold onto: a
/// live front not in `consumed` that shares exactly three of its nodes and whose normal is within
/// `angle` of the opposite of the quad's (the two face each other across a wedge of tets).
pub fn folded_onto(
    mesh: &Mesh,
    fronts: &Fronts,
    quad: [NodeId; 4],
    consumed: &[FrontId],
    angle: f64,
) -> Option<FrontId> {
    let n = diagonal_normal(mesh, quad);
    if n == DVec3::ZERO {
        return None;
    }
    let cos = angle.cos();
    // Every front sharing three nodes with the quad is at its first node or at its second.
    quad[..2].iter().flat_map(|&m| fronts.at_node(m).iter().copied()).find(|&g| {
        !consumed.contains(&g)
            && fronts.get(g).is_some_and(|f| {
                f.is_live()
                    && f.quad.iter().filter(|m| quad.contains(m)).count() == 3
                    && n.dot(diagonal_normal(mesh, f.quad)) < -cos
            })
    })
}

/// The first live input quad not in `consumed` that runs an edge of quad `quad` (oriented into
/// its tets) the other way and meets it at an angle alpha (eq. 1, through the tets) below
/// `angle`, when every node of `quad` is fixed (neither it nor the input quad can move away);
/// `None` when a node of `quad` may move.
pub fn edge_folded_onto(
    mesh: &Mesh,
    fronts: &Fronts,
    quad: [NodeId; 4],
    consumed: &[FrontId],
    angle: f64,
) -> Option<FrontId> {
    if quad.iter().any(|&n| mesh.node(n).tag.is_movable()) {
        return None;
    }
    let n = diagonal_normal(mesh, quad);
    if n == DVec3::ZERO {
        return None;
    }
    (0..4).find_map(|i| {
        let (a, b) = (quad[i], quad[(i + 1) % 4]);
        let e = mesh.pos(b) - mesh.pos(a);
        fronts.at_node(a).iter().copied().find(|&g| {
            !consumed.contains(&g)
                && fronts.get(g).is_some_and(|f| {
                    f.is_live()
                        && f.reversed_edge(a, b).is_some()
                        && mesh.constraint(f.constraint).kind == ConstraintKind::Boundary
                        && {
                            let m = diagonal_normal(mesh, f.quad);
                            m != DVec3::ZERO && front_alpha(n, m, e) < angle
                        }
                })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::front::{Front, FrontStatus};
    use hmorph_topo::NodeTag;

    /// A unit square front in `z = 0` facing `+z`, and a node `e` near its fourth corner.
    fn square(e: DVec3) -> (Mesh, Fronts, FrontId, [NodeId; 5]) {
        let mut mesh = Mesh::default();
        let pts = [DVec3::new(0., 0., 0.), DVec3::new(1., 0., 0.), DVec3::new(1., 1., 0.), DVec3::new(0., 1., 0.), e];
        let ids = pts.map(|p| mesh.add_node(p, NodeTag::Interior));
        let mut fronts = Fronts::default();
        let g = fronts.insert(Front {
            quad: [ids[0], ids[1], ids[2], ids[3]],
            constraint: 0,
            level: 1,
            state: 0,
            status: FrontStatus::Active,
            failures: 0,
            stamp: 0,
            size: 1.0,
        });
        (mesh, fronts, g, ids)
    }

    #[test]
    fn a_quad_facing_a_front_over_three_nodes_folds_onto_it() {
        let (mesh, fronts, g, [a, b, c, _, e]) = square(DVec3::new(0.1, 0.9, 0.05));
        let angle = std::f64::consts::PI / 6.0;
        // Facing it (normal about -z), sharing a, b, c: folded.
        assert_eq!(folded_onto(&mesh, &fronts, [c, b, a, e], &[], angle), Some(g));
        // The same nodes facing the same way: not folded.
        assert_eq!(folded_onto(&mesh, &fronts, [a, b, c, e], &[], angle), None);
        // A front the hex consumes does not count.
        assert_eq!(folded_onto(&mesh, &fronts, [c, b, a, e], &[g], angle), None);
    }

    #[test]
    fn a_quad_more_than_the_angle_off_opposite_or_on_two_nodes_does_not_fold() {
        // The fourth node lifted: the quad's normal is about 40 degrees off -z.
        let (mesh, fronts, _, [a, b, c, _, e]) = square(DVec3::new(0., 1., 1.2));
        let angle = std::f64::consts::PI / 6.0;
        assert_eq!(folded_onto(&mesh, &fronts, [c, b, a, e], &[], angle), None);
        // Within a 45-degree angle it does.
        assert!(folded_onto(&mesh, &fronts, [c, b, a, e], &[], std::f64::consts::PI / 4.0).is_some());
        // Sharing two nodes only (a and b, facing -z): never a fold.
        let (mut mesh, fronts, _, [a, b, _, _, e]) = square(DVec3::new(0.1, 0.9, 0.05));
        let f = mesh.add_node(DVec3::new(0.9, 0.9, 0.05), NodeTag::Interior);
        assert_eq!(folded_onto(&mesh, &fronts, [b, a, e, f], &[], angle), None);
    }

    /// An input quad `A B C D` in `z = 0` facing `+z` (its front constrained as `kind`) and the
    /// quad `B A c d` hinged on its edge `A-B`, leaning over it at `deg` degrees, with its own
    /// nodes `c`, `d` tagged `tag` (facing the wedge between the two, as a hex face there would).
    fn hinged(deg: f64, tag: NodeTag, kind: ConstraintKind) -> (Mesh, Fronts, FrontId, [NodeId; 4]) {
        let mut mesh = Mesh::default();
        let pts = [DVec3::new(0., 0., 0.), DVec3::new(1., 0., 0.), DVec3::new(1., 1., 0.), DVec3::new(0., 1., 0.)];
        let ids = pts.map(|p| mesh.add_node(p, NodeTag::Boundary));
        let constraint = mesh.add_constraint(hmorph_topo::mesh::ConstrainedFace {
            face: hmorph_topo::Face::Quad(ids),
            diagonal: hmorph_topo::geom::Diagonal::D02,
            kind,
        });
        let mut fronts = Fronts::default();
        let g = fronts.insert(Front {
            quad: ids,
            constraint,
            level: 0,
            state: 0,
            status: FrontStatus::Active,
            failures: 0,
            stamp: 0,
            size: 1.0,
        });
        let t = deg.to_radians();
        let up = DVec3::new(0.0, t.cos(), t.sin());
        let c = mesh.add_node(pts[0] + up, tag);
        let d = mesh.add_node(pts[1] + up, tag);
        (mesh, fronts, g, [ids[1], ids[0], c, d])
    }

    #[test]
    fn a_fixed_quad_hinged_on_an_input_quad_at_a_small_angle_folds_onto_it() {
        let angle = std::f64::consts::PI / 6.0;
        let (mesh, fronts, g, q) = hinged(20.0, NodeTag::Boundary, ConstraintKind::Boundary);
        assert_eq!(edge_folded_onto(&mesh, &fronts, q, &[], angle), Some(g));
        assert_eq!(edge_folded_onto(&mesh, &fronts, q, &[g], angle), None, "consumed");
        // Steeper than the angle: not folded.
        let (mesh, fronts, _, q) = hinged(60.0, NodeTag::Boundary, ConstraintKind::Boundary);
        assert_eq!(edge_folded_onto(&mesh, &fronts, q, &[], angle), None);
        // A node that may move, or a front that is not an input quad: a seam or the smoothing can
        // still open the wedge.
        let (mesh, fronts, _, q) = hinged(20.0, NodeTag::Interior, ConstraintKind::Boundary);
        assert_eq!(edge_folded_onto(&mesh, &fronts, q, &[], angle), None);
        let (mesh, fronts, _, q) = hinged(20.0, NodeTag::Boundary, ConstraintKind::Front);
        assert_eq!(edge_folded_onto(&mesh, &fronts, q, &[], angle), None);
    }

    #[test]
    fn a_front_no_longer_live_is_not_folded_onto() {
        let (mesh, mut fronts, g, [a, b, c, _, e]) = square(DVec3::new(0.1, 0.9, 0.05));
        fronts.retire(g);
        assert_eq!(folded_onto(&mesh, &fronts, [c, b, a, e], &[], std::f64::consts::PI / 6.0), None);
    }
}
