//! Which nodes changed since a given moment: for callers that redo a costly local search over
//! the whole mesh from time to time (the front's cleanup at every level) and want to skip the
//! places where nothing has changed since they last looked.
//!
//! Every store method that changes a node's neighbourhood stamps the nodes concerned with the
//! current epoch: the node moved or added; the four, eight or five nodes of an element added or
//! removed; the nodes of a constraint added, removed or re-diagonalised. A rollback does not
//! restamp: it returns to a state the stamps already call changed, which only makes a caller
//! redo work it could have skipped. `tet_mut_unchecked` and `star_mut_unchecked` do not stamp.
//!
//! The stamps are not part of the mesh's value: they are neither compared (`==`) nor saved.

use super::{Mesh, NodeId};

/// A moment in a mesh's history, from [`Mesh::epoch`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Epoch(pub(crate) u64);

impl Mesh {
    /// The current moment: every change from now on is later than it (for
    /// [`Mesh::changed_since`]).
    pub fn epoch(&mut self) -> Epoch {
        self.clock += 1;
        Epoch(self.clock - 1)
    }

    /// Whether node `n` (or its star, or a constraint on it) changed after `e`. A node never
    /// stamped (one the mesh was loaded or cloned with before any change) has not.
    #[inline]
    pub fn changed_since(&self, n: NodeId, e: Epoch) -> bool {
        self.stamps.get(n as usize).is_some_and(|&s| s > e.0)
    }

    /// Stamps node `n` with the current epoch.
    #[inline]
    pub(crate) fn touch(&mut self, n: NodeId) {
        let i = n as usize;
        if self.stamps.len() <= i {
            self.stamps.resize(i + 1, 0);
        }
        self.stamps[i] = self.clock;
    }

    /// Stamps every node of `nodes`.
    #[inline]
    pub(crate) fn touch_all(&mut self, nodes: &[NodeId]) {
        for &n in nodes {
            self.touch(n);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::build::kuhn_grid;

    #[test]
    fn a_move_stamps_only_the_node_moved() {
        let mut m = kuhn_grid(2);
        let e = m.epoch();
        let n = m.node_ids().nth(5).unwrap();
        assert!(m.node_ids().all(|x| !m.changed_since(x, e)));
        let before = m.clone();
        let p = m.pos(n);
        m.set_pos(n, p);
        assert!(m.changed_since(n, e));
        // Equality ignores the stamps.
        assert_eq!(m, before);
        assert_eq!(m.node_ids().filter(|&x| m.changed_since(x, e)).count(), 1);
        let later = m.epoch();
        assert!(!m.changed_since(n, later));
    }

    #[test]
    fn removing_and_adding_a_tet_stamps_its_nodes() {
        let mut m = kuhn_grid(2);
        let t = m.tet_ids().nth(3).unwrap();
        let v = m.tet(t).v;
        let e = m.epoch();
        m.remove_tet(t).unwrap();
        let changed: Vec<_> = m.node_ids().filter(|&x| m.changed_since(x, e)).collect();
        let mut want = v.to_vec();
        want.sort_unstable();
        assert_eq!(changed, want);
        let e2 = m.epoch();
        m.add_tet(v).unwrap();
        assert!(v.iter().all(|&x| m.changed_since(x, e2)));
    }
}
