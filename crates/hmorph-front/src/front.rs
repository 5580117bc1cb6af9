//! A front (paper 3.4): a quadrilateral between the hexes made so far (or the input surface) and
//! the tets still to be converted, with its level, its state and whether it is still to be done.

use crate::error::FailReason;
use hmorph_topo::geom::{quad_area, quad_normal, Diagonal};
use hmorph_topo::mesh::{ConstraintId, NodeId};
use hmorph_topo::{DVec3, Mesh};
use serde::Serialize;

/// Index of a front in [`crate::Fronts`].
pub type FrontId = u32;

/// Where a front is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FrontStatus {
    /// Still facing tets and waiting (or being tried) for a hex.
    Active,
    /// Still facing tets, but its last proto-hex failed; it is tried again only when its state
    /// changes (reclassification), up to the attempt limit.
    Failed(FailReason),
    /// A hex was built on it (or it became a face of one): it faces no tets any more.
    Done,
}

/// One front: a quad whose right-hand normal points into the tets it faces, the constrained
/// face that keeps its two triangles in the tet mesh, and its classification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Front {
    /// The quad's nodes, ordered so that the right-hand normal points into the tets (the
    /// paper's inward normal `N`).
    pub quad: [NodeId; 4],
    /// The constrained face standing for the quad (kind `Boundary` for the input surface,
    /// `Front` for a hex face). Its diagonal is the one the two triangles use now.
    pub constraint: ConstraintId,
    /// Layers of hexes between the quad and the input surface (0 on the surface).
    pub level: u32,
    /// The state bit field (3.5): bit `i` is set when the angle alpha at edge
    /// `quad[i]-quad[i+1]` to the adjacent front is below `3 pi / 4`.
    pub state: u8,
    /// Active, failed or done.
    pub status: FrontStatus,
    /// How many proto-hexes built on it have failed.
    pub failures: u32,
    /// Bumped at every push on a state list, so that older entries of the same front are stale.
    pub stamp: u32,
    /// The size its hexes should keep: for a surface quad its mean edge length, for a hex face
    /// the size of the base the hex was built on, so it is the size of the surface quad the
    /// layers grew from.
    pub size: f64,
}

impl Front {
    /// A new live front on `quad` (oriented into the tets), not yet classified or queued: state
    /// 0, no failures.
    pub fn new(quad: [NodeId; 4], constraint: ConstraintId, level: u32, size: f64) -> Front {
        Front { quad, constraint, level, state: 0, status: FrontStatus::Active, failures: 0, stamp: 0, size }
    }

    /// The diagonal its triangles use now, read from its constraint (recovery may flip it);
    /// `None` if the constraint is gone, which the store never lets happen to a live front.
    pub fn diagonal(&self, mesh: &Mesh) -> Option<Diagonal> {
        mesh.constraint_exists(self.constraint).then(|| mesh.constraint(self.constraint).diagonal)
    }

    /// The node positions of the quad.
    pub fn points(&self, mesh: &Mesh) -> [DVec3; 4] {
        self.quad.map(|n| mesh.pos(n))
    }

    /// The two triangles of the quad on its current diagonal, oriented into the tets.
    pub fn triangles(&self, mesh: &Mesh) -> Option<[[NodeId; 3]; 2]> {
        self.diagonal(mesh).map(|d| d.triangles(self.quad))
    }

    /// The inward normal `N` of 3.5: the mean of its two triangles' unit normals.
    pub fn normal(&self, mesh: &Mesh) -> DVec3 {
        quad_normal(self.points(mesh), self.diagonal(mesh).unwrap_or(Diagonal::D02))
    }

    /// The area of its two triangles.
    pub fn area(&self, mesh: &Mesh) -> f64 {
        quad_area(self.points(mesh), self.diagonal(mesh).unwrap_or(Diagonal::D02))
    }

    /// The position of `n` in the quad, if it is one of its nodes.
    pub fn index_of(&self, n: NodeId) -> Option<usize> {
        self.quad.iter().position(|&x| x == n)
    }

    /// The index `j` at which the quad runs edge `a-b` the other way (`quad[j] == b`,
    /// `quad[j + 1] == a`), as a front sharing that edge with another on the same side does.
    pub fn reversed_edge(&self, a: NodeId, b: NodeId) -> Option<usize> {
        (0..4).find(|&j| self.quad[j] == b && self.quad[(j + 1) % 4] == a)
    }

    /// Whether `a-b` is one of the quad's four edges (either direction; not the diagonal).
    pub fn has_edge(&self, a: NodeId, b: NodeId) -> bool {
        (0..4).any(|i| {
            let (x, y) = (self.quad[i], self.quad[(i + 1) % 4]);
            (x == a && y == b) || (x == b && y == a)
        })
    }

    /// Whether it still faces tets (active or failed).
    pub fn is_live(&self) -> bool {
        self.status != FrontStatus::Done
    }

    /// The state (3.5) as the number of edges with alpha below `3 pi / 4`: 0 to 4, the five
    /// states of Figure 3.
    pub fn rank(&self) -> usize {
        (self.state & 0xF).count_ones() as usize
    }
}

/// Rotates a quad so that it starts at index `r` (same cyclic order, same orientation).
pub fn rotate(q: [NodeId; 4], r: usize) -> [NodeId; 4] {
    [q[r % 4], q[(r + 1) % 4], q[(r + 2) % 4], q[(r + 3) % 4]]
}
