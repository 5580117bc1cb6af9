//! Mesh file formats for hmorph: reading surfaces (OBJ, Gmsh MSH 2.2/4.1, VTK legacy, VTU, glTF)
//! and volume meshes (VTU, MSH, VTK legacy), and writing them (OBJ, VTU, MSH 4.1, VTK legacy).
//!
//! The path-level functions pick the format by extension and return an [`IoError`] whose
//! `Display` is one line naming the file and the problem. No input bytes make a reader panic.
//! Every writer is atomic (see [`atomic`]): on error nothing is left at the destination.
//! The per-format functions ([`read_obj`], [`read_msh_volume`], ...) work on bytes and
//! `Write`rs, for tests and benchmarks. See `docs/io.md` for the choices made.
//!
//! ```
//! use hmorph_io::{read_vtu_volume, write_vtu_volume, VtuEncoding};
//! use hmorph_topo::{Cell, DVec3, VolumeMesh};
//!
//! // A unit hex through VTU and back: the same points to the bit, the same cell.
//! let points = vec![
//!     DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 0.0),
//!     DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(1.0, 1.0, 1.0), DVec3::new(0.0, 1.0, 1.0),
//! ];
//! let mesh = VolumeMesh { points, cells: vec![Cell::Hex([0, 1, 2, 3, 4, 5, 6, 7])], levels: None };
//! let mut bytes = Vec::new();
//! write_vtu_volume(&mut bytes, &mesh, &[], VtuEncoding::AppendedRaw).unwrap();
//! let back = read_vtu_volume(&bytes).unwrap();
//! assert_eq!(back.points, mesh.points);
//! assert_eq!(back.cells, mesh.cells);
//! ```

mod assemble;
pub mod atomic;
pub mod error;
pub mod faces;
mod gltf;
pub mod msh;
pub mod obj;
mod text;
pub mod vtk_legacy;
pub mod vtu;
mod writers;

pub use crate::gltf::read_gltf;
pub use error::{ErrorKind, IoError};
pub use faces::boundary_faces;
pub use msh::{read_msh_surface, read_msh_volume, write_msh_surface, write_msh_volume};
pub use obj::{read_obj, write_obj};
pub use vtk_legacy::{read_vtk_surface, read_vtk_volume, write_vtk_surface, write_vtk_volume};
pub use vtu::{read_vtu_surface, read_vtu_volume, write_vtu_surface, write_vtu_volume, VtuEncoding};

use hmorph_topo::{SurfaceMesh, VolumeMesh};
use std::path::Path;

/// One array of per-cell values written alongside a volume mesh (one value per cell).
#[derive(Clone, Debug, PartialEq)]
pub struct CellData {
    /// The array's name (non-empty, unique among the arrays written).
    pub name: String,
    /// The values, one per cell.
    pub values: CellValues,
}

/// The values of a [`CellData`] array.
#[derive(Clone, Debug, PartialEq)]
pub enum CellValues {
    /// Integers (written as Int32).
    Int(Vec<i32>),
    /// Floats (written as Float64; must be finite).
    Float(Vec<f64>),
}

const SURFACE_EXT: &str = ".obj, .msh, .vtk, .vtu, .gltf, .glb";
const VOLUME_EXT: &str = ".vtu, .msh, .vtk";
const SURFACE_OUT_EXT: &str = ".obj, .msh, .vtk, .vtu";

/// The lower-case extension of a path, without the dot.
fn ext(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

fn unknown(path: &Path, expected: &'static str) -> IoError {
    let e = ext(path);
    IoError::new(
        path,
        ErrorKind::UnknownExtension { ext: if e.is_empty() { String::new() } else { format!(".{e}") }, expected },
    )
}

/// `Ok` if [`write_volume`] knows the format of `path` (by extension), else the error it would
/// give: for checking an output name before the work that produces the mesh.
pub fn check_volume_output(path: &Path) -> Result<(), IoError> {
    match ext(path).as_str() {
        "vtu" | "msh" | "vtk" => Ok(()),
        _ => Err(unknown(path, VOLUME_EXT)),
    }
}

/// Reads a whole file; the error names it.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    std::fs::read(path).map_err(|e| IoError::new(path, ErrorKind::read(&e)))
}

/// Reads a surface of triangles and quads; the format is chosen by extension
/// (.obj .msh .vtk .vtu .gltf .glb, case-insensitive).
pub fn read_surface(path: &Path) -> Result<SurfaceMesh, IoError> {
    let e = ext(path);
    let reader: fn(&[u8]) -> Result<SurfaceMesh, ErrorKind> = match e.as_str() {
        "obj" => read_obj,
        "msh" => read_msh_surface,
        "vtk" => read_vtk_surface,
        "vtu" => read_vtu_surface,
        "gltf" | "glb" => {
            let data = read_bytes(path)?;
            let base = path.parent().unwrap_or(Path::new("."));
            return read_gltf(&data, Some(base)).map_err(|k| IoError::new(path, k));
        }
        _ => return Err(unknown(path, SURFACE_EXT)),
    };
    let data = read_bytes(path)?;
    reader(&data).map_err(|k| IoError::new(path, k))
}

/// Reads a volume mesh of tets, pyramids and hexes; the format is chosen by extension
/// (.vtu .msh .vtk). A `level` integer cell array (VTU, VTK) becomes `levels`.
pub fn read_volume(path: &Path) -> Result<VolumeMesh, IoError> {
    let reader: fn(&[u8]) -> Result<VolumeMesh, ErrorKind> = match ext(path).as_str() {
        "vtu" => read_vtu_volume,
        "msh" => read_msh_volume,
        "vtk" => read_vtk_volume,
        _ => return Err(unknown(path, VOLUME_EXT)),
    };
    let data = read_bytes(path)?;
    reader(&data).map_err(|k| IoError::new(path, k))
}

/// Writes a volume mesh atomically; the format is chosen by extension: .vtu (binary, appended
/// raw), .msh (4.1 ASCII with boundary faces; cell data is not written), .vtk (legacy ASCII).
/// `mesh.levels`, when set, is written as the Int32 cell array `level` (VTU, VTK).
pub fn write_volume(path: &Path, mesh: &VolumeMesh, cell_data: &[CellData]) -> Result<(), IoError> {
    match ext(path).as_str() {
        "vtu" => atomic::write_atomic(path, |w| write_vtu_volume(w, mesh, cell_data, VtuEncoding::AppendedRaw)),
        "msh" => atomic::write_atomic(path, |w| {
            writers::check_volume(mesh, cell_data)?;
            write_msh_volume(w, mesh)
        }),
        "vtk" => atomic::write_atomic(path, |w| write_vtk_volume(w, mesh, cell_data)),
        _ => Err(unknown(path, VOLUME_EXT)),
    }
}

/// Writes `text` to `path` atomically: on any error the destination is left as it was, never
/// a partial file (reports next to a mesh, say).
pub fn write_text(path: &Path, text: &str) -> Result<(), IoError> {
    write_bytes(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically (stage snapshots, say): on any error the destination is
/// left as it was.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    atomic::write_atomic(path, |w| w.write_all(bytes).map_err(|e| ErrorKind::write(&e)))
}

/// Writes a surface atomically; the format is chosen by extension: .obj (1-based, round-trip
/// exact coordinates), .msh (4.1 ASCII), .vtk (legacy ASCII), .vtu (binary, appended raw).
pub fn write_surface(path: &Path, mesh: &SurfaceMesh) -> Result<(), IoError> {
    match ext(path).as_str() {
        "obj" => atomic::write_atomic(path, |w| write_obj(w, mesh)),
        "msh" => atomic::write_atomic(path, |w| write_msh_surface(w, mesh)),
        "vtk" => atomic::write_atomic(path, |w| write_vtk_surface(w, mesh)),
        "vtu" => atomic::write_atomic(path, |w| write_vtu_surface(w, mesh, VtuEncoding::AppendedRaw)),
        _ => Err(unknown(path, SURFACE_OUT_EXT)),
    }
}
