//! The setup the front's examples share: a surface read and checked, then its tet mesh.
use hmorph_recover::{tetmesh_with, TetMeshOptions};
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::Mesh;
use std::path::Path;

/// The boundary-constrained tet mesh of the surface at `path` as `hmorph mesh` makes it for the
/// front (`TetMeshOptions::for_front`: the first layer seeded; `FIRST_LAYER=0` for none), the
/// transformations' counters, and the volume it encloses (the surface's, with the tet stage's
/// recorded change for warped quads on their other diagonal).
pub fn tet_mesh_of(path: &Path) -> Result<(Mesh, TetOps, f64), Box<dyn std::error::Error>> {
    let s = hmorph_io::read_surface(path)?;
    let p = prepare_surface(s, &CheckOptions::default())?;
    let mut ops = TetOps::default();
    let mut opts = TetMeshOptions::for_front();
    if let Some(f) = std::env::var("FIRST_LAYER").ok().and_then(|v| v.parse().ok()) {
        opts.refine.first_layer = f;
    }
    let (mesh, tm) = tetmesh_with(&p.mesh, p.report.enclosed_volume, &mut ops, &opts)?;
    Ok((mesh, ops, p.report.enclosed_volume + tm.volume_change))
}
