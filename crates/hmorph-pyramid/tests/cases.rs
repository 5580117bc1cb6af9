//! The three ways a quad becomes a pyramid, each on a configuration built by hand: a square base
//! at `z = 0` (nodes 0-3, counter-clockwise from above, so the tets are above it), its diagonal
//! 0-2, and one or two nodes over it.

use hmorph_pyramid::{form_pyramid, site, Way};
use hmorph_tetops::{plan_edge_suppress, plan_swap23, TetOps};
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::build::record_boundary;
use hmorph_topo::mesh::{ConstrainedFace, ConstraintId, ConstraintKind, TET_EDGES};
use hmorph_topo::quality::{pyramid_scaled_jacobian, tet_scaled_jacobian, tet_volume};
use hmorph_topo::surface::Face;
use hmorph_topo::{validate, DVec3, Mesh, NodeTag};

/// The base's nodes 0-3 and then `extra`, all fixed; `tets` added; the boundary recorded as the
/// tets' open faces, with the base's two triangles recorded as the one quad they are; the quad
/// constrained.
fn config(extra: &[DVec3], tets: &[[u32; 4]]) -> (Mesh, ConstraintId) {
    let tagged: Vec<(DVec3, NodeTag)> = extra.iter().map(|&p| (p, NodeTag::Boundary)).collect();
    config_tagged(&tagged, tets)
}

/// [`config`] with the extra nodes tagged as given.
fn config_tagged(extra: &[(DVec3, NodeTag)], tets: &[[u32; 4]]) -> (Mesh, ConstraintId) {
    let mut m = Mesh::new();
    for p in [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y] {
        m.add_node(p, NodeTag::Boundary);
    }
    for &(p, tag) in extra {
        m.add_node(p, tag);
    }
    for &t in tets {
        m.add_tet(t).unwrap();
    }
    let quad = [0, 3, 2, 1]; // outward: down
    let base_tris = Diagonal::D02.triangles(quad);
    let mut faces = vec![Face::Quad(quad)];
    let mut volume = 0.0;
    for t in m.tet_ids().collect::<Vec<_>>() {
        volume += tet_volume(&m.tet_points(t));
        for f in 0..4u8 {
            if m.tet(t).adj[f as usize].is_none() {
                let tri = m.tet_face(t, f);
                if !base_tris.iter().any(|b| hmorph_topo::mesh::same_cycle3(*b, tri)) {
                    faces.push(Face::Tri(tri));
                }
            }
        }
    }
    let id = m.add_constraint(ConstrainedFace {
        face: Face::Quad(quad),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Boundary,
    });
    record_boundary(&mut m, faces, volume);
    assert!(validate(&m).is_empty(), "the hand-built configuration is valid: {:?}", validate(&m));
    (m, id)
}

#[test]
fn two_tets_sharing_their_fourth_node_merge() {
    // The ideal pyramid: the apex at height a / sqrt(2) over the centre of the unit square.
    let apex = DVec3::new(0.5, 0.5, std::f64::consts::FRAC_1_SQRT_2);
    let (mut m, id) = config(&[apex], &[[0, 1, 2, 4], [0, 2, 3, 4]]);
    assert!(site(&m, id).unwrap().mergeable());
    let o = form_pyramid(&mut m, &mut TetOps::default(), id).unwrap();
    assert_eq!(o.way, Way::Merged);
    assert_eq!((m.tet_count(), m.pyramid_count(), m.node_count()), (0, 1, 5));
    assert_eq!(m.pyramid(o.pyramid).v, [0, 1, 2, 3, 4], "base counter-clockwise under its apex");
    assert!(validate(&m).is_empty());
    assert!((o.worst - 1.0).abs() < 1e-12, "the ideal pyramid's scaled Jacobian is 1: {}", o.worst);
}

#[test]
fn a_transformation_makes_the_two_tets_share_a_node() {
    // The pyramid of case 1 with a tet glued on its side face (0, 1, 4), then swap23 on that
    // face: the tet on triangle (0, 1, 2) now has node 5, the one on (0, 2, 3) still node 4.
    let apex = DVec3::new(0.5, 0.5, 0.5);
    let beyond = DVec3::new(0.5, -0.6, 0.25);
    let (mut m, id) = config(&[apex, beyond], &[[0, 1, 2, 4], [0, 2, 3, 4], [0, 1, 4, 5]]);
    let t = m.tet_ids().next().unwrap();
    let f = (0..4u8).find(|&f| hmorph_topo::mesh::tri_key(m.tet_face(t, f)) == [0, 1, 4]).unwrap();
    let p = plan_swap23(&m, t, f).unwrap();
    p.apply(&mut m).unwrap();
    let s = site(&m, id).unwrap();
    assert!(!s.mergeable(), "{s:?}");
    let o = form_pyramid(&mut m, &mut TetOps::default(), id).unwrap();
    assert_eq!(o.way, Way::Transformed);
    assert_eq!((m.pyramid_count(), m.node_count()), (1, 6), "no node added");
    assert!(validate(&m).is_empty(), "{:?}", validate(&m));
}

/// The worst scaled Jacobian of the pyramid with apex `apex` on the base and of the tets at its
/// nodes: what `form_pyramid` ranks the ways by.
fn worst_with(m: &Mesh, apex: u32) -> f64 {
    let nodes = [0u32, 1, 2, 3, apex];
    let mut w = pyramid_scaled_jacobian(&nodes.map(|n| m.pos(n)));
    for &n in &nodes {
        for t in m.tets_around(n) {
            w = w.min(tet_scaled_jacobian(&m.tet_points(t)));
        }
    }
    w
}

/// The two tets on the base have fourth nodes 4 and 5 and a third tet joins them around the
/// diagonal: fan of `tets` from the apex that is best.
fn two_apex_config() -> (Mesh, ConstraintId) {
    let a = DVec3::new(0.9, 0.1, 0.3);
    let b = DVec3::new(0.1, 0.9, 0.3);
    config(&[a, b], &[[0, 1, 2, 4], [0, 2, 3, 5], [0, 2, 5, 4]])
}

#[test]
fn an_apex_node_when_it_beats_every_transformation() {
    let (mut m, id) = two_apex_config();
    assert!(!site(&m, id).unwrap().mergeable());
    // The transformations that make the two tets share a node, and how good their pyramid is.
    let mut best_flip = f64::NEG_INFINITY;
    for t in m.tet_ids().collect::<Vec<_>>() {
        let v = m.tet(t).v;
        let plans = (0..4u8)
            .filter_map(|f| plan_swap23(&m, t, f).ok())
            .chain(TET_EDGES.iter().filter_map(|&[i, j]| plan_edge_suppress(&m, v[i], v[j]).ok()));
        for p in plans.collect::<Vec<_>>() {
            let mut trial = m.clone();
            if p.apply(&mut trial).is_ok() {
                if let Ok(s) = site(&trial, id).map(|s| (s.mergeable(), s.apex[0])) {
                    if s.0 {
                        // Its two tets go into the pyramid, the rest stay.
                        let mut after = trial.clone();
                        let q = site(&after, id).unwrap();
                        for t in q.tets {
                            after.remove_tet(t).unwrap();
                        }
                        best_flip = best_flip.max(worst_with(&after, s.1));
                    }
                }
            }
        }
    }
    assert!(best_flip > 0.0, "a transformation works here too, so the choice is a real one");
    let o = form_pyramid(&mut m, &mut TetOps::default(), id).unwrap();
    assert_eq!(o.way, Way::Apex);
    assert!(o.worst > best_flip, "the apex ({}) is chosen for being better than {best_flip}", o.worst);
    apex_is_new_and_inside(&m, o.pyramid);
}

#[test]
fn where_nothing_may_change_the_quad_is_left_exactly_as_it_was() {
    // The same, with the two triangles between the tets constrained (front faces, say): no flip
    // may remove them and no apex fan may either, so there is no way; the mesh stays as it was.
    let (mut m, id) = two_apex_config();
    for tri in [[0, 2, 4], [0, 2, 5]] {
        m.add_constraint(ConstrainedFace {
            face: Face::Tri(tri),
            diagonal: Diagonal::D02,
            kind: ConstraintKind::Front,
        });
    }
    let before = m.clone();
    let mut ops = TetOps::default();
    assert_eq!(form_pyramid(&mut m, &mut ops, id), Err(hmorph_pyramid::PyramidError::NoWay(id)));
    assert!(m == before);
    assert_eq!(ops.counters, TetOps::default().counters);
}

fn apex_is_new_and_inside(m: &Mesh, p: u32) {
    assert_eq!((m.pyramid_count(), m.node_count()), (1, 7), "one apex node added");
    let apex = m.pyramid(p).v[4];
    assert_eq!(m.node(apex).tag, NodeTag::Interior, "the apex is a new interior node");
    assert!(m.pos(apex).z > 0.0, "inside, above the base");
    assert!(validate(m).is_empty(), "{:?}", validate(m));
}

#[test]
fn a_quad_with_a_hex_or_nothing_behind_it_is_not_a_site() {
    let apex = DVec3::new(0.5, 0.5, 0.5);
    let (mut m, id) = config(&[apex], &[[0, 1, 2, 4], [0, 2, 3, 4]]);
    form_pyramid(&mut m, &mut TetOps::default(), id).unwrap();
    // The constraint is gone with the quad's tets; a second call finds nothing to do.
    assert!(form_pyramid(&mut m, &mut TetOps::default(), id).is_err());
    assert!(validate(&m).is_empty());
}

/// The last resort's floor: a quad whose only pyramid is flatter than the usual floor (the two
/// tets' shared apex 2e-3 over the unit square, every node fixed, no room for another apex) gets
/// none with `form_pyramid` and the mesh stays as it was, and gets that one with the floor of the
/// last resort.
#[test]
fn a_flat_pyramid_only_in_the_last_resort() {
    use hmorph_pyramid::form::{LAST_RESORT_SJ_FLOOR, PYRAMID_SJ_FLOOR};
    let apex = DVec3::new(0.5, 0.5, 2e-3);
    let (mut m, id) = config(&[apex], &[[0, 1, 2, 4], [0, 2, 3, 4]]);
    let before = m.clone();
    let mut ops = TetOps::default();
    assert!(form_pyramid(&mut m, &mut ops, id).is_err());
    assert!(m == before, "a refused quad leaves the mesh as it was");
    let o = hmorph_pyramid::form_pyramid_with_floor(&mut m, &mut ops, id, LAST_RESORT_SJ_FLOOR).unwrap();
    assert_eq!(o.way, Way::Merged);
    let sj = pyramid_scaled_jacobian(&m.pyramid(o.pyramid).v.map(|n| m.pos(n)));
    assert!(sj > LAST_RESORT_SJ_FLOOR && sj <= PYRAMID_SJ_FLOOR, "scaled Jacobian {sj}");
    assert!(validate(&m).is_empty());
}

/// A lift leaves no flat tet at the apex. The two tets on the unit square share an interior node
/// 0.002 above it (a pyramid too flat for the usual floor, so the apex is lifted), inside a
/// closed cap whose top, a boundary node, is 0.05 over the square's centre: every lift target
/// lies beyond it, and the relocation, bisecting to where a tet would invert, stops within a
/// hair of it, the four tets under the cap flat. Such a lift is refused, whatever the quad gets.
#[test]
fn a_lift_leaves_no_flat_tet_at_the_apex() {
    use hmorph_pyramid::form::TET_SJ_FLOOR;
    let apex = DVec3::new(0.5, 0.5, 0.002);
    let top = DVec3::new(0.5, 0.5, 0.05);
    let points = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, apex, top];
    let mut tets = vec![[0, 1, 2, 4], [0, 2, 3, 4]];
    for i in 0..4u32 {
        let t = [i, (i + 1) % 4, 4, 5];
        let p = t.map(|k| points[k as usize]);
        tets.push(if hmorph_topo::geom::orient3d(p[0], p[1], p[2], p[3]) > 0.0 { t } else { [t[1], t[0], t[2], t[3]] });
    }
    let (mut m, id) = config_tagged(&[(apex, NodeTag::Interior), (top, NodeTag::Boundary)], &tets);
    let worst = |m: &Mesh| m.tet_ids().map(|t| tet_scaled_jacobian(&m.tet_points(t))).fold(f64::INFINITY, f64::min);
    let before = worst(&m);
    assert!(before > TET_SJ_FLOOR, "the cap's tets are not flat to start with: {before}");
    let _ = form_pyramid(&mut m, &mut TetOps::default(), id);
    assert!(validate(&m).is_empty());
    let after = worst(&m);
    assert!(after >= TET_SJ_FLOOR, "a tet was left flat: scaled Jacobian {after}");
}
