//! The `hmorph` command: checks surfaces, reports mesh quality, converts between formats and
//! generates the bundled fixtures. Errors are rendered here, once, as one line on stderr.

mod commands;
mod error;

use clap::{Parser, Subcommand};
use error::CliError;
use hmorph_pipeline::Stage;
use hmorph_recover::refine::RefineOptions;
use hmorph_recover::TetMeshOptions;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// hmorph: hex-dominant meshing of closed quad surfaces (H-Morph, Owen & Saigal 2000).
#[derive(Parser)]
#[command(name = "hmorph", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a surface (closed, manifold, outward, no self-intersection) and report its counts.
    /// Exits 0 only for a surface the pipeline accepts.
    Check {
        /// The surface: .obj, .msh, .vtk, .vtu, .gltf or .glb.
        surface: PathBuf,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
        /// Merge nodes closer than this distance (exact duplicates are always merged).
        #[arg(long, value_name = "DISTANCE")]
        merge_tolerance: Option<f64>,
    },
    /// Report the quality of a volume mesh per element kind (Verdict scaled Jacobian).
    Quality {
        /// The volume mesh: .vtu, .msh or .vtk.
        mesh: PathBuf,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Convert a mesh from one format to another (chosen by the file extensions).
    Convert {
        /// Input mesh.
        input: PathBuf,
        /// Output mesh.
        output: PathBuf,
    },
    /// Turn warped quads (list them from their second node: the same quad, its other diagonal as
    /// 0-2) so that neighbouring warped quads' 0-2 diagonals meet, which lets the hexes on them
    /// agree on their splits. Changes the volume the surface encloses by the turned quads'
    /// slivers (printed); no node moves.
    Diagonals {
        /// The surface.
        surface: PathBuf,
        /// The surface to write (.obj, .vtk, .vtu).
        #[arg(short, long)]
        output: PathBuf,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Build the boundary-constrained tet mesh of a surface (the first stage of H-Morph).
    Tetmesh {
        /// The surface.
        surface: PathBuf,
        /// The tet mesh to write (.vtu, .msh, .vtk).
        #[arg(short, long)]
        output: PathBuf,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// Grow the tet size away from the surface at this rate (0: the local quad size
        /// everywhere, the paper's field; 0.2 to 0.5 for large models).
        #[arg(long, default_value_t = 0.0, value_parser = parse_grading)]
        grading: f64,
        /// Seed an interior node this many local quad sizes inward of each smooth surface node
        /// (and of concave edge nodes, along each face) before the refinement (what `mesh` does
        /// for its front); 0, the default, seeds none.
        #[arg(long, default_value_t = 0.0, value_parser = parse_first_layer)]
        first_layer: f64,
    },
    /// Mesh closed quad surfaces: the tet mesh, the advancing front that forms hexes, and the
    /// pyramids that make the mesh conform. With several surfaces, OUTPUT is a directory and they
    /// are meshed in parallel, one summary line each.
    Mesh {
        /// The surfaces (.obj, .msh, .vtk, .vtu, .gltf, .glb); none with --from.
        #[arg(required_unless_present = "from", conflicts_with = "from")]
        surfaces: Vec<PathBuf>,
        /// The mesh to write (.vtu, .msh, .vtk), or a directory (ending in / or existing) that
        /// gets SURFACE-STEM.FORMAT for each surface.
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the summary and every counter as JSON to this file (a directory of
        /// SURFACE-STEM.json with several surfaces). No wall-clock figure unless --report-timings,
        /// so equal runs write equal reports.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Put the seconds per stage and hexes per second into the --report JSON too.
        #[arg(long, requires = "report")]
        report_timings: bool,
        /// Stop the front after this many hexes (the pyramids still finish the mesh).
        #[arg(long, value_name = "N")]
        max_hexes: Option<usize>,
        /// Stop the front once the run has taken this many seconds (the pyramids still finish
        /// the mesh, so the whole run takes longer). Tries run at the same time and share it.
        #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
        time_limit: Option<f64>,
        /// The last stage to run: tetmesh, front, pyramids or smooth. From the pyramids on, the
        /// mesh conforms with standard elements (before, hex faces meet pairs of tet triangles).
        #[arg(long, value_name = "STAGE", default_value = "smooth", value_parser = parse_stage)]
        stop_after: Stage,
        /// Leave out the global smoothing (paper 3.14), both the one before the pyramids and the
        /// last stage.
        #[arg(long)]
        no_global_smooth: bool,
        /// Resume from a snapshot written by --snapshot: run the stages after its own.
        #[arg(long, value_name = "SNAPSHOT")]
        from: Option<PathBuf>,
        /// Write the mesh after each stage run as DIR/STAGE.hmorph (DIR/SURFACE-STEM/STAGE.hmorph
        /// with several surfaces).
        #[arg(long, value_name = "DIR")]
        snapshot: Option<PathBuf>,
        /// No progress bar on stderr (it is also hidden when stderr is not a terminal).
        #[arg(long, short)]
        quiet: bool,
        /// The format written into an output directory.
        #[arg(long, default_value = "vtu", value_parser = ["vtu", "msh", "vtk"])]
        format: String,
        /// How many surfaces to mesh at once (default: one per core).
        #[arg(long, short, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
        jobs: Option<u16>,
        /// Grow the tet size away from the surface at this rate (0: the local quad size
        /// everywhere, the paper's field; 0.2 to 0.5 for large models).
        #[arg(long, default_value_t = 0.0, value_parser = parse_grading)]
        grading: f64,
        /// Seed an interior node this many local quad sizes inward of each smooth surface node
        /// (and of concave edge nodes, along each face) before the refinement: the front takes
        /// them as its first layer's top nodes; 0 seeds none.
        #[arg(long, default_value_t = hmorph_recover::refine::FIRST_LAYER, value_parser = parse_first_layer)]
        first_layer: f64,
        /// Run the pipeline from this many tet meshes (refinement radius factors around the
        /// default, in parallel) and keep the final mesh with the largest hex share by volume; 1
        /// runs it once. The front's result depends on the exact tet mesh (docs/pipeline.md).
        /// Only a run that reaches the pyramids takes several; --snapshot then writes the kept
        /// try's snapshots once all tries are done.
        #[arg(long, value_name = "N", default_value_t = hmorph_pipeline::DEFAULT_TRIES as u16,
              value_parser = clap::value_parser!(u16).range(1..=hmorph_pipeline::MAX_TRIES as i64))]
        tries: u16,
        /// Resume the front at most this many times where the pyramid stage gave hexes back
        /// (those hexes go back to tets and the front goes on from there, each pass from the one
        /// before; the result with the most volume in hexes is kept); 0 never resumes.
        #[arg(long, value_name = "N", default_value_t = hmorph_pipeline::RESUME_PASSES)]
        resume_passes: usize,
        /// After those passes, at most this many more that also give back the hexes beside the
        /// input quads still facing tets (the first layer's holes), each from the best result
        /// and kept only where it gains; 0 runs none.
        #[arg(long, value_name = "N", default_value_t = hmorph_pipeline::HOLE_PASSES)]
        hole_passes: usize,
    },
    /// Mesh the bundled fixtures of the paper's models and print its Table 2 beside hmorph's
    /// figures.
    Table2 {
        /// Print the rows as one JSON array.
        #[arg(long)]
        json: bool,
    },
    /// Write one of the generated fixture surfaces. The sphere's and the star's warped quads are
    /// listed so that neighbouring quads' 0-2 diagonals meet (as `hmorph diagonals` does).
    Generate {
        /// Which surface.
        #[command(subcommand)]
        shape: commands::generate::Shape,
        /// Output surface file (.obj, .vtk, .vtu).
        #[arg(short, long, global = true, default_value = "out.obj")]
        output: PathBuf,
    },
}

fn run(cli: Cli) -> Result<ExitCode, CliError> {
    match cli.command {
        Command::Check { surface, json, merge_tolerance } => commands::check::run(&surface, json, merge_tolerance),
        Command::Quality { mesh, json } => commands::quality::run(&mesh, json),
        Command::Convert { input, output } => commands::convert::run(&input, &output),
        Command::Diagonals { surface, output, json } => commands::diagonals::run(&surface, &output, json),
        Command::Tetmesh { surface, output, json, grading, first_layer } => {
            commands::tetmesh::run(&surface, &output, json, &tet_options(grading, first_layer))
        }
        Command::Mesh {
            surfaces,
            output,
            report,
            report_timings,
            max_hexes,
            time_limit,
            stop_after,
            no_global_smooth,
            from,
            snapshot,
            quiet,
            format,
            jobs,
            grading,
            first_layer,
            tries,
            resume_passes,
            hole_passes,
        } => {
            let inputs: Vec<commands::mesh::Input> = match from {
                Some(snap) => vec![commands::mesh::Input::Snapshot(snap)],
                None => surfaces.into_iter().map(commands::mesh::Input::Surface).collect(),
            };
            let args = commands::mesh::MeshArgs {
                tet: tet_options(grading, first_layer),
                max_hexes,
                time_limit: time_limit.map(std::time::Duration::from_secs_f64),
                stop_after: if no_global_smooth { stop_after.min(Stage::Pyramids) } else { stop_after },
                global_smooth: !no_global_smooth,
                snapshot_dir: snapshot,
                report,
                report_timings,
                quiet,
                format,
                jobs: jobs.map(usize::from),
                tries: usize::from(tries),
                resume_passes,
                hole_passes,
            };
            commands::mesh::run(&inputs, &output, &args)
        }
        Command::Table2 { json } => commands::table2::run(json),
        Command::Generate { shape, output } => commands::generate::run(&shape, &output),
    }
}

/// The tet stage's settings for a grading rate and a first-layer offset.
fn tet_options(grading: f64, first_layer: f64) -> TetMeshOptions {
    TetMeshOptions { refine: RefineOptions { grading, first_layer, ..RefineOptions::default() } }
}

/// A stage name as `--stop-after` takes it.
fn parse_stage(s: &str) -> Result<Stage, String> {
    Stage::from_name(s).ok_or_else(|| format!("`{s}` is not a stage: tetmesh, front, pyramids or smooth"))
}

/// A time limit: a finite number of seconds, more than 0.
fn parse_seconds(s: &str) -> Result<f64, String> {
    let t: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if t.is_finite() && t > 0.0 && t < 1e9 {
        Ok(t)
    } else {
        Err(format!("the time limit must be a number of seconds above 0, not {s}"))
    }
}

/// A grading rate: finite and not negative.
fn parse_grading(s: &str) -> Result<f64, String> {
    let g: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if g.is_finite() && g >= 0.0 {
        Ok(g)
    } else {
        Err(format!("the grading must be a finite number of at least 0, not {s}"))
    }
}

/// A first-layer offset in local quad sizes: finite, 0 (no seeds) or from 0.25 to 2.
fn parse_first_layer(s: &str) -> Result<f64, String> {
    let f: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if f == 0.0 || (0.25..=2.0).contains(&f) {
        Ok(f)
    } else {
        Err(format!("the first layer must be 0 or from 0.25 to 2 quad sizes, not {s}"))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            // A closed stderr must not turn an error into a panic either.
            let _ = writeln!(std::io::stderr(), "hmorph: {e}");
            e.exit_code()
        }
    }
}
