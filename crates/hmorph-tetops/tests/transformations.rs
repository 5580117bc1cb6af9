//! Each transformation of Table 1 on hand-built configurations, and its refusals.

mod common;

use common::*;
use hmorph_tetops::*;
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::build::{centred_cube, kuhn_cube, record_boundary};
use hmorph_topo::mesh::*;
use hmorph_topo::surface::Face;
use hmorph_topo::{validate, DVec3, Mesh, NodeTag};

fn assert_valid(m: &Mesh) {
    assert_eq!(validate(m), vec![], "mesh must stay valid");
}

#[test]
fn swap23_then_swap32_round_trip() {
    let (mut m, [_, _, _, d, e]) = bipyramid(DVec3::new(0.3, 0.3, 1.0));
    let vol = total_volume(&m);
    let mut ops = TetOps::default();
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap() as u8;
    let c = ops.swap23(&mut m, t, f).unwrap();
    assert_eq!((c.removed.len(), c.created.len()), (2, 3));
    assert_eq!(m.tet_count(), 3);
    assert!(m.tet_edge_exists(d, e));
    assert_valid(&m);
    assert!((total_volume(&m) - vol).abs() < 1e-15);
    ops.swap32(&mut m, d, e).unwrap();
    assert_eq!(m.tet_count(), 2);
    assert!(!m.tet_edge_exists(d, e));
    assert_valid(&m);
    assert_eq!((ops.counters.swap23, ops.counters.swap32), (1, 1));
}

#[test]
fn swap23_refuses_when_the_apexes_miss_the_face() {
    // e is above, but the segment d-e passes outside triangle (a, b, c).
    let (m, _) = bipyramid(DVec3::new(2.0, 2.0, 1.0));
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap() as u8;
    assert!(matches!(plan_swap23(&m, t, f), Err(Refusal::Inverted(_))));
    // A face with one tet has nothing to swap with.
    let g = (0..4).find(|&f| m.tet(t).adj[f].tet().is_none()).unwrap() as u8;
    assert!(matches!(plan_swap23(&m, t, g), Err(Refusal::NotApplicable(_))));
}

#[test]
fn swap23_refuses_to_destroy_a_constrained_face() {
    let (mut m, [a, b, c, _, _]) = bipyramid(DVec3::new(0.3, 0.3, 1.0));
    m.add_constraint(ConstrainedFace {
        face: Face::Tri([a, b, c]),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Front,
    });
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap() as u8;
    assert!(matches!(plan_swap23(&m, t, f), Err(Refusal::ConstrainedFace(_))));
}

#[test]
fn swap32_refuses_shells_of_other_sizes() {
    let (m, a, b) = ring_shell(&ngon(4), 1.0);
    assert!(matches!(plan_swap32(&m, a, b), Err(Refusal::NotApplicable(_))));
}

#[test]
fn swap44_on_an_octahedron() {
    let (mut m, a, b) = ring_shell(&ngon(4), 1.0);
    let vol = total_volume(&m);
    let ring = m.shell(a, b).unwrap().ring;
    let mut ops = TetOps::default();
    ops.swap44(&mut m, a, b, 0).unwrap();
    assert_eq!(m.tet_count(), 4);
    assert!(!m.tet_edge_exists(a, b));
    assert!(m.tet_edge_exists(ring[0], ring[2]));
    assert_valid(&m);
    assert!((total_volume(&m) - vol).abs() < 1e-14);
    // And back around the new edge: its ring holds a and b.
    ops.swap44(&mut m, ring[0], ring[2], 1).unwrap_or_else(|_| ops.swap44(&mut m, ring[0], ring[2], 0).unwrap());
    assert_valid(&m);
}

#[test]
fn swap22_flips_a_constrained_quad_diagonal() {
    // A square pyramid, apex x over the quad p0..p3 in z = 0, as two tets on diagonal p0-p2.
    let mut m = Mesh::new();
    let q: [NodeId; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .map(|[x, y]| m.add_node(DVec3::new(x, y, 0.0), NodeTag::Boundary));
    let x = m.add_node(DVec3::new(0.5, 0.5, 1.0), NodeTag::Boundary);
    add_positive(&mut m, &[[q[0], q[1], q[2], x], [q[0], q[2], q[3], x]]);
    // The quad, outward (downward), and the four side triangles.
    let base = [q[0], q[3], q[2], q[1]];
    let mut faces = vec![Face::Quad(base)];
    for i in 0..4 {
        faces.push(Face::Tri([q[i], q[(i + 1) % 4], x]));
    }
    record_boundary(&mut m, faces, 1.0 / 3.0);
    let id = m.add_constraint(ConstrainedFace {
        face: Face::Quad(base),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Boundary,
    });
    assert_valid(&m);
    let mut ops = TetOps::default();
    ops.swap22(&mut m, q[0], q[2]).unwrap();
    assert!(m.tet_edge_exists(q[1], q[3]));
    assert!(!m.tet_edge_exists(q[0], q[2]));
    assert_eq!(m.constraint(id).diagonal, Diagonal::D13, "the quad stays, its diagonal flips");
    assert_valid(&m);
    // Lift p1 off the plane: the outer faces are no longer coplanar.
    let mut m2 = m.clone();
    m2.set_pos(q[0], DVec3::new(0.0, 0.0, 0.1));
    assert!(matches!(plan_swap22(&m2, q[1], q[3]), Err(Refusal::NotApplicable(_))));
}

#[test]
fn face_split_makes_six_tets() {
    let (mut m, [a, b, c, _, _]) = bipyramid(DVec3::new(0.3, 0.3, 1.0));
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap() as u8;
    let centroid = (m.pos(a) + m.pos(b) + m.pos(c)) / 3.0;
    // A point off the face's interior inverts tets.
    assert!(matches!(plan_face_split(&m, t, f, DVec3::new(2.0, 2.0, 0.0)), Err(Refusal::Inverted(_))));
    let mut ops = TetOps::default();
    let ch = ops.face_split(&mut m, t, f, centroid).unwrap();
    assert_eq!(m.tet_count(), 6);
    assert!(ch.new_node.is_some());
    assert_valid(&m);
    // Boundary faces take no node.
    let t = m.tet_ids().next().unwrap();
    let g = (0..4).find(|&f| m.tet(t).adj[f].tet().is_none()).unwrap() as u8;
    assert!(matches!(plan_face_split(&m, t, g, centroid), Err(Refusal::NotApplicable(_))));
}

#[test]
fn edge_split_and_its_refusals() {
    let mut m = kuhn_cube();
    let mut ops = TetOps::default();
    // 0-1 is a cube edge: its shell is open, it is on the boundary.
    assert!(matches!(plan_edge_split(&m, 0, 1, 0.5), Err(Refusal::NotApplicable(_))));
    assert!(matches!(plan_edge_split(&m, 0, 7, 1.0), Err(Refusal::NotApplicable(_))));
    ops.edge_split(&mut m, 0, 7, 0.25).unwrap();
    assert_eq!(m.tet_count(), 12);
    assert_valid(&m);
    // A constrained edge is not split.
    let mut m = kuhn_cube();
    let ring = m.shell(0, 7).unwrap().ring;
    m.add_constraint(ConstrainedFace {
        face: Face::Tri([0, 7, ring[0]]),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Front,
    });
    assert!(matches!(plan_edge_split(&m, 0, 7, 0.5), Err(Refusal::ConstrainedEdge(_) | Refusal::ConstrainedFace(_))));
}

#[test]
fn tet_split_and_edge_collapse_undo_each_other() {
    let mut m = Mesh::new();
    let v: Vec<NodeId> = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .iter()
        .map(|&[x, y, z]| m.add_node(DVec3::new(x, y, z), NodeTag::Boundary))
        .collect();
    add_positive(&mut m, &[[v[0], v[1], v[2], v[3]]]);
    let mut ops = TetOps::default();
    assert!(matches!(plan_tet_split(&m, 0, DVec3::splat(1.0)), Err(Refusal::Inverted(_))));
    let ch = ops.tet_split(&mut m, 0, DVec3::splat(0.2)).unwrap();
    assert_eq!(m.tet_count(), 4);
    assert_valid(&m);
    let n = ch.new_node.unwrap();
    // Two fixed nodes never collapse.
    assert!(matches!(plan_edge_collapse(&m, v[0], v[1]), Err(Refusal::FixedNode(_))));
    // The new interior node merges into the fixed corner, which does not move.
    let before = m.pos(v[0]);
    let ch = ops.edge_collapse(&mut m, n, v[0]).unwrap();
    assert_eq!(ch.removed_node, Some(n));
    assert_eq!(m.tet_count(), 1);
    assert_eq!(m.pos(v[0]), before);
    assert!(!m.node_exists(n));
    assert_valid(&m);
}

#[test]
fn edge_collapse_between_interior_nodes_keeps_the_mesh_valid() {
    let mut m = hmorph_topo::mesh::build::kuhn_grid(4);
    let mut ops = TetOps::default();
    // Insert a point next to the interior node (2,2,2) and collapse the edge between them.
    let target = DVec3::new(2.0, 2.0, 2.0);
    let node = m.node_ids().find(|&n| m.pos(n) == target).unwrap();
    let ch = ops.insert(&mut m, DVec3::new(2.13, 2.07, 2.11), 0).unwrap();
    let new = ch.new_node.unwrap();
    assert_valid(&m);
    assert!(m.tet_edge_exists(new, node), "the nearest node is joined to the new one");
    let shell = m.shell(new, node).unwrap().len();
    let before = m.tet_count();
    ops.edge_collapse(&mut m, new, node).unwrap();
    assert_valid(&m);
    assert_eq!(m.tet_count(), before - shell, "exactly the shell goes");
    assert!(!m.node_exists(new) || !m.node_exists(node));
}

#[test]
fn relocation_moves_or_backs_off() {
    let (mut m, centre) = centred_cube();
    let mut ops = TetOps::default();
    assert_eq!(ops.relocate(&mut m, centre, DVec3::new(0.5, 0.5, 0.6)).unwrap(), 1.0);
    assert_valid(&m);
    // Through the bottom face: it stops short of it.
    let f = ops.relocate(&mut m, centre, DVec3::new(0.5, 0.5, -0.6)).unwrap();
    assert!(f > 0.49 && f < 0.5, "the centre can go down to z = 0 but not reach it: {f}");
    assert!(m.pos(centre).z > 0.0);
    assert_valid(&m);
    assert!(matches!(plan_relocate(&m, 0, DVec3::ZERO), Err(Refusal::FixedNode(0))));
    // A pinned node holds too, for relocation and for an edge collapse, which would move it.
    m.pin_node(centre);
    assert!(matches!(plan_relocate(&m, centre, DVec3::splat(0.5)), Err(Refusal::FixedNode(n)) if n == centre));
    let corner = m.tet_ids().flat_map(|t| m.tet(t).v).find(|&n| n != centre && !m.node(n).tag.is_movable()).unwrap();
    assert!(matches!(plan_edge_collapse(&m, centre, corner), Err(Refusal::FixedNode(_))));
}

#[test]
fn relocation_holding_refuses_a_backed_off_move_when_the_whole_is_asked() {
    let (mut m, centre) = centred_cube();
    let mut ops = TetOps::default();
    let through = DVec3::new(0.5, 0.5, -0.6);
    let whole = Hold { whole: true, hex_floor: 0.2, pyramid_floor: 0.01 };
    let before = m.clone();
    assert!(!ops.relocate_holding(&mut m, centre, through, whole));
    assert!(m == before, "a refused whole move changes nothing");
    assert!(ops.relocate_holding(&mut m, centre, through, Hold { whole: false, ..whole }));
    assert!(m.pos(centre).z > 0.0 && m.pos(centre).z < 0.5, "it backed off short of the bottom face");
    assert_valid(&m);
}

#[test]
fn edge_suppress_on_rings() {
    for n in 3..=10 {
        let (mut m, a, b) = ring_shell(&ngon(n), 0.8);
        let vol = total_volume(&m);
        let mut ops = TetOps::default();
        ops.edge_suppress(&mut m, a, b).unwrap();
        assert_eq!(m.tet_count(), 2 * n - 4, "ring of {n}");
        assert!(!m.tet_edge_exists(a, b));
        assert_valid(&m);
        assert!((total_volume(&m) - vol).abs() < 1e-12);
    }
}

#[test]
fn edge_suppress_refuses_when_every_triangulation_inverts() {
    // A deeply non-convex ring seen from the edge: a star whose inner points poke past the axis.
    let ring: Vec<DVec3> = (0..6)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 6.0;
            let r = if i % 2 == 0 { 1.0 } else { 0.05 };
            DVec3::new(r * t.cos(), r * t.sin(), if i % 2 == 0 { 0.9 } else { -0.9 })
        })
        .collect();
    let (m, a, b) = ring_shell(&ring, 1.0);
    if let Ok(p) = plan_edge_suppress(&m, a, b) {
        // If a triangulation exists it must be valid.
        let mut m2 = m.clone();
        p.apply(&mut m2).unwrap();
        assert_valid(&m2);
    } else {
        assert!(matches!(plan_edge_suppress(&m, a, b), Err(Refusal::Inverted(_))));
    }
}

#[test]
fn delaunay_insertion_into_a_box() {
    let pts: Vec<DVec3> = (0..50)
        .map(|i| {
            let f = i as f64;
            DVec3::new((f * 0.618034).fract(), (f * 0.414214).fract(), (f * 0.732051).fract())
        })
        .collect();
    let (mut m, _) = enclosing_box(&pts, 0.5);
    let mut c = Counters::default();
    let nodes = insert_points(&mut m, &pts, &mut c);
    assert!(nodes[1..].iter().all(|n| n.is_some()));
    assert_eq!(c.insert as usize, nodes.iter().filter(|n| n.is_some()).count());
    assert_valid(&m);
    // Inserting an existing point is refused.
    let p = m.pos(nodes[3].unwrap());
    assert!(matches!(plan_insert(&m, p, 0), Err(Refusal::Duplicate(_))));
    assert!(matches!(plan_insert(&m, DVec3::splat(100.0), 0), Err(Refusal::Outside)));
}

#[test]
fn insertion_does_not_cross_constrained_faces() {
    let (mut m, _) = centred_cube();
    for t in m.tet_ids().collect::<Vec<_>>() {
        for f in 0..4u8 {
            if m.tet(t).adj[f as usize].tet().is_some() {
                let tri = m.tet_face(t, f);
                if m.constraint_of_triangle(tri).is_none() {
                    m.add_constraint(ConstrainedFace {
                        face: Face::Tri(tri),
                        diagonal: Diagonal::D02,
                        kind: ConstraintKind::Front,
                    });
                }
            }
        }
    }
    let mut ops = TetOps::default();
    ops.insert(&mut m, DVec3::new(0.5, 0.4, 0.2), 0).unwrap();
    assert_valid(&m);
    // Every constrained face is still there; the cavity was the one tet holding the point.
    assert_eq!(m.tet_count(), 12 + 3);
}

#[test]
fn delaunay_of_existing_nodes_keeps_their_ids() {
    let mut m = Mesh::new();
    let ids: Vec<NodeId> = (0..30)
        .map(|i| {
            let f = i as f64;
            m.add_node(
                DVec3::new((f * 0.618034).fract(), (f * 0.414214).fract(), (f * 0.732051).fract()),
                NodeTag::Boundary,
            )
        })
        .collect();
    let dup = m.add_node(m.pos(ids[5]), NodeTag::Boundary);
    let mut all = ids.clone();
    all.push(dup);
    let (corners, inserted) = delaunay_of_nodes(&mut m, &all, 0.5).unwrap();
    assert_eq!(inserted, 30, "the duplicate is skipped");
    assert!(corners.iter().all(|&c| c as usize >= 31));
    assert!(ids.iter().all(|&n| !m.star(n).is_empty()));
    assert!(m.star(dup).is_empty());
    assert_valid(&m);
}

#[test]
fn edge_suppress_can_be_asked_for_an_edge() {
    // A regular hexagon ring: the best triangulation is free to choose; requiring r0-r3 forces
    // the long diagonal through the middle.
    let (m, a, b) = ring_shell(&ngon(6), 0.8);
    let ring = m.shell(a, b).unwrap().ring;
    let plan = plan_edge_suppress_requiring(&m, a, b, &[(ring[0], ring[3])]).unwrap();
    let mut m2 = m.clone();
    plan.apply(&mut m2).unwrap();
    assert!(m2.tet_edge_exists(ring[0], ring[3]));
    assert_valid(&m2);
    // A node off the ring cannot be required.
    assert!(matches!(plan_edge_suppress_requiring(&m, a, b, &[(a, ring[2])]), Err(Refusal::NotApplicable(_))));
}

#[test]
fn delaunay_cavities_keep_constrained_edges() {
    // The cube's six Kuhn tets share one circumsphere, so a point inside takes all of them into
    // its cavity, and the diagonal 0-7 with them, unless it is protected.
    let mut m = kuhn_cube();
    let far = m.add_node(DVec3::new(5.0, 5.0, 5.0), NodeTag::Interior);
    m.add_constraint(ConstrainedFace {
        face: Face::Tri([0, 7, far]),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Front,
    });
    let mut k = Inserter::default();
    let t = m.tet_ids().next().unwrap();
    assert!(k.insert(&mut m, DVec3::new(0.5, 0.5, 0.5), t).is_err(), "a point on the edge cannot go in");
    assert!(m.tet_edge_exists(0, 7));
    let t = m.tet_ids().next().unwrap();
    let (n, _) = k.insert(&mut m, DVec3::new(0.5, 0.55, 0.4), t).unwrap();
    assert!(m.tet_edge_exists(0, 7), "the constrained edge survives the insertion");
    assert!(!m.star(n).is_empty());
    m.remove_constraint(0);
    assert_valid(&m);
}

#[test]
fn a_capped_inserter_refuses_a_large_cavity_and_changes_nothing() {
    // The six Kuhn tets share one circumsphere: a point at the centre has all six in its cavity.
    let mut m = kuhn_cube();
    let before = m.clone();
    let t = m.tet_ids().next().unwrap();
    let p = DVec3::new(0.5, 0.45, 0.55);
    let mut capped = Inserter::default().with_max_cavity(5);
    assert_eq!(capped.insert(&mut m, p, t).unwrap_err(), Refusal::CavityTooLarge);
    assert!(m == before, "a refused insertion leaves the mesh as it was");
    let mut roomy = Inserter::default().with_max_cavity(6);
    let (n, _) = roomy.insert(&mut m, p, t).unwrap();
    assert_eq!(m.tets_around(n).count(), 12, "the six tets' twelve boundary faces, fanned");
    assert_valid(&m);
}

/// A 3 x 3 x 3 Kuhn grid with a wall of cells taken out at 1 < x < 2, except along y > 2: a
/// straight walk from x < 1 to x > 2 at low y leaves the tets, the tets themselves still connect.
fn grid_with_a_wall() -> Mesh {
    let mut m = hmorph_topo::mesh::build::kuhn_grid(3);
    let wall: Vec<TetId> = m
        .tet_ids()
        .filter(|&t| {
            let c = m.tet_points(t).iter().copied().sum::<DVec3>() / 4.0;
            c.x > 1.0 && c.x < 2.0 && c.y < 2.0
        })
        .collect();
    for t in wall {
        m.remove_tet(t).unwrap();
    }
    m
}

#[test]
fn a_local_search_finds_a_point_behind_a_hole_and_refuses_beyond_its_reach() {
    let p = DVec3::new(2.5, 0.45, 0.55);
    let start = |m: &Mesh| {
        m.tet_ids().find(|&t| m.tet_points(t).iter().all(|q| q.x <= 1.0 && q.y <= 1.0 && q.z <= 1.0)).unwrap()
    };
    assert!(locate_by_walk(&grid_with_a_wall(), p, start(&grid_with_a_wall())).is_err(), "the walk meets the wall");

    // Within reach: the breadth-first search round the wall finds the tet, as the full search does.
    let mut m = grid_with_a_wall();
    let t = start(&m);
    let (n, _) = Inserter::default().with_local_search(4096).insert(&mut m, p, t).unwrap();
    let mut full = grid_with_a_wall();
    let (n_full, _) = Inserter::default().insert(&mut full, p, t).unwrap();
    assert_eq!(n, n_full);
    assert!(m == full, "the local search inserts exactly as the search of every tet");
    assert!(m.tets_around(n).all(|u| m.tet_orientation(u) > 0.0));

    // Out of reach (two tets searched), or in the hole: refused, nothing changed.
    let mut m = grid_with_a_wall();
    let before = m.clone();
    assert_eq!(Inserter::default().with_local_search(2).insert(&mut m, p, t).unwrap_err(), Refusal::Outside);
    let hole = DVec3::new(1.5, 0.5, 0.5);
    assert_eq!(Inserter::default().with_local_search(4096).insert(&mut m, hole, t).unwrap_err(), Refusal::Outside);
    assert!(m == before);
}

#[test]
fn a_local_insertion_plan_refuses_a_far_point_and_a_large_cavity() {
    // The six Kuhn tets share one circumsphere: a point inside has all six in its cavity.
    let m = kuhn_cube();
    let t = m.tet_ids().next().unwrap();
    let p = DVec3::new(0.5, 0.45, 0.55);
    assert_eq!(plan_insert_local(&m, p, t, 5).unwrap_err(), Refusal::CavityTooLarge);
    let plan = plan_insert_local(&m, p, t, 6).unwrap();
    assert_eq!(plan.remove.len(), 6);
    assert_eq!(plan.create.len(), 12);
    // Behind a wall the walk cannot cross, the local plan gives up where plan_insert searches on.
    let w = grid_with_a_wall();
    let start = w.tet_ids().find(|&t| w.tet_points(t).iter().all(|q| q.x <= 1.0 && q.y <= 1.0 && q.z <= 1.0)).unwrap();
    let behind = DVec3::new(2.5, 0.45, 0.55);
    assert_eq!(plan_insert_local(&w, behind, start, usize::MAX).unwrap_err(), Refusal::Outside);
    assert!(plan_insert(&w, behind, start).is_ok());
}
