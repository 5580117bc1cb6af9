//! The input surface as the start of the tet mesh: its nodes (fixed), its faces as constraints,
//! and the record the validator checks the mesh against.
//!
//! Which diagonal: the paper (3.2) splits each quad on the diagonal that maximises the minimum
//! angle. That is what happens to a *planar* quad. A warped quad's two splits enclose different
//! volumes, and the volume the surface encloses is defined (here, in the surface checks and in the
//! independent checker) with the `0-2` split; so a warped quad keeps the `0-2` diagonal for good,
//! and only planar quads may have their diagonal chosen or flipped (see `docs/tetmesh.md`).

use crate::split::best_diagonal;
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::{BoundaryRecord, ConstrainedFace, ConstraintKind};
use hmorph_topo::surface::{Face, SurfaceMesh};
use hmorph_topo::{Mesh, NodeTag};

/// A mesh with the surface's nodes (ids = surface indices, all fixed), one boundary constraint
/// per face, and the boundary recorded with `enclosed_volume`; no tets yet.
pub fn mesh_of_surface(surface: &SurfaceMesh, enclosed_volume: f64) -> Mesh {
    let mut mesh = Mesh::new();
    for &p in &surface.points {
        mesh.add_node(p, NodeTag::Boundary);
    }
    for &face in &surface.faces {
        let diagonal = match face {
            Face::Quad(q) => {
                let p = q.map(|n| surface.points[n as usize]);
                if is_planar(p) {
                    best_diagonal(p)
                } else {
                    hmorph_topo::geom::Diagonal::D02
                }
            }
            Face::Tri(_) => hmorph_topo::geom::Diagonal::D02,
        };
        mesh.add_constraint(ConstrainedFace {
            face,
            diagonal,
            kind: ConstraintKind::Boundary,
        });
    }
    mesh.set_boundary(BoundaryRecord {
        faces: surface.faces.clone(),
        nodes: surface
            .points
            .iter()
            .enumerate()
            .map(|(i, &p)| (i as u32, p))
            .collect(),
        enclosed_volume,
    });
    mesh
}

/// Whether the quad's four nodes are exactly coplanar (so both of its splits are the same shape
/// and its diagonal may be chosen or flipped without changing the enclosed volume).
pub fn is_planar(q: [hmorph_topo::DVec3; 4]) -> bool {
    orient3d(q[0], q[1], q[2], q[3]) == 0.0
}
