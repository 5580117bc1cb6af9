//! The input surface as the start of the tet mesh: its nodes (fixed), its faces as constraints,
//! and the record the validator checks the mesh against.
//!
//! Which diagonal: the paper (3.2) splits each quad on the diagonal that maximises the minimum
//! angle. That is what happens to a *planar* quad. A warped quad's two splits enclose different
//! volumes, and the volume the surface encloses is defined (here, in the surface checks and in the
//! independent checker) with the `0-2` split; so a warped quad keeps the `0-2` diagonal for good,
//! and only planar quads may have their diagonal chosen or flipped (see `docs/tetmesh.md`).

use crate::split::best_diagonal;
use hmorph_topo::mesh::{BoundaryRecord, ConstrainedFace, ConstraintKind};
use hmorph_topo::surface::{Face, SurfaceMesh};
use hmorph_topo::{DVec3, Mesh, NodeTag};

/// Twice the vector area of a surface face whose nodes are at `pos`: the sum over its edges of
/// the cross products about its centroid, right-hand with respect to the node order (outward on
/// a prepared surface). One formula for triangles and (warped) quads.
pub(crate) fn face_area_normal(f: &Face, pos: impl Fn(u32) -> DVec3) -> DVec3 {
    let n = f.nodes();
    let c = n.iter().map(|&i| pos(i)).sum::<DVec3>() / n.len() as f64;
    let mut normal = DVec3::ZERO;
    for i in 0..n.len() {
        normal += (pos(n[i]) - c).cross(pos(n[(i + 1) % n.len()]) - c);
    }
    normal
}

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
        mesh.add_constraint(ConstrainedFace { face, diagonal, kind: ConstraintKind::Boundary });
    }
    mesh.set_boundary(BoundaryRecord {
        faces: surface.faces.clone(),
        nodes: surface.points.iter().enumerate().map(|(i, &p)| (i as u32, p)).collect(),
        enclosed_volume,
    });
    mesh
}

pub use hmorph_topo::geom::PLANAR_WARP;

/// Whether the quad is planar for the purpose of choosing its diagonal: exactly coplanar, or so
/// nearly that either split encloses the same volume to within `PLANAR_WARP` of its size cubed
/// (a difference far below what any volume check can see). The two splits of such a quad are
/// the same shape, so its diagonal may be chosen or flipped; forcing one would leave a sliver
/// tet of next to no volume between the two. (`hmorph_topo::geom::quad_diagonal_is_free`.)
pub fn is_planar(q: [hmorph_topo::DVec3; 4]) -> bool {
    hmorph_topo::geom::quad_diagonal_is_free(q)
}
