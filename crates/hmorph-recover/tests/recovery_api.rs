//! The recovery API's contract: each call either makes its edge or triangle exist, with a valid
//! mesh, or fails and leaves the mesh exactly as it was (slot for slot), with the counters too.

use hmorph_recover::boundary::mesh_of_surface;
use hmorph_recover::recovery::recover_quad_diagonal;
use hmorph_recover::{recover_edge, recover_triangle, RecoveryOptions};
use hmorph_tetops::{delaunay_of_nodes, TetOps};
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::{edge_key, NodeId};
use hmorph_topo::surface::{generate, prepare_surface, CheckOptions, SurfaceMesh};
use hmorph_topo::validate::Violation;
use hmorph_topo::{validate, DVec3, Face, Mesh};

/// Valid apart from what recovery and exterior removal have yet to do: the constrained faces
/// still missing, and the enclosing box's hull, whose faces are open (the box corners are the
/// eight nodes after the surface's).
fn valid_so_far(mesh: &Mesh) -> bool {
    let corners = mesh.boundary().map_or(0, |b| b.nodes.len()) as NodeId..;
    let corners = corners.start..corners.start + 8;
    validate(mesh).iter().all(|v| match v {
        Violation::OpenFace { face } => face.iter().all(|n| corners.contains(n)),
        v => matches!(
            v,
            Violation::MissingBoundaryFace { .. }
                | Violation::MissingConstraint { .. }
                | Violation::VolumeMismatch { .. }
        ),
    })
}

fn fixture(name: &str) -> SurfaceMesh {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    hmorph_io::read_surface(&path).expect("fixture")
}

/// The Delaunay tets of the surface's nodes, before any recovery.
fn delaunay(s: SurfaceMesh) -> (Mesh, Vec<[NodeId; 3]>) {
    let p = prepare_surface(s, &CheckOptions::default()).expect("a valid surface");
    let mut mesh = mesh_of_surface(&p.mesh, p.report.enclosed_volume);
    let nodes: Vec<NodeId> = (0..p.mesh.points.len() as NodeId).collect();
    delaunay_of_nodes(&mut mesh, &nodes, 0.5).expect("Delaunay");
    let tris = mesh
        .constraint_ids()
        .flat_map(|id| {
            let (a, b) = mesh.constraint(id).triangles();
            std::iter::once(a).chain(b)
        })
        .collect();
    (mesh, tris)
}

fn edges_of(tris: &[[NodeId; 3]]) -> Vec<[NodeId; 2]> {
    let mut e: Vec<[NodeId; 2]> =
        tris.iter().flat_map(|t| (0..3).map(move |i| edge_key(t[i], t[(i + 1) % 3]))).collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// Runs every missing edge through `recover_edge` under `opts`, checking the contract each time;
/// returns (successes, failures).
fn edges_all_or_nothing(mesh: &mut Mesh, edges: &[[NodeId; 2]], opts: &RecoveryOptions) -> (usize, usize) {
    let mut ops = TetOps::default();
    let (mut ok, mut failed) = (0, 0);
    for &[a, b] in edges {
        if mesh.tet_edge_exists(a, b) {
            continue;
        }
        let before = mesh.clone();
        let counters = ops.counters;
        match recover_edge(mesh, &mut ops, a, b, DVec3::ZERO, opts) {
            Ok(_) => {
                assert!(mesh.tet_edge_exists(a, b), "recovered edge {a}-{b} is missing");
                ok += 1;
            }
            Err(_) => {
                assert!(*mesh == before, "failed recovery of {a}-{b} changed the mesh");
                assert_eq!(ops.counters, counters, "failed recovery of {a}-{b} counted work");
                failed += 1;
            }
        }
    }
    (ok, failed)
}

#[test]
fn a_starved_edge_recovery_fails_cleanly_and_a_full_one_succeeds() {
    let (mut mesh, tris) = delaunay(generate::torus(24, 12, 1.0, 0.3).unwrap());
    let edges = edges_of(&tris);
    // One step and no Steiner point: many edges of a torus cannot be made so; each such failure
    // must leave no trace.
    let starved = RecoveryOptions { max_steps: 1, max_steiner: 0, ..RecoveryOptions::default() };
    let (_, failed) = edges_all_or_nothing(&mut mesh, &edges, &starved);
    assert!(failed > 0, "the starved budget should fail somewhere, else this test checks nothing");
    assert!(valid_so_far(&mesh));
    // With the default budget every edge is recovered.
    let (_, failed) = edges_all_or_nothing(&mut mesh, &edges, &RecoveryOptions::default());
    assert_eq!(failed, 0);
    assert!(edges.iter().all(|&[a, b]| mesh.tet_edge_exists(a, b)));
    assert!(valid_so_far(&mesh));
}

#[test]
fn quad_and_triangle_recovery_is_all_or_nothing() {
    let (mut mesh, tris) = delaunay(fixture("cube_cyls.obj"));
    // The quads' own edges only, as the stage does: their diagonals are the quads' business.
    let quads: Vec<([NodeId; 4], usize)> = mesh
        .constraint_ids()
        .filter_map(|id| match mesh.constraint(id).face {
            Face::Quad(q) => Some((q, if mesh.constraint(id).diagonal == Diagonal::D02 { 0 } else { 1 })),
            Face::Tri(_) => None,
        })
        .collect();
    let mut edges: Vec<[NodeId; 2]> =
        quads.iter().flat_map(|(q, _)| (0..4).map(move |i| edge_key(q[i], q[(i + 1) % 4]))).collect();
    edges.sort_unstable();
    edges.dedup();
    // With no inward direction no Steiner point may be added, so an edge may stay missing: only
    // the contract is checked here, and a quad missing an edge is skipped below.
    edges_all_or_nothing(&mut mesh, &edges, &RecoveryOptions::default());
    let mut ops = TetOps::default();
    let (mut made, mut failed) = (0, 0);
    // A quad whose own diagonal is missing (the Delaunay tets took the other one): its sliver.
    for &(q, i) in &quads {
        let has_edges = (0..4).all(|k| mesh.tet_edge_exists(q[k], q[(k + 1) % 4]));
        if !has_edges || mesh.tet_edge_exists(q[i], q[i + 2]) {
            continue;
        }
        let before = mesh.clone();
        let counters = ops.counters;
        match recover_quad_diagonal(&mut mesh, &mut ops, q, i) {
            Ok(_) => {
                assert!(mesh.tet_edge_exists(q[i], q[i + 2]));
                made += 1;
            }
            Err(_) => {
                assert!(mesh == before, "failed recovery of quad {q:?} changed the mesh");
                assert_eq!(ops.counters, counters);
                failed += 1;
            }
        }
        assert!(valid_so_far(&mesh));
    }
    assert!(made + failed > 0, "some quad must have lacked its diagonal, else this test checks nothing");
    // Triangles whose edges are all there: recovered, or refused without a trace.
    let starved = RecoveryOptions { max_steps: 1, max_steiner: 0, ..RecoveryOptions::default() };
    for &t in &tris {
        if mesh.triangle_exists(t) || (0..3).any(|i| !mesh.tet_edge_exists(t[i], t[(i + 1) % 3])) {
            continue;
        }
        let before = mesh.clone();
        match recover_triangle(&mut mesh, &mut ops, t, DVec3::ZERO, &starved) {
            Ok(_) => assert!(mesh.triangle_exists(t)),
            Err(_) => assert!(mesh == before, "failed recovery of {t:?} changed the mesh"),
        }
    }
    assert!(valid_so_far(&mesh));
}
