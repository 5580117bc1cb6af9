//! Mesh file formats for hmorph (filled by the foundation issue).
