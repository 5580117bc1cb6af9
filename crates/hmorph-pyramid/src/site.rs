//! The quads that face tets, and what is at each: the two tets on its triangles and their
//! fourth nodes.

use crate::error::PyramidError;
use hmorph_topo::mesh::*;
use hmorph_topo::surface::Face;
use hmorph_topo::Mesh;

/// A quad facing tets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QuadSite {
    /// The quad's constraint.
    pub constraint: ConstraintId,
    /// The quad's nodes ordered so that its right-hand normal points into the tets: the base of
    /// the pyramid in VTK order (apex on that side).
    pub base: [NodeId; 4],
    /// The tets on the quad's two triangles.
    pub tets: [TetId; 2],
    /// Their fourth nodes (equal when the two can merge into a pyramid).
    pub apex: [NodeId; 2],
}

impl QuadSite {
    /// Whether the two tets share their fourth node, so that they are a pyramid already.
    pub fn mergeable(&self) -> bool {
        self.apex[0] == self.apex[1]
    }
}

/// The live quad constraints whose triangles are faces of tets, ascending.
pub fn quads_facing_tets(mesh: &Mesh) -> Vec<ConstraintId> {
    mesh.constraint_ids().filter(|&id| site(mesh, id).is_ok()).collect()
}

/// The site of quad constraint `id`: both of its current triangles must be faces of tets, on the
/// same side.
pub fn site(mesh: &Mesh, id: ConstraintId) -> Result<QuadSite, PyramidError> {
    if !mesh.constraint_exists(id) {
        return Err(PyramidError::NoSuchConstraint(id));
    }
    let c = *mesh.constraint(id);
    let Face::Quad(q) = c.face else {
        return Err(PyramidError::NotAQuad(id));
    };
    let (t0, Some(t1)) = c.triangles() else {
        return Err(PyramidError::NotAQuad(id));
    };
    let mut tets = [0; 2];
    let mut apex = [0; 2];
    let mut behind = [false; 2];
    for (k, tri) in [t0, t1].into_iter().enumerate() {
        let (same, opposite) = mesh.tets_on_face(tri);
        // Exactly one tet: the other side holds a hex, a pyramid or nothing.
        let (r, is_behind) = match (same, opposite) {
            (Some(r), None) => (r, true),
            (None, Some(r)) => (r, false),
            _ => return Err(PyramidError::NotFacingTets(id)),
        };
        let t = r.tet().ok_or(PyramidError::NotFacingTets(id))?;
        tets[k] = t;
        apex[k] = mesh.tet(t).v[r.face() as usize];
        behind[k] = is_behind;
    }
    if behind[0] != behind[1] {
        return Err(PyramidError::NotFacingTets(id));
    }
    // A tet whose outward face is the triangle itself lies behind it, against the quad's normal:
    // the base is then the quad reversed.
    let mut base = if behind[0] { [q[0], q[3], q[2], q[1]] } else { q };
    // A pyramid's volume is measured on its base's 0-2 split. A boundary quad keeps its own 0-2
    // (the split the enclosed volume is defined on); any other quad (a hex face) starts the base
    // at its current diagonal, the split the hex on its other side is measured on, so a warped
    // interface is the same surface seen from both sides.
    if c.kind != ConstraintKind::Boundary {
        let [d, _] = c.diagonal.ends(q);
        if let Some(k) = base.iter().position(|&n| n == d) {
            base.rotate_left(k);
        }
    }
    Ok(QuadSite { constraint: id, base, tets, apex })
}
