//! Closed surfaces of triangles and quadrilaterals: the input of the pipeline, its checks
//! ([`prepare_surface`]) and test surfaces ([`generate`]). The rules are in `docs/surface.md`.

mod bvh;
pub mod check;
pub mod diagonals;
pub mod error;
pub mod exact;
pub mod generate;
pub mod intersect;
pub mod merge;
pub mod orient;
pub mod report;
pub mod topology;

pub use check::{prepare_surface, CheckOptions, PreparedSurface};
pub use diagonals::{orient_diagonals, DiagonalReport};
pub use error::SurfaceError;
pub use report::{ComponentReport, SurfaceReport};

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// One face of a surface: a triangle or a quadrilateral, by node index, counterclockwise seen from
/// outside the volume.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Face {
    /// A triangle.
    Tri([u32; 3]),
    /// A quadrilateral; its nodes are in cyclic order.
    Quad([u32; 4]),
}

impl Face {
    /// The face's nodes in cyclic order (3 or 4 of them).
    pub fn nodes(&self) -> &[u32] {
        match self {
            Face::Tri(n) => n,
            Face::Quad(n) => n,
        }
    }

    /// The same face with its orientation reversed (first node kept).
    pub fn reversed(&self) -> Face {
        match *self {
            Face::Tri([a, b, c]) => Face::Tri([a, c, b]),
            Face::Quad([a, b, c, d]) => Face::Quad([a, d, c, b]),
        }
    }
}

/// A polygonal surface of triangles and quads, as read from a file. Nothing about it is checked
/// on construction: the checks of this module say whether the pipeline accepts it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SurfaceMesh {
    /// Node coordinates.
    pub points: Vec<DVec3>,
    /// Faces, by index into `points`.
    pub faces: Vec<Face>,
}
