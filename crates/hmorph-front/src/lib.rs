//! The H-Morph advancing front (Owen & Saigal 2000, sections 3.4-3.13): fronts, states, the
//! priority of fronts, proto-hexes, side and top faces recovered from the tets, tet deletion and
//! hex formation, local smoothing and reclassification.
//!
//! Entry points: [`advance`] runs the whole front; [`Advancer::step`] forms (or gives up) one
//! proto-hex at a time, for callers that check the mesh in between. Every proto-hex is tried
//! inside a mesh checkpoint: it is committed whole as one hex, or rolled back whole, so the mixed
//! mesh is valid after every step. See `docs/front.md`.

pub mod advance;
pub mod cleanup;
pub mod closure;
pub mod edge;
pub mod error;
pub mod faces;
pub mod front;
pub mod hexform;
pub mod params;
pub mod proto;
pub mod report;
pub mod seam;
pub mod state;
pub mod store;

pub use advance::{advance, Advancer, Step};
pub use error::{FailReason, FrontError};
pub use front::{Front, FrontId, FrontStatus};
pub use params::FrontOptions;
pub use proto::ProtoHex;
pub use report::FrontReport;
pub use store::Fronts;
