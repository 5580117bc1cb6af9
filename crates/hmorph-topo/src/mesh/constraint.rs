//! Constrained faces: the triangles that flips must not destroy, grouped by the quad they belong
//! to, so that a quad's diagonal may flip (swap22) while the quad itself stays.

use super::elements::{edge_key, tri_key, NodeId};
use crate::geom::Diagonal;
use crate::surface::Face;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

/// Id of a constrained face.
pub type ConstraintId = u32;

/// Why a face is constrained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ConstraintKind {
    /// A face of the input surface.
    Boundary,
    /// A front quad inside the volume (the face of a hex that still faces tets).
    Front,
}

/// A constrained triangle or quad. For a quad, `diagonal` says which two triangles currently
/// stand for it in the tet mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConstrainedFace {
    /// The face's nodes, oriented: for a boundary face outward, for a front quad towards the
    /// tets it faces (its right-hand normal points into the tets).
    pub face: Face,
    /// The diagonal of a quad (ignored for a triangle).
    pub diagonal: Diagonal,
    /// Boundary or front.
    pub kind: ConstraintKind,
}

impl ConstrainedFace {
    /// The triangles that stand for this face in the tet mesh (one or two), oriented like it.
    pub fn triangles(&self) -> ([NodeId; 3], Option<[NodeId; 3]>) {
        match self.face {
            Face::Tri(t) => (t, None),
            Face::Quad(q) => {
                let [a, b] = self.diagonal.triangles(q);
                (a, Some(b))
            }
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "ConstraintsData", into = "ConstraintsData")]
pub(crate) struct Constraints {
    pub(crate) faces: Vec<ConstrainedFace>,
    pub(crate) alive: Vec<bool>,
    pub(crate) free: Vec<ConstraintId>,
    /// Sorted triangle -> the constrained face it currently stands for.
    pub(crate) by_triangle: FxHashMap<[NodeId; 3], ConstraintId>,
    /// Sorted edge -> how many constrained triangles use it.
    pub(crate) edges: FxHashMap<[NodeId; 2], u32>,
    /// Sorted current diagonal of each constrained quad -> the quad.
    pub(crate) diagonals: FxHashMap<[NodeId; 2], ConstraintId>,
    /// Per node, how many constrained triangles use it.
    pub(crate) at_node: NodeUses,
}

/// Per node, how many constrained triangles currently use it: a node no constrained triangle
/// uses ends no constrained edge and is on no constrained triangle, so the lookups below answer
/// for it without a hash probe. Most lookups (the Delaunay kernel's and the plans' checks deep
/// inside the volume) are of such nodes. Derived from the faces like the maps, so not part of
/// the value: equal faces compare equal whatever slots the counts have grown to.
#[derive(Clone, Debug, Default)]
pub(crate) struct NodeUses(Vec<u32>);

impl PartialEq for NodeUses {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl NodeUses {
    #[inline]
    fn used(&self, n: NodeId) -> bool {
        self.0.get(n as usize).is_some_and(|&k| k > 0)
    }

    fn add(&mut self, n: NodeId, add: bool) {
        let i = n as usize;
        if self.0.len() <= i {
            self.0.resize(i + 1, 0);
        }
        if add {
            self.0[i] += 1;
        } else {
            self.0[i] = self.0[i].saturating_sub(1);
        }
    }
}

/// What [`Constraints`] saves: the faces alone. The lookup maps are derived from them and are
/// rebuilt on loading, so the saved bytes do not depend on the maps' iteration order (which
/// follows their history): equal constraints give equal bytes.
#[derive(Serialize, Deserialize)]
struct ConstraintsData {
    faces: Vec<ConstrainedFace>,
    alive: Vec<bool>,
    free: Vec<ConstraintId>,
}

impl From<Constraints> for ConstraintsData {
    fn from(c: Constraints) -> Self {
        ConstraintsData { faces: c.faces, alive: c.alive, free: c.free }
    }
}

impl From<ConstraintsData> for Constraints {
    fn from(d: ConstraintsData) -> Self {
        let mut c = Constraints { faces: d.faces, alive: d.alive, free: d.free, ..Constraints::default() };
        // A damaged file may list more live flags than faces; only faces that exist are linked.
        for id in 0..c.faces.len().min(c.alive.len()) {
            if c.alive[id] {
                c.link(id as ConstraintId, true);
            }
        }
        c
    }
}

impl Constraints {
    fn link(&mut self, id: ConstraintId, add: bool) {
        let c = self.faces[id as usize];
        let (t0, t1) = c.triangles();
        if let Face::Quad(q) = c.face {
            let d = match c.diagonal {
                Diagonal::D02 => edge_key(q[0], q[2]),
                Diagonal::D13 => edge_key(q[1], q[3]),
            };
            if add {
                self.diagonals.insert(d, id);
            } else {
                self.diagonals.remove(&d);
            }
        }
        for t in std::iter::once(t0).chain(t1) {
            if add {
                self.by_triangle.insert(tri_key(t), id);
            } else {
                self.by_triangle.remove(&tri_key(t));
            }
            for &n in &t {
                self.at_node.add(n, add);
            }
            for i in 0..3 {
                let e = edge_key(t[i], t[(i + 1) % 3]);
                if add {
                    *self.edges.entry(e).or_insert(0) += 1;
                } else if let Some(n) = self.edges.get_mut(&e) {
                    *n -= 1;
                    if *n == 0 {
                        self.edges.remove(&e);
                    }
                }
            }
        }
    }
}

impl Constraints {
    /// Flips the diagonal of live quad `id`.
    pub(crate) fn flip(&mut self, id: ConstraintId) {
        self.link(id, false);
        let f = &mut self.faces[id as usize];
        f.diagonal = f.diagonal.flipped();
        self.link(id, true);
    }

    /// Undoes the addition of `id`, which reused a slot holding `old` (`None`: a new slot).
    pub(crate) fn unadd(&mut self, id: ConstraintId, old: Option<ConstrainedFace>) {
        self.link(id, false);
        match old {
            Some(face) => {
                self.faces[id as usize] = face;
                self.alive[id as usize] = false;
                self.free.push(id);
            }
            None => {
                self.faces.pop();
                self.alive.pop();
            }
        }
    }

    /// Undoes the removal of `id`, the last freed slot.
    pub(crate) fn unremove(&mut self, id: ConstraintId) {
        self.free.pop();
        self.alive[id as usize] = true;
        self.link(id, true);
    }
}

impl super::Mesh {
    /// Constrains a face. Its triangles need not exist yet (recovery makes them exist); the
    /// validator checks that every constrained face is present in the mesh.
    pub fn add_constraint(&mut self, face: ConstrainedFace) -> ConstraintId {
        let c = &mut self.constraints;
        let (id, old) = match c.free.pop() {
            Some(id) => {
                let old = c.faces[id as usize];
                c.faces[id as usize] = face;
                c.alive[id as usize] = true;
                (id, Some(old))
            }
            None => {
                c.faces.push(face);
                c.alive.push(true);
                ((c.faces.len() - 1) as ConstraintId, None)
            }
        };
        c.link(id, true);
        self.record(|| super::journal::Undo::ConstraintAdded { id, old });
        self.touch_all(face.face.nodes());
        id
    }

    /// Removes a constraint (when a hex or pyramid consumes the face, say).
    pub fn remove_constraint(&mut self, id: ConstraintId) {
        if self.constraint_exists(id) {
            self.constraints.link(id, false);
            self.constraints.alive[id as usize] = false;
            self.constraints.free.push(id);
            self.record(|| super::journal::Undo::ConstraintRemoved { id });
            let face = self.constraints.faces[id as usize].face;
            self.touch_all(face.nodes());
        }
    }

    /// Flips the diagonal of a constrained quad: its two triangles change, the quad stays
    /// constrained. Only the record changes; swap22 changes the tets.
    pub fn flip_constraint_diagonal(&mut self, id: ConstraintId) {
        if self.constraint_exists(id) {
            self.constraints.flip(id);
            self.record(|| super::journal::Undo::DiagonalFlipped { id });
            let face = self.constraints.faces[id as usize].face;
            self.touch_all(face.nodes());
        }
    }

    /// Whether `id` is a live constraint.
    pub fn constraint_exists(&self, id: ConstraintId) -> bool {
        self.constraints.alive.get(id as usize).copied().unwrap_or(false)
    }

    /// The constrained face `id`.
    pub fn constraint(&self, id: ConstraintId) -> &ConstrainedFace {
        &self.constraints.faces[id as usize]
    }

    /// Ids of the live constraints, ascending.
    pub fn constraint_ids(&self) -> impl Iterator<Item = ConstraintId> + '_ {
        let c = &self.constraints;
        (0..c.faces.len() as ConstraintId).filter(move |&i| c.alive[i as usize])
    }

    /// The constrained face that triangle `tri` currently stands for, if any.
    pub fn constraint_of_triangle(&self, tri: [NodeId; 3]) -> Option<ConstraintId> {
        let c = &self.constraints;
        if !tri.iter().all(|&n| c.at_node.used(n)) {
            return None;
        }
        c.by_triangle.get(&tri_key(tri)).copied()
    }

    /// Whether `a-b` is an edge of a constrained triangle (a quad's edge, or its current diagonal).
    pub fn is_constrained_edge(&self, a: NodeId, b: NodeId) -> bool {
        let c = &self.constraints;
        c.at_node.used(a) && c.at_node.used(b) && c.edges.contains_key(&edge_key(a, b))
    }

    /// The quad constraint whose current diagonal is `a-b`, if any: the one edge of a
    /// constrained face that a flip (swap22) may remove.
    pub fn quad_with_diagonal(&self, a: NodeId, b: NodeId) -> Option<ConstraintId> {
        let c = &self.constraints;
        if !(c.at_node.used(a) && c.at_node.used(b)) {
            return None;
        }
        c.diagonals.get(&edge_key(a, b)).copied()
    }
}
