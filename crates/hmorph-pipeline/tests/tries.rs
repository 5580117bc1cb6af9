//! The pipeline from several tet meshes (`run_tries`): the try kept is the one with the largest
//! hex share, try 0 is the plain pipeline bit for bit, every try's figures are pinned per
//! fixture (`tests/snapshots/tries__*.snap`), and the result does not depend on the number of
//! threads the tries run on.

use hmorph_pipeline::{
    hex_volume_pct, read_surface, run_to, run_tries, tetmesh_stage, try_radius_factor, RunOptions, Stage, Surface,
    MAX_TRIES,
};
use hmorph_recover::TetMeshOptions;
use hmorph_topo::{validate_with, ValidateOptions};
use std::path::Path;

fn fixture(name: &str) -> Surface {
    read_surface(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name)).expect("bundled fixture")
}

#[test]
fn the_tries_radius_factors_start_at_the_default_and_are_all_different() {
    let base = TetMeshOptions::default().refine.radius_factor;
    assert_eq!(try_radius_factor(base, 0), base);
    let factors: Vec<f64> = (0..MAX_TRIES).map(|i| try_radius_factor(base, i)).collect();
    for (i, a) in factors.iter().enumerate() {
        assert!((a - base).abs() <= 0.1 + 1e-12, "try {i}: {a}");
        for b in &factors[..i] {
            assert!((a - b).abs() > 1e-3, "try {i} repeats {b}");
        }
    }
}

/// Blocky's four tries: the kept one has the largest share, its
/// mesh is the finished, valid mesh its outcome describes, and try 0 is the pipeline run once
/// from the default tet mesh.
#[test]
fn the_try_kept_has_the_largest_hex_share_and_try_0_is_the_plain_pipeline() {
    let surface = fixture("blocky.obj");
    let opts = RunOptions::default();
    let tries = run_tries(&surface, &TetMeshOptions::default(), &opts, Stage::Smooth, 4, false, &|_, _| {}).unwrap();
    assert_eq!(tries.outcomes.len(), 4);
    let best = tries.outcomes.iter().map(|o| o.hex_volume_pct).fold(f64::NEG_INFINITY, f64::max);
    let kept_share = tries.outcomes[tries.chosen].hex_volume_pct;
    assert!(kept_share >= best - hmorph_pipeline::tries::SHARE_TIE, "{:?}", tries.outcomes);
    let kept = &tries.best.result;
    assert_eq!(kept.stage, Stage::Smooth);
    assert!(tries.best.earlier.is_empty(), "without keep, the result only");
    assert_eq!(hex_volume_pct(kept), kept_share);
    assert_eq!(kept.mesh.hex_count(), tries.outcomes[tries.chosen].hexes);
    assert_eq!(kept.tet_options.refine.radius_factor, tries.outcomes[tries.chosen].radius_factor);
    let finished = ValidateOptions { finished: true, ..ValidateOptions::default() };
    assert!(validate_with(&kept.mesh, &finished).is_empty());
    // Blocky's tries differ (its front is sensitive to the tet mesh), so the choice matters.
    assert!(tries.outcomes.iter().any(|o| o.hex_volume_pct < best), "{:?}", tries.outcomes);

    let plain = run_to(tetmesh_stage(&surface, &TetMeshOptions::default()).unwrap(), Stage::Smooth, &opts, &mut |_| {})
        .unwrap();
    assert_eq!(tries.outcomes[0].hexes, plain.mesh.hex_count());
    assert_eq!(tries.outcomes[0].hex_volume_pct.to_bits(), hex_volume_pct(&plain).to_bits());
    // One try is the plain pipeline, mesh for mesh.
    let one = run_tries(&surface, &TetMeshOptions::default(), &opts, Stage::Smooth, 1, false, &|_, _| {}).unwrap();
    assert!(one.best.result.mesh == plain.mesh, "one try differs from the plain pipeline");
}

/// The tries run in parallel; one thread gives the same choice and the same mesh (on blocky,
/// whose second try is kept: its share beats the first's). With `keep`, the kept try holds every
/// stage's snapshot in order, the first being its own tet mesh.
#[test]
fn one_thread_or_many_the_same_try_is_kept() {
    let surface = fixture("blocky.obj");
    // (Without the front's second proto-hex on the picked front, with which blocky's first try
    // is all-hex already and is kept.)
    let opts = RunOptions {
        front: hmorph_front::FrontOptions { own_base_on_failure: false, ..Default::default() },
        ..RunOptions::default()
    };
    let run = || run_tries(&surface, &TetMeshOptions::default(), &opts, Stage::Smooth, 2, true, &|_, _| {}).unwrap();
    let many = run();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(run);
    assert_eq!(many.chosen, 1, "{:?}", many.outcomes);
    assert_eq!(many.chosen, one.chosen);
    assert_eq!(many.outcomes.len(), 2);
    assert_eq!(many.best.earlier[0].tet_options.refine.radius_factor, many.outcomes[1].radius_factor);
    for (a, b) in many.outcomes.iter().zip(&one.outcomes) {
        assert_eq!((a.hexes, a.hex_volume_pct.to_bits()), (b.hexes, b.hex_volume_pct.to_bits()));
    }
    assert!(many.best.result.mesh == one.best.result.mesh);
    let stages: Vec<Stage> = many.best.earlier.iter().chain([&many.best.result]).map(|s| s.stage).collect();
    assert_eq!(stages, Stage::ALL.to_vec());
}

/// Every try's radius factor, hexes and share, pinned per fixture, from the tet meshes `hmorph
/// mesh` makes (first layer seeded): a change of the tries, or of any stage, is a diff a
/// reviewer sees.
fn pin_tries(name: &str) {
    let surface = fixture(name);
    let tries =
        run_tries(&surface, &TetMeshOptions::for_front(), &RunOptions::default(), Stage::Smooth, 4, false, &|_, _| {})
            .unwrap();
    let rows: Vec<String> = tries
        .outcomes
        .iter()
        .map(|o| {
            format!(
                "{:.4}: {} hexes, {:.2} %{}",
                o.radius_factor,
                o.hexes,
                o.hex_volume_pct,
                o.error.as_deref().unwrap_or("")
            )
        })
        .collect();
    insta::assert_yaml_snapshot!(name.replace('.', "_"), (rows, tries.chosen));
}

#[test]
fn blocky() {
    pin_tries("blocky.obj");
}

#[test]
fn cube_cyls() {
    pin_tries("cube_cyls.obj");
}
