//! Local smoothing of the advancing front (paper 3.11): after each hex is formed, the nodes at
//! and near it move so that the hexes built on it next start from the best possible shape.
//!
//! The crate knows hexes, tets and which edges the current proto-hex made, but no front types, so
//! the front calls it and other tools can use it alone.
//!
//! - [`classify`] / [`surroundings`]: a node is [`NodeKind::Fixed`] (an input node; a pinned one is
//!   classified by its elements and moves only within the planes it is held to), surrounded by tets only or by
//!   hexes only (Laplacian), or a front node: a *row* node if some edge at it is surrounded by
//!   hexes only, else a *corner* node.
//! - Corner nodes: eq. 5-7 ([`corner`]), with `c_k = 0` on the edges the current proto-hex made
//!   ([`ProtoHex`]).
//! - Row nodes: eq. 8-19 ([`row`]): isoparametric position, squareness `Delta_b`, angular
//!   smoothness `Delta_c`, averaged over the all-hex edges.
//! - [`smooth_node`] moves the node through `hmorph_tetops`' node relocation (no tet or hex corner
//!   inverts) and keeps a move only where the worst hex scaled Jacobian at the node does not fall
//!   (else it is halved, then refused). It reports what it did in a [`SmoothMove`].
//!
//! ```
//! use hmorph_smooth::{classify, smooth_node, NodeKind, Outcome};
//! use hmorph_topo::mesh::build::kuhn_grid;
//! use hmorph_topo::DVec3;
//!
//! // The centre node of a 2 x 2 x 2 Freudenthal grid is surrounded by tets only.
//! let mut mesh = kuhn_grid(2);
//! let centre = 1 + 3 + 9;
//! assert_eq!(classify(&mesh, centre), Ok(NodeKind::TetLaplacian));
//! mesh.set_pos(centre, DVec3::new(1.2, 0.9, 1.1));
//! let mv = smooth_node(&mut mesh, centre, None).unwrap();
//! assert_eq!(mv.outcome, Outcome::Kept);
//! assert!((mesh.pos(centre) - DVec3::ONE).length() < 1e-12);
//! ```
//!
//! Every equation group is a pure function over `DVec3` in [`corner`] and [`row`]; the readings
//! of the garbled equations (12-13, 15, 18) are in `docs/smoothing.md`.

mod classify;
pub mod corner;
mod error;
pub mod frame;
pub mod global;
pub mod row;
mod smooth;

pub use classify::{classify, surroundings, AllHexEdge, NodeKind, Surroundings};
pub use error::SmoothError;
pub use global::{smooth_globally, smooth_globally_except, GlobalOptions, GlobalReport, MeshQuality};
pub use smooth::{
    corner_target, edge_fan, row_target, smooth_node, smooth_nodes, smooth_with, target, worst_hex_sj_at, Outcome,
    ProtoHex, Refused, SmoothMove, QUALITY_BACKOFFS,
};
