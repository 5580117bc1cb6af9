//! What a quality pass tried in vain, and when, so that it is not tried again while nothing that
//! decides it has changed.

use hmorph_topo::mesh::{Epoch, NodeId, TetId};
use hmorph_topo::Mesh;

/// The tets a flip pass found no improving flip for, and the nodes a smoothing pass did not move,
/// each with the moment of that try. Such a tet or node is tried again only once something within
/// reach has changed.
///
/// Every flip of [`crate::improve::flips_of`] around a tet (swap23 with a face neighbour, edge
/// suppress or swap22 of one of its edges) reads only the elements having one of the tet's nodes,
/// the positions of their nodes and the constraints on their faces; a smoothing move of a node
/// reads only its star and the positions of the star's nodes. Every change to those stamps one of
/// these nodes (`Mesh::changed_since`), so skipping what has no such stamp since its try gives
/// the same mesh as trying it again, at a fraction of the cost.
///
/// A memo holds epochs of the mesh it was filled on (`Mesh::epoch`): use it with that mesh only (a
/// clone carries the same stamps; a mesh read back from a snapshot starts its stamps afresh, so
/// start a new memo).
#[derive(Clone, Debug, Default)]
pub struct Unimproved {
    tets: Vec<Option<Epoch>>,
    nodes: Vec<Option<Epoch>>,
    skipped: u64,
}

impl Unimproved {
    /// How many tries (of tets and of nodes) the passes run with this memo skipped so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The tets remembered as unimprovable, whether or not they still exist.
    pub fn tets(&self) -> impl Iterator<Item = TetId> + '_ {
        self.tets.iter().enumerate().filter(|(_, e)| e.is_some()).map(|(t, _)| t as TetId)
    }

    /// Whether tet `t` was tried in vain and nothing within reach of its flips changed since
    /// (counted as a skip when so).
    pub(crate) fn tet_still(&mut self, mesh: &Mesh, t: TetId) -> bool {
        let Some(Some(e)) = self.tets.get(t as usize).copied() else { return false };
        let still = mesh.tet(t).v.iter().all(|&n| star_unchanged(mesh, n, e));
        self.skipped += u64::from(still);
        still
    }

    /// Whether node `n` was left where it was and nothing in its star changed since (counted as
    /// a skip when so).
    pub(crate) fn node_still(&mut self, mesh: &Mesh, n: NodeId) -> bool {
        let Some(Some(e)) = self.nodes.get(n as usize).copied() else { return false };
        let still = star_unchanged(mesh, n, e);
        self.skipped += u64::from(still);
        still
    }

    /// Records the outcome of a try of tet `t`: `improved` forgets it, otherwise it is remembered
    /// as of now.
    pub(crate) fn set_tet(&mut self, mesh: &mut Mesh, t: TetId, improved: bool) {
        set(&mut self.tets, t as usize, (!improved).then(|| mesh.epoch()));
    }

    /// Records the outcome of a try of node `n`, like [`Unimproved::set_tet`].
    pub(crate) fn set_node(&mut self, mesh: &mut Mesh, n: NodeId, moved: bool) {
        set(&mut self.nodes, n as usize, (!moved).then(|| mesh.epoch()));
    }
}

fn set(v: &mut Vec<Option<Epoch>>, i: usize, e: Option<Epoch>) {
    if v.len() <= i {
        v.resize(i + 1, None);
    }
    v[i] = e;
}

/// Whether no node of an element at `n` (`n` included) changed after `e`.
fn star_unchanged(mesh: &Mesh, n: NodeId, e: Epoch) -> bool {
    mesh.star(n).iter().all(|&el| mesh.elem_nodes(el).iter().all(|&m| !mesh.changed_since(m, e)))
}
