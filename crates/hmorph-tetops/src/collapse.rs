//! edge_collapse (Table 1): the N tets of the shell of `a-b` are removed and `a`, `b` merge into
//! one node `c`, placed so that no tet inverts.
//!
//! Which node stays: a fixed node (input or pinned) never moves, so if one end is fixed the other merges
//! into it where it is; if both are fixed the collapse is refused. Between two interior nodes the
//! position is the best (worst-tet quality) of the midpoint, `a` and `b` that keeps every element
//! positive.

use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use crate::relocate::star_positive_at;
use glam::DVec3;
use hmorph_topo::mesh::*;
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::Mesh;
use rustc_hash::FxHashSet;

fn neighbours(mesh: &Mesh, n: NodeId) -> FxHashSet<NodeId> {
    mesh.tets_around(n).flat_map(|t| mesh.tet(t).v).filter(|&x| x != n).collect()
}

/// Plans the collapse of edge `a-b`.
pub fn plan_edge_collapse(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Plan, Refusal> {
    let fixed = |n: NodeId| !mesh.node(n).tag.is_movable();
    let (keep, gone) = match (fixed(a), fixed(b)) {
        (true, true) => return Err(Refusal::FixedNode(b)),
        (false, true) => (b, a),
        _ => (a, b),
    };
    let shell = mesh.shell(a, b).ok_or(Refusal::NotApplicable("not a tet edge"))?;
    if !shell.closed {
        return Err(Refusal::NotApplicable("the edge is on the boundary of the tets"));
    }
    if mesh.star(gone).iter().any(|e| e.kind() != ElemKind::Tet) {
        return Err(Refusal::NotApplicable("a hex or pyramid uses the node that would go"));
    }
    // Link condition, vertices: the nodes next to both ends are exactly the ring.
    let na = neighbours(mesh, keep);
    let nb = neighbours(mesh, gone);
    let common = na.intersection(&nb).filter(|&&x| x != keep && x != gone).count();
    if common != shell.ring.len() {
        return Err(Refusal::LinkCondition(edge_key(a, b)));
    }
    // Link condition, edges: where both (gone, x, y) and its twin (keep, x, y) exist, the tet
    // (keep, gone, x, y) must be in the shell; otherwise the collapse would glue two faces.
    for t in mesh.tets_around(gone) {
        if shell.tets.contains(&t) {
            continue;
        }
        let v = mesh.tet(t).v;
        for f in TET_FACES {
            let tri = f.map(|i| v[i]);
            if !tri.contains(&gone) || tri.contains(&keep) {
                continue;
            }
            let twin = tri.map(|x| if x == gone { keep } else { x });
            let spanned = shell.tets.iter().any(|&s| tri.iter().all(|x| mesh.tet(s).v.contains(x)));
            if !spanned && mesh.triangle_exists(twin) {
                return Err(Refusal::LinkCondition(edge_key(a, b)));
            }
        }
    }
    let removed: Vec<TetId> = mesh.tets_around(gone).collect();
    let created: Vec<[NodeId; 4]> = removed
        .iter()
        .filter(|t| !shell.tets.contains(t))
        .map(|&t| mesh.tet(t).v.map(|x| if x == gone { keep } else { x }))
        .collect();
    let candidates: Vec<DVec3> = if fixed(keep) {
        vec![mesh.pos(keep)]
    } else {
        vec![mesh.pos(keep).lerp(mesh.pos(gone), 0.5), mesh.pos(keep), mesh.pos(gone)]
    };
    let mut best: Option<(f64, Plan)> = None;
    for c in candidates {
        let mut plan = Plan::new(OpKind::EdgeCollapse);
        plan.remove = removed.clone();
        plan.create = created.clone();
        plan.remove_node = Some(gone);
        if c != mesh.pos(keep) {
            plan.moves.push((keep, c));
        }
        // The tets at `keep` that stay must stay positive too (hexes and pyramids included).
        if !star_positive_at(mesh, keep, c, &shell.tets) {
            continue;
        }
        let Ok(plan) = plan.check(mesh) else { continue };
        let stay = mesh.tets_around(keep).filter(|t| !shell.tets.contains(t));
        let q = stay
            .map(|t| plan.points(mesh, mesh.tet(t).v))
            .chain(plan.create.iter().map(|&t| plan.points(mesh, t)))
            .map(|p| tet_scaled_jacobian(&p))
            .fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|(bq, _)| q > *bq) {
            best = Some((q, plan));
        }
    }
    match best {
        Some((_, plan)) => Ok(plan),
        None => {
            // Report the reason the first candidate fails, for the caller's counters.
            let mut plan = Plan::new(OpKind::EdgeCollapse);
            plan.remove = removed;
            plan.create = created;
            plan.remove_node = Some(gone);
            plan.check(mesh).and(Err(Refusal::InvertedElement(keep)))
        }
    }
}
