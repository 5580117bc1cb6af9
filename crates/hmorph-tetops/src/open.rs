//! Opening a node's link for a move: the flips that take the tets which would fold with the
//! node at a new position out of its star, so a relocation (or an edge collapse) can go all the
//! way. Used by the front's seams and merges, its 1.5 h relocation of 3.8.1 and its local
//! smoothing (3.11), where it is the tets round a node, not the hexes, that stop a move.

use crate::{plan_edge_suppress, plan_swap23, TetOps};
use glam::DVec3;
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::{NodeId, TetId};
use hmorph_topo::Mesh;

/// Most flips [`open_link`] makes for one call.
pub const MAX_OPENING_FLIPS: usize = 12;

/// Opens the link of nodes about to move (or be merged) to `p`: while a tet at one of `nodes`
/// (outside `region`, and with no second node of `nodes`: those go in the merge) would invert
/// with that node at `p`, the tet's face opposite the node is flipped away, by swap23 with the
/// tet beyond or by edge suppression of one of the face's edges, so the node's link holds the
/// tet beyond instead (a relocation or the collapse of Table 1 needs `p` inside the link). Every
/// flip keeps the mesh valid: flips refuse constrained faces and edges and inverted tets, and
/// none may remove a tet of `region`. At most [`MAX_OPENING_FLIPS`] flips; returns whether no
/// tet would invert any more (else the caller rolls back, or keeps the valid flipped mesh).
pub fn open_link(mesh: &mut Mesh, ops: &mut TetOps, nodes: &[NodeId], p: DVec3, region: &[TetId]) -> bool {
    let mut flips = 0;
    loop {
        let inverted = nodes.iter().find_map(|&n| {
            mesh.tets_around(n).find_map(|t| {
                let v = mesh.tet(t).v;
                if region.contains(&t) || v.iter().filter(|m| nodes.contains(m)).count() > 1 {
                    return None;
                }
                let q = v.map(|m| if m == n { p } else { mesh.pos(m) });
                (orient3d(q[0], q[1], q[2], q[3]) <= 0.0)
                    .then(|| (t, v.iter().position(|&m| m == n).unwrap_or(0) as u8))
            })
        });
        let Some((t, fi)) = inverted else { return true };
        if flips == MAX_OPENING_FLIPS {
            return false;
        }
        flips += 1;
        let face = mesh.tet_face(t, fi);
        // Tried in order, each planned only if the one before is refused.
        let flipped = std::iter::once(())
            .map(|_| plan_swap23(mesh, t, fi))
            .chain((0..3).map(|k| plan_edge_suppress(mesh, face[k], face[(k + 1) % 3])))
            .flatten()
            .find(|plan| !plan.remove.iter().any(|r| region.contains(r)));
        match flipped {
            Some(plan) if ops.apply(mesh, &plan).is_ok() => {}
            _ => return false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::{validate, NodeTag};

    /// Moving an interior node past the far face of one of its tets folds that tet; `open_link`
    /// must flip until no tet at the node folds at the new position, and keep the mesh valid
    /// whether it succeeds or not. Here (15 % past the face, on a jittered 6x6x6 grid) it
    /// succeeds for 55 of 234 moves: a move that far folds the neighbours across the face's
    /// edges as well, and a flip is refused wherever it would invert a tet.
    #[test]
    fn opening_a_link_unfolds_every_tet_at_the_new_position() {
        let mut mesh = Mesh::new();
        let mut nodes = Vec::new();
        for i in 0..6u32 {
            for j in 0..6u32 {
                for k in 0..6u32 {
                    // A fixed jitter (no two nodes on a common sphere or plane by accident).
                    let h = |x: u32| ((x.wrapping_mul(2_654_435_761) >> 8) % 1000) as f64 / 1000.0 - 0.5;
                    let s = i * 36 + j * 6 + k;
                    let p = DVec3::new(i as f64, j as f64, k as f64)
                        + 0.3 * DVec3::new(h(3 * s), h(3 * s + 1), h(3 * s + 2));
                    nodes.push(mesh.add_node(p, NodeTag::Interior));
                }
            }
        }
        crate::delaunay_of_nodes(&mut mesh, &nodes, 0.5).unwrap();
        let inner: Vec<NodeId> = nodes
            .iter()
            .copied()
            .filter(|&n| mesh.pos(n).cmpge(DVec3::splat(1.5)).all() && mesh.pos(n).cmple(DVec3::splat(3.5)).all())
            .collect();
        let (mut tried, mut opened) = (0, 0);
        for n in inner {
            for t in mesh.tets_around(n).collect::<Vec<_>>() {
                let k = mesh.tet(t).v.iter().position(|&m| m == n).unwrap();
                let c = mesh.tet_face(t, k as u8).iter().map(|&m| mesh.pos(m)).sum::<DVec3>() / 3.0;
                let target = mesh.pos(n) + (c - mesh.pos(n)) * 1.15;
                let mut m = mesh.clone();
                let mut ops = TetOps::default();
                tried += 1;
                let ok = open_link(&mut m, &mut ops, &[n], target, &[]);
                assert!(validate(&m).is_empty(), "opening the link of {n} left an invalid mesh");
                if ok {
                    opened += 1;
                    for u in m.tets_around(n) {
                        let q = m.tet(u).v.map(|x| if x == n { target } else { m.pos(x) });
                        assert!(orient3d(q[0], q[1], q[2], q[3]) > 0.0, "tet {u} still folds at the new position");
                    }
                    assert!(ops.counters.swap23 + ops.counters.edge_suppress > 0, "opened without a flip");
                }
            }
        }
        assert!(tried > 100, "too few moves to test with: {tried}");
        assert!(opened * 6 > tried, "opened only {opened} of {tried}");
    }
}
