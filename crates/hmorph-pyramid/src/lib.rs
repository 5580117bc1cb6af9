//! Pyramids between hexes and tets (paper 3.15; Owen, Canann & Saigal 1997): every quad that still
//! faces tets, a hex face or a boundary quad where no hex formed, becomes the base of a pyramid,
//! so the final mesh of hexes, pyramids and tets conforms with standard elements (no quad face
//! touches triangles).
//!
//! For each such quad ([`site`](fn@site)): if its two tets share their fourth node, they merge
//! into the pyramid; else transformations of the tets at the quad (swap23, edge suppress, which
//! covers swap32 and swap44) are tried until they do; else an apex node is placed inside, above the
//! quad's centroid, and the region of the tets at the quad is fanned from it. Among the ways that
//! work, the one whose pyramid and neighbouring tets have the best worst scaled Jacobian is kept.
//! Each quad is worked on inside a mesh checkpoint: it becomes a pyramid whole, or the mesh is as
//! it was. Where no way works, the pyramids around the quad are redone to give it room, then its
//! corners are pushed into the hex behind it ([`push::push_and_form`]), and else that hex goes
//! back to the tets its volume is measured on ([`dissolve_hex`]), so that the final mesh
//! conforms. See `docs/pyramid.md`.
//!
//! ```
//! use hmorph_pyramid::form_pyramids;
//! use hmorph_recover::tetmesh;
//! use hmorph_tetops::TetOps;
//! use hmorph_topo::surface::{generate::cube, prepare_surface, CheckOptions};
//! use hmorph_topo::{validate_with, ValidateOptions};
//!
//! // Straight from the tet mesh, with no hex at all: every boundary quad gets its pyramid, and
//! // the mesh passes the finished-mesh checks (every input quad a face of a pyramid or hex).
//! let surface = prepare_surface(cube(2, 1.0), &CheckOptions::default()).unwrap();
//! let mut ops = TetOps::default();
//! let (mut mesh, _) = tetmesh(&surface.mesh, 1.0, &mut ops).unwrap();
//! let report = form_pyramids(&mut mesh, &mut ops);
//! assert_eq!(report.quads, 24);
//! assert_eq!(report.quads_left, 0);
//! assert_eq!(mesh.pyramid_count(), 24);
//! assert!(validate_with(&mesh, &ValidateOptions::finished()).is_empty());
//! ```

pub mod dissolve;
pub mod error;
pub mod form;
pub mod push;
pub mod site;

pub use dissolve::{dissolve_hex, pyramid_to_tets, Dissolved};
pub use error::PyramidError;
pub use form::{
    form_pyramid, form_pyramid_carved, form_pyramid_with_floor, form_pyramids, PyramidOutcome, PyramidReport, Way,
};
pub use site::{quads_facing_tets, site, QuadSite};
