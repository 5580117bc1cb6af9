//! Where a segment or a triangle cuts through the tet mesh, by the exact predicates: the faces a
//! missing edge crosses, the edges that pierce a missing triangle.

use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::*;
use hmorph_topo::{DVec3, Mesh};

/// How the segment between two nodes runs through the tets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Walk {
    /// The segment is already an edge.
    Exists,
    /// It crosses these faces' interiors, in order from the first node.
    Faces(Vec<[NodeId; 3]>),
    /// It runs through the interior of this edge (a degenerate crossing).
    ThroughEdge([NodeId; 2]),
    /// It runs through this node.
    ThroughNode(NodeId),
    /// The walk left the tets (the segment is not inside the tet region).
    Lost,
}

fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// How segment `ab` meets triangle `xyz`: `None` if it misses it (or touches only its plane's
/// outside), else the triangle's part it runs through: 3 = interior, or the edge `(x, y)` etc.
/// as the node pair, or a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Hit {
    Interior,
    Edge(NodeId, NodeId),
    Node(NodeId),
}

fn hit(mesh: &Mesh, a: DVec3, b: DVec3, t: [NodeId; 3]) -> Option<Hit> {
    let [x, y, z] = t.map(|n| mesh.pos(n));
    let sa = sign(orient3d(x, y, z, a));
    let sb = sign(orient3d(x, y, z, b));
    if sa == 0 || sb == 0 || sa == sb {
        return None;
    }
    // Two sides of opposite strict signs already put the line outside the triangle.
    let (s0, s1) = (sign(orient3d(a, b, x, y)), sign(orient3d(a, b, y, z)));
    if s0 * s1 < 0 {
        return None;
    }
    let s = [s0, s1, sign(orient3d(a, b, z, x))];
    let pos = s.iter().filter(|&&v| v > 0).count();
    let neg = s.iter().filter(|&&v| v < 0).count();
    if pos > 0 && neg > 0 {
        return None;
    }
    match s.iter().filter(|&&v| v == 0).count() {
        0 => Some(Hit::Interior),
        1 => {
            let i = s.iter().position(|&v| v == 0).unwrap_or(0);
            Some(Hit::Edge(t[i], t[(i + 1) % 3]))
        }
        _ => {
            // Two zero orientations: the segment passes through their common node.
            let i = (0..3).find(|&i| s[i] == 0 && s[(i + 2) % 3] == 0).unwrap_or(0);
            Some(Hit::Node(t[i]))
        }
    }
}

/// Walks the segment from node `a` to node `b` through the tets.
pub fn walk(mesh: &Mesh, a: NodeId, b: NodeId) -> Walk {
    if mesh.tet_edge_exists(a, b) {
        return Walk::Exists;
    }
    let (pa, pb) = (mesh.pos(a), mesh.pos(b));
    // The first crossing: a face opposite `a` in one of its tets.
    let mut current: Option<(TetId, u8, [NodeId; 3])> = None;
    for t in mesh.tets_around(a) {
        let v = mesh.tet(t).v;
        let Some(i) = v.iter().position(|&x| x == a) else {
            continue;
        };
        let f = mesh.tet_face(t, i as u8);
        match hit(mesh, pa, pb, f) {
            Some(Hit::Interior) => {
                current = Some((t, i as u8, f));
                break;
            }
            Some(Hit::Edge(x, y)) => return Walk::ThroughEdge([x, y]),
            Some(Hit::Node(n)) => return Walk::ThroughNode(n),
            None => {}
        }
    }
    let Some((mut t, mut local, mut face)) = current else {
        // No tet at `a` opens towards `b`: the segment leaves along a face of a tet at `a`.
        for t in mesh.tets_around(a) {
            let v = mesh.tet(t).v;
            for [i, j] in TET_EDGES {
                let (x, y) = (v[i], v[j]);
                if x == a || y == a {
                    continue;
                }
                // The segment lies in the plane of (a, x, y) and crosses x-y.
                let (px, py) = (mesh.pos(x), mesh.pos(y));
                if orient3d(pa, pb, px, py) == 0.0 {
                    let w = v.iter().copied().find(|&w| w != a && w != x && w != y).unwrap_or(a);
                    let pw = mesh.pos(w);
                    let s1 = sign(orient3d(pa, pw, px, pb));
                    let s2 = sign(orient3d(pa, pw, py, pb));
                    if s1 != 0 && s2 != 0 && s1 != s2 {
                        return Walk::ThroughEdge([x, y]);
                    }
                }
            }
        }
        return Walk::Lost;
    };
    let mut faces = vec![face];
    for _ in 0..mesh.tet_count() + 1 {
        let key = tri_key(face);
        // The tet beyond the face, by the adjacency (symmetric in a valid mesh, so the tet the
        // face's star would name): none where the face is on a hex, a pyramid or the outside.
        let Some(u) = mesh.tet(t).adj[local as usize].tet().filter(|&u| u != t) else { return Walk::Lost };
        let v = mesh.tet(u).v;
        if v.contains(&b) {
            return Walk::Faces(faces);
        }
        let mut moved = false;
        for f in 0..4u8 {
            let g = mesh.tet_face(u, f);
            if tri_key(g) == key {
                continue;
            }
            match hit(mesh, pa, pb, g) {
                Some(Hit::Interior) => {
                    faces.push(g);
                    t = u;
                    local = f;
                    face = g;
                    moved = true;
                    break;
                }
                Some(Hit::Edge(x, y)) => return Walk::ThroughEdge([x, y]),
                Some(Hit::Node(n)) => return Walk::ThroughNode(n),
                None => {}
            }
        }
        if !moved {
            return Walk::Lost;
        }
    }
    Walk::Lost
}

/// Whether segment `uv` crosses the interior of triangle `abc` (exactly).
pub fn pierces(mesh: &Mesh, u: NodeId, v: NodeId, tri: [NodeId; 3]) -> bool {
    if tri.contains(&u) || tri.contains(&v) {
        return false;
    }
    hit(mesh, mesh.pos(u), mesh.pos(v), tri).is_some()
}

/// The tet edges that pierce triangle `abc` near its edge `a-b`: those joining consecutive ring
/// nodes of the shell of `a-b` that the triangle passes between.
pub fn piercing_edges(mesh: &Mesh, tri: [NodeId; 3]) -> Vec<[NodeId; 2]> {
    let mut out = Vec::new();
    for k in 0..3 {
        let (a, b) = (tri[k], tri[(k + 1) % 3]);
        let Some(s) = mesh.shell(a, b) else { continue };
        let n = s.ring.len();
        let pairs = if s.closed { n } else { n.saturating_sub(1) };
        for i in 0..pairs {
            let (u, v) = (s.ring[i], s.ring[(i + 1) % n]);
            if pierces(mesh, u, v, tri) {
                let e = edge_key(u, v);
                if !out.contains(&e) {
                    out.push(e);
                }
            }
        }
    }
    out
}
