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

/// The stage's statistics pinned per input: counts, shares and quality (rounded so that only a
/// change in the result shows, not the last bits of a float), and the transformations it used.
#[derive(serde::Serialize)]
struct Stats {
    nodes: usize,
    tets: usize,
    steiner_points_kept: usize,
    interior_nodes: usize,
    sliver_nodes: usize,
    flat_tet_nodes: usize,
    missing_edges: usize,
    missing_faces: usize,
    flipped_diagonals: usize,
    recovery: hmorph_recover::recovery::RecoveryStats,
    min_dihedral_deg: String,
    min_sj: String,
    mean_sj: String,
    transformations: hmorph_tetops::Counters,
}

fn run(name: &str) -> (usize, hmorph_recover::TetMeshReport) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let s = hmorph_io::read_surface(&path).unwrap();
    run_surface(name, s)
}

fn run_surface(name: &str, s: hmorph_topo::SurfaceMesh) -> (usize, hmorph_recover::TetMeshReport) {
    let (mesh, report, ops, (dmin, qmin, qmean)) = checked(name, s);
    let stats = Stats {
        nodes: mesh.node_count(),
        tets: mesh.tet_count(),
        steiner_points_kept: report.steiner_points_kept,
        interior_nodes: report.interior_nodes,
        sliver_nodes: report.sliver_nodes,
        flat_tet_nodes: report.flat_tet_nodes,
        missing_edges: report.missing_edges,
        missing_faces: report.missing_faces,
        flipped_diagonals: report.flipped_diagonals,
        recovery: report.recovery,
        min_dihedral_deg: format!("{dmin:.2}"),
        min_sj: format!("{qmin:.4}"),
        mean_sj: format!("{qmean:.4}"),
        transformations: ops.counters,
    };
    insta::assert_yaml_snapshot!(format!("tetmesh_{}", name.replace('.', "_")), stats);
    (mesh.tet_count(), report)
}

/// The stage on `s` with every check of [`run_surface`] but the pinned statistics: the mesh, the
/// report, the counters and (min dihedral angle, min and mean scaled Jacobian).
fn checked(
    name: &str,
    s: hmorph_topo::SurfaceMesh,
) -> (hmorph_topo::Mesh, hmorph_recover::TetMeshReport, TetOps, (f64, f64, f64)) {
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
        report.steiner_points_kept + report.interior_nodes + report.sliver_nodes + report.flat_tet_nodes,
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
    // The generated torus and plate are coarser (fewer interior nodes per surface quad); TetGen
    // -pq1.414Y gives them a mean of 0.50 and 0.49. A twisted prism has some thirty tets, all
    // touching the surface: no mean to speak of.
    let mean_bar = if name.ends_with(".obj") { 0.57 } else { 0.5 };
    if !name.starts_with("twisted") {
        assert!(qmean >= mean_bar, "{name}: mean scaled Jacobian {qmean}");
    }
    // The bar, on every fixture (cube_cyls_fine included: its three warped quads with a
    // 168 to 173 degree corner on their 0-2 split are handled by nodes next to the flat tets,
    // docs/tetmesh.md).
    if name.ends_with(".obj") {
        assert!(dmin >= 10.0, "{name}: min dihedral {dmin}");
    }
    (mesh, report, ops, (dmin, qmin, qmean))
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

/// The fixture solids meshed with few irregular nodes (gmsh's quasi-structured quads,
/// `tools/quasi_structured.py`). On the bored cube's, long quads span half a radian of a bore: the
/// chord of such a quad's edge runs outside the solid, and the tets that cross it lie there
/// too, so its recovery needs its Steiner points on the outside (they go with the exterior
/// tets); and flat tets there need a second round of polish to reach 10 degrees. On the finer
/// one, an edge needs its Steiner points round the crossing itself.
#[test]
fn quasi_structured_surfaces() {
    run("cutblock_qs.obj");
    let (_, r) = run("cube_cyls_qs.obj");
    assert!(r.missing_edges > 0, "this surface needs edge recovery: the test exercises it");
    // One edge here needs its Steiner points round the crossing itself: neither inward nor
    // outward ones clear it.
    run("cube_cyls_qs_fine.obj");
}

/// The finer quasi-structured bored cube with its warped quads listed so that their diagonals
/// meet (`hmorph diagonals`): the same edges in another order within each quad. Recovered in
/// the surface's order, a chord on a bore's rim is boxed in by the chords recovered before it,
/// which no flip or Steiner point gets through: the edges start again with it first. A triangle
/// there is then pierced by the edges of one Steiner point just beyond it, which is moved back
/// across the triangle's plane.
#[test]
fn turned_diagonals_need_an_edge_first_and_a_node_moved_back() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube_cyls_qs_fine.obj");
    let mut s = hmorph_io::read_surface(&path).unwrap();
    let turned = hmorph_topo::surface::orient_diagonals(&mut s);
    assert!(turned.turned_quads > 0);
    let (_, r) = run_surface("cube_cyls_qs_fine_turned", s);
    assert!(r.edge_restarts > 0, "{r:?}");
    assert!(r.recovery.perturbations > 0, "{r:?}");
}

/// The finer quasi-structured bored cube with one quad (face 2093, on a bore next to the cube's
/// face) listed from its second node: the same surface but for that quad's `0-2` diagonal. Its
/// record then locks the other diagonal from the start, and a rim edge 0.07 from one of its
/// edges stays stuck even when it goes first: the edges start again with the quads round the
/// stuck edge turned one at a time for the edge phase only, and every face is still recovered on
/// its own diagonal (`run_surface` checks the boundary and the volume).
#[test]
fn one_quad_listed_from_another_node_needs_its_diagonal_turned_for_the_edges() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube_cyls_qs_fine.obj");
    let mut s = hmorph_io::read_surface(&path).unwrap();
    assert!(matches!(s.faces[2093], hmorph_topo::surface::Face::Quad(_)));
    turn(&mut s.faces[2093], 1);
    let (_, r) = run_surface("cube_cyls_qs_fine_one_quad_turned", s);
    assert!(r.diagonals_turned_for_edges > 0, "{r:?}");
}

/// The plate with a small bore, with one quad on the bore's wall (face 1405: three nodes on the
/// rim, one on the wall) listed from its wall node: its `0-2` diagonal then runs down the wall,
/// while its mirror image across the bore (face 1409) keeps the chord across the rim. The edges
/// that pierce that quad's triangles are chords across the bore, outside the solid, where the
/// Steiner points inside it never reach: the face is recovered with points from the outside
/// rather than on its other diagonal (which changed the volume by 7.4e-7 of it, over the limit).
#[test]
fn a_face_pierced_from_outside_the_solid_gets_its_steiner_points_there() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/smallhole.obj");
    let mut s = hmorph_io::read_surface(&path).unwrap();
    assert!(matches!(s.faces[1405], hmorph_topo::surface::Face::Quad(_)));
    turn(&mut s.faces[1405], 3);
    let (_, r) = run_surface("smallhole_one_quad_turned", s);
    assert!(r.faces_from_outside > 0, "{r:?}");
}

/// Face `f` listed from its `k`-th node on: the same face, the same orientation.
fn turn(f: &mut hmorph_topo::surface::Face, k: usize) {
    use hmorph_topo::surface::Face;
    *f = match *f {
        Face::Quad(q) => Face::Quad(std::array::from_fn(|i| q[(i + k) % 4])),
        Face::Tri(t) => Face::Tri(std::array::from_fn(|i| t[(i + k) % 3])),
    };
}

/// Fixture `name` with every face listed from another node: `offsets` holds one digit per face,
/// in file order, how many places its listing turns (`tools/rotate_listing.py`), and the points
/// are numbered by first use, as the file written so and read back would be.
fn listed(name: &str, offsets: &str) -> hmorph_topo::SurfaceMesh {
    use hmorph_topo::surface::Face;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let mut s = hmorph_io::read_surface(&path).unwrap();
    let offsets: Vec<usize> = offsets.chars().filter_map(|c| c.to_digit(10)).map(|d| d as usize).collect();
    assert_eq!(offsets.len(), s.faces.len());
    for (f, &k) in s.faces.iter_mut().zip(&offsets) {
        turn(f, k);
    }
    let mut id = vec![u32::MAX; s.points.len()];
    let mut points = Vec::with_capacity(s.points.len());
    for f in s.faces.iter_mut() {
        let renumber = |n: &mut u32| {
            if id[*n as usize] == u32::MAX {
                id[*n as usize] = points.len() as u32;
                points.push(s.points[*n as usize]);
            }
            *n = id[*n as usize];
        };
        match f {
            Face::Quad(q) => q.iter_mut().for_each(renumber),
            Face::Tri(t) => t.iter_mut().for_each(renumber),
        }
    }
    s.points = points;
    s
}

/// The quasi-structured bored cube listed as `tools/rotate_listing.py` seed 3 does
/// (`tests/data/cube_cyls_qs_listing_3.txt`). The quality pass there left a cap of four surface
/// nodes over the edge between two surface triangles, at 9.04 degrees: no node of it may move,
/// and the Delaunay cavities of the points next to it do not reach it. The fans of the shell of
/// its free edge do. Named as a fixture, so the fixtures' bars hold (10 degrees, mean scaled
/// Jacobian 0.57).
#[test]
fn a_cap_of_surface_nodes_gets_a_fan_of_its_free_edges_shell() {
    let s = listed("cube_cyls_qs.obj", include_str!("data/cube_cyls_qs_listing_3.txt"));
    run_surface("cube_cyls_qs_listing_3.obj", s);
}

/// The finer quasi-structured bored cube listed as seed 1 does
/// (`tests/data/cube_cyls_qs_fine_listing_1.txt`): the long warped quads along the bores'
/// intersection cannot all keep their own diagonals when those are recovered after the
/// surface's edges (the stage refused it, 7.6e-6 of the volume over `VOLUME_LIMIT`); before
/// them, every one goes in. Under the fixtures' bars.
#[test]
fn long_warped_diagonals_go_in_before_the_surface_edges_where_after_fails() {
    let s = listed("cube_cyls_qs_fine.obj", include_str!("data/cube_cyls_qs_fine_listing_1.txt"));
    run_surface("cube_cyls_qs_fine_listing_1.obj", s);
}

/// Schonhardt-like twisted prisms: no tet mesh of their nodes alone exists, so each needs an
/// interior Steiner point, and none may lie on the boundary (the validator checks that the
/// boundary is exactly the input faces, and `run` that the surface nodes are the input's).
#[test]
fn twisted_prisms_need_interior_steiner_points() {
    for twist in [5.0, 30.0, 45.0] {
        let s = hmorph_topo::surface::generate::twisted_prism(twist).unwrap();
        let (_, r) = run_surface(&format!("twisted_{twist}"), s);
        assert!(r.steiner_points_kept > 0, "twist {twist}: {r:?}");
    }
}

/// Cube surfaces, each `n x n` per side and `size` wide with its low corner at `at`, in one
/// surface; `inward` ones face into their cube (the wall of a cavity).
fn nested_cubes(cubes: &[(usize, f64, f64, bool)]) -> hmorph_topo::SurfaceMesh {
    use hmorph_topo::surface::Face;
    let mut out = hmorph_topo::SurfaceMesh { points: Vec::new(), faces: Vec::new() };
    for &(n, size, at, inward) in cubes {
        let c = hmorph_topo::surface::generate::cube(n, size);
        let base = out.points.len() as u32;
        out.points.extend(c.points.iter().map(|&p| p + hmorph_topo::DVec3::splat(at)));
        out.faces.extend(c.faces.iter().map(|f| match *f {
            Face::Quad(mut q) => {
                if inward {
                    q.reverse();
                }
                Face::Quad(q.map(|i| i + base))
            }
            Face::Tri(mut t) => {
                if inward {
                    t.reverse();
                }
                Face::Tri(t.map(|i| i + base))
            }
        }));
    }
    out
}

/// A cavity's tets are outside the solid though no flood from the enclosing box reaches them (a
/// constrained face is in the way), and an island inside the cavity is solid again: the tets that
/// stay fill exactly the solid, none of them in the cavity and all of the island.
#[test]
fn cavities_and_islands_in_them() {
    for (name, cubes, volume) in [
        ("cavity", vec![(4, 4.0, 0.0, false), (2, 2.0, 1.0, true)], 64.0 - 8.0),
        ("island", vec![(6, 6.0, 0.0, false), (4, 4.0, 1.0, true), (2, 2.0, 2.0, false)], 216.0 - 64.0 + 8.0),
    ] {
        let s = nested_cubes(&cubes);
        let p = prepare_surface(s.clone(), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        let total: f64 = mesh.tet_ids().map(|t| hmorph_topo::quality::tet_volume(&mesh.tet_points(t))).sum();
        assert!((total - volume).abs() < 1e-9 * volume, "{name}: tets hold {total}, the solid {volume}");
        // Where each tet's centroid is: in the solid, never in the cavity between the walls.
        let inside = |c: hmorph_topo::DVec3, lo: f64, size: f64| {
            c.cmpgt(hmorph_topo::DVec3::splat(lo)).all() && c.cmplt(hmorph_topo::DVec3::splat(lo + size)).all()
        };
        for t in mesh.tet_ids() {
            let c = mesh.tet_points(t).iter().sum::<hmorph_topo::DVec3>() / 4.0;
            let in_cavity = inside(c, cubes[1].2, cubes[1].1) && !cubes.get(2).is_some_and(|i| inside(c, i.2, i.1));
            assert!(!in_cavity, "{name}: tet {t} at {c} is in the cavity");
        }
        run_surface(name, s);
    }
}

/// Generated surfaces with curvature, holes and genus.
#[test]
fn torus_plate_sphere() {
    use hmorph_topo::surface::generate;
    run_surface("torus", generate::torus(24, 12, 1.0, 0.3).unwrap());
    run_surface("plate", generate::plate_with_holes(&generate::Plate::default()).unwrap());
    run_surface("sphere", generate::sphere(12).unwrap());
}

/// The same faces listed from other nodes (same orientation) reach the stage's recovery in
/// another order, and a warped quad's `0-2` split may then be its other diagonal: the generated
/// surfaces mesh within the bars whatever node each quad is listed from (`tools/rotate_listing.py`
/// sweeps the fixtures the same way, docs/tetmesh.md).
#[test]
fn any_listing_of_the_generated_surfaces() {
    use hmorph_topo::surface::generate;
    let surfaces = [
        ("torus", generate::torus(24, 12, 1.0, 0.3).unwrap()),
        ("plate", generate::plate_with_holes(&generate::Plate::default()).unwrap()),
        ("sphere", generate::sphere(6).unwrap()),
        ("boxes", generate::random_boxes(3, 6).unwrap()),
    ];
    for (name, s) in surfaces {
        for seed in 1..=2u64 {
            let mut turned = s.clone();
            let mut x = seed;
            for f in &mut turned.faces {
                if let hmorph_topo::surface::Face::Quad(q) = f {
                    // A small LCG: the offset of each quad, the same on every run.
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    q.rotate_left((x >> 62) as usize);
                }
            }
            let (_, _, _, (dmin, _, qmean)) = checked(&format!("{name}, listing {seed}"), turned);
            assert!(dmin >= 10.0, "{name}, listing {seed}: min dihedral {dmin}");
            assert!(qmean >= 0.5, "{name}, listing {seed}: mean scaled Jacobian {qmean}");
        }
    }
}

/// A graded size field fills the interior of a sphere with larger tets: fewer of them, the mesh
/// still valid, the surface kept, and the tets near the surface as small as without grading.
#[test]
fn grading_coarsens_the_interior_only() {
    use hmorph_recover::{tetmesh_with, TetMeshOptions};
    let s = hmorph_topo::surface::generate::sphere(12).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mesh_with = |grading: f64| {
        let mut ops = TetOps::default();
        tetmesh_with(
            &p.mesh,
            p.report.enclosed_volume,
            &mut ops,
            &TetMeshOptions { refine: hmorph_recover::refine::RefineOptions { grading, ..Default::default() } },
        )
        .unwrap()
        .0
    };
    let uniform = mesh_with(0.0);
    let graded = mesh_with(0.5);
    assert!(validate(&graded).is_empty());
    assert!(
        graded.tet_count() * 3 < uniform.tet_count() * 2,
        "graded {} against uniform {} tets",
        graded.tet_count(),
        uniform.tet_count()
    );
    let surface_nodes = p.mesh.points.len() as u32;
    assert!((0..surface_nodes).all(|n| graded.pos(n) == p.mesh.points[n as usize]));
    // The mean edge of the tets at the surface and of those deepest inside (the unit sphere's
    // centre region), graded against uniform.
    let mean_edge = |m: &hmorph_topo::Mesh, pick: &dyn Fn(&[hmorph_topo::DVec3; 4]) -> bool| {
        let (mut sum, mut count) = (0.0, 0usize);
        for t in m.tet_ids() {
            let q = m.tet_points(t);
            if pick(&q) {
                for [i, j] in hmorph_topo::mesh::TET_EDGES {
                    sum += q[i].distance(q[j]);
                    count += 1;
                }
            }
        }
        sum / count.max(1) as f64
    };
    let deep = |q: &[hmorph_topo::DVec3; 4]| q.iter().all(|x| x.length() < 0.4);
    let at_surface = |q: &[hmorph_topo::DVec3; 4]| q.iter().filter(|x| x.length() > 0.999).count() >= 3;
    let (u_deep, g_deep) = (mean_edge(&uniform, &deep), mean_edge(&graded, &deep));
    let (u_surf, g_surf) = (mean_edge(&uniform, &at_surface), mean_edge(&graded, &at_surface));
    assert!(g_deep > 1.5 * u_deep, "deep tets: graded {g_deep} against uniform {u_deep}");
    assert!(g_surf < 1.2 * u_surf, "surface tets: graded {g_surf} against uniform {u_surf}");
}

/// The first layer through the whole stage (`RefineOptions::first_layer`) on the 4 x 4 x 4 unit
/// cube: the 26 seeds (the lattice points next to the surface, `refine::tests`) counted, the
/// surface kept, the mesh valid; none when off.
#[test]
fn the_first_layer_seeds_26_nodes_in_a_4_x_4_x_4_cube() {
    use hmorph_recover::refine::RefineOptions;
    use hmorph_recover::{tetmesh_with, TetMeshOptions};
    let p = prepare_surface(hmorph_topo::surface::generate::cube(4, 1.0), &CheckOptions::default()).unwrap();
    let run = |first_layer: f64| {
        let opts = TetMeshOptions { refine: RefineOptions { first_layer, ..Default::default() } };
        tetmesh_with(&p.mesh, p.report.enclosed_volume, &mut TetOps::default(), &opts).unwrap()
    };
    let (mesh, report) = run(1.0);
    assert!(validate(&mesh).is_empty());
    assert_eq!(report.first_layer_nodes, 26);
    assert!(report.interior_nodes >= report.first_layer_nodes);
    let surface_nodes = p.mesh.points.len() as u32;
    assert!((0..surface_nodes).all(|n| mesh.pos(n) == p.mesh.points[n as usize]));
    assert_eq!(run(0.0).1.first_layer_nodes, 0);
    assert_eq!(hmorph_recover::TetMeshOptions::for_front().refine.first_layer, hmorph_recover::refine::FIRST_LAYER);
}
