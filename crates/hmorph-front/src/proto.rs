//! The proto-hex (3.6): the hex under construction, its eight nodes as they are found, the fronts
//! it reuses as faces, the faces it makes, and the edges it made.
//!
//! Numbering is VTK's: the base front is `0 1 2 3` with its right-hand normal pointing into the
//! hex (the front's inward normal), node `4 + k` is the top node above base node `k`. Side `k` is
//! the face over base edge `k -> k+1`.

use crate::front::FrontId;
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::{ConstraintId, NodeId, NONE};

/// The hex being built on one base front.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtoHex {
    /// The base front.
    pub base: FrontId,
    /// The base front's level.
    pub level: u32,
    /// The base front's state in this numbering: bit `k` set when side `k` is an existing front.
    pub base_state: u8,
    /// The hex's nodes in VTK order; [`NONE`] for a top node not found yet.
    pub nodes: [NodeId; 8],
    /// The existing fronts that are side faces (3.5: alpha below `3 pi / 4`).
    pub side_fronts: [Option<FrontId>; 4],
    /// An existing front that is the top face (3.9: a front advancing from the other side).
    pub top_front: Option<FrontId>,
    /// The constraints of the side faces this proto-hex recovered.
    pub side_faces: [Option<ConstraintId>; 4],
    /// The constraint of the top face this proto-hex recovered.
    pub top_face: Option<ConstraintId>,
    /// The edges this proto-hex made (eq. 7's `c_k = 0`): side edges it determined.
    pub new_edges: Vec<[NodeId; 2]>,
    /// Side fronts left out because another side front gave their shared corner another top
    /// node (`FrontOptions::drop_conflicting_sides`).
    pub dropped_sides: u8,
}

impl ProtoHex {
    /// A proto-hex on `base` (nodes in the numbering above), no top node known.
    pub fn new(base: FrontId, level: u32, quad: [NodeId; 4]) -> Self {
        ProtoHex {
            base,
            level,
            base_state: 0,
            nodes: [quad[0], quad[1], quad[2], quad[3], NONE, NONE, NONE, NONE],
            side_fronts: [None; 4],
            top_front: None,
            side_faces: [None; 4],
            top_face: None,
            new_edges: Vec::new(),
            dropped_sides: 0,
        }
    }

    /// Base node `k` (mod 4).
    pub fn b(&self, k: usize) -> NodeId {
        self.nodes[k % 4]
    }

    /// Top node above base node `k` (mod 4), if found.
    pub fn t(&self, k: usize) -> Option<NodeId> {
        let n = self.nodes[4 + k % 4];
        (n != NONE).then_some(n)
    }

    /// The base quad, inward (into the hex).
    pub fn base_quad(&self) -> [NodeId; 4] {
        [self.nodes[0], self.nodes[1], self.nodes[2], self.nodes[3]]
    }

    /// Side `k` as a quad oriented out of the hex (towards the tets it will face):
    /// `b_k, b_k+1, t_k+1, t_k`. `None` until both top nodes are known.
    pub fn side_quad(&self, k: usize) -> Option<[NodeId; 4]> {
        Some([self.b(k), self.b(k + 1), self.t(k + 1)?, self.t(k)?])
    }

    /// The top as a quad oriented out of the hex: `t_0 t_1 t_2 t_3`.
    pub fn top_quad(&self) -> Option<[NodeId; 4]> {
        Some([self.t(0)?, self.t(1)?, self.t(2)?, self.t(3)?])
    }

    /// Whether every node is known and the eight are distinct.
    pub fn nodes_distinct(&self) -> bool {
        let mut v = self.nodes;
        if v.contains(&NONE) {
            return false;
        }
        v.sort_unstable();
        v.windows(2).all(|w| w[0] != w[1])
    }

    /// The same hex numbered from base node 1: every label moves one place round the base. The
    /// validator's five-tet split of the relabelled hex is the other of a hex's two splits, so
    /// this is how the proto-hex picks the split its reused faces already have.
    pub fn rotated(&self) -> ProtoHex {
        let mut p = self.clone();
        for k in 0..4 {
            p.nodes[k] = self.nodes[(k + 1) % 4];
            p.nodes[4 + k] = self.nodes[4 + (k + 1) % 4];
            p.side_fronts[k] = self.side_fronts[(k + 1) % 4];
            p.side_faces[k] = self.side_faces[(k + 1) % 4];
        }
        p.base_state = ((self.base_state >> 1) | (self.base_state << 3)) & 0xF;
        p
    }

    /// What the local smoothing of 3.11 needs to know of this proto-hex.
    pub fn for_smoothing(&self) -> hmorph_smooth::ProtoHex {
        hmorph_smooth::ProtoHex { new_edges: self.new_edges.clone(), base_state: self.base_state }
    }
}

/// The diagonal of side `k` (quad `b_k, b_k+1, t_k+1, t_k`) that the validator's five-tet split of
/// a VTK hex uses, so that the tets beyond the face split it the way the hex's volume is counted
/// (exact volume bookkeeping even for a warped face).
pub fn side_diagonal(k: usize) -> Diagonal {
    if k % 2 == 0 {
        Diagonal::D13
    } else {
        Diagonal::D02
    }
}

/// The diagonal `d` of quad `q` as a sorted node pair.
pub fn diagonal_edge(q: [NodeId; 4], d: Diagonal) -> [NodeId; 2] {
    let [a, b] = d.ends(q);
    if a < b {
        [a, b]
    } else {
        [b, a]
    }
}

/// The diagonal of the top quad `t_0..t_3` in the five-tet split (`4-6`).
pub const TOP_DIAGONAL: Diagonal = Diagonal::D02;

/// The diagonal of the base quad `b_0..b_3` in the five-tet split (`1-3`).
pub const BASE_DIAGONAL: Diagonal = Diagonal::D13;
