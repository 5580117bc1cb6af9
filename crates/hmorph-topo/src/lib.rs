//! The foundation of hmorph: the mixed hex/pyramid/tet mesh store, exact geometric predicates,
//! Verdict-compatible quality metrics, the validator, and the checks of an input surface.
//!
//! Every later stage of H-Morph (Owen & Saigal 2000) works on the mesh store and proves, through
//! the validator, that the mesh stays valid at every step.
//!
//! Conventions used everywhere in hmorph:
//! - Coordinates are `f64` ([`glam::DVec3`]).
//! - Node orderings are VTK's: a tet `(0,1,2,3)` is positive when `3` lies on the side that the
//!   right-hand normal of `(0,1,2)` points to; a hex has bottom `0123` and top `4567` with `0123`
//!   counterclockwise seen from the top; a pyramid has base `0123`, counterclockwise seen from the apex `4`.
//! - Surface faces are oriented outward (counterclockwise seen from outside).
//!
//! ```
//! use hmorph_topo::{validate, DVec3, Mesh, NodeTag};
//! use hmorph_topo::quality::tet_scaled_jacobian;
//!
//! // One positive tet: the validator finds nothing wrong, its scaled Jacobian is that of a
//! // right-angled corner.
//! let mut mesh = Mesh::new();
//! let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
//! let n = p.map(|q| mesh.add_node(q, NodeTag::Interior));
//! let t = mesh.add_tet(n).unwrap();
//! assert!(validate(&mesh).is_empty());
//! assert!((tet_scaled_jacobian(&mesh.tet_points(t)) - 2f64.sqrt() / 2.0).abs() < 1e-12);
//!
//! // The same tet reversed: the validator's exact orientation test finds it.
//! let mut flipped = Mesh::new();
//! let m = p.map(|q| flipped.add_node(q, NodeTag::Interior));
//! flipped.add_tet([m[0], m[2], m[1], m[3]]).unwrap();
//! assert!(!validate(&flipped).is_empty());
//! ```

pub mod geom;
pub mod quality;
pub mod surface;
pub mod volume;

pub use glam::DVec3;
pub use surface::{Face, SurfaceMesh};
pub use volume::{Cell, CellKind, VolumeMesh};
pub mod mesh;
pub mod validate;

pub use mesh::{Mesh, MeshError, NodeId, NodeTag, TetId};
pub use validate::{validate, validate_with, ValidateOptions, Violation};
