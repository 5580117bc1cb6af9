//! The validator: one function that checks every invariant of the brief's "What must always hold"
//! on any mixed mesh and returns the violations found, typed.
//!
//! What is checked, and why it is enough for "nothing overlaps": every element is positively
//! oriented by the exact predicate (all corners of hexes and pyramids), every face is used by at
//! most two elements and, where by two, with opposite orientations; every face used once is on
//! the recorded input boundary or is a quad of a hex or pyramid matched by two tet triangles; and
//! the volumes add up to the enclosed volume. Positive elements glued face to face with opposite
//! orientations, with the input surface as their only boundary, cover the enclosed region; if
//! any two overlapped, the covered volume would exceed the enclosed one.

use crate::geom::{orient3d, tet_volume, Diagonal};
use crate::mesh::*;
use crate::quality::{
    hex_scaled_jacobian, hex_volume, is_verdict_undefined, pyramid_scaled_jacobian, pyramid_volume, tet_scaled_jacobian,
};
use crate::surface::Face;
use glam::DVec3;
use rustc_hash::FxHashMap;

/// One broken invariant.
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// An element uses a node that does not exist.
    DeadNode {
        /// The element.
        elem: ElemRef,
        /// The missing node.
        node: NodeId,
    },
    /// An element uses the same node twice.
    RepeatedNode {
        /// The element.
        elem: ElemRef,
    },
    /// A tet, or a corner tet of a hex or pyramid, is not positively oriented (exact predicate).
    NotPositive {
        /// The element.
        elem: ElemRef,
        /// The corner (always 0 for a tet).
        corner: u8,
    },
    /// `adj` of a tet points to a tet that does not point back, or that does not have the face.
    AsymmetricAdjacency {
        /// The tet.
        tet: TetId,
        /// Its local face.
        face: u8,
    },
    /// Two tets share a face but are not linked as neighbours.
    MissingAdjacency {
        /// The tet.
        tet: TetId,
        /// Its local face.
        face: u8,
    },
    /// A node's star does not list exactly the elements that use it.
    StarMismatch {
        /// The node.
        node: NodeId,
    },
    /// A face is used by more than two elements.
    FaceOverused {
        /// The face, sorted.
        face: Vec<NodeId>,
        /// How many elements use it.
        count: usize,
    },
    /// Two elements see their common face with the same orientation: they lie on the same side
    /// of it and overlap.
    SameSide {
        /// The face, sorted.
        face: Vec<NodeId>,
    },
    /// The same element (same node set, same kind) appears twice.
    DuplicateElement {
        /// The first copy.
        first: ElemRef,
        /// The second copy.
        second: ElemRef,
    },
    /// A face used by one element that is not on the recorded input boundary, and is not a hex or
    /// pyramid quad matched by two tet triangles (a hole, or a non-conforming interface).
    OpenFace {
        /// The face's nodes, oriented outward from its element.
        face: Vec<NodeId>,
    },
    /// A quad of a hex or pyramid facing tets is matched by only one tet triangle, or by two
    /// triangles that do not split it on a diagonal.
    UnmatchedQuad {
        /// The element.
        elem: ElemRef,
        /// The quad, outward.
        quad: [NodeId; 4],
    },
    /// An input face is not a face of the mesh.
    MissingBoundaryFace {
        /// Its index in the recorded boundary.
        index: usize,
    },
    /// A node of the input surface moved.
    BoundaryNodeMoved {
        /// The node.
        node: NodeId,
    },
    /// A constrained face is neither two (or one) tet triangles nor the face of a hex or pyramid.
    MissingConstraint {
        /// The constraint.
        id: ConstraintId,
    },
    /// With [`ValidateOptions::finished`]: an element positive by the exact predicate whose
    /// Verdict scaled Jacobian is not positive in floating point (what VTK, check_mesh and
    /// solvers compute), or undefined.
    NotPositiveInFloat {
        /// The element.
        elem: ElemRef,
        /// Its scaled Jacobian.
        scaled_jacobian: f64,
    },
    /// With [`ValidateOptions::finished`]: a quad meets two tet triangles, an input quad that
    /// is no hex or pyramid face or a hex or pyramid quad facing tets (both fine in the tet stage
    /// and while the front runs, where the front quads are exactly those; not in a finished
    /// mesh, where no quad may touch triangles).
    SplitQuad {
        /// The quad.
        quad: [NodeId; 4],
    },
    /// The elements' volumes do not add up to the enclosed volume.
    VolumeMismatch {
        /// The enclosed volume recorded with the boundary.
        expected: f64,
        /// The sum of the element volumes.
        actual: f64,
    },
}

/// Validator settings.
#[derive(Clone, Copy, Debug)]
pub struct ValidateOptions {
    /// Relative tolerance of the volume check. Element volumes use the split of each quad face on
    /// one diagonal, so a non-planar quad makes the two sides of a face disagree slightly.
    pub volume_rel_tol: f64,
    /// Whether the mesh must be finished: every input quad the face of a hex or pyramid (the
    /// pyramids' promise), and every element's Verdict scaled Jacobian positive in floating
    /// point, not only by the exact predicate. Off by default: the tet stage and the front's
    /// meshes have input quads split into two tet triangles, and tets positive only exactly.
    pub finished: bool,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions { volume_rel_tol: 1e-9, finished: false }
    }
}

impl ValidateOptions {
    /// The checks of a finished mesh: the defaults, with every quad whole and every element
    /// positive in floating point (the `finished` field).
    pub fn finished() -> Self {
        ValidateOptions { finished: true, ..ValidateOptions::default() }
    }
}

/// Checks every invariant with default options. An empty list means the mesh is valid.
pub fn validate(mesh: &Mesh) -> Vec<Violation> {
    validate_with(mesh, &ValidateOptions::default())
}

/// The elements that use one face: the first two with the face as they see it (outward), and
/// how many there are in all (more than two is a violation, so no more are kept).
#[derive(Default)]
struct FaceUse {
    users: [(ElemRef, [NodeId; 4]); 2],
    count: usize,
}

impl FaceUse {
    fn push(&mut self, e: ElemRef, face: &[NodeId]) {
        if self.count < 2 {
            let mut f = [NONE; 4];
            f[..face.len()].copy_from_slice(face);
            self.users[self.count] = (e, f);
        }
        self.count += 1;
    }

    fn used(&self) -> &[(ElemRef, [NodeId; 4])] {
        &self.users[..self.count.min(2)]
    }
}

/// Checks every invariant. An empty list means the mesh is valid.
pub fn validate_with(mesh: &Mesh, opts: &ValidateOptions) -> Vec<Violation> {
    let mut out = Vec::new();
    let mut elems: Vec<ElemRef> = Vec::with_capacity(mesh.tet_count() + mesh.hex_count() + mesh.pyramid_count());
    elems.extend(mesh.hex_ids().map(ElemRef::hex));
    elems.extend(mesh.pyramid_ids().map(ElemRef::pyramid));
    elems.extend(mesh.tet_ids().map(ElemRef::tet));

    // 1. Nodes, orientation, volume.
    let mut volume = 0.0;
    let mut sound = Vec::with_capacity(elems.len());
    for &e in &elems {
        let v = mesh.elem_nodes(e);
        if let Some(&n) = v.iter().find(|&&n| !mesh.node_exists(n)) {
            out.push(Violation::DeadNode { elem: e, node: n });
            sound.push(false);
            continue;
        }
        if (1..v.len()).any(|i| v[..i].contains(&v[i])) {
            out.push(Violation::RepeatedNode { elem: e });
            sound.push(false);
            continue;
        }
        sound.push(true);
        let mut p = [DVec3::ZERO; 8];
        for (pi, &n) in p.iter_mut().zip(v) {
            *pi = mesh.pos(n);
        }
        let corners: &[[usize; 4]] = match e.kind() {
            ElemKind::Tet => &[[0, 1, 2, 3]],
            ElemKind::Hex => &HEX_CORNERS,
            ElemKind::Pyramid => &PYRAMID_CORNERS,
        };
        for (i, c) in corners.iter().enumerate() {
            if orient3d(p[c[0]], p[c[1]], p[c[2]], p[c[3]]) <= 0.0 {
                out.push(Violation::NotPositive { elem: e, corner: i as u8 });
                break;
            }
        }
        if opts.finished {
            let sj = match e.kind() {
                ElemKind::Tet => tet_scaled_jacobian(&[p[0], p[1], p[2], p[3]]),
                ElemKind::Hex => hex_scaled_jacobian(&[p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]]),
                ElemKind::Pyramid => pyramid_scaled_jacobian(&[p[0], p[1], p[2], p[3], p[4]]),
            };
            if sj <= 0.0 || is_verdict_undefined(sj) {
                out.push(Violation::NotPositiveInFloat { elem: e, scaled_jacobian: sj });
            }
        }
        volume += match e.kind() {
            ElemKind::Tet => tet_volume(p[0], p[1], p[2], p[3]),
            ElemKind::Hex => hex_volume(&[p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]]),
            ElemKind::Pyramid => pyramid_volume(&[p[0], p[1], p[2], p[3], p[4]]),
        };
    }

    // 2. Stars list exactly the elements that use each node.
    let mut expected: Vec<Vec<ElemRef>> = vec![Vec::new(); mesh.node_slots()];
    for (&e, &ok) in elems.iter().zip(&sound) {
        if ok {
            for &n in mesh.elem_nodes(e) {
                expected[n as usize].push(e);
            }
        }
    }
    for n in mesh.node_ids() {
        let mut have = mesh.star(n).to_vec();
        have.sort_unstable();
        let want = &mut expected[n as usize];
        want.sort_unstable();
        if &have != want {
            out.push(Violation::StarMismatch { node: n });
        }
    }

    // 3. Duplicates.
    let mut seen: FxHashMap<(ElemKind, Vec<NodeId>), ElemRef> = FxHashMap::default();
    for (&e, &ok) in elems.iter().zip(&sound) {
        if !ok {
            continue;
        }
        let mut key = mesh.elem_nodes(e).to_vec();
        key.sort_unstable();
        if let Some(&first) = seen.get(&(e.kind(), key.clone())) {
            out.push(Violation::DuplicateElement { first, second: e });
        } else {
            seen.insert((e.kind(), key), e);
        }
    }

    // 4. Faces: how many elements use each, from which side.
    let mut tris: FxHashMap<[NodeId; 3], FaceUse> = FxHashMap::default();
    let mut quads: FxHashMap<[NodeId; 4], FaceUse> = FxHashMap::default();
    for (&e, &ok) in elems.iter().zip(&sound) {
        if !ok {
            continue;
        }
        let v = mesh.elem_nodes(e);
        match e.kind() {
            ElemKind::Tet => {
                for f in TET_FACES {
                    let t = f.map(|i| v[i]);
                    tris.entry(tri_key(t)).or_default().push(e, &t);
                }
            }
            ElemKind::Hex => {
                for f in HEX_FACES {
                    let q = f.map(|i| v[i]);
                    quads.entry(quad_key(q)).or_default().push(e, &q);
                }
            }
            ElemKind::Pyramid => {
                let q = PYRAMID_BASE.map(|i| v[i]);
                quads.entry(quad_key(q)).or_default().push(e, &q);
                for f in PYRAMID_SIDES {
                    let t = f.map(|i| v[i]);
                    tris.entry(tri_key(t)).or_default().push(e, &t);
                }
            }
        }
    }

    // Adjacency symmetry and completeness, from the tets' side.
    let mut tet_sound = vec![false; mesh.tet_slots()];
    for (&e, &ok) in elems.iter().zip(&sound) {
        if let Some(t) = e.as_tet() {
            tet_sound[t as usize] = ok;
        }
    }
    for t in mesh.tet_ids() {
        if !tet_sound[t as usize] {
            continue;
        }
        for f in 0..4u8 {
            let face = mesh.tet_face(t, f);
            let r = mesh.tet(t).adj[f as usize];
            let other_tet = tris
                .get(&tri_key(face))
                .and_then(|u| u.used().iter().find_map(|(e, _)| e.as_tet().filter(|&o| o != t)));
            match r.tet() {
                Some(o) => {
                    let back = mesh.tet_exists(o) && mesh.tet(o).adj[r.face() as usize] == FaceRef::new(t, f);
                    let shares = mesh.tet_exists(o) && tri_key(mesh.tet_face(o, r.face())) == tri_key(face);
                    if !back || !shares {
                        out.push(Violation::AsymmetricAdjacency { tet: t, face: f });
                    }
                }
                None => {
                    if other_tet.is_some() {
                        out.push(Violation::MissingAdjacency { tet: t, face: f });
                    }
                }
            }
        }
    }

    // Boundary faces (sorted keys) and which input face each is.
    let record = mesh.boundary();
    let mut boundary_tris: FxHashMap<[NodeId; 3], usize> = FxHashMap::default();
    let mut boundary_quads: FxHashMap<[NodeId; 4], usize> = FxHashMap::default();
    // Either half of a boundary quad, on either diagonal -> the quad.
    let mut boundary_half: FxHashMap<[NodeId; 3], usize> = FxHashMap::default();
    if let Some(r) = record {
        for (i, f) in r.faces.iter().enumerate() {
            match *f {
                Face::Tri(t) => {
                    boundary_tris.insert(tri_key(t), i);
                }
                Face::Quad(q) => {
                    boundary_quads.insert(quad_key(q), i);
                    for d in [Diagonal::D02, Diagonal::D13] {
                        for t in d.triangles(q) {
                            boundary_half.insert(tri_key(t), i);
                        }
                    }
                }
            }
        }
    }
    let mut boundary_found = vec![false; record.map_or(0, |r| r.faces.len())];

    let check_pair = |u: &FaceUse, key: &[NodeId], out: &mut Vec<Violation>| {
        if u.count > 2 {
            out.push(Violation::FaceOverused { face: key.to_vec(), count: u.count });
        } else if u.count == 2 && !opposite_cycles(&u.users[0].1[..key.len()], &u.users[1].1[..key.len()]) {
            out.push(Violation::SameSide { face: key.to_vec() });
        }
    };

    // Quads used once: on the boundary, or matched by two tet triangles of a diagonal.
    let mut tri_covered_by_quad: FxHashMap<[NodeId; 3], ()> = FxHashMap::default();
    let mut quad_keys: Vec<&[NodeId; 4]> = quads.keys().collect();
    quad_keys.sort_unstable();
    for key in quad_keys {
        let u = &quads[key];
        check_pair(u, key, &mut out);
        if u.count != 1 {
            continue;
        }
        let (e, q) = u.users[0];
        if let Some(&i) = boundary_quads.get(key) {
            boundary_found[i] = true;
            continue;
        }
        // The tets beyond must show the quad's triangles with the opposite orientation.
        let mut matched = false;
        for d in [Diagonal::D02, Diagonal::D13] {
            let [t0, t1] = d.triangles(q);
            let faces_tet = |t: [NodeId; 3]| {
                tris.get(&tri_key(t)).is_some_and(|u| {
                    u.count == 1 && u.users[0].0.kind() == ElemKind::Tet && opposite_cycles(&u.users[0].1[..3], &t)
                })
            };
            if faces_tet(t0) && faces_tet(t1) {
                tri_covered_by_quad.insert(tri_key(t0), ());
                tri_covered_by_quad.insert(tri_key(t1), ());
                matched = true;
                if opts.finished {
                    out.push(Violation::SplitQuad { quad: q });
                }
                break;
            }
        }
        if !matched {
            let touches = [Diagonal::D02, Diagonal::D13]
                .iter()
                .flat_map(|d| d.triangles(q))
                .any(|t| tris.contains_key(&tri_key(t)));
            if touches {
                out.push(Violation::UnmatchedQuad { elem: e, quad: q });
            } else if record.is_some() {
                out.push(Violation::OpenFace { face: q.to_vec() });
            }
        }
    }

    // Triangles used once: boundary triangles, halves of a boundary quad, or under a hex/pyramid quad.
    let mut tri_keys: Vec<&[NodeId; 3]> = tris.keys().collect();
    tri_keys.sort_unstable();
    let mut boundary_halves: FxHashMap<usize, u8> = FxHashMap::default();
    for key in tri_keys {
        let u = &tris[key];
        check_pair(u, key, &mut out);
        if u.count != 1 || tri_covered_by_quad.contains_key(key) {
            continue;
        }
        if let Some(&i) = boundary_tris.get(key) {
            boundary_found[i] = true;
            continue;
        }
        match boundary_half.get(key) {
            Some(&i) => *boundary_halves.entry(i).or_insert(0) += 1,
            // Without a recorded boundary, the faces used once are the mesh's boundary.
            None if record.is_none() => {}
            None => out.push(Violation::OpenFace { face: u.users[0].1[..3].to_vec() }),
        }
    }
    let mut halves: Vec<(usize, u8)> = boundary_halves.into_iter().collect();
    halves.sort_unstable();
    for (i, n) in halves {
        // Both halves of one diagonal make the quad; anything else leaves part of it open.
        let ok = n == 2
            && record.is_some_and(|r| match r.faces[i] {
                Face::Quad(q) => [Diagonal::D02, Diagonal::D13].iter().any(|d| {
                    let [a, b] = d.triangles(q);
                    tris.get(&tri_key(a)).is_some_and(|u| u.count == 1)
                        && tris.get(&tri_key(b)).is_some_and(|u| u.count == 1)
                }),
                Face::Tri(_) => false,
            });
        if ok {
            boundary_found[i] = true;
            if let (true, Some(Face::Quad(quad))) = (opts.finished, record.map(|r| r.faces[i])) {
                out.push(Violation::SplitQuad { quad });
            }
        } else if let Some(Face::Quad(q)) = record.map(|r| r.faces[i]) {
            out.push(Violation::OpenFace { face: q.to_vec() });
        }
    }

    // 5. The input surface: every face present, every node in place, the volume enclosed.
    if let Some(r) = record {
        for (i, found) in boundary_found.iter().enumerate() {
            if !found {
                out.push(Violation::MissingBoundaryFace { index: i });
            }
        }
        for &(n, p) in &r.nodes {
            if !mesh.node_exists(n) || mesh.pos(n) != p {
                out.push(Violation::BoundaryNodeMoved { node: n });
            }
        }
        let scale = r.enclosed_volume.abs().max(f64::MIN_POSITIVE);
        if (volume - r.enclosed_volume).abs() > opts.volume_rel_tol * scale {
            out.push(Violation::VolumeMismatch { expected: r.enclosed_volume, actual: volume });
        }
    }

    // 6. Constrained faces are present: as tet triangles, or as a face of a hex or pyramid.
    for id in mesh.constraint_ids() {
        let c = mesh.constraint(id);
        let present = match c.face {
            Face::Quad(q) => {
                quads.contains_key(&quad_key(q)) || {
                    let (a, b) = c.triangles();
                    tris.contains_key(&tri_key(a)) && b.is_some_and(|b| tris.contains_key(&tri_key(b)))
                }
            }
            Face::Tri(t) => tris.contains_key(&tri_key(t)),
        };
        if !present {
            out.push(Violation::MissingConstraint { id });
        }
    }
    out
}

/// Whether two cyclic faces over the same nodes run in opposite directions.
fn opposite_cycles(a: &[NodeId], b: &[NodeId]) -> bool {
    let n = a.len();
    if n != b.len() {
        return false;
    }
    let Some(s) = b.iter().position(|&x| x == a[0]) else {
        return false;
    };
    (0..n).all(|i| a[i] == b[(s + n - i) % n])
}
