//! The flips of Table 1: swap23, swap32, swap44 and swap22. All four replace the tets around an
//! edge (or on a face) by a triangulation of the same polyhedron; swap32, swap44 and swap22 are
//! the edge-suppress of a shell of three, four, or two (open) tets with a given ring
//! triangulation.

use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::*;
use hmorph_topo::Mesh;

/// The two tets `(ring_i, ring_j, ring_k, b)` and `(ring_i, ring_k, ring_j, a)` that a ring
/// triangle `(i, j, k)` (in ring order) makes with the ends of edge `a-b` (paper 3.7:
/// `n_k n_j n_i a` and `n_i n_j n_k b`).
#[inline]
pub fn ring_triangle_tets(shell: &Shell, tri: [usize; 3]) -> [[NodeId; 4]; 2] {
    let [i, j, k] = tri.map(|x| shell.ring[x]);
    [[i, j, k, shell.b], [i, k, j, shell.a]]
}

/// swap23: the two tets on face `f` of tet `t` become three tets around the edge joining their
/// apexes.
pub fn plan_swap23(mesh: &Mesh, t: TetId, f: u8) -> Result<Plan, Refusal> {
    if !mesh.tet_exists(t) || f > 3 {
        return Err(Refusal::NotApplicable("no such tet face"));
    }
    let r = mesh.tet(t).adj[f as usize];
    let Some(u) = r.tet() else {
        return Err(Refusal::NotApplicable("face has one tet"));
    };
    let [a, b, c] = mesh.tet_face(t, f);
    let d = mesh.tet(t).v[f as usize];
    let e = mesh.tet(u).v[r.face() as usize];
    let mut p = Plan::new(OpKind::Swap23);
    p.remove = vec![t, u];
    // Face (a, b, c) is outward from t, so d is behind it and e in front: the three tets around
    // d-e are positive in this order exactly when d-e crosses the face's interior.
    p.create = vec![[a, b, d, e], [b, c, d, e], [c, a, d, e]];
    p.check(mesh)
}

/// swap32: the three tets around edge `a-b` become two on the triangle of its ring.
pub fn plan_swap32(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Plan, Refusal> {
    let s = closed_shell(mesh, a, b, 3)?;
    shell_plan(mesh, &s, OpKind::Swap32, &[[0, 1, 2]])
}

/// swap44: the four tets around edge `a-b` become four around the ring diagonal
/// `ring[diagonal]-ring[diagonal + 2]` (`diagonal` is 0 or 1). Typical where the ring is coplanar,
/// so that neither swap32 nor swap23 applies.
pub fn plan_swap44(mesh: &Mesh, a: NodeId, b: NodeId, diagonal: usize) -> Result<Plan, Refusal> {
    let s = closed_shell(mesh, a, b, 4)?;
    let tris: [[usize; 3]; 2] = if diagonal == 0 { [[0, 1, 2], [0, 2, 3]] } else { [[1, 2, 3], [1, 3, 0]] };
    shell_plan(mesh, &s, OpKind::Swap44, &tris)
}

/// swap22: the two tets of the open shell of edge `a-b` (ring `r0, r1, r2`, outer faces
/// `a-b-r0` and `a-b-r2` coplanar) become `(r0, r1, r2)` with `a` and with `b`: the edge `a-b`
/// flips to `r0-r2` in the plane of the outer faces. When those faces are the two triangles of a
/// constrained quad, its diagonal flips and the quad stays constrained.
pub fn plan_swap22(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Plan, Refusal> {
    let s = mesh.shell(a, b).ok_or(Refusal::NotApplicable("not a tet edge"))?;
    if s.closed || s.len() != 2 {
        return Err(Refusal::NotApplicable("swap22 needs an open shell of two tets"));
    }
    let (r0, r2) = (s.ring[0], s.ring[2]);
    if orient3d(mesh.pos(a), mesh.pos(b), mesh.pos(r0), mesh.pos(r2)) != 0.0 {
        return Err(Refusal::NotApplicable("the outer faces are not coplanar"));
    }
    let mut p = Plan::new(OpKind::Swap22);
    p.reshapes_open_faces = true;
    p.remove = s.tets.clone();
    p.create = ring_triangle_tets(&s, [0, 1, 2]).to_vec();
    let outer = [[a, b, r0], [a, b, r2]];
    let q0 = mesh.constraint_of_triangle(outer[0]);
    let q1 = mesh.constraint_of_triangle(outer[1]);
    if q0.is_some() || q1.is_some() {
        let q = mesh.quad_with_diagonal(a, b);
        if q.is_none() || q0 != q || q1 != q {
            return Err(Refusal::ConstrainedFace(outer[0]));
        }
        p.flip_diagonal = q;
    }
    p.check(mesh)
}

/// The shell of `a-b`, which must be closed.
pub(crate) fn closed_shell_any(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Shell, Refusal> {
    let s = mesh.shell(a, b).ok_or(Refusal::NotApplicable("not a tet edge"))?;
    if !s.closed {
        return Err(Refusal::NotApplicable("the edge is on the boundary of the tets"));
    }
    Ok(s)
}

/// The shell of `a-b`, which must be closed with `n` tets.
pub(crate) fn closed_shell(mesh: &Mesh, a: NodeId, b: NodeId, n: usize) -> Result<Shell, Refusal> {
    let s = closed_shell_any(mesh, a, b)?;
    if s.len() != n {
        return Err(Refusal::NotApplicable("wrong number of tets around the edge"));
    }
    Ok(s)
}

/// The plan that replaces the shell `s` by the tets of the ring triangles `tris`.
pub(crate) fn shell_plan(mesh: &Mesh, s: &Shell, kind: OpKind, tris: &[[usize; 3]]) -> Result<Plan, Refusal> {
    let mut p = Plan::new(kind);
    p.remove = s.tets.clone();
    p.create.reserve_exact(2 * tris.len());
    for &t in tris {
        p.create.extend(ring_triangle_tets(s, t));
    }
    p.check(mesh)
}
