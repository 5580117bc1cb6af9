//! The bulk Delaunay builder behind `insert_points` and `delaunay_of_nodes`: valid meshes with
//! the empty-sphere property on random, grid and cospherical sets, and the same tets as the
//! incremental `Inserter` where the Delaunay tetrahedralization is unique.

use hmorph_tetops::*;
use hmorph_topo::geom::insphere;
use hmorph_topo::mesh::*;
use hmorph_topo::{validate, DVec3, Mesh, NodeTag};
use proptest::prelude::*;

/// Every tet's circumsphere holds no node strictly inside (brute force).
fn assert_delaunay(m: &Mesh) {
    let nodes: Vec<NodeId> = m.node_ids().collect();
    for t in m.tet_ids() {
        let p = m.tet_points(t);
        let v = m.tet(t).v;
        for &n in &nodes {
            if !v.contains(&n) {
                assert!(
                    insphere(p[0], p[1], p[2], p[3], m.pos(n)) <= 0.0,
                    "node {n} inside the circumsphere of tet {t}"
                );
            }
        }
    }
}

/// The tets as sorted node quadruples, sorted.
fn tet_set(m: &Mesh) -> Vec<[NodeId; 4]> {
    let mut out: Vec<[NodeId; 4]> = m
        .tet_ids()
        .map(|t| {
            let mut v = m.tet(t).v;
            v.sort_unstable();
            v
        })
        .collect();
    out.sort_unstable();
    out
}

/// The tets as sorted position quadruples (bit patterns), sorted: comparable across meshes
/// whose node ids differ.
fn tet_positions(m: &Mesh) -> Vec<[[u64; 3]; 4]> {
    let mut out: Vec<[[u64; 3]; 4]> = m
        .tet_ids()
        .map(|t| {
            let mut q = m.tet_points(t).map(|p| p.to_array().map(f64::to_bits));
            q.sort_unstable();
            q
        })
        .collect();
    out.sort_unstable();
    out
}

/// The bulk path: `insert_points` into the enclosing box.
fn bulk(points: &[DVec3]) -> (Mesh, Vec<Option<NodeId>>, Counters) {
    let (mut m, _) = enclosing_box(points, 0.5);
    let mut c = Counters::default();
    let nodes = insert_points(&mut m, points, &mut c);
    (m, nodes, c)
}

/// The incremental path: the `Inserter` on the mesh, in the same order.
fn incremental(points: &[DVec3]) -> (Mesh, Vec<Option<NodeId>>) {
    let (mut m, _) = enclosing_box(points, 0.5);
    let mut kernel = Inserter::default();
    let mut hint = 0;
    let mut nodes = vec![None; points.len()];
    for i in brio_order(points) {
        if let Ok((n, t)) = kernel.insert(&mut m, points[i], hint) {
            nodes[i] = Some(n);
            hint = t;
        }
    }
    (m, nodes)
}

fn point() -> impl Strategy<Value = DVec3> {
    (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// Integer points exactly on the sphere of radius 5 about the origin.
fn sphere_points() -> Vec<DVec3> {
    let mut sphere = Vec::new();
    for (x, y, z) in [(3.0, 4.0, 0.0), (5.0, 0.0, 0.0), (4.0, 0.0, 3.0), (0.0, 3.0, 4.0), (0.0, 0.0, 5.0)] {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let p = DVec3::new(sx * x, sy * y, sz * z);
                    if !sphere.contains(&p) {
                        sphere.push(p);
                    }
                }
            }
        }
    }
    sphere
}

/// `delaunay_of_nodes` over nodes at `points` (in a fresh mesh), checked valid and Delaunay;
/// returns the mesh and how many were inserted.
fn of_nodes(points: &[DVec3]) -> (Mesh, usize) {
    let mut m = Mesh::new();
    let ids: Vec<NodeId> = points.iter().map(|&p| m.add_node(p, NodeTag::Boundary)).collect();
    let (corners, inserted) = delaunay_of_nodes(&mut m, &ids, 0.5).unwrap();
    assert!(corners.iter().all(|&c| c as usize >= ids.len()));
    assert_eq!(validate(&m), vec![]);
    assert_delaunay(&m);
    (m, inserted)
}

fn distinct(points: &[DVec3]) -> usize {
    let mut bits: Vec<[u64; 3]> = points.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
    bits.sort_unstable();
    bits.dedup();
    bits.len()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn bulk_and_inserter_make_the_same_tets(points in prop::collection::vec(point(), 4..200)) {
        let (b, nodes_b, c) = bulk(&points);
        let (i, nodes_i) = incremental(&points);
        prop_assert_eq!(validate(&b), vec![]);
        assert_delaunay(&b);
        // Same nodes, numbered alike (insertion order), and the same (unique) Delaunay tets.
        prop_assert_eq!(&nodes_b, &nodes_i);
        prop_assert_eq!(c.insert as usize, nodes_b.iter().filter(|n| n.is_some()).count());
        prop_assert_eq!(b.tet_count(), i.tet_count());
        prop_assert_eq!(tet_set(&b), tet_set(&i));
    }

    #[test]
    fn delaunay_of_random_nodes(points in prop::collection::vec(point(), 1..120)) {
        let (_, inserted) = of_nodes(&points);
        prop_assert_eq!(inserted, distinct(&points));
    }

    #[test]
    fn delaunay_of_grid_nodes(cells in prop::collection::btree_set((0..5i32, 0..5i32, 0..5i32), 1..80)) {
        let points: Vec<DVec3> = cells.iter().map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64)).collect();
        let (_, inserted) = of_nodes(&points);
        prop_assert_eq!(inserted, points.len());
    }

    #[test]
    fn delaunay_of_cospherical_nodes(pick in prop::collection::btree_set(0usize..30, 1..30)) {
        let sphere = sphere_points();
        let points: Vec<DVec3> = pick.iter().filter_map(|&i| sphere.get(i).copied()).collect();
        let (_, inserted) = of_nodes(&points);
        prop_assert_eq!(inserted, points.len());
    }

    #[test]
    fn grid_and_cospherical_points_by_insert_points(
        cells in prop::collection::btree_set((0..4i32, 0..4i32, 0..4i32), 4..40),
        pick in prop::collection::btree_set(0usize..30, 4..30),
    ) {
        let grid: Vec<DVec3> = cells.iter().map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64)).collect();
        let sphere = sphere_points();
        let round: Vec<DVec3> = pick.iter().filter_map(|&i| sphere.get(i).copied()).collect();
        for points in [grid, round] {
            let (m, nodes, _) = bulk(&points);
            prop_assert_eq!(validate(&m), vec![]);
            assert_delaunay(&m);
            prop_assert!(nodes.iter().all(|n| n.is_some()));
        }
    }
}

#[test]
fn duplicates_and_outside_points_get_no_node() {
    let mut points: Vec<DVec3> = (0..300)
        .map(|i| {
            let f = i as f64;
            DVec3::new((f * 0.618034).fract(), (f * 0.414214).fract(), (f * 0.732051).fract())
        })
        .collect();
    points.push(points[17]);
    points.push(points[200]);
    points.push(DVec3::new(f64::NAN, 0.0, 0.0));
    let (m, nodes, c) = bulk(&points);
    assert_eq!(validate(&m), vec![]);
    assert_delaunay(&m);
    let made = nodes.iter().filter(|n| n.is_some()).count();
    assert_eq!(made, 300);
    assert_eq!(c.insert as usize, made);
    assert!(nodes[300..].iter().all(|n| n.is_none()));
    // New nodes come after the box's eight, one per inserted point.
    assert_eq!(m.node_count(), 8 + 300);
    for (i, n) in nodes.iter().enumerate() {
        if let Some(n) = n {
            assert_eq!(m.pos(*n), points[i]);
            assert_eq!(m.node(*n).tag, NodeTag::Interior);
        }
    }
}

#[test]
fn more_points_into_a_built_mesh_give_the_same_delaunay() {
    // 1200 points at once (bulk, from the box), against a first batch and then the rest: after
    // 1180 the mesh has more tets than the 20 left, so the Inserter does them; after 150 the
    // bulk builder takes over a mesh too big to check for the Delaunay property, so it
    // star-shapes every cavity. General position, so the tets must agree.
    let points: Vec<DVec3> = (0..1200)
        .map(|i| {
            let f = i as f64 + 0.5;
            DVec3::new((f * 0.754877666).fract(), (f * 0.569840291).fract(), (f * 0.362438737).fract())
        })
        .collect();
    let (all, _, _) = bulk(&points);
    for split in [1180, 150] {
        let (mut m, _) = enclosing_box(&points, 0.5);
        let mut c = Counters::default();
        insert_points(&mut m, &points[..split], &mut c);
        assert_eq!(m.tet_count() > 1200 - split, split == 1180);
        insert_points(&mut m, &points[split..], &mut c);
        assert_eq!(c.insert, 1200);
        assert_eq!(validate(&m), vec![]);
        assert_eq!(tet_positions(&m), tet_positions(&all));
    }
}

#[test]
fn delaunay_of_nodes_skips_repeats_unknown_and_used_nodes() {
    let mut m = Mesh::new();
    let ids: Vec<NodeId> = (0..50)
        .map(|i| {
            let f = i as f64;
            m.add_node(DVec3::new((f * 0.31).fract(), (f * 0.47).fract(), (f * 0.89).fract()), NodeTag::Boundary)
        })
        .collect();
    let mut list = ids.clone();
    list.push(ids[3]); // the same node twice
    list.push(9999); // no such node
    let (corners, inserted) = delaunay_of_nodes(&mut m, &list, 0.5).unwrap();
    assert_eq!(inserted, 50);
    assert!(corners.iter().all(|&c| c >= 50));
    assert!(ids.iter().all(|&n| !m.star(n).is_empty()));
    assert_eq!(validate(&m), vec![]);
    assert_delaunay(&m);
    assert!(matches!(delaunay_of_nodes(&mut m, &ids, 0.5), Err(Refusal::NotApplicable(_))));
}
