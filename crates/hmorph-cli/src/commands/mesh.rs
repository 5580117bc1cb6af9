//! `hmorph mesh`: the whole pipeline (tet mesh, advancing front, pyramids) on one surface or on
//! many in parallel, stopping early on request, resuming from and writing stage snapshots. The
//! mesh written is what the last stage run handed back, validated by that stage; after the
//! pyramids it conforms with standard elements. The summary is the paper's Table 2 per kind.

use super::quality::KindStats;
use crate::error::CliError;
use hmorph_front::{FrontOptions, FrontReport};
use hmorph_pipeline::{run_stages, run_tries, FrontEnd, FrontLimits, Progress, RunOptions, Snapshot, Stage};
use hmorph_pyramid::PyramidReport;
use hmorph_recover::{TetMeshOptions, TetMeshReport};
use hmorph_smooth::{GlobalOptions, GlobalReport};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Everything `mesh` was asked to do, apart from the inputs and outputs.
#[derive(Clone, Debug)]
pub struct MeshArgs {
    /// The tet stage's settings.
    pub tet: TetMeshOptions,
    /// Stop the front after this many hexes.
    pub max_hexes: Option<usize>,
    /// Stop the front once the run has taken this long.
    pub time_limit: Option<Duration>,
    /// The last stage to run.
    pub stop_after: Stage,
    /// Whether to smooth globally (before the pyramids and as the last stage).
    pub global_smooth: bool,
    /// Write the mesh after each stage run into this directory.
    pub snapshot_dir: Option<PathBuf>,
    /// Also write the summary as JSON here (a directory when meshing several surfaces).
    pub report: Option<PathBuf>,
    /// Put wall-clock figures into the JSON report too (it then differs between runs).
    pub report_timings: bool,
    /// No progress bar.
    pub quiet: bool,
    /// The output format in a directory (`vtu`, `msh`, `vtk`).
    pub format: String,
    /// Parallel jobs for several surfaces (`None`: one per core).
    pub jobs: Option<usize>,
    /// How many tet meshes to run the pipeline from (the best result is kept).
    pub tries: usize,
    /// Most times the front is resumed where the pyramids gave hexes back.
    pub resume_passes: usize,
    /// Most passes after those that give back the hexes beside the first layer's holes too.
    pub hole_passes: usize,
}

/// Seconds per stage (0 for a stage not run here).
#[derive(Serialize, Debug, Default, Clone)]
pub struct Seconds {
    /// Reading and checking the surface, or reading the snapshot.
    pub read: f64,
    /// The tet mesh.
    pub tetmesh: f64,
    /// The advancing front.
    pub front: f64,
    /// The pyramids.
    pub pyramids: f64,
    /// The global smoothing.
    pub smooth: f64,
    /// Writing the mesh (and snapshots).
    pub write: f64,
    /// Wall-clock of all the tries together, from the tet mesh on (they run in parallel; the
    /// stages' figures above are the kept try's own).
    pub all_tries: f64,
}

/// What `mesh` prints, and `--report` writes as one JSON object.
#[derive(Serialize, Debug)]
pub struct MeshSummary {
    /// The input surface.
    pub surface: String,
    /// The mesh written.
    pub output: String,
    /// The last stage run (`tetmesh`, `front`, `pyramids`).
    pub stage: &'static str,
    /// Why the front stopped (`finished`, `max_hexes`, `time_limit`), once it ran.
    pub front_end: Option<&'static str>,
    /// Times the front ran again with fewer hexes because the pyramids could not finish its mesh.
    pub front_retries: usize,
    /// Times the front was resumed where the pyramids had given hexes back or beside the holes
    /// of the first layer, in the passes that led to the mesh written.
    pub front_resumes: usize,
    /// Nodes of the mesh written.
    pub nodes: usize,
    /// Elements of all kinds.
    pub elements: usize,
    /// Per kind present (`"hex"`, `"pyramid"`, `"tet"`): count, shares, scaled Jacobian.
    pub kinds: BTreeMap<&'static str, KindStats>,
    /// Sum of the elements' volumes.
    pub volume: f64,
    /// The volume the input surface encloses.
    pub enclosed_volume: f64,
    /// The tet stage's settings.
    pub tet_options: TetMeshOptions,
    /// The tet mesh stage's report.
    pub tetmesh: TetMeshReport,
    /// The advancing front's report, once it ran.
    pub front: Option<FrontReport>,
    /// The pyramid stage's report, once it ran.
    pub pyramids: Option<PyramidReport>,
    /// The global smoothing the pyramid stage ran first (quality per kind before and after, and
    /// whether its mesh was kept).
    pub smoothing_before_pyramids: Option<hmorph_pipeline::PreSmoothing>,
    /// The smooth stage's report (quality per kind before and after), once it ran.
    pub smoothing: Option<GlobalReport>,
    /// Seconds per stage.
    pub seconds: Seconds,
    /// Hexes formed per second of the front stage (0 when it did not run here).
    pub hexes_per_second: f64,
    /// Edges between two warped input quads whose 0-2 diagonals disagree, so that the hexes on
    /// the two cannot split their shared face alike unless it is planar (0 when resumed from a
    /// snapshot; `hmorph diagonals`, docs/surface.md).
    pub warped_edges_disagreeing: usize,
    /// Every try's figures (one entry per tet mesh run from, in try order; none when resumed
    /// from a snapshot).
    pub tries: Vec<hmorph_pipeline::TryOutcome>,
    /// The index (from 0) of the try kept; none when resumed from a snapshot.
    pub chosen_try: Option<usize>,
}

/// One input: a surface file or a snapshot to resume from.
#[derive(Clone, Debug)]
pub enum Input {
    /// A surface, run from the start.
    Surface(PathBuf),
    /// A snapshot, run from the stage after its own.
    Snapshot(PathBuf),
}

impl Input {
    fn path(&self) -> &Path {
        match self {
            Input::Surface(p) | Input::Snapshot(p) => p,
        }
    }
}

/// Meshes one input into `output`, or several into the directory `output` (one summary line
/// each, in input order; a failed input does not stop the others; the exit code is 1 if any
/// failed).
pub fn run(inputs: &[Input], output: &Path, args: &MeshArgs) -> Result<ExitCode, CliError> {
    let into_dir = inputs.len() > 1 || output.is_dir() || output.as_os_str().to_string_lossy().ends_with('/');
    if !into_dir {
        // An output name the writers do not know fails now, not after the meshing.
        hmorph_io::check_volume_output(output)?;
        let input = &inputs[0];
        let bar = progress_bar(args.quiet, false);
        let summary = mesh_one(input, output, args.report.as_deref(), args, &bar)?;
        bar.finish_and_clear();
        print_summary(&summary)?;
        return Ok(ExitCode::SUCCESS);
    }
    std::fs::create_dir_all(output)
        .map_err(|e| CliError::input(output, format!("cannot create the directory: {e}")))?;
    if let Some(r) = &args.report {
        std::fs::create_dir_all(r).map_err(|e| CliError::input(r, format!("cannot create the directory: {e}")))?;
    }
    let jobs: Vec<(&Input, PathBuf, Option<PathBuf>)> = {
        let mut seen = BTreeMap::new();
        let mut jobs = Vec::new();
        for input in inputs {
            let stem = input.path().file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            if let Some(other) = seen.insert(stem.clone(), input.path()) {
                return Err(CliError::input(
                    input.path(),
                    format!("its output name {stem} is that of {} too", other.display()),
                ));
            }
            let out = output.join(format!("{stem}.{}", args.format));
            let report = args.report.as_ref().map(|r| r.join(format!("{stem}.json")));
            jobs.push((input, out, report));
        }
        jobs
    };
    let bar = progress_bar(args.quiet, true);
    bar.set_length(jobs.len() as u64);
    let hidden = ProgressBar::hidden();
    let work = || -> Vec<Result<MeshSummary, CliError>> {
        jobs.par_iter()
            .map(|(input, out, report)| {
                let mut one = args.clone();
                if let Some(dir) = &args.snapshot_dir {
                    let stem = input.path().file_stem().unwrap_or_default();
                    one.snapshot_dir = Some(dir.join(stem));
                }
                let r = mesh_one(input, out, report.as_deref(), &one, &hidden);
                bar.inc(1);
                r
            })
            .collect()
    };
    let results = match args.jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| CliError::Output(format!("cannot start {n} jobs: {e}")))?
            .install(work),
        None => work(),
    };
    bar.finish_and_clear();
    let mut failed = 0;
    for r in results {
        match r {
            Ok(s) => out!("{}", one_line(&s)),
            Err(e) => {
                failed += 1;
                // Like every error, on stderr; a closed stderr must not stop the other lines.
                let _ = writeln!(std::io::stderr(), "hmorph: {e}");
            }
        }
    }
    Ok(if failed == 0 { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// A spinner for one mesh (the stage and the front's counts) or a bar of surfaces done; hidden
/// with `--quiet` or when stderr is not a terminal.
fn progress_bar(quiet: bool, batch: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    let style = if batch {
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} surfaces meshed")
    } else {
        ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
    };
    if let Ok(style) = style {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.enable_steady_tick(Duration::from_millis(120));
    bar
}

/// The pipeline on one input: read, run the stages up to `--stop-after` (writing snapshots),
/// write the mesh and the report.
fn mesh_one(
    input: &Input,
    output: &Path,
    report: Option<&Path>,
    args: &MeshArgs,
    bar: &ProgressBar,
) -> Result<MeshSummary, CliError> {
    let start = Instant::now();
    let mut seconds = Seconds::default();
    let deadline = args.time_limit.map(|d| start + d);
    let opts = RunOptions {
        front: FrontOptions::default(),
        limits: FrontLimits { max_hexes: args.max_hexes, deadline, ..FrontLimits::default() },
        global: args.global_smooth.then(GlobalOptions::default),
        resume_passes: args.resume_passes,
        hole_passes: args.hole_passes,
    };
    let keep = args.snapshot_dir.is_some();
    let mut warped_edges_disagreeing = 0;
    let (snap, tries, chosen_try) = match input {
        Input::Surface(path) => {
            bar.set_message(format!("{}: checking the surface", path.display()));
            let surface = hmorph_pipeline::read_surface(path)?;
            seconds.read = start.elapsed().as_secs_f64();
            warped_edges_disagreeing = surface.prepared.report.warped_edges_disagreeing;
            let name = path.display().to_string();
            // The tries are judged on the finished mesh: a run that stops before the pyramids
            // takes one (its snapshot then resumes to what one try gives).
            let n = if args.stop_after >= Stage::Pyramids { args.tries } else { 1 };
            let progress = |i: usize, p: Progress| {
                let which = if n > 1 { format!("try {}/{n}: ", i + 1) } else { String::new() };
                bar.set_message(format!("{name}: {which}{}", progress_text(p)));
            };
            let t = Instant::now();
            let tries = run_tries(&surface, &args.tet, &opts, args.stop_after, n, keep, &progress)?;
            seconds.all_tries = t.elapsed().as_secs_f64();
            let s = tries.best.seconds;
            (seconds.tetmesh, seconds.front, seconds.pyramids, seconds.smooth) =
                (s.tetmesh, s.front, s.pyramids, s.smooth);
            let (snapshots, last) = (tries.best.earlier, tries.best.result);
            for snap in &snapshots {
                save(snap, args, &mut seconds)?;
            }
            save(&last, args, &mut seconds)?;
            (last, tries.outcomes, Some(tries.chosen))
        }
        Input::Snapshot(path) => {
            bar.set_message(format!("{}: reading the snapshot", path.display()));
            let snap = Snapshot::read(path)?;
            seconds.read = start.elapsed().as_secs_f64();
            if snap.stage > args.stop_after {
                return Err(CliError::input(
                    path,
                    format!("the snapshot is after the {} stage, past --stop-after {}", snap.stage, args.stop_after),
                ));
            }
            if snap.stage == args.stop_after {
                (snap, Vec::new(), None)
            } else {
                let name = snap.surface.clone();
                let run = run_stages(snap, args.stop_after, &opts, keep, &mut |p| {
                    bar.set_message(format!("{name}: {}", progress_text(p)))
                })?;
                let s = run.seconds;
                (seconds.front, seconds.pyramids, seconds.smooth) = (s.front, s.pyramids, s.smooth);
                let (snapshots, last) = (run.earlier, run.result);
                for snap in &snapshots {
                    save(snap, args, &mut seconds)?;
                }
                save(&last, args, &mut seconds)?;
                (last, Vec::new(), None)
            }
        }
    };

    bar.set_message(format!("{}: writing {}", snap.surface, output.display()));
    let t = Instant::now();
    let vol = snap.to_volume();
    let stats = super::quality::report(&vol);
    hmorph_io::write_volume(output, &vol, &super::convert::standard_cell_data(&vol))?;
    seconds.write += t.elapsed().as_secs_f64();
    let hexes = snap.front.as_ref().map_or(0, |f| f.hexes);
    let hexes_per_second = if seconds.front > 0.0 { hexes as f64 / seconds.front } else { 0.0 };
    let summary = MeshSummary {
        surface: snap.surface.clone(),
        output: output.display().to_string(),
        stage: snap.stage.name(),
        front_end: snap.front_end.map(|e| match e {
            FrontEnd::Finished => "finished",
            FrontEnd::MaxHexes => "max_hexes",
            FrontEnd::TimeLimit => "time_limit",
        }),
        front_retries: snap.front_retries,
        front_resumes: snap.front_resumes,
        nodes: stats.nodes,
        elements: stats.elements,
        kinds: stats.kinds,
        volume: stats.volume,
        enclosed_volume: snap.enclosed_volume,
        tet_options: snap.tet_options,
        tetmesh: snap.tetmesh,
        front: snap.front,
        pyramids: snap.pyramids,
        smoothing_before_pyramids: snap.smoothing_before_pyramids,
        smoothing: snap.smoothing,
        seconds,
        hexes_per_second,
        warped_edges_disagreeing,
        tries,
        chosen_try,
    };
    if let Some(r) = report {
        // Mesh and report go together: without its report, the mesh is taken back too.
        let written = report_json(&summary, args.report_timings)
            .and_then(|json| hmorph_io::write_text(r, &json).map_err(CliError::from));
        if let Err(e) = written {
            let _ = std::fs::remove_file(output);
            return Err(e);
        }
    }
    Ok(summary)
}

/// The progress bar's text for a stage starting or the front's counts.
fn progress_text(p: Progress) -> String {
    match p {
        Progress::Stage(Stage::Tetmesh) => "tet mesh".to_string(),
        Progress::Stage(Stage::Front) => "front".to_string(),
        Progress::Stage(Stage::Pyramids) => "pyramids".to_string(),
        Progress::Stage(Stage::Smooth) => "global smoothing".to_string(),
        Progress::Front(p) => {
            format!("front, level {}: {} hexes, {} tried, {} fronts left", p.level, p.hexes, p.attempts, p.fronts_left)
        }
    }
}

/// Writes `snap` as `DIR/<stage>.hmorph` when `--snapshot DIR` was given.
fn save(snap: &Snapshot, args: &MeshArgs, seconds: &mut Seconds) -> Result<(), CliError> {
    let Some(dir) = &args.snapshot_dir else { return Ok(()) };
    let t = Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| CliError::input(dir, format!("cannot create the directory: {e}")))?;
    snap.write(&dir.join(format!("{}.hmorph", snap.stage)))?;
    seconds.write += t.elapsed().as_secs_f64();
    Ok(())
}

/// The report as pretty JSON. Without `timings`, every wall-clock figure (keys starting with
/// `seconds`, and `hexes_per_second`) is left out, so equal runs write equal reports.
fn report_json(summary: &MeshSummary, timings: bool) -> Result<String, CliError> {
    let mut value = serde_json::to_value(summary).map_err(|e| CliError::Output(e.to_string()))?;
    if !timings {
        drop_timings(&mut value);
    }
    let mut text = serde_json::to_string_pretty(&value).map_err(|e| CliError::Output(e.to_string()))?;
    text.push('\n');
    Ok(text)
}

fn drop_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !k.starts_with("seconds") && k != "hexes_per_second");
            map.values_mut().for_each(drop_timings);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(drop_timings),
        _ => {}
    }
}

/// The batch line: input, output, counts and hex share.
fn one_line(s: &MeshSummary) -> String {
    let kind = |k: &str| s.kinds.get(k).map_or((0, 0.0), |k| (k.count, k.share_volume_pct));
    let (hexes, hex_pct) = kind("hex");
    format!(
        "{} -> {}: {} elements ({} hexes, {:.2}% of the volume; {} pyramids; {} tets), {} nodes, {:.1} s",
        s.surface,
        s.output,
        s.elements,
        hexes,
        hex_pct,
        kind("pyramid").0,
        kind("tet").0,
        s.nodes,
        s.seconds.read + stages_seconds(&s.seconds) + s.seconds.write
    )
}

/// Seconds from the tet mesh to the last stage: every try's wall-clock where tries ran, else the
/// stages' own.
fn stages_seconds(t: &Seconds) -> f64 {
    if t.all_tries > 0.0 {
        t.all_tries
    } else {
        t.tetmesh + t.front + t.pyramids + t.smooth
    }
}

/// The summary as the paper's Table 2 (tets, pyramids, hexes: number, % of elements, % of
/// volume; total elements; nodes), with the scaled Jacobian per kind, then the stages.
fn print_summary(s: &MeshSummary) -> Result<(), CliError> {
    out!("{} -> {} (after the {} stage)", s.surface, s.output, s.stage);
    print_table2(&s.kinds, s.elements, s.nodes, "  ")?;
    if let Some(f) = &s.front {
        // Only with `FrontOptions::drop_conflicting_sides`, off by default.
        let dropped = match f.dropped_sides {
            0 => String::new(),
            n => format!("{n} conflicting side fronts left out, "),
        };
        let end = match s.front_end {
            Some("max_hexes") if s.front_retries > 0 => {
                ", rerun with fewer hexes: the pyramids could not finish the mesh of the full front"
            }
            Some("max_hexes") => ", stopped at --max-hexes",
            Some("time_limit") => ", stopped at --time-limit",
            _ if s.front_retries > 0 => ", rerun with the quads the pyramids left open kept free of hexes",
            _ => "",
        };
        let end = match s.front_resumes {
            0 => end.to_string(),
            1 => format!("{end}, resumed once where hexes went back to tets"),
            n => format!("{end}, resumed {n} times where hexes went back to tets"),
        };
        out!(
            "  front: {} hexes, {} proto-hexes tried, {} failed, {} seams ({} made planar), {} corners merged, \
             {} faces made planar ({} hexes on their other numbering), {} hexes on the picked front where 3.6's base \
             failed, {dropped}{} fronts left, {} levels{end}",
            f.hexes,
            f.attempts,
            f.total_failures(),
            f.seams,
            f.seams_planar,
            f.top_merges,
            f.flattened_faces,
            f.flattened_other_numbering,
            f.own_base_hexes,
            f.fronts_left,
            f.max_level
        );
    }
    if s.warped_edges_disagreeing > 0 && s.front.is_some() {
        out!(
            "  note: on {} edges between warped input quads the quads' 0-2 diagonals disagree, and the hexes there must follow them; `hmorph diagonals` lists them so they meet (more hexes, another enclosed volume)",
            s.warped_edges_disagreeing
        );
    }
    if let Some(p) = &s.pyramids {
        out!(
            "  pyramids: {} quads facing tets: {} merged, {} after a transformation, {} on a new apex; \
             {} quads pushed into their hex; {} hexes back to tets where no pyramid fit",
            p.quads,
            p.merged,
            p.transformed,
            p.apex,
            p.pushed,
            p.hexes_dissolved
        );
    }
    let kind = |name: &str, b: &hmorph_smooth::global::KindQuality, a: &hmorph_smooth::global::KindQuality| {
        if b.count == 0 {
            return format!("no {name}");
        }
        format!("{name} min {:.4} -> {:.4}, mean {:.4} -> {:.4}", b.min_sj, a.min_sj, b.mean_sj, a.mean_sj)
    };
    let before = s.smoothing_before_pyramids.as_ref();
    let undone = before.is_some_and(|p| !p.kept);
    let when =
        if undone { "before the pyramids (undone: a quad took no pyramid on it)" } else { "before the pyramids" };
    for (when, g) in [(when, before.map(|p| &p.report)), ("at the end", s.smoothing.as_ref())] {
        if let Some(g) = g {
            let (b, a) = (&g.before, &g.after);
            out!(
                "  global smoothing {when}: {} moves in {} sweeps; scaled Jacobian {}; {}; {}",
                g.laplacian_moves + g.optimisation_moves,
                g.sweeps,
                kind("tets", &b.tet, &a.tet),
                kind("pyramids", &b.pyramid, &a.pyramid),
                kind("hexes", &b.hex, &a.hex)
            );
        }
    }
    if s.tries.len() > 1 {
        let shares: Vec<String> = s
            .tries
            .iter()
            .map(|o| match &o.error {
                None => format!("{:.3}: {} hexes, {:.2}%", o.radius_factor, o.hexes, o.hex_volume_pct),
                Some(_) => format!("{:.3}: failed", o.radius_factor),
            })
            .collect();
        out!(
            "  tries: {} tet meshes (refinement radius factor: final mesh) {}; kept try {} ({:.3} s for all, in parallel)",
            s.tries.len(),
            shares.join(", "),
            s.chosen_try.map_or(0, |c| c + 1),
            s.seconds.all_tries
        );
    }
    let t = &s.seconds;
    out!(
        "  seconds: read {:.3}, tet mesh {:.3}, front {:.3} ({:.0} hexes/s), pyramids {:.3}, smoothing {:.3}, write {:.3}",
        t.read,
        t.tetmesh,
        t.front,
        s.hexes_per_second,
        t.pyramids,
        t.smooth,
        t.write
    );
    Ok(())
}

/// The paper's Table 2 rows in its order (tets, pyramids, hexes, total, nodes), each kind with
/// its scaled Jacobian.
pub fn print_table2(
    kinds: &BTreeMap<&'static str, KindStats>,
    elements: usize,
    nodes: usize,
    indent: &str,
) -> Result<(), CliError> {
    out!("{indent}{:<9} {:>9} {:>8} {:>9} {:>8} {:>8}", "", "number", "%", "% volume", "SJ min", "SJ mean");
    for (label, key) in [("tets", "tet"), ("pyramids", "pyramid"), ("hexes", "hex")] {
        match kinds.get(key) {
            Some(k) => out!(
                "{indent}{label:<9} {:>9} {:>8.2} {:>9.2} {:>8.4} {:>8.4}",
                k.count,
                k.share_count_pct,
                k.share_volume_pct,
                k.min_sj,
                k.mean_sj
            ),
            None => out!("{indent}{label:<9} {:>9} {:>8.2} {:>9.2} {:>8} {:>8}", 0, 0.0, 0.0, "-", "-"),
        }
    }
    out!("{indent}{:<9} {:>9}", "elements", elements);
    out!("{indent}{:<9} {:>9}", "nodes", nodes);
    Ok(())
}
