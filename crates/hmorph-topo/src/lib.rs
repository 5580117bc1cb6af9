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
