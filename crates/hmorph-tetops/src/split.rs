//! Node-adding transformations of Table 1: face split (2 -> 6), edge split (N -> 2N) and the tet
//! split (1 -> 4). Each new tet is an old one with one node replaced by the new node, which keeps
//! the old order, so it is positive exactly when the new node is strictly inside the split face,
//! edge or tet; the exact check confirms it.
//!
//! A node is never added on the boundary of the tets: a face with one tet, or an edge whose
//! shell is open, is refused.

use crate::outcome::{OpKind, Refusal};
use crate::plan::{Plan, NEW_NODE};
use glam::DVec3;
use hmorph_topo::mesh::*;
use hmorph_topo::Mesh;

/// face_split: a new node at `p` on face `f` of tet `t`; the two tets on the face become six.
pub fn plan_face_split(mesh: &Mesh, t: TetId, f: u8, p: DVec3) -> Result<Plan, Refusal> {
    if !mesh.tet_exists(t) || f > 3 {
        return Err(Refusal::NotApplicable("no such tet face"));
    }
    let r = mesh.tet(t).adj[f as usize];
    let Some(u) = r.tet() else {
        return Err(Refusal::NotApplicable("the face is on the boundary of the tets"));
    };
    let face = mesh.tet_face(t, f);
    let mut plan = Plan::new(OpKind::FaceSplit);
    plan.remove = vec![t, u];
    plan.new_node = Some(p);
    for tet in [t, u] {
        let v = mesh.tet(tet).v;
        for n in face {
            plan.create.push(v.map(|x| if x == n { NEW_NODE } else { x }));
        }
    }
    plan.check(mesh)
}

/// edge_split: a new node at `a + s (b - a)`, `0 < s < 1`, on edge `a-b`; its N tets become 2N.
pub fn plan_edge_split(mesh: &Mesh, a: NodeId, b: NodeId, s: f64) -> Result<Plan, Refusal> {
    if !(s > 0.0 && s < 1.0) {
        return Err(Refusal::NotApplicable("the split parameter must be strictly between 0 and 1"));
    }
    let shell = mesh.shell(a, b).ok_or(Refusal::NotApplicable("not a tet edge"))?;
    if !shell.closed {
        return Err(Refusal::NotApplicable("the edge is on the boundary of the tets"));
    }
    let mut plan = Plan::new(OpKind::EdgeSplit);
    plan.new_node = Some(mesh.pos(a).lerp(mesh.pos(b), s));
    plan.remove = shell.tets.clone();
    for &t in &shell.tets {
        let v = mesh.tet(t).v;
        for n in [a, b] {
            plan.create.push(v.map(|x| if x == n { NEW_NODE } else { x }));
        }
    }
    plan.check(mesh)
}

/// Tet split: a new node at `p` inside tet `t`; the tet becomes four.
pub fn plan_tet_split(mesh: &Mesh, t: TetId, p: DVec3) -> Result<Plan, Refusal> {
    if !mesh.tet_exists(t) {
        return Err(Refusal::NotApplicable("no such tet"));
    }
    let v = mesh.tet(t).v;
    let mut plan = Plan::new(OpKind::TetSplit);
    plan.remove = vec![t];
    plan.new_node = Some(p);
    for n in v {
        plan.create.push(v.map(|x| if x == n { NEW_NODE } else { x }));
    }
    plan.check(mesh)
}
