//! Gmsh MSH: reading versions 2.2 (2.x) and 4.1, ASCII and binary (little-endian, 8-byte size_t);
//! writing version 4.1 ASCII.
//!
//! Reading keeps triangles (type 2) and quads (3) for surfaces and tets (4), hexes (5) and
//! pyramids (7) for volumes; every other element (points, lines, and the boundary faces of a
//! volume file) is skipped. Node tags may be sparse and in any order: they are mapped to indices in
//! the order the nodes appear. Elements are returned sorted by element tag (stable), which is the
//! order gmsh itself numbers them in and lets a written file read back in its original order.
//! Gmsh's node order for these types equals VTK's.

use crate::error::ErrorKind;
use crate::text::{short, Cursor};
use hmorph_topo::{Cell, DVec3, Face, SurfaceMesh, VolumeMesh};
use rustc_hash::FxHashMap;
use std::io::Write;

/// Number of nodes of a gmsh element type (the common linear and high-order ones).
fn gmsh_node_count(t: i64) -> Option<usize> {
    Some(match t {
        1 => 2,
        2 => 3,
        3 => 4,
        4 => 4,
        5 => 8,
        6 => 6,
        7 => 5,
        8 => 3,
        9 => 6,
        10 => 9,
        11 => 10,
        12 => 27,
        13 => 18,
        14 => 14,
        15 => 1,
        16 => 8,
        17 => 20,
        18 => 15,
        19 => 13,
        20 => 9,
        21 => 10,
        22 => 12,
        23 => 15,
        24 => 15,
        25 => 21,
        26 => 4,
        27 => 5,
        28 => 6,
        29 => 20,
        30 => 35,
        31 => 56,
        92 => 64,
        93 => 125,
        _ => return None,
    })
}

/// Whether an element type is one hmorph keeps (surface or volume).
fn kept(t: i64) -> bool {
    matches!(t, 2 | 3 | 4 | 5 | 7)
}

/// An element of a kept type, with its nodes as tags (resolved once all nodes are known).
struct RawElem {
    tag: u64,
    gtype: u8,
    start: usize,
}

/// What the sections of a file contain, before node tags are resolved.
#[derive(Default)]
struct Raw {
    node_tags: Vec<u64>,
    points: Vec<DVec3>,
    elems: Vec<RawElem>,
    conn: Vec<u64>,
    seen_nodes: bool,
    seen_elements: bool,
}

impl Raw {
    fn push_elem(&mut self, tag: u64, gtype: i64, nodes: impl IntoIterator<Item = u64>) {
        let start = self.conn.len();
        self.conn.extend(nodes);
        self.elems.push(RawElem { tag, gtype: gtype as u8, start });
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Version {
    V2,
    V41,
}

/// The file's format line.
#[derive(Clone, Copy)]
struct Format {
    version: Version,
    binary: bool,
}

/// Reads the triangles and quads of an MSH file as a surface.
pub fn read_msh_surface(data: &[u8]) -> Result<SurfaceMesh, ErrorKind> {
    let raw = parse(data)?;
    let map = node_map(&raw)?;
    let mut faces = Vec::new();
    for e in sorted(&raw.elems) {
        if matches!(e.gtype, 2 | 3) {
            let nodes = resolve(&raw, e, &map)?;
            if let Some(f) = crate::assemble::face_from(&nodes) {
                faces.push(f);
            }
        }
    }
    crate::assemble::surface(raw.points, faces)
}

/// Reads the tets, hexes and pyramids of an MSH file as a volume mesh.
pub fn read_msh_volume(data: &[u8]) -> Result<VolumeMesh, ErrorKind> {
    let raw = parse(data)?;
    let map = node_map(&raw)?;
    let mut cells = Vec::new();
    for e in sorted(&raw.elems) {
        let vtk = match e.gtype {
            4 => 10,
            5 => 12,
            7 => 14,
            _ => continue,
        };
        let nodes = resolve(&raw, e, &map)?;
        if let Some(c) = crate::assemble::cell_from_vtk(vtk, &nodes) {
            cells.push(c);
        }
    }
    crate::assemble::volume(raw.points, cells, None)
}

/// The elements in order of tag (stable, so equal tags keep file order).
fn sorted(elems: &[RawElem]) -> Vec<&RawElem> {
    let mut v: Vec<&RawElem> = elems.iter().collect();
    if !v.windows(2).all(|w| w[0].tag <= w[1].tag) {
        v.sort_by_key(|e| e.tag);
    }
    v
}

/// Node tag to point index.
enum NodeMap {
    /// Tags are 1..=n in order.
    Dense,
    /// Anything else.
    Sparse(FxHashMap<u64, u32>),
}

fn node_map(raw: &Raw) -> Result<NodeMap, ErrorKind> {
    if !raw.seen_nodes {
        return Err(ErrorKind::invalid("no $Nodes section"));
    }
    if !raw.seen_elements {
        return Err(ErrorKind::invalid("no $Elements section"));
    }
    if raw.points.len() > u32::MAX as usize {
        return Err(ErrorKind::invalid("too many nodes"));
    }
    if raw.node_tags.iter().enumerate().all(|(i, &t)| t == i as u64 + 1) {
        return Ok(NodeMap::Dense);
    }
    let mut m = FxHashMap::default();
    m.reserve(raw.node_tags.len());
    for (i, &t) in raw.node_tags.iter().enumerate() {
        if m.insert(t, i as u32).is_some() {
            return Err(ErrorKind::invalid(format!("node tag {t} defined twice")));
        }
    }
    Ok(NodeMap::Sparse(m))
}

fn resolve(raw: &Raw, e: &RawElem, map: &NodeMap) -> Result<Vec<u32>, ErrorKind> {
    let n = gmsh_node_count(e.gtype as i64).unwrap_or(0);
    let tags = raw
        .conn
        .get(e.start..e.start + n)
        .ok_or_else(|| ErrorKind::invalid(format!("element {} has too few nodes", e.tag)))?;
    tags.iter()
        .map(|&t| {
            let idx = match map {
                NodeMap::Dense => (t >= 1 && t <= raw.points.len() as u64).then(|| (t - 1) as u32),
                NodeMap::Sparse(m) => m.get(&t).copied(),
            };
            idx.ok_or_else(|| ErrorKind::invalid(format!("element {} uses undefined node {t}", e.tag)))
        })
        .collect()
}

fn parse(data: &[u8]) -> Result<Raw, ErrorKind> {
    if data.iter().all(u8::is_ascii_whitespace) {
        return Err(ErrorKind::Empty);
    }
    let mut c = Cursor::new(data);
    let mut raw = Raw::default();
    let mut fmt: Option<Format> = None;
    loop {
        let line_no = {
            c.skip_ws();
            c.line()
        };
        let Some(line) = c.next_line()? else { break };
        let Some(name) = line.strip_prefix('$') else {
            return Err(ErrorKind::at(line_no, format!("expected a section like $Nodes, found '{}'", short(line))));
        };
        if name == "MeshFormat" {
            fmt = Some(mesh_format(&mut c)?);
            end_marker(&mut c, "MeshFormat")?;
            continue;
        }
        let Some(f) = fmt else {
            return Err(ErrorKind::at(line_no, "not a Gmsh MSH file (no $MeshFormat section first)"));
        };
        match (name, f.version, f.binary) {
            ("Nodes", Version::V2, b) => nodes_v2(&mut c, &mut raw, b)?,
            ("Nodes", Version::V41, b) => nodes_v41(&mut c, &mut raw, b)?,
            ("Elements", Version::V2, b) => elements_v2(&mut c, &mut raw, b)?,
            ("Elements", Version::V41, b) => elements_v41(&mut c, &mut raw, b)?,
            ("Entities", Version::V41, true) => entities_v41_binary(&mut c)?,
            _ => {
                skip_section(&mut c, name)?;
                continue;
            }
        }
        match name {
            "Nodes" => raw.seen_nodes = true,
            _ if name == "Elements" => raw.seen_elements = true,
            _ => {}
        }
        end_marker(&mut c, name)?;
    }
    if fmt.is_none() {
        return Err(ErrorKind::invalid("not a Gmsh MSH file (no $MeshFormat)"));
    }
    Ok(raw)
}

fn mesh_format(c: &mut Cursor) -> Result<Format, ErrorKind> {
    let line = c.line();
    let ver = c.expect_token("the MSH version")?;
    let file_type: i64 = c.parse("the file type (0 ASCII, 1 binary)")?;
    let data_size: i64 = c.parse("the data size")?;
    let version = match ver {
        "2" | "2.0" | "2.1" | "2.2" => Version::V2,
        "4.1" => Version::V41,
        v => return Err(ErrorKind::at(line, format!("unsupported MSH version {} (supported: 2.2, 4.1)", short(v)))),
    };
    let binary = match file_type {
        0 => false,
        1 => true,
        t => return Err(ErrorKind::at(line, format!("unknown MSH file type {t}"))),
    };
    if data_size != 8 {
        return Err(ErrorKind::at(line, format!("unsupported data size {data_size} (only 8 is supported)")));
    }
    if binary {
        c.rest_of_line()?;
        let one = c.bytes(4, "the binary endianness check")?;
        let le = i32::from_le_bytes([one[0], one[1], one[2], one[3]]);
        let be = i32::from_be_bytes([one[0], one[1], one[2], one[3]]);
        if be == 1 && le != 1 {
            return Err(ErrorKind::invalid("big-endian binary MSH is not supported (only little-endian)"));
        }
        if le != 1 {
            return Err(ErrorKind::invalid("binary MSH endianness check failed (expected the integer 1)"));
        }
    }
    Ok(Format { version, binary })
}

/// Expects `$End<name>` as the next line.
fn end_marker(c: &mut Cursor, name: &str) -> Result<(), ErrorKind> {
    c.skip_ws();
    let line_no = c.line();
    let want = format!("$End{name}");
    match c.next_line()? {
        Some(l) if l == want => Ok(()),
        Some(l) => Err(ErrorKind::at(line_no, format!("expected {want}, found '{}'", short(l)))),
        None => Err(ErrorKind::at(line_no, format!("unexpected end of file, expected {want}"))),
    }
}

/// Skips a section this reader does not use, up to and including its `$End` line.
fn skip_section(c: &mut Cursor, name: &str) -> Result<(), ErrorKind> {
    let line_no = c.line();
    let want = format!("$End{name}");
    let rest = c.remaining();
    let pos = rest
        .windows(want.len())
        .position(|w| w == want.as_bytes())
        .ok_or_else(|| ErrorKind::at(line_no, format!("section ${name} has no {want}")))?;
    c.advance_text(pos + want.len());
    c.rest_of_line()?;
    Ok(())
}

/// Rejects a count so large the remaining bytes cannot hold it (each item needs `min_bytes`),
/// before anything is allocated for it.
fn check_count(c: &Cursor, n: u64, min_bytes: usize, what: &str) -> Result<usize, ErrorKind> {
    let left = c.remaining().len() as u64;
    if n.saturating_mul(min_bytes as u64) > left {
        return Err(ErrorKind::truncated(format!("{n} {what} announced, but only {left} bytes are left")));
    }
    Ok(n as usize)
}

fn le_i32(b: &[u8]) -> i32 {
    i32::from_le_bytes([b[0], b[1], b[2], b[3]])
}
fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}
fn le_f64(b: &[u8]) -> f64 {
    f64::from_bits(le_u64(b))
}

fn read_i32(c: &mut Cursor, what: &str) -> Result<i32, ErrorKind> {
    c.bytes(4, what).map(le_i32)
}
fn read_u64(c: &mut Cursor, what: &str) -> Result<u64, ErrorKind> {
    c.bytes(8, what).map(le_u64)
}

/// The count on its own line that opens a version-2 section, with the cursor then at the start of
/// the next line (where binary data begins).
fn count_line(c: &mut Cursor, what: &str) -> Result<u64, ErrorKind> {
    let n: u64 = c.parse(what)?;
    let line = c.line();
    match c.rest_of_line()? {
        Some(r) if !r.trim().is_empty() => {
            Err(ErrorKind::at(line, format!("unexpected '{}' after {what}", short(r.trim()))))
        }
        _ => Ok(n),
    }
}

fn nodes_v2(c: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<(), ErrorKind> {
    let n = count_line(c, "the number of nodes")?;
    if binary {
        let n = check_count(c, n, 28, "nodes")?;
        let b = c.bytes(n * 28, "$Nodes data")?;
        raw.node_tags.reserve(n);
        raw.points.reserve(n);
        for r in b.chunks_exact(28) {
            let tag = le_i32(r);
            if tag < 1 {
                return Err(ErrorKind::invalid(format!("invalid node tag {tag}")));
            }
            raw.node_tags.push(tag as u64);
            raw.points.push(DVec3::new(le_f64(&r[4..]), le_f64(&r[12..]), le_f64(&r[20..])));
        }
    } else {
        let n = check_count(c, n, 8, "nodes")?;
        raw.node_tags.reserve(n);
        raw.points.reserve(n);
        for _ in 0..n {
            raw.node_tags.push(c.parse("a node tag")?);
            let x = c.finite("x coordinate")?;
            let y = c.finite("y coordinate")?;
            let z = c.finite("z coordinate")?;
            raw.points.push(DVec3::new(x, y, z));
        }
    }
    Ok(())
}

fn nodes_v41(c: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<(), ErrorKind> {
    if binary {
        let h = c.bytes(32, "$Nodes header")?;
        let blocks = le_u64(h);
        let blocks = check_count(c, blocks, 20, "node blocks")?;
        for _ in 0..blocks {
            let dim = read_i32(c, "node block dimension")?;
            let _tag = read_i32(c, "node block entity")?;
            let parametric = read_i32(c, "node block parametric flag")?;
            let n = read_u64(c, "node block size")?;
            let extra = param_count(dim, parametric)?;
            let rec = 8 * (3 + extra);
            let n = check_count(c, n, 8 + rec, "nodes")?;
            let tags = c.bytes(n * 8, "node tags")?;
            raw.node_tags.extend(tags.chunks_exact(8).map(le_u64));
            let xyz = c.bytes(n * rec, "node coordinates")?;
            raw.points.extend(xyz.chunks_exact(rec).map(|r| DVec3::new(le_f64(r), le_f64(&r[8..]), le_f64(&r[16..]))));
        }
    } else {
        let blocks: u64 = c.parse("the number of node blocks")?;
        let _total: u64 = c.parse("the number of nodes")?;
        let _min: u64 = c.parse("the minimum node tag")?;
        let _max: u64 = c.parse("the maximum node tag")?;
        let blocks = check_count(c, blocks, 8, "node blocks")?;
        for _ in 0..blocks {
            let dim: i32 = c.parse("a node block dimension")?;
            let _tag: i32 = c.parse("a node block entity tag")?;
            let parametric: i32 = c.parse("a node block parametric flag")?;
            let n: u64 = c.parse("a node block size")?;
            let extra = param_count(dim, parametric)?;
            let n = check_count(c, n, 8, "nodes")?;
            for _ in 0..n {
                raw.node_tags.push(c.parse("a node tag")?);
            }
            for _ in 0..n {
                let x = c.finite("x coordinate")?;
                let y = c.finite("y coordinate")?;
                let z = c.finite("z coordinate")?;
                for _ in 0..extra {
                    let _: f64 = c.parse("a parametric coordinate")?;
                }
                raw.points.push(DVec3::new(x, y, z));
            }
        }
    }
    Ok(())
}

/// Number of parametric coordinates stored after x y z in a 4.1 node block.
fn param_count(dim: i32, parametric: i32) -> Result<usize, ErrorKind> {
    match (parametric, dim) {
        (0, _) => Ok(0),
        (1, 0..=3) => Ok(dim as usize),
        _ => Err(ErrorKind::invalid(format!("invalid node block (dimension {dim}, parametric {parametric})"))),
    }
}

/// Parses one ASCII element line `tag [header...] nodes...` into the kept elements.
fn elem_line(c: &mut Cursor, raw: &mut Raw, block_type: Option<i64>) -> Result<(), ErrorKind> {
    c.skip_ws();
    let line_no = c.line();
    let line =
        c.rest_of_line()?.ok_or_else(|| ErrorKind::at(line_no, "unexpected end of file, expected an element"))?;
    let bad = |t: &str| ErrorKind::at(line_no, format!("expected an integer, found '{}'", short(t)));
    let mut it = line.split_whitespace();
    let mut int = |what: &str| -> Result<i64, ErrorKind> {
        let t = it.next().ok_or_else(|| ErrorKind::at(line_no, format!("element line ends before {what}")))?;
        t.parse::<i64>().map_err(|_| bad(t))
    };
    let tag = int("the element tag")?;
    let gtype = match block_type {
        Some(t) => t,
        None => {
            let t = int("the element type")?;
            let ntags = int("the number of tags")?;
            if !(0..=1000).contains(&ntags) {
                return Err(ErrorKind::at(line_no, format!("invalid number of tags {ntags}")));
            }
            for _ in 0..ntags {
                int("a tag")?;
            }
            t
        }
    };
    if !kept(gtype) {
        return Ok(());
    }
    let n = gmsh_node_count(gtype).unwrap_or(0);
    let mut nodes = [0u64; 8];
    for slot in nodes.iter_mut().take(n) {
        let v = int("a node")?;
        if v < 1 {
            return Err(ErrorKind::at(line_no, format!("invalid node tag {v}")));
        }
        *slot = v as u64;
    }
    if let Some(extra) = it.next() {
        return Err(ErrorKind::at(
            line_no,
            format!("element {tag} of type {gtype} has more than {n} nodes ('{}')", short(extra)),
        ));
    }
    if tag < 0 {
        return Err(ErrorKind::at(line_no, format!("invalid element tag {tag}")));
    }
    raw.push_elem(tag as u64, gtype, nodes.into_iter().take(n));
    Ok(())
}

fn elements_v2(c: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<(), ErrorKind> {
    let n = count_line(c, "the number of elements")?;
    if !binary {
        let n = check_count(c, n, 8, "elements")?;
        for _ in 0..n {
            elem_line(c, raw, None)?;
        }
        return Ok(());
    }
    let total = check_count(c, n, 12, "elements")?;
    let mut done = 0usize;
    while done < total {
        let h = c.bytes(12, "element block header")?;
        let gtype = le_i32(h) as i64;
        let count = le_i32(&h[4..]);
        let ntags = le_i32(&h[8..]);
        let nn =
            gmsh_node_count(gtype).ok_or_else(|| ErrorKind::invalid(format!("unknown gmsh element type {gtype}")))?;
        if count < 1 || ntags < 0 || count as usize > total - done {
            return Err(ErrorKind::invalid(format!("invalid binary element block ({count} elements, {ntags} tags)")));
        }
        let rec = 4 * (1 + ntags as usize + nn);
        let count = check_count(c, count as u64, rec, "elements")?;
        let b = c.bytes(count * rec, "element data")?;
        if kept(gtype) {
            for r in b.chunks_exact(rec) {
                let tag = le_i32(r);
                let nodes: Vec<i32> = r[4 * (1 + ntags as usize)..].chunks_exact(4).map(le_i32).collect();
                if tag < 0 || nodes.iter().any(|&v| v < 1) {
                    return Err(ErrorKind::invalid(format!("invalid element {tag}")));
                }
                raw.push_elem(tag as u64, gtype, nodes.into_iter().map(|v| v as u64));
            }
        }
        done += count;
    }
    Ok(())
}

fn elements_v41(c: &mut Cursor, raw: &mut Raw, binary: bool) -> Result<(), ErrorKind> {
    if binary {
        let h = c.bytes(32, "$Elements header")?;
        let blocks = check_count(c, le_u64(h), 20, "element blocks")?;
        for _ in 0..blocks {
            let _dim = read_i32(c, "element block dimension")?;
            let _tag = read_i32(c, "element block entity")?;
            let gtype = read_i32(c, "element block type")? as i64;
            let n = read_u64(c, "element block size")?;
            let nn = gmsh_node_count(gtype)
                .ok_or_else(|| ErrorKind::invalid(format!("unknown gmsh element type {gtype}")))?;
            let rec = 8 * (1 + nn);
            let n = check_count(c, n, rec, "elements")?;
            let b = c.bytes(n * rec, "element data")?;
            if kept(gtype) {
                for r in b.chunks_exact(rec) {
                    raw.push_elem(le_u64(r), gtype, r[8..].chunks_exact(8).map(le_u64));
                }
            }
        }
    } else {
        let blocks: u64 = c.parse("the number of element blocks")?;
        let _total: u64 = c.parse("the number of elements")?;
        let _min: u64 = c.parse("the minimum element tag")?;
        let _max: u64 = c.parse("the maximum element tag")?;
        let blocks = check_count(c, blocks, 8, "element blocks")?;
        for _ in 0..blocks {
            let _dim: i32 = c.parse("an element block dimension")?;
            let _tag: i32 = c.parse("an element block entity tag")?;
            // ASCII elements are one per line, so even unknown types can be skipped.
            let gtype: i64 = c.parse("an element type")?;
            let n: u64 = c.parse("an element block size")?;
            let n = check_count(c, n, 2, "elements")?;
            c.rest_of_line()?;
            for _ in 0..n {
                elem_line(c, raw, Some(gtype))?;
            }
        }
    }
    Ok(())
}

/// Skips a binary 4.1 `$Entities` section by parsing it (a search for its end marker could be
/// fooled by the binary data).
fn entities_v41_binary(c: &mut Cursor) -> Result<(), ErrorKind> {
    let h = c.bytes(32, "$Entities header")?;
    let counts = [le_u64(h), le_u64(&h[8..]), le_u64(&h[16..]), le_u64(&h[24..])];
    for (dim, &n) in counts.iter().enumerate() {
        let n = check_count(c, n, 20, "entities")?;
        for _ in 0..n {
            let coords = if dim == 0 { 3 } else { 6 };
            c.bytes(4 + 8 * coords, "entity")?;
            let nphys = read_u64(c, "entity physical tag count")?;
            let nphys = check_count(c, nphys, 4, "physical tags")?;
            c.bytes(4 * nphys, "entity physical tags")?;
            if dim > 0 {
                let nb = read_u64(c, "entity boundary count")?;
                let nb = check_count(c, nb, 4, "bounding entities")?;
                c.bytes(4 * nb, "entity boundary")?;
            }
        }
    }
    Ok(())
}

/// Writes a volume mesh as MSH 4.1 ASCII: physical volume "volume" (tag 1) holding the cells and
/// physical surface "boundary" (tag 2) holding the boundary faces (faces of exactly one cell,
/// outward). Element tags follow the input order: boundary faces 1..=nb, then cells.
pub fn write_msh_volume<W: Write + ?Sized>(w: &mut W, mesh: &VolumeMesh) -> Result<(), ErrorKind> {
    crate::writers::check_volume(mesh, &[])?;
    let boundary = crate::faces::boundary_faces(&mesh.cells);
    write_msh41(w, &mesh.points, &boundary, &mesh.cells)
}

/// Writes a surface as MSH 4.1 ASCII: one surface entity, physical surface "boundary" (tag 2).
pub fn write_msh_surface<W: Write + ?Sized>(w: &mut W, mesh: &SurfaceMesh) -> Result<(), ErrorKind> {
    crate::writers::check_surface(mesh)?;
    write_msh41(w, &mesh.points, &mesh.faces, &[])
}

/// Min and max corner of the points that `nodes` lists (or zeros when there are none).
fn bbox<'a>(points: &[DVec3], nodes: impl Iterator<Item = &'a u32>) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &v in nodes {
        if let Some(p) = points.get(v as usize) {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    if lo.x > hi.x {
        (DVec3::ZERO, DVec3::ZERO)
    } else {
        (lo, hi)
    }
}

fn write_msh41<W: Write + ?Sized>(
    w: &mut W,
    points: &[DVec3],
    faces: &[Face],
    cells: &[Cell],
) -> Result<(), ErrorKind> {
    let io = |e: std::io::Error| ErrorKind::write(&e);
    let has_vol = !cells.is_empty();
    let np = points.len();
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat").map_err(io)?;
    writeln!(w, "$PhysicalNames").map_err(io)?;
    if has_vol {
        writeln!(w, "2\n2 2 \"boundary\"\n3 1 \"volume\"").map_err(io)?;
    } else {
        writeln!(w, "1\n2 2 \"boundary\"").map_err(io)?;
    }
    writeln!(w, "$EndPhysicalNames").map_err(io)?;
    // Entities: surface 1 (physical 2, no bounding curves), volume 1 (physical 1, bounded by
    // surface 1).
    let (slo, shi) = bbox(points, faces.iter().flat_map(|f| f.nodes()));
    writeln!(w, "$Entities\n0 0 1 {}", u8::from(has_vol)).map_err(io)?;
    writeln!(w, "1 {:?} {:?} {:?} {:?} {:?} {:?} 1 2 0", slo.x, slo.y, slo.z, shi.x, shi.y, shi.z).map_err(io)?;
    if has_vol {
        let (lo, hi) = bbox(points, cells.iter().flat_map(|c| c.nodes()));
        writeln!(w, "1 {:?} {:?} {:?} {:?} {:?} {:?} 1 1 1 1", lo.x, lo.y, lo.z, hi.x, hi.y, hi.z).map_err(io)?;
    }
    writeln!(w, "$EndEntities").map_err(io)?;

    // Nodes: one block on the highest-dimensional entity.
    writeln!(w, "$Nodes").map_err(io)?;
    if np == 0 {
        writeln!(w, "0 0 0 0").map_err(io)?;
    } else {
        writeln!(w, "1 {np} 1 {np}").map_err(io)?;
        writeln!(w, "{} 1 0 {np}", if has_vol { 3 } else { 2 }).map_err(io)?;
        for i in 1..=np {
            writeln!(w, "{i}").map_err(io)?;
        }
        for p in points {
            writeln!(w, "{:?} {:?} {:?}", p.x, p.y, p.z).map_err(io)?;
        }
    }
    writeln!(w, "$EndNodes").map_err(io)?;

    // Elements: one block per (entity, type), tags in input order across blocks.
    let nb = faces.len();
    let total = nb + cells.len();
    let mut blocks: Vec<(u8, u8, Vec<usize>)> = Vec::new(); // (dim, gmsh type, tags)
    for (gtype, want) in [(2u8, 3usize), (3, 4)] {
        let tags: Vec<usize> = (0..nb).filter(|&i| faces[i].nodes().len() == want).map(|i| i + 1).collect();
        if !tags.is_empty() {
            blocks.push((2, gtype, tags));
        }
    }
    for (gtype, kind) in [(4u8, 10u8), (5, 12), (7, 14)] {
        let tags: Vec<usize> =
            (0..cells.len()).filter(|&i| crate::assemble::vtk_type(&cells[i]) == kind).map(|i| nb + i + 1).collect();
        if !tags.is_empty() {
            blocks.push((3, gtype, tags));
        }
    }
    writeln!(w, "$Elements").map_err(io)?;
    if total == 0 {
        writeln!(w, "0 0 0 0").map_err(io)?;
    } else {
        writeln!(w, "{} {total} 1 {total}", blocks.len()).map_err(io)?;
    }
    for (dim, gtype, tags) in &blocks {
        writeln!(w, "{dim} 1 {gtype} {}", tags.len()).map_err(io)?;
        for &t in tags {
            let nodes = if t <= nb { faces[t - 1].nodes() } else { cells[t - nb - 1].nodes() };
            write!(w, "{t}").map_err(io)?;
            for v in nodes {
                write!(w, " {}", v + 1).map_err(io)?;
            }
            writeln!(w).map_err(io)?;
        }
    }
    writeln!(w, "$EndElements").map_err(io)?;
    Ok(())
}
