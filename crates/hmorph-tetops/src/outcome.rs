//! What a transformation says: why it cannot be applied, or what it changed; and the counters.

use hmorph_topo::mesh::{NodeId, TetId};
use serde::{Deserialize, Serialize};

/// Why a transformation cannot be applied. A refused transformation changes nothing.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// A resulting tet would be inverted or flat (exact orientation not positive).
    #[error("tet {0:?} would not be positive")]
    Inverted([NodeId; 4]),
    /// A resulting hex or pyramid corner would be inverted (node relocation, collapse).
    #[error("an element at node {0} would invert")]
    InvertedElement(NodeId),
    /// A constrained triangle would be destroyed.
    #[error("constrained face {0:?} would be destroyed")]
    ConstrainedFace([NodeId; 3]),
    /// A constrained edge would be destroyed.
    #[error("constrained edge {0:?} would be destroyed")]
    ConstrainedEdge([NodeId; 2]),
    /// A node that may not move (an input or pinned node) would move or disappear.
    #[error("node {0} is fixed")]
    FixedNode(NodeId),
    /// The configuration is not the one the transformation applies to.
    #[error("not applicable: {0}")]
    NotApplicable(&'static str),
    /// Collapsing the edge would glue parts of the mesh that are not its shell (link condition).
    #[error("collapsing {0:?} would break the link condition")]
    LinkCondition([NodeId; 2]),
    /// The point to insert lies outside the tets.
    #[error("point is outside the tet mesh")]
    Outside,
    /// The point to insert coincides with a node.
    #[error("point coincides with node {0}")]
    Duplicate(NodeId),
    /// The insertion's cavity would hold more tets than the inserter allows.
    #[error("the cavity would be larger than allowed")]
    CavityTooLarge,
}

/// What an applied transformation changed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Change {
    /// Tets removed (their slots may be reused by `created`).
    pub removed: Vec<TetId>,
    /// Tets created.
    pub created: Vec<TetId>,
    /// A node the transformation added.
    pub new_node: Option<NodeId>,
    /// A node the transformation removed (edge collapse).
    pub removed_node: Option<NodeId>,
}

/// The transformations, as counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum OpKind {
    /// Two tets on a face to three around a new edge.
    Swap23,
    /// Three tets around an edge to two on a new face.
    Swap32,
    /// Four tets around an edge to four around a ring diagonal.
    Swap44,
    /// Two tets on coplanar outer faces: their common edge flips.
    Swap22,
    /// New node on a face: two tets to six.
    FaceSplit,
    /// New node on an edge: N tets to 2N.
    EdgeSplit,
    /// New node inside a tet: one to four.
    TetSplit,
    /// Edge removed by merging its nodes.
    EdgeCollapse,
    /// Edge removed by retriangulating its shell.
    EdgeSuppress,
    /// Node moved.
    Relocate,
    /// Delaunay point insertion.
    Insert,
}

/// How many times each transformation was applied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// swap23.
    pub swap23: u64,
    /// swap32.
    pub swap32: u64,
    /// swap44.
    pub swap44: u64,
    /// swap22.
    pub swap22: u64,
    /// face_split.
    pub face_split: u64,
    /// edge_split.
    pub edge_split: u64,
    /// tet split.
    pub tet_split: u64,
    /// edge_collapse.
    pub edge_collapse: u64,
    /// edge_suppress.
    pub edge_suppress: u64,
    /// relocate_node (moves made, whole or backed off).
    pub relocate: u64,
    /// Delaunay insertions.
    pub insert: u64,
}

impl Counters {
    /// `self - before`, field by field (saturating at 0): the transformations applied since the
    /// counters stood at `before`.
    pub fn since(&self, before: &Counters) -> Counters {
        let d = |a: u64, b: u64| a.saturating_sub(b);
        Counters {
            swap23: d(self.swap23, before.swap23),
            swap32: d(self.swap32, before.swap32),
            swap44: d(self.swap44, before.swap44),
            swap22: d(self.swap22, before.swap22),
            face_split: d(self.face_split, before.face_split),
            edge_split: d(self.edge_split, before.edge_split),
            tet_split: d(self.tet_split, before.tet_split),
            edge_collapse: d(self.edge_collapse, before.edge_collapse),
            edge_suppress: d(self.edge_suppress, before.edge_suppress),
            relocate: d(self.relocate, before.relocate),
            insert: d(self.insert, before.insert),
        }
    }

    /// `self + other`, field by field: the transformations of two runs together.
    pub fn plus(&self, other: &Counters) -> Counters {
        Counters {
            swap23: self.swap23 + other.swap23,
            swap32: self.swap32 + other.swap32,
            swap44: self.swap44 + other.swap44,
            swap22: self.swap22 + other.swap22,
            face_split: self.face_split + other.face_split,
            edge_split: self.edge_split + other.edge_split,
            tet_split: self.tet_split + other.tet_split,
            edge_collapse: self.edge_collapse + other.edge_collapse,
            edge_suppress: self.edge_suppress + other.edge_suppress,
            relocate: self.relocate + other.relocate,
            insert: self.insert + other.insert,
        }
    }

    /// Counts one application of `kind`.
    pub fn record(&mut self, kind: OpKind) {
        let c = match kind {
            OpKind::Swap23 => &mut self.swap23,
            OpKind::Swap32 => &mut self.swap32,
            OpKind::Swap44 => &mut self.swap44,
            OpKind::Swap22 => &mut self.swap22,
            OpKind::FaceSplit => &mut self.face_split,
            OpKind::EdgeSplit => &mut self.edge_split,
            OpKind::TetSplit => &mut self.tet_split,
            OpKind::EdgeCollapse => &mut self.edge_collapse,
            OpKind::EdgeSuppress => &mut self.edge_suppress,
            OpKind::Relocate => &mut self.relocate,
            OpKind::Insert => &mut self.insert,
        };
        *c += 1;
    }

    /// Total of all transformations.
    pub fn total(&self) -> u64 {
        self.swap23
            + self.swap32
            + self.swap44
            + self.swap22
            + self.face_split
            + self.edge_split
            + self.tet_split
            + self.edge_collapse
            + self.edge_suppress
            + self.relocate
            + self.insert
    }
}
