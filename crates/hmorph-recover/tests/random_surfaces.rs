//! Property test: random unions of boxes and random star-shaped surfaces give valid,
//! boundary-conforming tet meshes of the enclosed volume, positive in floating point too.

use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::surface::{generate, prepare_surface, CheckOptions, SurfaceMesh};
use hmorph_topo::validate;
use proptest::prelude::*;

fn check(s: SurfaceMesh) -> Result<(), TestCaseError> {
    let p = prepare_surface(s, &CheckOptions::default()).map_err(|e| TestCaseError::reject(e.to_string()))?;
    let mut ops = TetOps::default();
    let (mesh, report) =
        tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let v = validate(&mesh);
    prop_assert!(v.is_empty(), "{} violations, first {:?}", v.len(), v.first());
    prop_assert!(report.volume_change.abs() <= hmorph_recover::tetmesh::VOLUME_BUDGET * p.report.enclosed_volume);
    for t in mesh.tet_ids() {
        prop_assert!(tet_scaled_jacobian(&mesh.tet_points(t)) > 0.0);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_unions_of_boxes(seed in any::<u64>(), count in 1usize..6) {
        check(generate::random_boxes(seed, count).unwrap())?;
    }

    #[test]
    fn random_star_shaped_surfaces(seed in any::<u64>(), n in 3usize..10) {
        check(generate::star_shaped(seed, n).unwrap())?;
    }
}

/// Found by the whole pipeline's property test: a star whose warped quads around one sharp
/// vertex no face pass recovers on their own diagonals; the run that recovers those diagonals
/// with the surface's edges keeps the enclosed volume (it used to flip one, 3.6e-5 of the volume
/// off, which `check_mesh.py` rejects).
#[test]
fn a_star_whose_warped_quads_need_their_diagonals_as_edges() {
    check(generate::star_shaped(9_202_506_596_639_948_384, 6).unwrap()).unwrap();
}
