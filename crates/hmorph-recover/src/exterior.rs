//! Removal of the tets outside the surface: a flood fill from the enclosing box's tets that never
//! crosses a constrained face, so holes, cavities and several components all come out right.

use hmorph_topo::mesh::*;
use hmorph_topo::Mesh;

/// Removes every tet reachable from a tet at one of `box_nodes` without crossing a constrained
/// triangle, then the nodes left unused (the box corners, and interior nodes that were outside).
/// Returns how many tets were removed.
pub fn remove_exterior(mesh: &mut Mesh, box_nodes: &[NodeId]) -> usize {
    let mut outside = vec![false; mesh.tet_slots()];
    let mut stack: Vec<TetId> = Vec::new();
    for &n in box_nodes {
        for t in mesh.tets_around(n) {
            if !outside[t as usize] {
                outside[t as usize] = true;
                stack.push(t);
            }
        }
    }
    while let Some(t) = stack.pop() {
        for f in 0..4u8 {
            let Some(u) = mesh.tet(t).adj[f as usize].tet() else {
                continue;
            };
            if outside[u as usize] || mesh.constraint_of_triangle(mesh.tet_face(t, f)).is_some() {
                continue;
            }
            outside[u as usize] = true;
            stack.push(u);
        }
    }
    let doomed: Vec<TetId> = mesh.tet_ids().filter(|&t| outside[t as usize]).collect();
    for &t in &doomed {
        let _ = mesh.remove_tet(t);
    }
    let unused: Vec<NodeId> = mesh.node_ids().filter(|&n| mesh.star(n).is_empty()).collect();
    for n in unused {
        let _ = mesh.remove_node(n);
    }
    doomed.len()
}
