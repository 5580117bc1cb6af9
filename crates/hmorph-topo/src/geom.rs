//! Exact predicates and the small geometric helpers every stage shares.
//!
//! # Sign policy
//! hmorph's orientation sign follows VTK's node order (see the crate documentation): [`orient3d`]
//! is positive for a positively oriented tet. Shewchuk's predicates (crate `robust`) use the
//! opposite sign, so the wrappers here negate them; nothing else in hmorph calls `robust` directly.
//!
//! - **Coplanar** (`orient3d == 0`, exactly): a degenerate tet. It is never valid; every
//!   transformation must refuse to create one, and the validator reports it as not positive.
//! - **Cospherical** (`insphere == 0`, exactly): the point is on the circumsphere, which counts as
//!   *not inside*. A Delaunay cavity therefore never grows across a cospherical face, so insertion
//!   always terminates with a valid (if not unique) Delaunay mesh; no symbolic perturbation is needed.

use glam::DVec3;
use robust::Coord3D;

#[inline]
fn c(p: DVec3) -> Coord3D<f64> {
    Coord3D { x: p.x, y: p.y, z: p.z }
}

/// Exact orientation of the tet `(a, b, c, d)`: positive when `d` lies on the side that the
/// right-hand normal of `(a, b, c)` points to, zero exactly when the four points are coplanar.
/// The magnitude is approximately six times the signed volume; only the sign is exact.
#[inline]
pub fn orient3d(a: DVec3, b: DVec3, c_: DVec3, d: DVec3) -> f64 {
    // Shewchuk's floating-point filter first, the same arithmetic as `robust`'s own first stage
    // (so the value returned is the same to the bit): it decides nearly every call.
    let (value, errbound) = orient3d_filter(a, b, c_, d);
    if value > errbound || -value > errbound {
        return value;
    }
    // Where the filter cannot tell, the points are often exactly degenerate in a way plain
    // comparisons see: all four in an axis plane, or three on an axis-parallel line (the planar
    // faces and lattice nodes of CAD parts and generated surfaces). For each `robust` would run
    // its whole adaptive expansion only to find zero (most of the surface check's time on a
    // 100,000-quad cube).
    if exactly_degenerate(a, b, c_, d) {
        return 0.0;
    }
    -robust::orient3d(c(a), c(b), c(c_), c(d))
}

/// The floating-point filter stage of [`orient3d`]: its value and a bound on how far the exact
/// value can be from it (Shewchuk's, for any input). Where `|value| > bound` the sign is the
/// exact one and `value` is what `orient3d` returns; in any case the exact value lies within
/// `value ± bound`, which callers that need more than a sign (a bound along a segment) use.
#[inline]
pub fn orient3d_filter(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> (f64, f64) {
    let (adx, bdx, cdx) = (a.x - d.x, b.x - d.x, c.x - d.x);
    let (ady, bdy, cdy) = (a.y - d.y, b.y - d.y, c.y - d.y);
    let (adz, bdz, cdz) = (a.z - d.z, b.z - d.z, c.z - d.z);
    let (bdxcdy, cdxbdy) = (bdx * cdy, cdx * bdy);
    let (cdxady, adxcdy) = (cdx * ady, adx * cdy);
    let (adxbdy, bdxady) = (adx * bdy, bdx * ady);
    let det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * adz.abs()
        + (cdxady.abs() + adxcdy.abs()) * bdz.abs()
        + (adxbdy.abs() + bdxady.abs()) * cdz.abs();
    // `orient3d` is `-det` (the right-hand normal convention above).
    (-det, O3D_ERRBOUND_A * permanent)
}

/// Shewchuk's error bound of the filter stage of orient3d, `(7 + 56 eps) eps` with eps = 2^-53.
const O3D_ERRBOUND_A: f64 = (7.0 + 56.0 * (f64::EPSILON / 2.0)) * (f64::EPSILON / 2.0);

/// Four points that are coplanar for a reason comparisons show: one coordinate shared by all
/// four, or three of them sharing two coordinates (on one axis-parallel line, or coincident).
#[inline]
fn exactly_degenerate(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> bool {
    if same(a.x, b.x, c.x, d.x) || same(a.y, b.y, c.y, d.y) || same(a.z, b.z, c.z, d.z) {
        return true;
    }
    let on_axis_line = |p: DVec3, q: DVec3, r: DVec3| {
        // At least two of the three coordinates shared.
        let shared = [p.x == q.x && q.x == r.x, p.y == q.y && q.y == r.y, p.z == q.z && q.z == r.z];
        shared.iter().filter(|&&s| s).count() >= 2
    };
    on_axis_line(a, b, c) || on_axis_line(a, b, d) || on_axis_line(a, c, d) || on_axis_line(b, c, d)
}

#[inline(always)]
fn same(a: f64, b: f64, c: f64, d: f64) -> bool {
    a == b && b == c && c == d
}

/// Whether the tet `(a, b, c, d)` is positively oriented, exactly. False for coplanar points and
/// for any non-finite coordinate.
#[inline]
pub fn is_positive(a: DVec3, b: DVec3, c_: DVec3, d: DVec3) -> bool {
    orient3d(a, b, c_, d) > 0.0
}

/// Exact in-sphere test: positive when `e` lies strictly inside the circumsphere of the tet
/// `(a, b, c, d)`, zero when on it, negative outside. The tet must be positively oriented
/// ([`orient3d`] `> 0`); for a negative one the sign is reversed.
#[inline]
pub fn insphere(a: DVec3, b: DVec3, c_: DVec3, d: DVec3, e: DVec3) -> f64 {
    -robust::insphere(c(a), c(b), c(c_), c(d), c(e))
}

/// Signed volume of the tet `(a, b, c, d)` in floating point (positive for VTK order).
#[inline]
pub fn tet_volume(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    (b - a).cross(c - a).dot(d - a) / 6.0
}

/// Right-hand normal of the triangle `(a, b, c)`, of length twice its area.
#[inline]
pub fn triangle_area_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// Unit right-hand normal of the triangle `(a, b, c)`; zero for a degenerate triangle.
#[inline]
pub fn triangle_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    triangle_area_normal(a, b, c).normalize_or_zero()
}

/// Area of the triangle `(a, b, c)`.
#[inline]
pub fn triangle_area(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    0.5 * triangle_area_normal(a, b, c).length()
}

/// Which diagonal splits a quad `(0, 1, 2, 3)` into two triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Diagonal {
    /// Diagonal `0-2`: triangles `(0, 1, 2)` and `(0, 2, 3)`.
    D02,
    /// Diagonal `1-3`: triangles `(0, 1, 3)` and `(1, 2, 3)`.
    D13,
}

impl Diagonal {
    /// The other diagonal.
    pub fn flipped(self) -> Diagonal {
        match self {
            Diagonal::D02 => Diagonal::D13,
            Diagonal::D13 => Diagonal::D02,
        }
    }

    /// The two corners of quad `q` this diagonal joins, in quad order.
    pub fn ends<T: Copy>(self, q: [T; 4]) -> [T; 2] {
        match self {
            Diagonal::D02 => [q[0], q[2]],
            Diagonal::D13 => [q[1], q[3]],
        }
    }

    /// The two triangles of the quad `q` split on this diagonal, each oriented like the quad.
    pub fn triangles<T: Copy>(self, q: [T; 4]) -> [[T; 3]; 2] {
        match self {
            Diagonal::D02 => [[q[0], q[1], q[2]], [q[0], q[2], q[3]]],
            Diagonal::D13 => [[q[0], q[1], q[3]], [q[1], q[2], q[3]]],
        }
    }
}

/// Normal of a quad as the paper defines it (3.5): the mean of the unit normals of its two
/// triangles on diagonal `d`, normalised. Right-hand with respect to the quad's node order.
pub fn quad_normal(q: [DVec3; 4], d: Diagonal) -> DVec3 {
    let [t0, t1] = d.triangles(q);
    (triangle_normal(t0[0], t0[1], t0[2]) + triangle_normal(t1[0], t1[1], t1[2])).normalize_or_zero()
}

/// Unit normal of a quad from the cross product of its diagonals, `(q2 - q0) x (q3 - q1)`, zero
/// if degenerate: right-hand with respect to the node order, and one normal whichever diagonal
/// splits the quad.
pub fn quad_diagonal_normal(q: [DVec3; 4]) -> DVec3 {
    (q[2] - q[0]).cross(q[3] - q[1]).normalize_or_zero()
}

/// Largest `|orient3d|` of a quad counted as planar by [`quad_is_planar`], relative to its mean
/// edge cubed: the sliver between its two splits (`|orient3d| / 6`) is then some 1e-13 of a hex,
/// far below the validator's 1e-9 of the volume even summed over many such faces.
pub const PLANAR_TOLERANCE: f64 = 1e-12;

/// Whether the quad's four points are coplanar to [`PLANAR_TOLERANCE`], so that its two splits
/// enclose the same volume to within rounding. A quad whose sides disagree on the diagonal must
/// be planar in this sense (and stay so: its movable nodes are pinned).
pub fn quad_is_planar(q: [DVec3; 4]) -> bool {
    let e = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).sum::<f64>() / 4.0;
    orient3d(q[0], q[1], q[2], q[3]).abs() <= PLANAR_TOLERANCE * e * e * e
}

/// Relative warp below which an input quad counts as planar for its diagonal: `|orient3d|` (six
/// times the volume of the tet of its four nodes) at most this times the cube of its longest
/// edge.
pub const PLANAR_WARP: f64 = 1e-10;

/// Whether an input quad's diagonal is free: exactly coplanar, or so nearly that either split
/// encloses the same volume to within [`PLANAR_WARP`] of its size cubed (far below what any
/// volume check can see). A quad that is not keeps its `0-2` split everywhere: the volume the
/// surface encloses is defined on it (docs/tetmesh.md, "Warped quads and the enclosed volume").
pub fn quad_diagonal_is_free(q: [DVec3; 4]) -> bool {
    let o = orient3d(q[0], q[1], q[2], q[3]);
    if o == 0.0 {
        return true;
    }
    let l = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).fold(0.0, f64::max);
    o.abs() <= PLANAR_WARP * l * l * l
}

/// Area of a quad as the sum of its two triangles on diagonal `d`.
pub fn quad_area(q: [DVec3; 4], d: Diagonal) -> f64 {
    let [t0, t1] = d.triangles(q);
    triangle_area(t0[0], t0[1], t0[2]) + triangle_area(t1[0], t1[1], t1[2])
}

/// The angle alpha between two adjacent fronts at their common edge (paper, eq. 1), in `[0, 2pi)`.
///
/// `n` and `n_adj` are the unit *inward* normals of the current and the adjacent front; `e` is the
/// common edge's vector, oriented counterclockwise about `n` (that is, in the order in which the
/// current front's nodes have `n` as right-hand normal). Alpha is the angle measured through the
/// volume still to be meshed: `pi` for coplanar fronts, `pi/2` at a convex right-angled corner,
/// `3pi/2` at a concave one.
pub fn front_alpha(n: DVec3, n_adj: DVec3, e: DVec3) -> f64 {
    let a = (-n.dot(n_adj)).clamp(-1.0, 1.0).acos();
    if e.dot(n.cross(n_adj)) < 0.0 {
        a
    } else {
        std::f64::consts::TAU - a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const O: DVec3 = DVec3::ZERO;
    const X: DVec3 = DVec3::X;
    const Y: DVec3 = DVec3::Y;
    const Z: DVec3 = DVec3::Z;

    /// The filter and the degenerate shortcuts give exactly what the adaptive predicate gives:
    /// the same sign everywhere, zero for four points sharing a coordinate or three on an
    /// axis-parallel line, and the same value to the bit where the filter decides.
    #[test]
    fn axis_planes_are_exactly_coplanar() {
        // A small deterministic generator (xorshift): coordinates on a coarse lattice, so that
        // shared coordinates and exact coplanarity off the axis planes both occur.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 5) as f64 * 0.1 - 0.2
        };
        let (mut zeros, mut shortcut) = (0, 0);
        for _ in 0..20_000 {
            let p: [DVec3; 4] = std::array::from_fn(|_| DVec3::new(next(), next(), next()));
            let exact = -robust::orient3d(c(p[0]), c(p[1]), c(p[2]), c(p[3]));
            let ours = orient3d(p[0], p[1], p[2], p[3]);
            assert!(ours == 0.0 || ours.to_bits() == exact.to_bits(), "{p:?}: {ours} against {exact}");
            assert_eq!(ours.signum() * f64::from(ours != 0.0), exact.signum() * f64::from(exact != 0.0), "{p:?}");
            zeros += usize::from(exact == 0.0);
            shortcut += usize::from((0..3).any(|k| p.iter().all(|q| q[k] == p[0][k])));
        }
        assert!(shortcut > 50 && zeros > shortcut, "the draw must exercise both kinds: {shortcut} {zeros}");
    }

    #[test]
    fn orientation_follows_vtk_order() {
        assert!(orient3d(O, X, Y, Z) > 0.0);
        assert!(orient3d(O, Y, X, Z) < 0.0);
        assert_eq!(orient3d(O, X, Y, X + Y), 0.0);
        assert!((tet_volume(O, X, Y, Z) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn orientation_is_exact_near_degeneracy() {
        // d is off the plane z = 0 by one ulp of 1.0: a float determinant may round it away.
        let d = DVec3::new(0.5, 0.5, f64::EPSILON * 1e-3);
        assert!(orient3d(DVec3::new(0.1, 0.1, 0.0), DVec3::new(1e8, 0.3, 0.0), DVec3::new(0.2, 1e8, 0.0), d) > 0.0);
    }

    #[test]
    fn insphere_sign() {
        let c = DVec3::splat(0.25);
        assert!(insphere(O, X, Y, Z, c) > 0.0);
        assert!(insphere(O, X, Y, Z, DVec3::splat(2.0)) < 0.0);
        // (1,1,1) is on the circumsphere of the corner tet of the unit cube.
        assert_eq!(insphere(O, X, Y, Z, DVec3::ONE), 0.0);
    }

    #[test]
    fn quad_normal_and_area() {
        let q = [O, X, X + Y, Y];
        assert!((quad_normal(q, Diagonal::D02) - Z).length() < 1e-15);
        assert!((quad_normal(q, Diagonal::D13) - Z).length() < 1e-15);
        assert!((quad_area(q, Diagonal::D13) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn alpha_convex_flat_concave() {
        // Bottom front z = 0 with the volume above; e along -y is counterclockwise about +z at x = 0.
        let n = Z;
        let e = -Y;
        assert!((front_alpha(n, X, e) - PI / 2.0).abs() < 1e-12, "convex corner");
        assert!((front_alpha(n, Z, e) - PI).abs() < 1e-12, "flat");
        assert!((front_alpha(n, -X, e) - 3.0 * PI / 2.0).abs() < 1e-12, "concave corner");
    }
}
