//! Edge and face recovery (paper 3.8.3): make a segment between two nodes an edge of the tets, or
//! a triangle between three edges a face, by flips; where flips alone cannot, perturb a nearby
//! interior node; only then add an interior (Steiner) node. Each call either succeeds or leaves
//! the mesh exactly as it was, and reports what it did.
//!
//! The flips used, in order of preference:
//! - for an edge `a-b` whose segment crosses faces `F1..Fk` (from `a`): swap23 on `F1` or `Fk`,
//!   which shortens the crossing by one face; edge suppress of an edge of a crossed face whose
//!   shell's ring holds both `a` and `b`, with the ring chord `a-b` required, which makes the
//!   edge at once; otherwise edge suppress of such an edge with the best triangulation;
//! - for a triangle `a-b-c` whose edges exist: each tet edge piercing it is suppressed, requiring
//!   the triangle when all three nodes are on its ring, else keeping the triangle's edges.

use crate::segment::{piercing_edges, walk, Walk};
use hmorph_tetops::{
    plan_edge_suppress, plan_edge_suppress_requiring, plan_relocate, plan_shell_chord, plan_swap23, Inserter, Plan,
    Refusal, TetOps,
};
use hmorph_topo::mesh::*;
use hmorph_topo::{DVec3, Mesh, NodeTag};
use serde::{Deserialize, Serialize};

/// What a recovery did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecoveryStats {
    /// Flips applied (swap23, edge suppress).
    pub flips: u32,
    /// Interior nodes moved.
    pub perturbations: u32,
    /// Interior nodes added.
    pub steiner_points: u32,
}

impl std::ops::AddAssign for RecoveryStats {
    fn add_assign(&mut self, o: Self) {
        self.flips += o.flips;
        self.perturbations += o.perturbations;
        self.steiner_points += o.steiner_points;
    }
}

/// Why a recovery failed. The mesh is as it was before the call.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RecoveryError {
    /// A node of the edge or triangle does not exist or has no tets.
    #[error("node {0} is not in the tet mesh")]
    NoSuchNode(NodeId),
    /// An edge of the triangle is missing (recover the edges first).
    #[error("edge {0:?} of the triangle is missing")]
    MissingEdge([NodeId; 2]),
    /// Nothing applicable made progress within the step budget.
    #[error("recovery of {0:?} is stuck")]
    Stuck(Vec<NodeId>),
}

/// Limits of one recovery.
#[derive(Clone, Copy, Debug)]
pub struct RecoveryOptions {
    /// Most transformations tried in one call.
    pub max_steps: usize,
    /// Whether interior nodes may be moved.
    pub allow_perturbation: bool,
    /// Most interior nodes one call may add (0: flips and perturbations only).
    pub max_steiner: u32,
    /// A point well inside the volume (the centroid of a convex-ish part, say) to try as a
    /// Steiner point when the points next to the edge do not help: a twisted, Schonhardt-like
    /// region needs a node that sees all of its faces.
    pub steiner_hint: Option<DVec3>,
    /// Where the Steiner points go: `false` inward of the segment (`inward` of [`recover_edge`]),
    /// further each time; `true` round the point where the segment crosses its first face, a
    /// little off it in a new direction each time (any side: in the tet stage a node outside the
    /// solid goes with the exterior tets). The tet stage's last try for an edge.
    pub steiner_around: bool,
    /// Whether a triangle whose piercing edges all end at one interior node, which no flip
    /// clears, may have that node moved back across its plane (as far as its tets stay
    /// positive) before Steiner points are tried. Needs `allow_perturbation`.
    pub move_back_across: bool,
}

impl Default for RecoveryOptions {
    fn default() -> Self {
        RecoveryOptions {
            max_steps: 200,
            allow_perturbation: true,
            max_steiner: 5,
            steiner_hint: None,
            steiner_around: false,
            move_back_across: true,
        }
    }
}

/// Recovers edge `a-b`. `inward` points from the segment into the volume (where a Steiner point
/// may go); zero means no Steiner point.
pub fn recover_edge(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    a: NodeId,
    b: NodeId,
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    for n in [a, b] {
        if !mesh.node_exists(n) || mesh.tets_around(n).next().is_none() {
            return Err(RecoveryError::NoSuchNode(n));
        }
    }
    if mesh.tet_edge_exists(a, b) {
        return Ok(RecoveryStats::default());
    }
    transaction(mesh, ops, |mesh, ops| edge_steps(mesh, ops, a, b, inward, opts))
}

/// Runs `f` on the mesh in a checkpoint: committed if it succeeds; if it fails, the mesh and the
/// counters are put back exactly as they were (for any work that leaves the mesh part-way when
/// it gives up: recoveries here, the front's seams).
pub fn transaction<T, E>(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    f: impl FnOnce(&mut Mesh, &mut TetOps) -> Result<T, E>,
) -> Result<T, E> {
    let cp = mesh.checkpoint();
    let counters = ops.counters;
    let r = f(mesh, ops);
    if r.is_err() {
        mesh.rollback(cp);
        ops.counters = counters;
    } else {
        mesh.commit(cp);
    }
    r
}

/// The steps of [`recover_edge`], without its restore on failure (for callers that restore a
/// larger transaction themselves).
pub(crate) fn edge_steps(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    a: NodeId,
    b: NodeId,
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    let mut stats = RecoveryStats::default();
    for _ in 0..opts.max_steps {
        let step = match walk(mesh, a, b) {
            Walk::Exists => return Ok(stats),
            Walk::Faces(faces) => edge_step(mesh, ops, a, b, &faces),
            Walk::ThroughEdge([u, v]) => suppress_for(mesh, ops, u, v, &[(a, b)])
                .or_else(|_| perturb_one(mesh, ops, &[u, v], a, b, opts).map(|_| Step::Perturbed))
                .or_else(|e| {
                    if stats.steiner_points < opts.max_steiner && inward != DVec3::ZERO {
                        refan_crossing_edge(mesh, ops, [u, v], a, b, inward).map(|_| Step::Steiner)
                    } else {
                        Err(e)
                    }
                }),
            Walk::ThroughNode(n) => perturb_one(mesh, ops, &[n], a, b, opts).map(|_| Step::Perturbed),
            // The segment leaves the tets (it crosses a hex, or the outside): no flip or node
            // among the tets can bring it back. Measured on cutblock and cube_cyls_fine, no
            // recovery that got here ever succeeded, and its Steiner tries were a fifth of the
            // front's time.
            Walk::Lost => return Err(RecoveryError::Stuck(vec![a, b])),
        };
        match step {
            Ok(Step::Flipped) => stats.flips += 1,
            Ok(Step::Perturbed) => stats.perturbations += 1,
            Ok(Step::Steiner) => stats.steiner_points += 1,
            Err(_) => {
                // Flips are exhausted here: an interior node near the segment changes the
                // configuration.
                if stats.steiner_points < opts.max_steiner && inward != DVec3::ZERO {
                    let len = mesh.pos(a).distance(mesh.pos(b));
                    let frac = 0.5 + 0.1 * stats.steiner_points as f64;
                    let base = mesh.pos(a).lerp(mesh.pos(b), frac);
                    // Further in each time: a twisted (Schonhardt-like) region needs its node
                    // well inside, where it sees the faces around the missing edge.
                    let k = stats.steiner_points as usize;
                    let p = match (k, opts.steiner_hint) {
                        _ if opts.steiner_around => around_crossing(mesh, a, b, k),
                        (4, Some(h)) => h,
                        _ => base + inward.normalize() * ([0.2, 0.5, 1.0, 1.5, 2.0][k.min(4)] * len),
                    };
                    if steiner(mesh, ops, p, a).is_ok() {
                        stats.steiner_points += 1;
                        continue;
                    }
                }
                return Err(RecoveryError::Stuck(vec![a, b]));
            }
        }
    }
    if mesh.tet_edge_exists(a, b) {
        return Ok(stats);
    }
    Err(RecoveryError::Stuck(vec![a, b]))
}

/// The `k`-th Steiner point of [`RecoveryOptions::steiner_around`]: off the point where segment
/// `a-b` crosses the first face on its way (its midpoint if it crosses none), in the plane
/// orthogonal to it, turned by the golden angle each time: the first five from a twentieth of
/// its length off it out to a quarter; then half as far off as the crossing is from the nearest
/// edge of that face (a surface edge may pass a thousandth of its length from another node's
/// edge), each next one 1.6 times further, up to a quarter of the segment's length.
fn around_crossing(mesh: &Mesh, a: NodeId, b: NodeId, k: usize) -> DVec3 {
    let (pa, pb) = (mesh.pos(a), mesh.pos(b));
    let d = pb - pa;
    let len = d.length();
    let (x, gap) = match walk(mesh, a, b) {
        Walk::Faces(f) if !f.is_empty() => {
            let p = f[0].map(|n| mesh.pos(n));
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            let den = n.dot(d);
            let t = if den != 0.0 { (n.dot(p[0] - pa) / den).clamp(0.05, 0.95) } else { 0.5 };
            let x = pa + d * t;
            let gap = (0..3).map(|i| point_segment_distance(x, p[i], p[(i + 1) % 3])).fold(f64::INFINITY, f64::min);
            (x, gap)
        }
        _ => (pa.lerp(pb, 0.5), 0.1 * len),
    };
    let axis = d / len;
    let e1 = axis.any_orthonormal_vector();
    let e2 = axis.cross(e1);
    let angle = k as f64 * 2.399_963_229_728_653;
    let r = if k < 5 {
        len * (0.05 + 0.2 * k as f64 / 4.0)
    } else {
        (0.5 * gap * 1.6f64.powi(k as i32 - 5)).clamp(1e-6 * len, 0.25 * len)
    };
    x + (e1 * angle.cos() + e2 * angle.sin()) * r
}

/// The distance from `x` to the segment `u-v`.
fn point_segment_distance(x: DVec3, u: DVec3, v: DVec3) -> f64 {
    let e = v - u;
    let t = if e.length_squared() > 0.0 { ((x - u).dot(e) / e.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    x.distance(u + e * t)
}

enum Step {
    Flipped,
    Perturbed,
    Steiner,
}

/// Removes edge `u-v`, which segment `a-b` passes through exactly and which neither flips nor
/// moving its nodes (both fixed) can take away: its shell is re-fanned from a new node just
/// inside the volume from the crossing point (`inward` of it, a twentieth of the shorter edge).
/// The shell is star-shaped from points of the edge, so from points this close to it too; the
/// plan checks that exactly. Symmetric inputs (a regular twisted prism, points on a common
/// sphere) put a hull edge through a boundary edge this way.
fn refan_crossing_edge(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    [u, v]: [NodeId; 2],
    a: NodeId,
    b: NodeId,
    inward: DVec3,
) -> Result<(), Refusal> {
    let shell = mesh.shell(u, v).ok_or(Refusal::NotApplicable("edge has no shell"))?;
    let (pa, pb, pu, pv) = (mesh.pos(a), mesh.pos(b), mesh.pos(u), mesh.pos(v));
    // The crossing point: where segment u-v comes closest to a-b.
    let (d1, d2, r) = (pb - pa, pv - pu, pa - pu);
    let (aa, ee, ff, bb, cc) = (d1.dot(d1), d2.dot(d2), d2.dot(r), d1.dot(d2), d1.dot(r));
    let denom = aa * ee - bb * bb;
    if denom <= 0.0 {
        return Err(Refusal::NotApplicable("segments are parallel"));
    }
    let t = ((bb * ff - cc * ee) / denom).clamp(0.0, 1.0);
    let x = pa + d1 * t;
    let h = d1.length().min(d2.length());
    let dir = inward.normalize_or_zero();
    for k in [0.05, 0.1, 0.02, 0.2] {
        if let Ok(plan) = Plan::fan(mesh, &shell.tets, x + dir * (k * h)) {
            if ops.apply(mesh, &plan).is_ok() {
                return Ok(());
            }
        }
    }
    Err(Refusal::NotApplicable("the crossing edge's shell is not star-shaped from near it"))
}

/// The number of faces segment `a-b` crosses: 0 when it is an edge, `usize::MAX` when the walk
/// is degenerate or lost.
fn crossings(mesh: &Mesh, a: NodeId, b: NodeId) -> usize {
    match walk(mesh, a, b) {
        Walk::Exists => 0,
        Walk::Faces(f) => f.len(),
        _ => usize::MAX,
    }
}

fn edge_step(mesh: &mut Mesh, ops: &mut TetOps, a: NodeId, b: NodeId, faces: &[[NodeId; 3]]) -> Result<Step, Refusal> {
    let before = faces.len();
    let mut edges: Vec<[NodeId; 2]> = Vec::new();
    for f in faces {
        for i in 0..3 {
            let e = edge_key(f[i], f[(i + 1) % 3]);
            if !edges.contains(&e) {
                edges.push(e);
            }
        }
    }
    // The edge at once: suppress a crossed face's edge whose ring holds both ends, or keep that
    // edge and retriangulate the arc of its shell between them.
    for &[u, v] in &edges {
        if let Ok(s) = suppress_for(mesh, ops, u, v, &[(a, b)]) {
            return Ok(s);
        }
        if let Ok(p) = plan_shell_chord(mesh, u, v, a, b) {
            ops.apply(mesh, &p)?;
            return Ok(Step::Flipped);
        }
    }
    // Fewer crossings: swap23 on a crossed face (undone by swap32 on its new edge if it does not
    // help), then edge suppress of a crossed face's edge (tried on a copy).
    for &f in faces {
        let Some(r) = mesh.tets_on_face(f).0.or(mesh.tets_on_face(f).1) else {
            continue;
        };
        let Some(t) = r.tet() else { continue };
        let Ok(p) = plan_swap23(mesh, t, r.face()) else {
            continue;
        };
        let cp = mesh.checkpoint();
        if p.apply(mesh).is_ok() && crossings(mesh, a, b) < before {
            mesh.commit(cp);
            ops.counters.record(p.kind);
            return Ok(Step::Flipped);
        }
        mesh.rollback(cp);
    }
    for &[u, v] in &edges {
        if mesh.is_constrained_edge(u, v) {
            continue;
        }
        if let Ok(p) = plan_edge_suppress(mesh, u, v) {
            let cp = mesh.checkpoint();
            if p.apply(mesh).is_ok() && crossings(mesh, a, b) < before {
                mesh.commit(cp);
                ops.counters.record(p.kind);
                return Ok(Step::Flipped);
            }
            mesh.rollback(cp);
        }
    }
    Err(Refusal::NotApplicable("no flip makes progress"))
}

fn suppress_for(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    u: NodeId,
    v: NodeId,
    required: &[(NodeId, NodeId)],
) -> Result<Step, Refusal> {
    let p = plan_edge_suppress_requiring(mesh, u, v, required)?;
    ops.apply(mesh, &p)?;
    Ok(Step::Flipped)
}

/// Moves one of `nodes` (interior ones only) off the segment `a-b`, by a tenth of its length.
fn perturb_one(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    nodes: &[NodeId],
    a: NodeId,
    b: NodeId,
    opts: &RecoveryOptions,
) -> Result<(), Refusal> {
    if !opts.allow_perturbation {
        return Err(Refusal::NotApplicable("perturbation not allowed"));
    }
    let d = mesh.pos(b) - mesh.pos(a);
    let len = d.length();
    for &n in nodes {
        if mesh.node(n).tag != NodeTag::Interior {
            continue;
        }
        // Any direction perpendicular to the segment will do; try a few, deterministically.
        let ortho = d.any_orthonormal_pair();
        for dir in [ortho.0, ortho.1, -ortho.0, -ortho.1] {
            if let Ok((p, f)) = plan_relocate(mesh, n, mesh.pos(n) + dir * (0.1 * len)) {
                if f > 0.1 {
                    ops.apply(mesh, &p)?;
                    return Ok(());
                }
            }
        }
    }
    Err(Refusal::NotApplicable("no interior node to move"))
}

/// Adds an interior node at `p`, Delaunay-style within the constraints. The walk that finds the
/// tet holding `p` starts at a tet of `near` (a node of the segment or face being recovered, so
/// next to `p`): from the mesh's first tet it crossed the whole model, and once hexes stand in
/// the way it fell back to scanning every tet.
/// How many tets round its segment's end a Steiner point is looked for in, where the walk to it
/// leaves the tets (hexes in the way): a point further than that from the node it is placed
/// from is not local work, and the search of every tet it replaces was most of the front's time on
/// cube_cyls_fine. There, of the points found this way, half were within 69 tets of the start,
/// 99% within 653, the farthest at 1,748; most searches find nothing (the point is in a hex) and
/// cost the whole cap, so the cap is 1,024 (every fixture's mesh is the same as at 4,096).
const STEINER_SEARCH: usize = 1024;

fn steiner(mesh: &mut Mesh, ops: &mut TetOps, p: DVec3, near: NodeId) -> Result<NodeId, Refusal> {
    let hint = mesh.tets_around(near).next().or_else(|| mesh.tet_ids().next()).unwrap_or(0);
    // One kernel per thread, reused: a fresh one would zero a stamp per tet of the mesh on its
    // first insertion, which for thousands of Steiner attempts on a large model is most of the
    // stage. The kernel's buffers never change what it inserts. Its cavity is not capped: a
    // tet split instead of a large cavity was tried, and the slivers of warped quads on a sphere
    // then could not be recovered, so quads had to take the other diagonal, over the volume budget.
    thread_local! {
        static KERNEL: std::cell::RefCell<Inserter> =
            std::cell::RefCell::new(Inserter::default().with_local_search(STEINER_SEARCH));
    }
    let (n, _) = KERNEL.with(|k| k.borrow_mut().insert(mesh, p, hint))?;
    ops.counters.insert += 1;
    Ok(n)
}

/// Most interior nodes one triangle recovery moves back across the triangle's plane.
const MAX_TRIANGLE_PERTURBATIONS: u32 = 4;

/// The interior node (the lowest id, if several) that ends every edge piercing `tri`: moving it
/// across the triangle's plane can clear them all. `None` where no node ends them all.
fn node_across(mesh: &Mesh, tri: [NodeId; 3], edges: &[[NodeId; 2]]) -> Option<NodeId> {
    let mut ends: Vec<NodeId> = edges.iter().flatten().copied().filter(|n| !tri.contains(n)).collect();
    ends.sort_unstable();
    ends.dedup();
    ends.into_iter().filter(|&n| mesh.node(n).tag == NodeTag::Interior).find(|&n| edges.iter().all(|e| e.contains(&n)))
}

/// Recovers triangle `tri` (its edges must exist). `inward` as in [`recover_edge`].
pub fn recover_triangle(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    tri: [NodeId; 3],
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    for k in 0..3 {
        let (a, b) = (tri[k], tri[(k + 1) % 3]);
        if !mesh.tet_edge_exists(a, b) {
            return Err(RecoveryError::MissingEdge(edge_key(a, b)));
        }
    }
    if mesh.triangle_exists(tri) {
        return Ok(RecoveryStats::default());
    }
    transaction(mesh, ops, |mesh, ops| triangle_steps(mesh, ops, tri, inward, opts))
}

/// The steps of [`recover_triangle`], without its restore on failure.
pub(crate) fn triangle_steps(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    tri: [NodeId; 3],
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    let mut stats = RecoveryStats::default();
    let [a, b, c] = tri;
    let whole = [(a, b), (b, c), (c, a)];
    for _ in 0..opts.max_steps {
        if mesh.triangle_exists(tri) {
            return Ok(stats);
        }
        let edges = piercing_edges(mesh, tri);
        let mut done = false;
        for &[u, v] in &edges {
            let ring_has_all = mesh.shell(u, v).is_some_and(|s| tri.iter().all(|n| s.ring.contains(n)));
            let req: &[(NodeId, NodeId)] = if ring_has_all { &whole } else { &[] };
            if suppress_for(mesh, ops, u, v, req).is_ok() {
                stats.flips += 1;
                done = true;
                break;
            }
        }
        if done {
            continue;
        }
        // An interior node at the far end of the piercing edges (a Steiner point the edges left
        // just beyond the face, say) is moved back across the face's plane, as far as its tets
        // stay positive; the flips may then go through.
        if opts.allow_perturbation && opts.move_back_across && stats.perturbations < MAX_TRIANGLE_PERTURBATIONS {
            if let Some(n) = node_across(mesh, tri, &edges) {
                let (pa, pb, pc) = (mesh.pos(a), mesh.pos(b), mesh.pos(c));
                let normal = (pb - pa).cross(pc - pa).normalize_or_zero();
                let p = mesh.pos(n);
                let target = p - normal * (2.0 * (p - pa).dot(normal));
                if let Ok((plan, f)) = plan_relocate(mesh, n, target) {
                    if f > 0.1 && ops.apply(mesh, &plan).is_ok() {
                        stats.perturbations += 1;
                        continue;
                    }
                }
            }
        }
        if !edges.is_empty() && stats.steiner_points < opts.max_steiner && inward != DVec3::ZERO {
            let centroid = (mesh.pos(a) + mesh.pos(b) + mesh.pos(c)) / 3.0;
            let size = mesh.pos(a).distance(mesh.pos(b)).max(mesh.pos(b).distance(mesh.pos(c)));
            let p = centroid + inward.normalize() * (0.2 * size * (1.0 + stats.steiner_points as f64));
            if steiner(mesh, ops, p, a).is_ok() {
                stats.steiner_points += 1;
                continue;
            }
        }
        break;
    }
    if mesh.triangle_exists(tri) {
        return Ok(stats);
    }
    Err(RecoveryError::Stuck(tri.to_vec()))
}

/// Recovers the diagonal `q[i]-q[i+2]` of a warped quad `q` (outward orientation) whose other
/// diagonal `e` the tets have, with both of its triangles. The two diagonals bound a sliver tet
/// on one side of the current triangles; flips alone often cannot make it, because every other
/// node near it is a surface node almost in the quad's plane. So an interior node is added on the
/// sliver's side, a quarter of the quad's size away (with the current triangles constrained for
/// the moment, so the insertion stays on that side), and the arc of `e`'s shell through it is
/// retriangulated around the sliver ([`plan_shell_chord`]). On the outside of the surface the
/// node goes with the exterior tets; inside it stays as a Steiner point.
pub fn recover_quad_diagonal(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    q: [NodeId; 4],
    i: usize,
) -> Result<RecoveryStats, RecoveryError> {
    let (a, b) = (q[i], q[i + 2]);
    let (e0, e1) = (q[i + 1], q[(i + 3) % 4]);
    if mesh.tet_edge_exists(a, b) {
        return Ok(RecoveryStats::default());
    }
    let tri_a = [e0, e1, a];
    let tri_b = [e1, e0, b];
    if !mesh.triangle_exists(tri_a) || !mesh.triangle_exists(tri_b) {
        return Err(RecoveryError::Stuck(vec![a, b]));
    }
    let cp = mesh.checkpoint();
    let counters = ops.counters;
    let p = q.map(|n| mesh.pos(n));
    let size = (p[0].distance(p[2]) + p[1].distance(p[3])) * 0.5;
    // The sliver is on the side of the current triangles that the chord a-b passes on.
    let side = {
        let n = (mesh.pos(e1) - mesh.pos(e0)).cross(mesh.pos(a) - mesh.pos(e0));
        let mid = (mesh.pos(a) + mesh.pos(b)) * 0.5 - (mesh.pos(e0) + mesh.pos(e1)) * 0.5;
        if n.dot(mid) >= 0.0 {
            n.normalize_or_zero()
        } else {
            -n.normalize_or_zero()
        }
    };
    let mut temporary = Vec::new();
    for t in [tri_a, tri_b] {
        if mesh.constraint_of_triangle(t).is_none() {
            temporary.push(mesh.add_constraint(ConstrainedFace {
                face: hmorph_topo::surface::Face::Tri(t),
                diagonal: hmorph_topo::geom::Diagonal::D02,
                kind: ConstraintKind::Front,
            }));
        }
    }
    let centre = (mesh.pos(a) + mesh.pos(b)) * 0.5;
    let mut stats = RecoveryStats::default();
    let mut ok = false;
    // The direct way: the sliver itself, and the rest of the tets around `e` on its side fanned
    // from one new node there.
    'fan: for w in [0.5, 0.3, 0.7, 0.15] {
        for (u, v) in [(a, b), (b, a)] {
            let Ok(plan) = plan_sliver_fan(mesh, e0, e1, u, v, w) else {
                continue;
            };
            if ops.apply(mesh, &plan).is_ok() {
                stats.steiner_points += 1;
                stats.flips += 1;
                ok = true;
                break 'fan;
            }
        }
    }
    // First, a node in a tet the chord passes through, between the chord and the tet's centre:
    // splitting that tet puts the node on the ring of `e` right next to the sliver.
    if let Walk::Faces(faces) = walk(mesh, a, b) {
        let mid = faces[faces.len() / 2];
        let (x, y) = mesh.tets_on_face(mid);
        for r in [x, y].into_iter().flatten() {
            let Some(t) = r.tet() else { continue };
            let c = mesh.tet_points(t).iter().sum::<DVec3>() / 4.0;
            let Ok(split) = hmorph_tetops::plan_tet_split(mesh, t, (centre + c) * 0.5) else {
                continue;
            };
            let snapshot = mesh.checkpoint();
            let split_counters = ops.counters;
            if ops.apply(mesh, &split).is_ok() {
                if let Ok(plan) = plan_shell_chord(mesh, e0, e1, a, b) {
                    if ops.apply(mesh, &plan).is_ok() {
                        mesh.commit(snapshot);
                        stats.steiner_points += 1;
                        stats.flips += 1;
                        ok = true;
                        break;
                    }
                }
            }
            mesh.rollback(snapshot);
            ops.counters = split_counters;
        }
    }
    for scale in [0.25, 0.15, 0.4] {
        if ok {
            break;
        }
        let Ok(_) = steiner(mesh, ops, centre + side * (scale * size), a) else {
            continue;
        };
        stats.steiner_points += 1;
        if let Ok(plan) = plan_shell_chord(mesh, e0, e1, a, b) {
            if ops.apply(mesh, &plan).is_ok() {
                stats.flips += 1;
                ok = true;
                break;
            }
        }
        // Other nodes near the quad (earlier Steiner points, say) may stand in the way: the
        // general edge recovery, by flips only, with the node just added to work with.
        let flips_only = RecoveryOptions { max_steiner: 0, ..RecoveryOptions::default() };
        if let Ok(s) = recover_edge(mesh, ops, a, b, DVec3::ZERO, &flips_only) {
            stats += s;
            ok = true;
            break;
        }
    }
    for id in temporary {
        mesh.remove_constraint(id);
    }
    if ok && mesh.tet_edge_exists(a, b) {
        mesh.commit(cp);
        return Ok(stats);
    }
    mesh.rollback(cp);
    ops.counters = counters;
    Err(RecoveryError::Stuck(vec![a, b]))
}

/// The tets of the arc of the shell of `e0-e1` that runs from `u` to `v` (ring order) become the
/// tet `(e0, e1, u, v)` and a fan, from a new node, of the rest of the arc's region. The new node
/// is `w` of the way from the chord's midpoint to the centroid of the arc's other ring nodes.
fn plan_sliver_fan(
    mesh: &Mesh,
    e0: NodeId,
    e1: NodeId,
    u: NodeId,
    v: NodeId,
    w: f64,
) -> Result<hmorph_tetops::Plan, Refusal> {
    let s = mesh.shell(e0, e1).ok_or(Refusal::NotApplicable("not a tet edge"))?;
    if !s.closed {
        return Err(Refusal::NotApplicable("open shell"));
    }
    let n = s.ring.len();
    let (Some(i), Some(j)) = (s.ring.iter().position(|&x| x == u), s.ring.iter().position(|&x| x == v)) else {
        return Err(Refusal::NotApplicable("chord not on the ring"));
    };
    let len = (j + n - i) % n;
    if len < 2 {
        return Err(Refusal::NotApplicable("arc too short"));
    }
    let arc: Vec<TetId> = (0..len).map(|k| s.tets[(i + k) % n]).collect();
    let inner: Vec<NodeId> = (1..len).map(|k| s.ring[(i + k) % n]).collect();
    let sliver = [e0, e1, u, v];
    let chord_mid = (mesh.pos(u) + mesh.pos(v)) * 0.5;
    let c = inner.iter().map(|&x| mesh.pos(x)).sum::<DVec3>() / inner.len() as f64;
    let mut plan = hmorph_tetops::Plan::new_insertion(chord_mid.lerp(c, w));
    plan.remove = arc.clone();
    plan.create.push(sliver);
    for &t in &arc {
        for f in 0..4u8 {
            if mesh.tet(t).adj[f as usize].tet().is_some_and(|x| arc.contains(&x)) {
                continue;
            }
            let face = mesh.tet_face(t, f);
            // The arc's end faces (e0, e1, u) and (e0, e1, v) are faces of the sliver.
            if face.contains(&e0) && face.contains(&e1) {
                continue;
            }
            plan.create.push([face[0], face[2], face[1], hmorph_tetops::NEW_NODE]);
        }
    }
    // The sliver's two other faces, seen from the fan's side.
    for f in hmorph_topo::mesh::TET_FACES {
        let face = f.map(|k| sliver[k]);
        if face.contains(&e0) && face.contains(&e1) {
            continue;
        }
        plan.create.push([face[0], face[1], face[2], hmorph_tetops::NEW_NODE]);
    }
    plan.checked(mesh)
}
