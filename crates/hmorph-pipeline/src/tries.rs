//! Several tries of the whole pipeline on one surface, each from its own tet mesh, and the one
//! whose final mesh has the largest share of its volume in hexes kept.
//!
//! The advancing front is sensitive to the tet mesh it starts from: on the bundled fixtures the
//! final hex share moves by several points between tet meshes that differ only in the
//! refinement's radius factor (blocky 89.6 to 98.9 % over factors 0.8 to 1.0, docs/front.md),
//! with no trend in the factor. So the same H-Morph run on a few tet meshes and the best result
//! kept gains what no single change of the front did (docs/pipeline.md, "Tries"). The tries run in
//! parallel (rayon) and each is deterministic, and the choice depends only on their results in
//! try order, so the output is the same whatever the number of threads.

use crate::error::PipelineError;
use crate::stages::{run_stages, tetmesh_stage, Progress, RunOptions, StageSeconds, Surface};
use crate::{Snapshot, Stage};
use hmorph_recover::TetMeshOptions;
use hmorph_topo::quality::hex_volume;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Most tries [`run_tries`] takes.
pub const MAX_TRIES: usize = 16;

/// The tries `hmorph mesh` takes unless told otherwise: on two cores they cost about twice the
/// wall time of one run, and the best of four gains 1.3 to 2.5 points of hex volume on the
/// fixtures over one run, 6 on a generated plate (docs/pipeline.md, "Tries").
pub const DEFAULT_TRIES: usize = 4;

/// Hex shares (percent) closer than this are equal for the choice: the sums of hex volumes of
/// two all-hex meshes differ in their last bits, and the earlier try (the default tet mesh
/// first) should win then.
pub const SHARE_TIE: f64 = 1e-6;

/// How far the tries' radius factors go from the one asked for, in try order after the first:
/// each offset below and then above it, in this order, all within `(0, 0.1]`.
const FACTOR_OFFSETS: [f64; 8] = [0.05, 0.025, 0.075, 0.0125, 0.0375, 0.0625, 0.0875, 0.1];

/// The tet stage's refinement radius factor of try `i` (from 0) around `base`: `base` itself
/// for try 0 (so one try is the plain pipeline), then `base - 0.05`, `base + 0.05`,
/// `base - 0.025`, `base + 0.025`, `base - 0.075`, and so on, all different for
/// `i < MAX_TRIES`.
pub fn try_radius_factor(base: f64, i: usize) -> f64 {
    if i == 0 {
        return base;
    }
    let offset = FACTOR_OFFSETS[((i - 1) / 2) % FACTOR_OFFSETS.len()];
    if i % 2 == 1 {
        base - offset
    } else {
        base + offset
    }
}

/// One try's figures, for reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TryOutcome {
    /// The tet stage's refinement radius factor it ran with.
    pub radius_factor: f64,
    /// Hexes in its final mesh (0 if it failed).
    pub hexes: usize,
    /// Percent of the enclosed volume in hexes in its final mesh (0 if it failed).
    pub hex_volume_pct: f64,
    /// Why it failed, if it did (one line).
    pub error: Option<String>,
    /// Seconds per stage.
    pub seconds: StageSeconds,
}

/// One try's meshes.
#[derive(Clone, Debug)]
pub struct TryRun {
    /// The tet stage's refinement radius factor.
    pub radius_factor: f64,
    /// With `keep`, the snapshot after every stage before the last, from the tet mesh on, in
    /// order; without, none.
    pub earlier: Vec<Snapshot>,
    /// The snapshot after the last stage run.
    pub result: Snapshot,
    /// Seconds per stage.
    pub seconds: StageSeconds,
}

/// What [`run_tries`] hands back: the best try's meshes and every try's figures.
#[derive(Clone, Debug)]
pub struct Tries {
    /// The try kept (see [`run_tries`] for the choice).
    pub best: TryRun,
    /// Its index in `outcomes`.
    pub chosen: usize,
    /// Every try's figures, in try order.
    pub outcomes: Vec<TryOutcome>,
}

/// Percent of the enclosed volume in hexes.
pub fn hex_volume_pct(snap: &Snapshot) -> f64 {
    let m = &snap.mesh;
    let hv: f64 = m.hex_ids().map(|h| hex_volume(&m.hex(h).v.map(|n| m.pos(n)))).sum();
    if snap.enclosed_volume > 0.0 {
        100.0 * hv / snap.enclosed_volume
    } else {
        0.0
    }
}

/// Runs the pipeline `tries` times (1 to [`MAX_TRIES`]) on `surface` up to `last`, try `i` from
/// the tet mesh of `tet` with the radius factor [`try_radius_factor`]`(tet's, i)`, in parallel,
/// and keeps the one whose last mesh has the largest hex share by volume: the tries are read in
/// order, and a later one replaces the one kept only if its share is higher by more than
/// [`SHARE_TIE`] (so of equal shares the earliest stays). A try that fails does not stop the
/// others. If every try ends with a mesh a stage left invalid ([`PipelineError::Invalid`], the
/// pyramid stage's open limit), further tries run one at a time, up to [`MAX_TRIES`] in all,
/// until one finishes (not where they end in [`PipelineError::NoPyramidFits`]); if none does,
/// or the tries failed otherwise, the first one's error is returned. `progress` hears each try's stages and front by try index. With `keep` the kept
/// try holds every stage's snapshot, else only its result.
pub fn run_tries(
    surface: &Surface,
    tet: &TetMeshOptions,
    opts: &RunOptions,
    last: Stage,
    tries: usize,
    keep: bool,
    progress: &(dyn Fn(usize, Progress) + Sync),
) -> Result<Tries, PipelineError> {
    let tries = tries.clamp(1, MAX_TRIES);
    // A triangle would stop the front after the tet stage has run: refused before it.
    if last > Stage::Tetmesh {
        let faces = &surface.prepared.mesh.faces;
        if let Some(face) = faces.iter().position(|f| matches!(f, hmorph_topo::surface::Face::Tri(_))) {
            return Err(PipelineError::NotAllQuads { file: surface.file.clone(), face });
        }
    }
    let one = |i: usize| -> Result<TryRun, PipelineError> {
        let radius_factor = try_radius_factor(tet.refine.radius_factor, i);
        let mut tet = *tet;
        tet.refine.radius_factor = radius_factor;
        progress(i, Progress::Stage(Stage::Tetmesh));
        let t = Instant::now();
        let tets = tetmesh_stage(surface, &tet)?;
        let tet_seconds = t.elapsed().as_secs_f64();
        let mut earlier = Vec::new();
        if keep && last > Stage::Tetmesh {
            earlier.push(tets.clone());
        }
        let run = run_stages(tets, last, opts, keep, &mut |p| progress(i, p))?;
        earlier.extend(run.earlier);
        let seconds = StageSeconds { tetmesh: tet_seconds, ..run.seconds };
        Ok(TryRun { radius_factor, earlier, result: run.result, seconds })
    };
    choose(tries, tet.refine.radius_factor, &one)
}

/// [`run_tries`]' choice among the tries `one` runs (try `i` is `one(i)`, radius factor
/// [`try_radius_factor`]`(base, i)`): the first `tries` in parallel, then, where every one of
/// them ended with an invalid mesh, further ones in turn (see [`run_tries`]).
fn choose(
    tries: usize,
    base: f64,
    one: &(dyn Fn(usize) -> Result<TryRun, PipelineError> + Sync),
) -> Result<Tries, PipelineError> {
    // Try 0 apart, so that there is always a first error to return if every try fails.
    let (first, rest) = rayon::join(|| one(0), || (1..tries).into_par_iter().map(one).collect::<Vec<_>>());
    let outcome_of = |i: usize, r: Result<&TryRun, &PipelineError>| match r {
        Ok(run) => TryOutcome {
            radius_factor: run.radius_factor,
            hexes: run.result.mesh.hex_count(),
            hex_volume_pct: hex_volume_pct(&run.result),
            error: None,
            seconds: run.seconds,
        },
        Err(e) => TryOutcome {
            radius_factor: try_radius_factor(base, i),
            hexes: 0,
            hex_volume_pct: 0.0,
            error: Some(e.to_string()),
            seconds: StageSeconds::default(),
        },
    };
    let mut outcomes = vec![outcome_of(0, first.as_ref())];
    // The try kept so far (with its index), or try 0's error while none has succeeded.
    let mut kept: Result<(usize, TryRun), PipelineError> = first.map(|run| (0, run));
    for (i, r) in (1..).zip(rest) {
        outcomes.push(outcome_of(i, r.as_ref()));
        let Ok(run) = r else { continue };
        let share = outcomes[i].hex_volume_pct;
        if kept.as_ref().map_or(true, |&(c, _)| share > outcomes[c].hex_volume_pct + SHARE_TIE) {
            kept = Ok((i, run));
        }
    }
    // Where every try ended with a mesh some stage left invalid (the pyramid stage's open limit:
    // an input quad that no pyramid closes, docs/pyramid.md), the next tet meshes, one at a time,
    // until one finishes: that limit depends on the exact tet mesh, where a refused surface or a
    // stuck recovery (before the refinement the tries vary) does not.
    // A surface on which no pyramid fits even without hexes (`PipelineError::NoPyramidFits`) is
    // mostly the surface's fault, and each such try costs minutes: no more tries than asked.
    let mut i = tries;
    while i < MAX_TRIES && matches!(kept, Err(PipelineError::Invalid { .. })) {
        let r = one(i);
        outcomes.push(outcome_of(i, r.as_ref()));
        if let Ok(run) = r {
            kept = Ok((i, run));
        }
        i += 1;
    }
    let (c, best) = kept?;
    Ok(Tries { best, chosen: c, outcomes })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A finished snapshot to stand for a try's result: the tet mesh of a small cube.
    fn a_result() -> Snapshot {
        let cube = hmorph_topo::surface::generate::cube(2, 1.0);
        let surface = crate::check_surface(cube, "cube").unwrap();
        tetmesh_stage(&surface, &TetMeshOptions::default()).unwrap()
    }

    fn invalid() -> PipelineError {
        PipelineError::Invalid {
            file: "cube".into(),
            stage: Stage::Pyramids,
            count: 1,
            first: hmorph_topo::Violation::MissingBoundaryFace { index: 0 },
            open_quads: Vec::new(),
        }
    }

    fn ran(i: usize, result: &Snapshot) -> TryRun {
        TryRun {
            radius_factor: try_radius_factor(0.9, i),
            earlier: Vec::new(),
            result: result.clone(),
            seconds: StageSeconds::default(),
        }
    }

    #[test]
    fn where_every_try_leaves_an_invalid_mesh_the_next_tet_meshes_are_tried_in_turn() {
        let result = a_result();
        // Tries 0 to 4 end with an invalid mesh, try 5 finishes: with 2 asked for, 3 more run
        // after them, one at a time, and the sixth is kept.
        let one = |i: usize| if i < 5 { Err(invalid()) } else { Ok(ran(i, &result)) };
        let t = choose(2, 0.9, &one).unwrap();
        assert_eq!(t.chosen, 5);
        assert_eq!(t.outcomes.len(), 6);
        assert!(t.outcomes[..5].iter().all(|o| o.error.is_some()));
        assert_eq!(t.outcomes[5].radius_factor, try_radius_factor(0.9, 5));
        // None finishes: MAX_TRIES in all, and the first one's error.
        let never = |_: usize| Err(invalid());
        assert!(matches!(choose(2, 0.9, &never), Err(PipelineError::Invalid { .. })));
        // Another failure (here a refused surface's) is not a matter of the tet mesh: no more
        // tries than asked.
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let refused = |_: usize| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Err(PipelineError::NotAllQuads { file: "cube".into(), face: 0 })
        };
        assert!(choose(2, 0.9, &refused).is_err());
        assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 2);
        // Nor is a surface no pyramid fits on even without hexes.
        calls.store(0, std::sync::atomic::Ordering::Relaxed);
        let unfit = |_: usize| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Err(PipelineError::NoPyramidFits { file: "cube".into(), count: 1, at: [0.0; 3] })
        };
        assert!(matches!(choose(2, 0.9, &unfit), Err(PipelineError::NoPyramidFits { .. })));
        assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 2);
        // One finished try among the asked ones: nothing more runs.
        let second = |i: usize| if i == 1 { Ok(ran(i, &result)) } else { Err(invalid()) };
        let t = choose(3, 0.9, &second).unwrap();
        assert_eq!((t.chosen, t.outcomes.len()), (1, 3));
    }
}
