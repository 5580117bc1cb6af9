//! The H-Morph advancing front (Owen & Saigal 2000, sections 3.4-3.13): fronts, states, the
//! priority of fronts, proto-hexes, side and top faces recovered from the tets, tet deletion and
//! hex formation, local smoothing and reclassification.
//!
//! Entry points: [`advance`](fn@advance) runs the whole front; [`Advancer::step`] forms (or gives up) one
//! proto-hex at a time, for callers that check the mesh in between. Every proto-hex is tried
//! inside a mesh checkpoint: it is committed whole as one hex, or rolled back whole, so the mixed
//! mesh is valid after every step. See `docs/front.md`.
//!
//! ```
//! use hmorph_front::{advance, FrontOptions};
//! use hmorph_recover::tetmesh;
//! use hmorph_tetops::TetOps;
//! use hmorph_topo::surface::{generate::cube, prepare_surface, CheckOptions};
//! use hmorph_topo::validate;
//!
//! let surface = prepare_surface(cube(2, 1.0), &CheckOptions::default()).unwrap();
//! let mut ops = TetOps::default();
//! let (mut mesh, _) = tetmesh(&surface.mesh, 1.0, &mut ops).unwrap();
//! let report = advance(&mut mesh, &mut ops, &FrontOptions::default()).unwrap();
//! // The front turned tets into hexes and left a valid mixed mesh.
//! assert!(report.hexes > 0);
//! assert_eq!(mesh.hex_count() as u64, report.hexes);
//! assert!(validate(&mesh).is_empty());
//! ```

pub mod advance;
pub mod cleanup;
pub mod closure;
pub mod edge;
pub mod error;
pub mod faces;
pub mod fold;
pub mod front;
pub mod hexform;
pub mod keepout;
pub mod layer_seeds;
pub mod params;
pub mod planar;
pub mod proto;
pub mod report;
pub mod seam;
pub mod state;
pub mod store;

pub use advance::{advance, Advancer, Step};
pub use error::{FailReason, FrontError};
pub use front::{Front, FrontId, FrontStatus};
pub use keepout::KeepOut;
pub use params::FrontOptions;
pub use proto::ProtoHex;
pub use report::FrontReport;
pub use store::Fronts;
