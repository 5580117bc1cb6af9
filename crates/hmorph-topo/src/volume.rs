//! A flat volume mesh of tets, pyramids and hexes: the exchange form that files are read into and
//! written from. The mesh store ([`crate::Mesh`]) is built from it and compacted into it.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The kind of a volume element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum CellKind {
    /// Tetrahedron, 4 nodes.
    Tet,
    /// Pyramid, 5 nodes: base quad then apex.
    Pyramid,
    /// Hexahedron, 8 nodes.
    Hex,
}

impl CellKind {
    /// Number of nodes of an element of this kind.
    pub fn node_count(self) -> usize {
        match self {
            CellKind::Tet => 4,
            CellKind::Pyramid => 5,
            CellKind::Hex => 8,
        }
    }

    /// The lower-case name used in reports and JSON (`"tet"`, `"pyramid"`, `"hex"`).
    pub fn name(self) -> &'static str {
        match self {
            CellKind::Tet => "tet",
            CellKind::Pyramid => "pyramid",
            CellKind::Hex => "hex",
        }
    }
}

/// One volume element, nodes in VTK order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Cell {
    /// Tetrahedron.
    Tet([u32; 4]),
    /// Pyramid: base `0123`, apex `4`.
    Pyramid([u32; 5]),
    /// Hexahedron: bottom `0123`, top `4567`.
    Hex([u32; 8]),
}

impl Cell {
    /// The element's kind.
    pub fn kind(&self) -> CellKind {
        match self {
            Cell::Tet(_) => CellKind::Tet,
            Cell::Pyramid(_) => CellKind::Pyramid,
            Cell::Hex(_) => CellKind::Hex,
        }
    }

    /// The element's nodes in VTK order.
    pub fn nodes(&self) -> &[u32] {
        match self {
            Cell::Tet(n) => n,
            Cell::Pyramid(n) => n,
            Cell::Hex(n) => n,
        }
    }
}

/// A volume mesh in flat form. `levels`, when present, has one entry per cell: the front level of a
/// hex (its layer counted from the boundary, 0 for hexes on the input surface) and `-1` otherwise.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct VolumeMesh {
    /// Node coordinates.
    pub points: Vec<DVec3>,
    /// Elements, by index into `points`.
    pub cells: Vec<Cell>,
    /// Optional per-cell front level (see the type's documentation).
    pub levels: Option<Vec<i32>>,
}
