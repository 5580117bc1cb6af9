//! One function per stage of the paper, each taking the mesh the one before handed back.

use crate::error::PipelineError;
use crate::snapshot::{FrontEnd, Snapshot};
use hmorph_front::{Advancer, FrontOptions, KeepOut};
use hmorph_recover::{tetmesh_with, TetMeshOptions};
use hmorph_smooth::{smooth_globally, smooth_globally_except, GlobalOptions, GlobalReport};
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::{ConstraintKind, ElemKind, NodeId};
use hmorph_topo::surface::{prepare_surface, CheckOptions, Face, PreparedSurface};
use hmorph_topo::{validate_with, ValidateOptions, Violation, VolumeMesh};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// The stages, in pipeline order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Stage {
    /// The boundary-constrained tet mesh (paper steps 2-3).
    Tetmesh,
    /// The advancing front that turns tets into hexes (steps 4-6).
    Front,
    /// The pyramids on every quad still facing tets (step 8); the mesh then conforms.
    Pyramids,
    /// Global smoothing of every interior node with one measure for every kind (3.14).
    Smooth,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 4] = [Stage::Tetmesh, Stage::Front, Stage::Pyramids, Stage::Smooth];

    /// The stage's name as the CLI spells it (`tetmesh`, `front`, `pyramids`, `smooth`).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Tetmesh => "tetmesh",
            Stage::Front => "front",
            Stage::Pyramids => "pyramids",
            Stage::Smooth => "smooth",
        }
    }

    /// The stage named `name` (as [`Stage::name`] spells it).
    pub fn from_name(name: &str) -> Option<Stage> {
        Stage::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The stage after this one.
    pub fn next(self) -> Option<Stage> {
        match self {
            Stage::Tetmesh => Some(Stage::Front),
            Stage::Front => Some(Stage::Pyramids),
            Stage::Pyramids => Some(Stage::Smooth),
            Stage::Smooth => None,
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A checked input surface, named as it was read.
#[derive(Clone, Debug)]
pub struct Surface {
    /// The file it came from (or any name given to [`check_surface`]).
    pub file: String,
    /// The surface with its check report (closed, manifold, outward, enclosed volume).
    pub prepared: PreparedSurface,
}

/// Reads a surface file (.obj, .msh, .vtk, .vtu, .gltf, .glb) and checks it: closed, manifold,
/// outward, no degenerate face, no self-intersection.
pub fn read_surface(path: &Path) -> Result<Surface, PipelineError> {
    let mesh = hmorph_io::read_surface(path)?;
    check_surface(mesh, &path.display().to_string())
}

/// Checks a surface already in memory; `file` names it in errors.
pub fn check_surface(mesh: hmorph_topo::SurfaceMesh, file: &str) -> Result<Surface, PipelineError> {
    let prepared = prepare_surface(mesh, &CheckOptions::default())
        .map_err(|source| PipelineError::Surface { file: file.to_string(), source })?;
    Ok(Surface { file: file.to_string(), prepared })
}

/// The first stage: the boundary-constrained tet mesh of the surface (its quads kept as pairs
/// of triangles), refined to the surface's size field and improved. The mesh is validated.
pub fn tetmesh_stage(surface: &Surface, opts: &TetMeshOptions) -> Result<Snapshot, PipelineError> {
    let mut ops = TetOps::default();
    let volume = surface.prepared.report.enclosed_volume;
    let (mesh, tetmesh) = tetmesh_with(&surface.prepared.mesh, volume, &mut ops, opts)
        .map_err(|source| PipelineError::TetMesh { file: surface.file.clone(), source })?;
    let snap = Snapshot {
        stage: Stage::Tetmesh,
        surface: surface.file.clone(),
        enclosed_volume: volume,
        tet_options: *opts,
        mesh,
        tetmesh,
        front: None,
        front_end: None,
        pyramids: None,
        front_retries: 0,
        front_resumes: 0,
        smoothing_before_pyramids: None,
        smoothing: None,
    };
    checked(snap)
}

/// When the front stops early, and where it forms no hex. The front always ends at a valid
/// mesh, so the pyramids can follow whenever it stops.
#[derive(Clone, Debug, Default)]
pub struct FrontLimits {
    /// Stop once this many hexes are formed.
    pub max_hexes: Option<usize>,
    /// Stop at the first step that ends after this instant (the step under way finishes, so
    /// the front stops at most one proto-hex late).
    pub deadline: Option<Instant>,
    /// Regions no hex may have a node in (`Advancer::keep_out`).
    pub keep_out: Vec<KeepOut>,
}

/// Where the front is, for progress displays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrontProgress {
    /// Hexes formed so far.
    pub hexes: u64,
    /// Proto-hexes tried so far.
    pub attempts: u64,
    /// Fronts still facing tets (failed ones included).
    pub fronts_left: u64,
    /// The level being processed.
    pub level: u32,
}

/// How many front steps pass between two progress reports (counting the live fronts walks them
/// all, so not after every step).
const PROGRESS_EVERY: u64 = 32;

/// The second stage: the advancing front (paper steps 4-6) on a tet-stage snapshot, until every
/// front is processed or failed, or a limit is reached. `progress` hears about the front every
/// few steps and once at the end. The mesh is valid after every step, so a stop at a limit
/// hands back a mesh the pyramid stage can finish.
pub fn front_stage(
    snap: Snapshot,
    opts: &FrontOptions,
    limits: &FrontLimits,
    progress: &mut dyn FnMut(FrontProgress),
) -> Result<Snapshot, PipelineError> {
    let mut snap = expect_stage(snap, Stage::Tetmesh, Stage::Front)?;
    let mut ops = TetOps::default();
    let mut opts = *opts;
    if let Some(m) = limits.max_hexes {
        opts.max_hexes = opts.max_hexes.min(m);
    }
    let mut adv = Advancer::new(&snap.mesh, &ops, opts)
        .map_err(|source| PipelineError::Front { file: snap.surface.clone(), source })?;
    adv.keep_out(&limits.keep_out);
    let mut end = FrontEnd::Finished;
    let mut steps = 0u64;
    let report_now = |adv: &Advancer, ops: &TetOps, progress: &mut dyn FnMut(FrontProgress)| {
        let r = adv.report(ops);
        progress(FrontProgress {
            hexes: r.hexes,
            attempts: r.attempts,
            fronts_left: r.fronts_left,
            level: adv.fronts().next_level().unwrap_or(r.max_level),
        });
    };
    loop {
        if limits.deadline.is_some_and(|d| Instant::now() >= d) {
            end = FrontEnd::TimeLimit;
            break;
        }
        if adv.step(&mut snap.mesh, &mut ops).is_none() {
            break;
        }
        steps += 1;
        if steps % PROGRESS_EVERY == 0 {
            report_now(&adv, &ops, progress);
        }
    }
    let report = adv.report(&ops);
    if end == FrontEnd::Finished && report.hexes as usize >= opts.max_hexes {
        end = FrontEnd::MaxHexes;
    }
    report_now(&adv, &ops, progress);
    snap.stage = Stage::Front;
    snap.front = Some(report);
    snap.front_end = Some(end);
    checked(snap)
}

/// The pyramids (paper 3.15): a pyramid on every quad that still faces tets, so the mesh conforms
/// with standard elements. With `global`, the global smoothing of 3.14 runs first, as in the
/// paper's order: it fattens the slivers the front leaves against its quads, so more of them take
/// a pyramid and fewer hexes go back to tets (cutblock keeps 962 hexes instead of 918). The
/// result passes the finished-mesh validation (every input quad a face of a hex or pyramid, every
/// element positive), or this is an error.
///
/// The smoothing moves nodes next to the quads, and on some meshes that leaves a quad no pyramid
/// fits (the generated sphere and twisted prism): then it runs again from the front's mesh with
/// the interior nodes near the open quads frozen, and if a quad is still left open, the pyramids
/// are formed on the mesh as the front left it; `smoothing_before_pyramids` says which.
pub fn pyramid_stage(snap: Snapshot, global: Option<&GlobalOptions>) -> Result<Snapshot, PipelineError> {
    pyramid_stage_with(snap, global, &mut |mesh| hmorph_pyramid::form_pyramids(mesh, &mut TetOps::default()))
}

/// [`pyramid_stage`] with the pyramids formed by `form` (so that the retries after the smoothing
/// can be tested without a surface whose pyramids happen to need them).
fn pyramid_stage_with(
    snap: Snapshot,
    global: Option<&GlobalOptions>,
    form: &mut dyn FnMut(&mut hmorph_topo::Mesh) -> hmorph_pyramid::PyramidReport,
) -> Result<Snapshot, PipelineError> {
    let snap = expect_stage(snap, Stage::Front, Stage::Pyramids)?;
    let mut finish = |mut s: Snapshot| {
        s.pyramids = Some(form(&mut s.mesh));
        s.stage = Stage::Pyramids;
        s
    };
    if let Some(g) = global {
        // First everywhere; then, if some quad is left open, with the nodes near the open quads
        // left where the front put them (where the pyramids closed every quad before).
        let mut frozen: Vec<NodeId> = Vec::new();
        let mut last = None;
        for _ in 0..2 {
            let mut trial = snap.clone();
            let report = smooth_globally_except(&mut trial.mesh, &mut TetOps::default(), g, &frozen);
            trial.smoothing_before_pyramids = Some(PreSmoothing { report, kept: true, frozen: frozen.len() });
            let trial = finish(trial);
            if stage_violations(&trial).is_empty() {
                return Ok(trial);
            }
            frozen = near_open_quads(&snap.mesh, &trial.mesh, &frozen);
            last = trial.smoothing_before_pyramids;
        }
        let mut plain = finish(snap);
        plain.smoothing_before_pyramids = last.map(|p| PreSmoothing { kept: false, ..p });
        return checked(plain);
    }
    checked(finish(snap))
}

/// The global smoothing the pyramid stage ran before its pyramids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PreSmoothing {
    /// What the smoothing did.
    pub report: GlobalReport,
    /// Whether its mesh was kept (`false`: some quad took no pyramid on it even with the nodes
    /// near such quads frozen, and the pyramids were formed on the mesh as the front left it).
    pub kept: bool,
    /// Nodes left in place because a quad near them took no pyramid in a first try (0: the
    /// first try closed every quad).
    pub frozen: usize,
}

/// The interior nodes of `before` within two element edges of the quads `after` leaves facing
/// tets, added to `frozen` (ascending, each once). `after` is `before` smoothed and given its
/// pyramids: its node ids for `before`'s nodes are the same.
fn near_open_quads(before: &hmorph_topo::Mesh, after: &hmorph_topo::Mesh, frozen: &[NodeId]) -> Vec<NodeId> {
    let mut near = frozen.to_vec();
    for id in hmorph_pyramid::quads_facing_tets(after) {
        if let hmorph_topo::Face::Quad(q) = after.constraint(id).face {
            near.extend(q.into_iter().filter(|&n| before.node_exists(n)));
        }
    }
    for _ in 0..2 {
        let ring: Vec<NodeId> = near
            .iter()
            .flat_map(|&n| before.star(n).iter().flat_map(|&e| before.elem_nodes(e).iter().copied()))
            .collect();
        near.extend(ring);
        near.sort_unstable();
        near.dedup();
    }
    near.retain(|&n| before.node(n).tag == hmorph_topo::NodeTag::Interior);
    near
}

/// The global smoothing (paper 3.14, `hmorph_smooth::global`) on the finished mesh, now with its
/// pyramids: every interior node moved where that raises the worst element around it, on one
/// measure for every kind; no element inverts, no hex gets worse. The mesh still passes the
/// finished-mesh validation, or this is an error.
pub fn smooth_stage(snap: Snapshot, opts: &GlobalOptions) -> Result<Snapshot, PipelineError> {
    let mut snap = expect_stage(snap, Stage::Pyramids, Stage::Smooth)?;
    let mut ops = TetOps::default();
    snap.smoothing = Some(smooth_globally(&mut snap.mesh, &mut ops, opts));
    snap.stage = Stage::Smooth;
    checked(snap)
}

/// The settings of every stage after the tet mesh, for [`run_to`].
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The advancing front's settings.
    pub front: FrontOptions,
    /// When the front stops early.
    pub limits: FrontLimits,
    /// The global smoothing's settings, before the pyramids and in the smooth stage; `None`:
    /// no global smoothing at all (and [`run_to`] ends at the pyramids).
    pub global: Option<GlobalOptions>,
    /// How many times at most the front is resumed where the pyramid stage gave hexes back
    /// (each pass from the one before; the result with the most volume in hexes is handed
    /// back, see [`front_then_pyramids`]). 0: never. Default [`RESUME_PASSES`].
    pub resume_passes: usize,
    /// After those passes, how many more at most give back also the hexes with an edge of an
    /// input quad still facing tets (the holes of the first layer),
    /// each from the best result so far and kept only where it holds more of the volume in
    /// hexes; they stop at the first that does not. 0: none. Default [`HOLE_PASSES`].
    pub hole_passes: usize,
}

/// The default of [`RunOptions::hole_passes`]. Over 36 tet meshes each (docs/pipeline.md), two
/// such passes after the eight resume passes gain the generated plate with three holes 4.0
/// points and cutblock 0.1, and none runs on a mesh whose first layer is whole; given back in
/// every pass instead, the holes' hexes lose on cube_cyls (-1.8), whose holes are many.
pub const HOLE_PASSES: usize = 2;

/// The default of [`RunOptions::resume_passes`]. Over 36 tet meshes each (docs/pipeline.md),
/// one pass gains most of it; five gain 0.4-0.6 points more than three on cutblock and
/// cube_cyls, and eight 0.2-0.4 more than five, which since the pyramid stage's bounds costs
/// about what five did before them.
pub const RESUME_PASSES: usize = 8;

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            front: FrontOptions::default(),
            limits: FrontLimits::default(),
            global: Some(GlobalOptions::default()),
            resume_passes: RESUME_PASSES,
            hole_passes: HOLE_PASSES,
        }
    }
}

/// Runs the stages after `snap`'s up to and including `last` (none if `snap` is already there).
pub fn run_to(
    snap: Snapshot,
    last: Stage,
    opts: &RunOptions,
    progress: &mut dyn FnMut(FrontProgress),
) -> Result<Snapshot, PipelineError> {
    let run = run_stages(snap, last, opts, false, &mut |p| {
        if let Progress::Front(f) = p {
            progress(f)
        }
    })?;
    Ok(run.result)
}

/// What [`run_stages`] reports as it goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// This stage starts (the front and the pyramids run together: `Front` starts both).
    Stage(Stage),
    /// Where the front is, every few steps and at its end.
    Front(FrontProgress),
}

/// Seconds each stage took in one run (0 for a stage not run). The front's and the pyramids'
/// include their reruns ([`front_then_pyramids`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageSeconds {
    /// The tet mesh.
    pub tetmesh: f64,
    /// The advancing front.
    pub front: f64,
    /// The pyramids (with the global smoothing before them).
    pub pyramids: f64,
    /// The last global smoothing.
    pub smooth: f64,
}

/// The snapshots and seconds of [`run_stages`].
#[derive(Clone, Debug)]
pub struct StagesRun {
    /// With `keep`, the snapshot after each stage that ran before the last, in order (the
    /// front's before the pyramids'); without, none.
    pub earlier: Vec<Snapshot>,
    /// The snapshot after the last stage run (the one given if no stage ran).
    pub result: Snapshot,
    /// Seconds per stage.
    pub seconds: StageSeconds,
}

/// Runs the stages after `snap`'s up to and including `last` as `hmorph mesh` does: the front
/// and the pyramids together ([`front_then_pyramids`]) when both run, so that a front whose
/// mesh the pyramids cannot finish runs again; no smooth stage without `opts.global`. With
/// `keep`, every stage's snapshot is handed back (for writing them), else only the result.
pub fn run_stages(
    snap: Snapshot,
    last: Stage,
    opts: &RunOptions,
    keep: bool,
    progress: &mut dyn FnMut(Progress),
) -> Result<StagesRun, PipelineError> {
    let mut earlier = Vec::new();
    let mut seconds = StageSeconds::default();
    let mut snap = snap;
    while snap.stage < last {
        let Some(next) = snap.stage.next() else { break };
        if next == Stage::Smooth && opts.global.is_none() {
            break;
        }
        progress(Progress::Stage(next));
        let t = Instant::now();
        if snap.stage == Stage::Tetmesh && last >= Stage::Pyramids {
            let both = front_then_pyramids(snap, opts, &mut |p| progress(Progress::Front(p)))?;
            seconds.front += both.seconds_front;
            seconds.pyramids += both.seconds_pyramids;
            if keep {
                earlier.push(both.front);
            }
            snap = both.pyramids;
        } else {
            snap = match (next, &opts.global) {
                (Stage::Front, _) => {
                    front_stage(snap, &opts.front, &opts.limits, &mut |p| progress(Progress::Front(p)))?
                }
                (Stage::Pyramids, g) => pyramid_stage(snap, g.as_ref())?,
                (_, Some(g)) => smooth_stage(snap, g)?,
                (_, None) => break,
            };
            let took = t.elapsed().as_secs_f64();
            match next {
                Stage::Front => seconds.front += took,
                Stage::Pyramids => seconds.pyramids += took,
                _ => seconds.smooth += took,
            }
        }
        if keep && snap.stage < last {
            earlier.push(snap.clone());
        }
    }
    // Kept as the last stage's clone when the loop ended without running the next one.
    if earlier.last().is_some_and(|s| s.stage == snap.stage) {
        earlier.pop();
    }
    Ok(StagesRun { earlier, result: snap, seconds })
}

/// The front and then the pyramids on a tet-stage snapshot, both meshes handed back, with the
/// seconds each took.
#[derive(Clone, Debug)]
pub struct FrontThenPyramids {
    /// The mesh after the front that the pyramids were formed on.
    pub front: Snapshot,
    /// The mesh after the pyramids.
    pub pyramids: Snapshot,
    /// Seconds of the front stage (every run of it).
    pub seconds_front: f64,
    /// Seconds of the pyramid stage (every run of it).
    pub seconds_pyramids: f64,
}

/// Most reruns of [`front_then_pyramids`] that keep the open quads free of hexes before the
/// reruns halve the front.
pub const MAX_KEEP_OUT_RUNS: usize = 3;

/// The ball kept free of hexes round a quad left open, as a multiple of the ball through the
/// quad's nodes: 2 takes in the hexes on the quad and next to it.
pub const KEEP_OUT_GROWTH: f64 = 2.0;

/// [`front_stage`], then [`pyramid_stage`]. Where the pyramids cannot close every quad on the
/// front's mesh even after their rescues (a front that ran into many levels of small hexes can
/// leave the tets at an input quad so that no pyramid fits it), the front runs again from the tet
/// mesh: first, up to [`MAX_KEEP_OUT_RUNS`] times, with the balls round the quads left open kept
/// free of hexes ([`KEEP_OUT_GROWTH`] times the ball through each quad's nodes, added to those of
/// the runs before); then allowed half as many hexes as it made, and so on down to none (a tet
/// mesh takes its pyramids). `front_retries` in the front report's snapshot counts these runs. So the pipeline hands back a
/// finished mesh wherever the tet mesh takes pyramids, and one quad left open costs the hexes
/// round it, not half of them.
///
/// Where the pyramid stage finishes the mesh but gives hexes back (faces no pyramid fits, mostly
/// thin wedges between two of the front's faces), the front is resumed up to
/// [`RunOptions::resume_passes`] times: those hexes go back to tets in the front's mesh, the
/// front goes on from there (a neighbouring front can now take the wedge into its own hex), and
/// the pyramids run on the result. Each pass goes
/// on from the one before, and the result whose hexes hold the most of the volume, the first
/// one included, is handed back (`front_resumes` counts the passes that led to it). So the
/// passes never make the result worse. Then up to [`RunOptions::hole_passes`] more passes from
/// the best give back also the hexes beside the input quads still facing tets, each kept only
/// where it gains.
pub fn front_then_pyramids(
    tets: Snapshot,
    opts: &RunOptions,
    progress: &mut dyn FnMut(FrontProgress),
) -> Result<FrontThenPyramids, PipelineError> {
    rerun_until_finished(tets, opts, progress, &mut |front| pyramid_stage(front, opts.global.as_ref()))
}

/// [`front_then_pyramids`] with the pyramid stage given (so that the reruns can be tested
/// without a surface whose front happens to need one).
fn rerun_until_finished(
    tets: Snapshot,
    opts: &RunOptions,
    progress: &mut dyn FnMut(FrontProgress),
    pyramids: &mut dyn FnMut(Snapshot) -> Result<Snapshot, PipelineError>,
) -> Result<FrontThenPyramids, PipelineError> {
    let mut limits = opts.limits.clone();
    let (mut seconds_front, mut seconds_pyramids) = (0.0, 0.0);
    let mut retries = 0;
    let mut keep_out_runs = 0;
    let mut asked_bare = false;
    loop {
        let t = Instant::now();
        let mut front = front_stage(tets.clone(), &opts.front, &limits, progress)?;
        front.front_retries = retries;
        seconds_front += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let done = pyramids(front.clone());
        seconds_pyramids += t.elapsed().as_secs_f64();
        match done {
            Ok(finished) => {
                // Each pass goes on from the one before, also where that one held less of the
                // volume in hexes (the next may gain more from it: 36-mesh means +0.1 to +0.3
                // against stopping there), and the best of them all is handed back.
                let mut best_volume = crate::tries::hex_volume_pct(&finished);
                let mut best = (front, finished);
                let mut latest: Option<(Snapshot, Snapshot)> = None;
                for _ in 0..opts.resume_passes {
                    let (f, p) = latest.as_ref().unwrap_or(&best);
                    let mut times = (0.0, 0.0);
                    let again = resume_where_given_back(
                        f,
                        p,
                        GiveBack::WithFaceNeighbours,
                        opts,
                        &limits,
                        &mut times,
                        pyramids,
                    );
                    seconds_front += times.0;
                    seconds_pyramids += times.1;
                    let Some(next) = again else { break };
                    let volume = crate::tries::hex_volume_pct(&next.1);
                    if volume > best_volume {
                        (best_volume, best, latest) = (volume, next, None);
                    } else {
                        latest = Some(next);
                    }
                }
                // A hole pass from the best that does not gain would give the same mesh from
                // the same best again: the first that does not gain ends them.
                for _ in 0..opts.hole_passes {
                    let mut times = (0.0, 0.0);
                    let (f, p) = &best;
                    let again =
                        resume_where_given_back(f, p, GiveBack::AlsoBesideHoles, opts, &limits, &mut times, pyramids);
                    seconds_front += times.0;
                    seconds_pyramids += times.1;
                    let Some(next) = again else { break };
                    let volume = crate::tries::hex_volume_pct(&next.1);
                    if volume <= best_volume {
                        break;
                    }
                    (best_volume, best) = (volume, next);
                }
                let (front, pyramids) = best;
                return Ok(FrontThenPyramids { front, pyramids, seconds_front, seconds_pyramids });
            }
            Err(PipelineError::Invalid { open_quads, .. }) if front.mesh.hex_count() > 0 => {
                // The open quads' nodes are the front's (the pyramid stage adds apexes only).
                let open: Vec<[NodeId; 4]> =
                    open_quads.into_iter().filter(|q| q.iter().all(|&n| front.mesh.node_exists(n))).collect();
                // A quad the pyramids leave open on the tets alone stays open whatever the front
                // does: asked once, before any rerun, so that such a surface costs one more
                // pyramid stage, not a dozen reruns of both (a gmsh bored cube ran for more than
                // ten minutes that way before its error).
                if !open.is_empty() && !asked_bare {
                    asked_bare = true;
                    let bare_limits = FrontLimits { max_hexes: Some(0), ..limits.clone() };
                    let t = Instant::now();
                    let bare = front_stage(tets.clone(), &opts.front, &bare_limits, progress)?;
                    seconds_front += t.elapsed().as_secs_f64();
                    let t = Instant::now();
                    let done = pyramids(bare);
                    seconds_pyramids += t.elapsed().as_secs_f64();
                    match done {
                        // With no hex, the quads left open are input quads: their nodes stand in
                        // the tet mesh where they stand in every later one.
                        Err(PipelineError::Invalid { open_quads, .. }) if !open_quads.is_empty() => {
                            let q = open_quads[0].map(|n| tets.mesh.pos(n));
                            let c = (q[0] + q[1] + q[2] + q[3]) / 4.0;
                            return Err(PipelineError::NoPyramidFits {
                                file: tets.surface.clone(),
                                count: open_quads.len(),
                                at: c.to_array(),
                            });
                        }
                        Err(e) => return Err(e),
                        Ok(_) => {}
                    }
                }
                if !open.is_empty() && keep_out_runs < MAX_KEEP_OUT_RUNS {
                    keep_out_runs += 1;
                    for q in open {
                        limits.keep_out.push(KeepOut::around(&q.map(|n| front.mesh.pos(n)), KEEP_OUT_GROWTH));
                    }
                } else {
                    let made = front.front.as_ref().map_or(0, |r| r.hexes as usize);
                    limits.max_hexes = Some(made / 2);
                }
                retries += 1;
            }
            Err(e) => return Err(e),
        }
    }
}

/// The hexes of `mesh` that `finished` (a later stage's mesh) no longer has, by their nodes.
fn hexes_given_back(mesh: &hmorph_topo::Mesh, finished: &hmorph_topo::Mesh) -> Vec<u32> {
    let sorted = |mut v: [NodeId; 8]| {
        v.sort_unstable();
        v
    };
    let kept: std::collections::HashSet<[NodeId; 8]> = finished.hex_ids().map(|h| sorted(finished.hex(h).v)).collect();
    mesh.hex_ids().filter(|&h| !kept.contains(&sorted(mesh.hex(h).v))).collect()
}

/// `hexes` and every hex that shares a face with one of them, ascending: what a resumed pass
/// splits back into tets. A given-back hex alone leaves a hole walled by the faces of the hexes
/// built around it, which a resumed front often fills with the same hex again; with those hexes
/// in tets too, it builds that corner anew. Measured over 36 tet meshes, eight passes each,
/// against the given-back hexes alone: blocky +0.26 (0.07), cutblock +1.16 (0.12), cube_cyls
/// +0.63 (0.20), the generated plate +1.06 (0.32); two rings, or the hexes sharing an edge, lose
/// on cutblock and cube_cyls (docs/pipeline.md).
fn with_face_neighbours(mesh: &hmorph_topo::Mesh, hexes: &[u32]) -> Vec<u32> {
    let mut out = hexes.to_vec();
    for &h in hexes {
        let v = mesh.hex(h).v;
        for &n in &v {
            for e in mesh.star(n) {
                if e.kind() != ElemKind::Hex || e.slot() == h {
                    continue;
                }
                // Four shared nodes: a face (two hexes share at most one).
                if mesh.hex(e.slot()).v.iter().filter(|m| v.contains(m)).count() >= 4 {
                    out.push(e.slot());
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// What a resumed pass splits back into tets besides the hexes the pyramid stage gave back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum GiveBack {
    /// Those and the hexes sharing a face with them ([`with_face_neighbours`]): a resume pass.
    WithFaceNeighbours,
    /// Those, and the hexes beside the first layer's holes ([`beside_first_layer_holes`]): a
    /// hole pass (none where the first layer has no hole).
    AlsoBesideHoles,
}

/// The hexes with an edge of an input quad that still faces tets, ascending. Such a quad is a
/// hole in the first layer and, as the layers above it, the tets and pyramids over it (on
/// cutblock's default tet mesh every tet and pyramid is within three quad sizes of the surface,
/// and the 74 holes' columns hold about all of their volume). The hexes round a hole are
/// usually what made it: built from different sides, they lean their upright edges at a corner
/// of the quad apart (a `Topology` failure), and the front, resumed without them, builds that
/// part of the layer again in another order. A hole with a node in a region kept free of hexes
/// (`keep_out`, the reruns' balls) is left out: no hex can fill it.
fn beside_first_layer_holes(mesh: &hmorph_topo::Mesh, keep_out: &[KeepOut]) -> Vec<u32> {
    let hex_with = |a: NodeId, b: NodeId| {
        mesh.star(a)
            .iter()
            .filter(move |e| e.kind() == ElemKind::Hex && mesh.hex(e.slot()).v.contains(&b))
            .map(|e| e.slot())
    };
    let mut out = Vec::new();
    for c in hmorph_pyramid::quads_facing_tets(mesh) {
        let cf = mesh.constraint(c);
        let (ConstraintKind::Boundary, Face::Quad(q)) = (cf.kind, cf.face) else { continue };
        if q.iter().any(|&n| KeepOut::any_contains(keep_out, mesh.pos(n))) {
            continue;
        }
        out.extend((0..4).flat_map(|i| hex_with(q[i], q[(i + 1) % 4])));
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// One resumed pass of the front where the pyramid stage gave hexes back
/// ([`RunOptions::resume_passes`], [`RunOptions::hole_passes`]): in the front's mesh, the hexes
/// `finished` no longer has, the hexes sharing a face with them ([`with_face_neighbours`]) and,
/// for a hole pass, the hexes beside the first layer's holes ([`beside_first_layer_holes`]) go
/// back to tets as the pyramid stage splits them ([`hmorph_pyramid::dissolve_hex`]); the front
/// goes on from that mesh ([`Advancer::resume`]); then the pyramids again. (The front may build
/// a hex given back again on the same nodes: with the fronts around it changed, its faces may
/// now take pyramids; forbidding that was measured and cost, docs/pipeline.md.)
/// Returns the pair (resumed front's snapshot, finished mesh); `None` where nothing goes back,
/// the front did not run to its end (a hex or time limit) or a stage fails. `times` gets
/// the seconds of the front and of the pyramids.
fn resume_where_given_back(
    front: &Snapshot,
    finished: &Snapshot,
    give_back: GiveBack,
    opts: &RunOptions,
    limits: &FrontLimits,
    times: &mut (f64, f64),
    pyramids: &mut dyn FnMut(Snapshot) -> Result<Snapshot, PipelineError>,
) -> Option<(Snapshot, Snapshot)> {
    if front.front_end != Some(FrontEnd::Finished) || limits.max_hexes.is_some() {
        return None;
    }
    if limits.deadline.is_some_and(|d| Instant::now() >= d) {
        return None;
    }
    let t = Instant::now();
    let mut mesh = front.mesh.clone();
    let given_back = hexes_given_back(&mesh, &finished.mesh);
    let gone = match give_back {
        GiveBack::WithFaceNeighbours => with_face_neighbours(&mesh, &given_back),
        GiveBack::AlsoBesideHoles => {
            // Without a hole, a hole pass would only be one more resume pass from the best.
            let beside = beside_first_layer_holes(&mesh, &limits.keep_out);
            if beside.is_empty() {
                return None;
            }
            let mut all = with_face_neighbours(&mesh, &given_back);
            all.extend(beside);
            all.sort_unstable();
            all.dedup();
            all
        }
    };
    if gone.is_empty() {
        return None;
    }
    for h in gone {
        // A hex the pyramid stage could split can be split here too (the same faces, fewer
        // pyramids); one that cannot simply stays.
        let _ = hmorph_pyramid::dissolve_hex(&mut mesh, h);
    }
    let mut ops = TetOps::default();
    let mut adv = Advancer::resume(&mesh, &ops, opts.front).ok()?;
    adv.keep_out(&limits.keep_out);
    // The run's deadline holds in a pass too (the mesh is valid whenever the front stops).
    let mut end = FrontEnd::Finished;
    loop {
        if limits.deadline.is_some_and(|d| Instant::now() >= d) {
            end = FrontEnd::TimeLimit;
            break;
        }
        if adv.step(&mut mesh, &mut ops).is_none() {
            break;
        }
    }
    let mut resumed = front.clone();
    resumed.mesh = mesh;
    resumed.front_end = Some(end);
    resumed.front = front.front.as_ref().map(|r| r.then(&adv.report(&ops)));
    resumed.front_resumes += 1;
    let resumed = checked(resumed).ok()?;
    times.0 += t.elapsed().as_secs_f64();
    let t = Instant::now();
    let done = pyramids(resumed.clone());
    times.1 += t.elapsed().as_secs_f64();
    Some((resumed, done.ok()?))
}

/// `snap` if it is at `wanted`, the stage before `running`; else an error naming the stages.
fn expect_stage(snap: Snapshot, wanted: Stage, running: Stage) -> Result<Snapshot, PipelineError> {
    if snap.stage == wanted {
        Ok(snap)
    } else {
        Err(PipelineError::Snapshot {
            file: snap.surface.clone(),
            what: format!("the {running} stage runs after {wanted}, this mesh is after {}", snap.stage),
        })
    }
}

/// `snap` if its mesh validates for its stage (the finished-mesh checks after the pyramids).
fn checked(snap: Snapshot) -> Result<Snapshot, PipelineError> {
    let violations = stage_violations(&snap);
    match violations.first() {
        None => Ok(snap),
        Some(first) => Err(PipelineError::Invalid {
            file: snap.surface.clone(),
            stage: snap.stage,
            count: violations.len(),
            first: first.clone(),
            open_quads: violations
                .iter()
                .filter_map(|v| match v {
                    Violation::SplitQuad { quad } => Some(*quad),
                    _ => None,
                })
                .collect(),
        }),
    }
}

/// What the validator finds wrong with `snap`'s mesh for its stage: the finished-mesh checks
/// from the pyramids on, the in-progress ones before.
pub(crate) fn stage_violations(snap: &Snapshot) -> Vec<hmorph_topo::Violation> {
    let opts = ValidateOptions { finished: snap.stage >= Stage::Pyramids, ..ValidateOptions::default() };
    validate_with(&snap.mesh, &opts)
}

impl Snapshot {
    /// The mesh as standard cells (tets, pyramids, hexes; input nodes first). After the front
    /// stage, hex faces still facing pairs of tets do not conform as standard elements: the
    /// meshes from the pyramid stage on are finished ones.
    pub fn to_volume(&self) -> VolumeMesh {
        self.mesh.to_volume()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::surface::generate::cube;

    /// A pyramid stage that refuses the front's mesh `refusals` times with `first` (and the quads
    /// `open` left facing tets), and then runs for real.
    fn refusing_with(
        refusals: usize,
        first: hmorph_topo::Violation,
        open: Vec<[NodeId; 4]>,
        opts: &RunOptions,
    ) -> impl FnMut(Snapshot) -> Result<Snapshot, PipelineError> + '_ {
        let mut left = refusals;
        move |front: Snapshot| {
            if left > 0 {
                left -= 1;
                return Err(PipelineError::Invalid {
                    file: front.surface.clone(),
                    stage: Stage::Pyramids,
                    count: 1,
                    first: first.clone(),
                    open_quads: open.clone(),
                });
            }
            pyramid_stage(front, opts.global.as_ref())
        }
    }

    /// [`refusing_with`] a violation that names no open quad (so no region can be kept free of
    /// hexes: the reruns halve the front).
    fn refusing(refusals: usize, opts: &RunOptions) -> impl FnMut(Snapshot) -> Result<Snapshot, PipelineError> + '_ {
        refusing_with(refusals, hmorph_topo::Violation::MissingBoundaryFace { index: 0 }, Vec::new(), opts)
    }

    /// A pyramid stage that forms nothing its first `refusals` calls (every quad is left facing
    /// tets, as where no pyramid fits), and then forms them for real.
    fn forming_after(refusals: usize) -> impl FnMut(&mut hmorph_topo::Mesh) -> hmorph_pyramid::PyramidReport {
        let mut left = refusals;
        move |mesh: &mut hmorph_topo::Mesh| {
            if left > 0 {
                left -= 1;
                let quads = hmorph_pyramid::quads_facing_tets(mesh).len();
                return hmorph_pyramid::PyramidReport { quads, quads_left: quads, ..Default::default() };
            }
            hmorph_pyramid::form_pyramids(mesh, &mut TetOps::default())
        }
    }

    /// On the all-hex 4 x 4 x 4 cube, a hex on a face's middle quad split back into tets leaves
    /// that input quad a hole; the hexes beside it are the four on the quads across its edges
    /// (each with one of its edges), not the four across its corners nor the hexes above.
    #[test]
    fn the_hexes_beside_a_hole_of_the_first_layer_are_those_on_its_edges() {
        use hmorph_topo::mesh::{NodeTag, HEX_FACES};
        let surface = check_surface(cube(4, 1.0), "cube").unwrap();
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        let opts = RunOptions::default();
        let front = front_stage(tets, &opts.front, &opts.limits, &mut |_| {}).unwrap();
        let mut mesh = front.mesh;
        assert_eq!(mesh.hex_count(), 64);
        assert!(beside_first_layer_holes(&mesh, &[]).is_empty(), "no hole in an all-hex mesh");
        let fixed = |m: &hmorph_topo::Mesh, n: NodeId| m.node(n).tag == NodeTag::Boundary;
        // A hex with four input nodes has one face on the surface and no node on a cube edge.
        let h = mesh.hex_ids().find(|&h| mesh.hex(h).v.iter().filter(|&&n| fixed(&mesh, n)).count() == 4).unwrap();
        let v = mesh.hex(h).v;
        let quad = HEX_FACES.iter().map(|f| f.map(|i| v[i])).find(|q| q.iter().all(|&n| fixed(&mesh, n))).unwrap();
        hmorph_pyramid::dissolve_hex(&mut mesh, h).unwrap();
        let beside = beside_first_layer_holes(&mesh, &[]);
        assert_eq!(beside.len(), 4, "{beside:?}");
        let mut edges_taken = [false; 4];
        for &g in &beside {
            let gv = mesh.hex(g).v;
            let shared: Vec<usize> = (0..4).filter(|&i| gv.contains(&quad[i])).collect();
            assert_eq!(shared.len(), 2, "hex {g} shares an edge of the hole, no more");
            // Corners i and i + 1 (mod 4): edge i.
            let i = (0..4).find(|&i| shared.contains(&i) && shared.contains(&((i + 1) % 4))).expect("an edge");
            edges_taken[i] = true;
        }
        assert_eq!(edges_taken, [true; 4], "one hex on each edge");
        // Kept free of hexes (a rerun's ball round it), the hole is left out: no hex can fill it.
        let ball = KeepOut::around(&quad.map(|n| mesh.pos(n)), KEEP_OUT_GROWTH);
        assert!(beside_first_layer_holes(&mesh, &[ball]).is_empty());
    }

    #[test]
    fn where_the_smoothed_mesh_leaves_quads_open_the_nodes_near_them_stay_and_then_all() {
        let surface = check_surface(cube(3, 1.0), "cube").unwrap();
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        let opts = RunOptions::default();
        let limits = FrontLimits { max_hexes: Some(4), ..FrontLimits::default() };
        let front = front_stage(tets, &opts.front, &limits, &mut |_| {}).unwrap();
        let g = opts.global.as_ref();
        // Open after the first try: the second smooths with the nodes near the open quads
        // frozen, and is kept.
        let once = pyramid_stage_with(front.clone(), g, &mut forming_after(1)).unwrap();
        let pre = once.smoothing_before_pyramids.as_ref().unwrap();
        assert!(pre.kept);
        assert!(pre.frozen > 0, "the nodes near the open quads stay");
        assert!(stage_violations(&once).is_empty());
        // Open after both: the pyramids go on the mesh as the front left it.
        let twice = pyramid_stage_with(front.clone(), g, &mut forming_after(2)).unwrap();
        assert!(!twice.smoothing_before_pyramids.as_ref().unwrap().kept);
        let plain = pyramid_stage(front.clone(), None).unwrap();
        assert!(twice.mesh == plain.mesh, "the same mesh as without the smoothing");
        // Open every time: an error, not a mesh with open quads.
        let err = pyramid_stage_with(front, g, &mut forming_after(3)).unwrap_err();
        assert!(matches!(err, PipelineError::Invalid { .. }), "{err}");
    }

    /// A pyramid stage that leaves `quad` open on its first call (as one whose rescues fail there
    /// does) and then runs for real.
    fn open_once(quad: [NodeId; 4], opts: &RunOptions) -> impl FnMut(Snapshot) -> Result<Snapshot, PipelineError> + '_ {
        refusing_with(1, hmorph_topo::Violation::SplitQuad { quad }, vec![quad], opts)
    }

    /// One quad left open costs the hexes round it, not half the front: the rerun keeps a ball
    /// round the quad free of hexes and forms every hex it can elsewhere.
    #[test]
    fn a_quad_the_pyramids_leave_open_is_kept_free_of_hexes_in_the_rerun() {
        use hmorph_topo::mesh::HEX_FACES;
        let surface = check_surface(cube(4, 1.0), "cube").unwrap();
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        // The rerun alone: a hole pass after it (the rerun leaves holes beside the ball) would
        // add its hexes to the report's.
        let opts = RunOptions { hole_passes: 0, ..RunOptions::default() };
        let full = front_stage(tets.clone(), &opts.front, &opts.limits, &mut |_| {}).unwrap();
        let made = full.front.as_ref().unwrap().hexes as usize;
        // The bottom face of the first hex: a quad on the cube's surface.
        let h = full.mesh.hex_ids().next().unwrap();
        let quad = HEX_FACES[0].map(|i| full.mesh.hex(h).v[i]);
        let ball = KeepOut::around(&quad.map(|n| full.mesh.pos(n)), KEEP_OUT_GROWTH);
        let done = rerun_until_finished(tets, &opts, &mut |_| {}, &mut open_once(quad, &opts)).unwrap();
        assert_eq!(done.front.front_retries, 1);
        assert_eq!(done.front.front_end, Some(FrontEnd::Finished), "not halved");
        let m = &done.front.mesh;
        for h in m.hex_ids() {
            assert!(m.hex(h).v.iter().all(|&n| !ball.contains(m.pos(n))), "hex {h} has a node in the kept-out ball");
        }
        let again = done.front.front.as_ref().unwrap();
        assert!(again.hexes > 0 && (again.hexes as usize) < made, "{} of {made} hexes", again.hexes);
        assert!(again.failures.get(&hmorph_front::FailReason::KeptOut).is_some_and(|&n| n > 0));
        assert!(stage_violations(&done.pyramids).is_empty());
    }

    /// A quad the pyramids leave open even on the tets alone ends the run after that one more
    /// pyramid stage, with an error that says so, instead of the reruns (three kept-out balls,
    /// then the front halved down to no hex).
    #[test]
    fn a_quad_no_pyramid_fits_even_without_hexes_ends_the_run_at_once() {
        use hmorph_topo::mesh::HEX_FACES;
        let surface = check_surface(cube(3, 1.0), "cube").unwrap();
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        let opts = RunOptions::default();
        let full = front_stage(tets.clone(), &opts.front, &opts.limits, &mut |_| {}).unwrap();
        let h = full.mesh.hex_ids().next().unwrap();
        let quad = HEX_FACES[0].map(|i| full.mesh.hex(h).v[i]);
        let mut never = refusing_with(usize::MAX, hmorph_topo::Violation::SplitQuad { quad }, vec![quad], &opts);
        let mut calls = 0;
        let mut counted = |s: Snapshot| {
            calls += 1;
            never(s)
        };
        let err = rerun_until_finished(tets, &opts, &mut |_| {}, &mut counted).unwrap_err();
        assert!(matches!(err, PipelineError::NoPyramidFits { count: 1, .. }), "{err}");
        assert_eq!(calls, 2, "the front's own run and the one without hexes");
    }

    #[test]
    fn a_front_whose_mesh_the_pyramids_refuse_runs_again_with_half_the_hexes() {
        let surface = check_surface(cube(3, 1.0), "cube").unwrap();
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        let opts = RunOptions::default();
        let full = front_stage(tets.clone(), &opts.front, &opts.limits, &mut |_| {}).unwrap();
        let made = full.front.as_ref().unwrap().hexes as usize;
        assert!(made >= 4, "the cube's front makes hexes to halve ({made})");
        let both = rerun_until_finished(tets.clone(), &opts, &mut |_| {}, &mut refusing(2, &opts)).unwrap();
        assert_eq!(both.front.front_retries, 2);
        assert_eq!(both.front.front_end, Some(FrontEnd::MaxHexes));
        assert_eq!(both.front.front.as_ref().unwrap().hexes as usize, made / 2 / 2);
        assert_eq!(both.pyramids.stage, Stage::Pyramids);
        assert_eq!(both.pyramids.pyramids.as_ref().unwrap().quads_left, 0);
        assert!(stage_violations(&both.pyramids).is_empty());
        // A mesh the pyramids refuse even without a hex is an error, not an endless rerun.
        let err = rerun_until_finished(tets, &opts, &mut |_| {}, &mut refusing(usize::MAX, &opts)).unwrap_err();
        assert!(matches!(err, PipelineError::Invalid { .. }), "{err}");
    }
}
