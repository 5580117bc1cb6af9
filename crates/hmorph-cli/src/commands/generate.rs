//! `hmorph generate`: the generated fixture surfaces.

use crate::error::CliError;
use clap::Subcommand;
use hmorph_topo::surface::generate::{self, GenerateError};
use hmorph_topo::surface::SurfaceMesh;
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
    /// The unit cube-sphere: 6 n^2 quads, genus 0. The large model: `sphere --n 130` (101,400 quads).
    Sphere {
        /// Quads along each edge of the underlying cube (1 to 2000).
        #[arg(long, default_value_t = 16)]
        n: usize,
    },
    /// A torus of revolution about z: nu x nv quads, genus 1.
    Torus {
        /// Quads around the z axis (3 to 4096).
        #[arg(long, default_value_t = 32)]
        nu: usize,
        /// Quads around the tube (3 to 4096).
        #[arg(long, default_value_t = 16)]
        nv: usize,
        /// Radius of the tube's centre circle.
        #[arg(long, default_value_t = 1.0)]
        r_major: f64,
        /// Radius of the tube (less than --r-major).
        #[arg(long, default_value_t = 0.35)]
        r_minor: f64,
    },
    /// A plate 0.5 thick with K round through-holes in a row of unit cells (O-grids): genus K.
    Plate {
        /// Number of holes (1 to 1000).
        #[arg(long, default_value_t = 3)]
        holes: usize,
        /// Quads along each cell side; each hole is a 4n-gon (1 to 64).
        #[arg(long, default_value_t = 4)]
        n: usize,
        /// Quads through the thickness (1 to 256).
        #[arg(long, default_value_t = 2)]
        layers: usize,
    },
    /// A Schonhardt-like twisted hexagonal prism (10 quads) that needs a Steiner point to be
    /// split into tets.
    Twisted {
        /// Rotation of the top hexagon, in degrees, strictly between 0 and 60.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        twist: f64,
    },
    /// A random union of boxes on the unit grid, repaired to a 2-manifold solid (any genus).
    Boxes {
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Number of boxes (1 to 10000).
        #[arg(long, default_value_t = 8)]
        count: usize,
    },
    /// A random star-shaped surface: the cube-sphere with smoothly perturbed radii in [0.7, 1.3].
    Star {
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Quads along each edge of the underlying cube (1 to 2000).
        #[arg(long, default_value_t = 16)]
        n: usize,
    },
}

/// Writes the chosen surface to `output`.
pub fn run(shape: &Shape, output: &Path) -> Result<ExitCode, CliError> {
    let mut surface = match *shape {
        Shape::Cube { n, size } => {
            if n == 0 || n > 2000 {
                return Err(CliError::input(output, format!("--n must be between 1 and 2000, not {n}")));
            }
            if !(size.is_finite() && size > 0.0) {
                return Err(CliError::input(output, format!("--size must be a positive length, not {size}")));
            }
            generate::cube(n, size)
        }
        Shape::Penta => generate::penta(),
        Shape::Blocky => generate::blocky(),
        Shape::Sphere { n } => generated(output, generate::sphere(n))?,
        Shape::Torus { nu, nv, r_major, r_minor } => generated(output, generate::torus(nu, nv, r_major, r_minor))?,
        Shape::Plate { holes, n, layers } => generated(
            output,
            generate::plate_with_holes(&generate::Plate { holes, per_side: n, layers, ..generate::Plate::default() }),
        )?,
        Shape::Twisted { twist } => generated(output, generate::twisted_prism(twist))?,
        Shape::Boxes { seed, count } => generated(output, generate::random_boxes(seed, count))?,
        Shape::Star { seed, n } => generated(output, generate::star_shaped(seed, n))?,
    };
    // The curved generated surfaces (the cube-sphere and the star) come with their warped quads
    // listed so that neighbouring quads' 0-2 diagonals meet, which lets the hexes on them agree
    // on their splits: on the 4 x 4 cube-sphere the final hex share over 36 tet meshes is
    // 90.7 % instead of 73.8 % (docs/surface.md). The library's generators keep their own order.
    if matches!(shape, Shape::Sphere { .. } | Shape::Star { .. }) {
        hmorph_topo::surface::orient_diagonals(&mut surface);
    }
    hmorph_io::write_surface(output, &surface)?;
    out!("{}: {} nodes, {} faces", output.display(), surface.points.len(), surface.faces.len());
    Ok(ExitCode::SUCCESS)
}

/// A generator's result, its parameter error reported against the output file (nothing is
/// written then).
fn generated(output: &Path, r: Result<SurfaceMesh, GenerateError>) -> Result<SurfaceMesh, CliError> {
    r.map_err(|e| {
        // The library's parameter names, as this command's flags spell them.
        let flag = match e.name {
            "per_side" => "n",
            "r_major" => "r-major",
            "r_minor" => "r-minor",
            other => other,
        };
        CliError::input(output, format!("--{flag} must be {}, not {}", e.expected, e.value))
    })
}
