//! On a pure tet mesh every boundary quad faces tets: pyramids on all of them give a conforming
//! mesh whose boundary is the input quads themselves.

use hmorph_pyramid::{form_pyramids, quads_facing_tets};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::quality::{pyramid_scaled_jacobian, tet_scaled_jacobian};
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::validate;
use std::path::Path;

#[derive(serde::Serialize)]
struct Stats {
    quads: usize,
    merged: usize,
    transformed: usize,
    apex: usize,
    failed: usize,
    tets: usize,
    pyramids: usize,
    nodes: usize,
    pyramid_min_sj: String,
    pyramid_mean_sj: String,
    tet_min_sj: String,
}

fn run(name: &str) -> hmorph_pyramid::PyramidReport {
    run_at(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name), name)
}

fn run_at(path: &Path, name: &str) -> hmorph_pyramid::PyramidReport {
    let s = hmorph_io::read_surface(path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mut mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    let quads = p.mesh.faces.len();
    assert_eq!(quads_facing_tets(&mesh).len(), quads, "{name}: every input quad faces tets");
    let nodes_before = mesh.node_count();
    let r = form_pyramids(&mut mesh, &mut TetOps::default());
    let v = validate(&mesh);
    assert!(v.is_empty(), "{name}: {} violations, first {:?}", v.len(), &v[..v.len().min(3)]);
    assert_eq!(r.quads, quads);
    assert_eq!(r.merged + r.transformed + r.apex - r.pyramids_undone + r.failed, quads, "{name}");
    assert_eq!(r.quads_left, 0, "{name}");
    assert_eq!(mesh.pyramid_count(), r.merged + r.transformed + r.apex - r.pyramids_undone, "{name}");
    assert_eq!(
        mesh.node_count(),
        nodes_before + r.apex + r.flat_tet_nodes,
        "{name}: an apex node per apex pyramid, and the flat tets' nodes, none else"
    );
    // Every quad gets its pyramid, cube_cyls' warped quads with a sliver of their own four nodes
    // behind them included.
    assert_eq!(r.failed, 0, "{name}: {r:?}");
    assert_eq!(quads_facing_tets(&mesh).len(), r.failed, "{name}: only the failed quads face triangles");
    let (mut pmin, mut psum) = (f64::INFINITY, 0.0);
    for id in mesh.pyramid_ids() {
        let q = pyramid_scaled_jacobian(&mesh.pyramid(id).v.map(|n| mesh.pos(n)));
        assert!(q > 0.0, "{name}: pyramid {id}");
        pmin = pmin.min(q);
        psum += q;
    }
    let tmin = mesh.tet_ids().map(|t| tet_scaled_jacobian(&mesh.tet_points(t))).fold(f64::INFINITY, f64::min);
    assert!(tmin > 0.0, "{name}");
    assert!((r.min_sj - pmin).abs() < 1e-12 && (r.mean_sj - psum / mesh.pyramid_count() as f64).abs() < 1e-12);
    let stats = Stats {
        quads,
        merged: r.merged,
        transformed: r.transformed,
        apex: r.apex,
        failed: r.failed,
        tets: mesh.tet_count(),
        pyramids: mesh.pyramid_count(),
        nodes: mesh.node_count(),
        pyramid_min_sj: format!("{pmin:.4}"),
        pyramid_mean_sj: format!("{:.4}", psum / mesh.pyramid_count() as f64),
        tet_min_sj: format!("{tmin:.4}"),
    };
    insta::assert_yaml_snapshot!(format!("pyramids_on_tetmesh_{}", name.replace('.', "_")), stats);
    r
}

#[test]
fn cube_and_penta() {
    run("cube.obj");
    run("penta.obj");
}

#[test]
fn blocky_and_cutblock() {
    run("blocky.obj");
    run("cutblock.obj");
}

#[test]
fn cube_cyls() {
    run("cube_cyls.obj");
}

/// A long, thin input quad at a small hole (gmsh's, 0.03 by 0.25, on a hole of radius 0.08) whose
/// tets are star-shaped only from apex points off the normal through its centroid, or once
/// carved: no way of the rounds and no rescue closes it, the carved fans of the last resort do
/// (`form_pyramid_carved`). Without them the quad is left facing tets.
#[test]
fn a_thin_quad_at_a_small_hole_closes_in_the_last_resort() {
    let r = run("smallhole.obj");
    assert_eq!(r.last_resort, 1, "{r:?}");
}

/// The 4 x 4 cube with every node moved by up to 0.08 (edges of 0.25), a mutant of
/// `tools/fuzz_cli.py --mode geometry`: its quads are warped by up to 55 degrees between their
/// triangles. On its tet mesh two quads were left open: for each, every way and the carved fans
/// failed while the pyramids of the quads next to it stood. Those pyramids go back to tets, the
/// open quad takes its pyramid first and they take theirs again (`joint_last_resort`), and every
/// quad closes.
#[test]
fn a_jittered_cube_closes_when_the_neighbours_pyramids_make_room() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube_jittered.obj");
    let r = run_at(&path, "cube_jittered.obj");
    assert!(r.last_resort >= 1, "{r:?}");
}
