//! Folded faces: a new hex face that would lie folded onto a live front over three shared nodes.
//!
//! Two quads that share three nodes and face each other (their normals nearly opposite) enclose
//! a wedge of tets whose thickness is zero along their two shared edges. No pair of pyramids fits
//! there (every apex is flat at the shared corner), so the pyramid stage gives one of the two
//! hexes back to tets; a seam (3.12, case 2) closes the wedge only where the two unshared nodes
//! can be merged, which on cutblock is refused for most such pairs (their unshared nodes are half
//! an edge or more apart). With `FrontOptions::refuse_folds` the front refuses the hex that
//! would make the fold (`FailReason::Fold`): its base stays a front, to be tried again or to take
//! a pyramid (on by default). See docs/front.md, "Folded faces", for what that gains.

use crate::front::FrontId;
use crate::store::Fronts;
use hmorph_topo::mesh::NodeId;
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

    #[test]
    fn a_front_no_longer_live_is_not_folded_onto() {
        let (mesh, mut fronts, g, [a, b, c, _, e]) = square(DVec3::new(0.1, 0.9, 0.05));
        fronts.retire(g);
        assert_eq!(folded_onto(&mesh, &fronts, [c, b, a, e], &[], std::f64::consts::PI / 6.0), None);
    }
}
