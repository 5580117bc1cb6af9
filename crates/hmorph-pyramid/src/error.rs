//! Why a quad did not become a pyramid.

use hmorph_topo::mesh::ConstraintId;

/// Why a pyramid could not be formed on a quad. The mesh is as it was before the call.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PyramidError {
    /// The id names no live constraint.
    #[error("constraint {0} does not exist")]
    NoSuchConstraint(ConstraintId),
    /// The constraint is a triangle, not a quad.
    #[error("constraint {0} is not a quad")]
    NotAQuad(ConstraintId),
    /// The quad's two triangles are not both faces of tets on one side (a hex or pyramid is on
    /// that side already, or the triangles are missing).
    #[error("quad {0} does not face two tets")]
    NotFacingTets(ConstraintId),
    /// No merge, transformation or apex node gave a valid pyramid.
    #[error("no way to form a pyramid on quad {0}")]
    NoWay(ConstraintId),
    /// The hex could not go back to tets (one would not be positive, or a neighbour splits a
    /// shared face on the other diagonal).
    #[error("hex {0} cannot be split back into tets")]
    CannotDissolve(hmorph_topo::mesh::HexId),
}
