//! Invariants of the front store against the mesh, counted independently: a failed proto-hex
//! leaves the mesh exactly as it was, the live fronts are exactly the faces between the tets and
//! the rest, and the front constraints are exactly the live fronts' quads.

use hmorph_front::{Advancer, FrontOptions, Step};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::{tri_key, ConstraintKind};
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::{validate, Mesh};
use std::path::Path;

fn tet_mesh(name: &str) -> (Mesh, TetOps) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    (mesh, ops)
}

/// The tet faces with no tet beyond, as sorted triangles (the boundary of the tet region).
fn open_tet_faces(mesh: &Mesh) -> Vec<[u32; 3]> {
    let mut out: Vec<[u32; 3]> = mesh
        .tet_ids()
        .flat_map(|t| (0..4u8).filter(move |&f| mesh.tet(t).adj[f as usize].is_none()).map(move |f| (t, f)))
        .map(|(t, f)| tri_key(mesh.tet_face(t, f)))
        .collect();
    out.sort_unstable();
    out
}

#[test]
fn a_failed_proto_hex_leaves_the_mesh_exactly_as_it_was() {
    let (mut mesh, mut ops) = tet_mesh("cube.obj");
    // Without the start-of-level cleanup and seeds a step is one proto-hex and nothing else.
    let opts = FrontOptions { level_cleanup: false, level_seeds: 0.0, cleanup: false, ..FrontOptions::default() };
    let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
    let mut failed = 0;
    loop {
        let before = mesh.clone();
        let counters = ops.counters;
        let Some(step) = adv.step(&mut mesh, &mut ops) else { break };
        if let Step::Failed { .. } = step {
            failed += 1;
            assert!(mesh == before, "a failed proto-hex changed the mesh");
            assert_eq!(ops.counters, counters, "a failed proto-hex left counts behind");
        }
    }
    assert!(failed > 0, "the cube has failures to check (else this test checks nothing)");
}

#[test]
fn live_fronts_are_exactly_the_open_faces_of_the_tets() {
    for name in ["cube.obj", "penta.obj"] {
        let (mut mesh, mut ops) = tet_mesh(name);
        let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
        let mut steps = 0;
        while adv.step(&mut mesh, &mut ops).is_some() {
            steps += 1;
            // Checked every few steps: the whole check is linear in the mesh.
            if steps % 7 != 0 {
                continue;
            }
            check(&mesh, &adv, name);
        }
        check(&mesh, &adv, name);
        assert!(validate(&mesh).is_empty(), "{name}");
    }
}

fn check(mesh: &Mesh, adv: &Advancer, name: &str) {
    let live: Vec<_> = adv.fronts().all().iter().filter(|f| f.is_live()).collect();
    let mut front_tris: Vec<[u32; 3]> = Vec::new();
    for f in &live {
        let tris = f.triangles(mesh).expect("a live front's constraint exists");
        for t in tris {
            assert!(mesh.tet_in_front_of(t).is_some(), "{name}: front triangle {t:?} faces no tet");
            front_tris.push(tri_key(t));
        }
    }
    front_tris.sort_unstable();
    assert_eq!(front_tris, open_tet_faces(mesh), "{name}: fronts and the tet region's boundary differ");
    // Front constraints are exactly the live fronts that are not input faces.
    let mut front_constraints: Vec<u32> =
        mesh.constraint_ids().filter(|&c| mesh.constraint(c).kind == ConstraintKind::Front).collect();
    front_constraints.sort_unstable();
    let mut live_front_kind: Vec<u32> =
        live.iter().map(|f| f.constraint).filter(|&c| mesh.constraint(c).kind == ConstraintKind::Front).collect();
    live_front_kind.sort_unstable();
    assert_eq!(front_constraints, live_front_kind, "{name}: stale front constraints");
}

#[test]
fn runs_are_deterministic() {
    let run = || {
        let (mut mesh, mut ops) = tet_mesh("cube.obj");
        let report = hmorph_front::advance(&mut mesh, &mut ops, &FrontOptions::default()).unwrap();
        let hexes: Vec<[u32; 8]> = mesh.hex_ids().map(|h| mesh.hex(h).v).collect();
        let points: Vec<[u64; 3]> = mesh.node_ids().map(|n| mesh.pos(n).to_array().map(f64::to_bits)).collect();
        (report, hexes, points)
    };
    let (a, b) = (run(), run());
    assert!(!a.1.is_empty());
    assert_eq!(a, b, "two runs on the same input differ");
}

/// A hex that leaves a conflicting side front out of its proto-hex
/// (`FrontOptions::drop_conflicting_sides`) recovers that side as a new face next to the front it
/// left out: after each such hex the mesh validates and the live fronts (the left-out one among
/// them) are exactly the tet region's boundary.
#[test]
fn a_left_out_side_front_stays_a_live_front() {
    let (mut mesh, mut ops) = tet_mesh("blocky.obj");
    // Without the fold refusal: a left-out side front meets the new face beside it over three
    // nodes at a small angle, which `refuse_folds` refuses (on blocky every such hex).
    let opts = FrontOptions { drop_conflicting_sides: true, refuse_folds: false, ..FrontOptions::default() };
    let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
    let mut checked = 0;
    let mut dropped = 0;
    while let Some(step) = adv.step(&mut mesh, &mut ops) {
        let now = adv.report(&ops).dropped_sides;
        if now == dropped {
            continue;
        }
        dropped = now;
        assert!(matches!(step, Step::Hex { .. }), "only a kept hex counts its left-out sides");
        let v = validate(&mesh);
        assert!(v.is_empty(), "blocky after a hex with a side left out: {:?}", &v[..v.len().min(5)]);
        check(&mesh, &adv, "blocky");
        checked += 1;
    }
    eprintln!("blocky: {checked} hexes with a side front left out, checked");
    assert!(checked > 0, "blocky has hexes that left a side out (else this test checks nothing)");
}

/// The live fronts as (quad rotated to its least node, level).
fn live_quads(fronts: &hmorph_front::Fronts) -> Vec<([u32; 4], u32)> {
    let mut out: Vec<([u32; 4], u32)> = fronts
        .all()
        .iter()
        .filter(|f| f.is_live())
        .map(|f| {
            let i = (0..4).min_by_key(|&i| f.quad[i]).unwrap();
            ([0, 1, 2, 3].map(|k| f.quad[(i + k) % 4]), f.level)
        })
        .collect();
    out.sort_unstable();
    out
}

#[test]
fn the_fronts_read_off_a_mesh_are_the_live_fronts_the_advancer_has() {
    let (mut mesh, mut ops) = tet_mesh("blocky.obj");
    // On the tet mesh: the input quads, as `from_boundary` makes them, sizes included.
    let from_boundary = hmorph_front::Fronts::from_boundary(&mesh).unwrap();
    let from_mesh = hmorph_front::Fronts::from_mesh(&mesh).unwrap();
    assert_eq!(live_quads(&from_boundary), live_quads(&from_mesh));
    let sizes = |f: &hmorph_front::Fronts| f.all().iter().map(|f| f.size).collect::<Vec<_>>();
    assert_eq!(sizes(&from_boundary), sizes(&from_mesh));
    // Part way through the front, and at its end: the same quads, oriented into the tets, at the
    // levels the advancer gave them.
    let opts = FrontOptions { max_hexes: 60, ..FrontOptions::default() };
    let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
    adv.run(&mut mesh, &mut ops);
    assert_eq!(mesh.hex_count(), 60);
    assert_eq!(live_quads(adv.fronts()), live_quads(&hmorph_front::Fronts::from_mesh(&mesh).unwrap()));
    // Resumed from there, the front goes on as a valid mixed mesh to its end.
    let mut resumed = Advancer::resume(&mesh, &ops, FrontOptions::default()).unwrap();
    resumed.run(&mut mesh, &mut ops);
    assert!(mesh.hex_count() > 60);
    assert!(validate(&mesh).is_empty());
    assert_eq!(live_quads(resumed.fronts()), live_quads(&hmorph_front::Fronts::from_mesh(&mesh).unwrap()));
}
