//! A hex back to tets, where one of its faces cannot become a pyramid base.
//!
//! A quad face of a hex that touches two tet triangles is not a conforming interface, and the
//! final mesh must conform. When no pyramid can be formed on such a face (no merge, no
//! transformation, no apex works), the hex behind it is split back into the five tets its volume
//! is measured on ([`HEX_VOLUME_TETS`]). The front gives every hex face the diagonal of that very
//! split (docs/front.md, "Volume bookkeeping"), so the five tets meet the elements around the hex
//! triangle for triangle, and their volumes are exactly the hex's: the mesh stays valid and
//! conforming wherever it was, and the volume is conserved to the last bit. The exception is a
//! planar face (pinned nodes) that the element beyond splits on the other diagonal; a hex with
//! one goes to a fan of tets from its centroid, which follows every face's own diagonal, and
//! encloses the hex's volume to the face's planarity (`geom::PLANAR_TOLERANCE`). Pyramids on the
//! hex's faces go back to their two tets (on their base's `0-2` split, the diagonal the face keeps);
//! faces shared with other hexes become quads facing tets, constrained like fronts, which then
//! need pyramids of their own.

use crate::error::PyramidError;
use hmorph_topo::geom::{is_positive, Diagonal};
use hmorph_topo::mesh::*;
use hmorph_topo::quality::HEX_VOLUME_TETS;
use hmorph_topo::surface::Face;
use hmorph_topo::Mesh;

/// What [`dissolve_hex`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Dissolved {
    /// The tets that took the hex's place (five, or twelve for the fan) and the pyramids' (two
    /// each).
    pub tets: Vec<TetId>,
    /// Pyramids on the hex's faces that went back to tets.
    pub pyramids: usize,
    /// Faces shared with another hex that now face tets (new front constraints).
    pub opened: Vec<ConstraintId>,
    /// Whether the hex went to the fan of twelve tets from a new node at its centroid (a planar
    /// face kept the other diagonal) rather than to its five-tet split.
    pub fan: bool,
}

/// What is on the other side of a hex face.
enum Beyond {
    Hex(HexId),
    Pyramid(PyramidId),
    /// Tets on the face's triangles, behind this constraint (a front quad whose pyramid failed).
    Tets(ConstraintId),
    /// The input surface.
    Boundary(ConstraintId),
}

/// Splits hex `h` into the five tets of [`HEX_VOLUME_TETS`], and every pyramid on one of its faces
/// into its two tets. A face the element beyond splits on the other diagonal, which the front
/// allows only for a planar face ([`hmorph_topo::NodeTag::Pinned`], docs/front.md), keeps that
/// diagonal: the hex then goes to a fan of twelve tets from a new node at its centroid, each
/// face on its own diagonal, which encloses the same volume (the faces off the split are planar).
/// A face shared with another hex takes that hex's diagonal the same way, so that the other hex
/// can go back to tets later too. Refused, with the mesh unchanged, when one of the new tets
/// would not be positive by the exact predicate, or when a neighbour splits a warped shared face
/// on the other diagonal (then no tets conform to both).
pub fn dissolve_hex(mesh: &mut Mesh, h: HexId) -> Result<Dissolved, PyramidError> {
    let v = mesh.hex(h).v;
    let p = v.map(|n| mesh.pos(n));
    let refuse = || PyramidError::CannotDissolve(h);
    let mut beyond = Vec::with_capacity(6);
    let mut fan = false;
    for face in HEX_FACES {
        let q = face.map(|i| v[i]);
        let split = split_diagonal(v, face);
        let b = other_side(mesh, h, q).ok_or_else(refuse)?;
        let agrees = |d: [NodeId; 2]| same_edge(d, split);
        let planar = hmorph_topo::geom::quad_is_planar(q.map(|n| mesh.pos(n)));
        let want = match b {
            Beyond::Pyramid(py) => {
                let pv = mesh.pyramid(py).v;
                let pp = pv.map(|n| mesh.pos(n));
                if !is_positive(pp[0], pp[1], pp[2], pp[4]) || !is_positive(pp[0], pp[2], pp[3], pp[4]) {
                    return Err(refuse());
                }
                [pv[0], pv[2]]
            }
            Beyond::Tets(c) | Beyond::Boundary(c) => {
                let cf = mesh.constraint(c);
                let Face::Quad(cq) = cf.face else { return Err(refuse()) };
                let d = cf.diagonal.ends(cq);
                // An input quad that is exactly planar and fixed may take the split's diagonal
                // (both splits enclose the same volume, and nothing is beyond it).
                let fixed_planar = matches!(b, Beyond::Boundary(_)) && {
                    let cp = cq.map(|n| mesh.pos(n));
                    hmorph_topo::geom::orient3d(cp[0], cp[1], cp[2], cp[3]) == 0.0
                };
                if fixed_planar {
                    split
                } else {
                    d
                }
            }
            // The other hex's split: kept on a planar face (so it can go back to tets later too);
            // a warped face the two hexes split differently cannot be (the front never makes one).
            Beyond::Hex(g) => match hex_diagonal_on(mesh, g, q) {
                Some(d) if planar => d,
                Some(d) if !same_edge(d, split) => return Err(refuse()),
                _ => split,
            },
        };
        if !agrees(want) {
            if !planar {
                return Err(refuse());
            }
            fan = true;
        }
        beyond.push((q, want, b));
    }
    let centroid = p.iter().copied().sum::<hmorph_topo::DVec3>() / 8.0;
    if !fan && HEX_VOLUME_TETS.iter().any(|t| !is_positive(p[t[0]], p[t[1]], p[t[2]], p[t[3]])) {
        return Err(refuse());
    }
    let centre = if fan {
        // The fan's centre: the centroid, or else a point a third of the way from it to a corner
        // or to a face's centre, the first from which every face triangle is seen from inside
        // (a hex bent by the smoothing is not always star-shaped from its centroid).
        let sees_all = |c: hmorph_topo::DVec3| {
            beyond.iter().all(|(q, want, _)| {
                quad_triangles(*q, *want).iter().all(|t| {
                    let tp = t.map(|n| mesh.pos(n));
                    is_positive(tp[0], tp[2], tp[1], c)
                })
            })
        };
        let face_centres = HEX_FACES.map(|f| f.iter().map(|&i| p[i]).sum::<hmorph_topo::DVec3>() / 4.0);
        let toward = p.iter().chain(face_centres.iter()).map(|&x| centroid.lerp(x, 1.0 / 3.0));
        std::iter::once(centroid).chain(toward).find(|&c| sees_all(c)).ok_or_else(refuse)?
    } else {
        centroid
    };
    let cp = mesh.checkpoint();
    match rebuild(mesh, h, v, &beyond, fan.then_some(centre)) {
        Ok(d) => {
            mesh.commit(cp);
            Ok(d)
        }
        Err(_) => {
            mesh.rollback(cp);
            Err(refuse())
        }
    }
}

/// The diagonal of hex face `face` (corner indices) in the hex's five-tet split.
fn split_diagonal(v: [NodeId; 8], face: [usize; 4]) -> [NodeId; 2] {
    hmorph_topo::quality::hex_split_diagonal(face).map(|i| v[i])
}

/// The diagonal hex `g`'s split gives its face on the nodes of `q`.
fn hex_diagonal_on(mesh: &Mesh, g: HexId, q: [NodeId; 4]) -> Option<[NodeId; 2]> {
    let w = mesh.hex(g).v;
    let key = quad_key(q);
    HEX_FACES.iter().find(|f| quad_key(f.map(|i| w[i])) == key).map(|&f| split_diagonal(w, f))
}

fn same_edge(a: [NodeId; 2], b: [NodeId; 2]) -> bool {
    edge_key(a[0], a[1]) == edge_key(b[0], b[1])
}

/// The two triangles of quad `q` on `d`, one of its two diagonals, in `q`'s orientation.
fn quad_triangles(q: [NodeId; 4], d: [NodeId; 2]) -> [[NodeId; 3]; 2] {
    let diagonal = if same_edge(d, [q[0], q[2]]) { Diagonal::D02 } else { Diagonal::D13 };
    diagonal.triangles(q)
}

fn rebuild(
    mesh: &mut Mesh,
    h: HexId,
    v: [NodeId; 8],
    beyond: &[([NodeId; 4], [NodeId; 2], Beyond)],
    fan: Option<hmorph_topo::DVec3>,
) -> Result<Dissolved, MeshError> {
    let mut out = Dissolved { fan: fan.is_some(), ..Dissolved::default() };
    mesh.remove_hex(h)?;
    let mut new_tets: Vec<[NodeId; 4]> = match fan {
        None => HEX_VOLUME_TETS.iter().map(|t| t.map(|i| v[i])).collect(),
        Some(c) => {
            let x = mesh.add_node(c, hmorph_topo::NodeTag::Interior);
            // Each face outward from the hex: its triangles and the centre, positive.
            beyond.iter().flat_map(|(q, d, _)| quad_triangles(*q, *d)).map(|t| [t[0], t[2], t[1], x]).collect()
        }
    };
    for (q, diag, b) in beyond {
        match *b {
            Beyond::Pyramid(py) => {
                let pv = mesh.remove_pyramid(py)?.v;
                new_tets.push([pv[0], pv[1], pv[2], pv[4]]);
                new_tets.push([pv[0], pv[2], pv[3], pv[4]]);
                out.pyramids += 1;
            }
            Beyond::Tets(c) => mesh.remove_constraint(c),
            Beyond::Boundary(c) => {
                let cf = mesh.constraint(c);
                let Face::Quad(cq) = cf.face else { continue };
                let d = cf.diagonal.ends(cq);
                if !(diag.contains(&d[0]) && diag.contains(&d[1])) {
                    mesh.flip_constraint_diagonal(c);
                }
            }
            Beyond::Hex(_) => {
                // The quad as seen from the new tets (into them), on the diagonal it keeps.
                let r = [q[0], q[3], q[2], q[1]];
                let diagonal = if diag.contains(&r[0]) && diag.contains(&r[2]) { Diagonal::D02 } else { Diagonal::D13 };
                out.opened.push(mesh.add_constraint(ConstrainedFace {
                    face: Face::Quad(r),
                    diagonal,
                    kind: ConstraintKind::Front,
                }));
            }
        }
    }
    for t in new_tets {
        out.tets.push(mesh.add_tet(t)?);
    }
    Ok(out)
}

/// What lies beyond face `q` (outward from hex `h`).
fn other_side(mesh: &Mesh, h: HexId, q: [NodeId; 4]) -> Option<Beyond> {
    if let Some(g) = hex_with_face(mesh, q, Some(h)) {
        return Some(Beyond::Hex(g));
    }
    let key = quad_key(q);
    for e in mesh.star(q[0]).iter().filter(|e| e.kind() == ElemKind::Pyramid) {
        let pv = mesh.pyramid(e.slot()).v;
        if quad_key([pv[0], pv[1], pv[2], pv[3]]) == key {
            return Some(Beyond::Pyramid(e.slot()));
        }
    }
    // Tets or nothing: the constraint on the face tells which (a front faces tets, the input
    // surface nothing).
    let c = constraint_of_quad(mesh, q)?;
    Some(if mesh.constraint(c).kind == ConstraintKind::Boundary { Beyond::Boundary(c) } else { Beyond::Tets(c) })
}

/// A hex other than `except` with a face on the nodes of `q`, if there is one.
pub(crate) fn hex_with_face(mesh: &Mesh, q: [NodeId; 4], except: Option<HexId>) -> Option<HexId> {
    let key = quad_key(q);
    mesh.star(q[0]).iter().filter(|e| e.kind() == ElemKind::Hex).map(|e| e.slot()).find(|&g| {
        Some(g) != except && {
            let v = mesh.hex(g).v;
            HEX_FACES.iter().any(|f| quad_key(f.map(|i| v[i])) == key)
        }
    })
}

/// The quad constraint on the nodes of `q`, whichever its diagonal.
fn constraint_of_quad(mesh: &Mesh, q: [NodeId; 4]) -> Option<ConstraintId> {
    let key = quad_key(q);
    [Diagonal::D02, Diagonal::D13].into_iter().flat_map(|d| d.triangles(q)).find_map(|t| {
        mesh.constraint_of_triangle(t).filter(|&c| match mesh.constraint(c).face {
            Face::Quad(cq) => quad_key(cq) == key,
            Face::Tri(_) => false,
        })
    })
}

/// Splits pyramid `p` back into its two tets (on its base's `0-2` split) and constrains its base
/// again, as the input face it is (kind `Boundary`, the input's orientation) or as a front quad:
/// the quad faces tets once more and needs a pyramid, and the mesh is as valid as before.
/// Returns the base's constraint.
pub fn pyramid_to_tets(mesh: &mut Mesh, p: PyramidId) -> Result<ConstraintId, PyramidError> {
    let v = mesh.pyramid(p).v;
    let base = [v[0], v[1], v[2], v[3]];
    let key = quad_key(base);
    let input = mesh.boundary().and_then(|b| {
        b.faces.iter().find_map(|f| match *f {
            Face::Quad(q) if quad_key(q) == key => Some(q),
            _ => None,
        })
    });
    let cp = mesh.checkpoint();
    let built = (|| -> Result<ConstraintId, MeshError> {
        mesh.remove_pyramid(p)?;
        mesh.add_tet([v[0], v[1], v[2], v[4]])?;
        mesh.add_tet([v[0], v[2], v[3], v[4]])?;
        let (face, kind) = match input {
            Some(q) => (q, ConstraintKind::Boundary),
            None => (base, ConstraintKind::Front),
        };
        let diagonal = if (face[0] == v[0] || face[0] == v[2]) && (face[2] == v[0] || face[2] == v[2]) {
            Diagonal::D02
        } else {
            Diagonal::D13
        };
        Ok(mesh.add_constraint(ConstrainedFace { face: Face::Quad(face), diagonal, kind }))
    })();
    match built {
        Ok(c) => {
            mesh.commit(cp);
            Ok(c)
        }
        Err(_) => {
            mesh.rollback(cp);
            Err(PyramidError::CannotDissolve(p))
        }
    }
}
