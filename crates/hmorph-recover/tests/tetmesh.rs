//! The boundary-constrained tet mesh of every fixture is valid: positive tets, conforming,
//! its boundary exactly the input faces, its volume the enclosed one.

use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::quality::{tet_dihedral_angles, tet_scaled_jacobian};
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::validate;
use std::path::Path;

/// (min dihedral angle in degrees, min and mean Verdict scaled Jacobian) of the tets.
fn quality(mesh: &hmorph_topo::Mesh) -> (f64, f64, f64) {
    let (mut dmin, mut qmin, mut sum) = (180.0f64, f64::INFINITY, 0.0);
    for t in mesh.tet_ids() {
        let p = mesh.tet_points(t);
        dmin = dmin.min(tet_dihedral_angles(&p).0);
        let q = tet_scaled_jacobian(&p);
        qmin = qmin.min(q);
        sum += q;
    }
    (dmin, qmin, sum / mesh.tet_count() as f64)
}

fn run(name: &str) -> (usize, hmorph_recover::TetMeshReport) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mesh, report) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap_or_else(|e| panic!("{name}: {e}"));
    // Only nearly planar quads may take the other diagonal, within a tiny volume budget, and the
    // recorded volume follows exactly.
    let v0 = p.report.enclosed_volume;
    assert!(
        report.volume_change.abs() <= hmorph_recover::tetmesh::VOLUME_BUDGET * v0,
        "{name}: {}",
        report.volume_change
    );
    let recorded = mesh.boundary().unwrap().enclosed_volume;
    assert!((recorded - (v0 + report.volume_change)).abs() <= 1e-14 * v0, "{name}: {recorded}");
    let surface_nodes = p.mesh.points.len();
    assert_eq!(
        mesh.node_count() - surface_nodes,
        report.steiner_points_kept + report.interior_nodes + report.sliver_nodes,
        "{name}: nodes beyond the surface's are Steiner points and refinement's interior nodes"
    );
    assert!(
        (0..surface_nodes as u32).all(|n| mesh.node_exists(n) && mesh.pos(n) == p.mesh.points[n as usize]),
        "{name}: surface nodes kept in place"
    );
    let v = validate(&mesh);
    assert!(v.is_empty(), "{name}: {} violations, first {:?}", v.len(), &v[..v.len().min(5)]);
    let (dmin, qmin, qmean) = quality(&mesh);
    eprintln!(
        "{name}: {} tets, min dihedral {dmin:.2}, SJ min {qmin:.4} mean {qmean:.4}, {report:?}",
        mesh.tet_count()
    );
    // Positive in floating point too (what Verdict and solvers see), and better on average than
    // TetGen -pq1.414Y on the same surfaces (mean scaled Jacobian 0.546 to 0.569, docs/surface.md).
    assert!(qmin > 0.0, "{name}");
    assert!(qmean >= 0.57, "{name}: mean scaled Jacobian {qmean}");
    if ["cube.obj", "penta.obj", "blocky.obj", "cutblock.obj"].contains(&name) {
        assert!(dmin >= 10.0, "{name}: min dihedral {dmin}");
    }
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
    assert!(r.missing_edges > 0, "this fixture needs edge recovery: the test exercises it");
}
