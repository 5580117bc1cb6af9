//! The planes a pinned node is held to.
//!
//! A node is pinned ([`NodeTag::Pinned`](crate::NodeTag::Pinned)) because a hex face at it must stay planar: the two
//! elements on that face split it on different diagonals, and only a planar face holds their
//! volumes together. The node need not stay where it is for that, only on the plane of each such
//! face. Which faces those are is read off the mesh (every planar hex face at the node, a superset
//! of the faces it was pinned for), so nothing here can go stale when a change is rolled back.

use super::{ElemKind, Mesh, NodeId, HEX_FACES};
use crate::geom::quad_is_planar;
use glam::DVec3;

/// Below this squared length a plane normal, once the normals before it are taken out, adds no
/// freedom of its own (the planes are parallel or meet in a line already held).
const DEPENDENT: f64 = 1e-12;

/// The planar hex faces at a node and, for each, the plane through its other three nodes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HeldPlanes {
    /// The faces, as the hexes have them.
    pub faces: Vec<[NodeId; 4]>,
    /// Unit normal and a point of the plane through each face's other three nodes, in the
    /// order of `faces`.
    planes: Vec<(DVec3, DVec3)>,
    /// Whether a planar face's other three nodes are on one line (no plane through them): the
    /// node is then held where it is.
    degenerate: bool,
}

impl HeldPlanes {
    /// The planar hex faces at node `n` other than those in `except` (compared as node sets), with
    /// their planes. Empty for a node with no hex.
    pub fn at(mesh: &Mesh, n: NodeId, except: &[[NodeId; 4]]) -> HeldPlanes {
        let same = |a: &[NodeId; 4], b: &[NodeId; 4]| a.iter().all(|x| b.contains(x));
        let mut held = HeldPlanes::default();
        for e in mesh.star(n) {
            if e.kind() != ElemKind::Hex {
                continue;
            }
            let v = mesh.hex(e.slot()).v;
            for f in HEX_FACES {
                let face = f.map(|i| v[i]);
                if !face.contains(&n)
                    || except.iter().any(|x| same(x, &face))
                    || held.faces.iter().any(|g| same(g, &face))
                    || !quad_is_planar(face.map(|m| mesh.pos(m)))
                {
                    continue;
                }
                // The face's other three nodes, in order (the node is one of the four).
                let mut others = [DVec3::ZERO; 3];
                let mut k = 0;
                for &m in &face {
                    if m != n && k < 3 {
                        others[k] = mesh.pos(m);
                        k += 1;
                    }
                }
                held.faces.push(face);
                match (others[1] - others[0]).cross(others[2] - others[0]).try_normalize() {
                    Some(normal) => held.planes.push((normal, others[0])),
                    None => held.degenerate = true,
                }
            }
        }
        held
    }

    /// How many directions the planes take away (0 to 3): with 3 the node cannot move (nor where
    /// a held face has no plane through its other three nodes).
    pub fn rank(&self) -> usize {
        if self.degenerate {
            return 3;
        }
        let mut basis: Vec<DVec3> = Vec::with_capacity(3);
        for &(n, _) in &self.planes {
            let v = basis.iter().fold(n, |v, e| v - *e * v.dot(*e));
            if v.length_squared() > DEPENDENT {
                basis.push(v.normalize());
            }
        }
        basis.len()
    }

    /// The point nearest `p` on every held plane and, if given, on the plane `extra` (unit
    /// normal, a point of it): the orthogonal projection onto their intersection. `None` where a
    /// plane adds no direction of its own and `p`'s projection is off it by more than `tolerance`
    /// (the planes have no common point near it), or where the node is held where it is (a
    /// degenerate face, see [`HeldPlanes::rank`]).
    pub fn nearest(&self, p: DVec3, extra: Option<(DVec3, DVec3)>, tolerance: f64) -> Option<DVec3> {
        if self.degenerate {
            return None;
        }
        let mut basis: Vec<DVec3> = Vec::with_capacity(3);
        let mut t = p;
        for &(n, on) in self.planes.iter().chain(extra.iter()) {
            let v = basis.iter().fold(n, |v, e| v - *e * v.dot(*e));
            // (`n . t - n . on` rather than `n . (t - on)`: the meshes made with it are the
            // ones measured; it loses about 1e-16 of the distance from the origin, which only
            // refuses moves, never lets a face warp, since `hold` checks every face after.)
            let off = n.dot(t) - n.dot(on);
            if v.length_squared() <= DEPENDENT {
                if off.abs() > tolerance {
                    return None;
                }
                continue;
            }
            let e = v.normalize();
            // Along `e`, orthogonal to the planes already met, so they stay met.
            t -= e * (off / n.dot(e));
            basis.push(e);
        }
        Some(t)
    }

    /// Whether every held face is still planar ([`quad_is_planar`]).
    pub fn hold(&self, mesh: &Mesh) -> bool {
        self.faces.iter().all(|f| quad_is_planar(f.map(|m| mesh.pos(m))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Planes given as (unit normal, offset from the origin).
    fn held(planes: &[(DVec3, f64)]) -> HeldPlanes {
        HeldPlanes { faces: Vec::new(), planes: planes.iter().map(|&(n, d)| (n, n * d)).collect(), degenerate: false }
    }

    fn plane(n: DVec3, d: f64) -> (DVec3, DVec3) {
        (n, n * d)
    }

    #[test]
    fn the_nearest_point_on_one_two_and_three_planes() {
        let p = DVec3::new(0.3, 0.4, 0.5);
        let z1 = (DVec3::Z, 1.0);
        let x2 = (DVec3::X, 2.0);
        assert_eq!(held(&[z1]).nearest(p, None, 1e-12), Some(DVec3::new(0.3, 0.4, 1.0)));
        assert_eq!(held(&[z1]).nearest(p, Some(plane(DVec3::X, 2.0)), 1e-12), Some(DVec3::new(2.0, 0.4, 1.0)));
        assert_eq!(held(&[z1, x2]).nearest(p, Some(plane(DVec3::Y, 0.0)), 1e-12), Some(DVec3::new(2.0, 0.0, 1.0)));
        // A slanted plane through the line x = 2, z = 1 changes nothing on it.
        let s = DVec3::new(1.0, 0.0, 1.0).normalize();
        let q = held(&[z1, x2]).nearest(p, Some((s, DVec3::new(2.0, 0.0, 1.0))), 1e-12).unwrap();
        assert!((q - DVec3::new(2.0, 0.4, 1.0)).length() < 1e-12);
        // Oblique planes: z = 0 and x + z = 1 meet in the line x = 1, z = 0; from (0, 0, 5) the
        // nearest point on it is (1, 0, 0).
        let q = held(&[(DVec3::Z, 0.0)])
            .nearest(DVec3::new(0.0, 0.0, 5.0), Some((s, DVec3::new(1.0, 0.0, 0.0))), 1e-12)
            .unwrap();
        assert!((q - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-12, "{q}");
        // The same far from the origin.
        let far = DVec3::splat(1e6);
        let q = HeldPlanes { faces: Vec::new(), planes: vec![(DVec3::Z, far)], degenerate: false }
            .nearest(far + DVec3::new(0.0, 0.0, 5.0), Some((s, far + DVec3::new(1.0, 0.0, 0.0))), 1e-12)
            .unwrap();
        assert!((q - far - DVec3::new(1.0, 0.0, 0.0)).length() < 1e-9, "{}", q - far);
        assert_eq!(held(&[z1, x2, (DVec3::Y, 0.0)]).rank(), 3);
        assert_eq!(held(&[z1, z1]).rank(), 1, "the same plane twice takes one direction");
    }

    #[test]
    fn parallel_planes_apart_have_no_common_point() {
        let p = DVec3::ZERO;
        assert_eq!(held(&[(DVec3::Z, 1.0)]).nearest(p, Some(plane(DVec3::Z, 2.0)), 1e-9), None);
        assert_eq!(held(&[(DVec3::Z, 1.0)]).nearest(p, Some(plane(-DVec3::Z, -1.0)), 1e-9), Some(DVec3::Z));
    }
}
