//! Checks shared by the writers: a mesh handed to a writer must index its own points, have finite
//! coordinates, and carry one value per cell in every cell-data array. A writer refuses anything
//! else (an error, and thanks to [`crate::atomic`] no file) rather than write a file no reader
//! would accept.

use crate::error::ErrorKind;
use crate::{CellData, CellValues};
use hmorph_topo::{DVec3, SurfaceMesh, VolumeMesh};

fn check_points(points: &[DVec3]) -> Result<(), ErrorKind> {
    crate::assemble::check_finite(points, "point")
}

fn check_nodes<'a>(elems: impl Iterator<Item = &'a [u32]>, n: usize, what: &str) -> Result<(), ErrorKind> {
    for (i, nodes) in elems.enumerate() {
        if let Some(v) = nodes.iter().find(|&&v| v as usize >= n) {
            return Err(ErrorKind::invalid(format!("{what} {i} uses point {v}, but the mesh has {n} points")));
        }
    }
    Ok(())
}

/// Checks a surface before writing it.
pub(crate) fn check_surface(mesh: &SurfaceMesh) -> Result<(), ErrorKind> {
    check_points(&mesh.points)?;
    check_nodes(mesh.faces.iter().map(|f| f.nodes()), mesh.points.len(), "face")
}

/// Checks a volume mesh and its cell data before writing them; returns the cell-data arrays to
/// write, with `level` (from `mesh.levels`) first when present.
pub(crate) fn check_volume<'a>(
    mesh: &'a VolumeMesh,
    cell_data: &'a [CellData],
) -> Result<Vec<(&'a str, CellSlice<'a>)>, ErrorKind> {
    check_points(&mesh.points)?;
    check_nodes(mesh.cells.iter().map(|c| c.nodes()), mesh.points.len(), "cell")?;
    let n = mesh.cells.len();
    let mut out: Vec<(&str, CellSlice)> = Vec::new();
    if let Some(l) = &mesh.levels {
        out.push(("level", CellSlice::Int(l)));
    }
    for d in cell_data {
        out.push((
            &d.name,
            match &d.values {
                CellValues::Int(v) => CellSlice::Int(v),
                CellValues::Float(v) => CellSlice::Float(v),
            },
        ));
    }
    for (i, (name, vals)) in out.iter().enumerate() {
        if vals.len() != n {
            return Err(ErrorKind::invalid(format!("cell data '{name}' has {} values for {n} cells", vals.len())));
        }
        if name.is_empty() {
            return Err(ErrorKind::invalid("cell data with an empty name"));
        }
        if out[..i].iter().any(|(m, _)| m == name) {
            return Err(ErrorKind::invalid(format!("cell data name '{name}' used twice")));
        }
        if let CellSlice::Float(v) = vals {
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(ErrorKind::invalid(format!("cell data '{name}' has a non-finite value at cell {j}")));
            }
        }
    }
    Ok(out)
}

/// A borrowed cell-data array.
#[derive(Clone, Copy)]
pub(crate) enum CellSlice<'a> {
    /// 32-bit integers.
    Int(&'a [i32]),
    /// 64-bit floats.
    Float(&'a [f64]),
}

impl CellSlice<'_> {
    /// Number of values.
    pub(crate) fn len(&self) -> usize {
        match self {
            CellSlice::Int(v) => v.len(),
            CellSlice::Float(v) => v.len(),
        }
    }
}
