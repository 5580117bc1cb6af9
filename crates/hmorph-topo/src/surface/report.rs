//! What the checks found out about an accepted surface, for the user and for JSON output.

use serde::{Deserialize, Serialize};

/// Facts about one connected component of an accepted surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ComponentReport {
    /// Lowest face id of the component (components are numbered in this order).
    pub first_face: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of edges.
    pub edges: usize,
    /// Number of faces.
    pub faces: usize,
    /// `nodes - edges + faces`.
    pub euler_characteristic: i64,
    /// `(2 - euler_characteristic) / 2`: 0 for a sphere, 1 for a torus.
    pub genus: i64,
    /// Signed enclosed volume after orientation: positive for an outer skin, negative for a cavity.
    pub volume: f64,
    /// How many other components enclose this one (0 for an outer skin, 1 for a cavity).
    pub depth: usize,
    /// Whether the component was reversed to face outward.
    pub flipped: bool,
}

/// The report on an accepted surface. All counts are after merging and dropping unused nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceReport {
    /// Number of nodes.
    pub nodes: usize,
    /// Number of quadrilaterals.
    pub quads: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Number of edges.
    pub edges: usize,
    /// Number of connected components (faces joined through edges).
    pub components: usize,
    /// `nodes - edges + faces` of the whole surface (the sum over components).
    pub euler_characteristic: i64,
    /// Sum of the components' genera.
    pub genus: i64,
    /// Volume enclosed (outer skins minus cavities), by the divergence theorem on the
    /// triangulation with quads split on diagonal 0-2.
    pub enclosed_volume: f64,
    /// Whether the number of quads is even: Mitchell's necessary condition for a hex mesh bounded
    /// by them (every hex has 6 faces, inner faces count twice).
    pub even_quads: bool,
    /// Quads whose diagonal is not free (`crate::geom::quad_diagonal_is_free`): each keeps its
    /// 0-2 split, and so fixes the split of the hex on it.
    #[serde(default)]
    pub warped_quads: usize,
    /// Edges between two warped quads whose 0-2 diagonals end at different nodes of it: the
    /// hexes on the two cannot split their shared face alike unless it is planar
    /// ([`super::diagonals`]; `hmorph diagonals` turns them, changing the enclosed volume).
    #[serde(default)]
    pub warped_edges_disagreeing: usize,
    /// Smallest quad beta ([`crate::quality::quad_beta`]); `None` without quads.
    pub quad_beta_min: Option<f64>,
    /// Mean quad beta; `None` without quads.
    pub quad_beta_mean: Option<f64>,
    /// Input nodes merged into an earlier duplicate.
    pub merged_nodes: usize,
    /// Input nodes (after merging) that no face used, dropped.
    pub unused_nodes_removed: usize,
    /// Whether any component was reversed to face outward.
    pub flipped: bool,
    /// The components that were reversed.
    pub flipped_components: Vec<usize>,
    /// One entry per component.
    pub component_details: Vec<ComponentReport>,
}
