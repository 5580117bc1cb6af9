//! The boundary-constrained tetrahedral mesh of a quad surface (paper 3.2, 3.3) and the edge and
//! face recovery it is built with, which the advancing front uses again for every hex face
//! (3.8.3).
//!
//! ```
//! use hmorph_recover::tetmesh;
//! use hmorph_tetops::TetOps;
//! use hmorph_topo::surface::{generate::cube, prepare_surface, CheckOptions};
//! use hmorph_topo::validate;
//!
//! // The unit cube, 3 x 3 quads a face: every quad is two faces of the tets, nothing else is.
//! let surface = prepare_surface(cube(3, 1.0), &CheckOptions::default()).unwrap();
//! let (mesh, report) = tetmesh(&surface.mesh, surface.report.enclosed_volume, &mut TetOps::default()).unwrap();
//! assert!(validate(&mesh).is_empty());
//! assert_eq!(mesh.constraint_ids().count(), 6 * 9);
//! let volume: f64 = mesh.tet_ids().map(|t| hmorph_topo::quality::tet_volume(&mesh.tet_points(t))).sum();
//! assert!((volume - 1.0).abs() < 1e-12);
//! assert_eq!(report.recovery.perturbations, 0);
//! ```

pub mod boundary;
pub mod exterior;
pub mod improve;
pub mod memo;
pub mod recovery;
pub mod refine;
pub mod segment;
pub mod split;
pub mod tetmesh;

pub use memo::Unimproved;
pub use recovery::{recover_edge, recover_triangle, RecoveryError, RecoveryOptions, RecoveryStats};
pub use tetmesh::{tetmesh, tetmesh_with, TetMeshError, TetMeshOptions, TetMeshReport};
