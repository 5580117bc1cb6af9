//! The fronts and their state lists (3.5, 3.6): per level, one list per state, each a stack so
//! that the most recently classified front of the lowest level and highest state comes first.

use crate::error::FrontError;
use crate::front::{Front, FrontId, FrontStatus};
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::{ConstrainedFace, ConstraintId, ConstraintKind, ElemKind, NodeId};
use hmorph_topo::surface::Face;
use hmorph_topo::Mesh;
use std::cell::RefCell;
use std::collections::BTreeMap;

/// Every front ever made (done ones stay, so ids are stable), the live fronts at each node, and
/// the state lists.
#[derive(Clone, Debug, Default)]
pub struct Fronts {
    fronts: Vec<Front>,
    /// Live fronts using each node, by node id (ascending front id).
    at_node: Vec<Vec<FrontId>>,
    /// level -> the five state lists (index = number of edges with alpha < 3pi/4), each a stack
    /// of (front, stamp); an entry whose stamp is not the front's current one is stale.
    lists: BTreeMap<u32, [Vec<(FrontId, u32)>; 5]>,
    /// The adjacent fronts and alphas (`state::adjacents`) last computed for each front, with
    /// what they were computed from: see [`Fronts::adjacents_cached`].
    /// Indexed by front id (`None` where nothing is remembered): a lookup on every step of the
    /// lambda traversal, so no hashing.
    adjacency: RefCell<Vec<Option<RememberedAdjacents>>>,
    /// Bumped at every insert, retire and rename (the fronts' topology changed).
    topo_clock: u64,
    /// Per node, the `topo_clock` of the last insert, retire or rename of a front at it.
    topo_stamps: Vec<u64>,
}

/// Most fronts sharing an edge with a front whose answer is remembered (a manifold front has
/// four).
const MAX_NEIGHBOURS: usize = 6;

/// Most nodes a remembered answer depends on: the front's four, and two more for each front
/// sharing one of its edges.
const MAX_DEPENDENCIES: usize = 4 + 2 * MAX_NEIGHBOURS;

/// A [`Fronts::adjacents_cached`] answer and everything it was computed from: the nodes whose
/// positions it read (bit for bit), the fronts whose normals it took with the diagonals they had
/// (a normal is the mean of the two triangles'), and the moment of the fronts' topology.
#[derive(Clone, Debug)]
struct RememberedAdjacents {
    adjacents: Adjacents,
    topo: u64,
    len: usize,
    nodes: [NodeId; MAX_DEPENDENCIES],
    pos: [[u64; 3]; MAX_DEPENDENCIES],
    fronts_len: usize,
    fronts: [(FrontId, Option<Diagonal>); 1 + MAX_NEIGHBOURS],
}

fn pos_bits(mesh: &Mesh, n: NodeId) -> [u64; 3] {
    let p = mesh.pos(n);
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// The adjacent front and alpha at each of a front's four edges.
pub type Adjacents = [Option<(FrontId, f64)>; 4];

impl Fronts {
    /// The initial front (3.4): one per boundary quad constraint, oriented into the volume, at
    /// level 0. States are not classified yet (see [`crate::state::classify_all`]).
    pub fn from_boundary(mesh: &Mesh) -> Result<Fronts, FrontError> {
        let mut fronts = Fronts::default();
        for c in mesh.constraint_ids() {
            let cf = mesh.constraint(c);
            if cf.kind != ConstraintKind::Boundary {
                continue;
            }
            let Face::Quad(q) = cf.face else {
                return Err(FrontError::NotAQuad(c));
            };
            // Boundary faces are outward; a front looks into the tets. Reversing keeps the
            // diagonal's index (0-2 stays 0-2, 1-3 stays 1-3).
            let quad = [q[0], q[3], q[2], q[1]];
            let size = crate::planar::mean_edge(&quad.map(|n| mesh.pos(n)));
            let front = Front::new(quad, c, 0, size);
            let tris = front.triangles(mesh).ok_or(FrontError::NoInnerTet(c))?;
            if tris.iter().any(|&t| mesh.tet_in_front_of(t).is_none()) {
                return Err(FrontError::NoInnerTet(c));
            }
            fronts.insert(front);
        }
        if fronts.fronts.is_empty() {
            return Err(FrontError::NoFront);
        }
        Ok(fronts)
    }

    /// The fronts of a mixed mesh the front has already worked on: one per quad constraint that
    /// faces tets, an input quad (reversed, into the volume) at level 0, a hex's face (as it is
    /// constrained, towards the tets) one level above its hex. An input quad's size is its mean
    /// edge, as in [`Fronts::from_boundary`]; a hex face's is the mean edge of the input quads
    /// (the surface quad its layers grew from is not recorded in the mesh, and the face's own edge
    /// would lower the floor of `FrontOptions::min_edge_ratio` with every resumed run: on
    /// cube_cyls a third run built 1,900 hexes of ever smaller size). States are not classified
    /// yet. `Ok` with no fronts where no quad faces tets.
    pub fn from_mesh(mesh: &Mesh) -> Result<Fronts, FrontError> {
        let mut fronts = Fronts::default();
        let mean_edge = |q: [NodeId; 4]| crate::planar::mean_edge(&q.map(|n| mesh.pos(n)));
        let (mut sum, mut count) = (0.0, 0usize);
        for c in mesh.constraint_ids() {
            if let (ConstraintKind::Boundary, Face::Quad(q)) = (mesh.constraint(c).kind, mesh.constraint(c).face) {
                sum += mean_edge(q);
                count += 1;
            }
        }
        let surface_size = sum / count.max(1) as f64;
        for c in mesh.constraint_ids() {
            let cf = mesh.constraint(c);
            let Face::Quad(q) = cf.face else {
                if cf.kind == ConstraintKind::Boundary {
                    return Err(FrontError::NotAQuad(c));
                }
                continue;
            };
            let (quad, level) = match cf.kind {
                ConstraintKind::Boundary => ([q[0], q[3], q[2], q[1]], 0),
                ConstraintKind::Front => {
                    let behind = mesh.star(q[0]).iter().filter(|e| e.kind() == ElemKind::Hex).find_map(|e| {
                        let h = mesh.hex(e.slot());
                        q.iter().all(|n| h.v.contains(n)).then_some(h.level)
                    });
                    (q, behind.map_or(1, |l| l + 1))
                }
            };
            let size = if cf.kind == ConstraintKind::Boundary { mean_edge(quad) } else { surface_size };
            let front = Front::new(quad, c, level, size);
            let Some(tris) = front.triangles(mesh) else { continue };
            if tris.iter().any(|&t| mesh.tet_in_front_of(t).is_none()) {
                continue;
            }
            fronts.insert(front);
        }
        Ok(fronts)
    }

    /// Adds a front (live) and indexes it at its nodes; returns its id.
    pub fn insert(&mut self, front: Front) -> FrontId {
        self.stamp_topology(front.quad);
        let id = self.fronts.len() as FrontId;
        for &n in &front.quad {
            let n = n as usize;
            if self.at_node.len() <= n {
                self.at_node.resize(n + 1, Vec::new());
            }
            self.at_node[n].push(id);
        }
        self.fronts.push(front);
        id
    }

    /// Marks front `f` done and drops it from the node index.
    pub fn retire(&mut self, f: FrontId) {
        let Some(quad) = self.fronts.get(f as usize).map(|fr| fr.quad) else {
            return;
        };
        self.stamp_topology(quad);
        let Some(front) = self.fronts.get_mut(f as usize) else {
            return;
        };
        front.status = FrontStatus::Done;
        for n in front.quad {
            if let Some(list) = self.at_node.get_mut(n as usize) {
                list.retain(|&x| x != f);
            }
        }
    }

    /// Gives live front `f` a new quad and constraint (a seam merged one of its nodes into
    /// another), keeping the node index in step.
    pub fn rename(&mut self, f: FrontId, quad: [NodeId; 4], constraint: ConstraintId) {
        let Some(old) = self.fronts.get(f as usize).map(|fr| fr.quad) else {
            return;
        };
        self.stamp_topology(old);
        self.stamp_topology(quad);
        let Some(front) = self.fronts.get_mut(f as usize) else {
            return;
        };
        let old = front.quad;
        front.quad = quad;
        front.constraint = constraint;
        for n in old {
            if let Some(list) = self.at_node.get_mut(n as usize) {
                list.retain(|&x| x != f);
            }
        }
        for n in quad {
            let n = n as usize;
            if self.at_node.len() <= n {
                self.at_node.resize(n + 1, Vec::new());
            }
            let list = &mut self.at_node[n];
            if let Err(at) = list.binary_search(&f) {
                list.insert(at, f);
            }
        }
    }

    /// Marks the fronts' topology at the nodes of `quad` changed (a front there was inserted,
    /// retired or renamed).
    fn stamp_topology(&mut self, quad: [NodeId; 4]) {
        self.topo_clock += 1;
        for n in quad {
            let n = n as usize;
            if self.topo_stamps.len() <= n {
                self.topo_stamps.resize(n + 1, 0);
            }
            self.topo_stamps[n] = self.topo_clock;
        }
    }

    /// `state::adjacents` of front `f`, remembered with what it was computed from and reused
    /// while that is unchanged. The answer reads the positions of `f`'s nodes and of the other
    /// two nodes of every live front on one of `f`'s edges, and which fronts are at `f`'s nodes;
    /// it is reused only while none of those positions differs by a bit and no front at any of
    /// those nodes was inserted, retired or renamed, so it is always the answer a fresh
    /// computation gives (debug builds check every reuse against one). Nothing needs to be
    /// forgotten after a move or a rollback. The lambda traversal of every attempt visits up to
    /// 256 fronts, and reclassification after each hex a ring of fronts around it, mostly the
    /// same ones from one hex to the next (on cube_cyls_fine the adjacency was a sixth of the
    /// front's time when the answers were forgotten after every hex).
    pub fn adjacents_cached(&self, mesh: &Mesh, f: FrontId) -> Adjacents {
        if let Some(Some(r)) = self.adjacency.borrow().get(f as usize) {
            if self.still_valid(mesh, r) {
                debug_assert!(
                    same_adjacents(&r.adjacents, &crate::state::adjacents(mesh, self, f)),
                    "front {f}: remembered adjacents are stale"
                );
                return r.adjacents;
            }
        }
        let adjacents = crate::state::adjacents(mesh, self, f);
        if let Some(r) = self.remember(mesh, f, adjacents) {
            let mut memo = self.adjacency.borrow_mut();
            if memo.len() <= f as usize {
                memo.resize(self.fronts.len().max(f as usize + 1), None);
            }
            memo[f as usize] = Some(r);
        }
        adjacents
    }

    /// Whether nothing a remembered answer was computed from has changed.
    fn still_valid(&self, mesh: &Mesh, r: &RememberedAdjacents) -> bool {
        (0..r.len).all(|i| {
            let n = r.nodes[i];
            self.topo_stamps.get(n as usize).is_none_or(|&t| t <= r.topo) && pos_bits(mesh, n) == r.pos[i]
        }) && r.fronts[..r.fronts_len].iter().all(|&(g, d)| self.get(g).is_some_and(|fr| fr.diagonal(mesh) == d))
    }

    /// What `state::adjacents` of `f` reads: `None` when it is more than [`MAX_DEPENDENCIES`]
    /// nodes (such an answer is not remembered).
    fn remember(&self, mesh: &Mesh, f: FrontId, adjacents: Adjacents) -> Option<RememberedAdjacents> {
        let front = self.get(f)?;
        let quad = front.quad;
        let mut r = RememberedAdjacents {
            adjacents,
            topo: self.topo_clock,
            len: 0,
            nodes: [0; MAX_DEPENDENCIES],
            pos: [[0; 3]; MAX_DEPENDENCIES],
            fronts_len: 1,
            fronts: [(f, front.diagonal(mesh)); 1 + MAX_NEIGHBOURS],
        };
        for n in quad {
            r.nodes[r.len] = n;
            r.pos[r.len] = pos_bits(mesh, n);
            r.len += 1;
        }
        for i in 0..4 {
            let (a, b) = (quad[i], quad[(i + 1) % 4]);
            for &g in self.at_node(a) {
                let Some(other) = self.get(g) else { continue };
                if g == f {
                    continue;
                }
                if let Some(j) = other.reversed_edge(a, b) {
                    if r.fronts_len == r.fronts.len() {
                        return None;
                    }
                    r.fronts[r.fronts_len] = (g, other.diagonal(mesh));
                    r.fronts_len += 1;
                    for n in [other.quad[(j + 2) % 4], other.quad[(j + 3) % 4]] {
                        r.nodes[r.len] = n;
                        r.pos[r.len] = pos_bits(mesh, n);
                        r.len += 1;
                    }
                }
            }
        }
        Some(r)
    }

    /// Front `f`, if it exists.
    pub fn get(&self, f: FrontId) -> Option<&Front> {
        self.fronts.get(f as usize)
    }

    /// Front `f`, mutably.
    pub fn get_mut(&mut self, f: FrontId) -> Option<&mut Front> {
        self.fronts.get_mut(f as usize)
    }

    /// Number of fronts ever made (live or done).
    pub fn len(&self) -> usize {
        self.fronts.len()
    }

    /// Whether no front was ever made.
    pub fn is_empty(&self) -> bool {
        self.fronts.is_empty()
    }

    /// All fronts, by id.
    pub fn all(&self) -> &[Front] {
        &self.fronts
    }

    /// The live fronts using node `n` (ascending id).
    pub fn at_node(&self, n: NodeId) -> &[FrontId] {
        self.at_node.get(n as usize).map_or(&[], |v| v.as_slice())
    }

    /// Whether node `n` is on a live front.
    pub fn node_on_front(&self, n: NodeId) -> bool {
        !self.at_node(n).is_empty()
    }

    /// The live fronts having `a-b` as one of their four edges (ascending id).
    pub fn with_edge(&self, a: NodeId, b: NodeId) -> Vec<FrontId> {
        self.fronts_with_edge(a, b).collect()
    }

    /// [`Fronts::with_edge`] without the list: edge determination asks this of every candidate
    /// edge.
    pub fn fronts_with_edge(&self, a: NodeId, b: NodeId) -> impl Iterator<Item = FrontId> + '_ {
        self.at_node(a).iter().copied().filter(move |&f| self.fronts[f as usize].has_edge(a, b))
    }

    /// The live front on the four nodes of `q` in any order, if any.
    pub fn with_nodes(&self, q: [NodeId; 4]) -> Option<FrontId> {
        let mut key = q;
        key.sort_unstable();
        self.at_node(q[0]).iter().copied().find(|&f| {
            let mut k = self.fronts[f as usize].quad;
            k.sort_unstable();
            k == key
        })
    }

    /// Puts front `f` on top of the list of its level and state (3.13: most recent first).
    pub fn push(&mut self, f: FrontId) {
        let Some(front) = self.fronts.get_mut(f as usize) else {
            return;
        };
        front.stamp = front.stamp.wrapping_add(1);
        front.status = FrontStatus::Active;
        let rank = front.rank().min(4);
        let entry = (f, front.stamp);
        self.lists.entry(front.level).or_default()[rank].push(entry);
    }

    /// Takes the next front by priority (3.6): lowest level, then highest state, then the most
    /// recently pushed. Stale entries (front re-pushed since, failed or done) are dropped.
    pub fn pop(&mut self) -> Option<FrontId> {
        loop {
            let (&level, lists) = self.lists.iter_mut().next()?;
            let mut found = None;
            for rank in (0..5).rev() {
                while let Some((f, stamp)) = lists[rank].pop() {
                    let fr = &self.fronts[f as usize];
                    if fr.stamp == stamp && fr.status == FrontStatus::Active {
                        found = Some(f);
                        break;
                    }
                }
                if found.is_some() {
                    break;
                }
            }
            if found.is_some() {
                return found;
            }
            self.lists.remove(&level);
        }
    }

    /// The lowest level that still has entries (possibly stale), for the start-of-level work.
    pub fn next_level(&self) -> Option<u32> {
        self.lists.keys().next().copied()
    }
}

/// A front constraint for a quad oriented into the tets it faces, on `diagonal`.
pub fn front_constraint(quad: [NodeId; 4], diagonal: hmorph_topo::geom::Diagonal) -> ConstrainedFace {
    ConstrainedFace { face: Face::Quad(quad), diagonal, kind: ConstraintKind::Front }
}

/// Whether constraint `c` is a front constraint (one the front may remove when its quad stops
/// facing tets), as opposed to the input surface's.
pub fn is_front_constraint(mesh: &Mesh, c: ConstraintId) -> bool {
    mesh.constraint_exists(c) && mesh.constraint(c).kind == ConstraintKind::Front
}

/// Whether two adjacency answers agree exactly (alphas compared bit for bit).
fn same_adjacents(a: &Adjacents, b: &Adjacents) -> bool {
    a.iter().zip(b).all(|(x, y)| match (x, y) {
        (None, None) => true,
        (Some((f, p)), Some((g, q))) => f == g && p.to_bits() == q.to_bits(),
        _ => false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn front(quad: [NodeId; 4], level: u32, state: u8) -> Front {
        Front { quad, constraint: 0, level, state, status: FrontStatus::Active, failures: 0, stamp: 0, size: 1.0 }
    }

    #[test]
    fn priority_is_lowest_level_then_highest_state_then_most_recent() {
        let mut fs = Fronts::default();
        let a = fs.insert(front([0, 1, 2, 3], 1, 0b1111)); // level 1: after every level-0 front
        let b = fs.insert(front([4, 5, 6, 7], 0, 0b0001)); // state 1
        let c = fs.insert(front([8, 9, 10, 11], 0, 0b0011)); // state 2
        let d = fs.insert(front([12, 13, 14, 15], 0, 0b0100)); // state 1, pushed after b
        for f in [a, b, c, d] {
            fs.push(f);
        }
        assert_eq!(fs.pop(), Some(c), "highest state of the lowest level");
        assert_eq!(fs.pop(), Some(d), "most recent of state 1");
        assert_eq!(fs.pop(), Some(b));
        assert_eq!(fs.pop(), Some(a), "the next level only when level 0 is empty");
        assert_eq!(fs.pop(), None);
    }

    #[test]
    fn stale_failed_and_done_entries_are_skipped() {
        let mut fs = Fronts::default();
        let a = fs.insert(front([0, 1, 2, 3], 0, 0));
        let b = fs.insert(front([1, 2, 3, 4], 0, 0));
        let c = fs.insert(front([2, 3, 4, 5], 0, 0));
        for f in [a, b, c] {
            fs.push(f);
        }
        // a is re-pushed with a higher state: its old entry is stale, the new one comes first.
        if let Some(f) = fs.get_mut(a) {
            f.state = 0b0011;
        }
        fs.push(a);
        fs.retire(c);
        if let Some(f) = fs.get_mut(b) {
            f.status = FrontStatus::Failed(crate::FailReason::Topology);
        }
        assert_eq!(fs.pop(), Some(a));
        assert_eq!(fs.pop(), None, "a's stale entry, failed b and done c are not returned");
        assert!(fs.at_node(5).is_empty(), "a retired front leaves the node index");
        assert_eq!(fs.with_edge(1, 2), vec![a, b]);
    }

    /// A seam renames a node of a front: the node index follows, in ascending front order.
    #[test]
    fn a_renamed_front_moves_in_the_node_index() {
        let mut fs = Fronts::default();
        let a = fs.insert(front([0, 1, 2, 3], 0, 0));
        let b = fs.insert(front([3, 2, 4, 5], 0, 0));
        let c = fs.insert(front([9, 8, 7, 6], 0, 0));
        // b's node 5 merges into node 6.
        fs.rename(b, [3, 2, 4, 6], 17);
        assert!(fs.at_node(5).is_empty());
        assert_eq!(fs.at_node(6), &[b, c]);
        assert_eq!(fs.at_node(3), &[a, b]);
        assert_eq!(fs.get(b).map(|f| (f.quad, f.constraint)), Some(([3, 2, 4, 6], 17)));
        assert_eq!(fs.with_nodes([6, 4, 2, 3]), Some(b));
        // And a's node 0 merges into 9, which c has: a is inserted before c there.
        fs.rename(a, [9, 1, 2, 3], 18);
        assert_eq!(fs.at_node(9), &[a, c]);
        assert!(fs.at_node(0).is_empty());
    }
}
