//! The bulk Delaunay builder: the Bowyer-Watson kernel of [`super::Inserter`] over flat arrays
//! local to the build (tets as `[u32; 4]` of local vertices, adjacency packed as `4t + f`, a free
//! list, epoch-stamped cavity marks, no per-node stars), written into the [`Mesh`] once at the end.
//!
//! It knows no constrained faces, so it serves the unconstrained builds only: a tetrahedralization
//! from scratch, or more points into a mesh without constraints. The predicates and the tie policy
//! are those of the `Inserter` (exact `insphere`, a cospherical point counts as outside; exact
//! `orient3d` for the walk and the star-shaping), so both give the same tets up to slot order.

use crate::outcome::Refusal;
use glam::DVec3;
use hmorph_topo::geom::{insphere, orient3d};
use hmorph_topo::mesh::{ElemRef, FaceRef, NodeId, TetId, NONE, TET_FACES};
use hmorph_topo::Mesh;

/// What one insertion did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Insertion {
    /// The point is now the local vertex given.
    Inserted(u32),
    /// The point coincides exactly with a vertex: nothing changed.
    Duplicate,
    /// The point is not finite, outside the tets, or on their boundary: nothing changed.
    Refused,
}

/// Above this many (tet, vertex) pairs the imported mesh is not checked for the Delaunay
/// property, and every cavity is star-shaped the slow way (see [`Bulk::trusted`]).
const TRUST_CHECK_LIMIT: usize = 1 << 16;

/// One tet: its local vertices (positive order) and, per face `f` (opposite `v[f]`), the
/// neighbour across it packed as `4u + g`, or `NONE`. Both in one 32-byte record, so a visit
/// touches one cache line.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Cell {
    v: [u32; 4],
    n: [u32; 4],
}

impl Cell {
    const FREE: Cell = Cell { v: [NONE; 4], n: [NONE; 4] };
}

impl Default for Cell {
    fn default() -> Self {
        Cell::FREE
    }
}

/// Cavity mark: in the current cavity.
const IN: u8 = 1;
/// Cavity mark: tested, outside the current cavity.
const OUT: u8 = 2;

/// The flat-array Bowyer-Watson builder.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bulk {
    /// Local vertex positions.
    pts: Vec<DVec3>,
    /// The mesh node of each local vertex (`NONE` until [`Bulk::set_node`] for new points).
    node: Vec<NodeId>,
    /// The tets; a free slot has `v[0] == NONE`.
    tets: Vec<Cell>,
    free: Vec<u32>,
    live: usize,
    /// Per tet: [`IN`] the current cavity, [`OUT`] tested and outside it, else 0. Bytes rather
    /// than epoch stamps keep the array dense in cache; every mark is cleared when the insertion
    /// ends, from the cavity and `rejected` lists.
    mark: Vec<u8>,
    cavity: Vec<u32>,
    /// The tets marked [`OUT`] in this insertion.
    rejected: Vec<u32>,
    /// The cavity's outward boundary faces `(x, y, z)` and what lies beyond each.
    boundary: Vec<[u32; 4]>,
    edges: EdgeTable,
    /// The last tet created: where the next walk starts.
    hint: u32,
    /// The tets are a weakly Delaunay tetrahedralization of their vertices whose union is convex.
    /// Then a cavity face shared with a tet outside the cavity always has the new point strictly
    /// behind it, so star-shaping needs to test only the faces on the hull. Why: the two tets'
    /// circumspheres meet in the face's circumcircle, so their power difference is an affine
    /// function vanishing exactly on the face's plane; the point has negative power for the cavity
    /// tet's sphere and non-negative for the other's, and the cavity tet's apex has zero for its
    /// own sphere and non-negative for the other's (weak Delaunay); so the point and that apex are
    /// strictly on the same side. A Bowyer-Watson insertion of a point strictly inside the hull
    /// keeps the triangulation weakly Delaunay and the hull unchanged, so this holds until a
    /// cavity has to be shrunk, which clears it for good.
    trusted: bool,
}

impl Bulk {
    /// A builder holding every live tet of `mesh` (whose constrained faces it ignores: callers
    /// use it only on meshes without any), and the ids of those tets, which
    /// [`Bulk::write_into`] replaces.
    pub(crate) fn from_mesh(mesh: &Mesh) -> (Self, Vec<TetId>) {
        let mut b = Bulk::default();
        let ids: Vec<TetId> = mesh.tet_ids().collect();
        let mut tet_map = vec![NONE; mesh.tet_slots()];
        for (k, &t) in ids.iter().enumerate() {
            tet_map[t as usize] = k as u32;
        }
        let mut local = vec![NONE; mesh.node_slots()];
        for &t in &ids {
            let tet = mesh.tet(t);
            let v = tet.v.map(|n| {
                let slot = &mut local[n as usize];
                if *slot == NONE {
                    *slot = b.pts.len() as u32;
                    b.pts.push(mesh.pos(n));
                    b.node.push(n);
                }
                *slot
            });
            let n = tet.adj.map(|a| match a.tet() {
                Some(u) => match tet_map.get(u as usize) {
                    Some(&k) if k != NONE => 4 * k + a.face() as u32,
                    _ => NONE,
                },
                None => NONE,
            });
            b.tets.push(Cell { v, n });
            b.mark.push(0);
        }
        b.live = ids.len();
        b.trusted = b.check_trust();
        (b, ids)
    }

    /// Whether the imported tets are positive, weakly Delaunay (brute force) and convex (every
    /// vertex on the inner closed side of every hull face), when that is cheap to check.
    fn check_trust(&self) -> bool {
        if self.tets.len().saturating_mul(self.pts.len()) > TRUST_CHECK_LIMIT {
            return false;
        }
        for c in &self.tets {
            let q = c.v.map(|i| self.pts[i as usize]);
            if orient3d(q[0], q[1], q[2], q[3]) <= 0.0 {
                return false;
            }
            for (k, &p) in self.pts.iter().enumerate() {
                if !c.v.contains(&(k as u32)) && insphere(q[0], q[1], q[2], q[3], p) > 0.0 {
                    return false;
                }
            }
            for (f, face) in TET_FACES.iter().enumerate() {
                if c.n[f] != NONE {
                    continue;
                }
                let [a, b, d] = face.map(|i| q[i]);
                if self.pts.iter().any(|&p| orient3d(a, b, d, p) > 0.0) {
                    return false;
                }
            }
        }
        true
    }

    /// Number of live tets.
    pub(crate) fn tet_count(&self) -> usize {
        self.live
    }

    /// Sets the mesh node of local vertex `v` (for points inserted before their node existed).
    pub(crate) fn set_node(&mut self, v: u32, n: NodeId) {
        if let Some(slot) = self.node.get_mut(v as usize) {
            *slot = n;
        }
    }

    #[inline]
    fn pt(&self, v: u32) -> DVec3 {
        self.pts[v as usize]
    }

    /// The tet holding `p`: a visibility walk from the hint (never back through the face just
    /// crossed, which `p` is strictly behind; the first face tried rotates so the walk cannot
    /// cycle), or a scan of every tet if the walk leaves the tets or runs too long.
    fn locate(&self, p: DVec3) -> Option<u32> {
        let mut t = match self.tets.get(self.hint as usize) {
            Some(c) if c.v[0] != NONE => self.hint,
            _ => self.tets.iter().position(|c| c.v[0] != NONE)? as u32,
        };
        let mut from = 4usize;
        let limit = 4 * self.live + 16;
        for step in 0..limit {
            let c = self.tets[t as usize];
            let q = c.v.map(|i| self.pt(i));
            let mut next = None;
            for k in 0..4 {
                let f = (k + step) & 3;
                if f == from {
                    continue;
                }
                let [a, b, d] = TET_FACES[f];
                if orient3d(q[a], q[b], q[d], p) > 0.0 {
                    next = Some(f);
                    break;
                }
            }
            let Some(f) = next else {
                return Some(t);
            };
            let a = c.n[f];
            if a == NONE {
                return self.scan(p);
            }
            t = a >> 2;
            from = (a & 3) as usize;
        }
        self.scan(p)
    }

    fn scan(&self, p: DVec3) -> Option<u32> {
        self.tets
            .iter()
            .position(|c| {
                c.v[0] != NONE
                    && TET_FACES.iter().all(|face| {
                        let [a, b, d] = face.map(|i| self.pt(c.v[i]));
                        orient3d(a, b, d, p) <= 0.0
                    })
            })
            .map(|t| t as u32)
    }

    /// Clears the marks this insertion set.
    fn unmark(&mut self) {
        for &t in self.cavity.iter().chain(&self.rejected) {
            self.mark[t as usize] = 0;
        }
    }

    /// Inserts `p` as a new vertex for mesh node `node` (`NONE` if the node is to be made later,
    /// see [`Bulk::set_node`]).
    pub(crate) fn insert(&mut self, p: DVec3, node: NodeId) -> Insertion {
        if !p.is_finite() || self.pts.len() >= NONE as usize {
            return Insertion::Refused;
        }
        let Some(t0) = self.locate(p) else {
            return Insertion::Refused;
        };
        if self.tets[t0 as usize].v.iter().any(|&v| self.pt(v) == p) {
            return Insertion::Duplicate;
        }
        self.cavity.clear();
        self.rejected.clear();
        self.boundary.clear();
        self.cavity.push(t0);
        self.mark[t0 as usize] = IN;
        let mut hull_faces = false;
        let mut i = 0;
        while i < self.cavity.len() {
            let t = self.cavity[i];
            i += 1;
            let c = self.tets[t as usize];
            for (f, face) in TET_FACES.iter().enumerate() {
                let a = c.n[f];
                if a != NONE {
                    let u = (a >> 2) as usize;
                    let m = self.mark[u];
                    if m == IN {
                        continue;
                    }
                    if m != OUT {
                        let q = self.tets[u].v.map(|k| self.pt(k));
                        if insphere(q[0], q[1], q[2], q[3], p) > 0.0 {
                            self.mark[u] = IN;
                            self.cavity.push(u as u32);
                            continue;
                        }
                        self.mark[u] = OUT;
                        self.rejected.push(u as u32);
                    }
                } else {
                    hull_faces = true;
                }
                let [x, y, z] = face.map(|k| c.v[k]);
                self.boundary.push([x, y, z, a]);
            }
        }
        if (!self.trusted || hull_faces) && !self.star_shaped(p) && !self.shrink(p, t0) {
            self.unmark();
            return Insertion::Refused;
        }
        self.unmark();
        self.fill(p, node)
    }

    /// Whether `p` is strictly behind every boundary face that needs testing (all of them, or
    /// only those on the hull while the builder is trusted).
    fn star_shaped(&self, p: DVec3) -> bool {
        self.boundary.iter().all(|&[x, y, z, beyond]| {
            (self.trusted && beyond != NONE) || orient3d(self.pt(x), self.pt(y), self.pt(z), p) < 0.0
        })
    }

    /// Shrinks the cavity until it is star-shaped from `p`, exactly as the `Inserter` does (drop
    /// the first cavity tet with a boundary face `p` is not strictly behind, in cavity order, and
    /// look again), recollecting the boundary. False if `t0` would go.
    fn shrink(&mut self, p: DVec3, t0: u32) -> bool {
        loop {
            self.boundary.clear();
            let mut drop = None;
            'scan: for &t in &self.cavity {
                let c = self.tets[t as usize];
                for (f, face) in TET_FACES.iter().enumerate() {
                    let a = c.n[f];
                    if a != NONE && self.mark[(a >> 2) as usize] == IN {
                        continue;
                    }
                    let [x, y, z] = face.map(|k| c.v[k]);
                    if orient3d(self.pt(x), self.pt(y), self.pt(z), p) >= 0.0 {
                        drop = Some(t);
                        break 'scan;
                    }
                    self.boundary.push([x, y, z, a]);
                }
            }
            match drop {
                None => return true,
                Some(t) if t == t0 => return false,
                Some(t) => {
                    // The result will not be Delaunay next to the dropped tet.
                    self.trusted = false;
                    self.mark[t as usize] = OUT;
                    self.rejected.push(t);
                    self.cavity.retain(|&x| x != t);
                }
            }
        }
    }

    /// Replaces the cavity by the fan of tets from the new vertex `p` to its boundary faces.
    fn fill(&mut self, p: DVec3, node: NodeId) -> Insertion {
        let pv = self.pts.len() as u32;
        self.pts.push(p);
        self.node.push(node);
        for &t in &self.cavity {
            self.tets[t as usize] = Cell::FREE;
            self.free.push(t);
        }
        self.live -= self.cavity.len();
        self.edges.reset(self.boundary.len());
        for k in 0..self.boundary.len() {
            let [x, y, z, beyond] = self.boundary[k];
            // (x, y, z) is outward from the cavity and p strictly behind it, so (x, z, y, p) is
            // positive; its face 3 is (x, y, z) again.
            let t = match self.free.pop() {
                Some(t) => t,
                None => {
                    self.tets.push(Cell::FREE);
                    self.mark.push(0);
                    (self.tets.len() - 1) as u32
                }
            };
            let mut cell = Cell { v: [x, z, y, pv], n: [NONE, NONE, NONE, beyond] };
            if beyond != NONE {
                self.tets[(beyond >> 2) as usize].n[(beyond & 3) as usize] = 4 * t + 3;
            }
            // Face i < 3 holds p and the boundary edge opposite v[i]; its fan neighbour is the
            // other new tet on that edge.
            let v = [x, z, y];
            for (i, slot) in cell.n.iter_mut().take(3).enumerate() {
                let (a, b) = (v[(i + 1) % 3], v[(i + 2) % 3]);
                let key = if a < b { (a as u64) << 32 | b as u64 } else { (b as u64) << 32 | a as u64 };
                let here = 4 * t + i as u32;
                if let Some(other) = self.edges.pair(key, here) {
                    *slot = other;
                    self.tets[(other >> 2) as usize].n[(other & 3) as usize] = here;
                }
            }
            self.tets[t as usize] = cell;
            self.hint = t;
        }
        self.live += self.boundary.len();
        Insertion::Inserted(pv)
    }

    /// Replaces the tets `imported` (those [`Bulk::from_mesh`] read) by the builder's tets, each
    /// linked to its neighbours, over the mesh nodes of the local vertices (all set by now).
    pub(crate) fn write_into(&self, mesh: &mut Mesh, imported: &[TetId]) -> Result<(), Refusal> {
        let capacity = mesh.tet_slots() + self.live;
        if capacity > ElemRef::MAX_SLOT as usize || self.node.iter().any(|&n| !mesh.node_exists(n)) {
            return Err(Refusal::NotApplicable("mesh capacity"));
        }
        for &t in imported.iter().rev() {
            mesh.remove_tet(t).map_err(|_| Refusal::NotApplicable("imported tet vanished"))?;
        }
        // Size the tet store and every star once: growing them tet by tet costs more than the
        // insertions themselves.
        mesh.reserve_tets(self.live);
        let mut uses = vec![0u32; self.pts.len()];
        for c in self.tets.iter().filter(|c| c.v[0] != NONE) {
            for &v in &c.v {
                uses[v as usize] += 1;
            }
        }
        for (v, &k) in uses.iter().enumerate() {
            mesh.reserve_star(self.node[v], k as usize);
        }
        let mut id = vec![NONE; self.tets.len()];
        for (t, c) in self.tets.iter().enumerate() {
            if c.v[0] == NONE {
                continue;
            }
            // The nodes are live and distinct and the slot count was checked: this cannot fail.
            id[t] = mesh
                .add_tet_unlinked(c.v.map(|i| self.node[i as usize]))
                .map_err(|_| Refusal::NotApplicable("mesh capacity"))?;
        }
        for (t, c) in self.tets.iter().enumerate() {
            if id[t] == NONE {
                continue;
            }
            for (f, &a) in c.n.iter().enumerate() {
                // Each shared face once, from its lower packed side.
                if a == NONE || a < (4 * t + f) as u32 {
                    continue;
                }
                let u = id[(a >> 2) as usize];
                if u != NONE {
                    mesh.link_faces(FaceRef::new(id[t], f as u8), FaceRef::new(u, (a & 3) as u8));
                }
            }
        }
        Ok(())
    }
}

/// Pairs the fan's faces through their boundary edges: open addressing over a table of at least
/// twice as many slots as edges, each slot stamped with the insertion it belongs to, so that a
/// reset costs nothing. Every edge of a cavity boundary is on exactly two boundary faces.
#[derive(Clone, Debug, Default)]
struct EdgeTable {
    keys: Vec<u64>,
    vals: Vec<u32>,
    stamp: Vec<u32>,
    epoch: u32,
    /// log2 of the slots in use.
    bits: u32,
}

impl EdgeTable {
    /// Prepares for a boundary of `faces` faces (`3 faces / 2` edges).
    fn reset(&mut self, faces: usize) {
        let bits = (4 * faces.max(8)).next_power_of_two().trailing_zeros();
        let size = 1usize << bits;
        if self.keys.len() < size {
            self.keys.resize(size, 0);
            self.vals.resize(size, 0);
            self.stamp.resize(size, 0);
        }
        self.bits = bits;
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
    }

    /// The value stored with `key` if it is there; otherwise stores `val` with it.
    #[inline]
    fn pair(&mut self, key: u64, val: u32) -> Option<u32> {
        let mask = (1usize << self.bits) - 1;
        let mut h = (key.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (64 - self.bits)) as usize;
        loop {
            if self.stamp[h] != self.epoch {
                self.stamp[h] = self.epoch;
                self.keys[h] = key;
                self.vals[h] = val;
                return None;
            }
            if self.keys[h] == key {
                return Some(self.vals[h]);
            }
            h = (h + 1) & mask;
        }
    }
}
