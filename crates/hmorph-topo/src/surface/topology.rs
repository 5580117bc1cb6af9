//! The combinatorial checks: every edge in exactly two faces, consistent orientation, one fan of
//! faces around every node; and the connected components (faces joined by edges).

use super::error::SurfaceError;
use super::Face;

/// Combinatorial facts about a closed, consistently oriented 2-manifold surface.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    /// Number of edges.
    pub edges: usize,
    /// Number of connected components (faces joined through edges).
    pub components: usize,
    /// For each face, its component; components are numbered by their lowest face id.
    pub component_of_face: Vec<usize>,
    /// For each node, its component.
    pub component_of_node: Vec<usize>,
    /// Per component: nodes, edges, faces.
    pub counts: Vec<[usize; 3]>,
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Check that the surface (on `n_nodes` nodes, faces non-degenerate and in range) is closed,
/// 2-manifold at edges and nodes and consistently oriented, and find its components. `orig` maps
/// node ids to the input's for error messages.
pub fn analyse(n_nodes: usize, faces: &[Face], orig: &[usize]) -> Result<Topology, SurfaceError> {
    let o = |n: u32| orig.get(n as usize).copied().unwrap_or(n as usize);
    // (lo, hi, face, runs lo -> hi)
    let mut recs: Vec<(u32, u32, usize, bool)> = Vec::with_capacity(faces.len() * 4);
    for (f, face) in faces.iter().enumerate() {
        let ns = face.nodes();
        for i in 0..ns.len() {
            let (a, b) = (ns[i], ns[(i + 1) % ns.len()]);
            recs.push((a.min(b), a.max(b), f, a < b));
        }
    }
    recs.sort_unstable();
    let groups: Vec<&[(u32, u32, usize, bool)]> = recs.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)).collect();

    // Closed and 2-manifold at edges.
    for g in &groups {
        let (lo, hi) = (o(g[0].0), o(g[0].1));
        if g.len() == 1 {
            return Err(SurfaceError::OpenEdge { a: lo, b: hi, face: g[0].2 });
        }
        if g.len() > 2 {
            return Err(SurfaceError::NonManifoldEdge { a: lo, b: hi, faces: g.iter().map(|r| r.2).collect() });
        }
    }

    // Consistent orientation: each edge runs opposite ways in its two faces.
    let mut bad = vec![0usize; faces.len()];
    for g in &groups {
        if g[0].3 == g[1].3 {
            bad[g[0].2] += 1;
            bad[g[1].2] += 1;
        }
    }
    if let Some(worst) = (0..faces.len()).max_by(|&a, &b| bad[a].cmp(&bad[b]).then(b.cmp(&a))) {
        if bad[worst] > 0 {
            // Its first same-way edge, in sorted order.
            if let Some(g) = groups.iter().find(|g| g[0].3 == g[1].3 && (g[0].2 == worst || g[1].2 == worst)) {
                let (a, b) = if g[0].3 { (g[0].0, g[0].1) } else { (g[0].1, g[0].0) };
                let neighbour = if g[0].2 == worst { g[1].2 } else { g[0].2 };
                return Err(SurfaceError::FlippedFace { face: worst, a: o(a), b: o(b), neighbour });
            }
        }
    }

    // One fan per node. With consistent orientation, the face after `f` around node `n` is the
    // one whose corner at `n` has as previous node the next node of `f`'s corner.
    let mut corners: Vec<(u32, u32, u32, usize)> = Vec::with_capacity(recs.len());
    for (f, face) in faces.iter().enumerate() {
        let ns = face.nodes();
        let k = ns.len();
        for i in 0..k {
            corners.push((ns[i], ns[(i + k - 1) % k], ns[(i + 1) % k], f));
        }
    }
    corners.sort_unstable();
    let mut visited: Vec<bool> = Vec::new();
    for fan in corners.chunk_by(|x, y| x.0 == y.0) {
        visited.clear();
        visited.resize(fan.len(), false);
        let mut starts = Vec::new();
        for s in 0..fan.len() {
            if visited[s] {
                continue;
            }
            let mut first_face = fan[s].3;
            let mut c = s;
            while !visited[c] {
                visited[c] = true;
                first_face = first_face.min(fan[c].3);
                let next = fan[c].2;
                match fan.binary_search_by(|x| x.1.cmp(&next)) {
                    Ok(d) => c = d,
                    Err(_) => break,
                }
            }
            starts.push(first_face);
        }
        if starts.len() > 1 {
            starts.sort_unstable();
            return Err(SurfaceError::NonManifoldNode { node: o(fan[0].0), fans: starts.len(), faces: starts });
        }
    }

    // Components through edges.
    let mut parent: Vec<usize> = (0..faces.len()).collect();
    for g in &groups {
        let (a, b) = (find(&mut parent, g[0].2), find(&mut parent, g[1].2));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut id_of_root = vec![usize::MAX; faces.len()];
    let mut component_of_face = vec![0; faces.len()];
    let mut components = 0;
    for (f, slot) in component_of_face.iter_mut().enumerate() {
        let r = find(&mut parent, f);
        if id_of_root[r] == usize::MAX {
            id_of_root[r] = components;
            components += 1;
        }
        *slot = id_of_root[r];
    }
    let mut counts = vec![[0usize; 3]; components];
    let mut component_of_node = vec![usize::MAX; n_nodes];
    for (f, face) in faces.iter().enumerate() {
        let c = component_of_face[f];
        counts[c][2] += 1;
        for &n in face.nodes() {
            if let Some(slot) = component_of_node.get_mut(n as usize) {
                if *slot == usize::MAX {
                    *slot = c;
                    counts[c][0] += 1;
                }
            }
        }
    }
    for g in &groups {
        counts[component_of_face[g[0].2]][1] += 1;
    }
    Ok(Topology { edges: groups.len(), components, component_of_face, component_of_node, counts })
}
