//! Cleanup (step 6c): local improvement of the tets near a front that failed before, and, at the
//! start of a level, of all remaining tets, followed there by smoothing of the tet-only nodes.
//!
//! Only swap23 and edge suppress (which covers swap32 and swap44) are offered, each kept only if
//! it raises the worst scaled Jacobian of the tets it replaces. swap22 is left out on purpose: on
//! a front quad it would flip the diagonal that the hex behind the quad splits its volume on.

use hmorph_tetops::{Plan, TetOps};
use hmorph_topo::mesh::{NodeId, TetId};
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
    let mut bad: Vec<(f64, TetId)> = tets
        .iter()
        .filter(|&&t| mesh.tet_exists(t))
        .map(|&t| (tet_scaled_jacobian(&mesh.tet_points(t)), t))
        .filter(|&(q, _)| q < CLEANUP_THRESHOLD)
        .collect();
    bad.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut applied = 0;
    for (_, t) in bad {
        if mesh.tet_exists(t)
            && tet_scaled_jacobian(&mesh.tet_points(t)) < CLEANUP_THRESHOLD
            && improve_tet(mesh, ops, t)
        {
            applied += 1;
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

/// 6c at the start of a level: every remaining tet, then one sweep of smoothing of the nodes
/// that only tets use (never a front node: those have a hex or are fixed). Returns (flips, moves).
pub fn improve_all(mesh: &mut Mesh, ops: &mut TetOps) -> (usize, usize) {
    let tets: Vec<TetId> = mesh.tet_ids().collect();
    let flips = improve_tets(mesh, ops, &tets);
    let moves = hmorph_recover::improve::smooth_interior(mesh, ops, 1);
    (flips, moves)
}
