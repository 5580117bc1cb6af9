//! Tet deletion and hex formation (3.10): the tets inside the proto-hex's six faces, found by a
//! flood fill from the base that stops at those faces, give way to the hex.

use crate::error::FailReason;
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::{tri_key, NodeId, TetId, HEX_CORNERS, HEX_FACES};
use hmorph_topo::quality::hex_scaled_jacobian;
use hmorph_topo::{DVec3, Mesh};

/// The twelve triangles of the hex's faces, oriented out of the hex, on the given diagonal of
/// each face (`HEX_FACES` order).
pub fn face_triangles(v: [NodeId; 8], diagonals: [hmorph_topo::geom::Diagonal; 6]) -> [[NodeId; 3]; 12] {
    let mut out = [[0; 3]; 12];
    for (i, f) in HEX_FACES.iter().enumerate() {
        let q = f.map(|j| v[j]);
        let [a, b] = diagonals[i].triangles(q);
        out[2 * i] = a;
        out[2 * i + 1] = b;
    }
    out
}

/// The tets inside the triangles `tris` (oriented out of the region: a hex's twelve, or the six
/// around a seam's region), from the tet on the inner side of `tris[seed]`. Fails if the fill
/// reaches a face with no tet beyond that is not one of them (an open region), exceeds `max`
/// tets, or does not meet every triangle from inside.
pub fn flood(mesh: &Mesh, tris: &[[NodeId; 3]], seed: usize, max: usize) -> Result<Vec<TetId>, FailReason> {
    let keys: Vec<[NodeId; 3]> = tris.iter().map(|&t| tri_key(t)).collect();
    let inner = |t: [NodeId; 3]| [t[0], t[2], t[1]];
    let start =
        mesh.tet_in_front_of(inner(*tris.get(seed).ok_or(FailReason::Enclosure)?)).ok_or(FailReason::Enclosure)?;
    let s = start.tet().ok_or(FailReason::Enclosure)?;
    let mut region: Vec<TetId> = vec![s];
    let mut met = vec![false; tris.len()];
    let mut i = 0;
    while i < region.len() {
        let t = region[i];
        i += 1;
        for f in 0..4u8 {
            let tri = mesh.tet_face(t, f);
            if let Some(j) = keys.iter().position(|&k| k == tri_key(tri)) {
                // The region's outward face must be the hex's outward face.
                if !hmorph_topo::mesh::same_cycle3(tri, tris[j]) {
                    return Err(FailReason::Enclosure);
                }
                met[j] = true;
                continue;
            }
            let Some(u) = mesh.tet(t).adj[f as usize].tet() else {
                return Err(FailReason::Enclosure);
            };
            if !region.contains(&u) {
                if region.len() >= max {
                    return Err(FailReason::Enclosure);
                }
                region.push(u);
            }
        }
    }
    if met.iter().all(|&m| m) {
        Ok(region)
    } else {
        Err(FailReason::Enclosure)
    }
}

/// Whether every corner tet of the hex on `v` is positive (the validator's test, exact).
pub fn corners_positive(mesh: &Mesh, v: [NodeId; 8]) -> bool {
    let p: [DVec3; 8] = v.map(|n| mesh.pos(n));
    HEX_CORNERS.iter().all(|c| orient3d(p[c[0]], p[c[1]], p[c[2]], p[c[3]]) > 0.0)
}

/// The hex's Verdict scaled Jacobian.
pub fn quality(mesh: &Mesh, v: [NodeId; 8]) -> f64 {
    hex_scaled_jacobian(&v.map(|n| mesh.pos(n)))
}

/// Deletes `region` (the tets inside the hex) and the interior nodes only they used, then adds the
/// hex at `level`. Fails, leaving the caller to roll back, if a node inside is used by an element
/// outside or may not move (an input or pinned node).
pub fn replace(mesh: &mut Mesh, region: &[TetId], v: [NodeId; 8], level: u32) -> Result<u32, FailReason> {
    let mut inside: Vec<NodeId> = region.iter().flat_map(|&t| mesh.tet(t).v).filter(|n| !v.contains(n)).collect();
    inside.sort_unstable();
    inside.dedup();
    for &n in &inside {
        if !mesh.node(n).tag.is_movable() {
            return Err(FailReason::Enclosure);
        }
        let all_inside = mesh.star(n).iter().all(|e| e.as_tet().is_some_and(|t| region.contains(&t)));
        if !all_inside {
            return Err(FailReason::Enclosure);
        }
    }
    for &t in region {
        mesh.remove_tet(t).map_err(|_| FailReason::Store)?;
    }
    for &n in &inside {
        mesh.remove_node(n).map_err(|_| FailReason::Store)?;
    }
    mesh.add_hex(v, level).map_err(|_| FailReason::Store)
}
