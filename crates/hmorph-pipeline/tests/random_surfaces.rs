//! Property test of the whole pipeline: random unions of boxes and random star-shaped surfaces
//! go through every stage to a finished mesh (each stage validates what it hands back: every
//! input quad a face of a hex or pyramid, every element positive) whose cells fill the enclosed
//! volume, with every element's scaled Jacobian above 0 as Verdict measures it.

use hmorph_pipeline::{check_surface, run_to, tetmesh_stage, RunOptions, Stage};
use hmorph_topo::quality::{cell_scaled_jacobian, cell_volume};
use hmorph_topo::surface::{generate, SurfaceMesh};
use proptest::prelude::*;

fn check(s: SurfaceMesh) -> Result<(), TestCaseError> {
    let surface = check_surface(s, "random").map_err(|e| TestCaseError::reject(e.to_string()))?;
    // The tet meshes `hmorph mesh` makes, with the first layer seeded.
    let tets = tetmesh_stage(&surface, &hmorph_recover::TetMeshOptions::for_front())
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let done = run_to(tets, Stage::Smooth, &RunOptions::default(), &mut |_| {})
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    prop_assert_eq!(done.stage, Stage::Smooth);
    let vol = done.to_volume();
    let mut total = 0.0;
    for c in &vol.cells {
        prop_assert!(cell_scaled_jacobian(c, &vol.points) > 0.0);
        total += cell_volume(c, &vol.points);
    }
    let want = done.enclosed_volume;
    prop_assert!((total - want).abs() <= hmorph_recover::tetmesh::VOLUME_BUDGET * want, "{} vs {}", total, want);
    // Smoothing never made any kind's worst element worse.
    let g = done.smoothing.as_ref().expect("the smooth stage ran");
    for (b, a) in [(g.before.tet, g.after.tet), (g.before.pyramid, g.after.pyramid), (g.before.hex, g.after.hex)] {
        prop_assert!(a.min_sj >= b.min_sj);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_unions_of_boxes(seed in any::<u64>(), count in 1usize..6) {
        check(generate::random_boxes(seed, count).unwrap())?;
    }

    #[test]
    fn random_star_shaped_surfaces(seed in any::<u64>(), n in 3usize..7) {
        check(generate::star_shaped(seed, n).unwrap())?;
    }
}
