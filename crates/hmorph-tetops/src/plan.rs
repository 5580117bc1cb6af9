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
    /// Whether the plan retriangulates open faces (faces with no tet beyond) of the removed tets,
    /// as swap22 does with two coplanar open faces; otherwise the outside is kept face for face.
    pub reshapes_open_faces: bool,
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
            reshapes_open_faces: false,
        }
    }

    /// An empty plan that adds a node at `p`: the start of a custom retriangulation (remove some
    /// tets, create others joined to [`NEW_NODE`]), which [`Plan::checked`] then verifies.
    pub fn new_insertion(p: DVec3) -> Self {
        let mut plan = Plan::new(OpKind::Insert);
        plan.new_node = Some(p);
        plan
    }

    /// The fan from a new node at `p` of the outside faces of `region` (faces whose neighbour is
    /// not in `region`): the retriangulation a Delaunay cavity gets, and any star-shaped region.
    /// Checked like every plan; [`Plan::apply`] then confirms the fan fills the region.
    pub fn fan(mesh: &Mesh, region: &[TetId], p: DVec3) -> Result<Plan, Refusal> {
        let mut plan = Plan::new_insertion(p);
        plan.remove = region.to_vec();
        // A region that is a ball of k tets has 2k + 2 outside faces: room for them at once, not
        // the doublings of a growing vec (the pyramid stage builds half a million fans per model).
        plan.create.reserve(2 * region.len() + 2);
        for &t in region {
            for f in 0..4u8 {
                if mesh.tet(t).adj[f as usize].tet().is_some_and(|u| region.contains(&u)) {
                    continue;
                }
                let [x, y, z] = mesh.tet_face(t, f);
                // (x, y, z) is outward from the region, so the new node is behind it.
                plan.create.push([x, z, y, NEW_NODE]);
            }
        }
        plan.check(mesh)
    }

    /// Runs every check a plan must pass (see `plan_*`): created tets positive, no constrained
    /// face or edge lost, no fixed node moved. [`Plan::apply`] also checks that the created tets
    /// fill exactly the space of the removed ones.
    pub fn checked(self, mesh: &Mesh) -> Result<Plan, Refusal> {
        self.check(mesh)
    }

    /// The worst Verdict scaled Jacobian of the tets the plan creates (1 if it creates none).
    pub fn worst_quality(&self, mesh: &Mesh) -> f64 {
        self.create.iter().map(|t| tet_scaled_jacobian(&self.points(mesh, *t))).fold(1.0, f64::min)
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
        self.moves.iter().find(|m| m.0 == n).map_or_else(|| mesh.pos(n), |m| m.1)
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
            if !mesh.node(n).tag.is_movable() {
                return Err(Refusal::FixedNode(n));
            }
        }
        if let Some(n) = self.remove_node {
            if !mesh.node(n).tag.is_movable() {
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
                if !self.create.iter().any(|c| TET_FACES.iter().any(|fi| tri_key(fi.map(|i| c[i])) == key)) {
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

    /// Applies the plan: all or nothing. Fails only if the plan does not fit the mesh (it is
    /// stale, or its tets do not fill exactly the space of the removed ones); the mesh is then
    /// restored.
    ///
    /// The new tets are linked without searching the mesh: each of their faces is either a face
    /// on the outside of the removed tets, whose neighbour beyond is known, or a face shared with
    /// another new tet. Every outside face must be used exactly once, which also checks that the
    /// new tets fill the same polyhedron.
    pub fn apply(&self, mesh: &mut Mesh) -> Result<Change, Refusal> {
        if self.remove.iter().any(|&t| !mesh.tet_exists(t))
            || (1..self.remove.len()).any(|i| self.remove[..i].contains(&self.remove[i]))
        {
            return Err(Refusal::NotApplicable("stale plan: a tet to remove is gone"));
        }
        // The outside of the removed tets: each face (sorted) with the face beyond it (or none).
        let mut removed_sorted = self.remove.clone();
        removed_sorted.sort_unstable();
        let mut faces: Vec<([NodeId; 3], FaceRef, bool)> =
            Vec::with_capacity(4 * (self.remove.len() + self.create.len()));
        for &t in &self.remove {
            for f in 0..4u8 {
                let r = mesh.tet(t).adj[f as usize];
                if r.tet().is_some_and(|u| removed_sorted.binary_search(&u).is_ok()) {
                    continue;
                }
                faces.push((tri_key(mesh.tet_face(t, f)), r, false));
            }
        }
        let mut old = Vec::with_capacity(self.remove.len());
        let mut change = Change {
            removed: Vec::with_capacity(self.remove.len()),
            created: Vec::with_capacity(self.create.len()),
            ..Change::default()
        };
        for &t in &self.remove {
            if let Ok(tet) = mesh.remove_tet(t) {
                old.push(tet.v);
                change.removed.push(t);
            }
        }
        let new_node = self.new_node.map(|p| mesh.add_node(p, NodeTag::Interior));
        change.new_node = new_node;
        let old_pos: Vec<(NodeId, DVec3)> = self.moves.iter().map(|&(n, _)| (n, mesh.pos(n))).collect();
        for &(n, p) in &self.moves {
            mesh.set_pos(n, p);
        }
        let fail = |mesh: &mut Mesh, change: &Change, msg: &'static str| {
            for &(n, p) in &old_pos {
                mesh.set_pos(n, p);
            }
            restore(mesh, &change.created, &old, new_node);
            Err(Refusal::NotApplicable(msg))
        };
        for c in &self.create {
            let v = c.map(|n| if n == NEW_NODE { new_node.unwrap_or(NONE) } else { n });
            match mesh.add_tet_unlinked(v) {
                Ok(t) => change.created.push(t),
                Err(_) => return fail(mesh, &change, "stale plan: a created tet does not fit"),
            }
        }
        // Link by sorting: each face key appears twice (outside and new, or two new tets), or
        // once where swap22 retriangulates open faces.
        for &t in &change.created {
            for f in 0..4u8 {
                faces.push((tri_key(mesh.tet_face(t, f)), FaceRef::new(t, f), true));
            }
        }
        faces.sort_unstable_by_key(|x| x.0);
        let mut i = 0;
        while i < faces.len() {
            let mut j = i + 1;
            while j < faces.len() && faces[j].0 == faces[i].0 {
                j += 1;
            }
            match j - i {
                // Two outside faces cannot share a key: only a new tet may pair with one.
                2 if faces[i].2 || faces[i + 1].2 => mesh.link_faces(faces[i].1, faces[i + 1].1),
                1 if self.reshapes_open_faces && (faces[i].2 || faces[i].1.is_none()) => {}
                _ => return fail(mesh, &change, "the new tets do not fill the space of the removed ones"),
            }
            i = j;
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
