//! The validator on hand-built meshes: valid ones pass, and each invariant broken on purpose is
//! reported as that violation.

use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::build::*;
use hmorph_topo::mesh::*;
use hmorph_topo::surface::Face;
use hmorph_topo::{validate, DVec3, Violation};

fn kinds(v: &[Violation]) -> Vec<String> {
    let mut k: Vec<String> =
        v.iter().map(|x| format!("{x:?}").split([' ', '{', '(']).next().unwrap_or("").to_string()).collect();
    k.sort();
    k.dedup();
    k
}

/// Two unit cubes side by side: the left one a hex, the right one six Kuhn tets, their common
/// quad a front constraint.
fn hex_beside_tets() -> (Mesh, [NodeId; 4]) {
    let mut m = Mesh::new();
    let left = add_box_nodes(&mut m, DVec3::ZERO, DVec3::ONE, NodeTag::Boundary);
    // The right box shares the left box's x = 1 corners.
    let mut right = [0; 8];
    for i in 0..8 {
        right[i] = if i & 1 == 0 {
            left[i | 1]
        } else {
            let p = m.pos(left[i]) + DVec3::new(1.0, 0.0, 0.0);
            m.add_node(p, NodeTag::Boundary)
        };
    }
    let l = left;
    m.add_hex([l[0], l[1], l[3], l[2], l[4], l[5], l[7], l[6]], 0).unwrap();
    for t in kuhn_tets(&m, right) {
        m.add_tet(t).unwrap();
    }
    let lq = box_quads(left);
    let rq = box_quads(right);
    let interface = rq[4]; // x = 0 of the right box, outward from it: towards the hex
    let mut faces: Vec<Face> = Vec::new();
    for (i, q) in lq.iter().enumerate() {
        if i != 5 {
            faces.push(Face::Quad(*q));
        }
    }
    for (i, q) in rq.iter().enumerate() {
        if i != 4 {
            faces.push(Face::Quad(*q));
        }
    }
    record_boundary(&mut m, faces, 2.0);
    // The front quad faces the tets: its right-hand normal points into them (+x).
    let f = [interface[0], interface[3], interface[2], interface[1]];
    // Reversing (a, b, c, d) to (a, d, c, b) keeps both diagonals at the same positions.
    let d = kuhn_diagonal(right, interface);
    m.add_constraint(ConstrainedFace { face: Face::Quad(f), diagonal: d, kind: ConstraintKind::Front });
    (m, f)
}

#[test]
fn valid_meshes_pass() {
    assert_eq!(validate(&kuhn_cube()), vec![]);
    assert_eq!(validate(&centred_cube().0), vec![]);
    let (m, _) = hex_beside_tets();
    assert_eq!(validate(&m), vec![]);
    assert_eq!(m.hex_count(), 1);
    assert_eq!(m.tet_count(), 6);
}

#[test]
fn inverted_tets_are_reported_exactly() {
    let (mut m, centre) = centred_cube();
    // Push the centre through the face z = 0: the tets on that face invert, nothing else breaks
    // (the signed volumes still add up, the topology is untouched).
    m.set_pos(centre, DVec3::new(0.5, 0.5, -0.5));
    let v = validate(&m);
    assert_eq!(kinds(&v), ["NotPositive"]);
    // Only the plane z = 0 separates the new centre from the cube: its two tets invert.
    assert_eq!(v.len(), 2);
}

#[test]
fn asymmetric_adjacency() {
    let mut m = kuhn_cube();
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap();
    let wrong = m.tet_ids().find(|&o| o != t && Some(o) != m.tet(t).adj[f].tet()).unwrap();
    m.tet_mut_unchecked(t).adj[f] = FaceRef::new(wrong, 0);
    let v = validate(&m);
    assert_eq!(kinds(&v), ["AsymmetricAdjacency"]);
    assert!(v.contains(&Violation::AsymmetricAdjacency { tet: t, face: f as u8 }));
}

#[test]
fn missing_adjacency() {
    let mut m = kuhn_cube();
    let t = m.tet_ids().next().unwrap();
    let f = (0..4).find(|&f| m.tet(t).adj[f].tet().is_some()).unwrap();
    let r = m.tet(t).adj[f];
    m.tet_mut_unchecked(t).adj[f] = FaceRef::NONE;
    m.tet_mut_unchecked(r.tet().unwrap()).adj[r.face() as usize] = FaceRef::NONE;
    let v = validate(&m);
    assert_eq!(v.len(), 2);
    assert_eq!(kinds(&v), ["MissingAdjacency"]);
}

#[test]
fn star_mismatch() {
    let mut m = kuhn_cube();
    m.star_mut_unchecked(0).push(ElemRef::hex(7));
    assert_eq!(validate(&m), vec![Violation::StarMismatch { node: 0 }]);
}

#[test]
fn overused_and_same_side_faces() {
    let (mut m, centre) = centred_cube();
    // A pyramid on the bottom face of the cube, apex at the centre: its base is the boundary quad,
    // its sides are interior triangles already shared by two tets.
    let q = box_quads(std::array::from_fn(|i| i as NodeId))[0];
    m.add_pyramid([q[0], q[3], q[2], q[1], centre]).unwrap();
    let v = validate(&m);
    let k = kinds(&v);
    assert!(k.contains(&"FaceOverused".to_string()), "{v:?}");
    assert!(v.iter().any(|x| matches!(x, Violation::FaceOverused { count: 3, .. })));
    // The pyramid sees the bottom quad from the same side as the two tets there.
    assert!(!k.contains(&"NotPositive".to_string()));
}

#[test]
fn duplicate_element() {
    let (mut m, _) = hex_beside_tets();
    let h = m.hex(m.hex_ids().next().unwrap()).v;
    m.add_hex(h, 0).unwrap();
    let v = validate(&m);
    assert!(v.iter().any(|x| matches!(x, Violation::DuplicateElement { .. })), "{v:?}");
    assert!(!kinds(&v).contains(&"NotPositive".to_string()));
}

#[test]
fn open_face_when_a_tet_is_removed() {
    let (mut m, _) = centred_cube();
    let t = m.tet_ids().next().unwrap();
    m.remove_tet(t).unwrap();
    let v = validate(&m);
    assert_eq!(kinds(&v), ["MissingBoundaryFace", "OpenFace", "VolumeMismatch"]);
}

#[test]
fn unmatched_quad_when_the_tets_do_not_split_it() {
    let (mut m, f) = hex_beside_tets();
    // Remove the tet behind one of the interface triangles: the hex quad is half covered.
    let t = m.tet_ids().find(|&t| {
        let v = m.tet(t).v;
        f.iter().filter(|n| v.contains(n)).count() == 3
    });
    m.remove_tet(t.unwrap()).unwrap();
    let v = validate(&m);
    assert!(v.iter().any(|x| matches!(x, Violation::UnmatchedQuad { .. })), "{v:?}");
}

#[test]
fn missing_boundary_face() {
    let mut m = kuhn_cube();
    let mut r = m.boundary().unwrap().clone();
    r.faces.push(Face::Tri([0, 3, 5]));
    m.set_boundary(r.clone());
    assert_eq!(validate(&m), vec![Violation::MissingBoundaryFace { index: 6 }]);
}

#[test]
fn boundary_node_moved() {
    let mut m = kuhn_cube();
    let mut r = m.boundary().unwrap().clone();
    r.nodes[3].1.x += 1e-12;
    let n = r.nodes[3].0;
    m.set_boundary(r);
    assert_eq!(validate(&m), vec![Violation::BoundaryNodeMoved { node: n }]);
}

#[test]
fn volume_mismatch() {
    let mut m = kuhn_cube();
    let mut r = m.boundary().unwrap().clone();
    r.enclosed_volume = 1.001;
    m.set_boundary(r);
    let v = validate(&m);
    assert_eq!(kinds(&v), ["VolumeMismatch"]);
}

#[test]
fn missing_constraint() {
    let mut m = kuhn_cube();
    let id = m.add_constraint(ConstrainedFace {
        face: Face::Tri([0, 3, 5]),
        diagonal: Diagonal::D02,
        kind: ConstraintKind::Front,
    });
    assert_eq!(validate(&m), vec![Violation::MissingConstraint { id }]);
}

#[test]
fn dead_and_repeated_nodes() {
    let mut m = kuhn_cube();
    let t = m.tet_ids().next().unwrap();
    let v0 = m.tet(t).v;
    m.tet_mut_unchecked(t).v[1] = v0[0];
    assert!(validate(&m).iter().any(|x| matches!(x, Violation::RepeatedNode { .. })));
    m.tet_mut_unchecked(t).v[1] = 999;
    assert!(validate(&m).iter().any(|x| matches!(x, Violation::DeadNode { node: 999, .. })));
}

#[test]
fn from_volume_round_trip() {
    let (m, _) = hex_beside_tets();
    let vol = m.to_volume();
    assert_eq!(vol.cells.len(), 7);
    let back = Mesh::from_volume(&vol).unwrap();
    assert_eq!(back.to_volume(), vol);
    assert_eq!(validate(&back), vec![]);
}

#[test]
fn a_finished_mesh_has_every_input_quad_whole() {
    // The Kuhn grid's boundary quads are each two tet triangles: valid for the tet stage, not
    // for a finished mesh, where each must be a hex or pyramid face.
    let m = kuhn_grid(2);
    assert!(validate(&m).is_empty());
    let v = hmorph_topo::validate_with(&m, &hmorph_topo::ValidateOptions::finished());
    let split = v.iter().filter(|x| matches!(x, Violation::SplitQuad { .. })).count();
    assert_eq!(split, 6 * 2 * 2, "every one of the cube's boundary quads is split");
    assert_eq!(split, v.len(), "nothing else is wrong: {v:?}");
    // A single hex has none split.
    let mut h = Mesh::new();
    let c = add_box_nodes(&mut h, DVec3::ZERO, DVec3::ONE, NodeTag::Boundary);
    h.add_hex([c[0], c[1], c[3], c[2], c[4], c[5], c[7], c[6]], 0).unwrap();
    let vh = hmorph_topo::validate_with(&h, &hmorph_topo::ValidateOptions::finished());
    assert!(vh.is_empty(), "{vh:?}");
    // A hex face on two tet triangles (the front's state) is not finished either.
    let (m, q) = hex_beside_tets();
    assert!(validate(&m).is_empty());
    let v = hmorph_topo::validate_with(&m, &hmorph_topo::ValidateOptions::finished());
    assert!(v.iter().any(|x| matches!(x, Violation::SplitQuad { quad } if quad_key(*quad) == quad_key(q))), "{v:?}");
}

#[test]
fn a_finished_mesh_is_positive_in_floating_point_too() {
    // Positive by the exact predicate (the fourth node is within 1e-16 of the plane of the other
    // three; found by a random search), but its scaled Jacobian is 0 in floating point: fine
    // while meshing, not in the output.
    let mut m = Mesh::new();
    let n = [
        DVec3::new(0.2688135994029853, 0.5861764617203356, 0.6897291984300409),
        DVec3::new(0.8635663952239993, 0.2433762697506896, 0.714412468175427),
        DVec3::new(0.7230817699347082, 0.39626959129954253, 0.7679419195437485),
        DVec3::new(0.6992907652568594, 0.39450218727532227, 0.7541783425938375),
    ]
    .map(|p| m.add_node(p, NodeTag::Interior));
    let p = n.map(|x| m.pos(x));
    assert!(hmorph_topo::geom::orient3d(p[0], p[1], p[2], p[3]) > 0.0);
    assert!(hmorph_topo::quality::tet_scaled_jacobian(&p) <= 0.0);
    m.add_tet(n).unwrap();
    assert!(validate(&m).is_empty());
    let v = hmorph_topo::validate_with(&m, &hmorph_topo::ValidateOptions::finished());
    assert!(matches!(v.as_slice(), [Violation::NotPositiveInFloat { .. }]), "{v:?}");
}
