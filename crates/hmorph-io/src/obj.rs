//! Wavefront OBJ: `v` and `f` lines (triangles and quads), parsed by `tobj` with polygons kept.
//!
//! `tobj` reports errors without line numbers, so a light pre-scan of the `v`/`f`/`vt`/`vn` lines
//! runs first and names the offending line for every problem it can see (too few numbers, a
//! non-number, a non-finite coordinate, an index of 0 or out of range, a face of more than 4
//! vertices). `tobj` then does the parsing. Positions are taken per `v` index (tobj's
//! multi-index mode), so a vertex used with several `vt`/`vn` stays one point.
//!
//! Point order: tobj numbers each object's (`o`/`g`) points in order of first use by its faces and
//! leaves out unused `v`s; objects are concatenated, so a vertex shared by two objects appears
//! once per object (the surface checks merge coincident points).

use crate::error::ErrorKind;
use crate::text::short;
use hmorph_topo::{DVec3, Face, SurfaceMesh};
use std::io::Write;

/// Reads an OBJ surface from its bytes.
pub fn read_obj(data: &[u8]) -> Result<SurfaceMesh, ErrorKind> {
    if data.iter().all(u8::is_ascii_whitespace) {
        return Err(ErrorKind::Empty);
    }
    prescan(data)?;
    let opts = tobj::LoadOptions { single_index: false, triangulate: false, ignore_points: true, ignore_lines: true };
    let mut reader = data;
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| ErrorKind::invalid(format!("cannot parse OBJ: {e}")))?;
    let mut points = Vec::new();
    let mut faces = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let base = points.len() as u32;
        points.extend(mesh.positions.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])));
        let mut start = 0usize;
        let arity = |i: usize| mesh.face_arities.get(i).map_or(3, |&a| a as usize);
        let nfaces = if mesh.face_arities.is_empty() { mesh.indices.len() / 3 } else { mesh.face_arities.len() };
        for i in 0..nfaces {
            let k = arity(i);
            let idx = mesh
                .indices
                .get(start..start + k)
                .ok_or_else(|| ErrorKind::invalid("tobj returned fewer indices than faces"))?;
            start += k;
            let nodes: Vec<u32> = idx.iter().map(|&v| v + base).collect();
            let face = crate::assemble::face_from(&nodes)
                .ok_or_else(|| ErrorKind::invalid(format!("face with {k} vertices (only 3 or 4 are supported)")))?;
            faces.push(face);
        }
    }
    if faces.is_empty() {
        return Err(ErrorKind::invalid("no faces (no 'f' lines)"));
    }
    crate::assemble::surface(points, faces)
}

/// Line-numbered checks of the lines that matter, before `tobj` parses them.
fn prescan(data: &[u8]) -> Result<(), ErrorKind> {
    let mut nv: i64 = 0;
    let mut nvt: i64 = 0;
    let mut nvn: i64 = 0;
    let mut nface = 0usize;
    let mut any_face = false;
    // (line, largest positive index) of each face, checked once all `v` lines are counted, since
    // tobj resolves positive indices at the end of each object.
    let mut max_refs: Vec<(usize, i64)> = Vec::new();
    for (i, raw) in data.split(|&b| b == b'\n').enumerate() {
        let line_no = i + 1;
        let line = std::str::from_utf8(raw).map_err(|_| ErrorKind::at(line_no, "not text (invalid UTF-8)"))?;
        let mut words = line.split_whitespace();
        let Some(kw) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        match kw {
            "v" => {
                if !matches!(rest.len(), 3 | 4 | 6) {
                    return Err(ErrorKind::at(
                        line_no,
                        format!("vertex has {} numbers (expected x y z, optionally w or r g b)", rest.len()),
                    ));
                }
                let mut xyz = [0.0f64; 4];
                for (k, t) in rest.iter().enumerate() {
                    let v: f64 = t.parse().map_err(|_| {
                        ErrorKind::at(line_no, format!("vertex coordinate '{}' is not a number", short(t)))
                    })?;
                    if k < 4 {
                        xyz[k] = v;
                    }
                }
                let w = if rest.len() == 4 { xyz[3] } else { 1.0 };
                if w == 0.0 {
                    return Err(ErrorKind::at(line_no, "vertex has weight w = 0"));
                }
                if xyz[..3].iter().any(|c| !(c / w).is_finite()) {
                    return Err(ErrorKind::at(line_no, "vertex has a non-finite coordinate"));
                }
                nv += 1;
            }
            "vt" | "vn" => {
                let need = if kw == "vt" { 2 } else { 3 };
                if rest.len() < need || rest.iter().take(need).any(|t| t.parse::<f64>().is_err()) {
                    return Err(ErrorKind::at(line_no, format!("'{kw}' needs {need} numbers")));
                }
                if kw == "vt" {
                    nvt += 1;
                } else {
                    nvn += 1;
                }
            }
            "f" => {
                nface += 1;
                any_face = true;
                if rest.len() < 3 {
                    return Err(ErrorKind::at(
                        line_no,
                        format!("face has {} vertices (at least 3 needed)", rest.len()),
                    ));
                }
                if rest.len() > 4 {
                    return Err(ErrorKind::at(
                        line_no,
                        format!("face {nface} has {} vertices (only triangles and quads are supported)", rest.len()),
                    ));
                }
                let mut max_pos = 0i64;
                for t in &rest {
                    let mut parts = t.split('/');
                    let counts = [nv, nvt, nvn];
                    let names = ["vertex", "texture coordinate", "normal"];
                    for (k, part) in parts.by_ref().take(3).enumerate() {
                        if part.is_empty() && k > 0 {
                            continue;
                        }
                        let idx: i64 = part.parse().map_err(|_| {
                            ErrorKind::at(line_no, format!("face index '{}' is not an integer", short(t)))
                        })?;
                        if idx == 0 {
                            return Err(ErrorKind::at(line_no, "face index 0 (OBJ indices start at 1)"));
                        }
                        if idx < 0 && counts[k] + idx < 0 {
                            return Err(ErrorKind::at(
                                line_no,
                                format!(
                                    "relative {} index {idx} reaches before the first of {} defined so far",
                                    names[k], counts[k]
                                ),
                            ));
                        }
                        if k == 0 && idx > max_pos {
                            max_pos = idx;
                        }
                        if k > 0 && idx > counts[k] {
                            return Err(ErrorKind::at(
                                line_no,
                                format!("{} index {idx} out of range ({} defined)", names[k], counts[k]),
                            ));
                        }
                    }
                    if parts.next().is_some() {
                        return Err(ErrorKind::at(line_no, format!("malformed face vertex '{}'", short(t))));
                    }
                }
                max_refs.push((line_no, max_pos));
            }
            "l" | "p" => {
                // Lines and points are not part of a surface; tobj is told to drop them, but their
                // indices must still parse for tobj to accept the file.
                for t in &rest {
                    let first = t.split('/').next().unwrap_or_default();
                    if first.parse::<i64>().map_or(true, |v| v == 0) {
                        return Err(ErrorKind::at(line_no, format!("malformed index '{}'", short(t))));
                    }
                }
            }
            _ => {}
        }
    }
    if !any_face {
        return Err(ErrorKind::invalid("no faces (no 'f' lines)"));
    }
    if let Some(&(line, idx)) = max_refs.iter().find(|&&(_, m)| m > nv) {
        return Err(ErrorKind::at(line, format!("vertex index {idx} out of range (the file has {nv} vertices)")));
    }
    Ok(())
}

/// Writes a surface as OBJ: `v x y z` lines in point order (shortest round-trip decimal text, so
/// reading gives back the same bits), then 1-based `f` lines.
pub fn write_obj<W: Write + ?Sized>(w: &mut W, mesh: &SurfaceMesh) -> Result<(), ErrorKind> {
    crate::writers::check_surface(mesh)?;
    let io = |e: std::io::Error| ErrorKind::write(&e);
    writeln!(w, "# hmorph surface: {} vertices, {} faces", mesh.points.len(), mesh.faces.len()).map_err(io)?;
    for p in &mesh.points {
        writeln!(w, "v {:?} {:?} {:?}", p.x, p.y, p.z).map_err(io)?;
    }
    for f in &mesh.faces {
        match f {
            Face::Tri([a, b, c]) => writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1),
            Face::Quad([a, b, c, d]) => writeln!(w, "f {} {} {} {}", a + 1, b + 1, c + 1, d + 1),
        }
        .map_err(io)?;
    }
    Ok(())
}
