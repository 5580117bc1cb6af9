//! Checkpoints: a mesh can be returned exactly to an earlier state without copying it.
//!
//! Recovery tries flips, perturbations and Steiner points and must leave the mesh as it was when
//! it fails; the front tries a proto-hex and may have to give it up. Cloning the whole store for
//! that costs time in the size of the mesh for work that touches a dozen tets, so instead every
//! change the store makes while a checkpoint is open is written to a journal of its inverse, and
//! [`Mesh::rollback`] plays the journal backwards. The undo is exact: the same slots, the same free
//! lists, the same order of each star, so what follows a rollback is what would have followed
//! had the attempt never been made, and runs stay deterministic.
//!
//! Only the store's own methods are journaled; `tet_mut_unchecked` and `star_mut_unchecked` are
//! not, and must not be used while a checkpoint is open.

use super::constraint::{ConstrainedFace, ConstraintId};
use super::elements::*;
use super::{BoundaryRecord, Mesh};
use glam::DVec3;

/// The inverse of one change to the store.
#[derive(Clone, Debug)]
pub(crate) enum Undo {
    /// A node was added; `old` is what the reused slot held (`None`: a new slot).
    NodeAdded { n: NodeId, old: Option<Node> },
    /// A node was removed (its slot went to the free list).
    NodeRemoved,
    /// A node moved from `from`.
    Moved { n: NodeId, from: DVec3 },
    /// A node's tag was `old`.
    Retagged { n: NodeId, old: NodeTag },
    /// A tet was added in slot `t` (`fresh`: a new slot, else the last freed one).
    TetAdded { t: TetId, fresh: bool },
    /// Tet `tet` was removed from slot `t`; `at[i]` is where it stood in the star of `tet.v[i]`.
    TetRemoved { t: TetId, tet: Tet, at: [u32; 4] },
    /// The neighbour across face `f` of tet `t` was `old`.
    Adjacency { t: TetId, f: u8, old: FaceRef },
    /// A hex was added in slot `h`.
    HexAdded { h: HexId, fresh: bool },
    /// Hex `hex` was removed from slot `h`.
    HexRemoved { h: HexId, hex: Hex, at: [u32; 8] },
    /// A pyramid was added in slot `p`.
    PyramidAdded { p: PyramidId, fresh: bool },
    /// Pyramid `pyr` was removed from slot `p`.
    PyramidRemoved { p: PyramidId, pyr: Pyramid, at: [u32; 5] },
    /// A constraint was added; `old` is what the reused slot held.
    ConstraintAdded { id: ConstraintId, old: Option<ConstrainedFace> },
    /// A constraint was removed (its slot went to the free list).
    ConstraintRemoved { id: ConstraintId },
    /// A constrained quad's diagonal flipped.
    DiagonalFlipped { id: ConstraintId },
    /// The boundary record was `old` (boxed: it is rare and large).
    Boundary { old: Option<Box<BoundaryRecord>> },
    /// The recorded enclosed volume was `old`.
    EnclosedVolume { old: f64 },
}

/// A state the mesh can return to with [`Mesh::rollback`], or keep with [`Mesh::commit`].
/// Checkpoints nest and must be closed in the reverse order they were opened.
#[must_use = "a checkpoint must be rolled back or committed"]
#[derive(Debug)]
pub struct Checkpoint {
    mark: usize,
    depth: u32,
}

/// Puts `e` back at position `i` of `star`, undoing a `swap_remove(i)`.
fn unswap_remove(star: &mut Vec<ElemRef>, i: u32, e: ElemRef) {
    let i = i as usize;
    if i >= star.len() {
        star.push(e);
    } else {
        let moved = star[i];
        star.push(moved);
        star[i] = e;
    }
}

/// Removes `e` from the end of `star`, undoing a push.
fn unpush(star: &mut Vec<ElemRef>, e: ElemRef) {
    debug_assert_eq!(star.last(), Some(&e), "journal out of order");
    star.pop();
}

/// Two meshes are equal when their stores are equal slot for slot: nodes, elements, free lists,
/// the order of each star, constraints and boundary record. Open checkpoints do not count. So
/// `m == m_before` after a rollback says the undo was exact.
impl PartialEq for Mesh {
    fn eq(&self, o: &Self) -> bool {
        self.nodes == o.nodes
            && self.node_alive == o.node_alive
            && self.free_nodes == o.free_nodes
            && self.stars == o.stars
            && self.tets == o.tets
            && self.free_tets == o.free_tets
            && self.hexes == o.hexes
            && self.free_hexes == o.free_hexes
            && self.pyramids == o.pyramids
            && self.free_pyramids == o.free_pyramids
            && self.constraints == o.constraints
            && self.boundary == o.boundary
            && self.live_tets == o.live_tets
            && self.live_hexes == o.live_hexes
            && self.live_pyramids == o.live_pyramids
    }
}

impl Mesh {
    /// Opens a checkpoint: from now until it is closed, every change is journaled so that
    /// [`Mesh::rollback`] can undo it exactly. Costs nothing in the size of the mesh.
    pub fn checkpoint(&mut self) -> Checkpoint {
        self.journal_depth += 1;
        Checkpoint { mark: self.journal.len(), depth: self.journal_depth }
    }

    /// Returns the mesh exactly to its state when `cp` was opened (elements, slots, free lists,
    /// star order, constraints, boundary record), and closes `cp`.
    pub fn rollback(&mut self, cp: Checkpoint) {
        debug_assert_eq!(cp.depth, self.journal_depth, "checkpoints closed out of order");
        while self.journal.len() > cp.mark {
            if let Some(u) = self.journal.pop() {
                self.undo(u);
            }
        }
        self.close(cp);
    }

    /// Keeps every change made since `cp` was opened, and closes `cp`. An enclosing checkpoint
    /// can still undo them.
    pub fn commit(&mut self, cp: Checkpoint) {
        debug_assert_eq!(cp.depth, self.journal_depth, "checkpoints closed out of order");
        self.close(cp);
    }

    /// Whether a checkpoint is open (changes are being journaled).
    pub fn in_checkpoint(&self) -> bool {
        self.journal_depth > 0
    }

    fn close(&mut self, cp: Checkpoint) {
        self.journal_depth = cp.depth.saturating_sub(1);
        if self.journal_depth == 0 {
            self.journal.clear();
        }
    }

    /// Journals `u` if a checkpoint is open.
    #[inline]
    pub(crate) fn record(&mut self, u: impl FnOnce() -> Undo) {
        if self.journal_depth > 0 {
            self.journal.push(u());
        }
    }

    fn undo(&mut self, u: Undo) {
        match u {
            Undo::NodeAdded { n, old } => match old {
                Some(node) => {
                    self.nodes[n as usize] = node;
                    self.node_alive[n as usize] = false;
                    self.free_nodes.push(n);
                }
                None => {
                    self.nodes.pop();
                    self.node_alive.pop();
                    self.stars.pop();
                }
            },
            Undo::NodeRemoved => {
                if let Some(n) = self.free_nodes.pop() {
                    self.node_alive[n as usize] = true;
                }
            }
            Undo::Moved { n, from } => self.nodes[n as usize].pos = from,
            Undo::Retagged { n, old } => self.nodes[n as usize].tag = old,
            Undo::TetAdded { t, fresh } => {
                let v = self.tets[t as usize].v;
                for &n in &v {
                    unpush(&mut self.stars[n as usize], ElemRef::tet(t));
                }
                if fresh {
                    self.tets.pop();
                } else {
                    self.tets[t as usize] = Tet { v: [NONE; 4], adj: [FaceRef::NONE; 4] };
                    self.free_tets.push(t);
                }
                self.live_tets -= 1;
            }
            Undo::TetRemoved { t, tet, at } => {
                self.free_tets.pop();
                self.tets[t as usize] = tet;
                for i in (0..4).rev() {
                    unswap_remove(&mut self.stars[tet.v[i] as usize], at[i], ElemRef::tet(t));
                }
                self.live_tets += 1;
            }
            Undo::Adjacency { t, f, old } => self.tets[t as usize].adj[f as usize] = old,
            Undo::HexAdded { h, fresh } => {
                let v = self.hexes[h as usize].v;
                for &n in &v {
                    unpush(&mut self.stars[n as usize], ElemRef::hex(h));
                }
                if fresh {
                    self.hexes.pop();
                } else {
                    self.hexes[h as usize].v = [NONE; 8];
                    self.free_hexes.push(h);
                }
                self.live_hexes -= 1;
            }
            Undo::HexRemoved { h, hex, at } => {
                self.free_hexes.pop();
                self.hexes[h as usize] = hex;
                for i in (0..8).rev() {
                    unswap_remove(&mut self.stars[hex.v[i] as usize], at[i], ElemRef::hex(h));
                }
                self.live_hexes += 1;
            }
            Undo::PyramidAdded { p, fresh } => {
                let v = self.pyramids[p as usize].v;
                for &n in &v {
                    unpush(&mut self.stars[n as usize], ElemRef::pyramid(p));
                }
                if fresh {
                    self.pyramids.pop();
                } else {
                    self.pyramids[p as usize].v = [NONE; 5];
                    self.free_pyramids.push(p);
                }
                self.live_pyramids -= 1;
            }
            Undo::PyramidRemoved { p, pyr, at } => {
                self.free_pyramids.pop();
                self.pyramids[p as usize] = pyr;
                for i in (0..5).rev() {
                    unswap_remove(&mut self.stars[pyr.v[i] as usize], at[i], ElemRef::pyramid(p));
                }
                self.live_pyramids += 1;
            }
            Undo::ConstraintAdded { id, old } => self.constraints.unadd(id, old),
            Undo::ConstraintRemoved { id } => self.constraints.unremove(id),
            Undo::DiagonalFlipped { id } => self.constraints.flip(id),
            Undo::Boundary { old } => self.boundary = old.map(|b| *b),
            Undo::EnclosedVolume { old } => {
                if let Some(r) = self.boundary.as_mut() {
                    r.enclosed_volume = old;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Diagonal;
    use crate::mesh::build::kuhn_grid;
    use crate::mesh::{ConstraintKind, NodeTag};
    use crate::surface::Face;

    /// Every kind of change the store makes, on a Kuhn grid: tets out and in (reusing slots),
    /// links, moves, nodes, constraints with a diagonal flip, hexes, pyramids, the volume.
    fn churn(m: &mut Mesh) {
        let t0 = m.tet_ids().nth(3).unwrap();
        let t1 = m.tet_ids().nth(7).unwrap();
        let a = m.remove_tet(t0).unwrap();
        let b = m.remove_tet(t1).unwrap();
        m.add_tet(b.v).unwrap();
        m.add_tet_unlinked(a.v).unwrap();
        let n = m.add_node(glam::DVec3::splat(9.0), NodeTag::Interior);
        m.set_pos(0, glam::DVec3::splat(-1.0));
        m.remove_node(n).unwrap();
        let n2 = m.add_node(glam::DVec3::splat(7.0), NodeTag::Interior);
        m.pin_node(n2);
        assert_eq!(m.node(n2).tag, NodeTag::Pinned);
        let q = [0, 1, 5, 4];
        let c = m.add_constraint(ConstrainedFace {
            face: Face::Quad(q),
            diagonal: Diagonal::D02,
            kind: ConstraintKind::Front,
        });
        m.flip_constraint_diagonal(c);
        let h = m.add_hex([0, 1, 2, 3, 4, 5, 6, n2], 1).unwrap();
        m.add_pyramid([0, 1, 2, 3, n2]).unwrap();
        m.remove_hex(h).unwrap();
        m.remove_constraint(c);
        m.add_enclosed_volume(0.5);
    }

    #[test]
    fn a_rolled_back_unpin_leaves_the_node_pinned() {
        let mut m = kuhn_grid(2);
        let inner = m.node_ids().find(|&n| m.node(n).tag == NodeTag::Interior).unwrap();
        let outer = m.node_ids().find(|&n| m.node(n).tag == NodeTag::Boundary).unwrap();
        m.pin_node(inner);
        let cp = m.checkpoint();
        m.unpin_node(inner);
        m.unpin_node(outer);
        assert_eq!(m.node(inner).tag, NodeTag::Interior);
        assert_eq!(m.node(outer).tag, NodeTag::Boundary, "only a pinned node is unpinned");
        m.rollback(cp);
        assert_eq!(m.node(inner).tag, NodeTag::Pinned);
    }

    #[test]
    fn pinning_holds_interior_nodes_only() {
        let mut m = kuhn_grid(2);
        let inner = m.node_ids().find(|&n| m.node(n).tag == NodeTag::Interior).unwrap();
        let outer = m.node_ids().find(|&n| m.node(n).tag == NodeTag::Boundary).unwrap();
        m.pin_node(inner);
        m.pin_node(outer);
        assert_eq!(m.node(inner).tag, NodeTag::Pinned);
        assert!(!m.node(inner).tag.is_movable());
        assert_eq!(m.node(outer).tag, NodeTag::Boundary);
    }

    #[test]
    fn rollback_restores_the_store_exactly() {
        let mut m = kuhn_grid(2);
        let before = m.clone();
        let cp = m.checkpoint();
        churn(&mut m);
        assert!(m != before, "the churn must change something");
        m.rollback(cp);
        assert!(m == before);
        assert!(!m.in_checkpoint());
    }

    #[test]
    fn nested_commit_is_undone_by_the_outer_rollback() {
        let mut m = kuhn_grid(2);
        let before = m.clone();
        let outer = m.checkpoint();
        let inner = m.checkpoint();
        churn(&mut m);
        m.commit(inner);
        assert!(m.in_checkpoint());
        m.rollback(outer);
        assert!(m == before);
    }

    #[test]
    fn inner_rollback_keeps_the_outer_changes() {
        let mut m = kuhn_grid(2);
        let outer = m.checkpoint();
        m.set_pos(1, glam::DVec3::splat(5.0));
        let after_move = m.clone();
        let inner = m.checkpoint();
        churn(&mut m);
        m.rollback(inner);
        assert!(m == after_move);
        m.commit(outer);
        assert!(m == after_move);
        assert!(!m.in_checkpoint());
    }

    #[test]
    fn without_a_checkpoint_nothing_is_journaled() {
        let mut m = kuhn_grid(2);
        churn(&mut m);
        assert!(m.journal.is_empty());
    }
}
