//! Forming the pyramid on one quad, or on every quad that faces tets.

use crate::error::PyramidError;
use crate::site::{site, QuadSite};
use hmorph_tetops::{Plan, TetOps};
use hmorph_topo::mesh::*;
use hmorph_topo::quality::{pyramid_scaled_jacobian, tet_scaled_jacobian};
use hmorph_topo::{DVec3, Mesh};
use serde::{Deserialize, Serialize};

/// How a pyramid was formed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Way {
    /// The quad's two tets already shared their fourth node.
    Merged,
    /// A transformation of the tets at the quad made them share it.
    Transformed,
    /// An apex node was added inside and the tets at the quad fanned from it.
    Apex,
}

/// What [`form_pyramid`] did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PyramidOutcome {
    /// The pyramid formed.
    pub pyramid: PyramidId,
    /// How.
    pub way: Way,
    /// The worst Verdict scaled Jacobian of the pyramid and of the tets at its five nodes.
    pub worst: f64,
}

/// Counts and quality of a [`form_pyramids`] run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PyramidReport {
    /// Quads that faced tets at the start.
    pub quads: usize,
    /// Pyramids formed by merging the quad's two tets as they were.
    pub merged: usize,
    /// Pyramids formed after a transformation of the tets.
    pub transformed: usize,
    /// Pyramids formed on a new apex node.
    pub apex: usize,
    /// Quads of the last round where no way worked, less those the last resort closed.
    pub failed: usize,
    /// Hexes split back into tets because a face of theirs could not become a pyramid base.
    pub hexes_dissolved: usize,
    /// Pyramids taken apart again: on dissolved hexes' faces, around a quad to give it room, or in
    /// a rescue. The mesh holds `merged + transformed + apex - pyramids_undone` pyramids.
    pub pyramids_undone: usize,
    /// Quads that got their pyramid once the pyramids at their nodes were redone around them (a
    /// hex behind such a quad is kept).
    pub room_retries: usize,
    /// Quads that got their pyramid once their corners were pushed into the hex behind them
    /// (`crate::push`; that hex is kept). Their pyramids count by way too (`merged`,
    /// `transformed` or `apex`).
    pub pushed: usize,
    /// Quads that got their pyramid only in the last resort, held to [`LAST_RESORT_SJ_FLOOR`]
    /// instead of [`PYRAMID_SJ_FLOOR`], with the carved fans of [`form_pyramid_carved`] where the
    /// usual ways found none. Their pyramids count by way too.
    pub last_resort: usize,
    /// Quads still facing tets at the end (0: the mesh conforms).
    pub quads_left: usize,
    /// Nodes added next to nearly flat tets, before and after the pyramids.
    pub flat_tet_nodes: usize,
    /// Smallest scaled Jacobian of the pyramids in the mesh at the end (`0` with none).
    pub min_sj: f64,
    /// Mean scaled Jacobian of the pyramids in the mesh at the end (`0` with none).
    pub mean_sj: f64,
    /// Every transformation the stage applied and kept.
    pub transformations: hmorph_tetops::Counters,
}

impl PyramidReport {
    /// Counts one pyramid formed in `way`.
    fn count(&mut self, way: Way) {
        match way {
            Way::Merged => self.merged += 1,
            Way::Transformed => self.transformed += 1,
            Way::Apex => self.apex += 1,
        }
    }
}

/// Where an apex node may go: this fraction of the quad's mean edge length above its centroid.
const APEX_HEIGHTS: [f64; 4] = [0.35, 0.25, 0.5, 0.15];

/// The pyramid of a mergeable site (its quad is then a pyramid base, no longer a constraint).
///
/// A warped boundary quad whose tets stood on its other diagonal (the tet stage may take it, and
/// records the volume that changes) is back on its own `0-2` split as a pyramid base (the
/// pyramid's volume is measured on that split, as the input surface's enclosed volume is), so the
/// recorded volume moves back by the difference. Any other quad's base starts at its current
/// diagonal (see [`crate::site`]), so its pyramid has exactly the volume of the two tets.
fn merge(mesh: &mut Mesh, s: &QuadSite) -> Option<PyramidId> {
    let [a, b, c, d] = s.base;
    // A side face that is a constrained triangle (half of a neighbouring quad, when the shared
    // node is that quad's) would glue the pyramid to that quad's half and leave the quad split.
    for i in 0..4 {
        if mesh.constraint_of_triangle([s.base[i], s.base[(i + 1) % 4], s.apex[0]]).is_some() {
            return None;
        }
    }
    let before: f64 = s.tets.iter().map(|&t| hmorph_topo::quality::tet_volume(&mesh.tet_points(t))).sum();
    let boundary = mesh.constraint(s.constraint).kind == ConstraintKind::Boundary;
    for t in s.tets {
        mesh.remove_tet(t).ok()?;
    }
    let p = mesh.add_pyramid([a, b, c, d, s.apex[0]]).ok()?;
    mesh.remove_constraint(s.constraint);
    if boundary {
        let after = hmorph_topo::quality::pyramid_volume(&mesh.pyramid(p).v.map(|n| mesh.pos(n)));
        if after != before {
            mesh.add_enclosed_volume(after - before);
        }
    }
    Some(p)
}

/// The worst scaled Jacobian of pyramid `p` and of the tets at its nodes.
fn worst_at(mesh: &Mesh, p: PyramidId) -> f64 {
    let v = mesh.pyramid(p).v;
    let pts = v.map(|n| mesh.pos(n));
    let mut w = pyramid_scaled_jacobian(&pts);
    for (i, &n) in v.iter().enumerate() {
        for t in mesh.tets_around(n) {
            // A tet at an earlier node of the pyramid was measured there already (the minimum
            // is the same without it).
            let tv = mesh.tet(t).v;
            if v[..i].iter().any(|m| tv.contains(m)) {
                continue;
            }
            w = w.min(tet_scaled_jacobian(&mesh.tet_points(t)));
        }
    }
    w
}

/// Where an apex can go over a site's base.
struct BaseFrame {
    centroid: DVec3,
    /// The Newell normal (diagonal 0-2 cross diagonal 1-3, any warp averaged out), unit, into the
    /// tets; zero for a degenerate base.
    normal: DVec3,
    /// The mean edge length.
    h: f64,
    /// How far apart the two diagonals' middles are along the normal.
    warp: f64,
}

impl BaseFrame {
    fn of(mesh: &Mesh, s: &QuadSite) -> Self {
        let q = s.base.map(|n| mesh.pos(n));
        let centroid = (q[0] + q[1] + q[2] + q[3]) / 4.0;
        let normal = (q[2] - q[0]).cross(q[3] - q[1]).normalize_or_zero();
        let h = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).sum::<f64>() / 4.0;
        let warp = ((q[0] + q[2]) * 0.5 - (q[1] + q[3]) * 0.5).dot(normal).abs();
        BaseFrame { centroid, normal, h, warp }
    }
}

/// One way to try on a site: a transformation planned already, or an apex whose plan is made
/// only when it is tried (most apexes cannot beat the best way found before them, see
/// [`best_way`], and planning a fan checks every tet it would make).
enum Candidate {
    /// A transformation of the site's tets.
    Planned(Plan),
    /// An apex at this point, the tets of `Candidates::regions[region]` fanned from it.
    Fan { region: usize, apex: DVec3 },
    /// An apex at this point, the tets of `Candidates::regions[seed]` carved to what it sees
    /// (`carve_visible`) fanned from it.
    Carve { seed: usize, apex: DVec3 },
    /// Apex nodes inserted Delaunay-style (the cavity of the tets whose circumsphere holds the
    /// apex, bounded by the constrained faces) over the quad's centroid at [`APEX_HEIGHTS`]: a fan
    /// valid by construction where the tets are bunched too thickly over the quad for any fixed
    /// region of [`candidates`] to be star-shaped from the apex (the quad's two tets, flat under it,
    /// are in the cavity when their spheres hold the apex). Measured with the other ways (every
    /// way that could win is measured, the best kept): cutblock 62.2% -> 64.5% of its volume in
    /// hexes, cube_cyls_fine 67.0% -> 67.9%, and the generated star surface, where one input quad
    /// found no pyramid at all, meshes; as a fallback only where the other ways fail, half of that.
    Insert { apex: DVec3 },
}

/// The ways worth trying on a site, in the order they are tried, and the regions their fans use.
struct Candidates {
    ways: Vec<Candidate>,
    regions: Vec<Vec<TetId>>,
}

impl Candidate {
    /// The way this is, for the report.
    fn way(&self) -> Way {
        match self {
            Candidate::Planned(_) => Way::Transformed,
            _ => Way::Apex,
        }
    }

    /// Where the apex goes, for the apex ways.
    fn apex(&self) -> Option<DVec3> {
        match *self {
            Candidate::Planned(_) => None,
            Candidate::Fan { apex, .. } | Candidate::Carve { apex, .. } | Candidate::Insert { apex } => Some(apex),
        }
    }

    /// The plan, made on `mesh` as it is (`None` where it cannot be made).
    fn plan(&self, mesh: &Mesh, s: &QuadSite, regions: &[Vec<TetId>]) -> Option<Plan> {
        match self {
            Candidate::Planned(p) => Some(p.clone()),
            Candidate::Fan { region, apex } => Plan::fan(mesh, &regions[*region], *apex).ok(),
            Candidate::Carve { seed, apex } => {
                let region = carve_visible(mesh, &regions[*seed], &s.tets, *apex)?;
                Plan::fan(mesh, &region, *apex).ok()
            }
            Candidate::Insert { apex } => {
                hmorph_tetops::plan_insert_local(mesh, *apex, s.tets[0], MAX_APEX_CAVITY).ok()
            }
        }
    }
}

/// The transformations and apex fans worth trying on a site whose tets do not share a node, then
/// the apexes inserted Delaunay-style at [`APEX_HEIGHTS`] (`Candidate::Insert`).
fn candidates(mesh: &Mesh, s: &QuadSite) -> Candidates {
    let mut out: Vec<Candidate> = site_flips(mesh, s).into_iter().map(Candidate::Planned).collect();
    let c = *mesh.constraint(s.constraint);
    // (`site` takes quads only.)
    let hmorph_topo::surface::Face::Quad(q) = c.face else { return Candidates { ways: out, regions: Vec::new() } };
    let (own, other) = (c.diagonal.ends(q), c.diagonal.flipped().ends(q));
    // The quad's other diagonal as a tet edge (a sliver of the quad's four nodes behind it, or
    // tets folded over the quad): suppressed with the quad's own diagonal required in its ring,
    // the two triangles then face tets on one ring triangle, which share their fourth node.
    if mesh.tet_edge_exists(other[0], other[1]) {
        if let Ok(p) = hmorph_tetops::plan_edge_suppress_requiring(mesh, other[0], other[1], &[(own[0], own[1])]) {
            out.push(Candidate::Planned(p));
        }
    }
    // The apex: above the centroid, into the tets (the base's right-hand normal points there).
    let BaseFrame { centroid, normal, h, warp } = BaseFrame::of(mesh, s);
    if normal == DVec3::ZERO || h <= 0.0 {
        return Candidates { ways: out, regions: Vec::new() };
    }
    // The two tets alone, or with their neighbours across the faces off the quad, which gives the
    // apex room when the two are thin.
    // (One tet when the quad's four nodes are a tet: a sliver behind a warped quad.)
    let mut small = s.tets.to_vec();
    small.dedup();
    let mut large = small.clone();
    for t in s.tets {
        for f in 0..4u8 {
            if let Some(n) = mesh.tet(t).adj[f as usize].tet() {
                if !large.contains(&n) {
                    large.push(n);
                }
            }
        }
    }
    // And every tet at the quad's nodes: star-shaped from just above the centroid unless the
    // tets there are folded, at the cost of more tets redone.
    let mut stars: Vec<TetId> = s.base.iter().flat_map(|&n| mesh.tets_around(n)).collect();
    stars.sort_unstable();
    stars.dedup();
    // Heights: fractions of the quad's size, and of the height of the lower of the two tets'
    // fourth nodes over the quad (a node close to the quad leaves room only below it).
    let low = s.apex.iter().map(|&a| (mesh.pos(a) - centroid).dot(normal)).fold(f64::INFINITY, f64::min);
    let mut heights: Vec<f64> = APEX_HEIGHTS.iter().map(|k| k * h).collect();
    if low > 0.0 {
        heights.extend([0.6, 0.4, 0.2].map(|k| k * low));
    }
    // Just off the diagonal's middle, where the diagonal's shell is always star-shaped from.
    let near = if low > 0.0 { h.min(low) } else { h };
    heights.extend([0.08, 0.04, 0.02].map(|k| k * near));
    // A warped base: the apex must be above both of its splits, half the warp over the centroid
    // (which is midway between the diagonals' middles), plus room.
    if warp > 0.0 {
        heights.extend([0.02, 0.05, 0.1, 0.2].map(|k| 0.5 * warp + k * h));
    }
    heights.retain(|&z| z > 0.0);
    // A warped quad's centroid is off both diagonals, inside the sliver between them when the
    // quad's four nodes are a tet: the apex can go there.
    heights.push(0.0);
    // The tets around the quad's diagonal: the two on its triangles and those between them (they
    // share only the diagonal when their fourth nodes differ), a region star-shaped from points
    // near the diagonal's middle.
    let shell = mesh.shell(own[0], own[1]).map(|sh| sh.tets).unwrap_or_default();
    let mut regions = vec![small, large, stars];
    // A sliver of the quad's four nodes behind it: the shell of the other diagonal holds it, and
    // fanned from just inside that diagonal's middle it puts the two triangles on one apex.
    if let Some(sh) = mesh.shell(other[0], other[1]).filter(|sh| sh.closed) {
        regions.push(sh.tets);
    }
    let shell_len = shell.len();
    if shell.len() > 2 {
        let mut grown = shell.clone();
        for &t in &shell {
            for f in 0..4u8 {
                if let Some(n) = mesh.tet(t).adj[f as usize].tet() {
                    if !grown.contains(&n) {
                        grown.push(n);
                    }
                }
            }
        }
        regions.insert(0, grown);
        regions.insert(0, shell);
    }
    for region in 0..regions.len() {
        for &z in &heights {
            out.push(Candidate::Fan { region, apex: centroid + normal * z });
        }
    }
    // The tets at the quad's nodes carved down to what the apex sees: the fixed regions above
    // fail where one tet among them (a sliver the front left at a node) has an outside face the
    // apex is not strictly behind; without that tet the rest is often star-shaped from it.
    // (The carve has always started from the third region, which is those tets only where the
    // diagonal's shell is the two tets alone; with a larger shell it is the two tets, whose carve
    // is their own fan above at the same height, never strictly better, so it is not listed.
    // Carving the tets at the nodes there instead was measured, docs/pyramid.md.)
    if shell_len <= 2 {
        for &z in &heights {
            out.push(Candidate::Carve { seed: 2, apex: centroid + normal * z });
        }
    }
    out.extend(APEX_HEIGHTS.iter().map(|k| Candidate::Insert { apex: centroid + normal * (k * h) }));
    Candidates { ways: out, regions }
}

/// Apex heights of the last resort's lattice ([`carved_candidates`]), in mean edges of the quad,
/// the likeliest first: an early good pyramid lets `best_way` skip most of the rest.
const LATTICE_HEIGHTS: [f64; 7] = [0.3, 0.2, 0.4, 0.15, 0.5, 0.1, 0.05];

/// Offsets of the last resort's lattice along each diagonal of the quad, in mean edges, the
/// centre first.
const LATTICE_OFFSETS: [f64; 5] = [0.0, 0.15, -0.15, 0.3, -0.3];

/// The ways of the last resort ([`form_pyramid_carved`]): the tets at the quad's nodes, and with
/// them every tet at their nodes (a ring further out), each carved to what the apex sees
/// ([`carve_visible`]) and fanned from it, over a lattice of apex points in front of the quad,
/// off the normal through its centroid as well. The rounds' regions are fixed, or carved only
/// where the diagonal's shell is the quad's two tets alone, and their apexes lie over the
/// centroid: on a long, thin quad (gmsh's at a small hole, 0.03 by 0.25) the tets at its nodes
/// are star-shaped only from points beside that line, or once carved.
fn carved_candidates(mesh: &Mesh, s: &QuadSite, floor: f64) -> Candidates {
    let BaseFrame { centroid, normal, h, .. } = BaseFrame::of(mesh, s);
    if normal == DVec3::ZERO || h <= 0.0 {
        return Candidates { ways: Vec::new(), regions: Vec::new() };
    }
    let q = s.base.map(|n| mesh.pos(n));
    let (u, v) = ((q[2] - q[0]).normalize_or_zero(), (q[3] - q[1]).normalize_or_zero());
    let mut stars: Vec<TetId> = s.base.iter().flat_map(|&n| mesh.tets_around(n)).collect();
    stars.sort_unstable();
    stars.dedup();
    let mut ring: Vec<TetId> = stars.iter().flat_map(|&t| mesh.tet(t).v).flat_map(|n| mesh.tets_around(n)).collect();
    ring.sort_unstable();
    ring.dedup();
    // Only points over which the quad's own pyramid is valid: a fan from any other point fails
    // at the pyramid, or is saved only by a lift to a height the lattice holds anyway, and a
    // carve that fails costs the most (every lattice point is tried where none works).
    let mut apexes = Vec::new();
    for z in LATTICE_HEIGHTS {
        for a in LATTICE_OFFSETS {
            for b in LATTICE_OFFSETS {
                let apex = centroid + (normal * z + u * a + v * b) * h;
                if pyramid_points_valid(&[q[0], q[1], q[2], q[3], apex], floor) {
                    apexes.push(apex);
                }
            }
        }
    }
    let ways = (0..2).flat_map(|seed| apexes.iter().map(move |&apex| Candidate::Carve { seed, apex })).collect();
    Candidates { ways, regions: vec![stars, ring] }
}

/// The last resort's own try on quad constraint `id`, for a quad [`form_pyramid_with_floor`]
/// leaves open: the tets at the quad's nodes, and with them every tet at their nodes, each carved
/// to what an apex sees and fanned from it, over a lattice of apex points in front of the quad
/// (heights 0.05 to 0.5 mean edges, offsets up to 0.3 along each diagonal), off the normal
/// through its centroid as well; of those that give a pyramid above `floor`, the one whose
/// pyramid and the tets at its nodes have the best worst scaled Jacobian, as for every way. On
/// failure the mesh is exactly as it was.
pub fn form_pyramid_carved(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    id: ConstraintId,
    floor: f64,
) -> Result<PyramidOutcome, PyramidError> {
    let s = site(mesh, id)?;
    let ways = carved_candidates(mesh, &s, floor);
    let (best, _) = best_way(mesh, &s, &ways, id, floor);
    let best = best.ok_or(PyramidError::NoWay(id))?;
    redo_best(mesh, ops, id, floor, best)
}

/// `seed` less one tet of each constrained face inside it (a fan would lose the face; the one
/// not in `keep` goes), then carved to what `p` sees ([`hmorph_tetops::star_shaped_within`]).
/// `None` if a tet of `keep` would have to go. The result may still hold a constrained edge or be
/// fanned into an inverted tet; [`Plan::fan`] checks.
fn carve_visible(mesh: &Mesh, seed: &[TetId], keep: &[TetId], p: DVec3) -> Option<Vec<TetId>> {
    let mut region: Vec<TetId> = seed.to_vec();
    // Dropping a tet only turns inside faces into outside ones, so one pass finds every
    // constrained face still inside.
    let mut drop: Vec<TetId> = Vec::new();
    for &t in seed {
        for f in 0..4u8 {
            let Some(u) = mesh.tet(t).adj[f as usize].tet() else { continue };
            if seed.contains(&u) && mesh.constraint_of_triangle(mesh.tet_face(t, f)).is_some() {
                let victim = if keep.contains(&t) { u } else { t };
                if keep.contains(&victim) {
                    return None;
                }
                drop.push(victim);
            }
        }
    }
    region.retain(|t| !drop.contains(t));
    hmorph_tetops::star_shaped_within(mesh, region, keep, p).ok()
}

/// Forms the pyramid on quad constraint `id`: merged if its two tets share their fourth node,
/// else by the best (worst scaled Jacobian of the pyramid and the tets at its nodes) of the
/// transformations and apex fans that make them share one. On failure the mesh is exactly as it
/// was.
pub fn form_pyramid(mesh: &mut Mesh, ops: &mut TetOps, id: ConstraintId) -> Result<PyramidOutcome, PyramidError> {
    form_pyramid_with_floor(mesh, ops, id, PYRAMID_SJ_FLOOR)
}

/// [`form_pyramid`] holding the pyramid to a scaled Jacobian above `floor` instead of
/// [`PYRAMID_SJ_FLOOR`] (the last resort of [`form_pyramids`]).
pub fn form_pyramid_with_floor(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    id: ConstraintId,
    floor: f64,
) -> Result<PyramidOutcome, PyramidError> {
    let s = site(mesh, id)?;
    if s.mergeable() {
        let cp = mesh.checkpoint();
        match merge(mesh, &s) {
            Some(p) if pyramid_is_valid(mesh, p, floor) => {
                mesh.commit(cp);
                return Ok(PyramidOutcome { pyramid: p, way: Way::Merged, worst: worst_at(mesh, p) });
            }
            // The shared node is over the quad's current triangles but not over the other two
            // (a corner of the pyramid would invert): lifted, an interior node may be over all
            // four (its other pyramids kept valid, its hexes at scaled Jacobian 0.2 or more);
            // else the other ways may still work.
            _ => {
                mesh.rollback(cp);
                let n = s.apex[0];
                if mesh.node(n).tag == hmorph_topo::NodeTag::Interior {
                    let cp = mesh.checkpoint();
                    let counters = ops.counters;
                    match lift_and_merge(mesh, &s, n, floor) {
                        Some(p) => {
                            ops.counters.record(hmorph_tetops::OpKind::Relocate);
                            mesh.commit(cp);
                            return Ok(PyramidOutcome { pyramid: p, way: Way::Merged, worst: worst_at(mesh, p) });
                        }
                        None => {
                            mesh.rollback(cp);
                            ops.counters = counters;
                        }
                    }
                }
            }
        }
    }
    // Each way that could still win is tried in a checkpoint and measured (see `best_way`); the
    // best is redone (the plans are for the state the rollback restores exactly).
    let ways = candidates(mesh, &s);
    // First the ways that leave every other quad facing tets nearby its room (`ApexGuard`),
    // then, where none does, any.
    let (mut best, _) = best_way_guarded(mesh, &s, &ways, id, floor, Some(&mut ApexGuard::default()));
    if best.is_none() {
        best = best_way(mesh, &s, &ways, id, floor).0;
    }
    let Some(best) = best else {
        return two_flips(mesh, ops, &s, id, floor);
    };
    redo_best(mesh, ops, id, floor, best)
}

/// Applies the way [`best_way`] chose (its plan was made for the mesh as it is now) and forms the
/// pyramid; `Err` with the mesh as it was where that fails after all.
fn redo_best(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    id: ConstraintId,
    floor: f64,
    (worst, way, plan): (f64, Way, Plan),
) -> Result<PyramidOutcome, PyramidError> {
    let plan = &plan;
    let cp = mesh.checkpoint();
    let counters = ops.counters;
    match try_way(mesh, plan, id, floor) {
        Some(p) => {
            ops.counters.record(plan.kind);
            mesh.commit(cp);
            Ok(PyramidOutcome { pyramid: p, way, worst })
        }
        None => {
            mesh.rollback(cp);
            ops.counters = counters;
            Err(PyramidError::NoWay(id))
        }
    }
}

/// Of `ways`, each that could win tried in a checkpoint and rolled back, the one whose pyramid
/// and the tets at its nodes have the best worst scaled Jacobian (the first of equals): that
/// worst, the way and its plan; and how many ways were tried.
///
/// A way is not tried where it cannot beat the best so far, since only a strictly better worst
/// ([`worst_at`]) replaces the best. Every tet at the base's nodes that the way leaves in place
/// (outside the tets its plan removes, which for a fan is its region, known before the plan is
/// made) but the quad's own two stays at a node of the pyramid, whatever way it forms (the lift
/// of [`try_way`] moves only the new apex). And where the pyramid of `s`'s base on a new apex is
/// valid, the pyramid formed is that one (the apex is lifted only where it is not): its worst is
/// at most its own scaled Jacobian and that of every new tet but the two on the quad. Skipping on
/// these bounds gives the choice that trying every way gives; most apex ways are skipped, many
/// before their plan is made.
fn best_way(
    mesh: &mut Mesh,
    s: &QuadSite,
    ways: &Candidates,
    id: ConstraintId,
    floor: f64,
) -> (Option<(f64, Way, Plan)>, usize) {
    best_way_guarded(mesh, s, ways, id, floor, None)
}

/// The room the pyramid of a way may not take from the other quads still facing tets at the
/// nodes of its site: the rule of [`RoomGuard`] (each keeps its [`room`] capped at
/// [`ROOM_GUARD`], or what it had where lower), on the tets at the site's nodes before and at the
/// pyramid's after, the quad itself left out (a new apex stands over the neighbouring quads as
/// well, and one put low there leaves them no apex; smallhole's wall).
#[derive(Default)]
struct ApexGuard {
    rooms: RoomGuard,
    tets: Vec<TetId>,
}

impl ApexGuard {
    /// The tets at `nodes`, into `self.tets`.
    fn gather(&mut self, mesh: &Mesh, nodes: &[NodeId]) {
        self.tets.clear();
        self.tets.extend(nodes.iter().flat_map(|&n| mesh.tets_around(n)));
        self.tets.sort_unstable();
        self.tets.dedup();
    }

    /// Notes the rooms round site `s` before any way.
    fn note(&mut self, mesh: &Mesh, s: &QuadSite) {
        self.gather(mesh, &[s.base[0], s.base[1], s.base[2], s.base[3], s.apex[0], s.apex[1]]);
        self.rooms.note(mesh, &self.tets);
    }

    /// Whether pyramid `p` (just formed on quad `id`) left every other quad at its nodes its room.
    fn allows(&mut self, mesh: &Mesh, p: PyramidId, id: ConstraintId) -> bool {
        self.gather(mesh, &mesh.pyramid(p).v);
        self.rooms.kept(mesh, &self.tets, Some(id))
    }
}

/// [`best_way`], where `guard`, if any, also refuses ways whose pyramid takes room from a quad
/// next to it.
fn best_way_guarded(
    mesh: &mut Mesh,
    s: &QuadSite,
    ways: &Candidates,
    id: ConstraintId,
    floor: f64,
    mut guard: Option<&mut ApexGuard>,
) -> (Option<(f64, Way, Plan)>, usize) {
    if let Some(g) = guard.as_deref_mut() {
        g.note(mesh, s);
    }
    let mut best: Option<(f64, Way, Plan)> = None;
    let mut tried = 0;
    let base = s.base.map(|n| mesh.pos(n));
    // The tets at the base's nodes but the quad's two, with their scaled Jacobians measured as
    // `worst_at` measures them.
    let mut at_base: Vec<TetId> = s.base.iter().flat_map(|&n| mesh.tets_around(n)).collect();
    at_base.sort_unstable();
    at_base.dedup();
    at_base.retain(|t| !s.tets.contains(t));
    let at_base: Vec<(TetId, f64)> =
        at_base.into_iter().map(|t| (t, tet_scaled_jacobian(&mesh.tet_points(t)))).collect();
    let kept = |removed: &[TetId]| {
        at_base.iter().filter(|(t, _)| !removed.contains(t)).map(|x| x.1).fold(f64::INFINITY, f64::min)
    };
    let mut outside: Vec<Option<f64>> = vec![None; ways.regions.len()];
    for way in &ways.ways {
        let bar = best.as_ref().map(|b| b.0);
        // The pyramid's own scaled Jacobian where the new apex gives a valid one (kept clear of
        // the floor by `BOUND_MARGIN`); only needed once there is a best.
        let mut apex_sj = None;
        if let Some(b) = bar {
            if let Candidate::Fan { region, .. } = *way {
                if *outside[region].get_or_insert_with(|| kept(&ways.regions[region])) <= b {
                    continue;
                }
            }
            apex_sj = way.apex().and_then(|apex| {
                let pts = [base[0], base[1], base[2], base[3], apex];
                let sj = pyramid_scaled_jacobian(&pts);
                (sj > floor + BOUND_MARGIN && pyramid_points_valid(&pts, floor)).then_some(sj)
            });
            if apex_sj.is_some_and(|sj| sj + BOUND_MARGIN < b) {
                continue;
            }
        }
        let Some(plan) = way.plan(mesh, s, &ways.regions) else { continue };
        if let Some(b) = bar {
            if kept(&plan.remove) <= b || (apex_sj.is_some() && new_tets_worst(mesh, s, &plan) + BOUND_MARGIN < b) {
                continue;
            }
        }
        tried += 1;
        let cp = mesh.checkpoint();
        if let Some(p) = try_way(mesh, &plan, id, floor) {
            let w = worst_at(mesh, p);
            if bar.is_none_or(|b| w > b) && guard.as_deref_mut().is_none_or(|g| g.allows(mesh, p, id)) {
                best = Some((w, way.way(), plan));
            }
        }
        mesh.rollback(cp);
    }
    (best, tried)
}

/// The room [`best_way`] leaves between a bound on the pyramid's own scaled Jacobian, or on its new
/// tets', and the best so far before it skips a way: far below any difference that decides a
/// choice. The bounds are computed as [`worst_at`] computes those values (the same base, which
/// `site` rebuilds alike after a fan or an insertion, and the new tets' nodes in the order they
/// are stored), so this only keeps them upper bounds should either ever be read in another order,
/// where the rounding could differ. (The tets left in place are compared without it.)
const BOUND_MARGIN: f64 = 1e-9;

/// The least scaled Jacobian of the tets `plan` makes at its new node but the two on the quad of
/// `s` (which become the pyramid): tets at the pyramid's apex once it forms. It reads the tets
/// whose last node is the new one, as `Plan::fan` and the insertions make them; a plan that put
/// it elsewhere would only make this bound weaker (fewer tets), never wrong.
fn new_tets_worst(mesh: &Mesh, s: &QuadSite, plan: &Plan) -> f64 {
    let (t0, t1) = mesh.constraint(s.constraint).triangles();
    let on_quad = |t: &[NodeId; 4]| std::iter::once(t0).chain(t1).any(|q| q.iter().all(|n| t[..3].contains(n)));
    plan.create
        .iter()
        .filter(|t| t[3] == hmorph_tetops::NEW_NODE && !on_quad(t))
        .map(|t| tet_scaled_jacobian(&plan.points(mesh, *t)))
        .fold(f64::INFINITY, f64::min)
}

/// Most tets a Delaunay apex (see `Candidate::Insert`) may redo: an apex is local work, and
/// the cavities of the flat tets under a quad can reach far.
pub const MAX_APEX_CAVITY: usize = 128;

/// The flips of the site's two tets (each of [`hmorph_recover::improve::flips_of`]).
fn site_flips(mesh: &Mesh, s: &QuadSite) -> Vec<Plan> {
    let mut tets = s.tets.to_vec();
    tets.dedup();
    tets.iter().flat_map(|&t| hmorph_recover::improve::flips_of(mesh, t, false)).collect()
}

/// When no single way works: two flips in a row (a sliver of the quad's own nodes behind it, or
/// tets folded over it, often needs one flip to open and one to bring the two tets onto one
/// node), then the merge or the other ways of [`try_way`]. The best pair is redone; on failure the
/// mesh and counters are as they were.
fn two_flips(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    s: &QuadSite,
    id: ConstraintId,
    floor: f64,
) -> Result<PyramidOutcome, PyramidError> {
    let firsts = site_flips(mesh, s);
    let mut best: Option<(f64, usize, usize)> = None;
    for (i, first) in firsts.iter().enumerate() {
        let cp = mesh.checkpoint();
        if first.apply(mesh).is_ok() {
            if let Ok(s2) = site(mesh, id) {
                for (j, second) in site_flips(mesh, &s2).iter().enumerate() {
                    let cp2 = mesh.checkpoint();
                    if let Some(p) = try_way(mesh, second, id, floor) {
                        let w = worst_at(mesh, p);
                        if best.is_none_or(|(b, _, _)| w > b) {
                            best = Some((w, i, j));
                        }
                    }
                    mesh.rollback(cp2);
                }
            }
        }
        mesh.rollback(cp);
    }
    let (worst, i, j) = best.ok_or(PyramidError::NoWay(id))?;
    let cp = mesh.checkpoint();
    let counters = ops.counters;
    let redone = (|| {
        let first = &firsts[i];
        first.apply(mesh).ok()?;
        ops.counters.record(first.kind);
        let s2 = site(mesh, id).ok()?;
        let second = site_flips(mesh, &s2).into_iter().nth(j)?;
        let p = try_way(mesh, &second, id, floor)?;
        ops.counters.record(second.kind);
        Some(p)
    })();
    match redone {
        Some(p) => {
            mesh.commit(cp);
            Ok(PyramidOutcome { pyramid: p, way: Way::Transformed, worst })
        }
        None => {
            mesh.rollback(cp);
            ops.counters = counters;
            Err(PyramidError::NoWay(id))
        }
    }
}

/// Applies `plan` and merges the quad's tets if they now share their fourth node. A new apex node
/// whose pyramid would invert (below one of a warped base's splits: the fan was only valid from
/// low down) is lifted by node relocation, which keeps its tets positive, and the merge tried
/// again.
fn try_way(mesh: &mut Mesh, plan: &Plan, id: ConstraintId, floor: f64) -> Option<PyramidId> {
    let change = plan.apply(mesh).ok()?;
    let s = site(mesh, id).ok().filter(QuadSite::mergeable)?;
    let cp = mesh.checkpoint();
    if let Some(p) = merge(mesh, &s).filter(|&p| pyramid_is_valid(mesh, p, floor)) {
        mesh.commit(cp);
        return Some(p);
    }
    mesh.rollback(cp);
    let n = change.new_node.filter(|&n| n == s.apex[0])?;
    lift_and_merge(mesh, &s, n, floor)
}

/// Lifts apex node `n` of mergeable site `s` by node relocation (which keeps its tets positive)
/// above both splits of a warped base, and merges; `None`, the mesh unchanged, if no height works.
fn lift_and_merge(mesh: &mut Mesh, s: &QuadSite, n: hmorph_topo::mesh::NodeId, floor: f64) -> Option<PyramidId> {
    let BaseFrame { centroid, normal, h, warp } = BaseFrame::of(mesh, s);
    let here = mesh.pos(n);
    // The tets at the node keep clear of flat (`TET_SJ_FLOOR`), or where one is flat already, no
    // flatter than it. Where the whole lift would invert a tet, the relocation bisects to the
    // edge of inversion and stops there, that tet flat: on a gmsh sphere with a bore an apex
    // stopped 1.2e-8 from another node, five tets on that edge flat, and the checker found them
    // inverted in single precision.
    let tet_bar = mesh.tets_around(n).map(|t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(TET_SJ_FLOOR, f64::min);
    let over_centroid = [0.1, 0.25, 0.4].map(|k| centroid + normal * (0.5 * warp + k * h));
    let straight_up = [0.05, 0.1, 0.2].map(|k| here + normal * (k * h));
    for target in over_centroid.into_iter().chain(straight_up) {
        let cp = mesh.checkpoint();
        if let Ok((lift, _)) = hmorph_tetops::plan_relocate(mesh, n, target) {
            // Its other pyramids stay valid and its hexes good (the front's bar for a new hex).
            let others_valid = |mesh: &Mesh| {
                mesh.star(n).iter().all(|e| match e.kind() {
                    // The other pyramids at the node keep the usual floor even in the last resort.
                    hmorph_topo::mesh::ElemKind::Pyramid => pyramid_is_valid(mesh, e.slot(), PYRAMID_SJ_FLOOR),
                    hmorph_topo::mesh::ElemKind::Hex => {
                        let v = mesh.hex(e.slot()).v.map(|m| mesh.pos(m));
                        hmorph_topo::quality::hex_scaled_jacobian(&v) >= HEX_SJ_KEPT
                    }
                    hmorph_topo::mesh::ElemKind::Tet => tet_scaled_jacobian(&mesh.tet_points(e.slot())) >= tet_bar,
                })
            };
            if lift.apply(mesh).is_ok() && others_valid(mesh) {
                if let Some(p) = merge(mesh, s).filter(|&p| pyramid_is_valid(mesh, p, floor)) {
                    mesh.commit(cp);
                    return Some(p);
                }
            }
        }
        mesh.rollback(cp);
    }
    None
}

/// Every corner of the pyramid positive by the exact predicate (the validator's test), and its
/// scaled Jacobian above `floor` ([`PYRAMID_SJ_FLOOR`] but in the last resort).
fn pyramid_is_valid(mesh: &Mesh, p: PyramidId, floor: f64) -> bool {
    let v = mesh.pyramid(p).v;
    pyramid_points_valid(&v.map(|n| mesh.pos(n)), floor)
}

/// [`pyramid_is_valid`] of the pyramid on these five points (base, apex).
fn pyramid_points_valid(pts: &[DVec3; 5], floor: f64) -> bool {
    PYRAMID_CORNERS.iter().all(|c| {
        let [a, b, cc, d] = c.map(|i| pts[i]);
        hmorph_topo::geom::is_positive(a, b, cc, d)
    }) && pyramid_scaled_jacobian(pts) > floor
}

/// Tets under this scaled Jacobian after the rounds count as flat, to be rescued (see
/// [`form_pyramids`]).
pub const TET_SJ_FLOOR: f64 = 1e-4;

/// Most rescue rounds for flat tets wedged between hexes and quads hemmed in by pyramids. Each
/// round that dissolves nothing ends them; cube_cyls_fine needed five (at three, one input quad
/// was left facing tets, which the finished mesh's validation refuses).
pub const MAX_RESCUES: usize = 8;

/// Rescue rounds in a row that may start with as many quads facing tets as the best round
/// before them before the rescues stop. A star surface of the property test went on for all
/// eight with 6, 6, 6, 6, 5, 4, 3, 3 open, its flat-tet nodes taking the tets from 2,104 to
/// 10,744, and still left quads open; no fixture or generated surface stalls this long.
pub const RESCUE_STALL: usize = 3;

/// Smallest scaled Jacobian a hex may be left with when an apex it shares is lifted (the front's
/// default bar for a new hex).
pub const HEX_SJ_KEPT: f64 = 0.2;

/// Smallest scaled Jacobian a pyramid may have. Positive corners by the exact predicate are not
/// enough: a corner of 1e-9 is positive here and not in Verdict's floating point (check_mesh);
/// and a solver wants more than positive. 1e-2 against 1e-4 costs 0-3 % of the hexes kept
/// (blocky 580 -> 562, cutblock 855 -> 840, cube the same) and leaves every fixture conforming.
pub const PYRAMID_SJ_FLOOR: f64 = 1e-2;

/// The floor of the last resort of [`form_pyramids`] for quads that would otherwise be left facing
/// tets: the floor of the tets ([`TET_SJ_FLOOR`]); the checker asks only for positive.
pub const LAST_RESORT_SJ_FLOOR: f64 = TET_SJ_FLOOR;

/// The order in which a round tries its quads (after the sliver sites, which always go first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Order {
    /// The least room over the quad first ([`room`]).
    Room,
    /// Constraint id order.
    Id,
}

/// Forms a pyramid on every quad constraint that faces tets, so that the mesh conforms. In order:
/// nodes next to nearly flat tets; rounds over the quads (sliver sites first, then the least
/// room first) in which a quad where no way works first gets room (the pyramids at its nodes redone
/// around it, all or nothing), then a push into its hex, and else has the hex behind it split
/// back into tets
/// ([`crate::dissolve_hex`]), whose faces shared with other hexes get pyramids in the next round;
/// the flat-tet pass and the rounds once more; and at most [`MAX_RESCUES`] rescues of what is
/// still wrong (tets under [`TET_SJ_FLOOR`], quads facing tets), which first undo the pyramids
/// around them (once), then dissolve the hexes that lean on them, or else every hex there.
/// Every step keeps the mesh valid and the volume exact (to the planarity of faces split on two
/// diagonals, `geom::PLANAR_TOLERANCE`); each
/// round or rescue that goes on removed a hex or a pyramid, so this ends. Quads left are counted
/// (`quads_left`). Where quads are left, the whole stage runs again from the mesh it was given
/// with the rounds in constraint order (the order before the room order; on the twisted prism
/// only that one closes every quad), and the run with fewer quads left is kept.
pub fn form_pyramids(mesh: &mut Mesh, ops: &mut TetOps) -> PyramidReport {
    let (before, counters) = (mesh.clone(), ops.counters);
    let r = form_pyramids_in(mesh, ops, Order::Room);
    if r.quads_left == 0 {
        return r;
    }
    let (by_room, by_room_counters) = (std::mem::replace(mesh, before), ops.counters);
    ops.counters = counters;
    let again = form_pyramids_in(mesh, ops, Order::Id);
    if again.quads_left < r.quads_left {
        return again;
    }
    *mesh = by_room;
    ops.counters = by_room_counters;
    r
}

fn form_pyramids_in(mesh: &mut Mesh, ops: &mut TetOps, order: Order) -> PyramidReport {
    let start = ops.counters;
    let ids = crate::site::quads_facing_tets(mesh);
    let mut r = PyramidReport { quads: ids.len(), ..PyramidReport::default() };
    // Near-flat tets next to a quad leave no room for an apex: fatten them first; and once more
    // after the rounds, with a last round on what is left (the new nodes may have made room).
    for _ in 0..2 {
        r.flat_tet_nodes += flat_tets(mesh, ops);
        rounds(mesh, ops, &mut r, order);
    }
    // A flat tet wedged between hexes and pyramids has no node that may move and no room for a
    // new one, and an input quad left among pyramids no room for an apex: the hexes at their
    // nodes go back to tets, which gives room, and the quads that opens get their pyramids.
    let mut pyramids_first = false;
    // The fewest quads facing tets seen at the start of a rescue, and the rescues since that
    // last fell while some were open (rescues for flat tets alone, with every quad closed, do
    // not count).
    let mut least = usize::MAX;
    let mut stalled = 0;
    for _ in 0..MAX_RESCUES {
        // The nodes of flat tets, and of input quads still facing tets (hemmed in by the
        // pyramids on the hex faces around them).
        let flat: Vec<TetId> =
            mesh.tet_ids().filter(|&t| tet_scaled_jacobian(&mesh.tet_points(t)) < TET_SJ_FLOOR).collect();
        let facing = crate::site::quads_facing_tets(mesh);
        if facing.len() < least {
            least = facing.len();
            stalled = 0;
        } else if !facing.is_empty() {
            stalled += 1;
            if stalled >= RESCUE_STALL {
                break;
            }
        }
        let mut nodes: Vec<hmorph_topo::mesh::NodeId> = flat.iter().flat_map(|&t| mesh.tet(t).v).collect();
        for &id in &facing {
            if let hmorph_topo::surface::Face::Quad(q) = mesh.constraint(id).face {
                nodes.extend(q);
                // And their tets' other nodes: room one ring further out.
                nodes.extend(q.iter().flat_map(|&n| mesh.tets_around(n)).flat_map(|t| mesh.tet(t).v));
            }
        }
        // First only the hexes that touch a flat tet on three of its nodes (the tet leans on
        // their face) or have a node of a hemmed-in input quad: taking every hex at those nodes
        // and one ring further out at once gave back far more hexes than the room needed.
        let mut close: Vec<u32> = Vec::new();
        for &t in &flat {
            let v = mesh.tet(t).v;
            for h in elements_at(mesh, &v, ElemKind::Hex) {
                if mesh.hex(h).v.iter().filter(|n| v.contains(n)).count() >= 3 {
                    close.push(h);
                }
            }
        }
        for &id in &facing {
            if let hmorph_topo::surface::Face::Quad(q) = mesh.constraint(id).face {
                if mesh.constraint(id).kind == ConstraintKind::Boundary {
                    close.extend(elements_at(mesh, &q, ElemKind::Hex));
                }
            }
        }
        close.sort_unstable();
        close.dedup();
        // Before any hex, once: the pyramids at those nodes go back to tets (their quads are
        // redone in the next round), which may give the room at no hex's cost.
        if !pyramids_first {
            pyramids_first = true;
            let (undone, opened) = pyramids_to_tets_at(mesh, &nodes);
            if undone > 0 {
                r.pyramids_undone += undone;
                r.flat_tet_nodes += flat_tets_near(mesh, ops, &opened);
                rounds(mesh, ops, &mut r, order);
                continue;
            }
        }
        pyramids_first = false;
        let targets = if close.is_empty() { elements_at(mesh, &nodes, ElemKind::Hex) } else { close };
        // Ascending and distinct, and nothing else removes hexes here: each is still live.
        let mut dissolved = 0;
        let mut opened: Vec<hmorph_topo::mesh::NodeId> = Vec::new();
        for h in targets {
            let v = mesh.hex(h).v;
            if let Ok(d) = crate::dissolve_hex(mesh, h) {
                dissolved += 1;
                r.pyramids_undone += d.pyramids;
                opened.extend(v);
            }
        }
        // Where no hex is near, the pyramids there make room instead (their bases are redone).
        let mut undone = 0;
        if dissolved == 0 {
            let (n, nodes_opened) = pyramids_to_tets_at(mesh, &nodes);
            undone = n;
            opened.extend(nodes_opened);
            r.pyramids_undone += undone;
        }
        if dissolved == 0 && undone == 0 {
            break;
        }
        r.hexes_dissolved += dissolved;
        r.flat_tet_nodes += flat_tets_near(mesh, ops, &opened);
        rounds(mesh, ops, &mut r, order);
    }
    // The last resort: a quad no rescue could close (an input quad in a thin corner of the part,
    // its tets flatter than any pyramid the floor allows) leaves the mesh unfinished, which is
    // worse than a flat pyramid: such quads are tried once more with the floor of the tets.
    // Where even that fails, the tets round the quad are carved to what an apex sees, over a
    // lattice of apex points (`form_pyramid_carved`).
    for id in crate::site::quads_facing_tets(mesh) {
        // Skipped where it no longer faces two tets (a joint try before closed it too).
        if site(mesh, id).is_err() {
            continue;
        }
        if let Ok(o) = last_resort(mesh, ops, id) {
            r.last_resort += 1;
            r.count(o.way);
            // It was one of the last round's failed quads, or a quad a rescue opened.
            r.failed = r.failed.saturating_sub(1);
        } else {
            joint_last_resort(mesh, ops, &mut r, id);
        }
    }
    r.quads_left = crate::site::quads_facing_tets(mesh).len();
    let mut sum = 0.0;
    let mut min = f64::INFINITY;
    let mut n = 0usize;
    for p in mesh.pyramid_ids() {
        let pts = mesh.pyramid(p).v.map(|n| mesh.pos(n));
        let sj = pyramid_scaled_jacobian(&pts);
        sum += sj;
        min = min.min(sj);
        n += 1;
    }
    if n > 0 {
        r.min_sj = min;
        r.mean_sj = sum / n as f64;
    }
    r.transformations = ops.counters.since(&start);
    r
}

/// The last resort of [`form_pyramids`] on quad constraint `id`: a pyramid at
/// [`LAST_RESORT_SJ_FLOOR`], by the ways of the rounds or else by the carved fans of
/// [`form_pyramid_carved`]. No rescue comes after it, so a pyramid that leaves a tet at its nodes
/// flat (under [`TET_SJ_FLOOR`], and under the worst there before) is refused: a flat tet is one
/// the independent checker, which reads the points in single precision, may find inverted. On
/// failure the mesh and counters are as they were.
fn last_resort(mesh: &mut Mesh, ops: &mut TetOps, id: ConstraintId) -> Result<PyramidOutcome, PyramidError> {
    let s = site(mesh, id)?;
    let before = s
        .base
        .iter()
        .chain(&s.apex)
        .flat_map(|&n| mesh.tets_around(n))
        .map(|t| tet_scaled_jacobian(&mesh.tet_points(t)))
        .fold(f64::INFINITY, f64::min);
    let bar = TET_SJ_FLOOR.min(before);
    let guarded =
        |mesh: &mut Mesh,
         ops: &mut TetOps,
         form: fn(&mut Mesh, &mut TetOps, ConstraintId, f64) -> Result<PyramidOutcome, PyramidError>| {
            let cp = mesh.checkpoint();
            let counters = ops.counters;
            match form(mesh, ops, id, LAST_RESORT_SJ_FLOOR) {
                Ok(o) if o.worst > bar => {
                    mesh.commit(cp);
                    Ok(o)
                }
                other => {
                    mesh.rollback(cp);
                    ops.counters = counters;
                    other.and(Err(PyramidError::NoWay(id)))
                }
            }
        };
    guarded(mesh, ops, form_pyramid_with_floor).or_else(|_| guarded(mesh, ops, form_pyramid_carved))
}

/// Where even [`last_resort`] finds nothing for quad `id`, the pyramids of the quads next to it
/// may hold the room its apex needs (a strongly warped quad whose valid apexes lie where their
/// side faces are): they go back to tets, `id` takes its pyramid first, and then each quad
/// opened gets its own again, by the rounds' ways and else by the last resort. Kept only if
/// fewer quads face tets than before, otherwise the mesh, the counters and `r` are put back.
/// Returns whether it was kept. It undoes pyramids only, never a hex, and runs only for quads
/// that every rescue and last resort left open (none on any fixture).
fn joint_last_resort(mesh: &mut Mesh, ops: &mut TetOps, r: &mut PyramidReport, id: ConstraintId) -> bool {
    let hmorph_topo::surface::Face::Quad(q) = mesh.constraint(id).face else { return false };
    let open_before = crate::site::quads_facing_tets(mesh).len();
    let (cp, counters, report) = (mesh.checkpoint(), ops.counters, r.clone());
    let (undone, _) = pyramids_to_tets_at(mesh, &q);
    let mut open_after = open_before;
    if undone > 0 {
        if let Ok(o) = last_resort(mesh, ops, id) {
            r.count(o.way);
            for other in crate::site::quads_facing_tets(mesh) {
                let floor = form_pyramid_with_floor(mesh, ops, other, PYRAMID_SJ_FLOOR);
                if let Ok(o) = floor.or_else(|_| last_resort(mesh, ops, other)) {
                    r.count(o.way);
                }
            }
            open_after = crate::site::quads_facing_tets(mesh).len();
        }
    }
    let kept = open_after < open_before;
    if kept {
        mesh.commit(cp);
        r.pyramids_undone += undone;
        r.last_resort += 1;
        // Each quad closed was one of the failed ones.
        r.failed = r.failed.saturating_sub(open_before - open_after);
    } else {
        mesh.rollback(cp);
        ops.counters = counters;
        *r = report;
    }
    kept
}

/// Pyramid rounds of [`form_pyramids`]: every quad facing tets; then each quad that failed gets
/// room ([`retry_with_room`]), or a push into its hex ([`crate::push::push_and_form`]), or else
/// has the hex behind it split back into tets; until a round dissolves nothing.
fn rounds(mesh: &mut Mesh, ops: &mut TetOps, r: &mut PyramidReport, order: Order) {
    let mut ids = crate::site::quads_facing_tets(mesh);
    loop {
        // Quads with a sliver of their own four nodes behind them first: their ways need the
        // shell of the other diagonal whole, and the pyramids next to them would open it.
        // Then (`Order::Room`) the quads with the least room over them: a pyramid formed first
        // next to one of them takes room it has none to spare (12 tet meshes each: every
        // fixture's mean final share 0.26-0.38 points higher, 36 of 48 runs better,
        // docs/pyramid.md).
        let mut keyed: Vec<(bool, f64, ConstraintId)> = ids
            .iter()
            .map(|&id| match crate::site::site(mesh, id) {
                Ok(s) => (s.tets[0] != s.tets[1], if order == Order::Room { room(mesh, &s) } else { 0.0 }, id),
                Err(_) => (true, f64::INFINITY, id),
            })
            .collect();
        keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        ids = keyed.into_iter().map(|k| k.2).collect();
        let mut failed = Vec::new();
        for id in ids {
            match form_pyramid(mesh, ops, id) {
                Ok(o) => r.count(o.way),
                Err(_) => failed.push(id),
            }
        }
        let mut dissolved = 0;
        for &id in &failed {
            // An earlier failed quad's hex may have taken this one with it.
            if !mesh.constraint_exists(id) {
                continue;
            }
            // A hex dissolved for an earlier quad of this round may have opened room here (two
            // fronts at a small angle: each quad's tets are the other's wedge).
            if dissolved > 0 {
                if let Ok(o) = form_pyramid(mesh, ops, id) {
                    r.count(o.way);
                    continue;
                }
            }
            if retry_with_room(mesh, ops, id, r) {
                continue;
            }
            if let Some(o) = crate::push::push_and_form(mesh, ops, id) {
                r.count(o.way);
                r.pushed += 1;
                continue;
            }
            let Some(h) = hex_behind(mesh, id) else { continue };
            if let Ok(d) = crate::dissolve_hex(mesh, h) {
                dissolved += 1;
                r.pyramids_undone += d.pyramids;
            }
        }
        r.hexes_dissolved += dissolved;
        if dissolved == 0 {
            r.failed = failed.len();
            break;
        }
        // The next round: the quads the dissolved hexes opened (the failed quads themselves went
        // with their hexes: their constraints are gone, tets run through).
        ids = crate::site::quads_facing_tets(mesh);
    }
}

/// For a quad `id` where no way worked (before a hex is given up for it): the pyramids at the
/// quad's nodes go back to tets, which gives an apex room, the quad is tried again, and then each
/// of their bases. All or nothing (one checkpoint): kept only if every one of those quads gets
/// its pyramid.
fn retry_with_room(mesh: &mut Mesh, ops: &mut TetOps, id: ConstraintId, r: &mut PyramidReport) -> bool {
    let hmorph_topo::surface::Face::Quad(q) = mesh.constraint(id).face else { return false };
    let pyramids = elements_at(mesh, &q, ElemKind::Pyramid);
    if pyramids.is_empty() {
        return false;
    }
    let cp = mesh.checkpoint();
    let counters = ops.counters;
    let mut reopened = Vec::with_capacity(pyramids.len());
    let mut ok = true;
    for p in pyramids {
        match crate::dissolve::pyramid_to_tets(mesh, p) {
            Ok(c) => reopened.push(c),
            Err(_) => {
                ok = false;
                break;
            }
        }
    }
    let mut ways = Vec::new();
    if ok {
        for c in std::iter::once(id).chain(reopened) {
            match form_pyramid(mesh, ops, c) {
                Ok(o) => ways.push(o.way),
                Err(_) => {
                    ok = false;
                    break;
                }
            }
        }
    }
    if ok {
        mesh.commit(cp);
        r.room_retries += 1;
        // Every pyramid formed counts by its way, and the ones taken apart to make room as undone,
        // so the pyramids in the mesh are always the formed less the undone.
        r.pyramids_undone += ways.len() - 1;
        for w in ways {
            r.count(w);
        }
    } else {
        mesh.rollback(cp);
        ops.counters = counters;
    }
    ok
}

/// Tets with a dihedral angle under this (degrees) get a node next to them before and after the
/// pyramids (`hmorph_recover::improve::insert_at_flat_tets`): the front leaves some nearly flat
/// (scaled Jacobian 1e-8: positive by the exact predicate, not in floating point), and neither its
/// flips nor smoothing of their nodes, which touch hexes, can fatten them.
pub const FLAT_TET_DEGREES: f64 = 5.0;

/// The scaled Jacobian a node added next to a flat tet here may trade down to for angle (see
/// `hmorph_recover::tetmesh::FLAT_TET_SJ_GOAL`, 0.02 in the tet stage, where the issue asks for
/// angles of 10 degrees): here the tets' angles have no bar of their own, and their worst scaled
/// Jacobian is what leaves an apex room (0.02 cost cutblock 0.7% of its hex volume).
pub const FLAT_TET_SJ_GOAL: f64 = 0.08;

fn flat_tets(mesh: &mut Mesh, ops: &mut TetOps) -> usize {
    let all: Vec<TetId> = mesh.tet_ids().collect();
    hmorph_recover::improve::insert_at_flat_tets_guarded(
        mesh,
        ops,
        FLAT_TET_DEGREES,
        FLAT_TET_SJ_GOAL,
        &all,
        &mut RoomGuard::default(),
    )
}

/// The room over a quad still facing tets that a node added next to a flat tet may not take
/// below this many mean edges of the quad, nor below the room it had before, where lower:
/// the tets' own measures do not see it, and a node put at a flat tet's centroid on a quad can
/// stand a hundredth of an edge over it, where no apex and no carved fan has room (smallhole's
/// wall, where that left four quads open and cost a rerun of the front).
pub const ROOM_GUARD: f64 = 0.05;

/// The [`hmorph_recover::improve::FlatTetGuard`] of the pyramid stage: every quad still facing
/// tets on a face of the tets a try changes keeps its [`room`] at `min(room before, ROOM_GUARD)`
/// or more (a quad that faced no such tet before counts as having had `ROOM_GUARD`).
#[derive(Default)]
struct RoomGuard {
    before: Vec<(ConstraintId, f64)>,
    after: Vec<(ConstraintId, f64)>,
    quads: Vec<ConstraintId>,
}

/// The quads facing tets on a face of `tets`, ascending, each with its room capped at
/// [`ROOM_GUARD`], into `out`; `quads` is scratch.
fn capped_rooms(mesh: &Mesh, tets: &[TetId], quads: &mut Vec<ConstraintId>, out: &mut Vec<(ConstraintId, f64)>) {
    quads.clear();
    for &t in tets {
        for f in 0..4u8 {
            if let Some(id) = mesh.constraint_of_triangle(mesh.tet_face(t, f)) {
                quads.push(id);
            }
        }
    }
    quads.sort_unstable();
    quads.dedup();
    out.clear();
    for &id in quads.iter() {
        if let Ok(s) = site(mesh, id) {
            out.push((id, room(mesh, &s).min(ROOM_GUARD)));
        }
    }
}

impl RoomGuard {
    /// Notes the capped rooms of the quads facing tets on a face of `tets`.
    fn note(&mut self, mesh: &Mesh, tets: &[TetId]) {
        capped_rooms(mesh, tets, &mut self.quads, &mut self.before);
    }

    /// Whether every quad facing tets on a face of `tets` now, but `except`, has at least the
    /// capped room it had when noted (`ROOM_GUARD` if it was not among them).
    fn kept(&mut self, mesh: &Mesh, tets: &[TetId], except: Option<ConstraintId>) -> bool {
        capped_rooms(mesh, tets, &mut self.quads, &mut self.after);
        self.after.iter().filter(|&&(id, _)| Some(id) != except).all(|&(id, r)| {
            let was = self.before.binary_search_by_key(&id, |&(b, _)| b).map_or(ROOM_GUARD, |i| self.before[i].1);
            r >= was
        })
    }
}

impl hmorph_recover::improve::FlatTetGuard for RoomGuard {
    fn before(&mut self, mesh: &Mesh, tets: &[TetId]) {
        self.note(mesh, tets);
    }

    fn allows(&mut self, mesh: &Mesh, tets: &[TetId]) -> bool {
        self.kept(mesh, tets, None)
    }
}

/// [`flat_tets`] among the tets a rescue opened: those at `nodes` (the corners of the elements it
/// split back into tets) and one ring further out. The flat tets elsewhere were tried in the pass
/// before and nothing near them changed; a pass over every tet at each rescue round made each
/// round cost as much as the first.
fn flat_tets_near(mesh: &mut Mesh, ops: &mut TetOps, nodes: &[hmorph_topo::mesh::NodeId]) -> usize {
    let tets = mesh.tets_near(nodes);
    hmorph_recover::improve::insert_at_flat_tets_guarded(
        mesh,
        ops,
        FLAT_TET_DEGREES,
        FLAT_TET_SJ_GOAL,
        &tets,
        &mut RoomGuard::default(),
    )
}

/// Every pyramid at any of `nodes` back to its two tets (its base constrained again, to be redone
/// by a round): how many went, and their nodes.
fn pyramids_to_tets_at(mesh: &mut Mesh, nodes: &[NodeId]) -> (usize, Vec<NodeId>) {
    let mut undone = 0;
    let mut opened = Vec::new();
    for p in elements_at(mesh, nodes, ElemKind::Pyramid) {
        let v = mesh.pyramid(p).v;
        if crate::dissolve::pyramid_to_tets(mesh, p).is_ok() {
            undone += 1;
            opened.extend(v);
        }
    }
    (undone, opened)
}

/// The slots of the elements of `kind` at any of `nodes`, ascending and distinct.
fn elements_at(mesh: &Mesh, nodes: &[NodeId], kind: ElemKind) -> Vec<u32> {
    let mut out: Vec<u32> =
        nodes.iter().flat_map(|&n| mesh.star(n).iter().filter(|e| e.kind() == kind).map(|e| e.slot())).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// The hex on the other side of quad constraint `id` from its tets, if there is one.
fn hex_behind(mesh: &Mesh, id: ConstraintId) -> Option<hmorph_topo::mesh::HexId> {
    if !mesh.constraint_exists(id) {
        return None;
    }
    let hmorph_topo::surface::Face::Quad(q) = mesh.constraint(id).face else { return None };
    crate::dissolve::hex_with_face(mesh, q, None)
}

/// The room over a quad: the height of the lower of its two tets' fourth nodes above the plane
/// through its centroid (normal along its diagonals' cross product, into the tets), in mean
/// edges of the quad; negative where a fourth node is behind that plane (a warped or folded
/// site).
pub(crate) fn room(mesh: &Mesh, s: &QuadSite) -> f64 {
    let p = s.base.map(|n| mesh.pos(n));
    let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
    let n = hmorph_topo::geom::quad_diagonal_normal(p);
    let edge = (0..4).map(|i| p[i].distance(p[(i + 1) % 4])).sum::<f64>() / 4.0;
    s.apex.iter().map(|&a| (mesh.pos(a) - c).dot(n)).fold(f64::INFINITY, f64::min) / edge
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::build::kuhn_grid;

    fn node_at(mesh: &Mesh, p: [f64; 3]) -> NodeId {
        mesh.node_ids().find(|&n| mesh.pos(n) == DVec3::from(p)).unwrap()
    }

    /// Every way of `ways` tried and measured, the first of the best kept: what [`best_way`] must
    /// choose with its bounds.
    fn every_way(mesh: &mut Mesh, s: &QuadSite, ways: &Candidates, id: ConstraintId) -> Option<(f64, Way, Plan)> {
        let mut best: Option<(f64, Way, Plan)> = None;
        for way in &ways.ways {
            let Some(plan) = way.plan(mesh, s, &ways.regions) else { continue };
            let cp = mesh.checkpoint();
            if let Some(p) = try_way(mesh, &plan, id, PYRAMID_SJ_FLOOR) {
                let w = worst_at(mesh, p);
                if best.as_ref().is_none_or(|b| w > b.0) {
                    best = Some((w, way.way(), plan));
                }
            }
            mesh.rollback(cp);
        }
        best
    }

    /// The front's mesh of a star-shaped surface (3 x 3 quads a side), where the front leaves quads
    /// facing tets with little room over them: the case of the room guards' tests.
    fn star_front_mesh() -> (Mesh, TetOps) {
        use hmorph_topo::surface::{generate, prepare_surface, CheckOptions};
        let p = prepare_surface(generate::star_shaped(3, 3).unwrap(), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        hmorph_front::advance(&mut mesh, &mut ops, &hmorph_front::FrontOptions::default()).unwrap();
        (mesh, ops)
    }

    /// Every quad facing tets with its room capped at `ROOM_GUARD`, ascending.
    fn rooms(mesh: &Mesh) -> Vec<(ConstraintId, f64)> {
        crate::site::quads_facing_tets(mesh)
            .into_iter()
            .map(|id| (id, room(mesh, &site(mesh, id).unwrap()).min(ROOM_GUARD)))
            .collect()
    }

    /// The pyramid stage's flat-tet pass takes no room from a quad still facing tets: on the
    /// front's mesh of a star-shaped surface, every such quad's room (capped at `ROOM_GUARD`) is at least what it
    /// was, while the same pass without the guard (the tet stage's) lowers some, so this tests
    /// the guard, and the guarded pass still adds nodes.
    #[test]
    fn the_flat_tet_pass_keeps_the_room_over_quads_facing_tets() {
        let (mut mesh, mut ops) = star_front_mesh();
        let before = rooms(&mesh);
        let fell = |after: &[(ConstraintId, f64)]| {
            assert_eq!(after.len(), before.len(), "a flat-tet pass forms no pyramid and opens no quad");
            before.iter().zip(after).filter(|(b, a)| a.0 == b.0 && a.1 < b.1).count()
        };
        let (mut plain, mut plain_ops) = (mesh.clone(), ops.clone());
        hmorph_recover::improve::insert_at_flat_tets(&mut plain, &mut plain_ops, FLAT_TET_DEGREES, FLAT_TET_SJ_GOAL);
        assert!(fell(&rooms(&plain)) > 0, "without the guard no room falls here, so this tests nothing");
        let added = flat_tets(&mut mesh, &mut ops);
        assert!(hmorph_topo::validate(&mesh).is_empty());
        assert_eq!(fell(&rooms(&mesh)), 0, "the guarded pass took room from a quad facing tets");
        assert!(added > 0, "the guarded pass added no node, so it was not put to the test");
    }

    /// The rounds' guarded choice of a way takes no room from the other quads facing tets: on
    /// every quad a star's front leaves facing tets whose two tets do not share a node, the way
    /// `best_way_guarded` picks, formed, leaves every other such quad its room capped at
    /// `ROOM_GUARD` (or what it had, where lower); the unguarded best lowers some, so this tests
    /// the guard; and the guard still finds a way on most quads.
    #[test]
    fn the_guarded_way_keeps_the_room_of_the_quads_next_to_it() {
        let (mut mesh, ops) = star_front_mesh();
        let before = rooms(&mesh);
        let fell = |mesh: &Mesh, id: ConstraintId| {
            let after = rooms(mesh);
            before
                .iter()
                .filter(|b| b.0 != id)
                .filter(|b| after.binary_search_by_key(&b.0, |a| a.0).is_ok_and(|i| after[i].1 < b.1))
                .count()
        };
        let (mut sites, mut guarded, mut plain_fell) = (0, 0, 0);
        for &(id, _) in &before {
            let s = site(&mesh, id).unwrap();
            if s.mergeable() {
                continue;
            }
            sites += 1;
            let ways = candidates(&mesh, &s);
            let (plain, _) = best_way(&mut mesh, &s, &ways, id, PYRAMID_SJ_FLOOR);
            if let Some(best) = plain {
                let (mut m, mut o) = (mesh.clone(), ops.clone());
                if redo_best(&mut m, &mut o, id, PYRAMID_SJ_FLOOR, best).is_ok() && fell(&m, id) > 0 {
                    plain_fell += 1;
                }
            }
            let (chosen, _) =
                best_way_guarded(&mut mesh, &s, &ways, id, PYRAMID_SJ_FLOOR, Some(&mut ApexGuard::default()));
            if let Some(best) = chosen {
                let (mut m, mut o) = (mesh.clone(), ops.clone());
                redo_best(&mut m, &mut o, id, PYRAMID_SJ_FLOOR, best).unwrap();
                assert!(hmorph_topo::validate(&m).is_empty());
                assert_eq!(fell(&m, id), 0, "quad {id}: the guarded way took room from a quad next to it");
                guarded += 1;
            }
        }
        assert!(plain_fell > 0, "no unguarded way takes room here, so this tests nothing");
        assert!(guarded * 2 > sites, "the guard found a way on only {guarded} of {sites} quads");
    }

    /// The bounds of `best_way` only save work: on every quad the front leaves facing tets on
    /// blocky whose two tets do not share a node, it chooses the way (its worst, kind and plan,
    /// bit for bit) that trying every way chooses, leaves the mesh as it was, and skips ways.
    #[test]
    fn the_best_way_with_its_bounds_is_the_best_of_every_way() {
        use hmorph_topo::surface::{generate, prepare_surface, CheckOptions};
        let p = prepare_surface(generate::blocky(), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        hmorph_front::advance(&mut mesh, &mut ops, &hmorph_front::FrontOptions::default()).unwrap();
        let (mut sites, mut tried, mut every) = (0, 0, 0);
        for id in crate::site::quads_facing_tets(&mesh) {
            let s = site(&mesh, id).unwrap();
            if s.mergeable() {
                continue;
            }
            let before = mesh.clone();
            let ways = candidates(&mesh, &s);
            let (chosen, n) = best_way(&mut mesh, &s, &ways, id, PYRAMID_SJ_FLOOR);
            assert!(mesh == before, "quad {id}: best_way changed the mesh");
            let all = every_way(&mut mesh, &s, &ways, id);
            assert_eq!(chosen.as_ref().map(|c| (c.0.to_bits(), c.1)), all.as_ref().map(|c| (c.0.to_bits(), c.1)));
            assert_eq!(chosen.map(|c| c.2), all.map(|c| c.2), "quad {id}: another plan");
            sites += 1;
            tried += n;
            every += ways.ways.len();
        }
        assert!(sites > 10, "too few sites to compare on: {sites}");
        assert!(tried < every / 2, "the bounds skipped too little: {tried} of {every} ways tried");
    }

    /// The room is the lower fourth node's height over the quad, in mean edges, positive on the
    /// side the base's normal points to.
    #[test]
    fn room_is_the_lower_apex_height_in_mean_edges() {
        // Unit cells: the square z = 1 of the grid, counterclockwise seen from above.
        let mesh = kuhn_grid(3);
        let base = [[1., 1., 1.], [2., 1., 1.], [2., 2., 1.], [1., 2., 1.]].map(|p| node_at(&mesh, p));
        let site = |a: [f64; 3], b: [f64; 3]| QuadSite {
            constraint: 0,
            base,
            tets: [0, 1],
            apex: [node_at(&mesh, a), node_at(&mesh, b)],
        };
        assert!((room(&mesh, &site([1., 1., 2.], [2., 2., 3.])) - 1.0).abs() < 1e-12);
        assert!((room(&mesh, &site([2., 2., 3.], [1., 2., 3.])) - 2.0).abs() < 1e-12);
        // A fourth node below the quad's plane (against its normal): negative room.
        assert!((room(&mesh, &site([1., 1., 0.], [2., 2., 3.])) + 1.0).abs() < 1e-12);
        // The same quad walked the other way round points down.
        let down = QuadSite { base: [base[0], base[3], base[2], base[1]], ..site([1., 1., 2.], [2., 2., 2.]) };
        assert!((room(&mesh, &down) + 1.0).abs() < 1e-12);
    }
}
