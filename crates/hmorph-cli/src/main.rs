//! The `hmorph` command: checks surfaces, reports mesh quality, converts between formats and
//! generates the bundled fixtures. Errors are rendered here, once, as one line on stderr.

mod commands;
mod error;

use clap::{Parser, Subcommand};
use error::CliError;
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
    },
    /// Mesh a closed quad surface: the tet mesh, then the advancing front that forms hexes.
    Mesh {
        /// The surface.
        surface: PathBuf,
        /// The mesh to write (.vtu, .msh, .vtk).
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the whole summary as JSON to this file.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Grow the tet size away from the surface at this rate (0: the local quad size
        /// everywhere, the paper's field; 0.2 to 0.5 for large models).
        #[arg(long, default_value_t = 0.0, value_parser = parse_grading)]
        grading: f64,
    },
    /// Write one of the generated fixture surfaces.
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
        Command::Tetmesh { surface, output, json, grading } => {
            commands::tetmesh::run(&surface, &output, json, &tet_options(grading))
        }
        Command::Mesh { surface, output, report, grading } => {
            commands::mesh::run(&surface, &output, report.as_deref(), &tet_options(grading))
        }
        Command::Generate { shape, output } => commands::generate::run(&shape, &output),
    }
}

/// The tet stage's settings for a grading rate.
fn tet_options(grading: f64) -> TetMeshOptions {
    TetMeshOptions { refine: RefineOptions { grading, ..RefineOptions::default() } }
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
