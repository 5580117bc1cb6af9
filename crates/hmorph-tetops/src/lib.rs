//! The tetrahedral transformations of H-Morph (paper 3.7 and Table 1), node relocation and
//! Delaunay insertion: the only place, besides whole-cavity deletion, where tets are created or
//! destroyed.
//!
//! Every transformation has a *dry run*, a `plan_*` function that takes the mesh by shared
//! reference and either returns a [`Plan`] or says why the transformation cannot be applied
//! ([`Refusal`]): a tet would invert, a constrained face or edge would be destroyed, a fixed node
//! would move, the configuration is not the right one. [`Plan::apply`] then applies it all or
//! nothing and reports what it created and removed ([`Change`]). [`TetOps`] does both and counts
//! what it applied.
//!
//! ```
//! use hmorph_topo::mesh::build::kuhn_cube;
//! use hmorph_tetops::TetOps;
//! use hmorph_topo::DVec3;
//!
//! let mut mesh = kuhn_cube();
//! let mut ops = TetOps::default();
//! // Split the cube's inner diagonal at its middle: 6 tets become 12.
//! ops.edge_split(&mut mesh, 0, 7, 0.5).unwrap();
//! assert_eq!(mesh.tet_count(), 12);
//! assert!(hmorph_topo::validate(&mesh).is_empty());
//! // A centre node can be inserted too, Delaunay style.
//! let _ = DVec3::ZERO;
//! assert_eq!(ops.counters.edge_split, 1);
//! ```

mod collapse;
mod delaunay;
mod flips;
mod open;
mod outcome;
mod plan;
mod relocate;
mod split;
mod suppress;

pub use collapse::plan_edge_collapse;
pub use delaunay::{
    brio_order, delaunay_of_nodes, enclosing_box, hilbert_index, insert_points, locate, locate_by_walk, plan_insert,
    plan_insert_local, star_shaped_within, Inserter, Location,
};
pub use flips::{plan_swap22, plan_swap23, plan_swap32, plan_swap44, ring_triangle_tets};
pub use open::{open_link, MAX_OPENING_FLIPS};
pub use outcome::{Change, Counters, OpKind, Refusal};
pub use plan::{Plan, NEW_NODE};
pub use relocate::{plan_relocate, star_positive_at, Hold, BISECTION_STEPS};
pub use split::{plan_edge_split, plan_face_split, plan_tet_split};
pub use suppress::{
    best_ring_triangulation, best_ring_triangulation_with, plan_edge_suppress, plan_edge_suppress_improving,
    plan_edge_suppress_improving_above, plan_edge_suppress_requiring, plan_shell_chord, ring_triangle_quality,
    MAX_RING,
};

use glam::DVec3;
use hmorph_topo::mesh::{NodeId, TetId};
use hmorph_topo::Mesh;

/// Applies transformations and counts them. Each method is its `plan_*` dry run followed by
/// [`Plan::apply`]; on a refusal the mesh is unchanged and nothing is counted.
#[derive(Clone, Debug, Default)]
pub struct TetOps {
    /// How many of each transformation were applied.
    pub counters: Counters,
}

impl TetOps {
    /// Applies a plan made by one of the `plan_*` functions and counts it.
    pub fn apply(&mut self, mesh: &mut Mesh, plan: &Plan) -> Result<Change, Refusal> {
        let c = plan.apply(mesh)?;
        self.counters.record(plan.kind);
        Ok(c)
    }

    /// swap23 on face `f` of tet `t`.
    pub fn swap23(&mut self, mesh: &mut Mesh, t: TetId, f: u8) -> Result<Change, Refusal> {
        let p = plan_swap23(mesh, t, f)?;
        self.apply(mesh, &p)
    }

    /// swap32 on edge `a-b`.
    pub fn swap32(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId) -> Result<Change, Refusal> {
        let p = plan_swap32(mesh, a, b)?;
        self.apply(mesh, &p)
    }

    /// swap44 on edge `a-b` towards ring diagonal `diagonal` (0 or 1).
    pub fn swap44(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId, diagonal: usize) -> Result<Change, Refusal> {
        let p = plan_swap44(mesh, a, b, diagonal)?;
        self.apply(mesh, &p)
    }

    /// swap22 on edge `a-b`.
    pub fn swap22(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId) -> Result<Change, Refusal> {
        let p = plan_swap22(mesh, a, b)?;
        self.apply(mesh, &p)
    }

    /// face_split of face `f` of tet `t` at `p`.
    pub fn face_split(&mut self, mesh: &mut Mesh, t: TetId, f: u8, p: DVec3) -> Result<Change, Refusal> {
        let plan = plan_face_split(mesh, t, f, p)?;
        self.apply(mesh, &plan)
    }

    /// edge_split of `a-b` at parameter `s`.
    pub fn edge_split(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId, s: f64) -> Result<Change, Refusal> {
        let plan = plan_edge_split(mesh, a, b, s)?;
        self.apply(mesh, &plan)
    }

    /// Tet split of `t` at `p`.
    pub fn tet_split(&mut self, mesh: &mut Mesh, t: TetId, p: DVec3) -> Result<Change, Refusal> {
        let plan = plan_tet_split(mesh, t, p)?;
        self.apply(mesh, &plan)
    }

    /// edge_collapse of `a-b`.
    pub fn edge_collapse(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId) -> Result<Change, Refusal> {
        let plan = plan_edge_collapse(mesh, a, b)?;
        self.apply(mesh, &plan)
    }

    /// edge_suppress of `a-b` with the best ring triangulation.
    pub fn edge_suppress(&mut self, mesh: &mut Mesh, a: NodeId, b: NodeId) -> Result<Change, Refusal> {
        let plan = plan_edge_suppress(mesh, a, b)?;
        self.apply(mesh, &plan)
    }

    /// Relocates node `n` towards `target`, backing off where a neighbour would invert; returns
    /// the fraction of the move made.
    pub fn relocate(&mut self, mesh: &mut Mesh, n: NodeId, target: DVec3) -> Result<f64, Refusal> {
        let (plan, fraction) = plan_relocate(mesh, n, target)?;
        self.apply(mesh, &plan)?;
        Ok(fraction)
    }

    /// Delaunay insertion of a node at `p`, the walk starting at `hint`.
    pub fn insert(&mut self, mesh: &mut Mesh, p: DVec3, hint: TetId) -> Result<Change, Refusal> {
        let plan = plan_insert(mesh, p, hint)?;
        self.apply(mesh, &plan)
    }
}
