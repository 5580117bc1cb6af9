//! The input surface as the start of the tet mesh: its nodes (fixed), its faces as constraints
//! (each quad on its best diagonal), and the record the validator checks the mesh against.

use crate::split::best_diagonal;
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
            Face::Quad(q) => best_diagonal(q.map(|n| surface.points[n as usize])),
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
