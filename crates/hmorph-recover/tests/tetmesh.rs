//! The boundary-constrained tet mesh of every fixture is valid: positive tets, conforming,
//! its boundary exactly the input faces, its volume the enclosed one.

use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::validate;
use std::path::Path;

fn run(name: &str) -> (usize, hmorph_recover::TetMeshReport) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mesh, report) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        report.volume_change, 0.0,
        "{name}: every quad keeps its own diagonal"
    );
    assert_eq!(
        mesh.boundary().unwrap().enclosed_volume,
        p.report.enclosed_volume
    );
    let surface_nodes = p.mesh.points.len();
    assert_eq!(
        mesh.node_count() - surface_nodes,
        report.steiner_points_kept,
        "{name}: nodes beyond the surface's are Steiner points"
    );
    assert!(
        (0..surface_nodes as u32)
            .all(|n| mesh.node_exists(n) && mesh.pos(n) == p.mesh.points[n as usize]),
        "{name}: surface nodes kept in place"
    );
    let v = validate(&mesh);
    assert!(
        v.is_empty(),
        "{name}: {} violations, first {:?}",
        v.len(),
        &v[..v.len().min(5)]
    );
    eprintln!("{name}: {} tets, {report:?}", mesh.tet_count());
    (mesh.tet_count(), report)
}

#[test]
fn cube_and_blocky() {
    run("cube.obj");
    run("blocky.obj");
}

#[test]
fn penta_and_cutblock() {
    run("penta.obj");
    run("cutblock.obj");
}

#[test]
fn cube_cyls() {
    run("cube_cyls.obj");
    let (_, r) = run("cube_cyls_fine.obj");
    assert!(
        r.missing_edges > 0,
        "this fixture needs edge recovery: the test exercises it"
    );
}
