//! After the advancing front: pyramids on the hex faces that still face tets, and hexes split back
//! into tets where no pyramid fits, so that the mesh conforms.

use hmorph_front::{advance, FrontOptions};
use hmorph_pyramid::{dissolve_hex, form_pyramids, pyramid_to_tets, quads_facing_tets};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::ElemKind;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::{validate, Mesh};
use std::path::Path;

fn after_front(name: &str) -> Mesh {
    after_front_with(name, &FrontOptions::default())
}

fn after_front_with(name: &str, opts: &FrontOptions) -> Mesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mut mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    advance(&mut mesh, &mut ops, opts).unwrap();
    assert!(mesh.hex_count() > 0);
    mesh
}

/// Every hex the front made can go back to tets, one after another, and after each the mesh
/// validates: conforming, positive, the volume exactly the enclosed one (the validator's check).
#[test]
fn every_hex_dissolves_into_a_valid_mesh() {
    let mut mesh = after_front("cube.obj");
    let hexes: Vec<u32> = mesh.hex_ids().collect();
    let (tets0, hexes0) = (mesh.tet_count(), hexes.len());
    for h in hexes {
        let d = dissolve_hex(&mut mesh, h).unwrap_or_else(|e| panic!("hex {h}: {e}"));
        assert_eq!(d.tets.len(), 5 + 2 * d.pyramids);
        let v = validate(&mesh);
        assert!(v.is_empty(), "after hex {h}: {:?}", &v[..v.len().min(3)]);
    }
    assert_eq!(mesh.hex_count(), 0);
    assert_eq!(mesh.tet_count(), tets0 + 5 * hexes0, "five tets per hex, nothing else");
    // With no hex left, only the input quads face tets.
    let quads = quads_facing_tets(&mesh);
    assert!(quads.iter().all(|&c| mesh.constraint(c).kind == hmorph_topo::mesh::ConstraintKind::Boundary));
}

/// The same on blocky, whose front makes faces planar where two hexes split them on different
/// diagonals (`FrontOptions::flatten_mismatched`): a hex with such a face goes to a fan of tets
/// from its centroid that follows the neighbour's diagonal there, and the mesh stays valid.
#[test]
fn hexes_with_planar_faces_split_on_two_diagonals_dissolve_too() {
    let mut mesh = after_front("blocky.obj");
    let hexes: Vec<u32> = mesh.hex_ids().collect();
    let mut fans = 0;
    for h in hexes {
        let d = dissolve_hex(&mut mesh, h).unwrap_or_else(|e| panic!("hex {h}: {e}"));
        if d.fan {
            fans += 1;
            assert_eq!(d.tets.len(), 12 + 2 * d.pyramids);
            let v = validate(&mesh);
            assert!(v.is_empty(), "after hex {h}: {:?}", &v[..v.len().min(3)]);
        } else {
            assert_eq!(d.tets.len(), 5 + 2 * d.pyramids);
        }
    }
    assert!(fans > 0, "blocky's front flattens faces, so some hex needs the fan");
    let v = validate(&mesh);
    assert!(v.is_empty(), "{:?}", &v[..v.len().min(3)]);
    assert_eq!(mesh.hex_count(), 0);
}

/// The final mesh's statistics, pinned per fixture: counts, the hex share by volume, quality,
/// and what the pyramid stage did (rounded so that only a change in the result shows).
#[derive(serde::Serialize)]
struct Final {
    hexes_formed: usize,
    hexes: usize,
    pyramids: usize,
    tets: usize,
    nodes: usize,
    hex_volume_pct: String,
    pyramid_min_sj: String,
    pyramid_mean_sj: String,
    tet_min_sj: String,
    report: hmorph_pyramid::PyramidReport,
}

/// The final mesh of cube, penta, blocky, cutblock and cube_cyls conforms: no quad faces tets,
/// every element is positive, and the validator is clean; hexes that went back to tets are
/// counted, and the statistics are pinned.
///
/// cube_cyls's front runs here without `FrontOptions::merge_conflicting_tops`: with it, its
/// default tet mesh leaves one input quad that no pyramid closes even after the rescues. This
/// stage does not promise to close every front's mesh (docs/pyramid.md); the pipeline then runs
/// the front again with that quad kept free of hexes (`hmorph_pipeline::front_then_pyramids`,
/// tested there and pinned in its statistics snapshot).
#[test]
fn pyramids_after_the_front_leave_no_quad_facing_tets() {
    for name in ["cube.obj", "penta.obj", "blocky.obj", "cutblock.obj", "cube_cyls.obj"] {
        let opts = FrontOptions { merge_conflicting_tops: name != "cube_cyls.obj", ..FrontOptions::default() };
        let mut mesh = after_front_with(name, &opts);
        let hexes = mesh.hex_count();
        let mut r = form_pyramids(&mut mesh, &mut TetOps::default());
        assert_eq!(r.quads_left, 0, "{name}: {r:?}");
        assert!(quads_facing_tets(&mesh).is_empty(), "{name}");
        assert_eq!(mesh.hex_count(), hexes - r.hexes_dissolved, "{name}");
        assert_eq!(mesh.pyramid_count(), r.merged + r.transformed + r.apex - r.pyramids_undone, "{name}: {r:?}");
        // The finished mesh's checks: no quad on triangles, every element positive in floats.
        let v = hmorph_topo::validate_with(&mesh, &hmorph_topo::ValidateOptions::finished());
        assert!(v.is_empty(), "{name}: {:?}", &v[..v.len().min(3)]);
        // Positive in floating point too, as Verdict measures them (what check_mesh asks).
        for t in mesh.tet_ids() {
            assert!(hmorph_topo::quality::tet_scaled_jacobian(&mesh.tet_points(t)) > 0.0, "{name}: tet {t}");
        }
        for p in mesh.pyramid_ids() {
            let q = mesh.pyramid(p).v.map(|n| mesh.pos(n));
            assert!(hmorph_topo::quality::pyramid_scaled_jacobian(&q) > 0.0, "{name}: pyramid {p}");
        }
        // No quad face of a hex touches a triangle: each hex face is another hex's, a pyramid's
        // base, or an input quad.
        for h in mesh.hex_ids() {
            let hv = mesh.hex(h).v;
            for f in hmorph_topo::mesh::HEX_FACES {
                let q = f.map(|i| hv[i]);
                let key = hmorph_topo::mesh::quad_key(q);
                let shared = mesh.star(q[0]).iter().any(|e| match e.kind() {
                    ElemKind::Hex => {
                        e.slot() != h && {
                            let w = mesh.hex(e.slot()).v;
                            hmorph_topo::mesh::HEX_FACES
                                .iter()
                                .any(|g| hmorph_topo::mesh::quad_key(g.map(|i| w[i])) == key)
                        }
                    }
                    ElemKind::Pyramid => {
                        let w = mesh.pyramid(e.slot()).v;
                        hmorph_topo::mesh::quad_key([w[0], w[1], w[2], w[3]]) == key
                    }
                    ElemKind::Tet => false,
                });
                let input = mesh.boundary().unwrap().faces.iter().any(|face| match face {
                    hmorph_topo::surface::Face::Quad(b) => hmorph_topo::mesh::quad_key(*b) == key,
                    _ => false,
                });
                assert!(shared || input, "{name}: hex {h} face {q:?} touches triangles");
            }
        }
        let pts = |v: &[u32]| v.iter().map(|&n| mesh.pos(n)).collect::<Vec<_>>();
        let hex_volume: f64 =
            mesh.hex_ids().map(|h| hmorph_topo::quality::hex_volume(&pts(&mesh.hex(h).v).try_into().unwrap())).sum();
        let total = mesh.boundary().unwrap().enclosed_volume;
        let psj: Vec<f64> = mesh
            .pyramid_ids()
            .map(|p| hmorph_topo::quality::pyramid_scaled_jacobian(&pts(&mesh.pyramid(p).v).try_into().unwrap()))
            .collect();
        let tmin = mesh
            .tet_ids()
            .map(|t| hmorph_topo::quality::tet_scaled_jacobian(&mesh.tet_points(t)))
            .fold(f64::INFINITY, f64::min);
        let (pmin, pmean) = if psj.is_empty() {
            (0.0, 0.0)
        } else {
            (psj.iter().copied().fold(f64::INFINITY, f64::min), psj.iter().sum::<f64>() / psj.len() as f64)
        };
        assert!((r.min_sj - pmin).abs() < 1e-12 && (r.mean_sj - pmean).abs() < 1e-12, "{name}: report's pyramid SJ");
        // Floats in the report are pinned rounded, like the rest.
        r.min_sj = 0.0;
        r.mean_sj = 0.0;
        let stats = Final {
            hexes_formed: hexes,
            hexes: mesh.hex_count(),
            pyramids: mesh.pyramid_count(),
            tets: mesh.tet_count(),
            nodes: mesh.node_count(),
            hex_volume_pct: format!("{:.2}", 100.0 * hex_volume / total),
            pyramid_min_sj: format!("{pmin:.4}"),
            pyramid_mean_sj: format!("{pmean:.4}"),
            tet_min_sj: format!("{:.4}", if tmin.is_finite() { tmin } else { 0.0 }),
            report: r,
        };
        insta::assert_yaml_snapshot!(format!("final_{}", name.replace('.', "_")), stats);
    }
}

/// Every pyramid can go back to its two tets, its base constrained again (as the input face or a
/// front quad), the mesh valid after each; the pyramids formed again then make it whole.
#[test]
fn every_pyramid_goes_back_to_tets_and_comes_again() {
    // With seams (or with folds refused) the cube's front leaves no quad facing tets, so no
    // pyramid: without both it leaves a few cells of tets, a small case with pyramids of every way.
    let opts = FrontOptions { seams: false, refuse_folds: false, ..FrontOptions::default() };
    let mut mesh = after_front_with("cube.obj", &opts);
    form_pyramids(&mut mesh, &mut TetOps::default());
    let pyramids: Vec<u32> = mesh.pyramid_ids().collect();
    assert!(!pyramids.is_empty());
    for &p in &pyramids {
        let c = pyramid_to_tets(&mut mesh, p).unwrap_or_else(|e| panic!("pyramid {p}: {e}"));
        assert!(quads_facing_tets(&mesh).contains(&c), "pyramid {p}: its base faces tets again");
        let v = validate(&mesh);
        assert!(v.is_empty(), "after pyramid {p}: {:?}", &v[..v.len().min(3)]);
    }
    assert_eq!(mesh.pyramid_count(), 0);
    assert_eq!(quads_facing_tets(&mesh).len(), pyramids.len());
    let r = form_pyramids(&mut mesh, &mut TetOps::default());
    assert_eq!(r.quads_left, 0, "{r:?}");
    let v = hmorph_topo::validate_with(&mesh, &hmorph_topo::ValidateOptions::finished());
    assert!(v.is_empty(), "{:?}", &v[..v.len().min(3)]);
}

/// Pushing a quad into its hex (`push::push_and_form`) either gives it its pyramid with the mesh
/// valid, or leaves the mesh exactly as it was: on every quad of blocky's front where no way
/// works at first.
#[test]
fn a_pushed_quad_gets_its_pyramid_or_the_mesh_is_as_it_was() {
    // Without the front's second proto-hex on the picked front, whose front leaves blocky all
    // but hex, so that quads needing a push are there.
    let opts = FrontOptions { own_base_on_failure: false, ..FrontOptions::default() };
    let mut mesh = after_front_with("blocky.obj", &opts);
    let mut ops = TetOps::default();
    let (mut formed, mut refused) = (0, 0);
    for id in quads_facing_tets(&mesh) {
        if hmorph_pyramid::form_pyramid(&mut mesh, &mut ops, id).is_ok() {
            continue;
        }
        let before = mesh.clone();
        match hmorph_pyramid::push::push_and_form(&mut mesh, &mut ops, id) {
            Some(_) => {
                formed += 1;
                let v = validate(&mesh);
                assert!(v.is_empty(), "{:?}", &v[..v.len().min(3)]);
            }
            None => {
                refused += 1;
                assert!(mesh == before, "a refused push changed the mesh");
            }
        }
    }
    assert!(formed > 0 && refused > 0, "{formed} formed, {refused} refused");
}
