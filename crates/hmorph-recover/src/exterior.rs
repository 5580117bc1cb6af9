//! Removal of the tets outside the surface. The constrained faces cut the tets into regions (each
//! a flood fill that never crosses one); the regions are then numbered by how many surface layers
//! separate them from the enclosing box's: the box's region is outside, the regions across a
//! constrained face from it are inside, those across one more face (a cavity) outside again, and
//! so on. So holes, cavities, islands in cavities and several components all come out right.

use hmorph_topo::mesh::*;
use hmorph_topo::Mesh;

/// Removes every tet outside the surface: those in a region (tets joined by faces that are not
/// constrained) an even number of constrained faces away from the region of the tets at
/// `box_nodes`, then the nodes left unused (the box corners, and interior nodes that were
/// outside). Returns how many tets were removed.
pub fn remove_exterior(mesh: &mut Mesh, box_nodes: &[NodeId]) -> usize {
    const NONE_YET: u32 = u32::MAX;
    // Regions, in tet order (so the numbering, and everything after it, is deterministic).
    let mut region = vec![NONE_YET; mesh.tet_slots()];
    let mut regions = 0u32;
    let mut stack: Vec<TetId> = Vec::new();
    let tets: Vec<TetId> = mesh.tet_ids().collect();
    for &seed in &tets {
        if region[seed as usize] != NONE_YET {
            continue;
        }
        region[seed as usize] = regions;
        stack.push(seed);
        while let Some(t) = stack.pop() {
            for f in 0..4u8 {
                let Some(u) = mesh.tet(t).adj[f as usize].tet() else { continue };
                if region[u as usize] != NONE_YET || mesh.constraint_of_triangle(mesh.tet_face(t, f)).is_some() {
                    continue;
                }
                region[u as usize] = regions;
                stack.push(u);
            }
        }
        regions += 1;
    }
    // Depth of each region: constrained faces crossed from the box's region, breadth first.
    let mut depth = vec![NONE_YET; regions as usize];
    let mut queue: std::collections::VecDeque<u32> = std::collections::VecDeque::new();
    for &n in box_nodes {
        for t in mesh.tets_around(n) {
            let r = region[t as usize];
            if depth[r as usize] == NONE_YET {
                depth[r as usize] = 0;
                queue.push_back(r);
            }
        }
    }
    // The tets of each region, to walk its constrained faces.
    let mut by_region: Vec<Vec<TetId>> = vec![Vec::new(); regions as usize];
    for &t in &tets {
        by_region[region[t as usize] as usize].push(t);
    }
    while let Some(r) = queue.pop_front() {
        for &t in &by_region[r as usize] {
            for f in 0..4u8 {
                let Some(u) = mesh.tet(t).adj[f as usize].tet() else { continue };
                let s = region[u as usize];
                if s != r && depth[s as usize] == NONE_YET {
                    depth[s as usize] = depth[r as usize] + 1;
                    queue.push_back(s);
                }
            }
        }
    }
    // A region no constrained face leads to from the box cannot be inside the surface either.
    let doomed: Vec<TetId> = tets
        .into_iter()
        .filter(|&t| {
            let d = depth[region[t as usize] as usize];
            d == NONE_YET || d % 2 == 0
        })
        .collect();
    for &t in &doomed {
        let _ = mesh.remove_tet(t);
    }
    let unused: Vec<NodeId> = mesh.node_ids().filter(|&n| mesh.star(n).is_empty()).collect();
    for n in unused {
        let _ = mesh.remove_node(n);
    }
    doomed.len()
}
