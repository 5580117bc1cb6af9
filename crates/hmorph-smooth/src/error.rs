//! Why a node cannot be smoothed at all (bad input, or a star this crate does not handle).

use hmorph_topo::mesh::NodeId;

/// Why [`crate::smooth_node`] could not even consider a node. A refused *move* (fixed node, a
/// move that would invert or lower quality) is not an error: it is reported in
/// [`crate::SmoothMove::outcome`]. On an error the mesh is unchanged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SmoothError {
    /// The node id does not name a live node.
    #[error("node {0} does not exist")]
    NoSuchNode(NodeId),
    /// No element uses the node.
    #[error("node {0} is in no element")]
    EmptyStar(NodeId),
    /// The node is in a pyramid: local smoothing (paper 3.11) happens before pyramids exist.
    #[error("node {0} is in a pyramid")]
    PyramidInStar(NodeId),
    /// The surroundings name an element that is not in the node's star (they are stale).
    #[error("the surroundings of node {0} do not match its star")]
    StaleSurroundings(NodeId),
    /// Node relocation refused the move for a reason other than inversion (stale plan, or a
    /// constraint of the tet mesh).
    #[error("node relocation failed: {0}")]
    Relocation(#[from] hmorph_tetops::Refusal),
}
