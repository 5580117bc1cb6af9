//! Builders of simple meshes: boxes, their Kuhn (Freudenthal) tets, grids. Used by the Delaunay
//! insertion's enclosing box, and by tests and benches across the workspace.

use super::{BoundaryRecord, Mesh, NodeId, NodeTag};
use crate::geom::{orient3d, Diagonal};
use crate::surface::Face;
use glam::DVec3;

/// The outward quads of the axis-aligned box with corner nodes `c[i]`, `i = x + 2y + 4z`.
pub fn box_quads(c: [NodeId; 8]) -> [[NodeId; 4]; 6] {
    [
        [c[0], c[2], c[3], c[1]], // z = 0
        [c[4], c[5], c[7], c[6]], // z = 1
        [c[0], c[1], c[5], c[4]], // y = 0
        [c[2], c[6], c[7], c[3]], // y = 1
        [c[0], c[4], c[6], c[2]], // x = 0
        [c[1], c[3], c[7], c[5]], // x = 1
    ]
}

/// The six Freudenthal (Kuhn) tets of the box with corners `c[i]`, `i = x + 2y + 4z`: every tet
/// has the main diagonal `c[0]-c[7]`; each is put in positive order.
pub fn kuhn_tets(mesh: &Mesh, c: [NodeId; 8]) -> [[NodeId; 4]; 6] {
    let axes = [1usize, 2, 4];
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    perms.map(|p| {
        let a = axes[p[0]];
        let b = a + axes[p[1]];
        let mut t = [c[0], c[a], c[b], c[7]];
        let q = t.map(|n| mesh.pos(n));
        if orient3d(q[0], q[1], q[2], q[3]) < 0.0 {
            t.swap(1, 2);
        }
        t
    })
}

/// Adds the 8 corners of the box `[lo, hi]` as nodes, in the order `i = x + 2y + 4z`.
pub fn add_box_nodes(mesh: &mut Mesh, lo: DVec3, hi: DVec3, tag: NodeTag) -> [NodeId; 8] {
    std::array::from_fn(|i| {
        let p = DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        mesh.add_node(p, tag)
    })
}

/// The diagonal on which the Kuhn split of a box cuts the outward box quad `q`: the one through
/// the quad's corner nearest to `c[0]` or `c[7]` (every Kuhn face triangle contains one of them).
pub fn kuhn_diagonal(c: [NodeId; 8], q: [NodeId; 4]) -> Diagonal {
    if q[0] == c[0] || q[2] == c[0] || q[0] == c[7] || q[2] == c[7] {
        Diagonal::D02
    } else {
        Diagonal::D13
    }
}

/// The unit cube as six Kuhn tets, with its boundary recorded (six quads, volume 1).
pub fn kuhn_cube() -> Mesh {
    let mut m = Mesh::new();
    let c = add_box_nodes(&mut m, DVec3::ZERO, DVec3::ONE, NodeTag::Boundary);
    for t in kuhn_tets(&m, c) {
        m.add_tet(t).expect("the Kuhn tets of a box fit together");
    }
    record_boundary(&mut m, box_quads(c).iter().map(|&q| Face::Quad(q)).collect(), 1.0);
    m
}

/// The unit cube split into 12 tets joined to an interior centre node (each face cut on its
/// `0-2` diagonal), with its boundary recorded. Returns the mesh and the centre node.
pub fn centred_cube() -> (Mesh, NodeId) {
    let mut m = Mesh::new();
    let c = add_box_nodes(&mut m, DVec3::ZERO, DVec3::ONE, NodeTag::Boundary);
    let centre = m.add_node(DVec3::splat(0.5), NodeTag::Interior);
    let quads = box_quads(c);
    for q in quads {
        for [a, b, cc] in Diagonal::D02.triangles(q) {
            // The face is outward, so the centre lies behind it: (a, c, b, centre) is positive.
            m.add_tet([a, cc, b, centre]).expect("a fan of a convex box fits together");
        }
    }
    record_boundary(&mut m, quads.iter().map(|&q| Face::Quad(q)).collect(), 1.0);
    (m, centre)
}

/// An `n x n x n` grid of unit cubes, each split into its six Kuhn tets (the Freudenthal
/// triangulation, conforming across cells), with the outer quads recorded as the boundary.
pub fn kuhn_grid(n: usize) -> Mesh {
    let mut m = Mesh::new();
    let k = n + 1;
    let id = |x: usize, y: usize, z: usize| (x + k * (y + k * z)) as NodeId;
    for z in 0..k {
        for y in 0..k {
            for x in 0..k {
                let outer = x == 0 || y == 0 || z == 0 || x == n || y == n || z == n;
                let tag = if outer { NodeTag::Boundary } else { NodeTag::Interior };
                m.add_node(DVec3::new(x as f64, y as f64, z as f64), tag);
            }
        }
    }
    let mut faces = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let c: [NodeId; 8] = std::array::from_fn(|i| id(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1)));
                for t in kuhn_tets(&m, c) {
                    m.add_tet(t).expect("the Freudenthal triangulation conforms");
                }
                let q = box_quads(c);
                let on = [z == 0, z == n - 1, y == 0, y == n - 1, x == 0, x == n - 1];
                for (qi, &b) in q.iter().zip(&on) {
                    if b {
                        faces.push(Face::Quad(*qi));
                    }
                }
            }
        }
    }
    record_boundary(&mut m, faces, (n * n * n) as f64);
    m
}

/// Records `faces` as the mesh's input boundary, with their nodes' current positions.
pub fn record_boundary(m: &mut Mesh, faces: Vec<Face>, enclosed_volume: f64) {
    let mut nodes: Vec<NodeId> = faces.iter().flat_map(|f| f.nodes().to_vec()).collect();
    nodes.sort_unstable();
    nodes.dedup();
    let nodes = nodes.into_iter().map(|n| (n, m.pos(n))).collect();
    m.set_boundary(BoundaryRecord { faces, nodes, enclosed_volume });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_of_the_kuhn_diagonal_is_closed_and_ordered() {
        let m = kuhn_cube();
        let s = m.shell(0, 7).unwrap();
        assert!(s.closed);
        assert_eq!(s.len(), 6);
        let mut ring = s.ring.clone();
        ring.sort_unstable();
        assert_eq!(ring, vec![1, 2, 3, 4, 5, 6]);
        for i in 0..6 {
            let t = [0, 7, s.ring[i], s.ring[(i + 1) % 6]];
            let p = t.map(|n| m.pos(n));
            assert!(orient3d(p[0], p[1], p[2], p[3]) > 0.0, "tet {i} of the shell is (a, b, r_i, r_i+1) positive");
            assert!(m.tet(s.tets[i]).v.iter().all(|n| t.contains(n)));
        }
    }

    #[test]
    fn shell_of_a_boundary_edge_is_open() {
        let m = kuhn_cube();
        // Edge 0-1 is a cube edge: its tets do not go around it.
        let s = m.shell(0, 1).unwrap();
        assert!(!s.closed);
        assert_eq!(s.ring.len(), s.tets.len() + 1);
        for i in 0..s.len() {
            let p = [0, 1, s.ring[i], s.ring[i + 1]].map(|n| m.pos(n));
            assert!(orient3d(p[0], p[1], p[2], p[3]) > 0.0);
        }
        assert!(m.shell(1, 6).is_none(), "1-6 is a face diagonal not used by the Kuhn split");
    }

    /// Every edge of a grid, boundary edges (open shells, walked both ways from the first tet
    /// found) included: the shell holds exactly the tets on the edge, each `(a, b, r_i, r_i+1)`
    /// positive, and one buffer reused for all gives the same shells as fresh ones.
    #[test]
    fn every_shell_of_a_grid_is_ordered_and_complete() {
        let m = kuhn_grid(3);
        let mut reused = crate::mesh::Shell::default();
        let mut open = 0;
        for t in m.tet_ids() {
            let v = m.tet(t).v;
            for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                let (a, b) = (v[i], v[j]);
                let s = m.shell(a, b).unwrap();
                assert!(m.shell_into(a, b, &mut reused));
                assert_eq!(reused, s, "edge {a}-{b}: a reused buffer gives the same shell");
                let mut on_edge: Vec<crate::mesh::TetId> =
                    m.tets_around(a).filter(|&u| m.tet(u).v.contains(&b)).collect();
                on_edge.sort_unstable();
                let mut got = s.tets.clone();
                got.sort_unstable();
                assert_eq!(got, on_edge, "edge {a}-{b}: the shell is every tet on the edge, once");
                let n = s.len();
                assert_eq!(s.ring.len(), if s.closed { n } else { n + 1 });
                open += usize::from(!s.closed);
                for k in 0..n {
                    let q = [a, b, s.ring[k], s.ring[(k + 1) % s.ring.len()]];
                    assert!(q.iter().all(|x| m.tet(s.tets[k]).v.contains(x)), "edge {a}-{b}: tet {k}");
                    let p = q.map(|x| m.pos(x));
                    assert!(orient3d(p[0], p[1], p[2], p[3]) > 0.0, "edge {a}-{b}: tet {k} is positive");
                }
            }
        }
        assert!(open > 0, "the grid has boundary edges");
    }

    #[test]
    fn kuhn_grid_is_valid() {
        let m = kuhn_grid(3);
        assert_eq!(m.tet_count(), 6 * 27);
        assert_eq!(m.node_count(), 64);
        assert_eq!(crate::validate(&m), vec![]);
        // An interior node of the Freudenthal triangulation is in 24 tets.
        assert_eq!(m.tets_around(1 + 4 + 16).count(), 24);
    }

    #[test]
    fn face_lookup_and_refusals() {
        let mut m = kuhn_cube();
        let t = m.tet_ids().next().unwrap();
        let f = m.tet_face(t, 0);
        let (same, _) = m.tets_on_face(f);
        assert_eq!(same.and_then(|r| r.tet()), Some(t));
        assert!(m.triangle_exists(f));
        assert!(m.tet_edge_exists(0, 7));
        assert!(!m.tet_edge_exists(1, 6));
        // A copy of an existing tet would put two tets on one side of its faces.
        let v = m.tet(t).v;
        let before = m.tet_count();
        assert!(matches!(m.add_tet(v), Err(crate::MeshError::FaceTaken(_))));
        assert_eq!(m.tet_count(), before);
        assert!(matches!(m.add_tet([0, 0, 1, 2]), Err(crate::MeshError::RepeatedNode(0))));
        assert!(matches!(m.add_tet([0, 1, 2, 99]), Err(crate::MeshError::NoSuchNode(99))));
        // Removing and re-adding restores adjacency.
        let removed = m.remove_tet(t).unwrap();
        assert!(m.tets_on_face(f).0.is_none());
        let t2 = m.add_tet(removed.v).unwrap();
        assert_eq!(t2, t, "the freed slot is reused");
        assert_eq!(crate::validate(&m), vec![]);
    }

    #[test]
    fn constraints_track_a_flipped_diagonal() {
        let mut m = kuhn_cube();
        let q = box_quads(std::array::from_fn(|i| i as NodeId))[0];
        let id = m.add_constraint(super::super::ConstrainedFace {
            face: Face::Quad(q),
            diagonal: Diagonal::D02,
            kind: super::super::ConstraintKind::Boundary,
        });
        assert_eq!(m.quad_with_diagonal(q[0], q[2]), Some(id));
        assert!(m.is_constrained_edge(q[0], q[1]));
        m.flip_constraint_diagonal(id);
        assert_eq!(m.quad_with_diagonal(q[0], q[2]), None);
        assert_eq!(m.quad_with_diagonal(q[1], q[3]), Some(id));
        assert!(!m.is_constrained_edge(q[0], q[2]));
        assert_eq!(m.constraint_of_triangle([q[0], q[1], q[3]]), Some(id));
        m.remove_constraint(id);
        assert!(!m.is_constrained_edge(q[0], q[1]));
    }
}
