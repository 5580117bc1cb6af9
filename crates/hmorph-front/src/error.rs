//! Errors of the front (bad input) and the reasons a single proto-hex gives up (not errors: the
//! front is marked failed and the mesh is as before).

use hmorph_topo::mesh::ConstraintId;
use serde::{Deserialize, Serialize};

/// Input the advancing front cannot start from. Nothing is changed when one is returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FrontError {
    /// A boundary constraint is not a quad: H-Morph's initial front is all quads (3.4).
    #[error("boundary face {0} is a triangle: the front starts from an all-quad surface")]
    NotAQuad(ConstraintId),
    /// A boundary quad's triangle has no tet on its inner side.
    #[error("boundary quad {0} has no tet inside it")]
    NoInnerTet(ConstraintId),
    /// The mesh has no boundary quads at all.
    #[error("the mesh has no boundary quads to start a front from")]
    NoFront,
}

/// Why a proto-hex was given up (the front is then marked failed with this reason).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum FailReason {
    /// Step 6b: the fronts around the base cannot bound one hex (inconsistent or repeated nodes).
    Topology,
    /// 3.8.1: no edge could be selected or formed for a side of the proto-hex.
    EdgeDetermination,
    /// The faces the hex reuses split their quads on diagonals that no split of one hex has, so
    /// the hex's volume would not match the elements around it once the faces warp, and the
    /// faces on the other diagonal could not be made planar (`crate::planar`), or that is off.
    DiagonalMismatch,
    /// 3.8.3: a side face's edges or triangles could not be recovered.
    SideRecovery,
    /// 3.9: the top face could not be recovered.
    TopRecovery,
    /// 3.10: the tets inside the proto-hex's faces do not form a closed region of the hex alone.
    Enclosure,
    /// 3.10: the hex would be inverted or below the quality threshold.
    HexQuality,
    /// A new face of the hex would lie folded onto a live front over three shared nodes, or,
    /// with four fixed nodes, onto an input quad along an edge: a wedge no pyramid fits in
    /// (`crate::fold`, `FrontOptions::refuse_folds`).
    Fold,
    /// The hex would have an edge shorter than `FrontOptions::min_edge_ratio` times the size of
    /// the surface quad its layers grew from: the front is converging into ever smaller hexes.
    TooSmall,
    /// A face of the new hex has no tet beyond it, so it cannot become a front.
    NoTetBeyond,
    /// The store refused an element or a node removal.
    Store,
    /// A node of the proto-hex lies in a region the caller keeps free of hexes
    /// ([`crate::KeepOut`], `Advancer::keep_out`).
    KeptOut,
}
