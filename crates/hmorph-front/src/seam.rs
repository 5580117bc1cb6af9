//! Seams (3.12): two live fronts that meet at an angle below `FrontOptions::seam_angle` are
//! merged, so that the hexes behind them share a face instead of leaving a sliver of tets between
//! them that no hex could fill.
//!
//! - **Case 2** (Figure 8b): the fronts share two edges, `A-B` and `B-C`; their fourth nodes `E`
//!   (of the first) and `F` differ. The triangles `E-F-C` and `E-F-A` are recovered, the tets of
//!   the region `E-F-A-B-C` (bounded by the two fronts and those triangles) are deleted, and the
//!   edge `E-F` is collapsed: the tets still on it go, `F` becomes `E` in every other element
//!   (hexes included), and `E` takes the position (midpoint, `E` or `F`) that keeps every element
//!   around it positive with the best worst quality. The two quads are then one face of two hexes.
//! - **Case 1** (Figure 8a): the fronts share only `A-B`. At the end where the fronts' next nodes
//!   `C` and `D` are closer, edge `C-D` and triangle `B-C-D` are recovered and `C-D` is collapsed
//!   the same way; the fronts then share two edges and case 2 finishes the seam. Where that
//!   fails, the whole seam is tried again from the other end.
//!
//! No transformation moves input and pinned nodes, so a merge whose two nodes are both such is refused. A seam is
//! all or nothing: the caller runs it in a mesh checkpoint and rolls back on any refusal, and the
//! front store is only changed from the returned [`SeamDone`]. Recovery here adds no Steiner point
//! (one would sit in the region that collapses).
//!
//! Volume bookkeeping (docs/front.md): the merged face becomes a face shared by two hexes, whose
//! volumes use their own five-tet splits; the seam is only made where both quads already split on
//! the diagonal through `B`, which after the merge is the same diagonal, so the hexes agree on the
//! face whatever the smoothing does to it later.

use crate::front::FrontId;
use crate::hexform::flood;
use crate::proto::diagonal_edge;
use crate::store::{front_constraint, is_front_constraint, Fronts};
use hmorph_recover::{recover_edge, recover_triangle, RecoveryOptions};
use hmorph_tetops::TetOps;
use hmorph_topo::geom::{orient3d, Diagonal};
use hmorph_topo::mesh::*;
use hmorph_topo::quality::{
    hex_scaled_jacobian, hex_volume, pyramid_scaled_jacobian, pyramid_volume, tet_scaled_jacobian, tet_volume,
};
use hmorph_topo::{DVec3, Mesh};
use serde::{Deserialize, Serialize};

/// Why a seam backed off (the mesh is then rolled back by the caller).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SeamRefusal {
    /// The fronts do not share the edges either case needs.
    Shape,
    /// Both nodes to merge are fixed (input or pinned nodes), which no merge may move.
    FixedNodes,
    /// The quads split on diagonals that would differ once merged, so the hexes on the two sides
    /// of the merged face would measure it differently, and the face could not be made planar
    /// (its three shared nodes are collinear, or the kept node is fixed and cannot go onto their
    /// plane).
    Diagonal,
    /// The edge or a triangle closing the region between the fronts could not be recovered.
    Recovery,
    /// The tets between the fronts and the recovered triangles do not form a closed region.
    Region,
    /// No position of the merged node keeps every element around it positive (hexes: scaled
    /// Jacobian above `SEAM_HEX_FLOOR`).
    Inverted,
    /// The merge would glue elements or faces together (the link condition), or leave a tet face
    /// open, or the elements around the merged node would not fill the space they filled before.
    Topology,
    /// The merged node would lie in a region kept free of hexes (`Advancer::keep_out`).
    KeptOut,
}

/// The least hex scaled Jacobian a seam may leave at the merged node: the front's own bar for a
/// new hex (`FrontOptions::min_hex_quality`'s default). At 0.05 a seam may leave a hex far below
/// what the front accepts for one it forms: 0.07 on cube_cyls_fine in a trial that gave refused
/// seams more tries.
pub const SEAM_HEX_FLOOR: f64 = 0.2;

/// Most tets the region between two fronts may hold.
pub const MAX_SEAM_REGION: usize = 64;

/// What a committed seam changed, for the front store.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SeamDone {
    /// The node every merge kept (the last merge's, for case 1 then 2).
    pub keep: NodeId,
    /// Nodes that stay and may have moved (the kept nodes).
    pub moved: Vec<NodeId>,
    /// The fronts that are now faces between two hexes: the seamed two, and any other pair whose
    /// gap the collapse closed.
    pub consumed: Vec<FrontId>,
    /// Live fronts whose quad was renamed by a merge: (front, quad, constraint).
    pub renamed: Vec<(FrontId, [NodeId; 4], ConstraintId)>,
    /// Whether case 1 came first.
    pub case1: bool,
    /// Whether the two quads split on different diagonals, so the merged face was made planar
    /// and its nodes pinned.
    pub planar: bool,
}

/// The fronts as the seam sees them: the store's quads, with the renames of this seam on top.
struct View<'a> {
    fronts: &'a Fronts,
    renamed: Vec<(FrontId, [NodeId; 4], ConstraintId)>,
    /// Fronts being consumed: no longer renamed.
    consumed: Vec<FrontId>,
}

impl View<'_> {
    fn quad(&self, f: FrontId) -> Option<([NodeId; 4], ConstraintId)> {
        if let Some(&(_, q, c)) = self.renamed.iter().find(|r| r.0 == f) {
            return Some((q, c));
        }
        self.fronts.get(f).map(|fr| (fr.quad, fr.constraint))
    }

    /// Live fronts whose current quad has node `n`.
    fn at(&self, n: NodeId) -> Vec<FrontId> {
        let mut out: Vec<FrontId> = self.fronts.at_node(n).to_vec();
        out.extend(self.renamed.iter().map(|r| r.0));
        out.sort_unstable();
        out.dedup();
        out.retain(|&f| !self.consumed.contains(&f) && self.quad(f).is_some_and(|(q, _)| q.contains(&n)));
        out
    }

    fn set(&mut self, f: FrontId, q: [NodeId; 4], c: ConstraintId) {
        self.renamed.retain(|r| r.0 != f);
        self.renamed.push((f, q, c));
    }

    /// The record of a committed merge for the front store: the consumed fronts, and the renames
    /// of the fronts that stay.
    fn into_done(self, keep: NodeId, moved: Vec<NodeId>, case1: bool, planar: bool) -> SeamDone {
        let consumed = self.consumed;
        let renamed = self.renamed.into_iter().filter(|r| !consumed.contains(&r.0)).collect();
        SeamDone { keep, moved, consumed, renamed, case1, planar }
    }
}

fn options() -> RecoveryOptions {
    RecoveryOptions { max_steiner: 0, ..crate::faces::recovery_options() }
}

fn fixed(mesh: &Mesh, n: NodeId) -> bool {
    !mesh.node(n).tag.is_movable()
}

/// Runs the seam of live fronts `f` and `g`, which meet along edge `i` of `f`
/// (`quad[i]-quad[i+1]`), inside the caller's checkpoint. On `Err` the mesh is part-way and must
/// be rolled back.
pub fn seam(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    fronts: &Fronts,
    f: FrontId,
    g: FrontId,
    i: usize,
) -> Result<SeamDone, SeamRefusal> {
    let view = View { fronts, renamed: Vec::new(), consumed: Vec::new() };
    let (fq, _) = view.quad(f).ok_or(SeamRefusal::Shape)?;
    let (gq, _) = view.quad(g).ok_or(SeamRefusal::Shape)?;
    let shared = fq.iter().filter(|n| gq.contains(n)).count();
    match shared {
        3 => finish(mesh, ops, view, f, g, Vec::new(), false),
        2 => {
            let (a, b) = (fq[i % 4], fq[(i + 1) % 4]);
            let j = (0..4).find(|&j| gq[j] == b && gq[(j + 1) % 4] == a).ok_or(SeamRefusal::Shape)?;
            // At B: C follows B in f, D precedes B in g. At A: the same the other way round.
            let at_b = (fq[(i + 2) % 4], gq[(j + 3) % 4], b);
            let at_a = (fq[(i + 3) % 4], gq[(j + 2) % 4], a);
            let d = |(c, d, _): (NodeId, NodeId, NodeId)| mesh.pos(c).distance_squared(mesh.pos(d));
            let ends = if d(at_a) < d(at_b) { [at_a, at_b] } else { [at_b, at_a] };
            // The end where the fronts are closer first; where the seam cannot be made from there
            // (most often a hex beyond that end has both nodes to merge), from the other end, each
            // in its own checkpoint.
            let mut first = None;
            for (c, d, pivot) in ends {
                let cp = mesh.checkpoint();
                let counters = ops.counters;
                let mut view = View { fronts, renamed: Vec::new(), consumed: Vec::new() };
                let tried = pick(mesh, c, d).and_then(|(keep, gone)| {
                    recover(mesh, ops, keep, gone, &[[pivot, c, d]])?;
                    merge(mesh, ops, &mut view, gone, keep, &[], Placement::ANYWHERE)?;
                    finish(mesh, ops, view, f, g, vec![keep], true)
                });
                match tried {
                    Ok(done) => {
                        mesh.commit(cp);
                        return Ok(done);
                    }
                    Err(why) => {
                        mesh.rollback(cp);
                        ops.counters = counters;
                        first.get_or_insert(why);
                    }
                }
            }
            Err(first.unwrap_or(SeamRefusal::Shape))
        }
        _ => Err(SeamRefusal::Shape),
    }
}

/// Merges `x` and `y`, the two top nodes that two side fronts of one proto-hex give its base
/// corner `corner` (a topology conflict of step 6b): edge `x-y` and triangle `corner-x-y` are
/// recovered and `x-y` is collapsed as in case 1, so that the two side fronts then share the
/// edge from `corner` and the proto-hex can take both. Inside the caller's checkpoint; on `Err`
/// the mesh is part-way and must be rolled back.
pub fn merge_tops(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    fronts: &Fronts,
    corner: NodeId,
    x: NodeId,
    y: NodeId,
) -> Result<SeamDone, SeamRefusal> {
    // Only between nodes that may move: merging onto an input (or pinned) node pulls hex faces
    // onto the surface beside it, as a seam with an input quad does (see `Advancer::queue_seams`).
    if fixed(mesh, x) || fixed(mesh, y) {
        return Err(SeamRefusal::FixedNodes);
    }
    let mut view = View { fronts, renamed: Vec::new(), consumed: Vec::new() };
    // Both movable: `x` stays (as `pick` would choose).
    recover(mesh, ops, x, y, &[[corner, x, y]])?;
    merge(mesh, ops, &mut view, y, x, &[], Placement::ANYWHERE)?;
    Ok(view.into_done(x, vec![x], false, false))
}

/// Case 2 on the fronts as `view` has them now, and the seam's record.
fn finish(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    mut view: View,
    f: FrontId,
    g: FrontId,
    mut moved: Vec<NodeId>,
    case1: bool,
) -> Result<SeamDone, SeamRefusal> {
    let (keep, planar) = case2(mesh, ops, &mut view, f, g)?;
    moved.push(keep);
    moved.sort_unstable();
    moved.dedup();
    Ok(view.into_done(keep, moved, case1, planar))
}

/// Which of `x`, `y` stays: a fixed (input or pinned) node if there is one (it cannot move),
/// else `x`.
fn pick(mesh: &Mesh, x: NodeId, y: NodeId) -> Result<(NodeId, NodeId), SeamRefusal> {
    match (fixed(mesh, x), fixed(mesh, y)) {
        (true, true) => Err(SeamRefusal::FixedNodes),
        (false, true) => Ok((y, x)),
        _ => Ok((x, y)),
    }
}

/// Recovers edge `a-b` and then `tris` (flips and perturbations only).
fn recover(mesh: &mut Mesh, ops: &mut TetOps, a: NodeId, b: NodeId, tris: &[[NodeId; 3]]) -> Result<(), SeamRefusal> {
    let opts = options();
    recover_edge(mesh, ops, a, b, DVec3::ZERO, &opts).map_err(|_| SeamRefusal::Recovery)?;
    for &t in tris {
        recover_triangle(mesh, ops, t, DVec3::ZERO, &opts).map_err(|_| SeamRefusal::Recovery)?;
    }
    let ok = mesh.tet_edge_exists(a, b) && tris.iter().all(|&t| mesh.triangle_exists(t));
    ok.then_some(()).ok_or(SeamRefusal::Recovery)
}

/// Case 2 on the current quads of `f` and `g`; returns the kept node, and whether the merged
/// face was made planar (the quads split on different diagonals).
fn case2(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    view: &mut View,
    f: FrontId,
    g: FrontId,
) -> Result<(NodeId, bool), SeamRefusal> {
    let (fq, fc) = view.quad(f).ok_or(SeamRefusal::Shape)?;
    let (gq, gc) = view.quad(g).ok_or(SeamRefusal::Shape)?;
    let e = *fq.iter().find(|n| !gq.contains(n)).ok_or(SeamRefusal::Shape)?;
    let x = *gq.iter().find(|n| !fq.contains(n)).ok_or(SeamRefusal::Shape)?;
    if fq.iter().filter(|n| gq.contains(n)).count() != 3 {
        return Err(SeamRefusal::Shape);
    }
    let k = fq.iter().position(|&n| n == e).ok_or(SeamRefusal::Shape)?;
    let (c, b, a) = (fq[(k + 1) % 4], fq[(k + 2) % 4], fq[(k + 3) % 4]);
    // g runs the shared edges the other way: x, a, b, c.
    let kx = gq.iter().position(|&n| n == x).ok_or(SeamRefusal::Shape)?;
    if [gq[(kx + 1) % 4], gq[(kx + 2) % 4], gq[(kx + 3) % 4]] != [a, b, c] {
        return Err(SeamRefusal::Shape);
    }
    let fd = diagonal_edge(fq, mesh.constraint(fc).diagonal);
    let gd = diagonal_edge(gq, mesh.constraint(gc).diagonal);
    // Split on different diagonals (one through `b`, the other not: both off it would be one
    // triangle with a hex on each side), the two hexes would measure the merged face on
    // different splits, which hold the same volume only if it is planar: the kept node then goes
    // onto the plane of `a b c`, and the face's nodes are pinned.
    let mismatch = !fd.contains(&b) || !gd.contains(&b);
    let plane = if mismatch {
        let pa = mesh.pos(a);
        let n = hmorph_topo::geom::triangle_normal(pa, mesh.pos(b), mesh.pos(c));
        if n == DVec3::ZERO {
            return Err(SeamRefusal::Diagonal);
        }
        Some((pa, n))
    } else {
        None
    };
    let (keep, gone) = pick(mesh, e, x)?;
    recover(mesh, ops, e, x, &[[e, x, c], [e, x, a]])?;
    // The region's faces, outward: the fronts' triangles reversed (they look into the region),
    // and the recovered two, which run `e -> c` and `a -> e` as the outward faces beside them do
    // (f has `e -> c` and `a -> e`; its reversed triangles run them the other way).
    let mut tris: Vec<[NodeId; 3]> = Vec::with_capacity(6);
    for (q, cid) in [(fq, fc), (gq, gc)] {
        tris.extend(mesh.constraint(cid).diagonal.triangles(q).map(|t| [t[0], t[2], t[1]]));
    }
    tris.extend([[e, c, x], [a, e, x]]);
    let region = flood(mesh, &tris, 0, MAX_SEAM_REGION).map_err(|_| SeamRefusal::Region)?;
    // The two quads become one face between two hexes: their front constraints go (an input quad
    // keeps its own, and the other quad merges onto it).
    for c in [fc, gc] {
        if is_front_constraint(mesh, c) {
            mesh.remove_constraint(c);
        }
    }
    view.consumed.extend([f, g]);
    merge(mesh, ops, view, gone, keep, &region, Placement { may_open: true, plane })?;
    if plane.is_some() {
        // The two hexes split the merged face on different diagonals: it holds their volumes
        // together only while it stays planar, so its nodes are pinned (as `planar.rs` does).
        let face = [keep, c, b, a];
        if !crate::planar::is_planar(mesh, face) {
            return Err(SeamRefusal::Diagonal);
        }
        for n in face {
            mesh.pin_node(n);
        }
    }
    Ok((keep, plane.is_some()))
}

/// Whether face `fi` of tet `t` has no tet beyond and is not a constrained triangle (a hole).
fn open_face(mesh: &Mesh, t: TetId, fi: u8) -> bool {
    mesh.tet(t).adj[fi as usize].is_none() && mesh.constraint_of_triangle(mesh.tet_face(t, fi)).is_none()
}

/// Whether every quad of a hex or pyramid at `n` that has `n` is closed: another hex or pyramid
/// at `n` has the same quad, or tets lie beyond both triangles of one of its splits, or it is an
/// input quad. Pyramid sides have a tet beyond or another pyramid on them. (The merge may bring a
/// hex face onto a quad where nothing is beyond it.)
fn element_faces_closed(mesh: &Mesh, n: NodeId) -> bool {
    let star: Vec<ElemRef> = mesh.star(n).iter().copied().filter(|e| e.kind() != ElemKind::Tet).collect();
    let quads_of = |e: ElemRef| -> Vec<[NodeId; 4]> {
        match e.kind() {
            ElemKind::Hex => {
                let v = mesh.hex(e.slot()).v;
                HEX_FACES.iter().map(|f| f.map(|i| v[i])).collect()
            }
            ElemKind::Pyramid => {
                let v = mesh.pyramid(e.slot()).v;
                vec![PYRAMID_BASE.map(|i| v[i])]
            }
            ElemKind::Tet => Vec::new(),
        }
    };
    for &e in &star {
        for q in quads_of(e) {
            if !q.contains(&n) {
                continue;
            }
            let shared = star.iter().any(|&o| o != e && quads_of(o).iter().any(|&q2| quad_key(q2) == quad_key(q)));
            let beyond = [Diagonal::D02, Diagonal::D13]
                .iter()
                .any(|d| d.triangles(q).iter().all(|&t| mesh.tet_in_front_of(t).is_some()));
            let input = [Diagonal::D02, Diagonal::D13].iter().any(|d| {
                d.triangles(q).iter().all(|&t| {
                    mesh.constraint_of_triangle(t)
                        .is_some_and(|c| mesh.constraint(c).kind == hmorph_topo::mesh::ConstraintKind::Boundary)
                })
            });
            // On an input quad the hex must lie on it directly: a tet beyond would be the sliver
            // between the quad's two splits, with the input quad no face of any element.
            if input && beyond {
                return false;
            }
            if !(shared || beyond || input) {
                return false;
            }
        }
        if e.kind() == ElemKind::Pyramid {
            let v = mesh.pyramid(e.slot()).v;
            for s in PYRAMID_SIDES {
                let t = s.map(|i| v[i]);
                if !t.contains(&n) || mesh.tet_in_front_of(t).is_some() {
                    continue;
                }
                let other = star.iter().any(|&o| {
                    o != e && o.kind() == ElemKind::Pyramid && {
                        let w = mesh.pyramid(o.slot()).v;
                        PYRAMID_SIDES.iter().any(|s2| tri_key(s2.map(|i| w[i])) == tri_key(t))
                    }
                });
                if !other {
                    return false;
                }
            }
        }
    }
    true
}

/// An element around the merged node, as its kind and nodes (`gone` already renamed).
#[derive(Clone, Copy)]
enum Elem {
    Tet([NodeId; 4]),
    Hex([NodeId; 8], u32),
    Pyramid([NodeId; 5]),
}

impl Elem {
    fn of(mesh: &Mesh, e: ElemRef) -> Elem {
        match e.kind() {
            ElemKind::Tet => Elem::Tet(mesh.tet(e.slot()).v),
            ElemKind::Hex => {
                let h = mesh.hex(e.slot());
                Elem::Hex(h.v, h.level)
            }
            ElemKind::Pyramid => Elem::Pyramid(mesh.pyramid(e.slot()).v),
        }
    }

    fn renamed(self, gone: NodeId, keep: NodeId) -> Elem {
        let r = |n: NodeId| if n == gone { keep } else { n };
        match self {
            Elem::Tet(v) => Elem::Tet(v.map(r)),
            Elem::Hex(v, l) => Elem::Hex(v.map(r), l),
            Elem::Pyramid(v) => Elem::Pyramid(v.map(r)),
        }
    }

    fn nodes(&self) -> &[NodeId] {
        match self {
            Elem::Tet(v) => v,
            Elem::Hex(v, _) => v,
            Elem::Pyramid(v) => v,
        }
    }

    /// (volume, quality) with node positions from `pos`; quality is `None` where a corner is not
    /// positive (exact), and for a hex also where its scaled Jacobian is below the floor.
    fn measure(&self, pos: &impl Fn(NodeId) -> DVec3) -> (f64, Option<f64>) {
        let positive = |p: &[DVec3], corners: &[[usize; 4]]| {
            corners.iter().all(|c| orient3d(p[c[0]], p[c[1]], p[c[2]], p[c[3]]) > 0.0)
        };
        match self {
            Elem::Tet(v) => {
                let p = v.map(pos);
                let ok = positive(&p, &[[0, 1, 2, 3]]);
                (tet_volume(&p), ok.then(|| tet_scaled_jacobian(&p)))
            }
            Elem::Hex(v, _) => {
                let p = v.map(pos);
                let sj = hex_scaled_jacobian(&p);
                let ok = positive(&p, &HEX_CORNERS) && sj >= SEAM_HEX_FLOOR;
                (hex_volume(&p), ok.then_some(sj))
            }
            Elem::Pyramid(v) => {
                let p = v.map(pos);
                let ok = positive(&p, &PYRAMID_CORNERS);
                (pyramid_volume(&p), ok.then(|| pyramid_scaled_jacobian(&p)))
            }
        }
    }
}

/// Where a merge may put the node it keeps.
#[derive(Clone, Copy, Debug)]
struct Placement {
    /// Where only tets fold at every position, their far faces may be flipped away once.
    may_open: bool,
    /// A plane the node must end on (a point of it and its unit normal).
    plane: Option<(DVec3, DVec3)>,
}

impl Placement {
    /// Any position, the link opened if need be.
    const ANYWHERE: Placement = Placement { may_open: true, plane: None };
}

/// Deletes `region` (and the interior nodes only it uses), then merges `gone` into `keep`: the
/// tets on both go, every other element of `gone` is renamed, front constraints are renamed with
/// it, and `keep` takes the best position that keeps every element around it positive (on
/// `place.plane` if given: the candidates projected onto it). Where at every position only tets
/// would fold and `place.may_open` is set, their far faces are flipped away first
/// ([`hmorph_tetops::open_link`]) and the merge is tried once more. Checks that the
/// elements around `keep` fill exactly the volume the removed and renamed ones filled (so
/// nothing overlaps) and that no element repeats a node.
fn merge(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    view: &mut View,
    gone: NodeId,
    keep: NodeId,
    region: &[TetId],
    place: Placement,
) -> Result<(), SeamRefusal> {
    let Placement { may_open, plane } = place;
    if fixed(mesh, gone) || gone == keep {
        return Err(SeamRefusal::FixedNodes);
    }
    let pos0 = |n: NodeId| mesh.pos(n);
    // Nodes inside the region: removed with it, so none may be used outside it or be an input node.
    let mut inside: Vec<NodeId> = region.iter().flat_map(|&t| mesh.tet(t).v).collect();
    inside.sort_unstable();
    inside.dedup();
    inside.retain(|&n| mesh.star(n).iter().all(|e| e.as_tet().is_some_and(|t| region.contains(&t))));
    if inside.iter().any(|&n| n == keep || n == gone || fixed(mesh, n)) {
        return Err(SeamRefusal::Region);
    }
    let mut volume_before: f64 = region.iter().map(|&t| tet_volume(&mesh.tet_points(t))).sum();
    let at_gone: Vec<ElemRef> =
        mesh.star(gone).iter().copied().filter(|e| e.as_tet().is_none_or(|t| !region.contains(&t))).collect();
    let at_keep: Vec<ElemRef> = mesh
        .star(keep)
        .iter()
        .copied()
        .filter(|e| e.as_tet().is_none_or(|t| !region.contains(&t)) && !at_gone.contains(e))
        .collect();
    // Every constraint on `gone` has a triangle on one of its tets; each must be a front the
    // rename below carries along (none other is expected: refuse rather than leave one dangling).
    let carried: Vec<ConstraintId> = view.at(gone).iter().filter_map(|&fr| view.quad(fr).map(|(_, c)| c)).collect();
    for t in mesh.tets_around(gone) {
        for fi in 0..4u8 {
            let tri = mesh.tet_face(t, fi);
            if tri.contains(&gone) && mesh.constraint_of_triangle(tri).is_some_and(|c| !carried.contains(&c)) {
                return Err(SeamRefusal::Topology);
            }
        }
    }
    let mut renamed: Vec<Elem> = Vec::new();
    for &e in &at_gone {
        let el = Elem::of(mesh, e);
        volume_before += el.measure(&pos0).0;
        if el.nodes().contains(&keep) {
            if e.kind() != ElemKind::Tet {
                return Err(SeamRefusal::Topology);
            }
            continue;
        }
        renamed.push(el.renamed(gone, keep));
    }
    let stay: Vec<Elem> = at_keep.iter().map(|&e| Elem::of(mesh, e)).collect();
    volume_before += stay.iter().map(|el| el.measure(&pos0).0).sum::<f64>();
    // The position: the best of the midpoint, keep and gone (keep alone if it is fixed).
    let mut candidates: Vec<DVec3> = if fixed(mesh, keep) {
        vec![mesh.pos(keep)]
    } else {
        vec![mesh.pos(keep).lerp(mesh.pos(gone), 0.5), mesh.pos(keep), mesh.pos(gone)]
    };
    // On a plane (the merged face must be planar): each candidate projected onto it. A fixed
    // `keep` cannot be moved there, so the merge is refused for the diagonals.
    if let Some((o, n)) = plane {
        if fixed(mesh, keep) {
            return Err(SeamRefusal::Diagonal);
        }
        for p in &mut candidates {
            *p -= n * (*p - o).dot(n);
        }
    }
    // One pass per candidate: the worst quality where every element is positive; else, where
    // only tets fold, how many (the link may be opened there).
    let mut best: Option<(f64, DVec3)> = None;
    let mut open_at: Option<(usize, DVec3)> = None;
    for &p in &candidates {
        let pos = |n: NodeId| if n == keep { p } else { mesh.pos(n) };
        let (mut worst, mut folded, mut fits) = (f64::INFINITY, 0usize, true);
        for el in renamed.iter().chain(&stay) {
            match (el.measure(&pos).1, el) {
                (Some(q), _) => worst = worst.min(q),
                (None, Elem::Tet(_)) => folded += 1,
                (None, _) => fits = false,
            }
        }
        if fits && folded == 0 {
            if best.is_none_or(|(b, _)| worst > b) {
                best = Some((worst, p));
            }
        } else if fits && open_at.is_none_or(|(f, _)| folded < f) {
            open_at = Some((folded, p));
        }
    }
    if best.is_none() && may_open {
        // The hexes and pyramids fit but tets fold: open the link at the position where the
        // fewest fold, then merge again.
        let (_, p) = open_at.ok_or(SeamRefusal::Inverted)?;
        if !hmorph_tetops::open_link(mesh, ops, &[keep, gone], p, region) {
            return Err(SeamRefusal::Inverted);
        }
        return merge(mesh, ops, view, gone, keep, region, Placement { may_open: false, plane });
    }
    let (_, p) = best.ok_or(SeamRefusal::Inverted)?;
    // Apply: remove, move, add back renamed.
    for &t in region {
        mesh.remove_tet(t).map_err(|_| SeamRefusal::Topology)?;
    }
    for &e in &at_gone {
        match e.kind() {
            ElemKind::Tet => mesh.remove_tet(e.slot()).map(|_| ()),
            ElemKind::Hex => mesh.remove_hex(e.slot()).map(|_| ()),
            ElemKind::Pyramid => mesh.remove_pyramid(e.slot()).map(|_| ()),
        }
        .map_err(|_| SeamRefusal::Topology)?;
    }
    for &n in &inside {
        mesh.remove_node(n).map_err(|_| SeamRefusal::Topology)?;
    }
    mesh.set_pos(keep, p);
    for el in &renamed {
        match *el {
            Elem::Tet(v) => mesh.add_tet(v).map(|_| ()),
            Elem::Hex(v, l) => mesh.add_hex(v, l).map(|_| ()),
            Elem::Pyramid(v) => mesh.add_pyramid(v).map(|_| ()),
        }
        .map_err(|_| SeamRefusal::Topology)?;
    }
    mesh.remove_node(gone).map_err(|_| SeamRefusal::Topology)?;
    // Constraints: the fronts at `gone` follow it (an input face never has an interior node).
    for fr in view.at(gone) {
        let (q, c) = view.quad(fr).ok_or(SeamRefusal::Topology)?;
        let cf = *mesh.constraint(c);
        if !is_front_constraint(mesh, c) {
            return Err(SeamRefusal::Topology);
        }
        let q2 = q.map(|n| if n == gone { keep } else { n });
        if (0..4).any(|i| q2[(i + 1)..].contains(&q2[i])) {
            return Err(SeamRefusal::Topology);
        }
        mesh.remove_constraint(c);
        let d: Diagonal = cf.diagonal;
        // A renamed triangle that another constraint already has: if that constraint is a live
        // front on the same four nodes, the merge closed the gap between the two (as where the
        // last cells of a layer meet) and both are consumed, so the renamed quad needs no
        // constraint; otherwise two fronts now touch on one triangle. (The store's triangle index
        // holds one constraint per triangle, so a second one is never added.)
        let taken: Vec<ConstraintId> = d.triangles(q2).iter().filter_map(|&t| mesh.constraint_of_triangle(t)).collect();
        if let Some(&c0) = taken.first() {
            let partner = q2
                .iter()
                .flat_map(|&n| view.at(n))
                .find(|&p| p != fr && view.quad(p).is_some_and(|(pq, pc)| pc == c0 && quad_key(pq) == quad_key(q2)));
            let Some(p) = partner else {
                return Err(SeamRefusal::Topology);
            };
            if taken.iter().any(|&c| c != c0) {
                return Err(SeamRefusal::Topology);
            }
            if is_front_constraint(mesh, c0) {
                mesh.remove_constraint(c0);
            }
            view.consumed.extend([fr, p]);
            continue;
        }
        let c2 = mesh.add_constraint(front_constraint(q2, d));
        view.set(fr, q2, c2);
    }
    if mesh.tets_around(keep).any(|t| (0..4u8).any(|fi| open_face(mesh, t, fi))) {
        return Err(SeamRefusal::Topology);
    }
    // Two fronts now on the same four nodes but split on different diagonals: the collapse
    // brought two hex faces together with the sliver tet of the two splits left between them.
    // Both face it, so the store is consistent, but the two hexes would then share a quad they
    // split differently (the volume of one would not be the volume the other leaves), and the
    // sliver could never go. (Found on the cube once hexes took the layer of their lowest face.)
    let here: Vec<([NodeId; 4], [NodeId; 2])> = view
        .at(keep)
        .into_iter()
        .filter_map(|fr| view.quad(fr))
        .map(|(q, c)| (quad_key(q), mesh.constraint(c).diagonal.ends(q)))
        .map(|(k, [a, b])| (k, [a.min(b), a.max(b)]))
        .collect();
    if here.iter().enumerate().any(|(i, (k, d))| here[i + 1..].iter().any(|(k2, d2)| k2 == k && d2 != d)) {
        return Err(SeamRefusal::Topology);
    }
    // Every other front at `keep` must still face a tet with both triangles: the collapse may
    // have removed the tets between two other fronts as well, which would leave their hexes
    // touching on one triangle. Where the two are now one quad (the collapse closed their gap
    // too, as it does where the last cells of a layer meet), both are consumed like the seamed
    // pair.
    let mut lost: Vec<(FrontId, [NodeId; 4], ConstraintId)> = Vec::new();
    for fr in view.at(keep) {
        let (q, c) = view.quad(fr).ok_or(SeamRefusal::Topology)?;
        let facing = mesh.constraint(c).diagonal.triangles(q).iter().all(|&t| mesh.tet_in_front_of(t).is_some());
        if !facing {
            lost.push((fr, q, c));
        }
    }
    if !element_faces_closed(mesh, keep) {
        return Err(SeamRefusal::Topology);
    }
    for &(fr, q, c) in &lost {
        let partner = lost.iter().any(|&(other, q2, _)| other != fr && quad_key(q2) == quad_key(q));
        if !partner {
            return Err(SeamRefusal::Topology);
        }
        if is_front_constraint(mesh, c) {
            mesh.remove_constraint(c);
        }
        view.consumed.push(fr);
    }
    let pos1 = |n: NodeId| mesh.pos(n);
    let volume_after: f64 = mesh.star(keep).iter().map(|&e| Elem::of(mesh, e).measure(&pos1).0).sum();
    if (volume_after - volume_before).abs() > 1e-9 * volume_before.abs().max(f64::MIN_POSITIVE) {
        return Err(SeamRefusal::Topology);
    }
    Ok(())
}
