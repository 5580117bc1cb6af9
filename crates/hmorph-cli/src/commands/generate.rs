//! `hmorph generate`: the generated fixture surfaces.

use crate::error::CliError;
use clap::Subcommand;
use hmorph_topo::surface::generate;
use std::path::Path;
use std::process::ExitCode;

/// The surfaces hmorph can generate.
#[derive(Subcommand, Clone, Debug)]
pub enum Shape {
    /// A cube meshed n x n on each face.
    Cube {
        /// Quads along each edge.
        #[arg(long, default_value_t = 4)]
        n: usize,
        /// Edge length.
        #[arg(long, default_value_t = 1.0)]
        size: f64,
    },
    /// The paper's Penta: a pentagonal prism whose ideal mesh is 80 hexes and 155 nodes.
    Penta,
    /// A union of unit boxes (a stepped L with a boss) on the unit grid: all-hex when meshed ideally.
    Blocky,
}

/// Writes the chosen surface to `output`.
pub fn run(shape: &Shape, output: &Path) -> Result<ExitCode, CliError> {
    let surface = match *shape {
        Shape::Cube { n, size } => {
            if n == 0 || n > 2000 {
                return Err(CliError::input(
                    output,
                    format!("--n must be between 1 and 2000, not {n}"),
                ));
            }
            if !(size.is_finite() && size > 0.0) {
                return Err(CliError::input(
                    output,
                    format!("--size must be a positive length, not {size}"),
                ));
            }
            generate::cube(n, size)
        }
        Shape::Penta => generate::penta(),
        Shape::Blocky => generate::blocky(),
    };
    hmorph_io::write_surface(output, &surface)?;
    println!(
        "{}: {} nodes, {} faces",
        output.display(),
        surface.points.len(),
        surface.faces.len()
    );
    Ok(ExitCode::SUCCESS)
}
