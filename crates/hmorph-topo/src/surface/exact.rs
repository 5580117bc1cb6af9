//! Exact predicates on triangles and segments, built only on [`crate::geom::orient3d`].
//!
//! Every test here is exact (no tolerance): it decides on the floating-point coordinates as given.
//! Sets are closed: touching counts as intersecting.

use crate::geom::orient3d;
use glam::DVec3;

/// Four exactly representable, affinely independent points. A plane cannot contain all four, so
/// one of them is always off the plane of a non-degenerate triangle.
const REF: [DVec3; 4] = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];

/// True when `a`, `b`, `c` are exactly collinear (the triangle has zero area).
///
/// A non-degenerate triangle spans one plane, which cannot contain all four `REF` points, so
/// the triangle is degenerate exactly when `orient3d(a, b, c, r)` vanishes for every `r` in `REF`.
pub fn collinear(a: DVec3, b: DVec3, c: DVec3) -> bool {
    REF.iter().all(|&r| orient3d(a, b, c, r) == 0.0)
}

/// A point off the plane of the non-degenerate triangle `(a, b, c)`.
fn off_plane(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    REF.iter().copied().find(|&r| orient3d(a, b, c, r) != 0.0).unwrap_or(DVec3::ZERO)
}

/// The plane's 2D orientation of `(u, v, w)`, all in the plane, seen from the side of `x` (a point
/// off the plane): the same sign for every triple of that plane and the same `x`.
#[inline]
fn o2(u: DVec3, v: DVec3, w: DVec3, x: DVec3) -> f64 {
    orient3d(u, v, w, x)
}

#[inline]
fn sgn(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// For collinear `c`, `d`, `p`: is `p` on the closed segment `c-d`? (Coordinate bounds suffice for
/// collinear points.)
fn on_segment(c: DVec3, d: DVec3, p: DVec3) -> bool {
    (0..3).all(|i| p[i] >= c[i].min(d[i]) && p[i] <= c[i].max(d[i]))
}

/// Closed segment-segment test for four coplanar points, `x` off their plane.
fn seg_seg_2d(a: DVec3, b: DVec3, c: DVec3, d: DVec3, x: DVec3) -> bool {
    let d1 = sgn(o2(c, d, a, x));
    let d2 = sgn(o2(c, d, b, x));
    let d3 = sgn(o2(a, b, c, x));
    let d4 = sgn(o2(a, b, d, x));
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && on_segment(c, d, a))
        || (d2 == 0 && on_segment(c, d, b))
        || (d3 == 0 && on_segment(a, b, c))
        || (d4 == 0 && on_segment(a, b, d))
}

/// Closed point-in-triangle test for a point `p` in the plane of the non-degenerate `(a, b, c)`.
fn point_in_tri_2d(p: DVec3, a: DVec3, b: DVec3, c: DVec3, x: DVec3) -> bool {
    let s = [sgn(o2(a, b, p, x)), sgn(o2(b, c, p, x)), sgn(o2(c, a, p, x))];
    s.iter().all(|&v| v >= 0) || s.iter().all(|&v| v <= 0)
}

/// Does the closed segment `a-b` meet the closed non-degenerate triangle `t`?
pub fn segment_meets_triangle(a: DVec3, b: DVec3, t: [DVec3; 3]) -> bool {
    let [p, q, r] = t;
    let sa = sgn(orient3d(p, q, r, a));
    let sb = sgn(orient3d(p, q, r, b));
    if sa * sb > 0 {
        return false;
    }
    if sa == 0 && sb == 0 {
        // Coplanar: the segment meets the triangle iff an endpoint is inside or it crosses an edge.
        let x = off_plane(p, q, r);
        return point_in_tri_2d(a, p, q, r, x)
            || point_in_tri_2d(b, p, q, r, x)
            || seg_seg_2d(a, b, p, q, x)
            || seg_seg_2d(a, b, q, r, x)
            || seg_seg_2d(a, b, r, p, x);
    }
    if sa == 0 || sb == 0 {
        // Only the endpoint on the plane can be common.
        let e = if sa == 0 { a } else { b };
        return point_in_tri_2d(e, p, q, r, off_plane(p, q, r));
    }
    // The segment crosses the plane at an interior point: it is inside the closed triangle when
    // the segment's line passes on the same side of (or through) all three edges.
    let s = [sgn(orient3d(a, b, p, q)), sgn(orient3d(a, b, q, r)), sgn(orient3d(a, b, r, p))];
    s.iter().all(|&v| v >= 0) || s.iter().all(|&v| v <= 0)
}

/// Do the closed non-degenerate triangles `t1` and `t2` intersect?
///
/// Two closed triangles meet iff an edge of one meets the other: their intersection, when not
/// empty, is a convex set whose extreme points lie on the boundary of one of them.
pub fn triangles_intersect(t1: [DVec3; 3], t2: [DVec3; 3]) -> bool {
    // Quick reject: one triangle strictly on one side of the other's plane.
    let side = |t: [DVec3; 3], u: [DVec3; 3]| {
        let s: [i8; 3] = [0, 1, 2].map(|i| sgn(orient3d(t[0], t[1], t[2], u[i])));
        (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0)
    };
    if side(t1, t2) || side(t2, t1) {
        return false;
    }
    (0..3).any(|i| segment_meets_triangle(t1[i], t1[(i + 1) % 3], t2))
        || (0..3).any(|i| segment_meets_triangle(t2[i], t2[(i + 1) % 3], t1))
}

/// Do two triangles that share exactly the edge `u-v` overlap beyond it? `w1` and `w2` are their
/// third nodes. Triangles in different planes meet only on the common edge; coplanar ones fold
/// onto each other exactly when `w1` and `w2` are on the same side of the edge's line.
pub fn edge_neighbours_overlap(u: DVec3, v: DVec3, w1: DVec3, w2: DVec3) -> bool {
    if orient3d(u, v, w1, w2) != 0.0 {
        return false;
    }
    let x = off_plane(u, v, w1);
    sgn(o2(u, v, w1, x)) * sgn(o2(u, v, w2, x)) > 0
}

/// Do two triangles that share exactly the node `u` meet anywhere else? `(a1, b1)` and `(a2, b2)`
/// are their other nodes. Their intersection is a convex set containing `u`; it is more than `u`
/// iff the edge opposite `u` in one triangle meets the other triangle.
pub fn node_neighbours_overlap(u: DVec3, a1: DVec3, b1: DVec3, a2: DVec3, b2: DVec3) -> bool {
    segment_meets_triangle(a1, b1, [u, a2, b2]) || segment_meets_triangle(a2, b2, [u, a1, b1])
}

/// How the segment `p-q` passes the closed triangle `t`, for ray casting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Crossing {
    /// No common point.
    Miss,
    /// The segment crosses the triangle's interior transversally.
    Hit,
    /// The segment touches an edge or node, lies in the plane, or ends on it: choose another ray.
    Degenerate,
}

/// Classify the segment `p-q` against the triangle `t`, where `p` is known not to lie on `t`.
pub fn ray_crossing(p: DVec3, q: DVec3, t: [DVec3; 3]) -> Crossing {
    let [a, b, c] = t;
    let sp = sgn(orient3d(a, b, c, p));
    let sq = sgn(orient3d(a, b, c, q));
    if sq == 0 {
        return if sp == 0 {
            // In the plane: the ray may run along the triangle.
            if segment_meets_triangle(p, q, t) {
                Crossing::Degenerate
            } else {
                Crossing::Miss
            }
        } else if segment_meets_triangle(p, q, t) {
            Crossing::Degenerate
        } else {
            Crossing::Miss
        };
    }
    if sp == 0 {
        // p is on the plane but not on the triangle: the segment leaves the plane at once.
        return Crossing::Miss;
    }
    if sp == sq {
        return Crossing::Miss;
    }
    let s = [sgn(orient3d(p, q, a, b)), sgn(orient3d(p, q, b, c)), sgn(orient3d(p, q, c, a))];
    if s.iter().all(|&v| v > 0) || s.iter().all(|&v| v < 0) {
        Crossing::Hit
    } else if s.iter().all(|&v| v >= 0) || s.iter().all(|&v| v <= 0) {
        Crossing::Degenerate
    } else {
        Crossing::Miss
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    #[test]
    fn collinear_exact() {
        let a = v(0.1, 0.2, 0.3);
        // Exact doublings and quadruplings of a: exactly collinear with the origin and a.
        assert!(collinear(DVec3::ZERO, a, a * 4.0));
        assert!(collinear(a, a * 2.0, a * 4.0));
        // Off the line by a tiny but non-zero amount.
        assert!(!collinear(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 1e-300, 0.0)));
        assert!(collinear(v(5.0, 5.0, 5.0), v(5.0, 5.0, 5.0), v(1.0, 2.0, 3.0)));
    }

    #[test]
    fn triangle_pairs() {
        let t = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        // Piercing.
        let s = [v(0.2, 0.2, -1.0), v(0.2, 0.2, 1.0), v(0.3, 0.3, 1.0)];
        assert!(triangles_intersect(t, s));
        // Above.
        let s = [v(0.2, 0.2, 0.1), v(0.2, 0.4, 1.0), v(0.3, 0.3, 1.0)];
        assert!(!triangles_intersect(t, s));
        // Touching at a vertex of s on t's interior.
        let s = [v(0.2, 0.2, 0.0), v(0.2, 0.4, 1.0), v(0.3, 0.3, 1.0)];
        assert!(triangles_intersect(t, s));
        // Coplanar, overlapping, and coplanar, apart.
        let s = [v(0.1, 0.1, 0.0), v(2.0, 0.1, 0.0), v(0.1, 2.0, 0.0)];
        assert!(triangles_intersect(t, s));
        let s = [v(1.0, 1.0, 0.0), v(2.0, 1.0, 0.0), v(1.0, 2.0, 0.0)];
        assert!(!triangles_intersect(t, s));
        // Coplanar, one inside the other.
        let s = [v(0.1, 0.1, 0.0), v(0.2, 0.1, 0.0), v(0.1, 0.2, 0.0)];
        assert!(triangles_intersect(t, s));
    }

    #[test]
    fn neighbours() {
        let (u, w) = (v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0));
        // A fold across edge u-w: both third nodes on +y side, coplanar.
        assert!(edge_neighbours_overlap(u, w, v(0.5, 1.0, 0.0), v(0.2, 0.5, 0.0)));
        assert!(!edge_neighbours_overlap(u, w, v(0.5, 1.0, 0.0), v(0.2, -0.5, 0.0)));
        assert!(!edge_neighbours_overlap(u, w, v(0.5, 1.0, 0.0), v(0.2, 0.5, 0.1)));
        // Sharing a node: apart, then one poking through the other.
        assert!(!node_neighbours_overlap(u, v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(-1.0, 0.0, 0.0), v(0.0, -1.0, 0.0)));
        assert!(node_neighbours_overlap(u, v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.5, 0.5, -1.0), v(0.5, 0.5, 1.0)));
    }

    #[test]
    fn rays() {
        let t = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let p = v(0.2, 0.2, -1.0);
        assert_eq!(ray_crossing(p, v(0.2, 0.2, 5.0), t), Crossing::Hit);
        assert_eq!(ray_crossing(p, v(0.2, 0.2, -5.0), t), Crossing::Miss);
        assert_eq!(ray_crossing(v(0.0, 0.0, -1.0), v(0.0, 0.0, 1.0), t), Crossing::Degenerate);
        assert_eq!(ray_crossing(v(0.5, 0.0, -1.0), v(0.5, 0.0, 1.0), t), Crossing::Degenerate);
    }
}
