//! Acceptance and refusal of input surfaces by `prepare_surface`, on the fixtures, the generators
//! and hand-made broken surfaces.

use hmorph_topo::surface::generate::{blocky, cube, penta, voxel_surface};
use hmorph_topo::surface::{prepare_surface, CheckOptions, SurfaceError};
use hmorph_topo::{DVec3, Face, SurfaceMesh};
use proptest::prelude::*;
use std::path::PathBuf;

fn opts() -> CheckOptions {
    CheckOptions::default()
}

/// Just enough OBJ for the fixtures: `v x y z` and `f a b c [d]` (1-based, `a/b/c` forms cut at
/// the first slash).
fn read_obj(text: &str) -> SurfaceMesh {
    let mut m = SurfaceMesh::default();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|s| s.parse().unwrap()).collect();
                m.points.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let n: Vec<u32> = it.map(|s| s.split('/').next().unwrap().parse::<u32>().unwrap() - 1).collect();
                m.faces.push(match n.len() {
                    3 => Face::Tri([n[0], n[1], n[2]]),
                    4 => Face::Quad([n[0], n[1], n[2], n[3]]),
                    k => panic!("face with {k} nodes"),
                });
            }
            _ => {}
        }
    }
    m
}

/// Volume by tets from the centroid of the nodes to each face's triangles, quads split on
/// diagonal 0-2 (`d13 = false`, the checks' triangulation: must agree to rounding) or 1-3 (differs
/// by the quads' non-planarity). Independent of the checks' formula (origin at the box centre, one
/// division at the end).
fn volume_other_way(m: &SurfaceMesh, d13: bool) -> f64 {
    let c = m.points.iter().copied().sum::<DVec3>() / m.points.len() as f64;
    let tet = |a: DVec3, b: DVec3, d: DVec3| (a - c).dot((b - c).cross(d - c)) / 6.0;
    let p = |i: u32| m.points[i as usize];
    m.faces
        .iter()
        .map(|f| match *f {
            Face::Tri([a, b, d]) => tet(p(a), p(b), p(d)),
            Face::Quad([a, b, d, e]) if d13 => tet(p(b), p(d), p(e)) + tet(p(b), p(e), p(a)),
            Face::Quad([a, b, d, e]) => tet(p(a), p(b), p(d)) + tet(p(a), p(d), p(e)),
        })
        .sum()
}

fn fixtures() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_fixture_passes_with_an_independent_volume() {
    let files = fixtures();
    assert!(files.len() >= 3, "fixtures missing: {files:?}");
    for f in files {
        let m = read_obj(&std::fs::read_to_string(&f).unwrap());
        let faces = m.faces.len();
        let p = prepare_surface(m, &opts()).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let r = &p.report;
        assert_eq!(r.quads + r.triangles, faces);
        assert_eq!(r.components, 1, "{}", f.display());
        assert!(!r.flipped, "{}", f.display());
        assert_eq!(r.even_quads, r.quads % 2 == 0);
        assert_eq!(r.euler_characteristic, r.nodes as i64 - r.edges as i64 + faces as i64);
        assert_eq!(r.genus * 2, 2 - r.euler_characteristic);
        let same = volume_other_way(&p.mesh, false);
        assert!(
            (r.enclosed_volume - same).abs() <= 1e-12 * same.abs(),
            "{}: {} vs {}",
            f.display(),
            r.enclosed_volume,
            same
        );
        // The other diagonal: the quads on the curved parts are slightly non-planar.
        let other = volume_other_way(&p.mesh, true);
        assert!(
            (r.enclosed_volume - other).abs() <= 1e-2 * other.abs(),
            "{}: {} vs {}",
            f.display(),
            r.enclosed_volume,
            other
        );
        assert!(r.enclosed_volume > 0.0);
        let bmin = r.quad_beta_min.unwrap();
        let bmean = r.quad_beta_mean.unwrap();
        // gmsh's quads round the small hole include one with a reflex corner, which the quad
        // metric signs (beta -0.032): a legitimate input, which the checks accept.
        let lowest = if f.ends_with("smallhole.obj") { -0.05 } else { 0.0 };
        assert!(bmin > lowest && bmin <= bmean + 1e-12 && bmean <= 1.0, "{}: beta {bmin} {bmean}", f.display());
        println!(
            "{}: {} nodes, {} quads, genus {}, volume {}, beta min {bmin:.3} mean {bmean:.3}",
            f.display(),
            r.nodes,
            r.quads,
            r.genus,
            r.enclosed_volume
        );
    }
}

fn assert_generated_ok(m: SurfaceMesh, volume: Option<f64>) -> hmorph_topo::surface::PreparedSurface {
    let before = m.clone();
    let p = prepare_surface(m, &opts()).unwrap();
    let r = &p.report;
    assert!(!r.flipped);
    assert_eq!(r.genus, 0);
    assert_eq!(r.components, 1);
    assert!(r.even_quads);
    assert_eq!(r.triangles, 0);
    assert_eq!(r.merged_nodes, 0);
    assert_eq!(r.unused_nodes_removed, 0);
    // Already merged and outward: the checks return it unchanged.
    assert_eq!(p.mesh, before);
    if let Some(v) = volume {
        assert_eq!(r.enclosed_volume, v);
    }
    p
}

#[test]
fn generated_cubes_pass_with_exact_volume() {
    for n in [1usize, 2, 3, 4, 8] {
        // i * 2 / n is exact for powers of two only.
        let exact = n.is_power_of_two().then_some(8.0);
        let p = assert_generated_ok(cube(n, 2.0), exact);
        assert!((p.report.enclosed_volume - 8.0).abs() < 1e-12);
        assert_eq!(p.report.quads, 6 * n * n);
        assert_eq!(p.report.nodes, 6 * n * n + 2);
        assert!((p.report.quad_beta_min.unwrap() - 3f64.sqrt() / 2.0).abs() < 1e-12);
    }
    assert_generated_ok(cube(4, 0.5), Some(0.125));
}

#[test]
fn penta_counts_match_table_2() {
    let p = assert_generated_ok(penta(), None);
    assert_eq!(p.report.quads, 120);
    // Two caps of 31 nodes and 3 inner rings of 20.
    assert_eq!(p.report.nodes, 31 * 2 + 20 * 3);
    // The swept hex mesh: 20 cap quads x 4 layers, 31 cap nodes x 5 levels.
    let cap_quads =
        p.mesh.faces.iter().filter(|f| f.nodes().iter().all(|&n| p.mesh.points[n as usize].z == 0.0)).count();
    let cap_nodes = p.mesh.points.iter().filter(|q| q.z == 0.0).count();
    let levels = {
        let mut z: Vec<f64> = p.mesh.points.iter().map(|q| q.z).collect();
        z.sort_by(f64::total_cmp);
        z.dedup();
        z.len()
    };
    assert_eq!((cap_quads, cap_nodes, levels), (20, 31, 5));
    assert_eq!(cap_quads * (levels - 1), 80);
    assert_eq!(cap_nodes * levels, 155);
    // Prism volume: pentagon area (5/2) sin(72 deg) times height 1.
    let want = 2.5 * (72f64).to_radians().sin();
    assert!((p.report.enclosed_volume - want).abs() < 1e-12);
}

#[test]
fn blocky_volume_is_its_voxel_count() {
    let p = assert_generated_ok(blocky(), Some(750.0));
    assert_eq!(p.report.enclosed_volume, 750.0);
}

// ---- negative tests ----

fn err(m: SurfaceMesh) -> SurfaceError {
    match prepare_surface(m, &opts()) {
        Ok(p) => panic!("accepted: {:?}", p.report),
        Err(e) => {
            eprintln!("refused: {e}");
            e
        }
    }
}

#[test]
fn hole_is_an_open_edge() {
    let mut m = cube(2, 1.0);
    m.faces.remove(5);
    let e = err(m);
    assert!(matches!(e, SurfaceError::OpenEdge { .. }), "{e}");
    assert!(e.to_string().starts_with("open surface: edge "), "{e}");
}

#[test]
fn two_cubes_sharing_an_edge_are_non_manifold() {
    let e = err(voxel_surface(&[[0, 0, 0], [1, 1, 0]]));
    match &e {
        SurfaceError::NonManifoldEdge { faces, .. } => assert_eq!(faces.len(), 4),
        _ => panic!("{e}"),
    }
    assert!(e.to_string().contains("used by 4 faces"), "{e}");
}

#[test]
fn two_cubes_sharing_a_node_are_non_manifold() {
    let e = err(voxel_surface(&[[0, 0, 0], [1, 1, 1]]));
    match &e {
        SurfaceError::NonManifoldNode { node, fans, .. } => {
            assert_eq!(*fans, 2);
            // The shared corner (1, 1, 1).
            let m = voxel_surface(&[[0, 0, 0], [1, 1, 1]]);
            assert_eq!(m.points[*node], DVec3::ONE);
        }
        _ => panic!("{e}"),
    }
}

#[test]
fn one_flipped_face_is_named() {
    let mut m = cube(3, 1.0);
    m.faces[7] = m.faces[7].reversed();
    let e = err(m);
    match e {
        SurfaceError::FlippedFace { face, .. } => assert_eq!(face, 7),
        _ => panic!("{e}"),
    }
}

#[test]
fn inward_surface_is_flipped_whole() {
    let mut m = cube(2, 1.0);
    for f in &mut m.faces {
        *f = f.reversed();
    }
    let p = prepare_surface(m, &opts()).unwrap();
    assert!(p.report.flipped);
    assert_eq!(p.report.flipped_components, vec![0]);
    assert_eq!(p.report.enclosed_volume, 1.0);
    assert_eq!(p.mesh, cube(2, 1.0));
}

#[test]
fn degenerate_quads() {
    let mut m = cube(1, 1.0);
    let Face::Quad(q) = m.faces[0] else { panic!() };
    m.faces[0] = Face::Quad([q[0], q[1], q[1], q[3]]);
    let e = err(m);
    assert!(matches!(e, SurfaceError::RepeatedNode { face: 0, node } if node == q[1] as usize), "{e}");

    // Move a node onto the line of its two neighbours in one face: three nodes collinear.
    let mut m = cube(2, 1.0);
    let Face::Quad(q) = m.faces[0] else { panic!() };
    let (a, c) = (m.points[q[1] as usize], m.points[q[3] as usize]);
    m.points[q[0] as usize] = (a + c) * 0.5;
    let e = err(m);
    assert!(matches!(e, SurfaceError::ZeroArea { .. }), "{e}");
    assert!(e.to_string().contains("zero area"), "{e}");
}

/// A quad with a reflex corner: the top face's centre node of a 2 x 2 cube pushed, in the face's
/// plane, inside the triangle of the other three nodes of the quad at corner (1, 1, 1). No hex or
/// pyramid could stand on that quad, so the check names it and the pushed node.
#[test]
fn a_concave_quad_is_degenerate() {
    let mut m = cube(2, 1.0);
    let centre = m.points.iter().position(|p| *p == DVec3::new(0.5, 0.5, 1.0)).unwrap();
    m.points[centre] = DVec3::new(0.9, 0.9, 1.0);
    let corner = m.points.iter().position(|p| *p == DVec3::ONE).unwrap() as u32;
    let e = err(m.clone());
    let SurfaceError::ConcaveQuad { face, node } = e else { panic!("{e}") };
    assert_eq!(node, centre, "{e}");
    assert!(m.faces[face].nodes().contains(&corner), "{e}");
    assert!(e.to_string().contains("not convex"), "{e}");
    // Pushed less far, to (0.7, 0.7): every quad stays convex and the surface passes.
    let mut m = cube(2, 1.0);
    m.points[centre] = DVec3::new(0.7, 0.7, 1.0);
    prepare_surface(m, &opts()).unwrap();
}

#[test]
fn nan_and_index_and_empty() {
    let mut m = cube(1, 1.0);
    m.points[3].y = f64::NAN;
    assert_eq!(err(m), SurfaceError::NonFiniteCoordinate { node: 3 });

    let mut m = cube(1, 1.0);
    m.faces[2] = Face::Quad([0, 1, 99, 2]);
    let e = err(m);
    assert_eq!(e, SurfaceError::IndexOutOfRange { face: 2, node: 99, count: 8 });
    assert_eq!(e.to_string(), "face 2 refers to node 99 but there are 8 nodes");

    assert_eq!(err(SurfaceMesh::default()), SurfaceError::NoFaces);
}

#[test]
fn node_pushed_through_the_cube_self_intersects() {
    let mut m = cube(2, 1.0);
    // The centre node of the face x = 0, pushed through to x = 1.5.
    let i = m.points.iter().position(|p| *p == DVec3::new(0.0, 0.5, 0.5)).unwrap();
    m.points[i].x = 1.5;
    let e = err(m);
    assert!(matches!(e, SurfaceError::SelfIntersection { .. }), "{e}");
}

#[test]
fn overlapping_cubes_self_intersect() {
    let mut m = cube(2, 1.0);
    let other = cube(2, 1.0);
    let off = m.points.len() as u32;
    m.points.extend(other.points.iter().map(|p| *p + DVec3::new(0.5, 0.25, 0.125)));
    m.faces.extend(other.faces.iter().map(|f| match *f {
        Face::Quad(q) => Face::Quad(q.map(|n| n + off)),
        Face::Tri(t) => Face::Tri(t.map(|n| n + off)),
    }));
    let e = err(m);
    assert!(matches!(e, SurfaceError::SelfIntersection { .. }), "{e}");
}

fn nested_cubes(inner_reversed: bool, outer_reversed: bool) -> SurfaceMesh {
    let mut m = cube(2, 4.0);
    if outer_reversed {
        for f in &mut m.faces {
            *f = f.reversed();
        }
    }
    let inner = cube(2, 2.0);
    let off = m.points.len() as u32;
    m.points.extend(inner.points.iter().map(|p| *p + DVec3::ONE));
    m.faces.extend(inner.faces.iter().map(|f| {
        let f = if inner_reversed { f.reversed() } else { *f };
        match f {
            Face::Quad(q) => Face::Quad(q.map(|n| n + off)),
            Face::Tri(t) => Face::Tri(t.map(|n| n + off)),
        }
    }));
    m
}

#[test]
fn nested_cubes_make_a_cavity() {
    // Inner cube as generated (positive volume): it must be flipped to be a cavity.
    let p = prepare_surface(nested_cubes(false, false), &opts()).unwrap();
    let r = &p.report;
    assert_eq!(r.components, 2);
    assert_eq!(r.flipped_components, vec![1]);
    assert_eq!(r.enclosed_volume, 64.0 - 8.0);
    assert_eq!(r.component_details[1].depth, 1);
    assert_eq!(r.component_details[1].volume, -8.0);
    assert_eq!(r.genus, 0);
    assert_eq!(r.euler_characteristic, 4);
    // Already a cavity: nothing flipped.
    let p = prepare_surface(nested_cubes(true, false), &opts()).unwrap();
    assert!(!p.report.flipped);
    assert_eq!(p.report.enclosed_volume, 56.0);
    // Both inside out: both flipped.
    let p = prepare_surface(nested_cubes(false, true), &opts()).unwrap();
    assert_eq!(p.report.flipped_components, vec![0, 1]);
    assert_eq!(p.report.enclosed_volume, 56.0);
}

#[test]
fn separate_cubes_are_two_outer_components() {
    let mut m = cube(1, 1.0);
    let off = m.points.len() as u32;
    m.points.extend(cube(1, 1.0).points.iter().map(|p| *p + DVec3::X * 3.0));
    let faces: Vec<Face> = m.faces.iter().map(|f| f.reversed()).collect();
    m.faces.extend(faces.iter().map(|f| match *f {
        Face::Quad(q) => Face::Quad(q.map(|n| n + off)),
        Face::Tri(t) => Face::Tri(t.map(|n| n + off)),
    }));
    let p = prepare_surface(m, &opts()).unwrap();
    assert_eq!(p.report.flipped_components, vec![1]);
    assert_eq!(p.report.enclosed_volume, 2.0);
    assert!(p.report.component_details.iter().all(|c| c.depth == 0));
}

#[test]
fn duplicates_merged_and_unused_dropped() {
    // Unmerge the cube: every face gets its own copy of its nodes; then add an unused node.
    let c = cube(2, 1.0);
    let mut m = SurfaceMesh::default();
    for f in &c.faces {
        let Face::Quad(q) = *f else { panic!() };
        let base = m.points.len() as u32;
        m.points.extend(q.iter().map(|&n| c.points[n as usize]));
        m.faces.push(Face::Quad([base, base + 1, base + 2, base + 3]));
    }
    m.points.push(DVec3::splat(9.0));
    // A -0.0 must merge with 0.0.
    if let Some(p) = m.points.iter_mut().find(|p| p.x == 0.0) {
        p.x = -0.0;
    }
    let p = prepare_surface(m, &opts()).unwrap();
    assert_eq!(p.report.nodes, 26);
    assert_eq!(p.report.merged_nodes, 24 * 4 - 26);
    assert_eq!(p.report.unused_nodes_removed, 1);
    assert_eq!(p.report.enclosed_volume, 1.0);
}

#[test]
fn tolerance_merge_closes_a_gap() {
    let mut m = cube(2, 1.0);
    let n = m.points.len();
    // Give face 0 its own copy of one node, 1e-9 away.
    let Face::Quad(q) = m.faces[0] else { panic!() };
    m.points.push(m.points[q[0] as usize] + DVec3::splat(1e-9));
    m.faces[0] = Face::Quad([n as u32, q[1], q[2], q[3]]);
    assert!(matches!(err(m.clone()), SurfaceError::OpenEdge { .. }));
    let p = prepare_surface(m, &CheckOptions { merge_tolerance: Some(1e-6) }).unwrap();
    assert_eq!(p.report.merged_nodes, 1);
    assert_eq!(p.report.nodes, n);
    assert_eq!(err_with(cube(1, 1.0), Some(-1.0)), SurfaceError::InvalidTolerance { tolerance: -1.0 });
}

fn err_with(m: SurfaceMesh, t: Option<f64>) -> SurfaceError {
    prepare_surface(m, &CheckOptions { merge_tolerance: t }).unwrap_err()
}

#[test]
fn coplanar_fold_between_neighbours_is_caught() {
    // Pull a node of face z = 1 of a 4x4 cube sideways past its neighbour at x = 0.75, staying
    // in the plane and inside the face: the quads around it fold onto their neighbours.
    // The quads folded over are not convex either, and the check of degenerate faces, which comes
    // first, names one of them; the self-intersection test on its own still finds the fold.
    let mut m = cube(4, 1.0);
    let i = m.points.iter().position(|p| *p == DVec3::new(0.5, 0.5, 1.0)).unwrap();
    m.points[i] = DVec3::new(0.875, 0.5, 1.0);
    assert!(hmorph_topo::surface::intersect::find_self_intersection(&m.points, &m.faces).is_some());
    let e = err(m.clone());
    let SurfaceError::ConcaveQuad { face, .. } = e else { panic!("{e}") };
    assert!(m.faces[face].nodes().contains(&(i as u32)), "{e}: not a quad at the moved node");
}

#[test]
fn torus_has_genus_one() {
    // A 3x3x1 ring of voxels around a hole.
    let cells: Vec<[i64; 3]> =
        (0..3).flat_map(|i| (0..3).map(move |j| [i, j, 0])).filter(|c| *c != [1, 1, 0]).collect();
    let p = prepare_surface(voxel_surface(&cells), &opts()).unwrap();
    assert_eq!(p.report.genus, 1);
    assert_eq!(p.report.euler_characteristic, 0);
    assert_eq!(p.report.enclosed_volume, 8.0);
}

#[test]
fn report_serialises() {
    let p = prepare_surface(cube(1, 1.0), &opts()).unwrap();
    let j = serde_json_string(&p.report);
    assert!(j.contains("\"enclosed_volume\":1.0"), "{j}");
    assert!(j.contains("\"even_quads\":true"), "{j}");
}

fn serde_json_string<T: serde::Serialize>(t: &T) -> String {
    serde_json::to_string(t).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]
    #[test]
    fn rigid_motions_keep_the_cube_valid(
        ax in -1.0f64..1.0, ay in -1.0f64..1.0, az in -1.0f64..1.0,
        angle in 0.0f64..6.3,
        tx in -100.0f64..100.0, ty in -100.0f64..100.0, tz in -100.0f64..100.0,
        n in 1usize..5,
    ) {
        let axis = DVec3::new(ax, ay, az);
        prop_assume!(axis.length() > 1e-3);
        let rot = glam::DQuat::from_axis_angle(axis.normalize(), angle);
        let mut m = cube(n, 2.0);
        for p in &mut m.points {
            *p = rot * *p + DVec3::new(tx, ty, tz);
        }
        let p = prepare_surface(m, &opts()).unwrap();
        prop_assert!(!p.report.flipped);
        prop_assert_eq!(p.report.genus, 0);
        prop_assert!((p.report.enclosed_volume - 8.0).abs() < 1e-9);
    }
}
