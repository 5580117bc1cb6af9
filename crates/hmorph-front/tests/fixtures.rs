//! The advancing front on the fixtures: the mesh validates after every single hex formation, the
//! hexes are positive, and the volume of hexes and tets is the enclosed volume.

use hmorph_front::{Advancer, FrontOptions, Step};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::quality::{hex_scaled_jacobian, hex_volume, tet_volume};
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::{validate, Mesh};
use std::path::Path;

fn tet_mesh(name: &str) -> (Mesh, TetOps, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mesh, report) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    (mesh, ops, p.report.enclosed_volume + report.volume_change)
}

/// Volumes of hexes and of tets, summed independently of the validator.
/// The front with `opts` on the default tet mesh of fixture `name`, run to its end; the final
/// mesh validates and keeps the enclosed volume (asserted). Returns the mesh, the report and the
/// share of the volume in hexes.
fn front_checked(name: &str, opts: FrontOptions) -> (Mesh, hmorph_front::FrontReport, f64) {
    let (mut mesh, mut ops, enclosed) = tet_mesh(name);
    let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
    adv.run(&mut mesh, &mut ops);
    let v = validate(&mesh);
    assert!(v.is_empty(), "{name}: {:?}", &v[..v.len().min(5)]);
    let (hv, tv) = volumes(&mesh);
    assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{name}: {hv} + {tv} != {enclosed}");
    let report = adv.report(&ops);
    (mesh, report, hv / enclosed)
}

/// How many proto-hexes of `report` failed with `DiagonalMismatch`.
fn mismatches(report: &hmorph_front::FrontReport) -> u64 {
    report.failures.get(&hmorph_front::FailReason::DiagonalMismatch).copied().unwrap_or(0)
}

fn volumes(mesh: &Mesh) -> (f64, f64) {
    let hex: f64 = mesh.hex_ids().map(|h| hex_volume(&mesh.hex(h).v.map(|n| mesh.pos(n)))).sum();
    let tet: f64 = mesh.tet_ids().map(|t| tet_volume(&mesh.tet_points(t))).sum();
    (hex, tet)
}

/// Steps through the front, validating after every hex; returns (hexes, hex share by volume,
/// tets left).
fn run_checked(name: &str) -> (usize, f64, usize) {
    let (mut mesh, mut ops, enclosed) = tet_mesh(name);
    assert!(validate(&mesh).is_empty());
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
    let mut formed = 0usize;
    let mut seams = 0u64;
    while let Some(step) = adv.step(&mut mesh, &mut ops) {
        match step {
            Step::Hex { hex, .. } => {
                formed += 1;
                let v = validate(&mesh);
                assert!(v.is_empty(), "{name}: after hex {formed} ({hex}): {:?}", &v[..v.len().min(5)]);
                let sj = hex_scaled_jacobian(&mesh.hex(hex).v.map(|n| mesh.pos(n)));
                assert!(sj > 0.0, "{name}: hex {hex} has scaled Jacobian {sj}");
            }
            Step::Seam { fronts, node } => {
                seams += 1;
                let v = validate(&mesh);
                assert!(v.is_empty(), "{name}: after seam {fronts:?} at {node}: {:?}", &v[..v.len().min(5)]);
                for f in fronts {
                    assert!(!adv.fronts().get(f).unwrap().is_live(), "{name}: seamed front {f} is still live");
                }
            }
            Step::TopMerge { front, node } => {
                let v = validate(&mesh);
                assert!(
                    v.is_empty(),
                    "{name}: after the top merge for front {front} at {node}: {:?}",
                    &v[..v.len().min(5)]
                );
            }
            Step::Failed { .. } => {}
        }
    }
    let report = adv.report(&ops);
    assert_eq!(formed as u64, report.hexes);
    assert_eq!(seams, report.seams);
    assert_eq!(mesh.hex_count(), formed, "{name}: hexes are never removed");
    // Every hex still positive after the smoothing of later hexes.
    for h in mesh.hex_ids() {
        let sj = hex_scaled_jacobian(&mesh.hex(h).v.map(|n| mesh.pos(n)));
        assert!(sj > 0.0, "{name}: hex {h} ends with scaled Jacobian {sj}");
    }
    let (hv, tv) = volumes(&mesh);
    assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{name}: {hv} + {tv} != {enclosed}");
    (formed, hv / enclosed, mesh.tet_count())
}

#[test]
fn cube_validates_after_every_hex() {
    let (hexes, share, tets) = run_checked("cube.obj");
    eprintln!("cube: {hexes} hexes, {:.2}% by volume", 100.0 * share);
    // 4 x 4 quads a side: all-hex is 64 hexes and no tet. The last three cells need seams: the
    // layers from different faces meet there with two nodes where the grid has one.
    assert_eq!(hexes, 64, "cube");
    assert_eq!(tets, 0, "cube");
    assert!((share - 1.0).abs() < 1e-9, "cube: {share}");
}

/// Seams (3.12) close the cube: without them (and without the fold refusal, which on the cube
/// avoids the cells the seams close) its front leaves cells of tets; with them every seam leaves
/// the mesh valid (checked in `run_checked`), the count of seams made is the report's, and no tet
/// is left. With the default options (folds refused) no tet is left either.
#[test]
fn seams_close_the_cells_the_layers_meet_in() {
    let run = |opts: FrontOptions| {
        let (mut mesh, mut ops, _) = tet_mesh("cube.obj");
        let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
        adv.run(&mut mesh, &mut ops);
        let (_, tets) = volumes(&mesh);
        (adv.report(&ops), mesh.tet_count(), tets)
    };
    let folds_allowed = FrontOptions { refuse_folds: false, ..FrontOptions::default() };
    let (without, count, tets_without) = run(FrontOptions { seams: false, ..folds_allowed });
    assert_eq!(without.seams, 0);
    assert!(count > 0 && tets_without > 0.0, "without seams the cube keeps some tets");
    let (with, count, _) = run(folds_allowed);
    assert!(with.seams > 0, "{with:?}");
    assert!(with.hexes >= without.hexes, "seams {} -> hexes {} against {}", with.seams, with.hexes, without.hexes);
    assert_eq!(count, 0, "seams {}: the cube keeps tets of volume {tets_without} without them", with.seams);
    let (default, count, _) = run(FrontOptions::default());
    assert_eq!((default.hexes, count), (64, 0), "{default:?}");
}

#[test]
fn penta_validates_after_every_hex() {
    let (hexes, share, tets) = run_checked("penta.obj");
    eprintln!("penta: {hexes} hexes, {:.2}% by volume", 100.0 * share);
    // The paper's Penta (Figure 10): the sweepable mesh of exactly 80 hexes, no tet left.
    assert_eq!(hexes, 80, "penta");
    assert_eq!(tets, 0, "penta");
    assert!((share - 1.0).abs() < 1e-9, "penta: {share}");
}

/// The diagonal (as a sorted node pair) on which hex `h`'s five-tet volume split cuts its face
/// `f` (local indices from `HEX_FACES`).
fn split_diagonal(mesh: &Mesh, h: u32, f: [usize; 4]) -> [u32; 2] {
    let v = mesh.hex(h).v;
    let mut d = hmorph_topo::quality::hex_split_diagonal(f).map(|i| v[i]);
    d.sort_unstable();
    d
}

/// Every face two hexes share is split on one diagonal by both, or is planar with every node
/// fixed (input or pinned), so that its two splits hold the same volume for good.
fn shared_faces_agree_or_stay_planar(mesh: &Mesh, name: &str) {
    use hmorph_topo::mesh::HEX_FACES;
    let mut faces: std::collections::BTreeMap<[u32; 4], Vec<(u32, [usize; 4])>> = Default::default();
    for h in mesh.hex_ids() {
        let v = mesh.hex(h).v;
        for f in HEX_FACES {
            let mut key = f.map(|i| v[i]);
            key.sort_unstable();
            faces.entry(key).or_default().push((h, f));
        }
    }
    for (key, on) in faces.iter().filter(|(_, on)| on.len() == 2) {
        let (a, b) = (split_diagonal(mesh, on[0].0, on[0].1), split_diagonal(mesh, on[1].0, on[1].1));
        if a == b {
            continue;
        }
        let q = on[0].1.map(|i| mesh.hex(on[0].0).v[i]);
        assert!(
            hmorph_topo::geom::quad_is_planar(q.map(|n| mesh.pos(n))),
            "{name}: face {key:?} is split both ways and warped"
        );
        assert!(
            q.iter().all(|&n| !mesh.node(n).tag.is_movable()),
            "{name}: face {key:?} is split both ways and may move"
        );
    }
}

/// The larger fixtures, checked once at the end (validating after each of their hexes would take
/// minutes): valid, every hex positive, volume conserved, some hexes made, and every face two
/// hexes split differently planar and fixed.
#[test]
fn larger_fixtures_end_valid_and_conserve_volume() {
    for name in ["blocky.obj", "cutblock.obj", "cube_cyls.obj"] {
        let (mut mesh, mut ops, enclosed) = tet_mesh(name);
        let report = hmorph_front::advance(&mut mesh, &mut ops, &FrontOptions::default()).unwrap();
        let v = validate(&mesh);
        assert!(v.is_empty(), "{name}: {:?}", &v[..v.len().min(5)]);
        assert_eq!(report.hexes as usize, mesh.hex_count(), "{name}");
        assert!(mesh.hex_count() > 0, "{name}: no hex");
        // No front converges into ever smaller hexes: every hex edge is at least the size floor
        // times the smallest surface quad (each hex's own bound is its surface quad's size).
        let smallest_quad = mesh
            .boundary()
            .unwrap()
            .faces
            .iter()
            .filter_map(|f| match f {
                hmorph_topo::surface::Face::Quad(q) => {
                    Some((0..4).map(|i| mesh.pos(q[i]).distance(mesh.pos(q[(i + 1) % 4]))).sum::<f64>() / 4.0)
                }
                _ => None,
            })
            .fold(f64::INFINITY, f64::min);
        let floor = FrontOptions::default().min_edge_ratio * smallest_quad;
        for h in mesh.hex_ids() {
            let p = mesh.hex(h).v.map(|n| mesh.pos(n));
            let sj = hex_scaled_jacobian(&p);
            assert!(sj > 0.0, "{name}: hex {h} has scaled Jacobian {sj}");
            for [i, j] in hmorph_topo::mesh::HEX_EDGES {
                assert!(p[i].distance(p[j]) >= floor, "{name}: hex {h} has an edge under {floor}");
            }
        }
        let (hv, tv) = volumes(&mesh);
        assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{name}: {hv} + {tv} != {enclosed}");
        // Seams between quads split on different diagonals make the merged face planar and pin
        // it; cube_cyls has some (cutblock had some before the splits followed the parity of the
        // hexes around, which left its default tet mesh no such pair).
        shared_faces_agree_or_stay_planar(&mesh, name);
        if name == "cube_cyls.obj" {
            assert!(report.seams_planar > 0, "{name}: no seam made planar");
        }
        eprintln!("{name}: {} hexes, {:.2}% by volume", mesh.hex_count(), 100.0 * hv / enclosed);
    }
}

/// Where two side fronts give a base corner different top nodes, the two are merged
/// (`FrontOptions::merge_conflicting_tops`): on cutblock some are, the mesh validates after every
/// one, the merged node is a node of the mesh on a live front, and the report counts them. With
/// the option off there is none.
#[test]
fn conflicting_top_nodes_are_merged_and_the_mesh_stays_valid() {
    let (mut mesh, mut ops, enclosed) = tet_mesh("cutblock.obj");
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
    let mut merges = 0u64;
    while let Some(step) = adv.step(&mut mesh, &mut ops) {
        if let Step::TopMerge { front, node } = step {
            merges += 1;
            let v = validate(&mesh);
            assert!(v.is_empty(), "after the top merge for front {front} at {node}: {:?}", &v[..v.len().min(5)]);
            assert!(mesh.node_exists(node) && adv.fronts().node_on_front(node), "merged node {node}");
        }
    }
    let report = adv.report(&ops);
    assert!(merges > 0, "cutblock has corners to merge: {report:?}");
    assert_eq!(merges, report.top_merges);
    let (hv, tv) = volumes(&mesh);
    assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{hv} + {tv} != {enclosed}");
    let (mut mesh, mut ops, _) = tet_mesh("cutblock.obj");
    let off = FrontOptions { merge_conflicting_tops: false, ..FrontOptions::default() };
    let report = hmorph_front::advance(&mut mesh, &mut ops, &off).unwrap();
    assert_eq!(report.top_merges, 0);
    assert!(report.top_merge_refusals.is_empty());
}

/// Live fronts at the end that fold onto another live front over three shared nodes (normals
/// within the seam angle of opposite): the wedges the pyramid stage cannot close.
fn folded_fronts(mesh: &Mesh, adv: &Advancer) -> usize {
    let angle = FrontOptions::default().seam_angle;
    let fronts = adv.fronts();
    fronts
        .all()
        .iter()
        .filter(|f| f.is_live() && hmorph_front::fold::folded_onto(mesh, fronts, f.quad, &[], angle).is_some())
        .count()
}

/// With `FrontOptions::refuse_folds` (the default) hexes are refused for folding a face onto a
/// live front, the mesh stays valid with its volume, and the front ends with fewer folded fronts
/// than without: on blocky and cutblock. Without it no hex is refused for that.
#[test]
fn hexes_that_would_fold_a_face_onto_a_front_are_refused() {
    for name in ["blocky.obj", "cutblock.obj"] {
        let mut folded = [0usize; 2];
        for (k, refuse) in [true, false].into_iter().enumerate() {
            let (mut mesh, mut ops, enclosed) = tet_mesh(name);
            let opts = FrontOptions { refuse_folds: refuse, ..FrontOptions::default() };
            let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
            adv.run(&mut mesh, &mut ops);
            let report = adv.report(&ops);
            let refusals = report.failures.get(&hmorph_front::FailReason::Fold).copied().unwrap_or(0);
            assert_eq!(refusals > 0, refuse, "{name}: {refusals} fold refusals with refuse_folds {refuse}");
            let v = validate(&mesh);
            assert!(v.is_empty(), "{name}: {:?}", &v[..v.len().min(5)]);
            let (hv, tv) = volumes(&mesh);
            assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{name}: {hv} + {tv} != {enclosed}");
            folded[k] = folded_fronts(&mesh, &adv);
        }
        eprintln!("{name}: folded fronts at the end {} (refused) against {} (not)", folded[0], folded[1]);
        assert!(folded[0] < folded[1], "{name}: {} folded fronts with the refusal, {} without", folded[0], folded[1]);
    }
}

/// With `FrontOptions::snap_folds` (the default), a proto-hex refused because a new face would
/// fold onto a live front is tried again with that front's node as the top node edge
/// determination had chosen, and on the generated 7 x 7 x 7 cube that closes the core: all 343
/// hexes and no tet left, the mesh valid after every hex, where without it tets remain.
#[test]
fn folds_snapped_onto_the_front_close_the_7_cube() {
    let surface = hmorph_topo::surface::generate::cube(7, 1.0);
    let p = prepare_surface(surface, &CheckOptions::default()).unwrap();
    let mut left = [0usize; 2];
    for (k, snap) in [true, false].into_iter().enumerate() {
        let mut ops = TetOps::default();
        let (mut mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        let opts = FrontOptions { snap_folds: snap, ..FrontOptions::default() };
        let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
        while let Some(step) = adv.step(&mut mesh, &mut ops) {
            if let Step::Hex { hex, .. } = step {
                let v = validate(&mesh);
                assert!(v.is_empty(), "snap {snap}: after hex {hex}: {:?}", &v[..v.len().min(5)]);
            }
        }
        let report = adv.report(&ops);
        assert_eq!(report.fold_snaps > 0, snap, "{} snaps with snap_folds {snap}", report.fold_snaps);
        left[k] = mesh.tet_count();
        if snap {
            assert_eq!((mesh.hex_count(), left[k]), (343, 0), "the 7-cube with snapped folds");
        }
    }
    assert!(left[1] > 0, "without snapping the 7-cube keeps tets");
}

/// No hex is formed with a node in a region kept free of hexes: on the cube, a ball round one
/// corner of the surface stays free, the front fails there with `KeptOut`, and the mesh is valid.
#[test]
fn a_region_kept_free_of_hexes_gets_none() {
    let (mut mesh, mut ops, _) = tet_mesh("cube.obj");
    let ball = hmorph_front::KeepOut { centre: hmorph_topo::DVec3::ZERO, radius: 0.3 };
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
    adv.keep_out(&[ball]);
    adv.run(&mut mesh, &mut ops);
    let report = adv.report(&ops);
    assert!(report.hexes > 0 && report.hexes < 64, "{} hexes", report.hexes);
    assert!(report.failures.get(&hmorph_front::FailReason::KeptOut).is_some_and(|&n| n > 0));
    for h in mesh.hex_ids() {
        assert!(mesh.hex(h).v.iter().all(|&n| !ball.contains(mesh.pos(n))), "hex {h} reaches into the ball");
    }
    assert!(validate(&mesh).is_empty());
}

/// The nodes at which two hexes disagree on the side of their five-tet split (central tet
/// `1 3 4 6`, or the other four) the node is on.
fn split_side_disagreements(mesh: &Mesh) -> usize {
    let mut side: std::collections::BTreeMap<u32, (bool, bool)> = std::collections::BTreeMap::new();
    for h in mesh.hex_ids() {
        for (i, &n) in mesh.hex(h).v.iter().enumerate() {
            let e = side.entry(n).or_insert((false, false));
            if matches!(i, 1 | 3 | 4 | 6) {
                e.0 = true;
            } else {
                e.1 = true;
            }
        }
    }
    side.values().filter(|&&(a, b)| a && b).count()
}

/// With `FrontOptions::split_by_parity` (the default), a hex free to take either split takes the
/// one the hexes at its nodes agree with: at the end of the front fewer nodes have hexes on both
/// sides of their splits, and (on cutblock, 18 against 184) fewer proto-hexes fail because their
/// reused faces' diagonals disagree. The mesh validates and keeps its volume either way.
#[test]
fn a_free_split_follows_the_hexes_at_its_nodes() {
    for name in ["cutblock.obj", "cube_cyls.obj"] {
        let mut counts = [(0usize, 0u64); 2];
        for (k, parity) in [true, false].into_iter().enumerate() {
            let (mesh, report, _) =
                front_checked(name, FrontOptions { split_by_parity: parity, ..FrontOptions::default() });
            counts[k] = (split_side_disagreements(&mesh), mismatches(&report));
        }
        eprintln!("{name}: (disagreeing nodes, DiagonalMismatch) with parity {:?}, without {:?}", counts[0], counts[1]);
        assert!(counts[0].0 < counts[1].0, "{name}: {counts:?}");
        // On cube_cyls most mismatches are the bores' warped input quads, whose diagonal no
        // numbering chooses: there the two runs fail about as often (703 and 698 times).
        if name == "cutblock.obj" {
            assert!(counts[0].1 < counts[1].1, "{name}: {counts:?}");
        }
    }
}

/// With `FrontOptions::flatten_either_numbering` (the default), a proto-hex whose faces to make
/// planar cannot be (on cube_cyls mostly warped input quads on the cylinders, whose diagonal is
/// the surface's) takes the other numbering's faces instead: the report counts those hexes, fewer
/// proto-hexes fail with `DiagonalMismatch`, and the mesh validates and keeps its volume either
/// way.
#[test]
fn faces_that_cannot_be_made_planar_give_way_to_the_other_numbering() {
    let name = "cube_cyls.obj";
    let mut runs = Vec::new();
    for either in [true, false] {
        let opts = FrontOptions { flatten_either_numbering: either, ..FrontOptions::default() };
        let (_, report, _) = front_checked(name, opts);
        runs.push((report.flattened_other_numbering, mismatches(&report), report.hexes));
    }
    eprintln!("{name}: (other numbering, DiagonalMismatch, hexes) on {:?}, off {:?}", runs[0], runs[1]);
    assert!(runs[0].0 > 0 && runs[1].0 == 0, "{runs:?}");
    assert!(runs[0].1 < runs[1].1, "{runs:?}");
}

/// With `FrontOptions::own_base_on_failure` (the default), a front whose proto-hex fails on the
/// largest front of the proto-hex (3.6's base) gets one on itself: the report counts the hexes
/// made so, the front makes more hexes, and the mesh validates and keeps its volume either way.
#[test]
fn a_front_whose_proto_hex_fails_on_the_larger_base_tries_its_own() {
    let name = "cutblock.obj";
    let mut runs = Vec::new();
    for own in [true, false] {
        let (_, report, share) =
            front_checked(name, FrontOptions { own_base_on_failure: own, ..FrontOptions::default() });
        runs.push((report.own_base_hexes, report.hexes, share));
    }
    eprintln!("{name}: (own-base hexes, hexes, hex share) on {:?}, off {:?}", runs[0], runs[1]);
    assert!(runs[0].0 > 0 && runs[1].0 == 0, "{runs:?}");
    assert!(runs[0].2 > runs[1].2, "{runs:?}");
}

/// On the generated plate (two quads thick, so the front builds hexes of its surface nodes at
/// the rims), some hexes are refused because a new face of four fixed nodes would fold onto an
/// input quad along an edge; the report counts them among the `Fold` failures, and the mesh
/// validates and keeps its volume.
#[test]
fn faces_of_fixed_nodes_folded_onto_an_input_quad_are_refused_on_the_plate() {
    use hmorph_topo::surface::generate::{plate_with_holes, Plate};
    let p = prepare_surface(plate_with_holes(&Plate::default()).unwrap(), &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mut mesh, tm) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    let enclosed = p.report.enclosed_volume + tm.volume_change;
    // Without the second proto-hex on the picked front, which on this tet mesh builds around
    // the folds instead.
    let on = FrontOptions { own_base_on_failure: false, ..FrontOptions::default() };
    let report = hmorph_front::advance(&mut mesh, &mut ops, &on).unwrap();
    let folds = report.failures.get(&hmorph_front::FailReason::Fold).copied().unwrap_or(0);
    assert!(report.edge_folds > 0 && report.edge_folds <= folds, "{} edge folds of {folds}", report.edge_folds);
    let v = validate(&mesh);
    assert!(v.is_empty(), "{:?}", &v[..v.len().min(5)]);
    let (hv, tv) = volumes(&mesh);
    assert!(((hv + tv) - enclosed).abs() <= 1e-9 * enclosed, "{hv} + {tv} != {enclosed}");
    // Without the refusal the same tet mesh gives no such count.
    let mut ops = TetOps::default();
    let (mut mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    let off = FrontOptions { refuse_folds: false, ..FrontOptions::default() };
    assert_eq!(hmorph_front::advance(&mut mesh, &mut ops, &off).unwrap().edge_folds, 0);
}
