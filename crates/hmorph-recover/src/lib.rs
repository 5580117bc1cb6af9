//! The boundary-constrained tetrahedral mesh of a quad surface (paper 3.2, 3.3) and the edge and
//! face recovery it is built with, which the advancing front uses again for every hex face
//! (3.8.3).

pub mod boundary;
pub mod exterior;
pub mod improve;
pub mod memo;
pub mod recovery;
pub mod refine;
pub mod segment;
pub mod split;
pub mod tetmesh;

pub use memo::Unimproved;
pub use recovery::{recover_edge, recover_triangle, RecoveryError, RecoveryOptions, RecoveryStats};
pub use tetmesh::{tetmesh, tetmesh_with, TetMeshError, TetMeshOptions, TetMeshReport};
