//! A planned transformation: the tets it removes and the tets it creates, checked in full before
//! anything changes (the dry run), then applied all or nothing.

use crate::outcome::{Change, OpKind, Refusal};
use glam::DVec3;
use hmorph_topo::geom::is_positive;
use hmorph_topo::mesh::*;
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::{Mesh, NodeTag};

/// Stands for the node a transformation adds, in [`Plan::create`], until it exists.
pub const NEW_NODE: NodeId = u32::MAX - 1;

/// A checked transformation, ready to apply. Made by the `plan_*` functions, which are the dry
/// runs: a plan exists only if the transformation can be applied to the mesh as it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Which transformation this is.
    pub kind: OpKind,
    /// Tets to remove.
    pub remove: Vec<TetId>,
    /// Tets to create, positive in this order; [`NEW_NODE`] stands for `new_node`.
    pub create: Vec<[NodeId; 4]>,
    /// Position of a node to add (interior).
    pub new_node: Option<DVec3>,
    /// Nodes to move, and where.
    pub moves: Vec<(NodeId, DVec3)>,
    /// A node that no tet uses afterwards, to remove (edge collapse).
    pub remove_node: Option<NodeId>,
    /// A constrained quad whose diagonal this transformation flips (swap22).
    pub flip_diagonal: Option<ConstraintId>,
}

impl Plan {
    pub(crate) fn new(kind: OpKind) -> Self {
        Plan {
            kind,
            remove: Vec::new(),
            create: Vec::new(),
            new_node: None,
            moves: Vec::new(),
            remove_node: None,
            flip_diagonal: None,
        }
    }

    /// The worst Verdict scaled Jacobian of the tets the plan creates (1 if it creates none).
    pub fn worst_quality(&self, mesh: &Mesh) -> f64 {
        self.create
            .iter()
            .map(|t| tet_scaled_jacobian(&self.points(mesh, *t)))
            .fold(1.0, f64::min)
    }

    /// Positions of a planned tet's nodes, with moves and the new node applied.
    pub fn points(&self, mesh: &Mesh, t: [NodeId; 4]) -> [DVec3; 4] {
        t.map(|n| self.position(mesh, n))
    }

    /// Where node `n` is once the plan is applied.
    pub fn position(&self, mesh: &Mesh, n: NodeId) -> DVec3 {
        if n == NEW_NODE {
            return self.new_node.unwrap_or(DVec3::NAN);
        }
        self.moves
            .iter()
            .find(|m| m.0 == n)
            .map_or_else(|| mesh.pos(n), |m| m.1)
    }

    /// Checks what every plan must satisfy: created tets positive (exact), no constrained face or
    /// edge of the removed tets lost (except the flipped quad's diagonal), no fixed node moved or
    /// removed. The `plan_*` functions call it last.
    pub(crate) fn check(self, mesh: &Mesh) -> Result<Plan, Refusal> {
        for &t in &self.create {
            let p = self.points(mesh, t);
            if !is_positive(p[0], p[1], p[2], p[3]) {
                return Err(Refusal::Inverted(t));
            }
        }
        for &(n, _) in &self.moves {
            if mesh.node(n).tag == NodeTag::Boundary {
                return Err(Refusal::FixedNode(n));
            }
        }
        if let Some(n) = self.remove_node {
            if mesh.node(n).tag == NodeTag::Boundary {
                return Err(Refusal::FixedNode(n));
            }
        }
        let flipped = self.flip_diagonal.map(|q| mesh.constraint(q).face);
        for &t in &self.remove {
            for f in 0..4u8 {
                let face = mesh.tet_face(t, f);
                let Some(id) = mesh.constraint_of_triangle(face) else {
                    continue;
                };
                if Some(id) == self.flip_diagonal {
                    continue;
                }
                let key = tri_key(face);
                if !self
                    .create
                    .iter()
                    .any(|c| TET_FACES.iter().any(|fi| tri_key(fi.map(|i| c[i])) == key))
                {
                    return Err(Refusal::ConstrainedFace(face));
                }
            }
            let v = mesh.tet(t).v;
            for [i, j] in TET_EDGES {
                let (a, b) = (v[i], v[j]);
                if !mesh.is_constrained_edge(a, b) {
                    continue;
                }
                if flipped.is_some() && mesh.quad_with_diagonal(a, b) == self.flip_diagonal {
                    continue;
                }
                if !self.create.iter().any(|c| c.contains(&a) && c.contains(&b)) {
                    return Err(Refusal::ConstrainedEdge(edge_key(a, b)));
                }
            }
        }
        Ok(self)
    }

    /// Applies the plan: all or nothing. Fails only if the mesh changed since the plan was made
    /// (the plan is then stale); the mesh is then restored.
    pub fn apply(&self, mesh: &mut Mesh) -> Result<Change, Refusal> {
        let mut change = Change::default();
        let mut old = Vec::with_capacity(self.remove.len());
        for &t in &self.remove {
            match mesh.remove_tet(t) {
                Ok(tet) => {
                    old.push(tet.v);
                    change.removed.push(t);
                }
                Err(_) => {
                    restore(mesh, &[], &old, None);
                    return Err(Refusal::NotApplicable(
                        "stale plan: a tet to remove is gone",
                    ));
                }
            }
        }
        let new_node = self.new_node.map(|p| mesh.add_node(p, NodeTag::Interior));
        change.new_node = new_node;
        let old_pos: Vec<(NodeId, DVec3)> =
            self.moves.iter().map(|&(n, _)| (n, mesh.pos(n))).collect();
        for &(n, p) in &self.moves {
            mesh.set_pos(n, p);
        }
        for c in &self.create {
            let v = c.map(|n| {
                if n == NEW_NODE {
                    new_node.unwrap_or(NONE)
                } else {
                    n
                }
            });
            match mesh.add_tet(v) {
                Ok(t) => change.created.push(t),
                Err(_) => {
                    for &(n, p) in &old_pos {
                        mesh.set_pos(n, p);
                    }
                    restore(mesh, &change.created, &old, new_node);
                    return Err(Refusal::NotApplicable(
                        "stale plan: a created tet does not fit",
                    ));
                }
            }
        }
        if let Some(n) = self.remove_node {
            if mesh.remove_node(n).is_ok() {
                change.removed_node = Some(n);
            }
        }
        if let Some(q) = self.flip_diagonal {
            mesh.flip_constraint_diagonal(q);
        }
        Ok(change)
    }
}

fn restore(mesh: &mut Mesh, created: &[TetId], old: &[[NodeId; 4]], new_node: Option<NodeId>) {
    for &t in created {
        let _ = mesh.remove_tet(t);
    }
    for &v in old {
        let _ = mesh.add_tet(v);
    }
    if let Some(n) = new_node {
        let _ = mesh.remove_node(n);
    }
}
