//! VTK XML UnstructuredGrid (`.vtu`).
//!
//! Reading: ascii, inline binary (base64) and appended (raw or base64) data arrays; header type
//! UInt32 or UInt64; no compression or `vtkZLibDataCompressor`; little- or big-endian; any integer
//! or float array types; several pieces (concatenated). This covers what VTK's
//! `vtkXMLUnstructuredGridWriter` and meshio produce. Only the XML before `<AppendedData>` goes
//! through the XML parser (raw appended bytes are not XML); each appended array is found by its
//! offset. A CellData integer array named `level` becomes `VolumeMesh::levels`.
//!
//! Writing: binary, uncompressed, header UInt64, Float64 points, Int64 connectivity and offsets,
//! UInt8 types, cell data as Int32/Float64; either appended raw (the default, compact) or inline
//! base64 (pure XML).

use crate::assemble::VtkCells;
use crate::error::ErrorKind;
use crate::text::short;
use crate::writers::CellSlice;
use crate::CellData;
use base64::Engine;
use hmorph_topo::{DVec3, SurfaceMesh, VolumeMesh};
use quick_xml::events::{BytesStart, Event};
use std::io::{Read, Write};

/// How the VTU writer stores its arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum VtuEncoding {
    /// All arrays raw in one `<AppendedData encoding="raw">` block (smallest, fastest).
    #[default]
    AppendedRaw,
    /// Each array base64-encoded inside its `<DataArray format="binary">` (valid plain XML).
    InlineBase64,
}

#[derive(Clone, Copy, PartialEq)]
enum Section {
    Other,
    Points,
    Cells,
    CellData,
}

#[derive(Clone, Copy, PartialEq)]
enum Fmt {
    Ascii,
    Binary,
    Appended(usize),
}

struct Array {
    piece: usize,
    section: Section,
    dtype: String,
    name: String,
    ncomp: usize,
    format: Fmt,
    text: Vec<u8>,
    line: usize,
}

struct Piece {
    npoints: usize,
    ncells: usize,
}

struct Header {
    little: bool,
    hsize: usize,
    zlib: bool,
}

struct Appended<'a> {
    base64: bool,
    data: &'a [u8],
    /// Sorted distinct offsets of all appended arrays, to bound each base64 array's text.
    offsets: Vec<usize>,
}

/// The points and cells of all pieces, in VTK form.
struct Raw {
    points: Vec<DVec3>,
    types: Vec<u8>,
    offsets: Vec<usize>,
    conn: Vec<u32>,
    level: Option<Vec<i64>>,
}

/// Reads the triangles and quads (and 3/4-node polygons) of a VTU file as a surface.
pub fn read_vtu_surface(data: &[u8]) -> Result<SurfaceMesh, ErrorKind> {
    let mut raw = parse(data)?;
    let (cells, points) = raw.split();
    cells.surface(points)
}

/// Reads the tets, hexes and pyramids of a VTU file as a volume mesh (faces and lower-dimensional
/// cells are skipped), with `level` cell data when present.
pub fn read_vtu_volume(data: &[u8]) -> Result<VolumeMesh, ErrorKind> {
    let mut raw = parse(data)?;
    let (cells, points) = raw.split();
    cells.volume(points)
}

impl Raw {
    /// The cell list, and the points moved out beside it.
    fn split(&mut self) -> (VtkCells<'_, u8>, Vec<DVec3>) {
        let points = std::mem::take(&mut self.points);
        (
            VtkCells { types: &self.types, offsets: &self.offsets, conn: &self.conn, level: self.level.as_deref() },
            points,
        )
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).rposition(|w| w == needle)
}

fn line_of(data: &[u8], pos: usize) -> usize {
    1 + data.iter().take(pos).filter(|&&b| b == b'\n').count()
}

fn attr(e: &BytesStart, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.local_name().as_ref() == key.as_bytes())
        .map(|a| String::from_utf8_lossy(&a.value).into_owned())
}

fn parse(data: &[u8]) -> Result<Raw, ErrorKind> {
    if data.iter().all(u8::is_ascii_whitespace) {
        return Err(ErrorKind::Empty);
    }
    if find(data, b"<VTKFile").is_none() {
        return Err(ErrorKind::invalid("not a VTK XML file (no <VTKFile>)"));
    }
    if !data.trim_ascii_end().ends_with(b"</VTKFile>") {
        return Err(ErrorKind::invalid("truncated file (it does not end with </VTKFile>)"));
    }
    // Only the XML before the appended data is parsed as XML.
    let (xml, appended_tag) = match find(data, b"<AppendedData") {
        Some(p) => {
            let close = data[p..]
                .iter()
                .position(|&b| b == b'>')
                .ok_or_else(|| ErrorKind::invalid("unterminated <AppendedData> tag"))?;
            (&data[..p + close + 1], Some(p + close + 1))
        }
        None => (data, None),
    };
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut buf = Vec::new();
    let mut header: Option<Header> = None;
    let mut pieces: Vec<Piece> = Vec::new();
    let mut arrays: Vec<Array> = Vec::new();
    let mut section = Section::Other;
    let mut in_array = false;
    // Elements nested in a DataArray (VTK writes <InformationKey> ones): their text is not data.
    let mut nested = 0usize;
    let mut appended_b64 = false;
    loop {
        buf.clear();
        let pos = reader.buffer_position() as usize;
        let ev = reader
            .read_event_into(&mut buf)
            .map_err(|e| ErrorKind::at(line_of(xml, reader.error_position() as usize), format!("XML error: {e}")))?;
        let line = || line_of(xml, pos);
        match ev {
            Event::Start(_) if in_array => nested += 1,
            Event::End(_) if in_array && nested > 0 => nested -= 1,
            Event::Empty(_) if in_array => {}
            Event::Start(ref e) | Event::Empty(ref e) => {
                let empty = matches!(ev, Event::Empty(_));
                match e.local_name().as_ref() {
                    b"VTKFile" => {
                        let ty = attr(e, "type").unwrap_or_default();
                        if ty != "UnstructuredGrid" {
                            return Err(ErrorKind::at(
                                line(),
                                format!("unsupported VTK XML type '{}' (only UnstructuredGrid)", short(&ty)),
                            ));
                        }
                        let little = match attr(e, "byte_order").as_deref() {
                            None | Some("LittleEndian") => true,
                            Some("BigEndian") => false,
                            Some(o) => return Err(ErrorKind::at(line(), format!("unknown byte_order '{}'", short(o)))),
                        };
                        let hsize = match attr(e, "header_type").as_deref() {
                            None | Some("UInt32") => 4,
                            Some("UInt64") => 8,
                            Some(h) => {
                                return Err(ErrorKind::at(line(), format!("unsupported header_type '{}'", short(h))))
                            }
                        };
                        let zlib = match attr(e, "compressor").as_deref() {
                            None | Some("") => false,
                            Some("vtkZLibDataCompressor") => true,
                            Some(c) => {
                                return Err(ErrorKind::at(
                                    line(),
                                    format!("unsupported compressor '{}' (only vtkZLibDataCompressor)", short(c)),
                                ))
                            }
                        };
                        header = Some(Header { little, hsize, zlib });
                    }
                    b"Piece" => {
                        let num = |k: &str| -> Result<usize, ErrorKind> {
                            attr(e, k)
                                .and_then(|v| v.trim().parse().ok())
                                .ok_or_else(|| ErrorKind::at(line(), format!("<Piece> without a valid {k}")))
                        };
                        pieces.push(Piece { npoints: num("NumberOfPoints")?, ncells: num("NumberOfCells")? });
                    }
                    b"Points" if !empty => section = Section::Points,
                    b"Cells" if !empty => section = Section::Cells,
                    b"CellData" if !empty => section = Section::CellData,
                    b"PointData" | b"FieldData" if !empty => section = Section::Other,
                    b"DataArray" => {
                        let format = match attr(e, "format").as_deref() {
                            Some("ascii") => Fmt::Ascii,
                            Some("binary") => Fmt::Binary,
                            Some("appended") => {
                                let off = attr(e, "offset").and_then(|v| v.trim().parse().ok()).ok_or_else(|| {
                                    ErrorKind::at(line(), "appended DataArray without a valid offset")
                                })?;
                                Fmt::Appended(off)
                            }
                            f => {
                                return Err(ErrorKind::at(
                                    line(),
                                    format!("unknown DataArray format '{}'", short(f.unwrap_or(""))),
                                ))
                            }
                        };
                        let ncomp = match attr(e, "NumberOfComponents") {
                            Some(v) => v.trim().parse().map_err(|_| ErrorKind::at(line(), "bad NumberOfComponents"))?,
                            None => 1,
                        };
                        arrays.push(Array {
                            piece: pieces.len().saturating_sub(1),
                            section,
                            dtype: attr(e, "type").unwrap_or_default(),
                            name: attr(e, "Name").unwrap_or_default(),
                            ncomp,
                            format,
                            text: Vec::new(),
                            line: line(),
                        });
                        in_array = !empty;
                    }
                    b"AppendedData" => {
                        appended_b64 = match attr(e, "encoding").as_deref() {
                            Some("raw") => false,
                            Some("base64") => true,
                            o => {
                                return Err(ErrorKind::at(
                                    line(),
                                    format!("unknown AppendedData encoding '{}'", short(o.unwrap_or(""))),
                                ))
                            }
                        };
                    }
                    _ => {}
                }
            }
            Event::End(ref e) => match e.local_name().as_ref() {
                b"DataArray" => in_array = false,
                b"Points" | b"Cells" | b"CellData" | b"PointData" | b"FieldData" => section = Section::Other,
                _ => {}
            },
            Event::Text(ref t) if in_array && nested == 0 => {
                if let Some(a) = arrays.last_mut() {
                    a.text.extend_from_slice(t);
                }
            }
            Event::CData(ref t) if in_array && nested == 0 => {
                if let Some(a) = arrays.last_mut() {
                    a.text.extend_from_slice(t);
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    let header = header.ok_or_else(|| ErrorKind::invalid("no <VTKFile> element"))?;
    if pieces.is_empty() {
        return Err(ErrorKind::invalid("no <Piece>"));
    }
    let appended = match appended_tag {
        Some(start) => {
            let rest = &data[start..];
            let us = rest
                .iter()
                .position(|&b| b == b'_')
                .ok_or_else(|| ErrorKind::invalid("<AppendedData> without the '_' marker"))?;
            let body = &rest[us + 1..];
            let end = rfind(body, b"</AppendedData")
                .ok_or_else(|| ErrorKind::truncated("no </AppendedData> after the appended data"))?;
            let mut offsets: Vec<usize> = arrays
                .iter()
                .filter_map(|a| match a.format {
                    Fmt::Appended(o) => Some(o),
                    _ => None,
                })
                .collect();
            offsets.sort_unstable();
            offsets.dedup();
            Some(Appended { base64: appended_b64, data: &body[..end], offsets })
        }
        None => None,
    };
    let dec = Decoder { header: &header, appended: appended.as_ref() };
    assemble(&dec, &pieces, &arrays)
}

fn assemble(dec: &Decoder, pieces: &[Piece], arrays: &[Array]) -> Result<Raw, ErrorKind> {
    let mut raw = Raw { points: Vec::new(), types: Vec::new(), offsets: vec![0], conn: Vec::new(), level: None };
    let mut levels: Vec<i64> = Vec::new();
    let mut any_level = false;
    for (pi, piece) in pieces.iter().enumerate() {
        let in_piece = |s: Section| arrays.iter().filter(move |a| a.piece == pi && a.section == s);
        let base = raw.points.len();
        let pts = in_piece(Section::Points).next();
        if piece.npoints > 0 {
            let pts = pts.ok_or_else(|| ErrorKind::invalid(format!("piece {pi} has no Points array")))?;
            if pts.ncomp != 3 {
                return Err(ErrorKind::at(pts.line, "Points must have 3 components"));
            }
            let v = dec.floats(pts, piece.npoints.saturating_mul(3))?;
            raw.points.extend(v.chunks_exact(3).map(|p| DVec3::new(p[0], p[1], p[2])));
        }
        let cell = |name: &str| {
            in_piece(Section::Cells)
                .find(|a| a.name == name)
                .ok_or_else(|| ErrorKind::invalid(format!("piece {pi} has no '{name}' cell array")))
        };
        if piece.ncells == 0 {
            continue;
        }
        let offs = dec.ints(cell("offsets")?, piece.ncells)?;
        let types = dec.ints(cell("types")?, piece.ncells)?;
        let nconn = offs.last().copied().unwrap_or(0);
        if offs.first().is_some_and(|&o| o < 0) || offs.windows(2).any(|w| w[1] < w[0]) {
            return Err(ErrorKind::invalid(format!("piece {pi}: offsets are not increasing")));
        }
        let nconn = usize::try_from(nconn).map_err(|_| ErrorKind::invalid("bad offsets"))?;
        let conn = dec.ints(cell("connectivity")?, nconn)?;
        let np = piece.npoints;
        for (k, &v) in conn.iter().enumerate() {
            if v < 0 || v as u64 >= np as u64 {
                return Err(ErrorKind::invalid(format!(
                    "piece {pi}: connectivity entry {k} is point {v} (the piece has {np} points)"
                )));
            }
            raw.conn.push((base + v as usize) as u32);
        }
        let cbase = *raw.offsets.last().unwrap_or(&0);
        raw.offsets.extend(offs.iter().map(|&o| cbase + o as usize));
        for &t in &types {
            raw.types.push(u8::try_from(t).map_err(|_| ErrorKind::invalid(format!("cell type {t}")))?);
        }
        match in_piece(Section::CellData).find(|a| a.name == "level" && a.ncomp == 1) {
            Some(a) if is_int(&a.dtype) => {
                any_level = true;
                levels.extend(dec.ints(a, piece.ncells)?);
            }
            _ => levels.extend(std::iter::repeat_n(-1, piece.ncells)),
        }
    }
    if u32::try_from(raw.points.len()).is_err() {
        return Err(ErrorKind::invalid("too many points"));
    }
    if any_level {
        raw.level = Some(levels);
    }
    Ok(raw)
}

fn is_int(t: &str) -> bool {
    matches!(t, "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64" | "UInt64")
}

/// (byte size, is float, is signed) of a VTK XML type name.
fn type_info(t: &str) -> Option<(usize, bool, bool)> {
    Some(match t {
        "Int8" => (1, false, true),
        "UInt8" => (1, false, false),
        "Int16" => (2, false, true),
        "UInt16" => (2, false, false),
        "Int32" => (4, false, true),
        "UInt32" => (4, false, false),
        "Int64" => (8, false, true),
        "UInt64" => (8, false, false),
        "Float32" => (4, true, true),
        "Float64" => (8, true, true),
        _ => return None,
    })
}

struct Decoder<'a> {
    header: &'a Header,
    appended: Option<&'a Appended<'a>>,
}

/// Decodes base64 that may be several independently padded encodings one after another (VTK and
/// meshio encode a compressed array's header and its data separately).
fn b64_multi(text: &[u8]) -> Result<Vec<u8>, ErrorKind> {
    let s: Vec<u8> = text.iter().copied().filter(|b| !b.is_ascii_whitespace()).collect();
    if s.len() % 4 != 0 {
        return Err(ErrorKind::invalid("base64 data whose length is not a multiple of 4"));
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut start = 0;
    for q in (0..s.len()).step_by(4) {
        let end = q + 4;
        if s[q..end].contains(&b'=') || end == s.len() {
            base64::engine::general_purpose::STANDARD
                .decode_vec(&s[start..end], &mut out)
                .map_err(|e| ErrorKind::invalid(format!("bad base64 data: {e}")))?;
            start = end;
        }
    }
    Ok(out)
}

impl Decoder<'_> {
    fn uint(&self, b: &[u8]) -> u64 {
        let mut a = [0u8; 8];
        let n = b.len().min(8);
        if self.header.little {
            a[..n].copy_from_slice(&b[..n]);
            u64::from_le_bytes(a)
        } else {
            a[8 - n..].copy_from_slice(&b[..n]);
            u64::from_be_bytes(a)
        }
    }

    /// The `i`-th header integer of a binary block.
    fn hdr(&self, b: &[u8], i: usize, what: &str) -> Result<u64, ErrorKind> {
        let h = self.header.hsize;
        b.get(i * h..(i + 1) * h)
            .map(|x| self.uint(x))
            .ok_or_else(|| ErrorKind::truncated(format!("{what}: block header")))
    }

    /// The payload of a binary block (header then data, possibly zlib blocks), which must be
    /// exactly `want` bytes.
    fn block(&self, b: &[u8], want: usize, what: &str) -> Result<Vec<u8>, ErrorKind> {
        let h = self.header.hsize;
        if !self.header.zlib {
            let n = self.hdr(b, 0, what)?;
            if n != want as u64 {
                return Err(ErrorKind::invalid(format!("{what}: {n} bytes of data, expected {want}")));
            }
            return b.get(h..h + want).map(<[u8]>::to_vec).ok_or_else(|| {
                ErrorKind::truncated(format!("{what}: {want} bytes announced, {} present", b.len().saturating_sub(h)))
            });
        }
        let nb = self.hdr(b, 0, what)?;
        let bs = self.hdr(b, 1, what)?;
        let last = self.hdr(b, 2, what)?;
        if nb.saturating_mul(h as u64) > b.len() as u64 {
            return Err(ErrorKind::truncated(format!("{what}: {nb} compressed blocks announced")));
        }
        let nb = nb as usize;
        let total = if nb == 0 {
            0
        } else {
            (nb as u64 - 1).saturating_mul(bs).saturating_add(if last == 0 { bs } else { last })
        };
        if total != want as u64 {
            return Err(ErrorKind::invalid(format!(
                "{what}: {total} bytes of data once uncompressed, expected {want}"
            )));
        }
        let mut pos = (3 + nb) * h;
        let mut out = Vec::with_capacity(want);
        for i in 0..nb {
            let csize = self.hdr(b, 3 + i, what)? as usize;
            let chunk = b
                .get(pos..pos.saturating_add(csize))
                .ok_or_else(|| ErrorKind::truncated(format!("{what}: compressed block {i}")))?;
            pos += csize;
            let usize_ = if i + 1 == nb && last != 0 { last } else { bs } as usize;
            let before = out.len();
            flate2::read::ZlibDecoder::new(chunk)
                .take(usize_ as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| ErrorKind::invalid(format!("{what}: zlib error: {e}")))?;
            if out.len() - before != usize_ {
                return Err(ErrorKind::invalid(format!(
                    "{what}: compressed block {i} holds {} bytes, expected {usize_}",
                    out.len() - before
                )));
            }
        }
        Ok(out)
    }

    /// The raw little/big-endian bytes of `count` values of an array.
    fn bytes(&self, a: &Array, count: usize, size: usize) -> Result<Vec<u8>, ErrorKind> {
        let what = format!("DataArray '{}' (line {})", a.name, a.line);
        let want = count.checked_mul(size).ok_or_else(|| ErrorKind::invalid(format!("{what}: too large")))?;
        match a.format {
            Fmt::Binary => self.block(&b64_multi(&a.text)?, want, &what),
            Fmt::Appended(off) => {
                let app = self
                    .appended
                    .ok_or_else(|| ErrorKind::invalid(format!("{what}: appended, but there is no <AppendedData>")))?;
                let rest = app
                    .data
                    .get(off..)
                    .ok_or_else(|| ErrorKind::truncated(format!("{what}: offset {off} past the appended data")))?;
                if app.base64 {
                    let end = app.offsets.iter().find(|&&o| o > off).map_or(rest.len(), |&o| (o - off).min(rest.len()));
                    self.block(&b64_multi(&rest[..end])?, want, &what)
                } else {
                    self.block(rest, want, &what)
                }
            }
            Fmt::Ascii => Err(ErrorKind::invalid("internal: ascii array decoded as binary")),
        }
    }

    fn floats(&self, a: &Array, count: usize) -> Result<Vec<f64>, ErrorKind> {
        let (size, float, signed) = type_info(&a.dtype)
            .ok_or_else(|| ErrorKind::at(a.line, format!("unsupported DataArray type '{}'", short(&a.dtype))))?;
        if a.format == Fmt::Ascii {
            return ascii(a, count, |t| t.parse::<f64>().ok());
        }
        let b = self.bytes(a, count, size)?;
        Ok(b.chunks_exact(size)
            .map(|x| {
                let u = self.uint(x);
                match (float, size, signed) {
                    (true, 4, _) => f32::from_bits(u as u32) as f64,
                    (true, _, _) => f64::from_bits(u),
                    (false, _, true) => sign_extend(u, size) as f64,
                    (false, _, false) => u as f64,
                }
            })
            .collect())
    }

    fn ints(&self, a: &Array, count: usize) -> Result<Vec<i64>, ErrorKind> {
        let (size, float, signed) = type_info(&a.dtype)
            .ok_or_else(|| ErrorKind::at(a.line, format!("unsupported DataArray type '{}'", short(&a.dtype))))?;
        if float {
            return Err(ErrorKind::at(a.line, format!("DataArray '{}' must be an integer type", a.name)));
        }
        if a.format == Fmt::Ascii {
            return ascii(a, count, |t| t.parse::<i64>().ok());
        }
        let b = self.bytes(a, count, size)?;
        Ok(b.chunks_exact(size)
            .map(|x| {
                let u = self.uint(x);
                if signed {
                    sign_extend(u, size)
                } else {
                    i64::try_from(u).unwrap_or(i64::MAX)
                }
            })
            .collect())
    }
}

fn sign_extend(u: u64, size: usize) -> i64 {
    if size >= 8 {
        return u as i64;
    }
    let shift = 64 - 8 * size as u32;
    ((u << shift) as i64) >> shift
}

fn ascii<T>(a: &Array, count: usize, p: impl Fn(&str) -> Option<T>) -> Result<Vec<T>, ErrorKind> {
    let text = std::str::from_utf8(&a.text).map_err(|_| ErrorKind::at(a.line, "DataArray text is not UTF-8"))?;
    let mut out = Vec::with_capacity(count.min(a.text.len() / 2 + 1));
    for t in text.split_ascii_whitespace() {
        out.push(
            p(t).ok_or_else(|| {
                ErrorKind::at(a.line, format!("DataArray '{}': '{}' is not a number", a.name, short(t)))
            })?,
        );
        if out.len() > count {
            break;
        }
    }
    if out.len() != count {
        return Err(ErrorKind::at(
            a.line,
            format!("DataArray '{}' has {} values, expected {count}", a.name, out.len()),
        ));
    }
    Ok(out)
}

/// Writes a volume mesh as VTU (see the module documentation), with `level` and `cell_data` as
/// CellData arrays.
pub fn write_vtu_volume<W: Write + ?Sized>(
    w: &mut W,
    mesh: &VolumeMesh,
    cell_data: &[CellData],
    enc: VtuEncoding,
) -> Result<(), ErrorKind> {
    let arrays = crate::writers::check_volume(mesh, cell_data)?;
    let cells: Vec<(u8, &[u32])> = mesh.cells.iter().map(|c| (crate::assemble::vtk_type(c), c.nodes())).collect();
    write_grid(w, &mesh.points, &cells, &arrays, enc)
}

/// Writes a surface as VTU: triangles (type 5) and quads (type 9).
pub fn write_vtu_surface<W: Write + ?Sized>(w: &mut W, mesh: &SurfaceMesh, enc: VtuEncoding) -> Result<(), ErrorKind> {
    crate::writers::check_surface(mesh)?;
    let cells: Vec<(u8, &[u32])> = mesh.faces.iter().map(|f| (crate::assemble::vtk_face_type(f), f.nodes())).collect();
    write_grid(w, &mesh.points, &cells, &[], enc)
}

fn write_grid<W: Write + ?Sized>(
    w: &mut W,
    points: &[DVec3],
    cells: &[(u8, &[u32])],
    cell_arrays: &[(&str, CellSlice)],
    enc: VtuEncoding,
) -> Result<(), ErrorKind> {
    let io = |e: std::io::Error| ErrorKind::write(&e);
    // (section, type, name, ncomp, little-endian bytes)
    let mut arrays: Vec<(Section, &str, String, usize, Vec<u8>)> = Vec::new();
    for (name, vals) in cell_arrays {
        let (ty, bytes): (&str, Vec<u8>) = match vals {
            CellSlice::Int(v) => ("Int32", v.iter().flat_map(|x| x.to_le_bytes()).collect()),
            CellSlice::Float(v) => ("Float64", v.iter().flat_map(|x| x.to_le_bytes()).collect()),
        };
        arrays.push((Section::CellData, ty, name.to_string(), 1, bytes));
    }
    let pts: Vec<u8> = points.iter().flat_map(|p| [p.x, p.y, p.z]).flat_map(f64::to_le_bytes).collect();
    arrays.push((Section::Points, "Float64", "Points".into(), 3, pts));
    let conn: Vec<u8> = cells.iter().flat_map(|(_, n)| n.iter()).flat_map(|&v| (v as i64).to_le_bytes()).collect();
    let mut end = 0i64;
    let offs: Vec<u8> = cells
        .iter()
        .flat_map(|(_, n)| {
            end += n.len() as i64;
            end.to_le_bytes()
        })
        .collect();
    let types: Vec<u8> = cells.iter().map(|(t, _)| *t).collect();
    arrays.push((Section::Cells, "Int64", "connectivity".into(), 1, conn));
    arrays.push((Section::Cells, "Int64", "offsets".into(), 1, offs));
    arrays.push((Section::Cells, "UInt8", "types".into(), 1, types));

    writeln!(w, "<?xml version=\"1.0\"?>").map_err(io)?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )
    .map_err(io)?;
    writeln!(w, "  <UnstructuredGrid>").map_err(io)?;
    writeln!(w, "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">", points.len(), cells.len()).map_err(io)?;
    let mut offset = 0usize;
    for sec in [Section::CellData, Section::Points, Section::Cells] {
        let tag = match sec {
            Section::CellData => "CellData",
            Section::Points => "Points",
            _ => "Cells",
        };
        if sec == Section::CellData && cell_arrays.is_empty() {
            continue;
        }
        writeln!(w, "      <{tag}>").map_err(io)?;
        for (s, ty, name, ncomp, bytes) in &arrays {
            if *s != sec {
                continue;
            }
            let name = quick_xml::escape::escape(name.as_str());
            write!(w, "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{ncomp}\" ")
                .map_err(io)?;
            match enc {
                VtuEncoding::AppendedRaw => {
                    writeln!(w, "format=\"appended\" offset=\"{offset}\"/>").map_err(io)?;
                    offset += 8 + bytes.len();
                }
                VtuEncoding::InlineBase64 => {
                    let mut block = (bytes.len() as u64).to_le_bytes().to_vec();
                    block.extend_from_slice(bytes);
                    let text = base64::engine::general_purpose::STANDARD.encode(&block);
                    writeln!(w, "format=\"binary\">\n          {text}\n        </DataArray>").map_err(io)?;
                }
            }
        }
        writeln!(w, "      </{tag}>").map_err(io)?;
    }
    writeln!(w, "    </Piece>\n  </UnstructuredGrid>").map_err(io)?;
    if enc == VtuEncoding::AppendedRaw {
        write!(w, "  <AppendedData encoding=\"raw\">\n   _").map_err(io)?;
        for sec in [Section::CellData, Section::Points, Section::Cells] {
            for (s, _, _, _, bytes) in &arrays {
                if *s == sec {
                    w.write_all(&(bytes.len() as u64).to_le_bytes()).map_err(io)?;
                    w.write_all(bytes).map_err(io)?;
                }
            }
        }
        writeln!(w, "\n  </AppendedData>").map_err(io)?;
    }
    writeln!(w, "</VTKFile>").map_err(io)?;
    Ok(())
}
