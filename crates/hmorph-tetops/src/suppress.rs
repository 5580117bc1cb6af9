//! edge_suppress (paper 3.7): remove edge `a-b` by triangulating the ring polygon
//! `P = {n_1, ..., n_N}` of its shell and forming `n_k n_j n_i a` and `n_i n_j n_k b` for each
//! triangle. Of the Catalan-many triangulations, the one that maximises the worst resulting tet
//! quality is found by dynamic programming over the ring (Klincsek 1980; Shewchuk's edge removal):
//! the best triangulation of the sub-polygon `i..j` is the best over the apex `k` of the worst of
//! its two sub-polygons and the triangle `(i, k, j)`.

use crate::flips::{closed_shell_any, ring_triangle_tets, shell_plan};
use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use hmorph_topo::geom::is_positive;
use hmorph_topo::mesh::*;
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::Mesh;

/// Largest shell edge_suppress takes on (the DP is cubic in it).
pub const MAX_RING: usize = 32;

/// Quality of the two tets a ring triangle makes: the worse Verdict scaled Jacobian, or
/// `-inf` if either is not positive by the exact predicate.
pub fn ring_triangle_quality(mesh: &Mesh, shell: &Shell, tri: [usize; 3]) -> f64 {
    ring_triangle_quality_above(mesh, shell, tri, f64::NEG_INFINITY)
}

/// [`ring_triangle_quality`], but `-inf` as well when the quality is at most `bar`: the exact
/// predicate (the costly part) then runs only for triangles that can matter.
fn ring_triangle_quality_above(mesh: &Mesh, shell: &Shell, tri: [usize; 3], bar: f64) -> f64 {
    let tets = ring_triangle_tets(shell, tri).map(|t| t.map(|n| mesh.pos(n)));
    // The second tet's quality only where the first's clears the bar (most do not).
    let q0 = tet_scaled_jacobian(&tets[0]);
    if q0 <= bar {
        return f64::NEG_INFINITY;
    }
    let q = q0.min(tet_scaled_jacobian(&tets[1]));
    if q <= bar || tets.iter().any(|p| !is_positive(p[0], p[1], p[2], p[3])) {
        return f64::NEG_INFINITY;
    }
    q
}

/// The triangulation of the shell's ring that maximises the worst tet quality, as ring-index
/// triangles in ring order, with that worst quality (`-inf` if every triangulation inverts a tet).
pub fn best_ring_triangulation(mesh: &Mesh, shell: &Shell) -> (Vec<[usize; 3]>, f64) {
    best_ring_triangulation_with(mesh, shell, &[])
}

/// Whether the chords `(i, j)` and `(r, s)` of a convex polygon cross (their ends interleave).
fn chords_cross(i: usize, j: usize, r: usize, s: usize) -> bool {
    let (i, j) = (i.min(j), i.max(j));
    let (r, s) = (r.min(s), r.max(s));
    (i < r && r < j && j < s) || (r < i && i < s && s < j)
}

/// As [`best_ring_triangulation`], among the triangulations that contain every ring chord in
/// `required` (ring indices): no triangle may cross one. This is how recovery asks edge suppress
/// for an edge or face that must appear.
pub fn best_ring_triangulation_with(mesh: &Mesh, shell: &Shell, required: &[(usize, usize)]) -> (Vec<[usize; 3]>, f64) {
    best_ring_triangulation_above(mesh, shell, required, f64::NEG_INFINITY)
}

/// [`best_ring_triangulation_with`] where only a worst quality above `bar` matters: the same
/// triangulation and quality when that is above `bar`, otherwise `-inf`. A triangle at or below
/// the bar cannot be in a triangulation above it, so its tets need no exact test.
fn best_ring_triangulation_above(
    mesh: &Mesh,
    shell: &Shell,
    required: &[(usize, usize)],
    bar: f64,
) -> (Vec<[usize; 3]>, f64) {
    let n = shell.ring.len();
    if n < 3 {
        return (Vec::new(), f64::NEG_INFINITY);
    }
    // table[i * n + j]: the worst quality of the best triangulation of ring i..=j and its apex
    // k (one table, not two: this runs for every edge a recovery or quality pass tries).
    let mut table = vec![(f64::INFINITY, 0u32); n * n];
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            let mut b = f64::NEG_INFINITY;
            let mut arg = i + 1;
            for k in i + 1..j {
                let crosses = required
                    .iter()
                    .any(|&(r, t)| chords_cross(i, k, r, t) || chords_cross(k, j, r, t) || chords_cross(i, j, r, t));
                if crosses {
                    continue;
                }
                let sub = table[i * n + k].0.min(table[k * n + j].0);
                if sub <= b {
                    // Not better than the apex found already, whatever this triangle is.
                    continue;
                }
                let q = sub.min(ring_triangle_quality_above(mesh, shell, [i, k, j], bar.max(b)));
                if q > b {
                    b = q;
                    arg = k;
                }
            }
            table[i * n + j] = (b, arg as u32);
        }
    }
    let mut tris = Vec::with_capacity(n - 2);
    trace_triangles(&table, n, 0, n - 1, &mut tris);
    (tris, table[n - 1].0)
}

/// The triangles of the best triangulation of ring `i..=j` from the apex table, in the order
/// of a depth-first walk (outer triangle first, then the left and the right sub-polygon's).
/// Recursive, so the walk needs no stack of its own; its depth is at most the ring's length.
fn trace_triangles(table: &[(f64, u32)], n: usize, i: usize, j: usize, tris: &mut Vec<[usize; 3]>) {
    if j < i + 2 {
        return;
    }
    let k = table[i * n + j].1 as usize;
    tris.push([i, k, j]);
    trace_triangles(table, n, k, j, tris);
    trace_triangles(table, n, i, k, tris);
}

/// edge_suppress of edge `a-b` with the best ring triangulation. Refused when the shell is open
/// or larger than [`MAX_RING`], when every triangulation inverts a tet, or when a constrained
/// face or edge (`a-b` itself, or a face of the shell) would be lost.
pub fn plan_edge_suppress(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Plan, Refusal> {
    plan_edge_suppress_requiring(mesh, a, b, &[])
}

/// [`plan_edge_suppress`] only where it raises the worst scaled Jacobian of the shell's tets:
/// the same plan when it does, a refusal otherwise, found with far fewer exact tests (a quality
/// pass asks this of every edge of every bad tet, and most answers are no).
pub fn plan_edge_suppress_improving(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Plan, Refusal> {
    plan_edge_suppress_improving_above(mesh, a, b, f64::NEG_INFINITY)
}

/// [`plan_edge_suppress_improving`] where only a plan whose ring triangulation's worst scaled
/// Jacobian is above `bar` too is wanted: the same plan when it is, a refusal otherwise. A caller
/// choosing the best of several flips passes the best it has, so the search skips the
/// triangulations that could not win.
pub fn plan_edge_suppress_improving_above(mesh: &Mesh, a: NodeId, b: NodeId, bar: f64) -> Result<Plan, Refusal> {
    let s = suppressible_shell(mesh, a, b)?;
    let now = s.tets.iter().map(|&t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(f64::INFINITY, f64::min);
    let (tris, worst) = best_ring_triangulation_above(mesh, &s, &[], now.max(bar));
    if worst == f64::NEG_INFINITY {
        return Err(Refusal::NotApplicable("no ring triangulation raises the shell's worst quality"));
    }
    shell_plan(mesh, &s, OpKind::EdgeSuppress, &tris)
}

/// The closed shell of `a-b`, if edge suppress takes it on (at most [`MAX_RING`] tets).
fn suppressible_shell(mesh: &Mesh, a: NodeId, b: NodeId) -> Result<Shell, Refusal> {
    let s = closed_shell_any(mesh, a, b)?;
    if s.len() > MAX_RING {
        return Err(Refusal::NotApplicable("shell too large to suppress"));
    }
    Ok(s)
}

/// edge_suppress of `a-b` whose ring triangulation must contain the edges `required` (pairs of
/// ring nodes): the best such triangulation, or a refusal if the shell's ring lacks one of their
/// nodes or no such triangulation keeps every tet positive.
pub fn plan_edge_suppress_requiring(
    mesh: &Mesh,
    a: NodeId,
    b: NodeId,
    required: &[(NodeId, NodeId)],
) -> Result<Plan, Refusal> {
    let s = suppressible_shell(mesh, a, b)?;
    // Ring indices of the required chords: recovery asks for one or two.
    let mut chords: smallvec::SmallVec<[(usize, usize); 4]> = smallvec::SmallVec::with_capacity(required.len());
    for &(u, v) in required {
        let (Some(i), Some(j)) = (s.ring.iter().position(|&x| x == u), s.ring.iter().position(|&x| x == v)) else {
            return Err(Refusal::NotApplicable("a required edge's node is not on the ring"));
        };
        chords.push((i, j));
    }
    let (tris, worst) = best_ring_triangulation_with(mesh, &s, &chords);
    if worst == f64::NEG_INFINITY {
        let t = ring_triangle_tets(&s, [0, 1, 2])[0];
        return Err(Refusal::Inverted(t));
    }
    shell_plan(mesh, &s, OpKind::EdgeSuppress, &tris)
}

/// Makes `u-v` an edge while keeping edge `a-b`, where `u` and `v` are both on the ring of the
/// shell of `a-b`: the tets of one arc of the shell from `u` to `v` are replaced by the tet
/// `(a, b, u, v)` and the best triangulation of the arc's polygon joined to `a` and to `b`
/// (the arc whose tets keep every new tet positive; the one of the better worst quality if both
/// do). This is the flip that swaps a nearly planar quad's diagonal on one side of it, where the
/// full suppress of `a-b` cannot, because the other side of the shell is in the way.
pub fn plan_shell_chord(mesh: &Mesh, a: NodeId, b: NodeId, u: NodeId, v: NodeId) -> Result<Plan, Refusal> {
    let s = closed_shell_any(mesh, a, b)?;
    let n = s.ring.len();
    let (Some(i), Some(j)) = (s.ring.iter().position(|&x| x == u), s.ring.iter().position(|&x| x == v)) else {
        return Err(Refusal::NotApplicable("a chord node is not on the ring"));
    };
    let mut best: Option<(f64, Plan)> = None;
    let mut last_err = Refusal::NotApplicable("no arc keeps the tets positive");
    for (from, to) in [(i, j), (j, i)] {
        // The arc from `from` to `to` in ring order: its nodes and its tets.
        let len = (to + n - from) % n;
        if len < 2 {
            continue;
        }
        let ring: Vec<NodeId> = (0..=len).map(|k| s.ring[(from + k) % n]).collect();
        let tets: Vec<TetId> = (0..len).map(|k| s.tets[(from + k) % n]).collect();
        let arc = Shell { a, b, tets, ring, closed: true };
        let (tris, worst) = best_ring_triangulation(mesh, &arc);
        if worst == f64::NEG_INFINITY {
            continue;
        }
        let mut plan = Plan::new(OpKind::EdgeSuppress);
        plan.create.reserve_exact(1 + 2 * tris.len());
        plan.create.push([a, b, arc.ring[0], arc.ring[len]]);
        for t in tris {
            plan.create.extend(ring_triangle_tets(&arc, t));
        }
        plan.remove = arc.tets;
        match plan.check(mesh) {
            Ok(p) => {
                let q = p.worst_quality(mesh);
                if best.as_ref().is_none_or(|(bq, _)| q > *bq) {
                    best = Some((q, p));
                }
            }
            Err(e) => last_err = e,
        }
    }
    best.map(|(_, p)| p).ok_or(last_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::build::kuhn_grid;

    /// A 4x4x4 Kuhn grid whose interior nodes are moved by 0.3 times `jitter` of their id (so the
    /// shells differ in quality, deterministically), and its edges, each once.
    fn jittered_grid(jitter: impl Fn(f64) -> hmorph_topo::DVec3) -> (Mesh, Vec<(NodeId, NodeId)>) {
        let mut mesh = kuhn_grid(4);
        for n in mesh.node_ids().collect::<Vec<_>>() {
            if mesh.node(n).tag == NodeTag::Interior {
                let p = mesh.pos(n);
                mesh.set_pos(n, p + jitter(n as f64) * 0.3);
            }
        }
        let mut edges: Vec<(NodeId, NodeId)> =
            mesh.tet_ids().flat_map(|t| TET_EDGES.map(|[i, j]| (mesh.tet(t).v[i], mesh.tet(t).v[j]))).collect();
        edges.iter_mut().for_each(|e| *e = (e.0.min(e.1), e.0.max(e.1)));
        edges.sort_unstable();
        edges.dedup();
        (mesh, edges)
    }

    /// The pruned search gives the full search's plan wherever that plan raises the shell's worst
    /// quality, and refuses everywhere else: over every interior edge of a jittered grid.
    #[test]
    fn improving_suppress_is_the_full_one_where_it_improves() {
        let (mesh, edges) =
            jittered_grid(|k| hmorph_topo::DVec3::new((k * 0.37).sin(), (k * 0.71).cos(), (k * 1.13).sin()));
        let (mut improving, mut refused) = (0, 0);
        for (a, b) in edges {
            let full = plan_edge_suppress(&mesh, a, b);
            let pruned = plan_edge_suppress_improving(&mesh, a, b);
            let raises = full.as_ref().is_ok_and(|p| {
                let before =
                    p.remove.iter().map(|&t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(f64::INFINITY, f64::min);
                p.worst_quality(&mesh) > before
            });
            if raises {
                let (f, p) = (full.unwrap(), pruned.expect("an improving suppress must be found"));
                assert_eq!((&f.remove, &f.create), (&p.remove, &p.create), "edge {a}-{b}");
                improving += 1;
            } else {
                assert!(pruned.is_err(), "edge {a}-{b}: the pruned search offered a non-improving plan");
                refused += 1;
            }
        }
        assert!(improving > 0 && refused > 0, "{improving} improving, {refused} refused");
    }

    /// With a bar, the improving search gives the same plan where that plan's worst quality is
    /// above the bar, and refuses where it is not: over every interior edge of a jittered grid,
    /// at bars below, between and above the plans' qualities.
    #[test]
    fn improving_suppress_above_a_bar_keeps_only_the_plans_above_it() {
        let (mesh, edges) =
            jittered_grid(|k| hmorph_topo::DVec3::new((k * 0.53).cos(), (k * 0.29).sin(), (k * 0.91).cos()));
        let (mut kept, mut cut) = (0, 0);
        for (a, b) in edges {
            let Ok(plan) = plan_edge_suppress_improving(&mesh, a, b) else {
                assert!(plan_edge_suppress_improving_above(&mesh, a, b, -1.0).is_err(), "edge {a}-{b}");
                continue;
            };
            let q = plan.worst_quality(&mesh);
            for bar in [-1.0, q - 1e-6, q + 1e-6, 2.0] {
                match plan_edge_suppress_improving_above(&mesh, a, b, bar) {
                    Ok(p) => {
                        assert!(q > bar, "edge {a}-{b}: a plan of {q} kept at bar {bar}");
                        assert_eq!((&p.remove, &p.create), (&plan.remove, &plan.create), "edge {a}-{b}");
                        kept += 1;
                    }
                    Err(_) => {
                        assert!(q <= bar, "edge {a}-{b}: a plan of {q} refused at bar {bar}");
                        cut += 1;
                    }
                }
            }
        }
        assert!(kept > 0 && cut > 0, "{kept} kept, {cut} cut");
    }
}
