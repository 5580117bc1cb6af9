//! Local and global smoothing (paper 3.11, 3.14).
//!
//! This crate is filled by the smoothing issues; it is empty until then.
