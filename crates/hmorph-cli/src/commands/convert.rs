//! `hmorph convert IN OUT`: rewrite a mesh in another format.

use crate::error::CliError;
use hmorph_io::{CellData, CellValues};
use hmorph_topo::quality::cell_scaled_jacobian;
use hmorph_topo::VolumeMesh;
use std::path::Path;
use std::process::ExitCode;

/// Extensions that hold only surfaces.
const SURFACE_ONLY: [&str; 3] = ["obj", "gltf", "glb"];

/// The cell data every volume mesh hmorph writes carries: the element kind (VTK cell type) and
/// its Verdict scaled Jacobian.
pub fn standard_cell_data(mesh: &VolumeMesh) -> Vec<CellData> {
    let kind = mesh
        .cells
        .iter()
        .map(|c| match c.kind() {
            hmorph_topo::CellKind::Tet => 10,
            hmorph_topo::CellKind::Pyramid => 14,
            hmorph_topo::CellKind::Hex => 12,
        })
        .collect();
    let sj = mesh.cells.iter().map(|c| cell_scaled_jacobian(c, &mesh.points)).collect();
    vec![
        CellData { name: "kind".into(), values: CellValues::Int(kind) },
        CellData { name: "scaled_jacobian".into(), values: CellValues::Float(sj) },
    ]
}

/// Converts `input` to `output`: a volume mesh when the input has cells, else a surface.
pub fn run(input: &Path, output: &Path) -> Result<ExitCode, CliError> {
    let ext = input.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
    if !SURFACE_ONLY.contains(&ext.as_str()) {
        let vol = hmorph_io::read_volume(input)?;
        if !vol.cells.is_empty() {
            hmorph_io::write_volume(output, &vol, &standard_cell_data(&vol))?;
            out!("{} -> {}: {} nodes, {} cells", input.display(), output.display(), vol.points.len(), vol.cells.len());
            return Ok(ExitCode::SUCCESS);
        }
    }
    let surf = hmorph_io::read_surface(input)?;
    hmorph_io::write_surface(output, &surf)?;
    out!("{} -> {}: {} nodes, {} faces", input.display(), output.display(), surf.points.len(), surf.faces.len());
    Ok(ExitCode::SUCCESS)
}
