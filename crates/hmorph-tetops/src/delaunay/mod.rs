//! Delaunay point insertion (Bowyer-Watson): locate the point by walking, grow the cavity of tets
//! whose circumsphere holds it (exact insphere; never across a constrained face), make the cavity
//! star-shaped from the point, and fill it with the fan of new tets.
//!
//! Without constrained faces the result is the Delaunay tetrahedralization of the points (up to
//! cospherical ties, which count as outside: see `hmorph_topo::geom`). Constrained faces bound
//! cavities, which gives a constrained Delaunay mesh in the sense used by boundary recovery.

use crate::outcome::{OpKind, Refusal};
use crate::plan::Plan;
use glam::DVec3;
use hmorph_topo::geom::{insphere, orient3d};
use hmorph_topo::mesh::build::{add_box_nodes, kuhn_tets};
use hmorph_topo::mesh::*;
use hmorph_topo::{Mesh, NodeTag};

mod bulk;
mod order;

use bulk::{Bulk, Insertion};
pub use order::{brio_order, hilbert_index};

/// Where a point lies in the tet mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// Inside or on the boundary of this tet.
    Tet(TetId),
    /// Exactly at this node.
    Node(NodeId),
}

/// Finds the tet that contains `p`, walking from `start` towards it across the faces `p` lies
/// beyond. The face tried first rotates from step to step, which keeps the walk from cycling in
/// degenerate configurations; if the walk leaves the tets (a non-convex region), every tet is
/// searched.
pub fn locate(mesh: &Mesh, p: DVec3, start: TetId) -> Result<Location, Refusal> {
    match walk_to(mesh, p, start) {
        Some(found) => Ok(found),
        None => scan(mesh, p),
    }
}

/// Like [`locate`], but without the search of every tet: `Outside` as soon as the walk leaves
/// the tets (or runs too long). For callers that would skip a point outside anyway (refinement),
/// where a non-convex region makes the full search expensive and mostly useless.
pub fn locate_by_walk(mesh: &Mesh, p: DVec3, start: TetId) -> Result<Location, Refusal> {
    walk_to(mesh, p, start).ok_or(Refusal::Outside)
}

/// The walk of [`locate`]: `None` where it leaves the tets or runs too long.
fn walk_to(mesh: &Mesh, p: DVec3, start: TetId) -> Option<Location> {
    let mut t = if mesh.tet_exists(start) { start } else { mesh.tet_ids().next()? };
    let limit = 4 * mesh.tet_count() + 16;
    let mut rot = 0usize;
    'walk: for _ in 0..limit {
        rot = rot.wrapping_add(1);
        for k in 0..4 {
            let f = ((k + rot) % 4) as u8;
            let tri = mesh.tet_face(t, f).map(|n| mesh.pos(n));
            if orient3d(tri[0], tri[1], tri[2], p) > 0.0 {
                match mesh.tet(t).adj[f as usize].tet() {
                    Some(u) => {
                        t = u;
                        continue 'walk;
                    }
                    None => return None,
                }
            }
        }
        return Some(at_node(mesh, t, p));
    }
    None
}

fn at_node(mesh: &Mesh, t: TetId, p: DVec3) -> Location {
    match mesh.tet(t).v.iter().find(|&&n| mesh.pos(n) == p) {
        Some(&n) => Location::Node(n),
        None => Location::Tet(t),
    }
}

fn contains(mesh: &Mesh, t: TetId, p: DVec3) -> bool {
    (0..4u8).all(|f| {
        let tri = mesh.tet_face(t, f).map(|n| mesh.pos(n));
        orient3d(tri[0], tri[1], tri[2], p) <= 0.0
    })
}

fn scan(mesh: &Mesh, p: DVec3) -> Result<Location, Refusal> {
    mesh.tet_ids().find(|&t| contains(mesh, t, p)).map(|t| at_node(mesh, t, p)).ok_or(Refusal::Outside)
}

/// Plans the Bowyer-Watson insertion of a new node at `p`, starting the walk at `hint`.
pub fn plan_insert(mesh: &Mesh, p: DVec3, hint: TetId) -> Result<Plan, Refusal> {
    plan_insert_from(mesh, p, hint, false, usize::MAX)
}

/// [`plan_insert`] for local work: the point is found by the walk alone (no search of every
/// tet: [`Refusal::Outside`] where the walk leaves the tets) and a cavity of more than
/// `max_cavity` tets is refused with [`Refusal::CavityTooLarge`]. For callers that place a node
/// next to a known tet, such as a pyramid's apex over its quad.
pub fn plan_insert_local(mesh: &Mesh, p: DVec3, hint: TetId, max_cavity: usize) -> Result<Plan, Refusal> {
    plan_insert_from(mesh, p, hint, true, max_cavity)
}

/// The tet holding `p` (by the walk alone with `walk_only`, else [`locate`]), then its cavity.
fn plan_insert_from(mesh: &Mesh, p: DVec3, hint: TetId, walk_only: bool, max_cavity: usize) -> Result<Plan, Refusal> {
    if !p.is_finite() {
        return Err(Refusal::NotApplicable("point is not finite"));
    }
    let found = if walk_only { locate_by_walk(mesh, p, hint)? } else { locate(mesh, p, hint)? };
    let t0 = match found {
        Location::Node(n) => return Err(Refusal::Duplicate(n)),
        Location::Tet(t) => t,
    };
    plan_cavity(mesh, p, t0, max_cavity)
}

/// `region` less, repeatedly, a tet with an outside face (one whose neighbour is not in the
/// region) that `p` is not strictly behind: what is left is star-shaped from `p`, every outside
/// face seeing it, so its fan from `p` ([`Plan::fan`]) has no inverted tet there. Shrinking
/// exposes new outside faces, so it repeats until nothing changes. The tets left keep their order
/// in `region`, and they do not depend on the order the others go in: a face `p` is not behind
/// stays so, and an outside face stays outside, so a tet that goes in one order goes in every
/// order. `Err` with a tet of `keep` that would have to go. For a Delaunay cavity, and for any
/// region a caller wants to fan from a point (a pyramid's apex).
pub fn star_shaped_within(mesh: &Mesh, mut region: Vec<TetId>, keep: &[TetId], p: DVec3) -> Result<Vec<TetId>, TetId> {
    let mut inside: rustc_hash::FxHashSet<TetId> = region.iter().copied().collect();
    // Every tet is looked at once, and again only when a neighbour goes (only then can one of
    // its faces become an outside face): linear in the region, where going back to the first
    // tet after each drop was quadratic (a pyramid's last resort carves hundreds of tets).
    let mut pending: Vec<TetId> = region.iter().rev().copied().collect();
    while let Some(t) = pending.pop() {
        if !inside.contains(&t) {
            continue;
        }
        let sees_every_outside_face = (0..4u8).all(|f| {
            let outside = mesh.tet(t).adj[f as usize].tet().is_none_or(|u| !inside.contains(&u));
            if !outside {
                return true;
            }
            let tri = mesh.tet_face(t, f).map(|n| mesh.pos(n));
            orient3d(tri[0], tri[1], tri[2], p) < 0.0
        });
        if sees_every_outside_face {
            continue;
        }
        if keep.contains(&t) {
            return Err(t);
        }
        inside.remove(&t);
        for f in 0..4 {
            if let Some(u) = mesh.tet(t).adj[f].tet().filter(|u| inside.contains(u)) {
                pending.push(u);
            }
        }
    }
    region.retain(|t| inside.contains(t));
    Ok(region)
}

/// The cavity of `p` grown from `t0`, made star-shaped, and its fan; refused past `max_cavity`.
fn plan_cavity(mesh: &Mesh, p: DVec3, t0: TetId, max_cavity: usize) -> Result<Plan, Refusal> {
    let mut cavity: Vec<TetId> = vec![t0];
    let mut in_cavity: rustc_hash::FxHashSet<TetId> = rustc_hash::FxHashSet::default();
    in_cavity.insert(t0);
    let mut i = 0;
    while i < cavity.len() {
        let t = cavity[i];
        i += 1;
        for f in 0..4u8 {
            let Some(u) = mesh.tet(t).adj[f as usize].tet() else {
                continue;
            };
            if in_cavity.contains(&u) || mesh.constraint_of_triangle(mesh.tet_face(t, f)).is_some() {
                continue;
            }
            let q = mesh.tet_points(u);
            if insphere(q[0], q[1], q[2], q[3], p) > 0.0 {
                cavity.push(u);
                in_cavity.insert(u);
            }
        }
        if cavity.len() > max_cavity {
            return Err(Refusal::CavityTooLarge);
        }
    }
    let cavity = star_shaped_within(mesh, cavity, &[t0], p)
        .map_err(|_| Refusal::NotApplicable("point lies on a constrained face or the boundary of the tets"))?;
    Plan::fan(mesh, &cavity, p)
}

/// A tet mesh of the box around `points`, enlarged by `margin` times its diagonal on every side,
/// made of six Kuhn tets over eight new nodes, tagged fixed so that no transformation moves the
/// box: the starting mesh of an insertion.
/// Returns the mesh and the box's corner nodes.
pub fn enclosing_box(points: &[DVec3], margin: f64) -> (Mesh, [NodeId; 8]) {
    let (lo, hi) = bounds(points);
    let d = box_offset(lo, hi, margin);
    let mut mesh = Mesh::new();
    let c = add_box_nodes(&mut mesh, lo - DVec3::splat(d), hi + DVec3::splat(d), NodeTag::Boundary);
    for t in kuhn_tets(&mesh, c) {
        // The six Kuhn tets of a box always fit together; add_tet cannot refuse them.
        let _ = mesh.add_tet(t);
    }
    (mesh, c)
}

/// The Bowyer-Watson kernel for inserting many points: the same cavity as [`plan_insert`], but
/// with reusable buffers, tets marked by an epoch stamp instead of a set, and the fan linked
/// directly (each new tet to the tet beyond its cavity face, and to its fan neighbours through the
/// cavity's boundary edges), so an insertion allocates nothing once the buffers have grown.
#[derive(Clone, Debug, Default)]
pub struct Inserter {
    stamp: Vec<u32>,
    epoch: u32,
    cavity: Vec<TetId>,
    boundary: Vec<([NodeId; 3], FaceRef)>,
    fan: Vec<([NodeId; 2], FaceRef)>,
    drops: Vec<TetId>,
    /// The edges of the cavity's boundary faces, as sorted (low, high) pairs.
    boundary_edges: Vec<(NodeId, NodeId)>,
    max_cavity: Option<usize>,
    local_search: Option<usize>,
}

impl Inserter {
    /// An inserter that refuses, with [`Refusal::CavityTooLarge`] and the mesh unchanged, any
    /// insertion whose cavity would hold more than `n` tets: for callers that want a local
    /// change, such as a Steiner point during recovery, where tets spanning the whole model
    /// (surface points nearly on a common sphere) would otherwise all be redone.
    pub fn with_max_cavity(mut self, n: usize) -> Self {
        self.max_cavity = Some(n);
        self
    }

    /// An inserter that, where the walk towards the point leaves the tets (a region with holes,
    /// such as the tets left between hexes), searches at most `n` tets outward from the hint
    /// instead of every tet, and refuses with [`Refusal::Outside`] if none of them holds the
    /// point: for callers whose point lies near the hint (a Steiner point on a segment whose end
    /// the hint is at), where on a large model the search of every tet was most of the time.
    pub fn with_local_search(mut self, n: usize) -> Self {
        self.local_search = Some(n);
        self
    }

    fn next_epoch(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            // The stamps wrapped around: clear them so no old stamp reads as current.
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.epoch = 1;
        }
    }

    /// The tet holding `p`: the walk of [`locate`], then either the search of every tet or, with
    /// [`Inserter::with_local_search`], a breadth-first search of at most that many tets from
    /// `hint` (its marks are this epoch's stamps; the cavity takes the next epoch).
    fn locate(&mut self, mesh: &Mesh, p: DVec3, hint: TetId) -> Result<Location, Refusal> {
        if let Some(found) = walk_to(mesh, p, hint) {
            return Ok(found);
        }
        let Some(cap) = self.local_search else {
            return scan(mesh, p);
        };
        let start = if mesh.tet_exists(hint) { hint } else { return scan(mesh, p) };
        self.next_epoch();
        self.cavity.clear();
        self.cavity.push(start);
        self.mark(start, true);
        let mut i = 0;
        while i < self.cavity.len() && i < cap {
            let t = self.cavity[i];
            i += 1;
            if contains(mesh, t, p) {
                return Ok(at_node(mesh, t, p));
            }
            for f in 0..4 {
                if let Some(u) = mesh.tet(t).adj[f].tet() {
                    if !self.in_cavity(u) {
                        self.cavity.push(u);
                        self.mark(u, true);
                    }
                }
            }
        }
        Err(Refusal::Outside)
    }

    fn in_cavity(&self, t: TetId) -> bool {
        self.stamp.get(t as usize) == Some(&self.epoch)
    }

    fn mark(&mut self, t: TetId, on: bool) {
        if self.stamp.len() <= t as usize {
            self.stamp.resize(t as usize + 1, 0);
        }
        self.stamp[t as usize] = if on { self.epoch } else { 0 };
    }

    /// A cavity tet (other than `t0` where possible) at a constrained edge that no boundary face
    /// of the cavity contains, if there is one.
    fn tet_hiding_constrained_edge(&mut self, mesh: &Mesh, t0: TetId) -> Option<TetId> {
        // The boundary's edges once, sorted, instead of a scan of the boundary per constrained
        // edge: a cavity at the surface has hundreds of each. Sorted only once a constrained
        // edge turns up: most cavities (those away from the surface) have none.
        let mut sorted = false;
        for &t in &self.cavity {
            let v = mesh.tet(t).v;
            for [i, j] in TET_EDGES {
                let (a, b) = (v[i], v[j]);
                if !mesh.is_constrained_edge(a, b) {
                    continue;
                }
                if !sorted {
                    self.boundary_edges.clear();
                    for (f, _) in &self.boundary {
                        for k in 0..3 {
                            let (a, b) = (f[k], f[(k + 1) % 3]);
                            self.boundary_edges.push((a.min(b), a.max(b)));
                        }
                    }
                    self.boundary_edges.sort_unstable();
                    self.boundary_edges.dedup();
                    sorted = true;
                }
                let kept = self.boundary_edges.binary_search(&(a.min(b), a.max(b))).is_ok();
                if !kept {
                    // Prefer a tet other than the one holding the point.
                    let other = self
                        .cavity
                        .iter()
                        .copied()
                        .find(|&u| u != t0 && mesh.tet(u).v.contains(&a) && mesh.tet(u).v.contains(&b));
                    return Some(other.unwrap_or(t));
                }
            }
        }
        None
    }

    /// Inserts a node at `p` (walk from `hint`); returns it and one of the new tets. Refusals are
    /// those of [`plan_insert`]; the mesh is then unchanged.
    pub fn insert(&mut self, mesh: &mut Mesh, p: DVec3, hint: TetId) -> Result<(NodeId, TetId), Refusal> {
        self.insert_at(mesh, p, None, hint)
    }

    /// Inserts the existing node `n`, which no element uses yet (a surface node added before the
    /// tets, say); returns one of the new tets.
    pub fn insert_node(&mut self, mesh: &mut Mesh, n: NodeId, hint: TetId) -> Result<TetId, Refusal> {
        if !mesh.node_exists(n) || !mesh.star(n).is_empty() {
            return Err(Refusal::NotApplicable("the node must exist and be unused"));
        }
        self.insert_at(mesh, mesh.pos(n), Some(n), hint).map(|(_, t)| t)
    }

    fn insert_at(
        &mut self,
        mesh: &mut Mesh,
        p: DVec3,
        node: Option<NodeId>,
        hint: TetId,
    ) -> Result<(NodeId, TetId), Refusal> {
        if !p.is_finite() {
            return Err(Refusal::NotApplicable("point is not finite"));
        }
        let t0 = match self.locate(mesh, p, hint)? {
            Location::Node(n) => return Err(Refusal::Duplicate(n)),
            Location::Tet(t) => t,
        };
        self.next_epoch();
        self.cavity.clear();
        self.cavity.push(t0);
        self.mark(t0, true);
        let mut i = 0;
        while i < self.cavity.len() {
            let t = self.cavity[i];
            i += 1;
            for f in 0..4u8 {
                let Some(u) = mesh.tet(t).adj[f as usize].tet() else {
                    continue;
                };
                if self.in_cavity(u) || mesh.constraint_of_triangle(mesh.tet_face(t, f)).is_some() {
                    continue;
                }
                let q = mesh.tet_points(u);
                if insphere(q[0], q[1], q[2], q[3], p) > 0.0 {
                    self.cavity.push(u);
                    self.mark(u, true);
                }
            }
            // Nothing has changed yet; the stale marks die with the next epoch.
            if self.max_cavity.is_some_and(|m| self.cavity.len() > m) {
                return Err(Refusal::CavityTooLarge);
            }
        }
        // Star-shape from p (only constrained faces can break it), collecting the boundary. Every
        // tet with a boundary face that does not see p goes in one scan: one at a time, a large
        // cavity (points nearly on a common sphere) cost a scan per dropped tet.
        loop {
            self.boundary.clear();
            self.drops.clear();
            for &t in &self.cavity {
                for f in 0..4u8 {
                    let beyond = mesh.tet(t).adj[f as usize];
                    if beyond.tet().is_some_and(|u| self.in_cavity(u)) {
                        continue;
                    }
                    let face = mesh.tet_face(t, f);
                    let tri = face.map(|n| mesh.pos(n));
                    if orient3d(tri[0], tri[1], tri[2], p) >= 0.0 {
                        self.drops.push(t);
                        break;
                    }
                    self.boundary.push((face, beyond));
                }
            }
            // A constrained edge inside the cavity (on none of its boundary faces) would be lost:
            // give up a tet at it, so the edge stays on the boundary.
            if self.drops.is_empty() {
                if let Some(t) = self.tet_hiding_constrained_edge(mesh, t0) {
                    self.drops.push(t);
                }
            }
            if self.drops.is_empty() {
                break;
            }
            if self.drops.contains(&t0) {
                return Err(Refusal::NotApplicable("point lies on a constrained face or the boundary of the tets"));
            }
            for i in 0..self.drops.len() {
                let t = self.drops[i];
                self.mark(t, false);
            }
            let (stamp, epoch) = (&self.stamp, self.epoch);
            self.cavity.retain(|&x| stamp.get(x as usize) == Some(&epoch));
        }
        let n = node.unwrap_or_else(|| mesh.add_node(p, NodeTag::Interior));
        for &t in &self.cavity {
            let _ = mesh.remove_tet(t);
        }
        self.fan.clear();
        let mut first = NONE;
        for &([x, y, z], beyond) in &self.boundary {
            // The face (x, y, z) is outward from the cavity; the new tet (x, z, y, n) is positive
            // because n is strictly behind it, and its face 3 is (x, y, z) again.
            let Ok(t) = mesh.add_tet_unlinked([x, z, y, n]) else {
                return Err(Refusal::NotApplicable("mesh capacity"));
            };
            if first == NONE {
                first = t;
            }
            mesh.link_faces(FaceRef::new(t, 3), beyond);
            // Face i (< 3) holds n and the boundary edge opposite v[i].
            let v = [x, z, y];
            for i in 0..3usize {
                let e = edge_key(v[(i + 1) % 3], v[(i + 2) % 3]);
                let here = FaceRef::new(t, i as u8);
                match self.fan.iter().position(|x| x.0 == e) {
                    Some(k) => {
                        let (_, other) = self.fan.swap_remove(k);
                        mesh.link_faces(here, other);
                    }
                    None => self.fan.push((e, here)),
                }
            }
        }
        Ok((n, first))
    }
}

/// The Delaunay tetrahedralization of the existing, unused nodes `nodes` (their ids are kept),
/// inside an enclosing box of eight new fixed nodes added after them (`margin` as in
/// [`enclosing_box`]). Returns the box's corner nodes and how many of `nodes` were inserted
/// (exact duplicates, nodes that do not exist or are used by an element, and repeats are
/// skipped). The mesh must have no tets yet. Built by the flat-array bulk builder and written into
/// the mesh at the end: the same tets as inserting the nodes one by one with an [`Inserter`] in
/// [`brio_order`], up to slot order.
pub fn delaunay_of_nodes(mesh: &mut Mesh, nodes: &[NodeId], margin: f64) -> Result<([NodeId; 8], usize), Refusal> {
    if mesh.tet_count() > 0 {
        return Err(Refusal::NotApplicable("the mesh already has tets"));
    }
    let usable = |mesh: &Mesh, n: NodeId| mesh.node_exists(n) && mesh.star(n).is_empty();
    let points: Vec<DVec3> = nodes.iter().map(|&n| if usable(mesh, n) { mesh.pos(n) } else { DVec3::NAN }).collect();
    let (lo, hi) = bounds(&points);
    let d = box_offset(lo, hi, margin);
    let c = add_box_nodes(mesh, lo - DVec3::splat(d), hi + DVec3::splat(d), NodeTag::Boundary);
    for t in kuhn_tets(mesh, c) {
        mesh.add_tet(t).map_err(|_| Refusal::NotApplicable("enclosing box"))?;
    }
    let (mut builder, imported) = Bulk::from_mesh(mesh);
    let mut done = vec![false; mesh.node_slots()];
    let mut inserted = 0;
    for i in brio_order(&points) {
        let n = nodes[i];
        if !points[i].is_finite() || done[n as usize] {
            continue;
        }
        if let Insertion::Inserted(_) = builder.insert(points[i], n) {
            done[n as usize] = true;
            inserted += 1;
        }
    }
    builder.write_into(mesh, &imported)?;
    Ok((c, inserted))
}

/// How far the enclosing box reaches beyond the bounds `lo..hi`: `margin` (at least 0.01) times
/// their diagonal, or, for a single position, times its own scale (at least 1), so that the box
/// never collapses onto the points.
fn box_offset(lo: DVec3, hi: DVec3, margin: f64) -> f64 {
    let size = (hi - lo).length();
    let size = if size > 0.0 { size } else { lo.abs().max_element().max(1.0) };
    size * margin.max(0.01)
}

fn bounds(points: &[DVec3]) -> (DVec3, DVec3) {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if !lo.is_finite() || !hi.is_finite() {
        (DVec3::ZERO, DVec3::ONE)
    } else {
        (lo, hi)
    }
}

/// Inserts `points` one by one in a Hilbert-curve order with biased randomised rounds (BRIO,
/// Amenta, Choi & Rote 2003), which keeps walks short and the cavities small. Returns the node of
/// each point in input order (`None` where the insertion was refused: a duplicate, a point outside
/// the tets, or on a constrained face) and what was applied. New nodes are interior and numbered
/// in insertion order.
///
/// A mesh without constrained faces and with no more tets than points (the [`enclosing_box`],
/// say) is built by the flat-array bulk builder, whose tets replace the mesh's at the end (tet ids
/// change; the tets are those the [`Inserter`] would make, up to slot order); otherwise the
/// [`Inserter`] works on the mesh directly.
pub fn insert_points(mesh: &mut Mesh, points: &[DVec3], counters: &mut crate::Counters) -> Vec<Option<NodeId>> {
    let order = brio_order(points);
    if mesh.constraint_ids().next().is_none() && points.len() >= mesh.tet_count() {
        if let Some(nodes) = insert_points_bulk(mesh, points, &order, counters) {
            return nodes;
        }
    }
    let mut nodes = vec![None; points.len()];
    let mut hint = mesh.tet_ids().next().unwrap_or(0);
    let mut kernel = Inserter::default();
    for i in order {
        if let Ok((n, t)) = kernel.insert(mesh, points[i], hint) {
            counters.record(OpKind::Insert);
            nodes[i] = Some(n);
            hint = t;
        }
    }
    nodes
}

/// [`insert_points`] by the bulk builder; `None`, with the mesh unchanged, if the result cannot be
/// written into the mesh (too many tets).
fn insert_points_bulk(
    mesh: &mut Mesh,
    points: &[DVec3],
    order: &[usize],
    counters: &mut crate::Counters,
) -> Option<Vec<Option<NodeId>>> {
    let (mut builder, imported) = Bulk::from_mesh(mesh);
    let mut made = Vec::new();
    for &i in order {
        if let Insertion::Inserted(v) = builder.insert(points[i], NONE) {
            made.push((i, v));
        }
    }
    if mesh.tet_slots() + builder.tet_count() > ElemRef::MAX_SLOT as usize {
        return None;
    }
    // Nodes in insertion order, as the Inserter numbers them.
    let mut nodes = vec![None; points.len()];
    for &(i, v) in &made {
        let n = mesh.add_node(points[i], NodeTag::Interior);
        builder.set_node(v, n);
        nodes[i] = Some(n);
    }
    if builder.write_into(mesh, &imported).is_err() {
        // Not reached (write_into refuses only what was checked above, before changing
        // anything), but if it were, the mesh is left as it was.
        for &(i, _) in made.iter().rev() {
            if let Some(n) = nodes[i] {
                let _ = mesh.remove_node(n);
            }
        }
        return None;
    }
    for _ in &made {
        counters.record(OpKind::Insert);
    }
    Some(nodes)
}
