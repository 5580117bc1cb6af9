//! Turning the raw lists a reader found into a [`SurfaceMesh`] or [`VolumeMesh`]: checks common to
//! every format (finite coordinates, indices in range, at least one element) and the dropping of
//! points no kept element uses (a surface read from a volume file has interior nodes; a volume
//! file may have nodes only boundary elements use), keeping the file's point order.

use crate::error::ErrorKind;
use hmorph_topo::{Cell, DVec3, Face, SurfaceMesh, VolumeMesh};

/// Checks every coordinate is finite; `what` names the point in the message (e.g. "node").
pub(crate) fn check_finite(points: &[DVec3], what: &str) -> Result<(), ErrorKind> {
    match points.iter().position(|p| !p.is_finite()) {
        Some(i) => Err(ErrorKind::invalid(format!(
            "{what} {i} has a non-finite coordinate ({}, {}, {})",
            points[i].x, points[i].y, points[i].z
        ))),
        None => Ok(()),
    }
}

/// Maps each used point to its new index, in file order; returns the new points and the map.
fn compact(points: &[DVec3], used: &[bool]) -> (Vec<DVec3>, Vec<u32>) {
    let mut map = vec![u32::MAX; points.len()];
    let mut out = Vec::with_capacity(points.len());
    for (i, (&p, &u)) in points.iter().zip(used).enumerate() {
        if u {
            map[i] = out.len() as u32;
            out.push(p);
        }
    }
    (out, map)
}

/// Checks that `nodes` index into `n` points; `elem` describes the element for the message.
fn check_range(nodes: &[u32], n: usize, elem: impl Fn() -> String) -> Result<(), ErrorKind> {
    match nodes.iter().find(|&&v| v as usize >= n) {
        Some(v) => Err(ErrorKind::invalid(format!("{} uses point index {v}, but there are only {n} points", elem()))),
        None => Ok(()),
    }
}

/// A surface from points and faces (indices into `points`): checks, then drops unused points.
pub(crate) fn surface(points: Vec<DVec3>, faces: Vec<Face>) -> Result<SurfaceMesh, ErrorKind> {
    if faces.is_empty() {
        return Err(ErrorKind::invalid("no triangles or quads found"));
    }
    let n = points.len();
    let mut used = vec![false; n];
    for (i, f) in faces.iter().enumerate() {
        check_range(f.nodes(), n, || format!("face {i}"))?;
        for &v in f.nodes() {
            used[v as usize] = true;
        }
    }
    if used.iter().all(|&u| u) {
        check_finite(&points, "point")?;
        return Ok(SurfaceMesh { points, faces });
    }
    let (points, map) = compact(&points, &used);
    check_finite(&points, "point")?;
    let faces = faces
        .into_iter()
        .map(|f| match f {
            Face::Tri(n) => Face::Tri(n.map(|v| map[v as usize])),
            Face::Quad(n) => Face::Quad(n.map(|v| map[v as usize])),
        })
        .collect();
    Ok(SurfaceMesh { points, faces })
}

/// A volume mesh from points, cells and optional per-cell levels: checks, then drops unused points.
pub(crate) fn volume(points: Vec<DVec3>, cells: Vec<Cell>, levels: Option<Vec<i32>>) -> Result<VolumeMesh, ErrorKind> {
    if cells.is_empty() {
        return Err(ErrorKind::invalid("no tetrahedra, pyramids or hexahedra found"));
    }
    if let Some(l) = &levels {
        if l.len() != cells.len() {
            return Err(ErrorKind::invalid(format!("'level' has {} values for {} cells", l.len(), cells.len())));
        }
    }
    let n = points.len();
    let mut used = vec![false; n];
    for (i, c) in cells.iter().enumerate() {
        check_range(c.nodes(), n, || format!("cell {i}"))?;
        for &v in c.nodes() {
            used[v as usize] = true;
        }
    }
    if used.iter().all(|&u| u) {
        check_finite(&points, "point")?;
        return Ok(VolumeMesh { points, cells, levels });
    }
    let (points, map) = compact(&points, &used);
    check_finite(&points, "point")?;
    let m = |v: &u32| map[*v as usize];
    let cells = cells
        .into_iter()
        .map(|c| match c {
            Cell::Tet(n) => Cell::Tet(n.each_ref().map(m)),
            Cell::Pyramid(n) => Cell::Pyramid(n.each_ref().map(m)),
            Cell::Hex(n) => Cell::Hex(n.each_ref().map(m)),
        })
        .collect();
    Ok(VolumeMesh { points, cells, levels })
}

/// A face from 3 or 4 point indices.
pub(crate) fn face_from(nodes: &[u32]) -> Option<Face> {
    match *nodes {
        [a, b, c] => Some(Face::Tri([a, b, c])),
        [a, b, c, d] => Some(Face::Quad([a, b, c, d])),
        _ => None,
    }
}

/// A cell of the VTK type `vtk_type` (10 tet, 12 hex, 14 pyramid) from its nodes in VTK order.
pub(crate) fn cell_from_vtk(vtk_type: u8, nodes: &[u32]) -> Option<Cell> {
    match (vtk_type, nodes) {
        (10, &[a, b, c, d]) => Some(Cell::Tet([a, b, c, d])),
        (14, &[a, b, c, d, e]) => Some(Cell::Pyramid([a, b, c, d, e])),
        (12, &[a, b, c, d, e, f, g, h]) => Some(Cell::Hex([a, b, c, d, e, f, g, h])),
        _ => None,
    }
}

/// The VTK cell type of a cell.
pub(crate) fn vtk_type(c: &Cell) -> u8 {
    match c {
        Cell::Tet(_) => 10,
        Cell::Pyramid(_) => 14,
        Cell::Hex(_) => 12,
    }
}

/// The VTK cell type of a face.
pub(crate) fn vtk_face_type(f: &Face) -> u8 {
    match f {
        Face::Tri(_) => 5,
        Face::Quad(_) => 9,
    }
}

/// A VTK cell list (legacy and XML alike): cell `i` has type `types[i]` and nodes
/// `conn[offsets[i]..offsets[i + 1]]`, and optionally a `level` value.
pub(crate) struct VtkCells<'a, T> {
    pub(crate) types: &'a [T],
    pub(crate) offsets: &'a [usize],
    pub(crate) conn: &'a [u32],
    pub(crate) level: Option<&'a [i64]>,
}

impl<T: Copy + Into<i64>> VtkCells<'_, T> {
    /// Cell `i`'s type and nodes, or an error where the offsets do not hold it.
    fn cell(&self, i: usize) -> Result<(i64, &[u32]), ErrorKind> {
        let t = self.types.get(i).copied().ok_or_else(|| ErrorKind::invalid(format!("cell {i} has no type")))?;
        let nodes = match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&a), Some(&b)) => {
                self.conn.get(a..b).ok_or_else(|| ErrorKind::invalid(format!("cell {i} has invalid offsets")))?
            }
            _ => return Err(ErrorKind::invalid(format!("cell {i} has no connectivity"))),
        };
        Ok((t.into(), nodes))
    }

    fn classified(&self, i: usize) -> Result<(VtkUse, i64, &[u32]), ErrorKind> {
        let (t, nodes) = self.cell(i)?;
        let u = classify_vtk(t, nodes.len()).map_err(|m| ErrorKind::invalid(format!("cell {i}: {m}")))?;
        Ok((u, t, nodes))
    }

    /// The faces as a surface; a volume cell is an error (the file is not a surface).
    pub(crate) fn surface(&self, points: Vec<DVec3>) -> Result<SurfaceMesh, ErrorKind> {
        let mut faces = Vec::new();
        for i in 0..self.types.len() {
            match self.classified(i)? {
                (VtkUse::Face, _, nodes) => faces.extend(face_from(nodes)),
                (VtkUse::Cell, t, _) => {
                    return Err(ErrorKind::invalid(format!(
                        "cell {i} is a volume cell (type {t}) in a file read as a surface"
                    )))
                }
                (VtkUse::Skip, _, _) => {}
            }
        }
        surface(points, faces)
    }

    /// The tets, hexes and pyramids as a volume mesh (faces and lower-dimensional cells
    /// skipped), with the levels of those cells when the file has them.
    pub(crate) fn volume(&self, points: Vec<DVec3>) -> Result<VolumeMesh, ErrorKind> {
        let mut cells = Vec::new();
        let mut levels = Vec::new();
        for i in 0..self.types.len() {
            if let (VtkUse::Cell, t, nodes) = self.classified(i)? {
                // classify_vtk accepted t, so it is one of the cell types and fits a byte.
                cells.extend(cell_from_vtk(t as u8, nodes));
                if let Some(l) = self.level {
                    levels.push(l.get(i).and_then(|&v| i32::try_from(v).ok()).unwrap_or(-1));
                }
            }
        }
        volume(points, cells, self.level.map(|_| levels))
    }
}

/// What the VTK readers do with a cell of a given type and node count.
pub(crate) enum VtkUse {
    /// A surface face (triangle 5, quad 9, or polygon 7 with 3 or 4 nodes).
    Face,
    /// A volume cell (tet 10, hex 12, pyramid 14).
    Cell,
    /// A lower-dimensional cell (vertex, line, ...) that is skipped.
    Skip,
}

/// Classifies a VTK cell, checking its node count; unsupported types are errors.
pub(crate) fn classify_vtk(t: i64, n: usize) -> Result<VtkUse, String> {
    let (want, use_) = match t {
        1 => (Some(1), VtkUse::Skip),
        2 | 4 => (None, VtkUse::Skip),
        3 => (Some(2), VtkUse::Skip),
        5 => (Some(3), VtkUse::Face),
        9 => (Some(4), VtkUse::Face),
        7 if n == 3 || n == 4 => (None, VtkUse::Face),
        7 => return Err(format!("polygon with {n} nodes (only 3 or 4 are supported)")),
        10 => (Some(4), VtkUse::Cell),
        12 => (Some(8), VtkUse::Cell),
        14 => (Some(5), VtkUse::Cell),
        _ => {
            return Err(format!(
                "unsupported VTK cell type {t} (supported: 5 triangle, 9 quad, 10 tet, 12 hex, 14 pyramid)"
            ))
        }
    };
    match want {
        Some(w) if w != n => Err(format!("VTK cell of type {t} with {n} nodes (expected {w})")),
        _ => Ok(use_),
    }
}
