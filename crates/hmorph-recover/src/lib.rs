//! Edge and face recovery and the boundary-constrained tetrahedralization (paper 3.2, 3.3, 3.8.3).
//!
//! This crate is filled by the tetmesh issue; it is empty until then.
