//! Acceptance on a structured hex block with a front of Kuhn tets beyond it: classification, and
//! perturbed corner and row nodes brought back to their grid positions.

mod common;

use common::*;
use hmorph_smooth::*;
use hmorph_topo::DVec3;

#[test]
fn the_test_grid_is_valid() {
    let m = hex_front_grid();
    assert_eq!(violations(&m), vec![]);
    assert_eq!(m.hex_count(), 12);
}

#[test]
fn classification_on_the_grid() {
    let m = hex_front_grid();
    let kind = |x, y, z| classify(&m, id(x, y, z)).unwrap();
    assert_eq!(kind(0, 1, 1), NodeKind::Fixed);
    assert_eq!(kind(3, 3, 3), NodeKind::TetLaplacian);
    assert_eq!(kind(1, 1, 1), NodeKind::HexLaplacian);
    // The convex corner of the block: one hex, every edge touches tets.
    assert_eq!(kind(2, 3, 2), NodeKind::Corner);
    assert_eq!(surroundings(&m, id(2, 3, 2)).unwrap().hexes.len(), 1);
    // On the convex edge x = 2, z = 2: two hexes, still no all-hex edge.
    assert_eq!(kind(2, 1, 2), NodeKind::Corner);
    assert_eq!(surroundings(&m, id(2, 1, 2)).unwrap().hexes.len(), 2);
    // On the flat top z = 2: the edge down to (1,1,1) has four hexes around it and no tet.
    let s = surroundings(&m, id(1, 1, 2)).unwrap();
    assert_eq!(s.kind, NodeKind::Row);
    assert_eq!(s.all_hex_edges.len(), 1);
    assert_eq!(s.all_hex_edges[0].other, id(1, 1, 1));
    assert_eq!(s.all_hex_edges[0].hexes.len(), 4);
    // On the flat side x = 2: the edge in to (1,1,1).
    let s = surroundings(&m, id(2, 1, 1)).unwrap();
    assert_eq!(s.kind, NodeKind::Row);
    assert_eq!(s.all_hex_edges.iter().map(|e| e.other).collect::<Vec<_>>(), vec![id(1, 1, 1)]);
    // Errors, not panics.
    assert_eq!(classify(&m, 10_000), Err(SmoothError::NoSuchNode(10_000)));
}

/// Perturbs `n`, then smooths it until it is within `1e-3` of its grid position; returns the
/// number of iterations and the final distance.
fn bring_back(n: u32, offset: DVec3, proto: Option<&ProtoHex>, max_iter: usize) -> (usize, f64) {
    bring_back_in(hex_front_grid(), n, offset, proto, max_iter)
}

/// [`bring_back`] in a given mesh.
fn bring_back_in(
    mut m: hmorph_topo::Mesh,
    n: u32,
    offset: DVec3,
    proto: Option<&ProtoHex>,
    max_iter: usize,
) -> (usize, f64) {
    let home = grid_pos(n);
    m.set_pos(n, home + offset);
    assert_eq!(violations(&m), vec![], "the perturbed mesh is valid");
    let mut dist = offset.length();
    for it in 1..=max_iter {
        let mv = smooth_node(&mut m, n, proto).unwrap();
        assert!(mv.worst_sj_after >= mv.worst_sj_before);
        assert_eq!(violations(&m), vec![]);
        dist = (m.pos(n) - home).length();
        if dist < 1e-3 {
            return (it, dist);
        }
    }
    (max_iter + 1, dist)
}

#[test]
fn perturbed_corner_nodes_return_to_the_grid() {
    for (n, offset) in [
        (id(2, 3, 2), DVec3::new(0.15, -0.1, 0.12)),
        (id(2, 3, 2), DVec3::new(-0.2, 0.2, -0.25)),
        (id(2, 1, 2), DVec3::new(0.2, 0.15, -0.1)),
        (id(2, 2, 2), DVec3::new(-0.1, 0.25, 0.2)),
    ] {
        assert_eq!(classify(&hex_front_grid(), n).unwrap(), NodeKind::Corner);
        let (iters, dist) = bring_back(n, offset, None, 10);
        println!("corner {n} offset {offset}: {iters} iterations, {dist:.2e}");
        assert!(iters <= 3, "corner {n}: {iters} iterations, distance {dist}");
    }
}

#[test]
fn perturbed_row_nodes_return_to_the_grid() {
    for (n, offset) in [
        (id(1, 1, 2), DVec3::new(0.2, -0.15, 0.1)),
        (id(1, 2, 2), DVec3::new(-0.1, 0.1, -0.2)),
        (id(2, 1, 1), DVec3::new(0.15, 0.2, -0.2)),
        (id(1, 3, 1), DVec3::new(0.1, 0.25, 0.15)),
    ] {
        assert_eq!(classify(&hex_front_grid(), n).unwrap(), NodeKind::Row);
        let (iters, dist) = bring_back(n, offset, None, 20);
        println!("row {n} offset {offset}: {iters} iterations, {dist:.2e}");
        assert!(iters <= 8, "row {n}: {iters} iterations, distance {dist}");
    }
}

#[test]
fn a_row_node_on_a_concave_front_edge_averages_its_two_all_hex_edges() {
    let m = hex_front_grid_with(is_hex_l);
    assert_eq!(violations(&m), vec![]);
    let n = id(2, 1, 2);
    let s = surroundings(&m, n).unwrap();
    assert_eq!(s.kind, NodeKind::Row);
    assert_eq!(s.hexes.len(), 6);
    let others: Vec<u32> = s.all_hex_edges.iter().map(|e| e.other).collect();
    assert_eq!(others, vec![id(2, 1, 1), id(1, 1, 2)]);
    for offset in [DVec3::new(0.2, -0.15, 0.1), DVec3::new(-0.2, 0.2, -0.15)] {
        let (iters, dist) = bring_back_in(m.clone(), n, offset, None, 20);
        println!("concave row {n} offset {offset}: {iters} iterations, {dist:.2e}");
        assert!(iters <= 8, "{iters} iterations, distance {dist}");
    }
}

#[test]
fn a_corner_node_of_the_current_proto_hex_returns_with_new_edges_ignored() {
    // The hex [1,2]x[2,3]x[1,2] was just made from the base front x = 1 (state 1: its bottom
    // z = 1 existed). New: the projected x-edges off the bottom and the top-face (x = 2) edges
    // off the bottom.
    let new_edges = vec![
        [id(1, 2, 2), id(2, 2, 2)],
        [id(1, 3, 2), id(2, 3, 2)],
        [id(2, 3, 1), id(2, 3, 2)],
        [id(2, 3, 2), id(2, 2, 2)],
        [id(2, 2, 2), id(2, 2, 1)],
    ];
    let proto = ProtoHex { new_edges, base_state: 1 };
    let (iters, dist) = bring_back(id(2, 3, 2), DVec3::new(0.15, -0.1, 0.12), Some(&proto), 10);
    assert!(iters <= 3, "{iters} iterations, distance {dist}");
}

#[test]
fn new_edges_drop_out_of_eq_7() {
    // Displace the top node (2,2,2) of the corner hex: with every edge counted its error leaks
    // into the corner (2,3,2)'s target; with the edges at (2,2,2) flagged new (c_k = 0) the
    // directions that used them average only old edges, and the target is the grid position.
    let mut m = hex_front_grid();
    let n = id(2, 3, 2);
    m.set_pos(id(2, 2, 2), DVec3::new(2.2, 2.0, 2.1));
    let s = surroundings(&m, n).unwrap();
    let plain = target(&m, &s, None).unwrap();
    assert!((plain - grid_pos(n)).length() > 0.05, "{plain}");
    let proto = ProtoHex {
        new_edges: vec![[id(2, 2, 2), id(1, 2, 2)], [id(2, 2, 2), id(2, 2, 1)], [id(2, 2, 2), id(2, 3, 2)]],
        base_state: 1,
    };
    let flagged = target(&m, &s, Some(&proto)).unwrap();
    // Direction y (from (2,2,2)) keeps only old edges but starts at the displaced node: V_J is
    // (2.2, 3, 2.1). The x and z directions lose one edge each and are exact: P_i is
    // ((2,3,2) + (2.2,3,2.1) + (2,3,2)) / 3.
    let expect = (2.0 * grid_pos(n) + DVec3::new(2.2, 3.0, 2.1)) / 3.0;
    assert!((flagged - expect).length() < 1e-12, "{flagged} vs {expect}");
    // State 0: every c_k = 1 whatever the flags say.
    let state0 = ProtoHex { base_state: 0, ..proto };
    assert_eq!(target(&m, &s, Some(&state0)), Some(plain));
}

#[test]
fn fixed_nodes_never_move_and_bad_input_is_an_error() {
    let mut m = hex_front_grid();
    let n = id(0, 1, 1);
    let before = m.pos(n);
    let mv = smooth_node(&mut m, n, None).unwrap();
    assert_eq!(mv.outcome, Outcome::Refused(Refused::FixedNode));
    assert_eq!(m.pos(n), before);
    assert_eq!(smooth_node(&mut m, 9999, None), Err(SmoothError::NoSuchNode(9999)));
    let lonely = m.add_node(DVec3::splat(9.0), hmorph_topo::NodeTag::Interior);
    assert_eq!(smooth_node(&mut m, lonely, None), Err(SmoothError::EmptyStar(lonely)));
    // Stale surroundings are refused instead of read.
    let mut s = surroundings(&m, id(1, 1, 2)).unwrap();
    s.hexes.push(77);
    assert_eq!(smooth_with(&mut m, &s, None), Err(SmoothError::StaleSurroundings(id(1, 1, 2))));
    s.hexes.pop();
    s.tets.push(u32::MAX);
    assert_eq!(smooth_with(&mut m, &s, None), Err(SmoothError::StaleSurroundings(id(1, 1, 2))));
    assert_eq!(target(&m, &s, None), None);
    s.node = 123_456;
    assert_eq!(target(&m, &s, None), None);
    assert_eq!(smooth_with(&mut m, &s, None), Err(SmoothError::NoSuchNode(123_456)));
    // Equation data for a hex or an edge that is not there is none, not a panic.
    assert_eq!(edge_fan(&m, id(1, 1, 2), 99_999, &[3]), None);
    assert_eq!(edge_fan(&m, id(1, 1, 2), id(1, 1, 1), &[u32::MAX]), None);
    // A pyramid in the star is refused.
    let mut p = hmorph_topo::Mesh::new();
    let v: Vec<u32> = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.5, 0.5, 0.7)]
        .iter()
        .map(|&(x, y, z)| p.add_node(DVec3::new(x, y, z), hmorph_topo::NodeTag::Interior))
        .collect();
    p.add_pyramid([v[0], v[1], v[2], v[3], v[4]]).unwrap();
    assert_eq!(smooth_node(&mut p, v[4], None), Err(SmoothError::PyramidInStar(v[4])));
}

#[test]
fn a_move_that_would_invert_a_tet_backs_off() {
    // The tet node (2,3,3) above the corner (2,3,2) pulled down next to it, and the corner pushed
    // off its grid point: the straight way back to the grid point (the corner target) leaves the
    // region where every tet at the node stays positive, so node relocation stops short of it.
    let mut m = hex_front_grid();
    let n = id(2, 3, 2);
    m.set_pos(id(2, 3, 3), DVec3::new(2.066264202105314, 3.2047955841675835, 2.1510328229970885));
    m.set_pos(n, DVec3::new(1.6602383696408642, 3.099849637341265, 1.6475137353717975));
    assert_eq!(violations(&m), vec![]);
    let from = m.pos(n);
    let mv = smooth_node(&mut m, n, None).unwrap();
    assert_eq!(mv.outcome, Outcome::BackedOffInversion);
    let goal = mv.target.unwrap();
    assert!((goal - grid_pos(n)).length() < 1e-12, "the corner target is the grid point");
    assert!(mv.fraction > 0.0 && mv.fraction < 1.0, "{}", mv.fraction);
    assert!((mv.to - (from + (goal - from) * mv.fraction)).length() < 1e-12);
    assert!(!hmorph_tetops::star_positive_at(&m, n, goal, &[]), "the full move inverts");
    assert!(star_positive(&m, n));
    assert_eq!(violations(&m), vec![]);
    assert!(mv.worst_sj_after >= mv.worst_sj_before);
}

#[test]
fn a_pinned_node_moves_only_within_the_planes_of_its_planar_hex_faces() {
    // The corner node (2,1,2) on the block's convex edge, moved along y: its hex faces on x = 2
    // and z = 2 stay planar (those it is held to), the ones on y = 1 warp.
    let n = id(2, 1, 2);
    let mut m = hex_front_grid();
    m.set_pos(n, grid_pos(n) + DVec3::new(0.0, 0.2, 0.0));
    m.pin_node(n);
    assert_eq!(violations(&m), vec![]);
    let held = hmorph_topo::mesh::HeldPlanes::at(&m, n, &[]);
    assert_eq!(held.rank(), 2, "held to x = 2 and z = 2");
    let mut moved = 0;
    for _ in 0..20 {
        let mv = smooth_node(&mut m, n, None).unwrap();
        assert_eq!(mv.kind, NodeKind::Corner, "a pinned node takes the kind its elements give it");
        if mv.to == mv.from {
            break;
        }
        moved += 1;
        let p = m.pos(n);
        assert!((p.x - 2.0).abs() < 1e-12 && (p.z - 2.0).abs() < 1e-12, "off its planes: {p}");
        assert!(held.hold(&m));
        assert_eq!(m.node(n).tag, hmorph_topo::NodeTag::Pinned, "pinned again after the move");
        assert_eq!(violations(&m), vec![]);
    }
    assert!(moved > 0);
    assert!((m.pos(n).y - 1.0).abs() < 0.05, "back towards its grid position: {}", m.pos(n));
    // Held to three planes (back on the grid, y = 1 planar again too), it does not move.
    let mut m = hex_front_grid();
    m.pin_node(n);
    let mv = smooth_node(&mut m, n, None).unwrap();
    assert_eq!(mv.to, mv.from);
    assert_eq!(mv.outcome, Outcome::Refused(Refused::FixedNode));
}
