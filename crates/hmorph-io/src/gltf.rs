//! glTF 2.0 (`.gltf` JSON, `.glb` binary) through the `gltf` crate.
//!
//! Every primitive of every mesh reached from the scene (the default scene, else the first; with
//! no scene, the root nodes; with no node at all, the meshes themselves) is read: it must be in
//! mode Triangles; its positions are transformed by its node's world transform (f32 in the file,
//! f64 here) and its triangles (indexed or implicit) appended. Duplicate vertices are not merged
//! here (the surface checks do that). A node whose world transform mirrors (negative determinant)
//! has its triangles reversed, as the glTF specification defines the winding by that sign.
//! Buffers come from the GLB binary chunk, `data:` URIs, or (reading from a file only) files next
//! to it; nothing is fetched from a network.

use crate::error::ErrorKind;
use ::gltf::mesh::Mode;
use glam::{DMat4, DVec3};
use hmorph_topo::{Face, SurfaceMesh};
use std::path::Path;

/// Reads a glTF or GLB surface from bytes; external buffer files are resolved against `base`
/// when given, and are an error otherwise.
pub fn read_gltf(data: &[u8], base: Option<&Path>) -> Result<SurfaceMesh, ErrorKind> {
    if data.is_empty() {
        return Err(ErrorKind::Empty);
    }
    check_glb_header(data)?;
    let g = ::gltf::Gltf::from_slice(data).map_err(|e| ErrorKind::invalid(format!("invalid glTF: {e}")))?;
    let doc = g.document;
    let buffers = ::gltf::import_buffers(&doc, base, g.blob)
        .map_err(|e| ErrorKind::invalid(format!("cannot load glTF buffers: {e}")))?;
    let mut points: Vec<DVec3> = Vec::new();
    let mut faces: Vec<Face> = Vec::new();
    let mut add = |mesh: ::gltf::Mesh, m: DMat4| -> Result<(), ErrorKind> {
        let flip = m.determinant() < 0.0;
        for prim in mesh.primitives() {
            let what = format!("mesh {} primitive {}", mesh.index(), prim.index());
            if prim.mode() != Mode::Triangles {
                return Err(ErrorKind::invalid(format!(
                    "{what} has mode {:?} (only Triangles is supported)",
                    prim.mode()
                )));
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let pos: Vec<[f32; 3]> = reader
                .read_positions()
                .ok_or_else(|| ErrorKind::invalid(format!("{what} has no readable POSITION")))?
                .collect();
            let base = points.len();
            points.extend(pos.iter().map(|p| m.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))));
            let idx: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..pos.len() as u32).collect(),
            };
            if idx.len() % 3 != 0 {
                return Err(ErrorKind::invalid(format!("{what} has {} indices, not a multiple of 3", idx.len())));
            }
            for t in idx.chunks_exact(3) {
                if let Some(&bad) = t.iter().find(|&&v| v as usize >= pos.len()) {
                    return Err(ErrorKind::invalid(format!(
                        "{what} uses vertex {bad}, but it has {} vertices",
                        pos.len()
                    )));
                }
                let f = [t[0], t[1], t[2]].map(|v| v + base as u32);
                faces.push(if flip { Face::Tri([f[0], f[2], f[1]]) } else { Face::Tri(f) });
            }
        }
        Ok(())
    };
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let mut stack: Vec<(::gltf::Node, DMat4)> = match &scene {
        Some(s) => s.nodes().map(|n| (n, DMat4::IDENTITY)).collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    if let Some(slot) = child.get_mut(c.index()) {
                        *slot = true;
                    }
                }
            }
            doc.nodes()
                .filter(|n| !child.get(n.index()).copied().unwrap_or(false))
                .map(|n| (n, DMat4::IDENTITY))
                .collect()
        }
    };
    if scene.is_none() && doc.nodes().len() == 0 {
        for mesh in doc.meshes() {
            add(mesh, DMat4::IDENTITY)?;
        }
    }
    stack.reverse();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(ErrorKind::invalid("glTF node hierarchy too deep or cyclic"));
        }
        let local = node.transform().matrix();
        let m = parent * DMat4::from_cols_array_2d(&local.map(|c| c.map(f64::from)));
        if let Some(mesh) = node.mesh() {
            add(mesh, m)?;
        }
        let children: Vec<_> = node.children().collect();
        for c in children.into_iter().rev() {
            stack.push((c, m));
        }
    }
    crate::assemble::surface(points, faces)
}

/// The `gltf` crate subtracts 12 from a GLB's declared length without checking it; reject such
/// a header here so that no input can make it overflow.
fn check_glb_header(data: &[u8]) -> Result<(), ErrorKind> {
    if !data.starts_with(b"glTF") {
        return Ok(());
    }
    let len = data
        .get(8..12)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or_else(|| ErrorKind::truncated("GLB header shorter than 12 bytes"))?;
    if len < 12 {
        return Err(ErrorKind::invalid(format!("GLB declares a length of {len} bytes")));
    }
    Ok(())
}
