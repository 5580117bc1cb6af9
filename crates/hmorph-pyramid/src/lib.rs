//! Pyramids between hexes and tets (paper 3.15).
//!
//! This crate is filled by the pyramid issue; it is empty until then.
