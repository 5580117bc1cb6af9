//! The mixed mesh store: nodes, tets with face adjacency, hexes, pyramids, the constrained faces,
//! and per-node stars, so that the local questions of Table 1 and of the front are answered by
//! looking at one node's star rather than the whole mesh.
//!
//! Elements live in flat `Vec`s; removal frees a slot that the next addition of that kind reuses
//! (last freed, first reused), so ids stay small and the order of operations alone decides them,
//! which keeps runs deterministic. [`Mesh::to_volume`] compacts the live elements for output.

pub mod build;
mod changes;
mod constraint;
mod elements;
mod held;
mod journal;
mod shell;

pub use changes::Epoch;
pub use constraint::{ConstrainedFace, ConstraintId, ConstraintKind};
pub use elements::*;
pub use held::HeldPlanes;
pub use journal::Checkpoint;
pub use shell::Shell;

use crate::geom::orient3d;
use crate::surface::Face;
use crate::volume::{Cell, VolumeMesh};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Why the store refused an operation. Refusals leave the mesh unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A node id does not name a live node.
    #[error("node {0} does not exist")]
    NoSuchNode(NodeId),
    /// An element would repeat a node.
    #[error("element repeats node {0}")]
    RepeatedNode(NodeId),
    /// A tet would share a face with two tets on one side, or with a third tet.
    #[error("face {0:?} already has a tet on that side")]
    FaceTaken([NodeId; 3]),
    /// The slot does not hold a live element.
    #[error("no live element in slot {0}")]
    NoSuchElement(u32),
    /// More elements than an [`ElemRef`] can address.
    #[error("too many elements")]
    Capacity,
}

/// What the mesh must match to be the mesh of a given input surface: the faces (in mesh node
/// ids), the original positions of their nodes, and the volume they enclose.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BoundaryRecord {
    /// The input faces, outward, by mesh node id.
    pub faces: Vec<Face>,
    /// The input nodes and their positions, which must never change.
    pub nodes: Vec<(NodeId, DVec3)>,
    /// The volume the input surface encloses.
    pub enclosed_volume: f64,
}

/// The mixed hex/pyramid/tet mesh.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Mesh {
    nodes: Vec<Node>,
    node_alive: Vec<bool>,
    free_nodes: Vec<NodeId>,
    /// Every live element incident to each node, in insertion order.
    stars: Vec<Vec<ElemRef>>,
    tets: Vec<Tet>,
    free_tets: Vec<TetId>,
    hexes: Vec<Hex>,
    free_hexes: Vec<HexId>,
    pyramids: Vec<Pyramid>,
    free_pyramids: Vec<PyramidId>,
    pub(crate) constraints: constraint::Constraints,
    boundary: Option<BoundaryRecord>,
    live_tets: usize,
    live_hexes: usize,
    live_pyramids: usize,
    /// Inverses of the changes made since the outermost open checkpoint (see `journal`).
    #[serde(skip)]
    journal: Vec<journal::Undo>,
    #[serde(skip)]
    journal_depth: u32,
    /// Per node, the epoch of its last change (see `changes`); not part of the mesh's value.
    #[serde(skip)]
    stamps: Vec<u64>,
    #[serde(skip)]
    clock: u64,
}

impl Mesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    // ---- nodes ----------------------------------------------------------------------------

    /// Adds a node and returns its id (a freed id is reused first).
    pub fn add_node(&mut self, pos: DVec3, tag: NodeTag) -> NodeId {
        let node = Node { pos, tag };
        if let Some(n) = self.free_nodes.pop() {
            let old = self.nodes[n as usize];
            self.record(|| journal::Undo::NodeAdded { n, old: Some(old) });
            self.nodes[n as usize] = node;
            self.node_alive[n as usize] = true;
            self.touch(n);
            n
        } else {
            self.nodes.push(node);
            self.node_alive.push(true);
            self.stars.push(Vec::new());
            let n = (self.nodes.len() - 1) as NodeId;
            self.record(|| journal::Undo::NodeAdded { n, old: None });
            self.touch(n);
            n
        }
    }

    /// Removes a node that no element uses. Refused for a node still in use.
    pub fn remove_node(&mut self, n: NodeId) -> Result<(), MeshError> {
        if !self.node_exists(n) {
            return Err(MeshError::NoSuchNode(n));
        }
        if !self.stars[n as usize].is_empty() {
            return Err(MeshError::NoSuchElement(n));
        }
        self.node_alive[n as usize] = false;
        self.free_nodes.push(n);
        self.record(|| journal::Undo::NodeRemoved);
        Ok(())
    }

    /// Whether `n` is a live node.
    #[inline]
    pub fn node_exists(&self, n: NodeId) -> bool {
        self.node_alive.get(n as usize).copied().unwrap_or(false)
    }

    /// The node `n`. Panics if `n` was never allocated.
    #[inline]
    pub fn node(&self, n: NodeId) -> &Node {
        &self.nodes[n as usize]
    }

    /// Position of node `n`.
    #[inline]
    pub fn pos(&self, n: NodeId) -> DVec3 {
        self.nodes[n as usize].pos
    }

    /// Moves node `n` without any check. Callers that must keep the mesh valid go through the
    /// relocation of `hmorph-tetops`, which checks every incident element.
    #[inline]
    pub fn set_pos(&mut self, n: NodeId, p: DVec3) {
        let from = self.nodes[n as usize].pos;
        self.record(|| journal::Undo::Moved { n, from });
        self.nodes[n as usize].pos = p;
        self.touch(n);
    }

    /// Pins interior node `n` (tag [`NodeTag::Pinned`]): from now on every transformation
    /// leaves it where it is (only the front's flattening and local smoothing move it, within
    /// the planes of the planar hex faces at it, see [`HeldPlanes`]). A boundary node stays a
    /// boundary node. Undone by a rollback like every other change.
    pub fn pin_node(&mut self, n: NodeId) {
        let old = self.nodes[n as usize].tag;
        if old != NodeTag::Interior {
            return;
        }
        self.record(|| journal::Undo::Retagged { n, old });
        self.nodes[n as usize].tag = NodeTag::Pinned;
        self.touch(n);
    }

    /// Unpins pinned node `n` (back to [`NodeTag::Interior`]), so that a caller that keeps the
    /// faces it was pinned for planar may move it and pin it again; any other node is left as it
    /// is. Undone by a rollback like every other change.
    pub fn unpin_node(&mut self, n: NodeId) {
        let old = self.nodes[n as usize].tag;
        if old != NodeTag::Pinned {
            return;
        }
        self.record(|| journal::Undo::Retagged { n, old });
        self.nodes[n as usize].tag = NodeTag::Interior;
        self.touch(n);
    }

    /// Number of node slots (live or free); node ids are below this.
    #[inline]
    pub fn node_slots(&self) -> usize {
        self.nodes.len()
    }

    /// Number of live nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len() - self.free_nodes.len()
    }

    /// Ids of the live nodes, ascending.
    pub fn node_ids(&self) -> impl Iterator<Item = NodeId> + '_ {
        (0..self.nodes.len() as NodeId).filter(|&n| self.node_alive[n as usize])
    }

    /// Every live element that uses node `n` (its star).
    #[inline]
    pub fn star(&self, n: NodeId) -> &[ElemRef] {
        &self.stars[n as usize]
    }

    /// The tets in the star of `n`.
    pub fn tets_around(&self, n: NodeId) -> impl Iterator<Item = TetId> + '_ {
        self.stars[n as usize].iter().filter_map(|e| e.as_tet())
    }

    /// The tets at any of `nodes` or at a node one tet away from them (the tets a local change
    /// at those nodes can reach), ascending and distinct.
    pub fn tets_near(&self, nodes: &[NodeId]) -> Vec<TetId> {
        let mut ring: Vec<NodeId> = nodes.to_vec();
        ring.extend(nodes.iter().flat_map(|&n| self.tets_around(n)).flat_map(|t| self.tets[t as usize].v));
        ring.sort_unstable();
        ring.dedup();
        let mut tets: Vec<TetId> = ring.iter().flat_map(|&n| self.tets_around(n)).collect();
        tets.sort_unstable();
        tets.dedup();
        tets
    }

    // ---- tets -----------------------------------------------------------------------------

    /// Number of tet slots (live or free).
    #[inline]
    pub fn tet_slots(&self) -> usize {
        self.tets.len()
    }

    /// Number of live tets.
    #[inline]
    pub fn tet_count(&self) -> usize {
        self.live_tets
    }

    /// Whether slot `t` holds a live tet.
    #[inline]
    pub fn tet_exists(&self, t: TetId) -> bool {
        self.tets.get(t as usize).is_some_and(|t| t.v[0] != NONE)
    }

    /// The tet in slot `t` (free slots have `v[0] == NONE`).
    #[inline]
    pub fn tet(&self, t: TetId) -> &Tet {
        &self.tets[t as usize]
    }

    /// Ids of the live tets, ascending.
    pub fn tet_ids(&self) -> impl Iterator<Item = TetId> + '_ {
        (0..self.tets.len() as TetId).filter(|&t| self.tets[t as usize].v[0] != NONE)
    }

    /// Positions of tet `t`'s nodes.
    #[inline]
    pub fn tet_points(&self, t: TetId) -> [DVec3; 4] {
        self.tets[t as usize].v.map(|n| self.pos(n))
    }

    /// The outward triangle of face `f` of tet `t`.
    #[inline]
    pub fn tet_face(&self, t: TetId, f: u8) -> [NodeId; 3] {
        let v = self.tets[t as usize].v;
        TET_FACES[f as usize].map(|i| v[i])
    }

    /// Adds a tet and links it to the tets that share its faces. The nodes must be distinct and
    /// live; orientation is not checked here (the transformations check it exactly before they
    /// add anything, and the validator reports a non-positive tet). Refused, with the mesh
    /// unchanged, if one of its faces already has a tet on the same side or two tets.
    pub fn add_tet(&mut self, v: [NodeId; 4]) -> Result<TetId, MeshError> {
        self.check_nodes(&v)?;
        // Find each face's neighbour before changing anything, so a refusal leaves no trace.
        let mut nbr = [FaceRef::NONE; 4];
        for (f, slot) in nbr.iter_mut().enumerate() {
            let tri = TET_FACES[f].map(|i| v[i]);
            let (same, opposite) = self.tets_on_face(tri);
            if same.is_some() {
                return Err(MeshError::FaceTaken(tri));
            }
            // A tet on the opposite side is linked to nothing else across this face: had it a
            // neighbour there, that neighbour would have shown up as `same`.
            if let Some(o) = opposite {
                *slot = o;
            }
        }
        let t = self.alloc_tet()?;
        self.tets[t as usize] = Tet { v, adj: nbr };
        for (f, o) in nbr.iter().enumerate() {
            if let Some(ot) = o.tet() {
                self.set_adjacency(ot, o.face(), FaceRef::new(t, f as u8));
            }
        }
        for &n in &v {
            self.stars[n as usize].push(ElemRef::tet(t));
        }
        self.touch_all(&v);
        self.live_tets += 1;
        Ok(t)
    }

    /// Adds a tet without looking for its neighbours: every face starts open. For transformations
    /// that know the neighbours already (a cavity's outside faces, the new tets among
    /// themselves) and link them with [`Mesh::link_faces`]: the store is consistent again only once
    /// every face shared with another tet is linked, which the validator checks.
    pub fn add_tet_unlinked(&mut self, v: [NodeId; 4]) -> Result<TetId, MeshError> {
        self.check_nodes(&v)?;
        let t = self.alloc_tet()?;
        self.tets[t as usize] = Tet { v, adj: [FaceRef::NONE; 4] };
        for &n in &v {
            self.stars[n as usize].push(ElemRef::tet(t));
        }
        self.touch_all(&v);
        self.live_tets += 1;
        Ok(t)
    }

    /// Reserves room for at least `additional` more tets, so that a bulk build adding many tets
    /// does not regrow the store on the way. Changes nothing else.
    pub fn reserve_tets(&mut self, additional: usize) {
        self.tets.reserve(additional.saturating_sub(self.free_tets.len()));
    }

    /// Reserves room for at least `additional` more elements in the star of node `n` (nothing
    /// for an id never allocated), so that a bulk build does not regrow each star many times.
    /// Changes nothing else.
    pub fn reserve_star(&mut self, n: NodeId, additional: usize) {
        if let Some(s) = self.stars.get_mut(n as usize) {
            s.reserve(additional);
        }
    }

    /// Links two tet faces as neighbours (either may be [`FaceRef::NONE`], which opens the other).
    pub fn link_faces(&mut self, a: FaceRef, b: FaceRef) {
        if let Some(t) = a.tet() {
            self.set_adjacency(t, a.face(), b);
        }
        if let Some(t) = b.tet() {
            self.set_adjacency(t, b.face(), a);
        }
    }

    /// A slot for a new tet: the last freed, or a new one. Journaled.
    fn alloc_tet(&mut self) -> Result<TetId, MeshError> {
        let (t, fresh) = match self.free_tets.pop() {
            Some(t) => (t, false),
            None => {
                if self.tets.len() as u32 > ElemRef::MAX_SLOT {
                    return Err(MeshError::Capacity);
                }
                self.tets.push(Tet { v: [NONE; 4], adj: [FaceRef::NONE; 4] });
                ((self.tets.len() - 1) as TetId, true)
            }
        };
        self.record(|| journal::Undo::TetAdded { t, fresh });
        Ok(t)
    }

    /// Sets the neighbour across face `f` of tet `t`. Journaled.
    #[inline]
    fn set_adjacency(&mut self, t: TetId, f: u8, to: FaceRef) {
        let old = self.tets[t as usize].adj[f as usize];
        self.record(|| journal::Undo::Adjacency { t, f, old });
        self.tets[t as usize].adj[f as usize] = to;
    }

    /// Removes tet `t`, unlinking its neighbours (their faces become open).
    pub fn remove_tet(&mut self, t: TetId) -> Result<Tet, MeshError> {
        if !self.tet_exists(t) {
            return Err(MeshError::NoSuchElement(t));
        }
        let tet = self.tets[t as usize];
        for o in tet.adj {
            if let Some(ot) = o.tet() {
                self.set_adjacency(ot, o.face(), FaceRef::NONE);
            }
        }
        let mut at = [0u32; 4];
        for (i, &n) in tet.v.iter().enumerate() {
            at[i] = remove_from_star(&mut self.stars[n as usize], ElemRef::tet(t));
        }
        self.tets[t as usize] = Tet { v: [NONE; 4], adj: [FaceRef::NONE; 4] };
        self.free_tets.push(t);
        self.touch_all(&tet.v);
        self.live_tets -= 1;
        self.record(|| journal::Undo::TetRemoved { t, tet, at });
        Ok(tet)
    }

    /// The tets on the two sides of triangle `tri`: first the one whose outward face is `tri`
    /// with the same orientation (the tet behind `tri`, on the side opposite its right-hand
    /// normal), then the one on the side its right-hand normal points to. Each comes with the
    /// local face index.
    pub fn tets_on_face(&self, tri: [NodeId; 3]) -> (Option<FaceRef>, Option<FaceRef>) {
        let mut same = None;
        let mut opposite = None;
        let [a, b, c] = tri;
        // Every tet on the triangle is in the star of each of its nodes: the smallest is read.
        let (la, lb, lc) = (self.stars[a as usize].len(), self.stars[b as usize].len(), self.stars[c as usize].len());
        let n = if lb < la && lb <= lc {
            b
        } else if lc < la && lc < lb {
            c
        } else {
            a
        };
        for t in self.tets_around(n) {
            let v = self.tets[t as usize].v;
            if !(v.contains(&a) && v.contains(&b) && v.contains(&c)) {
                continue;
            }
            // The face of t made of a, b, c is opposite the node that is none of them.
            let Some(f) = (0..4).find(|&i| v[i] != a && v[i] != b && v[i] != c) else {
                continue;
            };
            let face = TET_FACES[f].map(|i| v[i]);
            if tri_key(face) != tri_key(tri) {
                continue;
            }
            let r = FaceRef::new(t, f as u8);
            if same_cycle3(face, tri) {
                same = Some(r);
            } else {
                opposite = Some(r);
            }
        }
        (same, opposite)
    }

    /// The tet with face `tri` on the side `tri`'s right-hand normal points to, if any.
    pub fn tet_in_front_of(&self, tri: [NodeId; 3]) -> Option<FaceRef> {
        self.tets_on_face(tri).1
    }

    /// Whether `tri` is a face of some tet.
    pub fn triangle_exists(&self, tri: [NodeId; 3]) -> bool {
        let (a, b) = self.tets_on_face(tri);
        a.is_some() || b.is_some()
    }

    /// Whether `a-b` is an edge of some tet.
    pub fn tet_edge_exists(&self, a: NodeId, b: NodeId) -> bool {
        // The answer is the same from either end; the smaller star is read.
        let (x, y) = if self.stars[b as usize].len() < self.stars[a as usize].len() { (b, a) } else { (a, b) };
        self.tets_around(x).any(|t| self.tets[t as usize].v.contains(&y))
    }

    /// A tet that has edge `a-b`, if any.
    pub fn tet_with_edge(&self, a: NodeId, b: NodeId) -> Option<TetId> {
        self.tets_around(a).find(|&t| self.tets[t as usize].v.contains(&b))
    }

    /// Exact orientation of tet `t` (positive for a valid tet).
    #[inline]
    pub fn tet_orientation(&self, t: TetId) -> f64 {
        let [a, b, c, d] = self.tet_points(t);
        orient3d(a, b, c, d)
    }

    // ---- hexes and pyramids ---------------------------------------------------------------

    /// Adds a hex (VTK order) at front level `level`. Orientation is the caller's to ensure.
    pub fn add_hex(&mut self, v: [NodeId; 8], level: u32) -> Result<HexId, MeshError> {
        self.check_nodes(&v)?;
        let (h, fresh) = alloc(&mut self.hexes, &mut self.free_hexes, Hex { v, level })?;
        self.record(|| journal::Undo::HexAdded { h, fresh });
        for &n in &v {
            self.stars[n as usize].push(ElemRef::hex(h));
        }
        self.touch_all(&v);
        self.live_hexes += 1;
        Ok(h)
    }

    /// Removes hex `h`.
    pub fn remove_hex(&mut self, h: HexId) -> Result<Hex, MeshError> {
        let hex = *self.hexes.get(h as usize).filter(|x| x.v[0] != NONE).ok_or(MeshError::NoSuchElement(h))?;
        let mut at = [0u32; 8];
        for (i, &n) in hex.v.iter().enumerate() {
            at[i] = remove_from_star(&mut self.stars[n as usize], ElemRef::hex(h));
        }
        self.hexes[h as usize].v = [NONE; 8];
        self.free_hexes.push(h);
        self.touch_all(&hex.v);
        self.live_hexes -= 1;
        self.record(|| journal::Undo::HexRemoved { h, hex, at });
        Ok(hex)
    }

    /// Adds a pyramid (base `0123`, apex `4`).
    pub fn add_pyramid(&mut self, v: [NodeId; 5]) -> Result<PyramidId, MeshError> {
        self.check_nodes(&v)?;
        let (p, fresh) = alloc(&mut self.pyramids, &mut self.free_pyramids, Pyramid { v })?;
        self.record(|| journal::Undo::PyramidAdded { p, fresh });
        for &n in &v {
            self.stars[n as usize].push(ElemRef::pyramid(p));
        }
        self.touch_all(&v);
        self.live_pyramids += 1;
        Ok(p)
    }

    /// Removes pyramid `p`.
    pub fn remove_pyramid(&mut self, p: PyramidId) -> Result<Pyramid, MeshError> {
        let pyr = *self.pyramids.get(p as usize).filter(|x| x.v[0] != NONE).ok_or(MeshError::NoSuchElement(p))?;
        let mut at = [0u32; 5];
        for (i, &n) in pyr.v.iter().enumerate() {
            at[i] = remove_from_star(&mut self.stars[n as usize], ElemRef::pyramid(p));
        }
        self.pyramids[p as usize].v = [NONE; 5];
        self.free_pyramids.push(p);
        self.touch_all(&pyr.v);
        self.live_pyramids -= 1;
        self.record(|| journal::Undo::PyramidRemoved { p, pyr, at });
        Ok(pyr)
    }

    /// Number of live hexes.
    #[inline]
    pub fn hex_count(&self) -> usize {
        self.live_hexes
    }

    /// Number of live pyramids.
    #[inline]
    pub fn pyramid_count(&self) -> usize {
        self.live_pyramids
    }

    /// The hex in slot `h`.
    #[inline]
    pub fn hex(&self, h: HexId) -> &Hex {
        &self.hexes[h as usize]
    }

    /// The pyramid in slot `p`.
    #[inline]
    pub fn pyramid(&self, p: PyramidId) -> &Pyramid {
        &self.pyramids[p as usize]
    }

    /// Ids of the live hexes, ascending.
    pub fn hex_ids(&self) -> impl Iterator<Item = HexId> + '_ {
        (0..self.hexes.len() as HexId).filter(|&h| self.hexes[h as usize].v[0] != NONE)
    }

    /// Ids of the live pyramids, ascending.
    pub fn pyramid_ids(&self) -> impl Iterator<Item = PyramidId> + '_ {
        (0..self.pyramids.len() as PyramidId).filter(|&p| self.pyramids[p as usize].v[0] != NONE)
    }

    /// The nodes of any live element.
    pub fn elem_nodes(&self, e: ElemRef) -> &[NodeId] {
        match e.kind() {
            ElemKind::Tet => &self.tets[e.slot() as usize].v,
            ElemKind::Hex => &self.hexes[e.slot() as usize].v,
            ElemKind::Pyramid => &self.pyramids[e.slot() as usize].v,
        }
    }

    // ---- boundary record ------------------------------------------------------------------

    /// Records the input surface this mesh must keep (see [`BoundaryRecord`]); the validator
    /// then checks the boundary, the fixed nodes and the volume against it.
    pub fn set_boundary(&mut self, record: BoundaryRecord) {
        if self.journal_depth > 0 {
            let old = self.boundary.take().map(Box::new);
            self.record(|| journal::Undo::Boundary { old });
        }
        self.boundary = Some(record);
    }

    /// The recorded input surface, if any.
    pub fn boundary(&self) -> Option<&BoundaryRecord> {
        self.boundary.as_ref()
    }

    /// Adds `dv` to the recorded enclosed volume: for a stage that changes a warped quad's
    /// diagonal, and with it the volume the boundary encloses. Nothing without a record.
    pub fn add_enclosed_volume(&mut self, dv: f64) {
        if let Some(old) = self.boundary.as_ref().map(|r| r.enclosed_volume) {
            self.record(|| journal::Undo::EnclosedVolume { old });
        }
        if let Some(r) = self.boundary.as_mut() {
            r.enclosed_volume += dv;
        }
    }

    // ---- conversion -----------------------------------------------------------------------

    /// Builds a mesh from a flat volume mesh: every node interior, tet adjacency linked. Tets that
    /// would put two tets on one side of a face are refused with [`MeshError::FaceTaken`].
    pub fn from_volume(vol: &VolumeMesh) -> Result<Mesh, MeshError> {
        let mut m = Mesh::new();
        for &p in &vol.points {
            m.add_node(p, NodeTag::Interior);
        }
        for (i, c) in vol.cells.iter().enumerate() {
            match *c {
                Cell::Tet(v) => {
                    m.add_tet(v)?;
                }
                Cell::Pyramid(v) => {
                    m.add_pyramid(v)?;
                }
                Cell::Hex(v) => {
                    let level = vol.levels.as_ref().and_then(|l| l.get(i)).map_or(0, |&l| l.max(0) as u32);
                    m.add_hex(v, level)?;
                }
            }
        }
        Ok(m)
    }

    /// The live elements in flat form: hexes, then pyramids, then tets, each in slot order, over
    /// the live nodes renumbered in id order. Hex levels are kept (`-1` for other kinds).
    pub fn to_volume(&self) -> VolumeMesh {
        let mut new_id = vec![NONE; self.nodes.len()];
        let mut points = Vec::with_capacity(self.node_count());
        for n in self.node_ids() {
            new_id[n as usize] = points.len() as u32;
            points.push(self.pos(n));
        }
        let mut cells = Vec::with_capacity(self.live_hexes + self.live_pyramids + self.live_tets);
        let mut levels = Vec::with_capacity(cells.capacity());
        for h in self.hex_ids() {
            let hex = &self.hexes[h as usize];
            cells.push(Cell::Hex(hex.v.map(|n| new_id[n as usize])));
            levels.push(hex.level as i32);
        }
        for p in self.pyramid_ids() {
            cells.push(Cell::Pyramid(self.pyramids[p as usize].v.map(|n| new_id[n as usize])));
            levels.push(-1);
        }
        for t in self.tet_ids() {
            cells.push(Cell::Tet(self.tets[t as usize].v.map(|n| new_id[n as usize])));
            levels.push(-1);
        }
        let levels = (self.live_hexes > 0).then_some(levels);
        VolumeMesh { points, cells, levels }
    }

    fn check_nodes(&self, v: &[NodeId]) -> Result<(), MeshError> {
        for (i, &n) in v.iter().enumerate() {
            if !self.node_exists(n) {
                return Err(MeshError::NoSuchNode(n));
            }
            if v[..i].contains(&n) {
                return Err(MeshError::RepeatedNode(n));
            }
        }
        Ok(())
    }

    /// Raw access for the validator's negative tests and for transformations that rewrite
    /// adjacency themselves. Anything written here must leave the store consistent.
    #[doc(hidden)]
    pub fn tet_mut_unchecked(&mut self, t: TetId) -> &mut Tet {
        &mut self.tets[t as usize]
    }

    /// Raw access to a star, see [`Mesh::tet_mut_unchecked`].
    #[doc(hidden)]
    pub fn star_mut_unchecked(&mut self, n: NodeId) -> &mut Vec<ElemRef> {
        &mut self.stars[n as usize]
    }
}

/// A slot for `item`: the last freed (`false`) or a new one (`true`).
fn alloc<T: Copy>(v: &mut Vec<T>, free: &mut Vec<u32>, item: T) -> Result<(u32, bool), MeshError> {
    if let Some(i) = free.pop() {
        v[i as usize] = item;
        return Ok((i, false));
    }
    if v.len() as u32 > ElemRef::MAX_SLOT {
        return Err(MeshError::Capacity);
    }
    v.push(item);
    Ok(((v.len() - 1) as u32, true))
}

/// Removes `e` from `star`; returns where it stood (the journal puts it back there).
fn remove_from_star(star: &mut Vec<ElemRef>, e: ElemRef) -> u32 {
    // swap_remove reorders the star, but only as a function of the operations applied, so runs
    // stay deterministic.
    match star.iter().position(|&x| x == e) {
        Some(i) => {
            star.swap_remove(i);
            i as u32
        }
        None => star.len() as u32,
    }
}
