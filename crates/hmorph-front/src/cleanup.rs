//! Cleanup (step 6c): local improvement of the tets near a front that failed before, and, at the
//! start of a level, of all remaining tets, followed there by smoothing of the tet-only nodes.
//!
//! Only swap23 and edge suppress (which covers swap32 and swap44) are offered, each kept only if
//! it raises the worst scaled Jacobian of the tets it replaces. swap22 is left out on purpose: on
//! a front quad it would flip the diagonal that the hex behind the quad splits its volume on.

use hmorph_recover::improve::improve_listed;
pub use hmorph_recover::Unimproved;
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::{NodeId, TetId};
use hmorph_topo::Mesh;

/// Tets below this scaled Jacobian are worked on.
pub const CLEANUP_THRESHOLD: f64 = 0.3;

/// Improves the tets in `tets` (worst first, ties by id) below [`CLEANUP_THRESHOLD`]; returns the
/// number of flips applied. The mesh stays valid: every flip is a checked plan.
pub fn improve_tets(mesh: &mut Mesh, ops: &mut TetOps, tets: &[TetId]) -> usize {
    improve_listed(mesh, ops, tets, CLEANUP_THRESHOLD, false, None)
}

/// 6c for a front that failed before: the tets at its nodes and at their edge neighbours.
/// `memo` is the one the level cleanups use ([`improve_all`]): a tet no flip improved is skipped
/// until something near it changes, with the same result as without it.
pub fn improve_near(mesh: &mut Mesh, ops: &mut TetOps, nodes: &[NodeId], memo: &mut Unimproved) -> usize {
    let tets = mesh.tets_near(nodes);
    improve_listed(mesh, ops, &tets, CLEANUP_THRESHOLD, false, Some(memo))
}

/// 6c at the start of a level: every remaining tet, then one sweep of smoothing of the nodes
/// that only tets use (never a front node: those have a hex or are fixed). Returns (flips, moves).
/// `memo` carries the tets that had no improving flip and the nodes that did not move from one
/// level's cleanup to the next (see [`Unimproved`]): on cube_cyls_fine the levels' cleanups were
/// 40% of the front's time, most of it retrying the same unimprovable tets at each of 44 levels.
/// The result is the same as with an empty memo.
pub fn improve_all(mesh: &mut Mesh, ops: &mut TetOps, memo: &mut Unimproved) -> (usize, usize) {
    let tets: Vec<TetId> = mesh.tet_ids().collect();
    let flips = improve_listed(mesh, ops, &tets, CLEANUP_THRESHOLD, false, Some(&mut *memo));
    let moves = hmorph_recover::improve::smooth_interior_with(mesh, ops, 1, memo);
    (flips, moves)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{advance, FrontOptions};
    use hmorph_topo::surface::{generate, prepare_surface, CheckOptions};

    /// The memo only saves time: a cleanup that skips the tets it remembers gives exactly the
    /// mesh a cleanup with an empty memo gives, after the tets were disturbed in between.
    #[test]
    fn a_remembered_cleanup_gives_the_same_mesh_as_a_fresh_one() {
        let p = prepare_surface(generate::blocky(), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        // After the front, the tets it left include bad ones no flip helps. (Without the second
        // proto-hex on the picked front, which leaves blocky too few tets to test with.)
        let opts = FrontOptions { own_base_on_failure: false, ..FrontOptions::default() };
        advance(&mut mesh, &mut ops, &opts).unwrap();
        let mut memo = Unimproved::default();
        improve_all(&mut mesh, &mut ops, &mut memo);
        // Disturb the neighbours, not the remembered tets: the node beyond a face of each
        // remembered tet goes to where a swap23 across that face would make a well-shaped tet
        // (a height of 0.8 times the face's mean edge over its centre), where that keeps every
        // element there positive; the memo must see those changes, and skip only what a fresh
        // cleanup would try in vain.
        let remembered: Vec<TetId> = memo.tets().filter(|&t| mesh.tet_exists(t)).collect();
        assert!(remembered.len() > 10, "too few remembered tets to test with");
        let tet_only = |mesh: &Mesh, n: NodeId| {
            mesh.node(n).tag == hmorph_topo::NodeTag::Interior && mesh.star(n).iter().all(|e| e.as_tet().is_some())
        };
        for &t in &remembered {
            if !mesh.tet_exists(t) {
                continue;
            }
            for f in 0..4u8 {
                let Some(u) = mesh.tet(t).adj[f as usize].tet() else { continue };
                let face = mesh.tet_face(t, f);
                let Some(&x) = mesh.tet(u).v.iter().find(|n| !face.contains(n)) else { continue };
                if !tet_only(&mesh, x) {
                    continue;
                }
                let p = face.map(|n| mesh.pos(n));
                let c = (p[0] + p[1] + p[2]) / 3.0;
                let edge = (p[0].distance(p[1]) + p[1].distance(p[2]) + p[2].distance(p[0])) / 3.0;
                // The face's right-hand normal points out of t, towards x.
                let q = c + (p[1] - p[0]).cross(p[2] - p[0]).normalize() * 0.8 * edge;
                if hmorph_tetops::star_positive_at(&mesh, x, q, &[]) {
                    mesh.set_pos(x, q);
                }
            }
        }
        let mut fresh_mesh = mesh.clone();
        let mut fresh_ops = ops.clone();
        let fresh = improve_all(&mut fresh_mesh, &mut fresh_ops, &mut Unimproved::default());
        let remembered = improve_all(&mut mesh, &mut ops, &mut memo);
        assert!(memo.skipped() > 0, "nothing was skipped, so this compares nothing");
        assert_eq!(remembered, fresh);
        assert!(mesh == fresh_mesh, "skipping remembered tets changed the mesh");
    }
}
