//! The boundary-constrained tetrahedralization of a closed surface (paper steps 2-3): quads split
//! on their best diagonal, the Delaunay mesh of the surface's nodes, every boundary edge and face
//! recovered, the outside removed.

use crate::boundary::{is_planar, mesh_of_surface};
use crate::exterior::remove_exterior;
use crate::recovery::{recover_edge, recover_quad_diagonal, RecoveryError, RecoveryOptions, RecoveryStats};
use hmorph_tetops::{delaunay_of_nodes, Refusal, TetOps};
use hmorph_topo::mesh::*;
use hmorph_topo::quality::tet_dihedral_angles;
use hmorph_topo::surface::{Face, SurfaceMesh};
use hmorph_topo::{DVec3, Mesh};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Why the tet mesh could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TetMeshError {
    /// The Delaunay mesh of the surface nodes failed.
    #[error("Delaunay tetrahedralization failed: {0}")]
    Delaunay(Refusal),
    /// A boundary edge or face could not be recovered.
    #[error("boundary recovery failed: {0}")]
    Recovery(RecoveryError),
    /// Warped quads could be recovered only on their other diagonal, and that changes the
    /// enclosed volume by more than [`VOLUME_LIMIT`] of it (the volume the surface encloses is
    /// its quads' `0-2` splits'): the tets would not add up to the surface's volume.
    #[error(
        "warped quads recovered only on their other diagonal change the enclosed volume by {relative:.1e} of it \
         (at most {VOLUME_LIMIT:.0e}); the largest: faces {}",
        faces.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
    )]
    VolumeChange {
        /// The change, as a fraction of the enclosed volume.
        relative: f64,
        /// The faces (input positions) on their other diagonal that change it most, at most five.
        faces: Vec<ConstraintId>,
    },
}

/// Counts and timings of the stage, for reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TetMeshReport {
    /// Boundary edges missing from the Delaunay mesh.
    pub missing_edges: usize,
    /// Boundary faces missing after edge recovery (quads whose other diagonal was present are not
    /// counted: their diagonal is flipped instead).
    pub missing_faces: usize,
    /// Warped quads recovered by making the sliver tet between their two diagonals.
    pub slivers: usize,
    /// Quads whose diagonal was flipped to the one the tets have.
    pub flipped_diagonals: usize,
    /// What recovery did, in all.
    pub recovery: RecoveryStats,
    /// Times the edge recovery started again from the Delaunay tets: with an edge it could not
    /// recover put first ([`MAX_EDGE_RESTARTS`]), or with a quad's diagonal record turned
    /// ([`MAX_DIAGONAL_TURNS`]); 0 on every fixture.
    #[serde(default)]
    pub edge_restarts: usize,
    /// Quads whose diagonal record was turned for the edge recovery only
    /// ([`MAX_DIAGONAL_TURNS`]): where an edge stays stuck even when it goes first, the quads
    /// next to it may lock the other diagonal than the one their listing names. Put back before
    /// the faces, so every quad is still recovered on its own diagonal. 0 on every fixture.
    #[serde(default)]
    pub diagonals_turned_for_edges: usize,
    /// Faces recovered with Steiner points outside the solid, where those inside could not
    /// clear the edges piercing them (the last try before a quad takes its other diagonal).
    #[serde(default)]
    pub faces_from_outside: usize,
    /// Interior nodes in the final mesh that are not surface nodes (Steiner points added by
    /// recovery inside the volume; those added outside go with the exterior tets).
    pub steiner_points_kept: usize,
    /// Tets removed outside the surface.
    pub exterior_tets: usize,
    /// How much the volume the boundary encloses changed because warped quads had to take their
    /// other diagonal (0 when every warped quad kept its `0-2` diagonal).
    pub volume_change: f64,
    /// Seconds for the Delaunay mesh of the surface nodes.
    pub seconds_delaunay: f64,
    /// Seconds for edge and face recovery.
    pub seconds_recovery: f64,
    /// Seconds for exterior removal.
    pub seconds_exterior: f64,
    /// Interior nodes added to match the size field (3.3): the first layer's seeds and the
    /// refinement's nodes.
    pub interior_nodes: usize,
    /// Of those, the first layer's seeds ([`crate::refine::seed_first_layer`]).
    #[serde(default)]
    pub first_layer_nodes: usize,
    /// Seconds for refinement.
    pub seconds_refinement: f64,
    /// Flips applied by the quality pass.
    pub improvement_flips: usize,
    /// Interior nodes added next to slivers made of surface nodes only.
    pub sliver_nodes: usize,
    /// Interior nodes added next to flat tets the polish could not fatten.
    #[serde(default)]
    pub flat_tet_nodes: usize,
    /// Interior node moves made by smoothing.
    pub smoothing_moves: usize,
    /// Seconds for the quality pass.
    pub seconds_improvement: f64,
    /// Every transformation the stage applied and kept (those of the reruns it threw away not
    /// counted).
    pub transformations: hmorph_tetops::Counters,
}

/// The inward direction at a boundary face (for Steiner points), from its outward normal.
fn inward_of(mesh: &Mesh, f: &Face) -> DVec3 {
    -crate::boundary::face_area_normal(f, |n| mesh.pos(n)).normalize_or_zero()
}

/// Builds the boundary-constrained tet mesh of `surface` (checked and outward, as
/// `prepare_surface` returns it), whose enclosed volume is `volume`.
///
/// Recovery is greedy, so the order matters: a warped quad that could only be recovered on its
/// other diagonal (changing the enclosed volume) is often recovered on its own diagonal when it
/// goes first. So the stage is rerun, up to [`MAX_RERUNS`] times, with those quads first, and the
/// run that changed the volume least is kept.
pub fn tetmesh(surface: &SurfaceMesh, volume: f64, ops: &mut TetOps) -> Result<(Mesh, TetMeshReport), TetMeshError> {
    tetmesh_with(surface, volume, ops, &TetMeshOptions::default())
}

/// A run of the stage: its mesh, report and transformation counters.
type Run = (Mesh, TetMeshReport, hmorph_tetops::Counters);

/// Keeps `run` as the best so far if it changed the enclosed volume less than the best (or is
/// the first).
fn keep_better(best: &mut Option<Run>, run: Run) {
    if best.as_ref().is_none_or(|(_, b, _)| run.1.volume_change.abs() < b.volume_change.abs()) {
        *best = Some(run);
    }
}

/// Settings of the stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TetMeshOptions {
    /// The interior nodes (3.3): among them the size field's growth away from the surface
    /// ([`RefineOptions::grading`](crate::refine::RefineOptions::grading)): `0`, the default,
    /// keeps the local quad size everywhere (the paper's field); a large model's interior takes
    /// far fewer tets at `0.2` to `0.5`.
    pub refine: crate::refine::RefineOptions,
}

impl TetMeshOptions {
    /// The settings of a tet mesh for the advancing front: the defaults with the first layer of
    /// interior nodes seeded ([`crate::refine::FIRST_LAYER`] quad sizes inward of each smooth
    /// surface node), which the front takes as its first layer's top nodes. What `hmorph mesh`
    /// uses; `hmorph tetmesh` and [`TetMeshOptions::default`] seed none.
    pub fn for_front() -> TetMeshOptions {
        let refine = crate::refine::RefineOptions { first_layer: crate::refine::FIRST_LAYER, ..Default::default() };
        TetMeshOptions { refine }
    }
}

/// [`tetmesh`] with settings.
pub fn tetmesh_with(
    surface: &SurfaceMesh,
    volume: f64,
    ops: &mut TetOps,
    opts: &TetMeshOptions,
) -> Result<(Mesh, TetMeshReport), TetMeshError> {
    let start = ops.counters;
    let mut sliver_first: Vec<ConstraintId> = Vec::new();
    let mut best: Option<Run> = None;
    // Every run starts from the same Delaunay tets of the surface nodes: made once, copied.
    let t0 = Instant::now();
    let mut delaunay = mesh_of_surface(surface, volume);
    let nodes: Vec<NodeId> = (0..surface.points.len() as NodeId).collect();
    let (corners, _) = delaunay_of_nodes(&mut delaunay, &nodes, 0.5).map_err(TetMeshError::Delaunay)?;
    let seconds_delaunay = t0.elapsed().as_secs_f64();
    for _ in 0..=MAX_RERUNS {
        let mut run_ops = TetOps { counters: start };
        let (mesh, mut report, flipped) =
            tetmesh_once(surface, volume, delaunay.clone(), &corners, &mut run_ops, &sliver_first, DiagonalEdges::No)?;
        report.seconds_delaunay = seconds_delaunay;
        let done = flipped.is_empty();
        keep_better(&mut best, (mesh, report, run_ops.counters));
        if done || flipped.iter().all(|f| sliver_first.contains(f)) {
            break;
        }
        for f in flipped {
            if !sliver_first.contains(&f) {
                sliver_first.push(f);
            }
        }
    }
    // A run that recovers the flipped quads' own diagonals as edges, kept if it changes the
    // volume less than the best so far.
    let rerun = |diagonals: DiagonalEdges, best: &mut Option<Run>| {
        let mut run_ops = TetOps { counters: start };
        let run = tetmesh_once(surface, volume, delaunay.clone(), &corners, &mut run_ops, &sliver_first, diagonals);
        if let Ok((mesh, mut report, _)) = run {
            report.seconds_delaunay = seconds_delaunay;
            keep_better(best, (mesh, report, run_ops.counters));
        }
    };
    let relative = |r: &TetMeshReport| r.volume_change.abs() / volume.abs().max(f64::MIN_POSITIVE);
    // Where even the best run changed the volume beyond the budget (a warped quad the face passes
    // could not recover on its own diagonal, flipped as the last resort), one more run recovers
    // those quads' own diagonals with the surface's edges, before any face. Only then: it changes
    // the tets everywhere, and the front is sensitive to them.
    if best.as_ref().is_some_and(|(_, b, _)| relative(b) > VOLUME_BUDGET) && !sliver_first.is_empty() {
        rerun(DiagonalEdges::Last, &mut best);
    }
    // Where even that run would be refused, one more with those diagonals before the surface's
    // edges (on one listing of the finer bored cube the only run under the limit).
    if best.as_ref().is_some_and(|(_, b, _)| relative(b) > VOLUME_LIMIT) && !sliver_first.is_empty() {
        rerun(DiagonalEdges::First, &mut best);
    }
    let (mut mesh, mut report, counters) = best.ok_or(TetMeshError::Delaunay(Refusal::NotApplicable("no run")))?;
    let relative = relative(&report);
    if relative > VOLUME_LIMIT {
        return Err(TetMeshError::VolumeChange { relative, faces: flipped_of(&mesh, surface, volume) });
    }
    ops.counters = counters;
    refine_and_improve(&mut mesh, surface, ops, opts, &mut report);
    report.transformations = ops.counters.since(&start);
    Ok((mesh, report))
}

/// Interior nodes to the size field (paper 3.3), then the quality pass: flips and smoothing
/// taking turns, each opening moves for the other.
fn refine_and_improve(
    mesh: &mut Mesh,
    surface: &SurfaceMesh,
    ops: &mut TetOps,
    opts: &TetMeshOptions,
    report: &mut TetMeshReport,
) {
    let t = Instant::now();
    let mut size = crate::refine::surface_sizes(surface);
    // Steiner points take the mean size of the surface nodes next to them.
    size.resize(mesh.node_slots(), 0.0);
    let surface_nodes = surface.points.len();
    let steiner: Vec<NodeId> = mesh.node_ids().filter(|&n| n as usize >= surface_nodes).collect();
    for n in steiner {
        let nb: Vec<f64> = mesh
            .tets_around(n)
            .flat_map(|t| mesh.tet(t).v)
            .filter(|&m| (m as usize) < surface_nodes)
            .map(|m| size[m as usize])
            .collect();
        size[n as usize] = if nb.is_empty() { 0.0 } else { nb.iter().sum::<f64>() / nb.len() as f64 };
    }
    let seeded = crate::refine::seed_first_layer(
        mesh,
        ops,
        surface,
        &mut size,
        opts.refine.first_layer,
        opts.refine.min_distance_factor,
    );
    report.first_layer_nodes = seeded;
    report.interior_nodes = seeded + crate::refine::refine(mesh, ops, &mut size, &opts.refine);
    report.seconds_refinement = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let flips = crate::improve::ImproveOptions::default();
    // The second round retries only what the first one's changes reach.
    let mut memo = crate::Unimproved::default();
    for round in 0..2 {
        report.improvement_flips += crate::improve::improve_by_flips_with(mesh, ops, &flips, &mut memo);
        report.smoothing_moves += crate::improve::smooth_interior_with(mesh, ops, 2, &mut memo);
        if round < 1 {
            report.sliver_nodes += crate::improve::split_surface_slivers(mesh, ops, 0.2);
        }
    }
    // Then the flat tets that are left, on their smallest dihedral angle itself: moves, flips
    // (which give the moves new tets), moves again.
    report.smoothing_moves += crate::improve::polish_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
    report.improvement_flips += crate::improve::flip_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
    report.smoothing_moves += crate::improve::polish_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
    // The fans for caps of surface nodes in the stage's own mesh only, not the front's (see
    // `insert_at_flat_tets_or_fans`).
    let flat = if opts.refine.first_layer > 0.0 {
        crate::improve::insert_at_flat_tets
    } else {
        crate::improve::insert_at_flat_tets_or_fans
    };
    report.flat_tet_nodes = flat(mesh, ops, POLISH_BELOW_DEGREES, FLAT_TET_SJ_GOAL);
    // Where a tet is still under the bar, the nodes just added give the moves and flips
    // new tets to work on: the same round again, a few times at most, while it gains. Not for a
    // seeded first layer, whose thin tets under the seeds are below the bar by design (1.6
    // degrees on cube_cyls_fine) and which the front takes as it is.
    let rounds = if opts.refine.first_layer > 0.0 { 0 } else { EXTRA_POLISH_ROUNDS };
    // The smallest angle under the bar (180 where none is): the cheap filter first, so a mesh
    // that meets the bar, every fixture's, costs no inverse trigonometry.
    let smallest_angle = |m: &Mesh| {
        m.tet_ids()
            .map(|t| m.tet_points(t))
            .filter(|p| crate::improve::may_have_angle_below(p, MIN_DIHEDRAL_BAR_DEGREES))
            .map(|p| tet_dihedral_angles(&p).0)
            .fold(180.0, f64::min)
    };
    let mut before = f64::NEG_INFINITY;
    for _ in 0..rounds {
        let worst = smallest_angle(mesh);
        if worst >= MIN_DIHEDRAL_BAR_DEGREES || worst <= before {
            break;
        }
        before = worst;
        report.smoothing_moves += crate::improve::polish_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
        report.improvement_flips += crate::improve::flip_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
        report.smoothing_moves += crate::improve::polish_flat_tets(mesh, ops, POLISH_BELOW_DEGREES, 0.2);
        report.flat_tet_nodes += flat(mesh, ops, POLISH_BELOW_DEGREES, FLAT_TET_SJ_GOAL);
    }
    report.seconds_improvement = t.elapsed().as_secs_f64();
}

/// The smallest dihedral angle (degrees) the stage aims for (issue 4's bar): while a tet is
/// below it after the polish and the last round raised the smallest angle, the polish runs
/// again, up to [`EXTRA_POLISH_ROUNDS`] times (not with a seeded first layer).
pub const MIN_DIHEDRAL_BAR_DEGREES: f64 = 10.0;

/// How many more rounds of polish the stage may run for a tet under
/// [`MIN_DIHEDRAL_BAR_DEGREES`].
pub const EXTRA_POLISH_ROUNDS: usize = 3;

/// Tets with a dihedral angle below this (degrees) have their interior nodes moved by a pattern
/// search on the angle itself (see [`crate::improve::polish_flat_tets`]).
pub const POLISH_BELOW_DEGREES: f64 = 12.0;

/// The scaled Jacobian that counts as good enough when a node is added next to a flat tet: the
/// tries there are ranked by the smaller of (smallest dihedral angle / [`POLISH_BELOW_DEGREES`])
/// and (worst scaled Jacobian / this), so a try may trade scaled Jacobian above this for angle,
/// never below it. The bar is the angle (10 degrees) and the mean scaled Jacobian, not
/// the least one: at 0.08 cube_cyls_fine kept tets of 6.5 degrees (worst scaled Jacobian 0.044),
/// at 0.02 its smallest angle is 11.3 (worst scaled Jacobian 0.019, mean unchanged at 0.615);
/// cube_cyls goes from 13.1 to 13.5 degrees. The other fixtures add no such node.
pub const FLAT_TET_SJ_GOAL: f64 = 0.02;

/// A warped quad whose two splits differ in volume by at most this fraction of the enclosed
/// volume may take the diagonal the Delaunay tets offer (see `docs/tetmesh.md`).
pub const NEARLY_PLANAR: f64 = 1e-8;

/// The most the enclosed volume may change, as a fraction, through such quads (the independent
/// checker's tolerance is 1e-6).
pub const VOLUME_BUDGET: f64 = 1e-7;

/// The most the enclosed volume may change, as a fraction, before the stage refuses the surface
/// ([`TetMeshError::VolumeChange`]): the independent checker's tolerance (1e-6) less a margin
/// for the rounding of the later stages' sums.
pub const VOLUME_LIMIT: f64 = 5e-7;

/// The warped quads of `surface` that `mesh` holds on their other diagonal (their constraints'
/// diagonals are no longer `0-2`) and that change the volume by more than [`NEARLY_PLANAR`] of
/// it, the largest change first: at most five, by input position.
fn flipped_of(mesh: &Mesh, surface: &SurfaceMesh, volume: f64) -> Vec<ConstraintId> {
    let mut flipped: Vec<(f64, ConstraintId)> = mesh
        .constraint_ids()
        .filter(|&id| {
            let c = mesh.constraint(id);
            matches!(c.face, Face::Quad(q) if !is_planar(q.map(|n| surface.points[n as usize]))
                && c.diagonal != hmorph_topo::geom::Diagonal::D02)
        })
        .map(|id| (flip_volume(mesh, id).abs(), id))
        .filter(|&(dv, _)| dv > NEARLY_PLANAR * volume.abs())
        .collect();
    flipped.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    flipped.into_iter().take(5).map(|(_, id)| id).collect()
}

/// How many times [`tetmesh`] reruns to recover warped quads on their own diagonal.
pub const MAX_RERUNS: usize = 3;

/// How many times the edge recovery of one run starts again from the Delaunay tets, each time
/// with the edge it could not recover put first.
pub const MAX_EDGE_RESTARTS: usize = 4;

/// Most edges for which the edge recovery may start again with the diagonal records of the
/// quads round them turned (`blocking_quads`), each after it stayed stuck going first.
pub const MAX_DIAGONAL_TURNS: usize = 4;

/// The quads whose diagonal record may stand in the way of edge `a-b`: those holding a
/// constrained edge of a face the segment crosses, as one of their four edges. A quad's current
/// diagonal counts as a constrained edge from the start, and its triangles as constrained faces
/// where the Delaunay tets have them, so which of its two diagonals the listing names changes
/// which flips the edge recovery may make round it (on a bored cube listed from other nodes, one
/// quad's record decided whether a rim edge 0.07 from another went in at all).
fn blocking_quads(mesh: &Mesh, a: NodeId, b: NodeId) -> Vec<ConstraintId> {
    let mut blocking: Vec<[NodeId; 2]> = Vec::new();
    if let crate::segment::Walk::Faces(faces) = crate::segment::walk(mesh, a, b) {
        for f in faces {
            for i in 0..3 {
                let e = edge_key(f[i], f[(i + 1) % 3]);
                if mesh.is_constrained_edge(e[0], e[1]) && !blocking.contains(&e) {
                    blocking.push(e);
                }
            }
        }
    }
    mesh.constraint_ids()
        .filter(|&id| match mesh.constraint(id).face {
            Face::Quad(q) => (0..4).any(|i| blocking.contains(&edge_key(q[i], q[(i + 1) % 4]))),
            Face::Tri(_) => false,
        })
        .collect()
}

/// Whether a run recovers the own diagonals of the warped quads an earlier run had to flip as
/// edges, with the surface's, and where among them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DiagonalEdges {
    /// Not as edges (the faces recover them).
    No,
    /// After the surface's edges.
    Last,
    /// Before the surface's edges.
    First,
}

/// One run of the stage; also returns the warped quads it had to flip.
/// `mesh` is the Delaunay tets of the surface nodes in the box with corners `corners`.
fn tetmesh_once(
    surface: &SurfaceMesh,
    volume: f64,
    mut mesh: Mesh,
    corners: &[NodeId; 8],
    ops: &mut TetOps,
    sliver_first: &[ConstraintId],
    diagonals: DiagonalEdges,
) -> Result<(Mesh, TetMeshReport, Vec<ConstraintId>), TetMeshError> {
    let mut flipped_warped = Vec::new();
    let mut report = TetMeshReport::default();

    let t1 = Instant::now();
    let centroid = surface.points.iter().sum::<DVec3>() / surface.points.len().max(1) as f64;
    let opts = RecoveryOptions { steiner_hint: Some(centroid), ..RecoveryOptions::default() };
    let around = RecoveryOptions { steiner_around: true, max_steiner: 16, ..opts };
    let ids: Vec<ConstraintId> = mesh.constraint_ids().collect();
    // Edges first: every edge of every face, once.
    let mut edges: Vec<([NodeId; 2], DVec3)> = Vec::new();
    let mut seen = rustc_hash::FxHashSet::default();
    for &id in &ids {
        let c = *mesh.constraint(id);
        let n = c.face.nodes();
        for i in 0..n.len() {
            let e = edge_key(n[i], n[(i + 1) % n.len()]);
            if seen.insert(e) {
                edges.push((e, inward_of(&mesh, &c.face)));
            }
        }
    }
    // Unless `DiagonalEdges::No`, the warped quads an earlier run had to flip get their own diagonals
    // here too, as edges, while the tets are still the Delaunay ones: a surface of triangles gets
    // all its edges this way, and some quads it recovers that the face passes cannot.
    let mut diagonal_edges: Vec<([NodeId; 2], DVec3)> = Vec::new();
    for &id in sliver_first.iter().filter(|_| diagonals != DiagonalEdges::No) {
        let c = *mesh.constraint(id);
        if let Face::Quad(q) = c.face {
            let [a, b] = c.diagonal.ends(q);
            if seen.insert(edge_key(a, b)) {
                diagonal_edges.push((edge_key(a, b), inward_of(&mesh, &c.face)));
            }
        }
    }
    // With `DiagonalEdges::First`, before the surface's edges: recovered after them, the long
    // diagonals of the warped quads along a bored cube's bore intersection (listed from other
    // nodes) were boxed in by them, and one quad had to take its other diagonal, over
    // `VOLUME_LIMIT`; first, every one went in. (Other listings of that surface need them last.)
    if diagonals == DiagonalEdges::First {
        edges.splice(0..0, diagonal_edges);
    } else {
        edges.extend(diagonal_edges);
    }
    // The edges recovered before an edge can box it in where flips and Steiner points cannot
    // get it through (on a bore's rim, a chord between two others 0.07 of a quad away). Such an
    // edge goes first and the edges start again from the Delaunay tets, at most
    // `MAX_EDGE_RESTARTS` times (a checkpoint takes the mesh back exactly). The first run is
    // every fixture's.
    // Last, an edge still stuck when it goes first starts the edges again with the diagonal
    // records of the quads round it turned, for the edge phase only (`MAX_DIAGONAL_TURNS`).
    let counters = ops.counters;
    let mut delaunay = mesh.checkpoint();
    let mut first: Vec<usize> = Vec::new();
    let mut turned_for: Vec<usize> = Vec::new();
    let mut turned: Vec<ConstraintId> = Vec::new();
    // The edge whose blocking quads are being turned one by one, and those not tried yet.
    let mut trial: Option<(usize, Vec<ConstraintId>)> = None;
    'restart: loop {
        // After the checkpoint, so that a rollback to the Delaunay tets undoes the turns too.
        for &id in &turned {
            mesh.flip_constraint_diagonal(id);
        }
        let order: Vec<usize> = first.iter().copied().chain((0..edges.len()).filter(|i| !first.contains(i))).collect();
        for i in order {
            let ([a, b], inward) = edges[i];
            if mesh.tet_edge_exists(a, b) {
                continue;
            }
            report.missing_edges += 1;
            // Where the Steiner points inward of the edge leave the faces that cross it (a chord
            // of a concave surface, a bored cylinder's, is crossed by tets on the outside), the
            // same from the outside: nodes there go with the exterior tets. Last, points round
            // the crossing itself, on every side.
            let s = recover_edge(&mut mesh, ops, a, b, inward, &opts)
                .or_else(|e| recover_edge(&mut mesh, ops, a, b, -inward, &opts).map_err(|_| e))
                .or_else(|e| recover_edge(&mut mesh, ops, a, b, inward, &around).map_err(|_| e));
            match s {
                Ok(s) => {
                    report.recovery += s;
                    if trial.as_ref().is_some_and(|(edge, _)| *edge == i) {
                        trial = None;
                    }
                }
                Err(e) => {
                    let restart = if let Some((_, rest)) = trial.as_mut().filter(|(edge, _)| *edge == i) {
                        // The quad turned last did not let edge `i` in: the next one instead.
                        turned.pop();
                        rest.pop().map(|next| turned.push(next)).is_some()
                    } else if first.len() < MAX_EDGE_RESTARTS && !first.contains(&i) && !turned_for.contains(&i) {
                        first.push(i);
                        true
                    } else if first.contains(&i) && turned_for.len() < MAX_DIAGONAL_TURNS && !turned_for.contains(&i) {
                        // One quad at a time, lowest id first (popped from the end): turning
                        // them all at once turns quads whose own recovery then fails.
                        let mut rest: Vec<ConstraintId> =
                            blocking_quads(&mesh, a, b).into_iter().filter(|id| !turned.contains(id)).collect();
                        rest.reverse();
                        turned_for.push(i);
                        // Back in its own place among the edges: with the quads turned, what the
                        // edges before it do is what let it in on the surface as listed.
                        first.retain(|&j| j != i);
                        let next = rest.pop();
                        trial = Some((i, rest));
                        next.map(|next| turned.push(next)).is_some()
                    } else {
                        false
                    };
                    if !restart {
                        return Err(TetMeshError::Recovery(e));
                    }
                    mesh.rollback(delaunay);
                    delaunay = mesh.checkpoint();
                    ops.counters = counters;
                    report.missing_edges = 0;
                    report.recovery = RecoveryStats::default();
                    report.edge_restarts += 1;
                    report.diagonals_turned_for_edges = turned.len();
                    continue 'restart;
                }
            }
        }
        // The records back as the listing has them: the faces are recovered on their own
        // diagonals (the volume the surface encloses is defined on them).
        for &id in &turned {
            mesh.flip_constraint_diagonal(id);
        }
        mesh.commit(delaunay);
        break;
    }
    // Then faces, in three passes, each for what the one before could not do:
    // 1. flips only (a planar quad may instead take the diagonal the tets offer);
    // 2. with interior nodes: a warped quad's sliver first, then Steiner points;
    // 3. a quad's other diagonal (for a warped quad this changes the enclosed volume a little,
    //    which the report keeps and the boundary record follows).
    let flips_only = RecoveryOptions { max_steiner: 0, ..opts };
    let present = |m: &Mesh, id: ConstraintId| {
        let (t0, t1) = m.constraint(id).triangles();
        m.triangle_exists(t0) && t1.is_none_or(|t| m.triangle_exists(t))
    };
    let planar_of = |m: &Mesh, id: ConstraintId| match m.constraint(id).face {
        Face::Quad(q) => is_planar(q.map(|n| m.pos(n))),
        Face::Tri(_) => true,
    };
    // 0. The warped quads that a run before this one had to flip: their sliver (the tet between
    //    their two diagonals), before anything else changes the tets around them.
    for &id in &ids {
        let c = *mesh.constraint(id);
        if !sliver_first.contains(&id) || present(&mesh, id) || planar_of(&mesh, id) {
            continue;
        }
        if let Face::Quad(q) = c.face {
            let i = if c.diagonal == hmorph_topo::geom::Diagonal::D02 { 0 } else { 1 };
            if let Ok(s) = recover_quad_diagonal(&mut mesh, ops, q, i) {
                report.recovery += s;
                report.slivers += 1;
            }
        }
    }
    let mut pending = Vec::new();
    for &id in &ids {
        if present(&mesh, id) {
            continue;
        }
        let c = *mesh.constraint(id);
        if let Face::Quad(q) = c.face {
            let [u0, u1] = c.diagonal.flipped().triangles(q);
            if mesh.triangle_exists(u0) && mesh.triangle_exists(u1) {
                let dv = flip_volume(&mesh, id);
                // A planar quad takes the diagonal the tets offer for free; a nearly planar one
                // too, within a budget of volume change far below any check's tolerance: forcing
                // its own diagonal would leave a sliver of next to no volume between the two.
                let cheap =
                    dv.abs() <= NEARLY_PLANAR * volume && (report.volume_change + dv).abs() <= VOLUME_BUDGET * volume;
                let planar = planar_of(&mesh, id);
                if planar || cheap {
                    take_other_diagonal(&mut mesh, id, planar, &mut report);
                    continue;
                }
            }
        }
        report.missing_faces += 1;
        let inward = inward_of(&mesh, &c.face);
        match recover_face(&mut mesh, ops, id, inward, &flips_only) {
            Ok(s) => report.recovery += s,
            Err(_) => pending.push(id),
        }
    }
    let mut last_resort = Vec::new();
    for id in pending {
        if present(&mesh, id) {
            continue;
        }
        let c = *mesh.constraint(id);
        let inward = inward_of(&mesh, &c.face);
        if let (Face::Quad(q), false) = (c.face, planar_of(&mesh, id)) {
            let i = if c.diagonal == hmorph_topo::geom::Diagonal::D02 { 0 } else { 1 };
            if let Ok(s) = recover_quad_diagonal(&mut mesh, ops, q, i) {
                report.recovery += s;
            }
        }
        match recover_face(&mut mesh, ops, id, inward, &opts) {
            Ok(s) => report.recovery += s,
            Err(_) => last_resort.push(id),
        }
    }
    for id in last_resort {
        if present(&mesh, id) {
            continue;
        }
        let c = *mesh.constraint(id);
        let inward = inward_of(&mesh, &c.face);
        let err = match recover_face(&mut mesh, ops, id, inward, &opts) {
            Ok(s) => {
                report.recovery += s;
                continue;
            }
            Err(e) => e,
        };
        // The edges that pierce a face may lie outside the solid: where a quad bends over the
        // rim of a small bore, chords across the bore pierce its triangles, and Steiner points
        // inside the solid never reach them. The same from the outside, as the edges do (a node
        // there goes with the exterior tets), before the quad gives up its own diagonal.
        if let Ok(s) = recover_face(&mut mesh, ops, id, -inward, &opts) {
            report.recovery += s;
            report.faces_from_outside += 1;
            continue;
        }
        if !matches!(c.face, Face::Quad(_)) {
            return Err(TetMeshError::Recovery(err));
        }
        let planar = planar_of(&mesh, id);
        take_other_diagonal(&mut mesh, id, planar, &mut report);
        match recover_face(&mut mesh, ops, id, inward, &opts) {
            Ok(s) => {
                report.recovery += s;
                if !planar {
                    flipped_warped.push(id);
                }
            }
            // The whole run fails, and its mesh with it.
            Err(_) => return Err(TetMeshError::Recovery(err)),
        }
    }
    report.seconds_recovery = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    report.exterior_tets = remove_exterior(&mut mesh, corners);
    report.steiner_points_kept = mesh.node_count() - surface.points.len();
    report.seconds_exterior = t2.elapsed().as_secs_f64();
    Ok((mesh, report, flipped_warped))
}

/// How much the enclosed volume changes when constrained quad `id` takes its other diagonal.
fn flip_volume(mesh: &Mesh, id: ConstraintId) -> f64 {
    let c = mesh.constraint(id);
    match c.face {
        Face::Quad(q) => {
            let p = q.map(|n| mesh.pos(n));
            quad_volume_term(p, c.diagonal.flipped()) - quad_volume_term(p, c.diagonal)
        }
        Face::Tri(_) => 0.0,
    }
}

/// Gives quad `id` its other diagonal. For a warped quad the enclosed volume changes with it: the
/// report's total and the boundary record the validator checks follow.
fn take_other_diagonal(mesh: &mut Mesh, id: ConstraintId, planar: bool, report: &mut TetMeshReport) {
    let dv = if planar { 0.0 } else { flip_volume(mesh, id) };
    mesh.flip_constraint_diagonal(id);
    report.flipped_diagonals += 1;
    if dv != 0.0 {
        report.volume_change += dv;
        mesh.add_enclosed_volume(dv);
    }
}

/// A quad face's term in the divergence-theorem volume, split on diagonal `d`.
fn quad_volume_term(q: [DVec3; 4], d: hmorph_topo::geom::Diagonal) -> f64 {
    d.triangles(q).iter().map(|t| t[0].dot(t[1].cross(t[2])) / 6.0).sum()
}

fn recover_face(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    id: ConstraintId,
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    // All or nothing, with one copy of the mesh for the whole face.
    let c = *mesh.constraint(id);
    let (t0, t1) = c.triangles();
    crate::recovery::transaction(mesh, ops, |mesh, ops| {
        let mut stats = RecoveryStats::default();
        for t in std::iter::once(t0).chain(t1) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if !mesh.tet_edge_exists(a, b) {
                    stats += crate::recovery::edge_steps(mesh, ops, a, b, inward, opts)?;
                }
            }
            if !mesh.triangle_exists(t) {
                stats += crate::recovery::triangle_steps(mesh, ops, t, inward, opts)?;
            }
        }
        Ok(stats)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::surface::{generate::cube, prepare_surface, CheckOptions};

    /// The recovered tets of `surface` (no interior node yet) and the surface itself.
    fn bare_tets(surface: SurfaceMesh) -> (Mesh, SurfaceMesh) {
        let p = prepare_surface(surface, &CheckOptions::default()).unwrap();
        let volume = p.report.enclosed_volume;
        let mut delaunay = mesh_of_surface(&p.mesh, volume);
        let nodes: Vec<NodeId> = (0..p.mesh.points.len() as NodeId).collect();
        let (corners, _) = delaunay_of_nodes(&mut delaunay, &nodes, 0.5).unwrap();
        let mut ops = TetOps::default();
        let (mesh, _, _) = tetmesh_once(&p.mesh, volume, delaunay, &corners, &mut ops, &[], DiagonalEdges::No).unwrap();
        assert_eq!(mesh.node_count(), p.mesh.points.len());
        (mesh, p.mesh)
    }

    /// The first layer on the 4 x 4 x 4 unit cube's recovered tets (no interior node yet): each
    /// node inside a face seeds the lattice point a quad size inward of it, and the seeds of two
    /// faces meeting at an edge fall on one point, so they are exactly the 26 lattice points next
    /// to the surface (the 27 inner ones but the centre, two quad sizes from every face). Edge
    /// and corner nodes, whose faces are 90 degrees apart, seed none.
    #[test]
    fn the_first_layer_seeds_the_lattice_points_next_to_a_cubes_faces() {
        let (mut mesh, surface) = bare_tets(cube(4, 1.0));
        let mut ops = TetOps::default();
        let surface_nodes = surface.points.len() as NodeId;
        let mut size = crate::refine::surface_sizes(&surface);
        let seeded = crate::refine::seed_first_layer(&mut mesh, &mut ops, &surface, &mut size, 1.0, 0.6);
        assert_eq!(seeded, 26);
        assert!(hmorph_topo::validate(&mesh).is_empty());
        let mut points: Vec<[u32; 3]> = mesh
            .node_ids()
            .filter(|&n| n >= surface_nodes)
            .map(|n| {
                let q = mesh.pos(n) * 4.0;
                assert_eq!(q, q.round(), "a seed off the lattice: {}", mesh.pos(n));
                [q.x as u32, q.y as u32, q.z as u32]
            })
            .collect();
        points.sort_unstable();
        let mut expected: Vec<[u32; 3]> = Vec::new();
        for i in 1..=3 {
            for j in 1..=3 {
                for k in 1..=3 {
                    if [i, j, k] != [2, 2, 2] {
                        expected.push([i, j, k]);
                    }
                }
            }
        }
        assert_eq!(points, expected);
        // Each seed has the size of the node it came from.
        assert!(mesh.node_ids().filter(|&n| n >= surface_nodes).all(|n| size[n as usize] == 0.25));
    }

    /// At a concave edge the feature nodes seed too: a 6 x 6 x 6 block of unit cells with a
    /// 3 x 6 x 3 notch cut away has a concave edge along y at x = z = 3. Each of its nodes at
    /// y = 2, 3, 4 (those two or more cells from the ends, where the end faces' own seeds at
    /// y = 0.7 and 5.3 are not in the way) seeds the inner corners of the hexes on either face,
    /// `(3, y, 2.3)` and `(2.3, y, 3)`, and of the hex between them, `(2.3, y, 2.3)` (0.7 cell
    /// inward along each face's normal and along their sum). The convex edges and corners seed
    /// nothing of their own: every other seed is a smooth node's, 0.7 along one axis from a face
    /// node.
    #[test]
    fn a_concave_edge_seeds_the_corners_of_the_three_hexes_round_it() {
        let mut cells = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    if !(i >= 3 && k >= 3) {
                        cells.push([i, j, k]);
                    }
                }
            }
        }
        let (mut mesh, surface) = bare_tets(hmorph_topo::surface::generate::voxel_surface(&cells));
        let surface_nodes = surface.points.len() as NodeId;
        let mut size = crate::refine::surface_sizes(&surface);
        let seeded = crate::refine::seed_first_layer(&mut mesh, &mut TetOps::default(), &surface, &mut size, 0.7, 0.6);
        assert!(hmorph_topo::validate(&mesh).is_empty());
        let seeds: Vec<DVec3> = mesh.node_ids().filter(|&n| n >= surface_nodes).map(|n| mesh.pos(n)).collect();
        assert_eq!(seeds.len(), seeded);
        let at = |q: DVec3| seeds.iter().filter(|p| p.distance(q) < 1e-9).count();
        let between = |p: &DVec3| (p.x - 2.3).abs() < 1e-9 && (p.z - 2.3).abs() < 1e-9;
        for y in 2..=4 {
            let y = f64::from(y);
            for q in [DVec3::new(3.0, y, 2.3), DVec3::new(2.3, y, 3.0), DVec3::new(2.3, y, 2.3)] {
                assert_eq!(at(q), 1, "no seed at {q}");
            }
        }
        // Every other seed: two integer coordinates and one 0.3 off an integer.
        let on_axis = |p: &DVec3| {
            let off: Vec<f64> = p.to_array().iter().map(|c| (c - c.round()).abs()).collect();
            off.iter().filter(|&&o| (o - 0.3).abs() < 1e-9).count() == 1
                && off.iter().filter(|&&o| o < 1e-9).count() == 2
        };
        assert!(seeds.iter().all(|p| on_axis(p) || between(p)));
    }
}
