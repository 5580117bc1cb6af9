//! Table 1 tetrahedral transformations and Delaunay insertion (paper 3.7).
//!
//! This crate is filled by the tetops issue; it is empty until then.
