//! The H-Morph advancing front: fronts, states, proto-hexes (paper 3.4-3.13).
//!
//! This crate is filled by the front issue; it is empty until then.
