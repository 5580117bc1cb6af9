//! Node kinds (paper 3.11) and the surroundings the equations read, derived from the mesh.

use crate::error::SmoothError;
use crate::frame::{hex_frame, local_join, NEIGHBOURS};
use hmorph_topo::mesh::{ElemKind, ElemRef, HexId, NodeId, TetId};
use hmorph_topo::Mesh;

/// How a node is smoothed (paper 3.11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NodeKind {
    /// A node that never moves: of the input surface (a pinned one, `NodeTag::Pinned`, is
    /// classified by its elements and moves only within the planes it is held to).
    Fixed,
    /// Surrounded by tets only: Laplacian smoothing.
    TetLaplacian,
    /// Surrounded by hexes only: Laplacian smoothing.
    HexLaplacian,
    /// A front node (tets and hexes) where no edge is surrounded by hexes only: eq. 5-7.
    Corner,
    /// A front node with at least one edge surrounded by hexes only: eq. 8-19.
    Row,
}

/// An edge `N_s-N_j` at the node that is surrounded by hexes only (a closed fan of at least three
/// hexes, each having it as an edge, and no tet or pyramid using both ends).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AllHexEdge {
    /// `N_j`, the other end.
    pub other: NodeId,
    /// The hexes around the edge, in star order.
    pub hexes: Vec<HexId>,
}

/// A node and what surrounds it: its kind, its hexes and tets, its all-hex edges. Derived from the
/// mesh by [`surroundings`]; the fields are public so that a caller can also inspect them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Surroundings {
    /// The node.
    pub node: NodeId,
    /// Its kind.
    pub kind: NodeKind,
    /// The hexes using it, in star order.
    pub hexes: Vec<HexId>,
    /// The tets using it, in star order.
    pub tets: Vec<TetId>,
    /// Its edges surrounded by hexes only, by ascending other end.
    pub all_hex_edges: Vec<AllHexEdge>,
}

/// The VTK corner at which hex `h` uses node `n` (`None` if it does not, or either is not live:
/// the hex is looked up only once the star of `n` vouches for it).
pub(crate) fn corner_of(mesh: &Mesh, h: HexId, n: NodeId) -> Option<usize> {
    if h > ElemRef::MAX_SLOT || !mesh.node_exists(n) || !mesh.star(n).contains(&ElemRef::hex(h)) {
        return None;
    }
    mesh.hex(h).v.iter().position(|&m| m == n)
}

/// The surroundings of node `n`. Errors for a dead node, an empty star, or a pyramid in the star.
pub fn surroundings(mesh: &Mesh, n: NodeId) -> Result<Surroundings, SmoothError> {
    if !mesh.node_exists(n) {
        return Err(SmoothError::NoSuchNode(n));
    }
    let star = mesh.star(n);
    if star.is_empty() {
        return Err(SmoothError::EmptyStar(n));
    }
    // Sized once from the star: this runs for every node every smoothing pass looks at.
    let hexes_in_star = star.iter().filter(|e| e.kind() == ElemKind::Hex).count();
    let mut hexes = Vec::with_capacity(hexes_in_star);
    let mut tets = Vec::with_capacity(star.len() - hexes_in_star);
    for e in star {
        match e.kind() {
            ElemKind::Tet => tets.push(e.slot()),
            ElemKind::Hex => hexes.push(e.slot()),
            ElemKind::Pyramid => return Err(SmoothError::PyramidInStar(n)),
        }
    }
    let all_hex_edges = all_hex_edges(mesh, n, &hexes, &tets);
    // A pinned node is classified as its elements place it: it moves within the planes it is
    // held to (see `smooth_with`).
    let tag = mesh.node(n).tag;
    let kind = if !tag.is_movable() && tag != hmorph_topo::NodeTag::Pinned {
        NodeKind::Fixed
    } else if hexes.is_empty() {
        NodeKind::TetLaplacian
    } else if tets.is_empty() {
        NodeKind::HexLaplacian
    } else if all_hex_edges.is_empty() {
        NodeKind::Corner
    } else {
        NodeKind::Row
    };
    Ok(Surroundings { node: n, kind, hexes, tets, all_hex_edges })
}

/// The kind of node `n` (see [`surroundings`] for the errors).
pub fn classify(mesh: &Mesh, n: NodeId) -> Result<NodeKind, SmoothError> {
    surroundings(mesh, n).map(|s| s.kind)
}

/// The edges at `n` surrounded by hexes only.
fn all_hex_edges(mesh: &Mesh, n: NodeId, hexes: &[HexId], tets: &[TetId]) -> Vec<AllHexEdge> {
    // Every hex edge at n, as (other end, hex, local index of the other end).
    let mut ends: Vec<(NodeId, HexId, usize)> = Vec::with_capacity(NEIGHBOURS.len() * hexes.len());
    for &h in hexes {
        let Some(frame) = corner_of(mesh, h, n).and_then(hex_frame) else { continue };
        let v = mesh.hex(h).v;
        for l in NEIGHBOURS {
            ends.push((v[frame[l]], h, l));
        }
    }
    ends.sort_unstable_by_key(|e| e.0);
    let mut out = Vec::new();
    for group in ends.chunk_by(|a, b| a.0 == b.0) {
        let m = group[0].0;
        if group.len() < 3 || tets.iter().any(|&t| mesh.tet(t).v.contains(&m)) {
            continue;
        }
        // Closed fan: the faces at the edge (named by the node next to n on each) each belong to
        // exactly two of the hexes.
        let mut side: Vec<NodeId> = Vec::with_capacity(2 * group.len());
        for &(_, h, l) in group {
            let Some(frame) = corner_of(mesh, h, n).and_then(hex_frame) else { continue };
            let v = mesh.hex(h).v;
            side.extend(NEIGHBOURS.iter().filter(|&&a| a != l).map(|&a| v[frame[a]]));
        }
        side.sort_unstable();
        let closed = side.len() == 2 * group.len() && side.chunk_by(|a, b| a == b).all(|c| c.len() == 2);
        if closed {
            out.push(AllHexEdge { other: m, hexes: group.iter().map(|e| e.1).collect() });
        }
    }
    out
}

/// The distinct edge neighbours of `n` for Laplacian smoothing: tet nodes for a tet-only node,
/// hex edge ends for a hex-only node (ascending).
pub(crate) fn laplacian_neighbours(mesh: &Mesh, s: &Surroundings) -> Vec<NodeId> {
    // A node that local smoothing handles has tets and hexes only: its star is `s.tets` and
    // `s.hexes`, whose edge neighbours the global smoother's helper finds.
    let mut out = Vec::new();
    crate::global::edge_neighbours(mesh, s.node, &mut out);
    out
}

/// For hex `h` around the all-hex edge `n-m`: the local indices (frame of `n`) of `m`, of the two
/// other neighbours `a`, `a'` of `n`, and of the far corner `c` of the face `n-a-c-a'`.
pub(crate) fn fan_locals(
    mesh: &Mesh,
    h: HexId,
    n: NodeId,
    m: NodeId,
) -> Option<([usize; 8], usize, [usize; 2], usize)> {
    let frame = corner_of(mesh, h, n).and_then(hex_frame)?;
    let v = mesh.hex(h).v;
    let lm = NEIGHBOURS.into_iter().find(|&l| v[frame[l]] == m)?;
    let mut others = NEIGHBOURS.into_iter().filter(|&l| l != lm);
    let a = [others.next()?, others.next()?];
    let c = local_join(a[0], a[1])?;
    Some((frame, lm, a, c))
}
