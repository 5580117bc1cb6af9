//! VTK legacy files (`.vtk`): reading ASCII and BINARY (big-endian, as the format defines)
//! UNSTRUCTURED_GRID (classic CELLS layout and the VTK 5.1 OFFSETS/CONNECTIVITY layout) and
//! POLYDATA (POLYGONS); writing ASCII UNSTRUCTURED_GRID in the classic layout with cell data as
//! SCALARS. A cell-data SCALARS array named `level` is read back into `VolumeMesh::levels`.

use crate::assemble::VtkCells;
use crate::error::ErrorKind;
use crate::text::{short, Cursor};
use crate::writers::CellSlice;
use crate::CellData;
use hmorph_topo::{Cell, DVec3, Face, SurfaceMesh, VolumeMesh};
use std::io::Write;

/// What a legacy file holds, before it becomes a surface or a volume.
#[derive(Default)]
struct Raw {
    points: Vec<DVec3>,
    /// Cell `i` has nodes `conn[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<usize>,
    conn: Vec<u32>,
    types: Vec<i64>,
    level: Option<Vec<i64>>,
    polydata: bool,
}

/// Reads the triangles and quads (and 3/4-node polygons) of a legacy VTK file as a surface.
pub fn read_vtk_surface(data: &[u8]) -> Result<SurfaceMesh, ErrorKind> {
    let mut raw = parse(data)?;
    let (cells, points) = raw.split();
    cells.surface(points)
}

/// Reads the tets, hexes and pyramids of a legacy VTK file as a volume mesh (triangles, quads and
/// lower-dimensional cells are skipped), with `level` cell data when present.
pub fn read_vtk_volume(data: &[u8]) -> Result<VolumeMesh, ErrorKind> {
    let mut raw = parse(data)?;
    let (cells, points) = raw.split();
    cells.volume(points)
}

impl Raw {
    /// The cell list, and the points moved out beside it.
    fn split(&mut self) -> (VtkCells<'_, i64>, Vec<DVec3>) {
        let points = std::mem::take(&mut self.points);
        (
            VtkCells { types: &self.types, offsets: &self.offsets, conn: &self.conn, level: self.level.as_deref() },
            points,
        )
    }
}

#[derive(Clone, Copy)]
enum DType {
    I(usize, bool),
    F32,
    F64,
}

fn dtype(line: usize, s: &str) -> Result<DType, ErrorKind> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "unsigned_char" => DType::I(1, false),
        "char" => DType::I(1, true),
        "unsigned_short" => DType::I(2, false),
        "short" => DType::I(2, true),
        "unsigned_int" => DType::I(4, false),
        "int" => DType::I(4, true),
        "unsigned_long" | "vtktypeuint64" => DType::I(8, false),
        "long" | "vtktypeint64" | "vtkidtype" => DType::I(8, true),
        "float" => DType::F32,
        "double" => DType::F64,
        other => return Err(ErrorKind::at(line, format!("unsupported data type '{}'", short(other)))),
    })
}

impl DType {
    fn size(self) -> usize {
        match self {
            DType::I(s, _) => s,
            DType::F32 => 4,
            DType::F64 => 8,
        }
    }
}

/// Big-endian number of `size` bytes as f64 / i64.
fn be_num(b: &[u8], t: DType) -> (f64, i64) {
    let mut a = [0u8; 8];
    let n = t.size().min(8).min(b.len());
    a[8 - n..].copy_from_slice(&b[..n]);
    let u = u64::from_be_bytes(a);
    match t {
        DType::F32 => (f32::from_bits(u as u32) as f64, 0),
        DType::F64 => (f64::from_bits(u), 0),
        DType::I(s, signed) => {
            let v = if signed && s < 8 {
                let shift = 64 - 8 * s as u32;
                ((u << shift) as i64) >> shift
            } else {
                u as i64
            };
            (v as f64, v)
        }
    }
}

struct Reader<'a> {
    c: Cursor<'a>,
    binary: bool,
}

impl Reader<'_> {
    /// Reads `n` numbers of type `t` as f64 (ASCII text or big-endian binary).
    fn floats(&mut self, n: u64, t: DType, what: &str) -> Result<Vec<f64>, ErrorKind> {
        let n = self.count(n, t, what)?;
        if self.binary {
            let b = self.c.bytes(n * t.size(), what)?;
            Ok(b.chunks_exact(t.size()).map(|r| be_num(r, t).0).collect())
        } else {
            (0..n).map(|_| self.c.parse::<f64>(what)).collect()
        }
    }

    /// Reads `n` integers of type `t`.
    fn ints(&mut self, n: u64, t: DType, what: &str) -> Result<Vec<i64>, ErrorKind> {
        let n = self.count(n, t, what)?;
        if matches!(t, DType::F32 | DType::F64) {
            return Err(ErrorKind::invalid(format!("{what} must be integers")));
        }
        if self.binary {
            let b = self.c.bytes(n * t.size(), what)?;
            Ok(b.chunks_exact(t.size()).map(|r| be_num(r, t).1).collect())
        } else {
            (0..n).map(|_| self.c.parse::<i64>(what)).collect()
        }
    }

    fn count(&self, n: u64, t: DType, what: &str) -> Result<usize, ErrorKind> {
        let per = if self.binary { t.size() } else { 2 };
        let left = self.c.remaining().len() as u64;
        if n.saturating_mul(per as u64) > left.saturating_add(1) {
            return Err(ErrorKind::truncated(format!(
                "{n} values of {what} announced, but only {left} bytes are left"
            )));
        }
        Ok(n as usize)
    }

    /// Ends a keyword line: binary data starts on the next line.
    fn end_line(&mut self) -> Result<(), ErrorKind> {
        let line = self.c.line();
        match self.c.rest_of_line()? {
            Some(r) if !r.trim().is_empty() => {
                Err(ErrorKind::at(line, format!("unexpected '{}' at the end of the line", short(r.trim()))))
            }
            _ => Ok(()),
        }
    }

    /// A cell list (CELLS, POLYGONS, ...) announced with `n` cells and `size` numbers, in either
    /// layout; returns offsets (n + 1) and connectivity.
    fn cell_list(&mut self, n: u64, size: u64, npts: usize) -> Result<(Vec<usize>, Vec<u32>), ErrorKind> {
        self.end_line()?;
        let id = |v: i64, i: usize| -> Result<u32, ErrorKind> {
            if v >= 0 && (v as u64) < npts as u64 {
                Ok(v as u32)
            } else {
                Err(ErrorKind::invalid(format!("cell {i} uses point id {v} (the file has {npts} points)")))
            }
        };
        if self.c.peek_starts_with(b"OFFSETS") {
            // VTK 5.1: "CELLS n_offsets n_conn", then OFFSETS and CONNECTIVITY arrays.
            self.c.token()?;
            let line = self.c.line();
            let t = dtype(line, self.c.expect_token("the OFFSETS data type")?)?;
            self.end_line()?;
            let offs = self.ints(n, t, "OFFSETS")?;
            self.c.skip_ws();
            let line = self.c.line();
            if self.c.token()? != Some("CONNECTIVITY") {
                return Err(ErrorKind::at(line, "expected CONNECTIVITY after OFFSETS"));
            }
            let t = dtype(line, self.c.expect_token("the CONNECTIVITY data type")?)?;
            self.end_line()?;
            let conn = self.ints(size, t, "CONNECTIVITY")?;
            if offs.first().is_some_and(|&o| o != 0)
                || offs.windows(2).any(|w| w[1] < w[0])
                || offs.last().map_or(0, |&o| o) != conn.len() as i64
            {
                return Err(ErrorKind::invalid("OFFSETS are not increasing from 0 to the connectivity size"));
            }
            let offsets: Vec<usize> = offs.iter().map(|&o| o as usize).collect();
            let mut ids = Vec::with_capacity(conn.len());
            let mut cell = 0usize;
            for (k, &v) in conn.iter().enumerate() {
                while offsets.get(cell + 1).is_some_and(|&o| o <= k) {
                    cell += 1;
                }
                ids.push(id(v, cell)?);
            }
            if offsets.is_empty() {
                return Ok((vec![0], ids));
            }
            Ok((offsets, ids))
        } else {
            let data = self.ints(size, DType::I(4, true), "CELLS")?;
            let n = usize::try_from(n).unwrap_or(usize::MAX);
            let mut offsets = Vec::with_capacity(n.min(data.len()) + 1);
            offsets.push(0);
            let mut ids = Vec::with_capacity(data.len());
            let mut k = 0usize;
            while k < data.len() {
                let i = offsets.len() - 1;
                let m = data[k];
                let nodes = usize::try_from(m)
                    .ok()
                    .and_then(|m| data.get(k + 1..k + 1 + m))
                    .ok_or_else(|| ErrorKind::invalid(format!("cell {i} announces {m} nodes past the end of CELLS")))?;
                for &v in nodes {
                    ids.push(id(v, i)?);
                }
                k += 1 + nodes.len();
                offsets.push(ids.len());
            }
            if offsets.len() - 1 != n {
                return Err(ErrorKind::invalid(format!("CELLS announces {n} cells but holds {}", offsets.len() - 1)));
            }
            Ok((offsets, ids))
        }
    }
}

fn parse(data: &[u8]) -> Result<Raw, ErrorKind> {
    if data.iter().all(u8::is_ascii_whitespace) {
        return Err(ErrorKind::Empty);
    }
    let mut c = Cursor::new(data);
    let first = c.rest_of_line()?.unwrap_or_default();
    if !first.trim_start().to_ascii_lowercase().starts_with("# vtk datafile version") {
        return Err(ErrorKind::at(1, "not a VTK legacy file (no '# vtk DataFile Version' header)"));
    }
    c.rest_of_line()?; // title
    let line = c.line();
    let binary = match c.next_line()?.map(|s| s.to_ascii_uppercase()) {
        Some(s) if s == "ASCII" => false,
        Some(s) if s == "BINARY" => true,
        Some(s) => return Err(ErrorKind::at(line, format!("expected ASCII or BINARY, found '{}'", short(&s)))),
        None => return Err(ErrorKind::at(line, "unexpected end of file, expected ASCII or BINARY")),
    };
    let mut r = Reader { c, binary };
    let mut raw = Raw::default();
    let line = r.c.line();
    if r.c.token()?.map(str::to_ascii_uppercase).as_deref() != Some("DATASET") {
        return Err(ErrorKind::at(line, "expected DATASET"));
    }
    let kind = r.c.expect_token("the dataset type")?.to_ascii_uppercase();
    match kind.as_str() {
        "UNSTRUCTURED_GRID" => {}
        "POLYDATA" => raw.polydata = true,
        k => {
            return Err(ErrorKind::at(
                line,
                format!("unsupported dataset {} (supported: UNSTRUCTURED_GRID, POLYDATA)", short(k)),
            ))
        }
    }
    let mut have_points = false;
    let mut have_cells = false;
    let mut have_types = false;
    loop {
        r.c.skip_ws();
        let line = r.c.line();
        let Some(kw) = r.c.token()? else { break };
        match kw.to_ascii_uppercase().as_str() {
            "POINTS" => {
                let n: u64 = r.c.parse("the number of points")?;
                let t = dtype(line, r.c.expect_token("the points data type")?)?;
                r.end_line()?;
                let v = r.floats(n.saturating_mul(3), t, "POINTS")?;
                raw.points = v.chunks_exact(3).map(|p| DVec3::new(p[0], p[1], p[2])).collect();
                crate::assemble::check_finite(&raw.points, "point")?;
                have_points = true;
            }
            k @ ("CELLS" | "POLYGONS" | "VERTICES" | "LINES" | "TRIANGLE_STRIPS") => {
                let k = k.to_string();
                if !have_points {
                    return Err(ErrorKind::at(line, format!("{k} before POINTS")));
                }
                let n: u64 = r.c.parse("the number of cells")?;
                let size: u64 = r.c.parse("the cell list size")?;
                let (offs, conn) = r.cell_list(n, size, raw.points.len())?;
                match (k.as_str(), raw.polydata) {
                    ("CELLS", false) => {
                        raw.offsets = offs;
                        raw.conn = conn;
                        have_cells = true;
                    }
                    ("POLYGONS", true) => {
                        raw.types = vec![7; offs.len() - 1];
                        raw.offsets = offs;
                        raw.conn = conn;
                        have_cells = true;
                        have_types = true;
                    }
                    ("VERTICES" | "LINES", true) => {}
                    ("TRIANGLE_STRIPS", true) => {
                        if offs.len() > 1 {
                            return Err(ErrorKind::at(line, "TRIANGLE_STRIPS are not supported"));
                        }
                    }
                    _ => return Err(ErrorKind::at(line, format!("{k} in the wrong kind of dataset"))),
                }
            }
            "CELL_TYPES" => {
                let n: u64 = r.c.parse("the number of cell types")?;
                r.end_line()?;
                raw.types = r.ints(n, DType::I(4, true), "CELL_TYPES")?;
                have_types = true;
            }
            "METADATA" => {
                // Information keys VTK 9 writes after arrays: skip up to the next blank line.
                r.c.rest_of_line()?;
                while let Some(l) = r.c.rest_of_line()? {
                    if l.trim().is_empty() {
                        break;
                    }
                }
            }
            "FIELD" => skip_field(&mut r)?,
            "CELL_DATA" => {
                let n: u64 = r.c.parse("the number of cell values")?;
                raw.level = read_level(&mut r, n)?;
                break;
            }
            "POINT_DATA" => break,
            k => return Err(ErrorKind::at(line, format!("unexpected keyword '{}'", short(k)))),
        }
    }
    if !have_points {
        return Err(ErrorKind::invalid("no POINTS"));
    }
    if !have_cells {
        return Err(ErrorKind::invalid(if raw.polydata { "no POLYGONS" } else { "no CELLS" }));
    }
    if !have_types {
        return Err(ErrorKind::invalid("no CELL_TYPES"));
    }
    if raw.types.len() + 1 != raw.offsets.len() {
        return Err(ErrorKind::invalid(format!(
            "{} cell types for {} cells",
            raw.types.len(),
            raw.offsets.len().saturating_sub(1)
        )));
    }
    Ok(raw)
}

/// Skips a FIELD block: `FIELD name n`, then per array `name ncomp ntuples type` and its values.
fn skip_field(r: &mut Reader) -> Result<(), ErrorKind> {
    r.c.expect_token("the field name")?;
    let n: u64 = r.c.parse("the number of field arrays")?;
    for _ in 0..n {
        r.c.skip_ws();
        let line = r.c.line();
        r.c.expect_token("a field array name")?;
        let ncomp: u64 = r.c.parse("the number of components")?;
        let nt: u64 = r.c.parse("the number of tuples")?;
        let t = dtype(line, r.c.expect_token("the field array data type")?)?;
        r.end_line()?;
        r.floats(ncomp.saturating_mul(nt), t, "FIELD array")?;
        skip_metadata(r)?;
    }
    Ok(())
}

/// Reads the `level` array of a CELL_DATA block (as SCALARS, which hmorph writes, or in a FIELD,
/// which VTK writes), if it comes before any attribute of another kind.
fn read_level(r: &mut Reader, n: u64) -> Result<Option<Vec<i64>>, ErrorKind> {
    loop {
        r.c.skip_ws();
        let line = r.c.line();
        match r.c.token()?.map(str::to_ascii_uppercase).as_deref() {
            Some("SCALARS") => {
                let name = r.c.expect_token("the array name")?.to_string();
                let t = dtype(line, r.c.expect_token("the array data type")?)?;
                let rest = r.c.rest_of_line()?.unwrap_or_default().trim().to_string();
                let ncomp: u64 = if rest.is_empty() {
                    1
                } else {
                    rest.parse().map_err(|_| ErrorKind::at(line, "bad number of components"))?
                };
                r.c.skip_ws();
                if r.c.token()?.map(str::to_ascii_uppercase).as_deref() != Some("LOOKUP_TABLE") {
                    return Err(ErrorKind::at(line + 1, "expected LOOKUP_TABLE"));
                }
                r.c.expect_token("the lookup table name")?;
                r.end_line()?;
                let total = n.saturating_mul(ncomp);
                if name == "level" && ncomp == 1 && matches!(t, DType::I(..)) {
                    return r.ints(total, t, "level").map(Some);
                }
                r.floats(total, t, "cell data")?;
            }
            Some("FIELD") => {
                r.c.expect_token("the field name")?;
                let count: u64 = r.c.parse("the number of field arrays")?;
                for _ in 0..count {
                    r.c.skip_ws();
                    let line = r.c.line();
                    let name = r.c.expect_token("a field array name")?.to_string();
                    let ncomp: u64 = r.c.parse("the number of components")?;
                    let nt: u64 = r.c.parse("the number of tuples")?;
                    let t = dtype(line, r.c.expect_token("the field array data type")?)?;
                    r.end_line()?;
                    let total = ncomp.saturating_mul(nt);
                    if name == "level" && ncomp == 1 && nt == n && matches!(t, DType::I(..)) {
                        return r.ints(total, t, "level").map(Some);
                    }
                    r.floats(total, t, "FIELD array")?;
                    skip_metadata(r)?;
                }
            }
            _ => return Ok(None),
        }
    }
}

/// Skips a METADATA block (up to its blank line) if one comes next.
fn skip_metadata(r: &mut Reader) -> Result<(), ErrorKind> {
    if r.c.peek_starts_with(b"METADATA") {
        r.c.token()?;
        r.c.rest_of_line()?;
        while let Some(l) = r.c.rest_of_line()? {
            if l.trim().is_empty() {
                break;
            }
        }
    }
    Ok(())
}

/// Writes a volume mesh as ASCII legacy VTK (UNSTRUCTURED_GRID, classic CELLS layout), with
/// `level` (when `mesh.levels` is set) and `cell_data` as CELL_DATA SCALARS.
pub fn write_vtk_volume<W: Write + ?Sized>(
    w: &mut W,
    mesh: &VolumeMesh,
    cell_data: &[CellData],
) -> Result<(), ErrorKind> {
    let arrays = crate::writers::check_volume(mesh, cell_data)?;
    let cells: Vec<(u8, &[u32])> =
        mesh.cells.iter().map(|c: &Cell| (crate::assemble::vtk_type(c), c.nodes())).collect();
    write_grid(w, "hmorph volume mesh", &mesh.points, &cells, &arrays)
}

/// Writes a surface as ASCII legacy VTK (UNSTRUCTURED_GRID of triangles 5 and quads 9).
pub fn write_vtk_surface<W: Write + ?Sized>(w: &mut W, mesh: &SurfaceMesh) -> Result<(), ErrorKind> {
    crate::writers::check_surface(mesh)?;
    let cells: Vec<(u8, &[u32])> =
        mesh.faces.iter().map(|f: &Face| (crate::assemble::vtk_face_type(f), f.nodes())).collect();
    write_grid(w, "hmorph surface", &mesh.points, &cells, &[])
}

fn write_grid<W: Write + ?Sized>(
    w: &mut W,
    title: &str,
    points: &[DVec3],
    cells: &[(u8, &[u32])],
    arrays: &[(&str, CellSlice)],
) -> Result<(), ErrorKind> {
    let io = |e: std::io::Error| ErrorKind::write(&e);
    writeln!(w, "# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET UNSTRUCTURED_GRID").map_err(io)?;
    writeln!(w, "POINTS {} double", points.len()).map_err(io)?;
    for p in points {
        writeln!(w, "{:?} {:?} {:?}", p.x, p.y, p.z).map_err(io)?;
    }
    let size: usize = cells.iter().map(|(_, n)| n.len() + 1).sum();
    writeln!(w, "CELLS {} {size}", cells.len()).map_err(io)?;
    for (_, nodes) in cells {
        write!(w, "{}", nodes.len()).map_err(io)?;
        for v in *nodes {
            write!(w, " {v}").map_err(io)?;
        }
        writeln!(w).map_err(io)?;
    }
    writeln!(w, "CELL_TYPES {}", cells.len()).map_err(io)?;
    for (t, _) in cells {
        writeln!(w, "{t}").map_err(io)?;
    }
    if !arrays.is_empty() {
        writeln!(w, "CELL_DATA {}", cells.len()).map_err(io)?;
    }
    for (name, vals) in arrays {
        // Legacy names cannot hold whitespace; VTK decodes %XX escapes.
        let name: String =
            name.chars().map(|ch| if ch.is_whitespace() { "%20".to_string() } else { ch.to_string() }).collect();
        match vals {
            CellSlice::Int(v) => {
                writeln!(w, "SCALARS {name} int 1\nLOOKUP_TABLE default").map_err(io)?;
                for x in *v {
                    writeln!(w, "{x}").map_err(io)?;
                }
            }
            CellSlice::Float(v) => {
                writeln!(w, "SCALARS {name} double 1\nLOOKUP_TABLE default").map_err(io)?;
                for x in *v {
                    writeln!(w, "{x:?}").map_err(io)?;
                }
            }
        }
    }
    Ok(())
}
