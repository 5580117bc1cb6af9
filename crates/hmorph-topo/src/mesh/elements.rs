//! Element records, ids and the local face tables of each kind (VTK node order).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Index of a node in [`crate::Mesh`].
pub type NodeId = u32;
/// Index of a tetrahedron slot in [`crate::Mesh`].
pub type TetId = u32;
/// Index of a hexahedron slot in [`crate::Mesh`].
pub type HexId = u32;
/// Index of a pyramid slot in [`crate::Mesh`].
pub type PyramidId = u32;

/// Marks an empty (free) slot or an absent reference.
pub const NONE: u32 = u32::MAX;

/// Whether a node may move. Nodes of the input surface are fixed for the whole pipeline
/// (the input surface is sacred); every node made later is interior, and stays movable unless
/// it is pinned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeTag {
    /// A node of the input surface: it never moves and is never removed.
    Boundary,
    /// A node strictly inside the volume: transformations and smoothing may move or remove it.
    Interior,
    /// A node inside the volume held to the planes of the planar hex faces at it
    /// ([`crate::Mesh::pin_node`], [`crate::mesh::HeldPlanes`]): it is a corner of a hex face
    /// that was made planar because the elements on its two sides split it on different
    /// diagonals, which conserves the volume only while the face stays planar. Transformations
    /// never move it (it is not [`NodeTag::is_movable`]); only the front's flattening and local
    /// smoothing move it, within those planes, unpinning it for the move and pinning it again.
    Pinned,
}

impl NodeTag {
    /// Whether transformations and smoothing may move (or remove) a node with this tag: only
    /// interior nodes that are not pinned.
    #[inline]
    pub fn is_movable(self) -> bool {
        self == NodeTag::Interior
    }
}

/// A mesh node.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Node {
    /// Position.
    pub pos: DVec3,
    /// Fixed boundary or movable interior node.
    pub tag: NodeTag,
}

/// A reference to one element of any kind: the kind in the top two bits, the slot below.
/// The default is tet 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ElemRef(u32);

/// The kind of element an [`ElemRef`] points to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum ElemKind {
    /// A tetrahedron.
    Tet,
    /// A hexahedron.
    Hex,
    /// A pyramid.
    Pyramid,
}

impl ElemRef {
    const SHIFT: u32 = 30;
    const MASK: u32 = (1 << Self::SHIFT) - 1;

    /// Largest slot index an `ElemRef` can hold.
    pub const MAX_SLOT: u32 = Self::MASK;

    /// A reference to tet `t`.
    #[inline]
    pub fn tet(t: TetId) -> Self {
        debug_assert!(t <= Self::MASK);
        ElemRef(t)
    }
    /// A reference to hex `h`.
    #[inline]
    pub fn hex(h: HexId) -> Self {
        debug_assert!(h <= Self::MASK);
        ElemRef((1 << Self::SHIFT) | h)
    }
    /// A reference to pyramid `p`.
    #[inline]
    pub fn pyramid(p: PyramidId) -> Self {
        debug_assert!(p <= Self::MASK);
        ElemRef((2 << Self::SHIFT) | p)
    }
    /// The element's kind.
    #[inline]
    pub fn kind(self) -> ElemKind {
        match self.0 >> Self::SHIFT {
            0 => ElemKind::Tet,
            1 => ElemKind::Hex,
            _ => ElemKind::Pyramid,
        }
    }
    /// The element's slot within its kind.
    #[inline]
    pub fn slot(self) -> u32 {
        self.0 & Self::MASK
    }
    /// The slot if this is a tet.
    #[inline]
    pub fn as_tet(self) -> Option<TetId> {
        (self.kind() == ElemKind::Tet).then_some(self.slot())
    }
}

/// A reference to face `f` (`0..4`, the face opposite vertex `f`) of tet `t`, packed as `4t + f`,
/// or [`FaceRef::NONE`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FaceRef(pub u32);

impl FaceRef {
    /// No neighbour: the face is on the boundary, on a front (facing a hex or pyramid), or open.
    pub const NONE: FaceRef = FaceRef(NONE);

    /// Face `f` of tet `t`.
    #[inline]
    pub fn new(t: TetId, f: u8) -> Self {
        FaceRef(t * 4 + f as u32)
    }
    /// The tet, or `None` for [`FaceRef::NONE`].
    #[inline]
    pub fn tet(self) -> Option<TetId> {
        (self.0 != NONE).then_some(self.0 / 4)
    }
    /// The local face index (meaningless for [`FaceRef::NONE`]).
    #[inline]
    pub fn face(self) -> u8 {
        (self.0 % 4) as u8
    }
    /// Whether this is [`FaceRef::NONE`].
    #[inline]
    pub fn is_none(self) -> bool {
        self.0 == NONE
    }
}

/// A tetrahedron: nodes in positive VTK order and, per face, its neighbouring tet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tet {
    /// Nodes; `v[0] == NONE` marks a free slot.
    pub v: [NodeId; 4],
    /// `adj[i]`: the tet and local face across face `i` (the face opposite `v[i]`).
    pub adj: [FaceRef; 4],
}

/// A hexahedron of the advancing front.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Hex {
    /// Nodes in VTK order; `v[0] == NONE` marks a free slot.
    pub v: [NodeId; 8],
    /// Front level: the layer counted from the boundary (0 for hexes on the input surface).
    pub level: u32,
}

/// A pyramid: base `0123`, apex `4`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pyramid {
    /// Nodes in VTK order; `v[0] == NONE` marks a free slot.
    pub v: [NodeId; 5],
}

/// Faces of a tet, outward (right-hand normal pointing out of a positive tet): face `i` is
/// opposite vertex `i`.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// Faces of a hex, outward.
pub const HEX_FACES: [[usize; 4]; 6] =
    [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]];

/// The corner tets of a hex: `(i, a, b, c)` with `a, b, c` the neighbours of corner `i` ordered so
/// that the corner tet of a positive hex is positive. Verdict's corner Jacobians are their
/// determinants.
pub const HEX_CORNERS: [[usize; 4]; 8] =
    [[0, 1, 3, 4], [1, 2, 0, 5], [2, 3, 1, 6], [3, 0, 2, 7], [4, 7, 5, 0], [5, 4, 6, 1], [6, 5, 7, 2], [7, 6, 4, 3]];

/// The base face of a pyramid (outward) and its four side triangles (outward).
pub const PYRAMID_BASE: [usize; 4] = [0, 3, 2, 1];
/// The side triangles of a pyramid, outward.
pub const PYRAMID_SIDES: [[usize; 3]; 4] = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
/// The corner tets at the base of a pyramid, positive for a positive pyramid.
pub const PYRAMID_CORNERS: [[usize; 4]; 4] = [[0, 1, 3, 4], [1, 2, 0, 4], [2, 3, 1, 4], [3, 0, 2, 4]];

/// The twelve edges of a hex.
pub const HEX_EDGES: [[usize; 2]; 12] =
    [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];

/// The six edges of a tet.
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// A triangle as a sorted node triple: the key of a face regardless of orientation.
#[inline]
pub fn tri_key(t: [NodeId; 3]) -> [NodeId; 3] {
    // A three-element sorting network: this runs for every face lookup, where a general sort
    // costs more than the lookup itself.
    let [a, b, c] = t;
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    let (b, c) = if b < c { (b, c) } else { (c, b) };
    let (a, b) = if a < b { (a, b) } else { (b, a) };
    [a, b, c]
}

/// A quad as a sorted node quadruple.
#[inline]
pub fn quad_key(mut q: [NodeId; 4]) -> [NodeId; 4] {
    q.sort_unstable();
    q
}

/// An edge as a sorted node pair.
#[inline]
pub fn edge_key(a: NodeId, b: NodeId) -> [NodeId; 2] {
    if a < b {
        [a, b]
    } else {
        [b, a]
    }
}

/// Whether the cyclic triangles `a` and `b` have the same orientation (same nodes, same cyclic order).
#[inline]
pub fn same_cycle3(a: [NodeId; 3], b: [NodeId; 3]) -> bool {
    (0..3).any(|r| a[0] == b[r] && a[1] == b[(r + 1) % 3] && a[2] == b[(r + 2) % 3])
}
