//! The stages one at a time: a stage run from a snapshot's bytes gives what the straight run
//! gives, byte for byte; equal runs give equal bytes; the front stops at its limits and the
//! pyramids still finish the mesh; damaged snapshots are refused with an error.

use hmorph_pipeline::{
    check_surface, front_stage, front_then_pyramids, pyramid_stage, read_surface, run_to, smooth_stage, tetmesh_stage,
    FrontEnd, FrontLimits, PipelineError, RunOptions, Snapshot, Stage, Surface,
};
use hmorph_topo::quality::cell_volume;
use hmorph_topo::surface::generate;
use std::path::Path;
use std::time::Instant;

fn fixture(name: &str) -> Surface {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    read_surface(&path).expect("bundled fixture")
}

fn straight(surface: &Surface, limits: &FrontLimits) -> Snapshot {
    let tets = tetmesh_stage(surface, &Default::default()).expect("tet mesh");
    let opts = RunOptions { limits: limits.clone(), ..RunOptions::default() };
    run_to(tets, Stage::Smooth, &opts, &mut |_| {}).expect("front, pyramids and smoothing")
}

/// Sum of the cells' volumes.
fn volume(snap: &Snapshot) -> f64 {
    let v = snap.to_volume();
    v.cells.iter().map(|c| cell_volume(c, &v.points)).sum()
}

#[test]
fn each_stage_from_a_snapshot_gives_the_straight_runs_bytes() {
    for name in ["cube.obj", "penta.obj"] {
        let surface = fixture(name);
        let whole = straight(&surface, &FrontLimits::default());
        assert!(whole.front.as_ref().is_some_and(|f| f.hexes > 0), "{name}: the front made hexes");

        // Each stage from the bytes of the one before, as `--from` runs it.
        let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
        let tets = Snapshot::from_bytes(&tets.to_bytes().unwrap(), "tets").unwrap();
        let front = front_stage(tets, &Default::default(), &FrontLimits::default(), &mut |_| {}).unwrap();
        let front = Snapshot::from_bytes(&front.to_bytes().unwrap(), "front").unwrap();
        let pyramids = pyramid_stage(front, Some(&Default::default())).unwrap();
        let pyramids = Snapshot::from_bytes(&pyramids.to_bytes().unwrap(), "pyramids").unwrap();
        let done = smooth_stage(pyramids, &Default::default()).unwrap();
        assert!(done.to_bytes().unwrap() == whole.to_bytes().unwrap(), "{name}: resumed and straight differ");

        // And again straight: the same bytes.
        let again = straight(&surface, &FrontLimits::default());
        assert!(again.to_bytes().unwrap() == whole.to_bytes().unwrap(), "{name}: two straight runs differ");
    }
}

#[test]
fn the_front_stops_at_max_hexes_and_the_pyramids_still_finish_the_mesh() {
    let surface = fixture("blocky.obj");
    let limits = FrontLimits { max_hexes: Some(50), ..FrontLimits::default() };
    let mut seen = Vec::new();
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let front = front_stage(tets, &Default::default(), &limits, &mut |p| seen.push(p)).unwrap();
    let report = front.front.clone().unwrap();
    assert_eq!(report.hexes, 50);
    assert_eq!(front.front_end, Some(FrontEnd::MaxHexes));
    assert_eq!(seen.last().map(|p| p.hexes), Some(50), "the last progress report is the end");
    assert!(seen.windows(2).all(|w| w[0].hexes <= w[1].hexes && w[0].attempts <= w[1].attempts));
    let done = pyramid_stage(front, Some(&Default::default())).unwrap();
    // Pyramids may dissolve hexes whose faces take none, never add any.
    assert!(done.mesh.hex_count() <= 50);
    assert!(done.mesh.pyramid_count() > 0);
    let enclosed = surface.prepared.report.enclosed_volume;
    assert!((volume(&done) - enclosed).abs() <= 1e-9 * enclosed);
}

#[test]
fn a_deadline_already_past_stops_the_front_before_its_first_hex() {
    let surface = fixture("cube.obj");
    let limits = FrontLimits { deadline: Some(Instant::now()), ..FrontLimits::default() };
    let done = straight(&surface, &limits);
    assert_eq!(done.front_end, Some(FrontEnd::TimeLimit));
    assert_eq!(done.front.as_ref().map(|f| f.hexes), Some(0));
    // Every input quad is then a pyramid's base.
    assert_eq!(done.mesh.hex_count(), 0);
    assert_eq!(done.mesh.pyramid_count(), 6 * 16);
    assert!((volume(&done) - 1.0).abs() < 1e-9);
}

#[test]
fn damaged_snapshots_and_stages_out_of_order_are_errors() {
    let surface = fixture("cube.obj");
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let bytes = tets.to_bytes().unwrap();
    let refused = |b: &[u8]| matches!(Snapshot::from_bytes(b, "x.snap"), Err(PipelineError::Snapshot { .. }));
    assert!(refused(&[]));
    assert!(refused(b"HMORPHSN"));
    assert!(refused(&bytes[..bytes.len() - 1]), "truncated");
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 0x10;
    assert!(refused(&flipped), "a flipped bit");
    let mut version = bytes.clone();
    version[8] = 99;
    assert!(refused(&version), "another format version");
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(refused(&longer), "a byte after the end");
    let message = Snapshot::from_bytes(&bytes[..40], "x.snap").unwrap_err().to_string();
    assert!(message.starts_with("x.snap: ") && !message.contains('\n'), "{message}");

    // The pyramids run after the front, not on the tet mesh.
    let err = pyramid_stage(tets.clone(), None).unwrap_err();
    assert!(matches!(err, PipelineError::Snapshot { .. }), "{err}");
    let front = front_stage(tets, &Default::default(), &FrontLimits::default(), &mut |_| {}).unwrap();
    assert!(front_stage(front, &Default::default(), &FrontLimits::default(), &mut |_| {}).is_err());
}

#[test]
fn a_snapshot_file_round_trips_and_a_failed_write_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let surface = fixture("penta.obj");
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let path = dir.path().join("tetmesh.snap");
    tets.write(&path).unwrap();
    let back = Snapshot::read(&path).unwrap();
    assert!(back.to_bytes().unwrap() == tets.to_bytes().unwrap());
    assert_eq!(back.mesh, tets.mesh);
    let missing = dir.path().join("no/such/dir/x.snap");
    let err = tets.write(&missing).unwrap_err().to_string();
    assert!(err.contains("x.snap"), "{err}");
    assert!(!missing.exists());
}

#[test]
fn the_twisted_prism_gets_its_pyramids_with_the_smoothing_before_them() {
    // The twisted prism (a Schonhardt-like surface, no hex forms) once left a quad open after the
    // smoothing before the pyramids, which the frozen-node retry closed (that retry is tested in
    // `stages.rs` with a pyramid stage that refuses); since the rounds take the quads with the
    // least room first, falling back to constraint order, its pyramids close with or without it.
    let surface = check_surface(hmorph_topo::surface::generate::twisted_prism(30.0).unwrap(), "twisted").unwrap();
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let front = front_stage(tets, &Default::default(), &FrontLimits::default(), &mut |_| {}).unwrap();
    let plain = pyramid_stage(front.clone(), None).unwrap();
    let done = pyramid_stage(front, Some(&Default::default())).unwrap();
    assert!(done.smoothing_before_pyramids.is_some(), "the smoothing ran");
    for s in [&plain, &done] {
        assert_eq!(s.pyramids.as_ref().unwrap().quads_left, 0);
        assert!(s.mesh.pyramid_count() > 0);
    }

    // Where it works (cube_cyls_fine: 229 hexes back against 275; on the default tet meshes of
    // cutblock and blocky as many either way), the smoothed mesh is kept and fewer hexes go back
    // to tets. (cube_cyls was the case here until pinned nodes moved within their planes: on its
    // default tet mesh the stage without the smoothing now leaves one input quad open, which the
    // pipeline's rerun of the front closes, see `front_then_pyramids`.)
    let fine = fixture("cube_cyls_fine.obj");
    let tets = tetmesh_stage(&fine, &Default::default()).unwrap();
    let front = front_stage(tets, &Default::default(), &FrontLimits::default(), &mut |_| {}).unwrap();
    let plain = pyramid_stage(front.clone(), None).unwrap();
    let done = pyramid_stage(front, Some(&Default::default())).unwrap();
    assert!(done.smoothing_before_pyramids.as_ref().unwrap().kept);
    let dissolved = |s: &Snapshot| s.pyramids.as_ref().unwrap().hexes_dissolved;
    assert!(dissolved(&done) < dissolved(&plain), "{} against {}", dissolved(&done), dissolved(&plain));
}

#[test]
fn the_star_whose_front_once_needed_a_rerun_is_finished() {
    // Found by the property test: on this star-shaped surface the front once ran into 42 levels
    // of small hexes, one input quad then took no pyramid, and the front had to run again with
    // half the hexes (`front_then_pyramids`; the rerun itself is tested in `stages.rs` with a
    // pyramid stage that refuses). Since faces are made planar where a hex's reused faces
    // disagree, the front makes larger hexes there in a few levels and the pyramids close every
    // quad at once.
    let surface = generate::star_shaped(9_202_506_596_506_034_289, 6).unwrap();
    let surface = check_surface(surface, "star").unwrap();
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let opts = RunOptions { global: None, ..RunOptions::default() };
    let both = front_then_pyramids(tets, &opts, &mut |_| {}).unwrap();
    assert_eq!(both.front.front_retries, 0);
    assert_eq!(both.front.front_end, Some(FrontEnd::Finished));
    assert!(both.front.front.as_ref().unwrap().max_level < 42);
    assert_eq!(both.pyramids.stage, Stage::Pyramids);
    assert_eq!(both.pyramids.pyramids.as_ref().unwrap().quads_left, 0);
    assert!(both.pyramids.mesh.hex_count() > 0);
}

/// The hexes by their sorted nodes.
fn hex_keys(mesh: &hmorph_topo::Mesh) -> std::collections::BTreeSet<[u32; 8]> {
    mesh.hex_ids()
        .map(|h| {
            let mut v = mesh.hex(h).v;
            v.sort_unstable();
            v
        })
        .collect()
}

#[test]
fn the_front_resumed_where_the_pyramids_gave_hexes_back_holds_more_volume_in_hexes() {
    // Cutblock's default tet mesh: its pyramid stage gives hexes back (snapshot `cutblock_obj`).
    let tets = tetmesh_stage(&fixture("cutblock.obj"), &Default::default()).unwrap();
    let run = |resume_passes| {
        let opts = RunOptions { resume_passes, hole_passes: 0, ..RunOptions::default() };
        front_then_pyramids(tets.clone(), &opts, &mut |_| {}).unwrap()
    };
    let (plain, resumed) = (run(0), run(3));
    assert_eq!(plain.front.front_resumes, 0);
    assert!(resumed.front.front_resumes >= 1, "no pass kept");
    // The plain run's pyramids gave hexes back, and the resumed front's mesh is not the plain
    // front's.
    let (plain_front, resumed_front) = (hex_keys(&plain.front.mesh), hex_keys(&resumed.front.mesh));
    assert!(hex_keys(&plain.pyramids.mesh).len() < plain_front.len());
    assert!(plain_front != resumed_front);
    // More of the volume in hexes, and both meshes finished, valid and of the enclosed volume.
    assert!(hmorph_pipeline::hex_volume_pct(&resumed.pyramids) > hmorph_pipeline::hex_volume_pct(&plain.pyramids));
    for done in [&plain.pyramids, &resumed.pyramids] {
        let opts = hmorph_topo::ValidateOptions { finished: true, ..Default::default() };
        assert!(hmorph_topo::validate_with(&done.mesh, &opts).is_empty());
        assert!((volume(done) - done.enclosed_volume).abs() < 1e-9 * done.enclosed_volume);
    }
    // The resumed run's report counts the first pass's hexes and its own.
    let (first, both) = (plain.front.front.as_ref().unwrap(), resumed.front.front.as_ref().unwrap());
    assert!(both.hexes > first.hexes && both.attempts > first.attempts);
    // And the resumed front's snapshot takes the pyramids to the same mesh again (what
    // `--from DIR/front.hmorph` runs).
    let again = pyramid_stage(resumed.front.clone(), Some(&Default::default())).unwrap();
    assert!(again.to_bytes().unwrap() == resumed.pyramids.to_bytes().unwrap());
}

/// The input quads of `surface` that are no face of a hex of the finished mesh `done` (they
/// are pyramid bases); the mesh numbers the input nodes first, as the surface does.
fn quads_off_hexes(surface: &Surface, done: &Snapshot) -> usize {
    let m = &done.mesh;
    let sorted = |mut q: [u32; 4]| {
        q.sort_unstable();
        q
    };
    let faces: std::collections::HashSet<[u32; 4]> =
        m.hex_ids().flat_map(|h| hmorph_topo::mesh::HEX_FACES.map(|f| sorted(f.map(|i| m.hex(h).v[i])))).collect();
    let quads = surface.prepared.mesh.faces.iter().filter_map(|f| match *f {
        hmorph_topo::surface::Face::Quad(q) => Some(sorted(q)),
        _ => None,
    });
    quads.filter(|q| !faces.contains(q)).count()
}

#[test]
fn the_hole_passes_fill_holes_of_the_first_layer_on_a_plate_with_holes() {
    // The generated plate with three holes (`hmorph generate plate`): the resume passes end with
    // input quads still on pyramids, which the passes that give back the hexes beside them fill.
    let plate = hmorph_topo::surface::generate::plate_with_holes(&Default::default()).unwrap();
    let surface = hmorph_pipeline::check_surface(plate, "plate").unwrap();
    let tets = tetmesh_stage(&surface, &Default::default()).unwrap();
    let run = |hole_passes| {
        let opts = RunOptions { hole_passes, ..RunOptions::default() };
        front_then_pyramids(tets.clone(), &opts, &mut |_| {}).unwrap()
    };
    let (plain, filled) = (run(0), run(2));
    let (before, after) = (quads_off_hexes(&surface, &plain.pyramids), quads_off_hexes(&surface, &filled.pyramids));
    assert!(before > 0, "the plain run leaves holes in the first layer");
    assert!(after < before, "{after} input quads off hexes, {before} without the hole passes");
    assert!(filled.front.front_resumes > plain.front.front_resumes);
    assert!(hmorph_pipeline::hex_volume_pct(&filled.pyramids) > hmorph_pipeline::hex_volume_pct(&plain.pyramids));
    let opts = hmorph_topo::ValidateOptions { finished: true, ..Default::default() };
    assert!(hmorph_topo::validate_with(&filled.pyramids.mesh, &opts).is_empty());
    assert!(
        (volume(&filled.pyramids) - filled.pyramids.enclosed_volume).abs() < 1e-9 * filled.pyramids.enclosed_volume
    );
}

/// A thick cubic shell (a 4 x 4 x 4 cube of unit quads with a 2 x 2 x 2 cavity in its middle)
/// comes out as its 56 unit hexes: the cavity's tets are outside the solid though nothing from
/// the enclosing box reaches them, and the front starts from the cavity's wall too.
#[test]
fn a_cube_with_a_cavity_meshes_into_its_56_unit_hexes() {
    let outer = generate::cube(4, 4.0);
    let inner = generate::cube(2, 2.0);
    let base = outer.points.len() as u32;
    let mut points = outer.points.clone();
    points.extend(inner.points.iter().map(|&p| p + hmorph_topo::DVec3::ONE));
    let mut faces = outer.faces.clone();
    // The cavity's wall faces into the cavity, away from the solid (outward of it).
    faces.extend(inner.faces.iter().map(|f| match *f {
        hmorph_topo::surface::Face::Quad(q) => {
            hmorph_topo::surface::Face::Quad([q[3], q[2], q[1], q[0]].map(|i| i + base))
        }
        hmorph_topo::surface::Face::Tri(t) => hmorph_topo::surface::Face::Tri([t[2], t[1], t[0]].map(|i| i + base)),
    }));
    let surface = check_surface(hmorph_topo::SurfaceMesh { points, faces }, "cavity").unwrap();
    let done = straight(&surface, &FrontLimits::default());
    assert_eq!(done.mesh.hex_count(), 56);
    assert_eq!(done.mesh.tet_count(), 0);
    assert!((volume(&done) - 56.0).abs() < 1e-9);
}
