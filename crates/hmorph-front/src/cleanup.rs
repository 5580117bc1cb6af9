//! Cleanup (step 6c): local improvement of the tets near a front that failed before, and, at the
//! start of a level, of all remaining tets, followed there by smoothing of the tet-only nodes.
//!
//! Only swap23 and edge suppress (which covers swap32 and swap44) are offered, each kept only if
//! it raises the worst scaled Jacobian of the tets it replaces. swap22 is left out on purpose: on
//! a front quad it would flip the diagonal that the hex behind the quad splits its volume on.

use hmorph_tetops::{Plan, TetOps};
use hmorph_topo::mesh::{Epoch, NodeId, TetId};
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::Mesh;

/// Tets below this scaled Jacobian are worked on.
pub const CLEANUP_THRESHOLD: f64 = 0.3;

fn worst(mesh: &Mesh, tets: &[TetId]) -> f64 {
    tets.iter().map(|&t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(f64::INFINITY, f64::min)
}

/// The best improving flip of tet `t`, applied; whether one was.
fn improve_tet(mesh: &mut Mesh, ops: &mut TetOps, t: TetId) -> bool {
    let mut best: Option<(f64, Plan)> = None;
    for p in hmorph_recover::improve::flips_of(mesh, t, false) {
        let q = p.worst_quality(mesh);
        if q > worst(mesh, &p.remove) && best.as_ref().is_none_or(|(b, _)| q > *b) {
            best = Some((q, p));
        }
    }
    best.is_some_and(|(_, p)| ops.apply(mesh, &p).is_ok())
}

/// Improves the tets in `tets` (worst first, ties by id) below [`CLEANUP_THRESHOLD`]; returns the
/// number of flips applied. The mesh stays valid: every flip is a checked plan.
pub fn improve_tets(mesh: &mut Mesh, ops: &mut TetOps, tets: &[TetId]) -> usize {
    improve_listed(mesh, ops, tets, None)
}

/// [`improve_tets`], skipping with `memo` the tets it holds that nothing near has changed for
/// since their failed try, and remembering the tets that fail now.
fn improve_listed(mesh: &mut Mesh, ops: &mut TetOps, tets: &[TetId], mut memo: Option<&mut Unimproved>) -> usize {
    let mut bad: Vec<(f64, TetId)> = tets
        .iter()
        .filter(|&&t| mesh.tet_exists(t))
        .map(|&t| (tet_scaled_jacobian(&mesh.tet_points(t)), t))
        .filter(|&(q, _)| q < CLEANUP_THRESHOLD)
        .collect();
    bad.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut applied = 0;
    for (_, t) in bad {
        if !mesh.tet_exists(t) || tet_scaled_jacobian(&mesh.tet_points(t)) >= CLEANUP_THRESHOLD {
            continue;
        }
        if let Some(m) = memo.as_deref_mut() {
            if m.still(mesh, t) {
                m.skipped += 1;
                continue;
            }
        }
        let improved = improve_tet(mesh, ops, t);
        if improved {
            applied += 1;
        }
        if let Some(m) = memo.as_deref_mut() {
            let e = (!improved).then(|| mesh.epoch());
            m.set(t, e);
        }
    }
    applied
}

/// 6c for a front that failed before: the tets at its nodes and at their edge neighbours.
pub fn improve_near(mesh: &mut Mesh, ops: &mut TetOps, nodes: &[NodeId]) -> usize {
    let mut ring: Vec<NodeId> = nodes.to_vec();
    for &n in nodes {
        ring.extend(mesh.tets_around(n).flat_map(|t| mesh.tet(t).v));
    }
    ring.sort_unstable();
    ring.dedup();
    let mut tets: Vec<TetId> = ring.iter().flat_map(|&n| mesh.tets_around(n)).collect();
    tets.sort_unstable();
    tets.dedup();
    improve_tets(mesh, ops, &tets)
}

/// The tets a start-of-level cleanup tried without finding an improving flip, and when: such a
/// tet is tried again only once something within reach of its flips has changed. Every flip
/// [`improve_tet`] considers (swap23 with a face neighbour, edge suppress of one of its edges)
/// reads only elements having one of the tet's nodes, the positions of their nodes and the
/// constraints on their faces, and every change to those stamps one of these nodes; so skipping
/// a tet with no such stamp since its failed try gives the same mesh as trying it again, at a
/// fraction of the cost (on cube_cyls_fine the levels' cleanups were 40% of the front's time,
/// most of it retrying the same unimprovable tets at each of 44 levels). A memo holds epochs of
/// the mesh it was filled on (`Mesh::epoch`): use it with that mesh only (a clone carries the
/// same stamps; a mesh read back from a snapshot starts its stamps afresh, so start a new memo).
#[derive(Clone, Debug, Default)]
pub struct Unimproved {
    at: Vec<Option<Epoch>>,
    skipped: u64,
}

impl Unimproved {
    /// How many tets the cleanups run with this memo skipped so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    fn still(&self, mesh: &Mesh, t: TetId) -> bool {
        let Some(Some(e)) = self.at.get(t as usize).copied() else { return false };
        mesh.tet(t)
            .v
            .iter()
            .all(|&n| mesh.star(n).iter().all(|&el| mesh.elem_nodes(el).iter().all(|&m| !mesh.changed_since(m, e))))
    }

    fn set(&mut self, t: TetId, e: Option<Epoch>) {
        if self.at.len() <= t as usize {
            self.at.resize(t as usize + 1, None);
        }
        self.at[t as usize] = e;
    }
}

/// 6c at the start of a level: every remaining tet, then one sweep of smoothing of the nodes
/// that only tets use (never a front node: those have a hex or are fixed). Returns (flips, moves).
/// `memo` carries the tets that had no improving flip from one level's cleanup to the next; the
/// result is the same as with an empty one.
pub fn improve_all(mesh: &mut Mesh, ops: &mut TetOps, memo: &mut Unimproved) -> (usize, usize) {
    let tets: Vec<TetId> = mesh.tet_ids().collect();
    let flips = improve_listed(mesh, ops, &tets, Some(memo));
    let moves = hmorph_recover::improve::smooth_interior(mesh, ops, 1);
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
        // After the front, the tets it left include bad ones no flip helps.
        let opts = FrontOptions::default();
        advance(&mut mesh, &mut ops, &opts).unwrap();
        let mut memo = Unimproved::default();
        improve_all(&mut mesh, &mut ops, &mut memo);
        // Disturb the neighbours, not the remembered tets: the node beyond a face of each
        // remembered tet goes to where a swap23 across that face would make a well-shaped tet
        // (a height of 0.8 times the face's mean edge over its centre), where that keeps every
        // element there positive; the memo must see those changes, and skip only what a fresh
        // cleanup would try in vain.
        let remembered: Vec<TetId> =
            (0..memo.at.len() as TetId).filter(|&t| memo.at[t as usize].is_some() && mesh.tet_exists(t)).collect();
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
