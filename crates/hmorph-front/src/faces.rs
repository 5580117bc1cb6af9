//! Side and top faces of the proto-hex (3.8.3, 3.9): the quad's four edges, a diagonal and its two
//! triangles recovered from the tets through `hmorph-recover`, then constrained as a front quad so
//! that later recoveries cannot take them apart.

use crate::store::front_constraint;
use hmorph_recover::recovery::RecoveryStats;
use hmorph_recover::{recover_edge, recover_triangle, RecoveryOptions};
use hmorph_tetops::TetOps;
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::{ConstraintId, NodeId};
use hmorph_topo::{DVec3, Mesh};

/// Recovery inside the front: flips, perturbations, and only then a few Steiner points towards
/// the inside of the proto-hex (3.8.3 prefers perturbation; a point that lands inside the hex is
/// deleted with its tets in 3.10, one beyond it stays an interior node of the tets). No node is
/// moved back across a triangle (`RecoveryOptions::move_back_across`): with it, over 36 tet meshes
/// each, the final share fell on the generated plate by 1.42 points (standard error 0.27) and
/// moved by noise elsewhere (docs/tetmesh.md).
pub fn recovery_options() -> RecoveryOptions {
    RecoveryOptions { max_steiner: MAX_STEINER, move_back_across: false, ..RecoveryOptions::default() }
}

/// Most Steiner points one edge or triangle recovery of the front may add.
pub const MAX_STEINER: u32 = 2;

/// Recovers quad `q` (oriented towards the tets it will face) on `preferred`, or else, if
/// `allow_other`, on the other diagonal, and constrains it. `inward` points into the proto-hex
/// (where Steiner points go). All or nothing: on failure the mesh
/// is as before.
pub fn recover_quad(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    q: [NodeId; 4],
    preferred: Diagonal,
    allow_other: bool,
    inward: DVec3,
    stats: &mut RecoveryStats,
) -> Option<ConstraintId> {
    let choices: &[Diagonal] = if allow_other { &[preferred, preferred.flipped()] } else { &[preferred] };
    for &d in choices {
        let cp = mesh.checkpoint();
        let counters = ops.counters;
        match try_diagonal(mesh, ops, q, d, inward) {
            Some(s) => {
                mesh.commit(cp);
                *stats += s;
                return Some(mesh.add_constraint(front_constraint(q, d)));
            }
            None => {
                mesh.rollback(cp);
                ops.counters = counters;
            }
        }
    }
    None
}

/// Whether the diagonal of quad `q` matters to the volume: unless its four nodes are fixed and
/// exactly coplanar, the two splits of a warped quad (now or after smoothing) enclose different
/// volumes, so the elements on its two sides must split it alike.
pub fn diagonal_matters(mesh: &Mesh, q: [NodeId; 4]) -> bool {
    let fixed = q.iter().all(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Boundary);
    let p = q.map(|n| mesh.pos(n));
    !(fixed && hmorph_topo::geom::orient3d(p[0], p[1], p[2], p[3]) == 0.0)
}

fn try_diagonal(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    q: [NodeId; 4],
    d: Diagonal,
    inward: DVec3,
) -> Option<RecoveryStats> {
    let opts = recovery_options();
    let mut stats = RecoveryStats::default();
    let tris = d.triangles(q);
    // A triangle that already stands for another constrained face would make two faces one.
    if tris.iter().any(|&t| mesh.constraint_of_triangle(t).is_some()) {
        return None;
    }
    let [a, b] = d.ends(q);
    let edges = [(q[0], q[1]), (q[1], q[2]), (q[2], q[3]), (q[3], q[0]), (a, b)];
    for &(u, v) in &edges {
        stats += recover_edge(mesh, ops, u, v, inward, &opts).ok()?;
    }
    for &t in &tris {
        stats += recover_triangle(mesh, ops, t, inward, &opts).ok()?;
    }
    // A later step of this recovery may have undone an earlier one.
    let ok = edges.iter().all(|&(u, v)| mesh.tet_edge_exists(u, v)) && tris.iter().all(|&t| mesh.triangle_exists(t));
    ok.then_some(stats)
}
