//! The quality pass by flips: every tet worse than a threshold is offered each flip around it
//! (swap23 on its faces, edge suppress of its edges, which covers swap32 and swap44, and swap22 on
//! planar boundary quads), and a flip is taken only if it raises the worst quality of the tets it
//! replaces. Constrained faces are never lost (the transformations refuse), so the boundary stays.

use hmorph_tetops::{plan_edge_suppress, plan_edge_suppress_improving_above, plan_swap22, plan_swap23, Plan, TetOps};
use hmorph_topo::mesh::*;
use hmorph_topo::quality::{tet_scaled_jacobian, tet_scaled_jacobian_unscaled};
use hmorph_topo::Mesh;
use rayon::prelude::*;

pub use crate::memo::Unimproved;

/// Settings of the pass.
#[derive(Clone, Copy, Debug)]
pub struct ImproveOptions {
    /// Tets whose Verdict scaled Jacobian is below this are worked on.
    pub threshold: f64,
    /// Most sweeps over the mesh.
    pub max_sweeps: usize,
}

impl Default for ImproveOptions {
    fn default() -> Self {
        ImproveOptions { threshold: 0.2, max_sweeps: 6 }
    }
}

fn worst(mesh: &Mesh, tets: &[TetId]) -> f64 {
    tets.iter().map(|&t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(f64::INFINITY, f64::min)
}

/// Whether applying `plan` raises the worst quality of the tets it removes.
fn improves(mesh: &Mesh, plan: &Plan) -> bool {
    plan.worst_quality(mesh) > worst(mesh, &plan.remove)
}

/// Runs the pass; returns how many flips it applied.
pub fn improve_by_flips(mesh: &mut Mesh, ops: &mut TetOps, opts: &ImproveOptions) -> usize {
    improve_by_flips_with(mesh, ops, opts, &mut Unimproved::default())
}

/// [`improve_by_flips`], skipping the tets `memo` remembers as unimprovable while nothing near
/// them changed, and remembering those that fail now: the same mesh, less work when the pass runs
/// again after other changes (smoothing, node insertion).
pub fn improve_by_flips_with(mesh: &mut Mesh, ops: &mut TetOps, opts: &ImproveOptions, memo: &mut Unimproved) -> usize {
    let mut applied = 0;
    let mut tets: Vec<TetId> = Vec::new();
    for _ in 0..opts.max_sweeps {
        tets.clear();
        tets.extend(mesh.tet_ids());
        let this_sweep = improve_listed(mesh, ops, &tets, opts.threshold, true, Some(&mut *memo));
        applied += this_sweep;
        if this_sweep == 0 {
            break;
        }
    }
    applied
}

/// Lists of tets at least this long are measured in parallel by [`improve_listed`].
pub const PARALLEL_MEASURE_FROM: usize = 4096;

/// Offers each tet of `tets` whose scaled Jacobian is below `threshold` (worst first, ties by id,
/// so the pass is deterministic; a tet is skipped if an earlier flip removed it or lifted it
/// above the threshold) the flips of [`flips_of`], and applies the one that raises the worst
/// quality of the tets it replaces most, if any does. With `memo`, tets it remembers are skipped
/// and the failures of this call remembered (see [`Unimproved`]). Returns the flips applied.
/// The mesh stays valid: every flip is a checked plan.
pub fn improve_listed(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    tets: &[TetId],
    threshold: f64,
    swap22: bool,
    mut memo: Option<&mut Unimproved>,
) -> usize {
    // Measured on every tet of the list at each sweep: shared among threads (the list is sorted
    // after, so the order threads finish in does not matter). A short list (the front's cleanup
    // near one failed front: a hundred tets or so) is measured here: waking the pool for it
    // cost more than the measuring (a sixth of cube_cyls_fine's front in `sched_yield`).
    let shared: &Mesh = mesh;
    let measure = |&t: &TetId| (tet_scaled_jacobian(&shared.tet_points(t)), t);
    let mut bad: Vec<(f64, TetId)> = if tets.len() < PARALLEL_MEASURE_FROM {
        tets.iter().filter(|&&t| shared.tet_exists(t)).map(measure).filter(|&(q, _)| q < threshold).collect()
    } else {
        tets.par_iter().filter(|&&t| shared.tet_exists(t)).map(measure).filter(|&(q, _)| q < threshold).collect()
    };
    bad.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
    let mut applied = 0;
    for (_, t) in bad {
        if !mesh.tet_exists(t) || tet_scaled_jacobian(&mesh.tet_points(t)) >= threshold {
            continue;
        }
        if memo.as_deref_mut().is_some_and(|m| m.tet_still(mesh, t)) {
            continue;
        }
        let improved = try_flips(mesh, ops, t, swap22);
        applied += usize::from(improved);
        if let Some(m) = memo.as_deref_mut() {
            m.set_tet(mesh, t, improved);
        }
    }
    applied
}

/// The flips around tet `t`, in a fixed order: swap23 on each of its faces, then for each of its
/// edges edge suppress (which covers swap32 and swap44) and, with `swap22`, swap22 (a planar
/// constrained quad's diagonal). Only those the transformations accept (checked plans); what each
/// caller keeps is its own measure.
pub fn flips_of(mesh: &Mesh, t: TetId, swap22: bool) -> Vec<Plan> {
    let v = mesh.tet(t).v;
    let mut out: Vec<Plan> = (0..4u8).filter_map(|f| plan_swap23(mesh, t, f).ok()).collect();
    for [i, j] in TET_EDGES {
        out.extend(plan_edge_suppress(mesh, v[i], v[j]).ok());
        if swap22 {
            out.extend(plan_swap22(mesh, v[i], v[j]).ok());
        }
    }
    out
}

/// How far below the best flip so far a ring triangulation's worst quality may be and still be
/// searched for ([`try_flips`]): far above the rounding by which a plan's quality (its tets' nodes
/// in the plan's order) can differ from the search's (the ring's order), far below any difference
/// that decides a choice.
const PRUNE_MARGIN: f64 = 1e-9;

/// The flips of [`flips_of`] that raise the worst quality of the tets they replace, in its order;
/// the first of the best worst quality is applied. An edge suppress is only searched for among the ring triangulations that
/// beat the best so far by more than [`PRUNE_MARGIN`]: one that does not could not be chosen,
/// since its plan's quality is that triangulation's up to rounding.
fn try_flips(mesh: &mut Mesh, ops: &mut TetOps, t: TetId, swap22: bool) -> bool {
    let mut best: Option<(f64, Plan)> = None;
    let consider = |p: Plan, best: &mut Option<(f64, Plan)>| {
        let q = p.worst_quality(mesh);
        if best.as_ref().is_none_or(|(b, _)| q > *b) {
            *best = Some((q, p));
        }
    };
    let v = mesh.tet(t).v;
    for f in 0..4u8 {
        if let Some(p) = plan_swap23(mesh, t, f).ok().filter(|p| improves(mesh, p)) {
            consider(p, &mut best);
        }
    }
    for [i, j] in TET_EDGES {
        let bar = best.as_ref().map_or(f64::NEG_INFINITY, |(b, _)| b - PRUNE_MARGIN);
        if let Ok(p) = plan_edge_suppress_improving_above(mesh, v[i], v[j], bar) {
            consider(p, &mut best);
        }
        if swap22 {
            if let Some(p) = plan_swap22(mesh, v[i], v[j]).ok().filter(|p| improves(mesh, p)) {
                consider(p, &mut best);
            }
        }
    }
    match best {
        Some((_, p)) => ops.apply(mesh, &p).is_ok(),
        None => false,
    }
}

/// The worst Verdict scaled Jacobian of the tets of `star` with its node at `p`, if it is above
/// `bar`; `None` as soon as one tet is at or below `bar` or not positive by the exact predicate
/// (the test that rejects most candidates, so it runs last). `first` is where the look round the
/// star starts, left at the tet that gave up (see `star_angles_within`; the answer does not
/// depend on it).
fn star_worst_above(star: &Star, p: hmorph_topo::DVec3, bar: f64, first: &mut usize) -> Option<f64> {
    let corners = &star.corners;
    let mut w = f64::INFINITY;
    for k in round_from(corners.len(), *first) {
        let (mut q, i) = corners[k];
        q[i] = p;
        let sj = tet_scaled_jacobian_unscaled(&q);
        if sj <= bar {
            *first = k;
            return None;
        }
        w = w.min(sj);
    }
    for &(mut q, i) in corners {
        q[i] = p;
        if !hmorph_topo::geom::is_positive(q[0], q[1], q[2], q[3]) {
            return None;
        }
    }
    Some(w)
}

/// The indices `0..len` in order from `first` round to `first - 1` (from 0 if `first` is out of
/// range): a look round a node's star that starts at the tet that gave up last time.
fn round_from(len: usize, first: usize) -> impl Iterator<Item = usize> {
    let start = if first < len { first } else { 0 };
    (0..len).map(move |i| (start + i) % len)
}

/// Smooths the interior nodes: each moves towards the centroid of its neighbours (the whole way,
/// half, or a quarter), and only where that raises the worst quality of its tets. Nodes next to
/// a hex or pyramid are left to the front's smoothing. The first sweep visits every interior
/// node, each later one only the neighbours of nodes that moved in the sweep before (nothing
/// else around them changed). Returns the number of moves.
pub fn smooth_interior(mesh: &mut Mesh, ops: &mut TetOps, sweeps: usize) -> usize {
    smooth_interior_with(mesh, ops, sweeps, &mut Unimproved::default())
}

/// [`smooth_interior`], skipping the nodes `memo` remembers as left in place while nothing in
/// their star changed, and remembering those it leaves now (see [`Unimproved`]): the same mesh as
/// without the memo, less work when smoothing runs again after other changes. (Every node is
/// visited: starting from the bad tets' nodes alone was measured and not kept, see
/// `docs/tetmesh.md`.)
pub fn smooth_interior_with(mesh: &mut Mesh, ops: &mut TetOps, sweeps: usize, memo: &mut Unimproved) -> usize {
    let mut moved = 0;
    let mut nodes: Vec<NodeId> = mesh
        .node_ids()
        .filter(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Interior)
        .filter(|&n| mesh.star(n).iter().all(|e| e.kind() == ElemKind::Tet))
        .collect();
    let mut star = Star::default();
    let mut nb: Vec<NodeId> = Vec::new();
    let mut next: Vec<NodeId> = Vec::new();
    // The visit that last listed each node as a neighbour: a star names each neighbour five or
    // six times, and sorting only the distinct ones costs a fraction of sorting every mention.
    let mut listed: Vec<u32> = vec![0; mesh.node_slots()];
    let mut visit = 0u32;
    for _ in 0..sweeps {
        let mut this_sweep = 0;
        next.clear();
        for &n in &nodes {
            if memo.node_still(mesh, n) {
                continue;
            }
            star.read(mesh, n);
            visit += 1;
            nb.clear();
            for m in star.tets.iter().flat_map(|&t| mesh.tet(t).v) {
                if m != n && listed[m as usize] != visit {
                    listed[m as usize] = visit;
                    nb.push(m);
                }
            }
            nb.sort_unstable();
            if nb.is_empty() {
                continue;
            }
            let target = nb.iter().map(|&m| mesh.pos(m)).sum::<hmorph_topo::DVec3>() / nb.len() as f64;
            let old = mesh.pos(n);
            let now = star.corners.iter().map(|(q, _)| tet_scaled_jacobian_unscaled(q)).fold(f64::INFINITY, f64::min);
            let mut best = (now, old);
            let mut first = 0;
            for f in [1.0, 0.5, 0.25] {
                let p = old.lerp(target, f);
                if let Some(q) = star_worst_above(&star, p, best.0 + 1e-12, &mut first) {
                    best = (q, p);
                }
            }
            // Where the centroid does not help, push the node away from the face opposite it in
            // its worst tet (the direction that fattens that tet), a few step lengths.
            if best.1 == old {
                if let Some(away) = away_from_worst(mesh, &star.tets, n) {
                    let h = nb.iter().map(|&m| mesh.pos(m).distance(old)).fold(f64::INFINITY, f64::min);
                    for f in [0.3, 0.15, 0.05] {
                        let p = old + away * (f * h);
                        if let Some(q) = star_worst_above(&star, p, best.0 + 1e-12, &mut first) {
                            best = (q, p);
                        }
                    }
                }
            }
            let mut moved_now = false;
            if best.1 != old {
                if let Ok((plan, _)) = hmorph_tetops::plan_relocate(mesh, n, best.1) {
                    if ops.apply(mesh, &plan).is_ok() {
                        moved_now = true;
                        this_sweep += 1;
                        next.extend(nb.iter().copied().filter(|&m| mesh.node(m).tag == hmorph_topo::NodeTag::Interior));
                    }
                }
            }
            memo.set_node(mesh, n, moved_now);
        }
        moved += this_sweep;
        if this_sweep == 0 {
            break;
        }
        next.sort_unstable();
        next.dedup();
        next.retain(|&m| mesh.star(m).iter().all(|e| e.kind() == ElemKind::Tet));
        std::mem::swap(&mut nodes, &mut next);
    }
    moved
}

/// Removes slivers that flips and smoothing cannot: tets made only of surface nodes (between the
/// two diagonals of a warped quad, or across a thin part). Each gets a node inside the volume
/// next to it (the centroid of its surface faces moved inward by half its longest edge, or its
/// centroid), inserted Delaunay-style within the constraints, and kept only where the worst
/// quality of the tets it replaces rises. Returns the nodes added.
pub fn split_surface_slivers(mesh: &mut Mesh, ops: &mut TetOps, threshold: f64) -> usize {
    let mut added = 0;
    let bad: Vec<TetId> = mesh
        .tet_ids()
        .filter(|&t| mesh.tet(t).v.iter().all(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Boundary))
        .filter(|&t| tet_scaled_jacobian(&mesh.tet_points(t)) < threshold)
        .collect();
    for t in bad {
        if !mesh.tet_exists(t) || tet_scaled_jacobian(&mesh.tet_points(t)) >= threshold {
            continue;
        }
        let p = mesh.tet_points(t);
        let centroid = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        let longest =
            (0..4).flat_map(|i| (i + 1..4).map(move |j| (i, j))).map(|(i, j)| p[i].distance(p[j])).fold(0.0, f64::max);
        // The tet's faces on the surface point outward; the node goes the other way.
        let mut inward = hmorph_topo::DVec3::ZERO;
        for f in 0..4u8 {
            let tri = mesh.tet_face(t, f);
            if mesh.constraint_of_triangle(tri).is_some() {
                let q = tri.map(|n| mesh.pos(n));
                inward -= hmorph_topo::geom::triangle_normal(q[0], q[1], q[2]);
            }
        }
        let mut candidates = vec![centroid];
        if inward != hmorph_topo::DVec3::ZERO {
            let d = inward.normalize();
            candidates.insert(0, centroid + d * (0.5 * longest));
            candidates.insert(1, centroid + d * (0.25 * longest));
        }
        // First, the sliver's one edge on no surface face (a warped quad's other diagonal): its
        // shell is star-shaped from any point of the edge, so a node moved from the edge's middle
        // towards the shell's other nodes can take the whole shell as its cavity.
        if let Some(plan) = shell_fan(mesh, t) {
            if ops.apply(mesh, &plan).is_ok() {
                added += 1;
                continue;
            }
        }
        for c in candidates {
            let Ok(plan) = hmorph_tetops::plan_insert(mesh, c, t) else { continue };
            if plan.remove.contains(&t) && improves(mesh, &plan) && ops.apply(mesh, &plan).is_ok() {
                added += 1;
                break;
            }
        }
    }
    added
}

/// Offers every tet with a dihedral angle below `min_angle` (degrees) the flips of
/// [`improve_by_flips`], ranked by the smallest dihedral angle instead of the scaled Jacobian: a
/// flip is taken only where it raises the smallest dihedral angle of the tets it replaces and
/// keeps their worst scaled Jacobian above `sj_floor` or not lower. Returns the flips applied.
pub fn flip_flat_tets(mesh: &mut Mesh, ops: &mut TetOps, min_angle: f64, sj_floor: f64) -> usize {
    let bar = (min_angle.to_radians()).cos();
    let mut bad: Vec<(f64, TetId)> =
        mesh.tet_ids().map(|t| (min_dihedral_cos(&mesh.tet_points(t)), t)).filter(|&(c, _)| c > bar).collect();
    // Worst (largest cosine) first, ties by id.
    bad.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut applied = 0;
    for (_, t) in bad {
        if !mesh.tet_exists(t) || min_dihedral_cos(&mesh.tet_points(t)) <= bar {
            continue;
        }
        let mut best: Option<(f64, Plan)> = None;
        for p in flips_of(mesh, t, true) {
            let before_cos = p.remove.iter().map(|&r| min_dihedral_cos(&mesh.tet_points(r))).fold(-1.0, f64::max);
            let before_sj = worst(mesh, &p.remove);
            let after_cos = p.create.iter().map(|&c| min_dihedral_cos(&p.points(mesh, c))).fold(-1.0, f64::max);
            let after_sj = p.worst_quality(mesh);
            let ok = after_cos < before_cos - 1e-12 && (after_sj >= sj_floor || after_sj >= before_sj);
            if ok && best.as_ref().is_none_or(|(b, _)| after_cos < *b) {
                best = Some((after_cos, p));
            }
        }
        if let Some((_, p)) = best {
            if ops.apply(mesh, &p).is_ok() {
                applied += 1;
            }
        }
    }
    applied
}

/// The cosine of the smallest dihedral angle of a tet: the largest of `-n_i . n_j` over its face
/// pairs (outward unit normals). Ranks tets like the angle does, without the inverse trigonometry
/// that would dominate a pattern search.
fn min_dihedral_cos(p: &[hmorph_topo::DVec3; 4]) -> f64 {
    // Written out face by face (`TET_FACES`' order, the same arithmetic): the array `map` did
    // not inline, and this is the innermost loop of every flat-tet polish.
    let normal = |a: usize, b: usize, c: usize| (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
    let n = [normal(1, 2, 3), normal(0, 3, 2), normal(0, 1, 3), normal(0, 2, 1)];
    debug_assert_eq!(TET_FACES, [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]]);
    let mut worst = -1.0f64;
    for i in 0..4 {
        for j in i + 1..4 {
            worst = worst.max(-n[i].dot(n[j]));
        }
    }
    worst
}

/// Whether tet `p` may have a dihedral angle below `degrees`: a filter without the inverse
/// trigonometry of [`hmorph_topo::quality::tet_dihedral_angles`], true for every tet that has one
/// (its margin of half a degree is far beyond the rounding of either measure, and a face of zero
/// area passes), so filtering by it first and by the exact angle after keeps the same tets.
pub(crate) fn may_have_angle_below(p: &[hmorph_topo::DVec3; 4], degrees: f64) -> bool {
    let n = TET_FACES.map(|[a, b, c]| (p[b] - p[a]).cross(p[c] - p[a]));
    let l = n.map(|v| v.length_squared());
    if l.contains(&0.0) {
        return true;
    }
    // The dihedral angle at the edge of faces i and j is below the bar where the cosine
    // `-n_i . n_j / (|n_i| |n_j|)` is above the bar's: squared, without a root.
    if degrees + 0.5 >= 90.0 {
        // The squared test below reads only acute angles.
        return true;
    }
    let c = (degrees + 0.5).to_radians().cos();
    let c2 = c * c;
    (0..4).any(|i| {
        (i + 1..4).any(|j| {
            let d = n[i].dot(n[j]);
            d < 0.0 && d * d > c2 * l[i] * l[j]
        })
    })
}

/// A node's star read for a search over its positions (the smoothing, the flat-tet polish): its
/// tets, and their points with the place of the node among them, read from the mesh once per
/// visit or move, not once per candidate position. Reused from node to node, so the searches
/// allocate nothing.
#[derive(Clone, Debug, Default)]
pub(crate) struct Star {
    tets: Vec<TetId>,
    corners: Vec<([hmorph_topo::DVec3; 4], usize)>,
}

impl Star {
    /// Reads the star of node `n`.
    fn read(&mut self, mesh: &Mesh, n: NodeId) {
        self.tets.clear();
        self.tets.extend(mesh.tets_around(n));
        self.corners.clear();
        self.corners.extend(self.tets.iter().map(|&t| {
            let v = mesh.tet(t).v;
            (mesh.tet_points(t), v.iter().position(|&m| m == n).unwrap_or(0))
        }));
    }
}

/// The cosine of the smallest dihedral angle of the tets of `star` with its node at `p` (see
/// [`min_dihedral_cos`]; smaller is better), with their worst scaled Jacobian; `None` if a tet
/// would not be positive by the exact predicate.
fn star_angles_at(star: &Star, p: hmorph_topo::DVec3) -> Option<(f64, f64)> {
    star_angles_within(star, p, f64::INFINITY, f64::NEG_INFINITY, &mut 0)
}

/// [`star_angles_at`], giving up (`None`) as soon as one tet's min-dihedral cosine reaches
/// `cos_bar` or its scaled Jacobian falls to `sj_bar`: the pattern search's candidates that cannot
/// beat the best so far, most of them, cost a tet or two instead of the whole star.
fn star_angles_within(
    star: &Star,
    p: hmorph_topo::DVec3,
    cos_bar: f64,
    sj_bar: f64,
    first: &mut usize,
) -> Option<(f64, f64)> {
    // The tets are looked at from `first` on, round the star, and `first` is left at the one
    // that gave up: the nearby candidates of a pattern search mostly fail on the same tet, so it
    // goes first next time. The answer does not depend on the order (a maximum and a minimum).
    let corners = &star.corners;
    for k in round_from(corners.len(), *first) {
        let (mut q, i) = corners[k];
        q[i] = p;
        // Each measure is tested as soon as it is known: a tet that fails on its angle needs no
        // scaled Jacobian. The star's largest cosine reaches the bar exactly where one tet's does
        // (the largest starts at -1), so each tet is asked alone, mostly without roots.
        if cos_bar <= -1.0 || dihedral_cos_reaches(&q, cos_bar) {
            *first = k;
            return None;
        }
        if sj_at_most(&q, sj_bar) {
            *first = k;
            return None;
        }
    }
    // A candidate that passes (few do) gets both measures as [`min_dihedral_cos`] and
    // `tet_scaled_jacobian_unscaled` give them.
    let (mut cos, mut sj) = (-1.0f64, f64::INFINITY);
    for &(mut q, i) in corners {
        q[i] = p;
        cos = cos.max(min_dihedral_cos(&q));
        sj = sj.min(tet_scaled_jacobian_unscaled(&q));
        if !hmorph_topo::geom::is_positive(q[0], q[1], q[2], q[3]) {
            return None;
        }
    }
    Some((cos, sj))
}

/// How near a bar the rootless tests ([`sj_at_most`], [`dihedral_cos_reaches`]) leave the answer
/// to the measure itself: far beyond the rounding of either way of computing it (about `1e-16`).
const ROOTLESS_MARGIN: f64 = 1e-9;

/// `x |x|`: increasing, so `a <= b` exactly where `signed_square(a) <= signed_square(b)`.
fn signed_square(x: f64) -> f64 {
    x * x.abs()
}

/// Whether `tet_scaled_jacobian_unscaled(p) <= bar`, the same answer, decided where it can be
/// without its root and division: that measure is `sqrt 2 J / sqrt(L)` (`J` the Jacobian, `L` the
/// largest product of three squared edge lengths at a node) wherever `J^2 < L`, which holds for
/// every tet whose edges are not collapsed (the measure is at most 1), and `x <= c sqrt(L)`
/// exactly where `x |x| <= c |c| L`. Within [`ROOTLESS_MARGIN`] of the bar, and for any other
/// tet, it is measured as the function does.
fn sj_at_most(p: &[hmorph_topo::DVec3; 4], bar: f64) -> bool {
    if bar == f64::NEG_INFINITY {
        return false;
    }
    let e = [p[1] - p[0], p[2] - p[1], p[0] - p[2], p[3] - p[0], p[3] - p[1], p[3] - p[2]];
    let j = e[3].dot(e[2].cross(e[0]));
    let l = e.map(|v| v.length_squared());
    let largest = (l[0] * l[2] * l[3]).max(l[0] * l[1] * l[4]).max(l[1] * l[2] * l[5]).max(l[3] * l[4] * l[5]);
    if !(largest > 0.0 && largest.is_finite() && j * j < 0.9 * largest) {
        return tet_scaled_jacobian_unscaled(p) <= bar;
    }
    let c = bar / std::f64::consts::SQRT_2;
    let a = signed_square(j);
    if a < signed_square(c - ROOTLESS_MARGIN) * largest {
        return true;
    }
    if a > signed_square(c + ROOTLESS_MARGIN) * largest {
        return false;
    }
    tet_scaled_jacobian_unscaled(p) <= bar
}

/// Whether `min_dihedral_cos(p) >= bar`, the same answer, decided where it can be without the
/// four roots and divisions of the unit normals: the cosine at the edge of faces `i` and `j` is
/// `v = d / sqrt(l_i l_j)` (`d = -n_i . n_j`, `l` the squared lengths of the unnormalised
/// normals), and `v >= c` exactly where `d |d| >= c |c| l_i l_j`. A pair within
/// [`ROOTLESS_MARGIN`] of the bar, whose rounding could go either way, and a tet with a face of
/// no area or not finite (where the unit normal is zero) are measured as `min_dihedral_cos` does.
fn dihedral_cos_reaches(p: &[hmorph_topo::DVec3; 4], bar: f64) -> bool {
    if bar == f64::INFINITY {
        return false;
    }
    let cross = |a: usize, b: usize, c: usize| (p[b] - p[a]).cross(p[c] - p[a]);
    let n = [cross(1, 2, 3), cross(0, 3, 2), cross(0, 1, 3), cross(0, 2, 1)];
    let l = n.map(|v| v.length_squared());
    if !l.iter().all(|&x| x > 0.0 && x.is_finite()) {
        return min_dihedral_cos(p) >= bar;
    }
    let (hi, lo) = (signed_square(bar + ROOTLESS_MARGIN), signed_square(bar - ROOTLESS_MARGIN));
    for i in 0..4 {
        for j in i + 1..4 {
            let d = -n[i].dot(n[j]);
            let (a, ll) = (signed_square(d), l[i] * l[j]);
            if a > hi * ll {
                return true;
            }
            if a >= lo * ll {
                return min_dihedral_cos(p) >= bar;
            }
        }
    }
    false
}

/// Moves the interior nodes of each tet whose smallest dihedral angle is below `min_angle`
/// (degrees) to raise the smallest dihedral angle of their tets: a pattern search over the 26
/// lattice directions at three step lengths, the best kept, repeated while it helps. Smoothing
/// towards the centroid cannot fix these: near a curved surface the flat tet's apex is held where
/// it is by its other tets. A move is kept only where the star's worst scaled Jacobian stays above
/// `sj_floor` or does not fall. Only the neighbourhoods of the bad tets are visited, so the pass
/// costs little. Returns the moves made.
pub fn polish_flat_tets(mesh: &mut Mesh, ops: &mut TetOps, min_angle: f64, sj_floor: f64) -> usize {
    let mut nodes: Vec<NodeId> = mesh
        .tet_ids()
        .filter(|&t| may_have_angle_below(&mesh.tet_points(t), min_angle))
        .filter(|&t| hmorph_topo::quality::tet_dihedral_angles(&mesh.tet_points(t)).0 < min_angle)
        .flat_map(|t| mesh.tet(t).v)
        .filter(|&n| movable(mesh, n))
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let dirs = lattice_directions();
    let mut star = Star::default();
    nodes.into_iter().map(|n| polish_node(mesh, ops, n, Aim::Angle { sj_floor }, &dirs, &mut star)).sum()
}

/// Whether the quality pass may move node `n`: an interior node among tets only (nodes next to a
/// hex or pyramid are the front's to smooth).
fn movable(mesh: &Mesh, n: NodeId) -> bool {
    mesh.node(n).tag == hmorph_topo::NodeTag::Interior && mesh.star(n).iter().all(|e| e.kind() == ElemKind::Tet)
}

/// The 26 unit directions to the neighbours of a point in the cubic lattice.
fn lattice_directions() -> Vec<hmorph_topo::DVec3> {
    let mut dirs = Vec::with_capacity(26);
    for x in -1..=1 {
        for y in -1..=1 {
            for z in -1..=1 {
                if (x, y, z) != (0, 0, 0) {
                    dirs.push(hmorph_topo::DVec3::new(x as f64, y as f64, z as f64).normalize());
                }
            }
        }
    }
    dirs
}

/// What a pattern search of [`polish_node`] raises.
#[derive(Clone, Copy, Debug)]
enum Aim {
    /// The smallest dihedral angle of the node's tets, while their worst scaled Jacobian stays
    /// above the floor or does not fall.
    Angle { sj_floor: f64 },
    /// The smaller of the smallest dihedral angle over `angle` (degrees) and the worst scaled
    /// Jacobian over `sj`: both measures at once, each against its own goal.
    Balanced { angle: f64, sj: f64 },
}

impl Aim {
    /// The score of (largest min-dihedral cosine, worst scaled Jacobian); larger is better.
    fn score(self, (cos, sj): (f64, f64)) -> f64 {
        match self {
            Aim::Angle { .. } => -cos,
            Aim::Balanced { angle, sj: goal } => (cos.clamp(-1.0, 1.0).acos().to_degrees() / angle).min(sj / goal),
        }
    }

    /// (cosine, scaled Jacobian) bars: a candidate with a tet at or past either cannot score
    /// above `best`.
    fn bars(self, best: f64) -> (f64, f64) {
        match self {
            Aim::Angle { .. } => (-best, f64::NEG_INFINITY),
            Aim::Balanced { angle, sj } => {
                let a = best * angle;
                let cos_bar = if a >= 180.0 {
                    -1.0
                } else if a <= 0.0 {
                    f64::INFINITY
                } else {
                    a.to_radians().cos()
                };
                (cos_bar, best * sj)
            }
        }
    }

    /// Whether `cand` may replace the current position `now` at all.
    fn allows(self, now: (f64, f64), cand: (f64, f64)) -> bool {
        match self {
            Aim::Angle { sj_floor } => cand.1 >= sj_floor || cand.1 >= now.1,
            Aim::Balanced { .. } => true,
        }
    }
}

/// The most moves of one [`polish_node`].
const POLISH_MOVES: usize = 8;

/// The pattern search of [`polish_flat_tets`] on one node: up to [`POLISH_MOVES`] moves, each
/// the best of `dirs` at three step lengths for `aim`. Returns the moves made.
fn polish_node(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    n: NodeId,
    aim: Aim,
    dirs: &[hmorph_topo::DVec3],
    star: &mut Star,
) -> usize {
    let mut moves = 0;
    for _ in 0..POLISH_MOVES {
        star.read(mesh, n);
        let old = mesh.pos(n);
        let Some(now) = star_angles_at(star, old) else { break };
        let h = star
            .tets
            .iter()
            .flat_map(|&t| mesh.tet(t).v)
            .filter(|&m| m != n)
            .map(|m| mesh.pos(m).distance(old))
            .fold(f64::INFINITY, f64::min);
        let mut best = (aim.score(now), old);
        let mut first = 0;
        // The bars change only with the best score (and cost a cosine each).
        let (mut cos_bar, mut sj_bar) = aim.bars(best.0);
        for step in [0.25, 0.1, 0.04] {
            for &d in dirs {
                let p = old + d * (step * h);
                if let Some(cand) = star_angles_within(star, p, cos_bar, sj_bar, &mut first) {
                    let score = aim.score(cand);
                    if score > best.0 + 1e-12 && aim.allows(now, cand) {
                        best = (score, p);
                        (cos_bar, sj_bar) = aim.bars(best.0);
                    }
                }
            }
        }
        if best.1 == old {
            break;
        }
        match hmorph_tetops::plan_relocate(mesh, n, best.1) {
            Ok((plan, _)) if ops.apply(mesh, &plan).is_ok() => moves += 1,
            _ => break,
        }
    }
    moves
}

/// The largest [`min_dihedral_cos`] and the smallest scaled Jacobian of `tets`.
fn angles_of(mesh: &Mesh, tets: impl IntoIterator<Item = TetId>) -> (f64, f64) {
    tets.into_iter().fold((-1.0f64, f64::INFINITY), |(c, s), t| {
        let p = mesh.tet_points(t);
        (c.max(min_dihedral_cos(&p)), s.min(tet_scaled_jacobian_unscaled(&p)))
    })
}

/// The centre of the sphere through a tet's four corners, if the tet is not flat.
/// Where a new node might fatten flat tet `t`: its centroid, its circumcentre (when near), and
/// for each face the apex of the regular tet on that face, on either side.
fn flat_tet_candidates(p: &[hmorph_topo::DVec3; 4]) -> Vec<hmorph_topo::DVec3> {
    let centroid = (p[0] + p[1] + p[2] + p[3]) / 4.0;
    let mut out = vec![centroid];
    // (A nearly flat tet's centre is far off, or not finite: the distance test drops it.)
    out.extend(
        crate::refine::circumcentre(*p)
            .map(|(c, _)| c)
            .filter(|c| c.distance(centroid) < 2.0 * p[0].distance(centroid).max(1e-300)),
    );
    for [a, b, c] in TET_FACES {
        let (a, b, c) = (p[a], p[b], p[c]);
        let normal = hmorph_topo::geom::triangle_normal(a, b, c);
        if normal == hmorph_topo::DVec3::ZERO {
            continue;
        }
        let edge = (a.distance(b) + b.distance(c) + c.distance(a)) / 3.0;
        let mid = (a + b + c) / 3.0;
        let height = edge * (2.0f64 / 3.0).sqrt();
        out.push(mid - normal * height);
        out.push(mid + normal * height);
    }
    out
}

/// Tries, for each tet with a dihedral angle still below `min_angle` (degrees) after the polish,
/// a new interior node at each of `flat_tet_candidates`, inserted Delaunay-style within the
/// constraints and then polished together with the tet's own interior nodes. The polish alone
/// stops where a flat tet's apex is held by its other tets (a chord triangle of three surface
/// nodes and one interior node); a node next to it gives the apex new tets to move against. Each
/// try runs inside a checkpoint and is measured on every tet it touched (the cavity and the stars
/// of the moved nodes, before and after) by the smaller of (smallest dihedral angle / `min_angle`)
/// and (worst scaled Jacobian / `sj_goal`): the best try that raises it is kept, every other is
/// rolled back exactly, counters included. Returns the nodes added.
pub fn insert_at_flat_tets(mesh: &mut Mesh, ops: &mut TetOps, min_angle: f64, sj_goal: f64) -> usize {
    let all: Vec<TetId> = mesh.tet_ids().collect();
    insert_at_flat_tets_among(mesh, ops, min_angle, sj_goal, &all)
}

/// [`insert_at_flat_tets`], and where no point helps a flat tet of surface nodes only, the fans
/// of the shell of its edge on no surface face from points between that edge's middle and the
/// shell's other nodes, each polished and judged like the points. A cap of four surface nodes
/// over the edge between two surface triangles has no node the polish may move, and the Delaunay
/// cavities of the points next to it need not reach it where flips have left the mesh
/// non-Delaunay; such a fan takes it whole. For the tet stage on its own: in the pipeline (the
/// front's tet mesh, the pyramid stage) it cost the final hex share of cube_cyls_qs 0.26 points
/// (0.09) over 36 tet meshes, so those keep [`insert_at_flat_tets`].
pub fn insert_at_flat_tets_or_fans(mesh: &mut Mesh, ops: &mut TetOps, min_angle: f64, sj_goal: f64) -> usize {
    let all: Vec<TetId> = mesh.tet_ids().collect();
    insert_flat(mesh, ops, min_angle, sj_goal, &all, true)
}

/// [`insert_at_flat_tets`] for the flat tets among `tets` only (those that still exist): for a
/// caller that changed one region and knows the flat tets elsewhere were tried already.
pub fn insert_at_flat_tets_among(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    min_angle: f64,
    sj_goal: f64,
    tets: &[TetId],
) -> usize {
    insert_flat(mesh, ops, min_angle, sj_goal, tets, false)
}

/// What a try of [`insert_at_flat_tets_guarded`] must also keep, beyond the tets' angles and
/// scaled Jacobian. A try replaces tets and moves nodes: every tet it changes is, before it, one
/// it replaces or one at a node it polishes, and after it, one at its new node or at a node it
/// polished. The guard is shown the first set before the try and the second after it, and says
/// whether the try may stand.
pub trait FlatTetGuard {
    /// Notes what matters at `tets` (ascending, distinct) on the mesh before a try.
    fn before(&mut self, mesh: &Mesh, tets: &[TetId]);
    /// Whether the try, whose result `mesh` now is, may stand; `tets` (ascending, distinct) are
    /// the tets at the nodes it added and polished.
    fn allows(&mut self, mesh: &Mesh, tets: &[TetId]) -> bool;
}

/// [`insert_at_flat_tets_among`], where a try is also refused (rolled back, as one that does not
/// improve) if it lowers `guard` over the nodes it changes. For a caller whose own goal the tets'
/// angles and scaled Jacobian do not see: the pyramid stage's room over the quads still facing
/// tets, which a node put next to a flat tet on such a quad can take away.
pub fn insert_at_flat_tets_guarded(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    min_angle: f64,
    sj_goal: f64,
    tets: &[TetId],
    guard: &mut dyn FlatTetGuard,
) -> usize {
    insert_flat_with(mesh, ops, min_angle, sj_goal, tets, false, Some(guard))
}

/// The pass of [`insert_at_flat_tets_among`], with `fans` as in [`insert_at_flat_tets_or_fans`].
fn insert_flat(mesh: &mut Mesh, ops: &mut TetOps, min_angle: f64, sj_goal: f64, tets: &[TetId], fans: bool) -> usize {
    insert_flat_with(mesh, ops, min_angle, sj_goal, tets, fans, None)
}

/// [`insert_flat`] with the guard of [`insert_at_flat_tets_guarded`], if any.
fn insert_flat_with<'g>(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    min_angle: f64,
    sj_goal: f64,
    tets: &[TetId],
    fans: bool,
    mut guard: Option<&mut (dyn FlatTetGuard + 'g)>,
) -> usize {
    let bar = min_angle.to_radians().cos();
    let mut bad: Vec<(f64, TetId)> = tets
        .iter()
        .filter(|&&t| mesh.tet_exists(t))
        .map(|&t| (min_dihedral_cos(&mesh.tet_points(t)), t))
        .filter(|&(c, _)| c > bar)
        .collect();
    bad.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let dirs = lattice_directions();
    let aim = Aim::Balanced { angle: min_angle, sj: sj_goal };
    let mut star = Star::default();
    let mut added = 0;
    for (_, t) in bad {
        if !mesh.tet_exists(t) || min_dihedral_cos(&mesh.tet_points(t)) <= bar {
            continue;
        }
        let own: Vec<NodeId> = mesh.tet(t).v.into_iter().filter(|&n| movable(mesh, n)).collect();
        let mut best: Option<(f64, usize)> = None;
        let mut candidates: Vec<Place> =
            flat_tet_candidates(&mesh.tet_points(t)).into_iter().map(Place::Point).collect();
        let mut kept = false;
        // The points first; where none helps a flat tet of surface nodes, the fans of its free
        // edge's shell.
        let mut from = 0;
        for round in 0..2 {
            if round == 1 {
                if !fans || kept || best.is_some() {
                    break;
                }
                from = candidates.len();
                candidates.extend(shell_fans(mesh, t));
            }
            for (k, c) in candidates.iter().enumerate().skip(from) {
                // A try that meets both goals ends the search, so it is kept on the spot rather
                // than rolled back and made again (the same mesh: a try is a function of the
                // mesh, and a rollback restores it exactly).
                if let Some((score, k_kept)) =
                    try_flat_tet_node(mesh, ops, t, c, &own, aim, &dirs, &mut star, Keep::IfDone, guard.as_deref_mut())
                {
                    if k_kept {
                        kept = true;
                        break;
                    }
                    if best.is_none_or(|(b, _)| score > b) {
                        best = Some((score, k));
                    }
                }
            }
        }
        if kept {
            added += 1;
        } else if let Some((_, k)) = best {
            let again = guard.as_deref_mut();
            if try_flat_tet_node(mesh, ops, t, &candidates[k], &own, aim, &dirs, &mut star, Keep::Always, again)
                .is_some()
            {
                added += 1;
            }
        }
    }
    added
}

/// Where a try of [`insert_at_flat_tets`] puts its node: at a point, inserted Delaunay-style, or
/// as the apex of a fan of given tets.
#[derive(Clone, Debug)]
enum Place {
    Point(hmorph_topo::DVec3),
    Fan(Plan),
}

/// For a flat tet of surface nodes only, the fans of the shell of its edge on no constrained
/// face (see [`insert_at_flat_tets_or_fans`]; [`split_surface_slivers`] makes them alike).
fn shell_fans(mesh: &Mesh, t: TetId) -> Vec<Place> {
    if !mesh.tet(t).v.iter().all(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Boundary) {
        return Vec::new();
    }
    free_edge_fans(mesh, t).into_iter().map(Place::Fan).collect()
}

/// When a try of [`insert_at_flat_tets`] that improves is kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Keep {
    /// Always.
    Always,
    /// When it meets both goals (a score of at least 1).
    IfDone,
}

/// One try of [`insert_at_flat_tets`]: the new node at `c`, then the polish of it and of `own`.
/// Returns the try's score and whether it was kept, if the try is an improvement (and lowers
/// `guard`, if any, nowhere); kept as `keep` says, otherwise (and whenever it is no improvement)
/// rolled back, counters included.
#[allow(clippy::too_many_arguments)]
fn try_flat_tet_node<'g>(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    t: TetId,
    place: &Place,
    own: &[NodeId],
    aim: Aim,
    dirs: &[hmorph_topo::DVec3],
    star: &mut Star,
    keep: Keep,
    mut guard: Option<&mut (dyn FlatTetGuard + 'g)>,
) -> Option<(f64, bool)> {
    let plan = match place {
        Place::Point(c) => {
            let hint = match hmorph_tetops::locate_by_walk(mesh, *c, t).ok()? {
                hmorph_tetops::Location::Tet(u) => u,
                hmorph_tetops::Location::Node(_) => return None,
            };
            hmorph_tetops::plan_insert(mesh, *c, hint).ok()?
        }
        Place::Fan(plan) => plan.clone(),
    };
    if own.is_empty() && !plan.remove.contains(&t) {
        return None;
    }
    let mut region: Vec<TetId> = plan.remove.clone();
    for &n in own {
        region.extend(mesh.tets_around(n));
    }
    region.sort_unstable();
    region.dedup();
    let before = angles_of(mesh, region.iter().copied());
    if let Some(g) = guard.as_deref_mut() {
        g.before(mesh, &region);
    }
    let counters = ops.counters;
    let cp = mesh.checkpoint();
    let Ok(change) = ops.apply(mesh, &plan) else {
        mesh.rollback(cp);
        ops.counters = counters;
        return None;
    };
    let Some(new) = change.new_node else {
        mesh.rollback(cp);
        ops.counters = counters;
        return None;
    };
    // Two rounds over the new node and the flat tet's own. A search that stopped short of its
    // move limit found no better position (or none it could move to), and nothing but these
    // searches moves a node here: such a node is searched again only if a node moved since.
    let mut moves = 0usize;
    // The new node and at most the flat tet's four.
    let mut settled: [Option<usize>; 5] = [None; 5];
    for _ in 0..2 {
        for (i, &n) in std::iter::once(&new).chain(own).enumerate() {
            if settled[i] == Some(moves) {
                continue;
            }
            let m = polish_node(mesh, ops, n, aim, dirs, star);
            moves += m;
            settled[i] = (m < POLISH_MOVES).then_some(moves);
        }
    }
    let mut after: Vec<TetId> = mesh.tets_around(new).collect();
    for &n in own {
        after.extend(mesh.tets_around(n));
    }
    after.sort_unstable();
    after.dedup();
    let now = angles_of(mesh, after.iter().copied());
    let score = aim.score(now);
    let guarded = guard.is_none_or(|g| g.allows(mesh, &after));
    let better = guarded && score > aim.score(before) + 1e-9;
    let keep = better && (keep == Keep::Always || score >= 1.0);
    if keep {
        mesh.commit(cp);
    } else {
        mesh.rollback(cp);
        ops.counters = counters;
    }
    better.then_some((score, keep))
}

/// The best improving fan, from a new node, of the shell of sliver `t`'s edge that lies on none of
/// its constrained faces (the first of the best, in [`free_edge_fans`]' order).
fn shell_fan(mesh: &Mesh, t: TetId) -> Option<Plan> {
    let mut best: Option<(f64, Plan)> = None;
    for plan in free_edge_fans(mesh, t) {
        if !improves(mesh, &plan) {
            continue;
        }
        let q = plan.worst_quality(mesh);
        if best.as_ref().is_none_or(|(b, _)| q > *b) {
            best = Some((q, plan));
        }
    }
    best.map(|(_, p)| p)
}

/// The fans of the shell of tet `t`'s first edge (in [`TET_EDGES`] order) that lies on none of
/// its constrained faces, from points between that edge's middle and the centroid of the shell's
/// other nodes, at 0.5, 0.35, 0.2, 0.1 and 0.05 of the way (those [`Plan::fan`] accepts); none
/// where every edge is on such a face or the shell is open. The shell is star-shaped from points
/// of the edge, so from points near it too, and a fan takes the tet whole.
fn free_edge_fans(mesh: &Mesh, t: TetId) -> Vec<Plan> {
    let v = mesh.tet(t).v;
    let on_surface = |a: NodeId, b: NodeId| {
        (0..4u8).any(|f| {
            let tri = mesh.tet_face(t, f);
            tri.contains(&a) && tri.contains(&b) && mesh.constraint_of_triangle(tri).is_some()
        })
    };
    let Some([i, j]) = TET_EDGES.into_iter().find(|&[i, j]| !on_surface(v[i], v[j])) else { return Vec::new() };
    let (e0, e1) = (v[i], v[j]);
    let Some(shell) = mesh.shell(e0, e1).filter(|s| s.closed) else { return Vec::new() };
    let others: Vec<NodeId> = shell.ring.iter().copied().filter(|&n| !v.contains(&n)).collect();
    if others.is_empty() {
        return Vec::new();
    }
    let mid = (mesh.pos(e0) + mesh.pos(e1)) * 0.5;
    let c = others.iter().map(|&n| mesh.pos(n)).sum::<hmorph_topo::DVec3>() / others.len() as f64;
    [0.5, 0.35, 0.2, 0.1, 0.05].into_iter().filter_map(|w| Plan::fan(mesh, &shell.tets, mid.lerp(c, w)).ok()).collect()
}

/// The unit direction that moves node `n` away from the plane of the face opposite it in its
/// worst tet.
fn away_from_worst(mesh: &Mesh, star: &[TetId], n: NodeId) -> Option<hmorph_topo::DVec3> {
    let worst = star
        .iter()
        .map(|&t| (tet_scaled_jacobian(&mesh.tet_points(t)), t))
        .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))?
        .1;
    let v = mesh.tet(worst).v;
    let i = v.iter().position(|&x| x == n)?;
    let [a, b, c] = mesh.tet_face(worst, i as u8).map(|m| mesh.pos(m));
    // The face is outward from the tet, so the node lies behind it: away is against its normal.
    let normal = hmorph_topo::geom::triangle_normal(a, b, c);
    (normal != hmorph_topo::DVec3::ZERO).then_some(-normal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::build::kuhn_grid;
    use hmorph_topo::DVec3;

    /// What `try_flat_tet_node` relies on to skip a search: a [`polish_node`] that stopped short
    /// of [`POLISH_MOVES`] has found its node's best position, so the same search on the same
    /// mesh moves nothing and changes nothing. Checked on every interior node of a grid whose
    /// interior nodes were pushed about (flat and sliver tets among them), for both aims.
    #[test]
    fn a_polish_that_stopped_short_of_its_move_limit_moves_nothing_the_second_time() {
        let mut mesh = kuhn_grid(5);
        let mut ops = TetOps::default();
        let interior: Vec<NodeId> =
            mesh.node_ids().filter(|&n| mesh.node(n).tag == hmorph_topo::NodeTag::Interior).collect();
        // A deterministic push of each interior node, as far as its tets stay positive.
        for (i, &n) in interior.iter().enumerate() {
            let k = i as f64;
            let d = DVec3::new((k * 1.7).sin(), (k * 2.3).cos(), (k * 0.9).sin()) * 0.45;
            if let Ok((plan, _)) = hmorph_tetops::plan_relocate(&mesh, n, mesh.pos(n) + d) {
                ops.apply(&mut mesh, &plan).unwrap();
            }
        }
        let dirs = lattice_directions();
        let mut star = Star::default();
        let (mut moved, mut checked) = (0, 0);
        for aim in [Aim::Angle { sj_floor: 0.2 }, Aim::Balanced { angle: 12.0, sj: 0.02 }] {
            let mut m = mesh.clone();
            for &n in &interior {
                let first = polish_node(&mut m, &mut ops, n, aim, &dirs, &mut star);
                moved += first;
                if first < POLISH_MOVES {
                    let before = m.clone();
                    assert_eq!(polish_node(&mut m, &mut ops, n, aim, &dirs, &mut star), 0, "node {n} moved again");
                    assert!(m == before, "node {n}: the second search changed the mesh");
                    checked += 1;
                }
            }
        }
        assert!(moved > 20 && checked > 50, "too little to check: {moved} moves, {checked} nodes");
    }

    proptest::proptest! {
        /// The rootless tests of the pattern search give `min_dihedral_cos(p) >= bar` and
        /// `tet_scaled_jacobian_unscaled(p) <= bar` on every tet, flat, inverted and degenerate
        /// ones included, for bars at the tet's own value, one rounding step either side of it,
        /// and anywhere in [-1.2, 1.2].
        #[test]
        fn the_rootless_tests_answer_as_the_measures_do(
            coords in proptest::collection::vec(-1.0f64..1.0, 12),
            squash in 0usize..4,
            far in -1.2f64..1.2,
        ) {
            let mut p = [DVec3::ZERO; 4];
            for (i, q) in p.iter_mut().enumerate() {
                *q = DVec3::new(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
            }
            // Flat and degenerate tets: a node pulled into the plane of the others, or onto one.
            match squash {
                1 => p[3] = (p[0] + p[1] + p[2]) / 3.0 + (p[3] - p[0]) * 1e-7,
                2 => p[3] = p[0] * 0.5 + p[1] * 0.5,
                3 => p[3] = p[2],
                _ => {}
            }
            // The two floating-point neighbours of `x` (of a zero, the smallest numbers either side).
            let neighbours = |x: f64| {
                if x == 0.0 {
                    [f64::from_bits(1), -f64::from_bits(1)]
                } else {
                    [f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits() - 1)]
                }
            };
            let c = min_dihedral_cos(&p);
            let [up, down] = neighbours(c);
            for bar in [c, up, down, c + 1e-8, c - 1e-8, far, 0.0, f64::INFINITY] {
                proptest::prop_assert_eq!(dihedral_cos_reaches(&p, bar), c >= bar, "bar {}", bar);
            }
            let sj = tet_scaled_jacobian_unscaled(&p);
            let [up, down] = neighbours(sj);
            for bar in [sj, up, down, sj + 1e-8, sj - 1e-8, far, 0.0, f64::NEG_INFINITY] {
                proptest::prop_assert_eq!(sj_at_most(&p, bar), sj <= bar, "scaled Jacobian bar {}", bar);
            }
        }
    }
}
