//! Element quality: Verdict's metrics (Knupp, SAND2007-1751) and the paper's quad metric beta.
//!
//! The Verdict measures reproduce what the installed VTK (9.7.2, `vtkMeshQuality`) returns, including
//! its values for degenerate elements; `tests/verdict.rs` checks them against reference data that
//! `tools/verdict_reference.py` made with VTK. See `docs/quality.md` for each definition.
//!
//! Two Verdict conventions show up in the results and are kept on purpose, so that numbers can be
//! compared with ParaView/VTK directly:
//! - [`VERDICT_DBL_MAX`] (`1e30`) is Verdict's "undefined" value: a hex or tet with a collapsed
//!   edge has a scaled Jacobian of `1e30`, not `0`. Callers that rank elements must test for it
//!   (see [`is_verdict_undefined`]).
//! - Verdict normalises each element by the diagonal of its bounding box before its degeneracy
//!   tests, and compares scale-free quantities with `10 * f64::EPSILON` ([`VERDICT_DBL_MIN`]); the
//!   thresholds below therefore do not depend on the element's size.
//!
//! All functions are allocation-free, never panic, and take node coordinates in VTK order. With NaN
//! or infinite coordinates the result is unspecified (NaN or [`VERDICT_DBL_MAX`]), as in Verdict.

use crate::geom::{self, triangle_area_normal, triangle_normal};
use crate::volume::Cell;
use glam::DVec3;

/// Normalised triangle quality `4 sqrt(3) A / (l1^2 + l2^2 + l3^2)`: 1 for an equilateral
/// triangle, 0 for a degenerate one.
///
/// The paper's eq. 3 prints the denominator as a plain sum of lengths; that would not be
/// dimensionless nor 1 for the equilateral triangle, so the squares lost in the text are restored
/// (see `docs/quality.md`).
pub fn triangle_quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let s = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    if s == 0.0 {
        return 0.0;
    }
    4.0 * 3f64.sqrt() * 0.5 * triangle_area_normal(a, b, c).length() / s
}

/// The paper's quad metric beta (eq. 3): the worst [`triangle_quality`] of the four corner
/// triangles `(q[i-1], q[i], q[i+1])`, times the smaller of the dot products of the unit normals
/// of opposite corner triangles (1 for a planar quad, 0 when they stand at a right angle,
/// negative for a folded or reflex quad).
///
/// For a unit square beta is `sqrt(3)/2`, the quality of its right isosceles corner triangles.
pub fn quad_beta(q: &[DVec3; 4]) -> f64 {
    let corner = |i: usize| (q[(i + 3) % 4], q[i], q[(i + 1) % 4]);
    let mut worst = f64::INFINITY;
    let mut n = [DVec3::ZERO; 4];
    for (i, ni) in n.iter_mut().enumerate() {
        let (a, b, c) = corner(i);
        worst = worst.min(triangle_quality(a, b, c));
        *ni = triangle_normal(a, b, c);
    }
    worst * n[0].dot(n[2]).min(n[1].dot(n[3]))
}

/// Verdict's "undefined/huge" value (`VERDICT_DBL_MAX`): returned for degenerate elements by the
/// measures whose documentation says so, and the bound to which Verdict clamps every result.
pub const VERDICT_DBL_MAX: f64 = 1.0e30;

/// The degeneracy threshold of the installed Verdict, applied to quantities that have been made
/// scale-free by the element's bounding-box diagonal (squared edge lengths, volumes and Jacobians
/// over the cube of the diagonal, products of lengths). Fitted against VTK 9.7.2: the switch
/// between a finite scaled Jacobian and `1e30` lies at `10 * f64::EPSILON` to all printed digits.
pub const VERDICT_DBL_MIN: f64 = 10.0 * f64::EPSILON;

/// True when `v` is Verdict's "undefined" value [`VERDICT_DBL_MAX`] (or beyond, or NaN).
pub fn is_verdict_undefined(v: f64) -> bool {
    v.is_nan() || v.abs() >= VERDICT_DBL_MAX
}

// Verdict's cross and dot products, written out so that the operation order (and so the rounding)
// is Verdict's, not whatever a library version happens to use.
#[inline]
fn cross(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x)
}

#[inline]
fn dot(a: DVec3, b: DVec3) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

#[inline]
fn len_sq(a: DVec3) -> f64 {
    dot(a, a)
}

/// Verdict's `fix_range`: NaN becomes [`VERDICT_DBL_MAX`], everything is clamped to
/// `[-VERDICT_DBL_MAX, VERDICT_DBL_MAX]`.
#[inline]
fn fix_range(v: f64) -> f64 {
    if v.is_nan() {
        VERDICT_DBL_MAX
    } else {
        v.clamp(-VERDICT_DBL_MAX, VERDICT_DBL_MAX)
    }
}

/// Verdict's characteristic size of an element: the centre of its nodes and the diagonal of its
/// axis-aligned bounding box (`1` and the origin when the diagonal is below [`VERDICT_DBL_MIN`]).
fn elem_scaling(p: &[DVec3]) -> (DVec3, f64) {
    let mut lo = DVec3::splat(VERDICT_DBL_MAX);
    let mut hi = DVec3::splat(-VERDICT_DBL_MAX);
    let mut centre = DVec3::ZERO;
    for &q in p {
        lo = DVec3::new(lo.x.min(q.x), lo.y.min(q.y), lo.z.min(q.z));
        hi = DVec3::new(hi.x.max(q.x), hi.y.max(q.y), hi.z.max(q.z));
        centre += q;
    }
    centre /= p.len().max(1) as f64;
    let len = len_sq(hi - lo).sqrt();
    if len < VERDICT_DBL_MIN {
        (DVec3::ZERO, 1.0)
    } else {
        (centre, len)
    }
}

/// Verdict's tet scaled Jacobian (`vtkMeshQuality` tet `ScaledJacobian`).
///
/// The Jacobian at node 0, `(p3 - p0) . ((p0 - p2) x (p1 - p0))`, times `sqrt(2)`, divided by the
/// largest over the four nodes of the product of the three edge lengths at that node (or by
/// `|J|` if that is larger). `1` for the regular tet, `sqrt(2)/2` for the right-corner tet, `0`
/// for a flat one, negative when inverted; always in `[-1, 1]` otherwise.
///
/// Degenerate: a flat tet, or one with a single collapsed edge, gives `0` (the other nodes still
/// have non-zero length products). When even the largest length product, taken on the element
/// scaled to a unit bounding-box diagonal, is below [`VERDICT_DBL_MIN`] (every node has a
/// collapsed edge, e.g. two coincident pairs; or the whole element is smaller than about `2e-15`,
/// where Verdict stops rescaling), Verdict returns [`VERDICT_DBL_MAX`] and so does this function.
pub fn tet_scaled_jacobian(p: &[DVec3; 4]) -> f64 {
    let (_, s) = elem_scaling(p);
    let side0 = (p[1] - p[0]) / s;
    let side1 = (p[2] - p[1]) / s;
    let side2 = (p[0] - p[2]) / s;
    let side3 = (p[3] - p[0]) / s;
    let side4 = (p[3] - p[1]) / s;
    let side5 = (p[3] - p[2]) / s;
    let jacobi = dot(side3, cross(side2, side0));
    let (l0, l1, l2, l3, l4, l5) =
        (len_sq(side0), len_sq(side1), len_sq(side2), len_sq(side3), len_sq(side4), len_sq(side5));
    let products = [l0 * l2 * l3, l0 * l1 * l4, l1 * l2 * l5, l3 * l4 * l5];
    let mut largest = products[0];
    for &v in &products[1..] {
        if v > largest {
            largest = v;
        }
    }
    let mut length_product = largest.sqrt();
    if length_product < jacobi.abs() {
        length_product = jacobi.abs();
    }
    if length_product < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    std::f64::consts::SQRT_2 * jacobi / length_product
}

/// [`tet_scaled_jacobian`] without Verdict's rescaling to a unit bounding box: the same value up
/// to rounding (a few ulps) for every tet whose edges are not all tiny (`1e-100` or so) and
/// none collapsed, and `0.0` for a tet with a collapsed edge at every node (Verdict returns
/// `VERDICT_DBL_MAX` there). The measure is scale-invariant, so the rescaling only matters at the
/// edges of the floating-point range; without it, this is the one to evaluate many candidate
/// positions with (smoothing), and Verdict's the one to report.
#[inline]
pub fn tet_scaled_jacobian_unscaled(p: &[DVec3; 4]) -> f64 {
    let e0 = p[1] - p[0];
    let e1 = p[2] - p[1];
    let e2 = p[0] - p[2];
    let e3 = p[3] - p[0];
    let e4 = p[3] - p[1];
    let e5 = p[3] - p[2];
    let jacobi = dot(e3, cross(e2, e0));
    let (l0, l1, l2, l3, l4, l5) = (len_sq(e0), len_sq(e1), len_sq(e2), len_sq(e3), len_sq(e4), len_sq(e5));
    let largest = (l0 * l2 * l3).max(l0 * l1 * l4).max(l1 * l2 * l5).max(l3 * l4 * l5);
    let length_product = largest.sqrt().max(jacobi.abs());
    if length_product == 0.0 {
        return 0.0;
    }
    std::f64::consts::SQRT_2 * jacobi / length_product
}

/// The minimum and maximum dihedral angle of a tet, in degrees (the true ones: the angle between
/// the two faces at each of the six edges, measured inside the tet).
///
/// `acos(1/3) = 70.5288...` for all six angles of the regular tet. A flat tet with non-degenerate
/// faces has angles of exactly 0 and 180. Orientation does not matter (a mirrored tet has the
/// same angles).
///
/// Degenerate: when one of the four faces has zero area the angles are undefined and
/// `(0.0, 180.0)` is returned.
///
/// This is *not* what `vtkMeshQuality`'s tet `MinAngle` computes; see
/// [`tet_verdict_min_angle`] for that.
pub fn tet_dihedral_angles(p: &[DVec3; 4]) -> (f64, f64) {
    const EDGES: [(usize, usize, usize, usize); 6] =
        [(0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2), (1, 2, 0, 3), (1, 3, 0, 2), (2, 3, 0, 1)];
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for &(i, j, k, l) in &EDGES {
        let e = p[j] - p[i];
        // Both normals are perpendicular to the edge; the angle between them is the angle between
        // the two faces' in-face directions away from the edge, i.e. the dihedral angle.
        let n1 = cross(e, p[k] - p[i]);
        let n2 = cross(e, p[l] - p[i]);
        if len_sq(n1) == 0.0 || len_sq(n2) == 0.0 {
            return (0.0, 180.0);
        }
        let a = len_sq(cross(n1, n2)).sqrt().atan2(dot(n1, n2)).to_degrees();
        lo = lo.min(a);
        hi = hi.max(a);
    }
    (lo, hi)
}

/// Exactly what `vtkMeshQuality`'s tet `MinAngle` (Verdict `tet_minimum_angle`) returns, in degrees.
///
/// Verdict takes the angles between the normals `ab x bc`, `ab x ad`, `ad x cd`, `bc x cd` of the
/// four faces. Those normals are not consistently oriented, so for the edges `0-2` and `1-3` it
/// gets `180 - dihedral` instead of the dihedral: the result is
/// `min(t01, 180 - t02, t03, t12, 180 - t13, t23)` with `tij` the dihedral angle at edge `i-j`.
/// It equals the true minimum of [`tet_dihedral_angles`] for the regular tet and often
/// elsewhere, but not always (about a third of random tets differ).
///
/// Degenerate: a zero-area face makes a normal zero and an angle NaN, which Verdict turns into
/// [`VERDICT_DBL_MAX`] unless a later angle replaces it in its `a < b ? a : b` minimum; this
/// function reproduces that order. A flat tet with non-degenerate faces gives `0`.
pub fn tet_verdict_min_angle(p: &[DVec3; 4]) -> f64 {
    let ab = p[1] - p[0];
    let ad = p[3] - p[0];
    let bc = p[2] - p[1];
    let cd = p[3] - p[2];
    let abc = cross(ab, bc);
    let abd = cross(ab, ad);
    let acd = cross(ad, cd);
    let bcd = cross(bc, cd);
    let (nabc, nabd, nacd, nbcd) = (len_sq(abc).sqrt(), len_sq(abd).sqrt(), len_sq(acd).sqrt(), len_sq(bcd).sqrt());
    let angles = [
        (dot(abc, abd) / (nabc * nabd)).acos(),
        (dot(abc, acd) / (nabc * nacd)).acos(),
        (dot(abc, bcd) / (nabc * nbcd)).acos(),
        (dot(abd, acd) / (nabd * nacd)).acos(),
        (dot(abd, bcd) / (nabd * nbcd)).acos(),
        (dot(acd, bcd) / (nacd * nbcd)).acos(),
    ];
    let mut alpha = angles[0];
    for &a in &angles[1..] {
        // C's `alpha < a ? alpha : a`: a NaN alpha is replaced, a NaN `a` replaces.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(alpha < a) {
            alpha = a;
        }
    }
    fix_range(alpha * (180.0 / std::f64::consts::PI))
}

/// Circumradius over shortest edge of a tet (Shewchuk's radius-edge ratio; not a Verdict measure).
///
/// `sqrt(6)/4 = 0.6124` for the regular tet, the smallest possible value; unbounded for slivers
/// and flat tets. Orientation does not matter.
///
/// Degenerate: `f64::INFINITY` when the tet has zero volume (exactly, in floating point) or a
/// zero-length edge.
pub fn tet_radius_edge_ratio(p: &[DVec3; 4]) -> f64 {
    let a = p[1] - p[0];
    let b = p[2] - p[0];
    let c = p[3] - p[0];
    let det = dot(a, cross(b, c));
    let mut shortest = f64::INFINITY;
    for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        shortest = shortest.min(len_sq(p[j] - p[i]));
    }
    if det == 0.0 || shortest == 0.0 || !det.is_finite() {
        return f64::INFINITY;
    }
    // Circumcentre relative to p0: (|a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b)) / (2 det).
    let num = cross(b, c) * len_sq(a) + cross(c, a) * len_sq(b) + cross(a, b) * len_sq(c);
    let r = len_sq(num).sqrt() / (2.0 * det.abs());
    r / shortest.sqrt()
}

/// Verdict's tet radius ratio `CR / (3 IR)` (circumradius over three times the inradius;
/// `vtkMeshQuality` tet `RadiusRatio`): `1` for the regular tet, larger otherwise, the same for a
/// tet and its mirror image.
///
/// Degenerate: [`VERDICT_DBL_MAX`] when the volume over the cube of the bounding-box diagonal is
/// below [`VERDICT_DBL_MIN`] (flat or collapsed tets, and nearly flat ones).
pub fn tet_radius_ratio(p: &[DVec3; 4]) -> f64 {
    let (_, s) = elem_scaling(p);
    let side0 = (p[1] - p[0]) / s;
    let side1 = (p[2] - p[1]) / s;
    let side2 = (p[0] - p[2]) / s;
    let side3 = (p[3] - p[0]) / s;
    let side4 = (p[3] - p[1]) / s;
    let numerator =
        cross(side2, side0) * len_sq(side3) + cross(side3, side0) * len_sq(side2) + cross(side3, side2) * len_sq(side0);
    let area_sum = (len_sq(cross(side2, side0)).sqrt()
        + len_sq(cross(side3, side0)).sqrt()
        + len_sq(cross(side4, side1)).sqrt()
        + len_sq(cross(side3, side2)).sqrt())
        * 0.5;
    let volume = tet_volume(p) / (s * s * s);
    if volume.abs() < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    fix_range(len_sq(numerator).sqrt() * area_sum / (108.0 * volume * volume))
}

/// The 8 corners of a hex in VTK order with, for each, its three edge neighbours in the order
/// Verdict forms the corner Jacobian (right-handed for a positive hex).
const HEX_CORNERS: [[usize; 4]; 8] =
    [[0, 1, 3, 4], [1, 2, 0, 5], [2, 3, 1, 6], [3, 0, 2, 7], [4, 7, 5, 0], [5, 4, 6, 1], [6, 5, 7, 2], [7, 6, 4, 3]];

/// The hex's principal axes at its centre (Verdict's `calc_hex_efg` 1, 2, 3): each is the sum of
/// the four edges in one parametric direction, summed in Verdict's order.
fn hex_principal_axes(n: &[DVec3; 8]) -> [DVec3; 3] {
    let efg = |plus: [usize; 4], minus: [usize; 4]| {
        let mut v = n[plus[0]];
        v += n[plus[1]];
        v += n[plus[2]];
        v += n[plus[3]];
        v -= n[minus[0]];
        v -= n[minus[1]];
        v -= n[minus[2]];
        v -= n[minus[3]];
        v
    };
    [efg([1, 2, 5, 6], [0, 3, 4, 7]), efg([2, 3, 6, 7], [0, 1, 4, 5]), efg([4, 5, 6, 7], [0, 1, 2, 3])]
}

/// Verdict's hex scaled Jacobian (`vtkMeshQuality` hex `ScaledJacobian`): the minimum over the
/// centre (principal axes) and the 8 corners of `det[e1 e2 e3] / (|e1| |e2| |e3|)`. `1` for any
/// box (cube or not), negative when some corner is inverted, never above `1` otherwise.
///
/// Degenerate: when any of those 27 vectors, on the element scaled to a unit bounding-box
/// diagonal, has a squared length not above [`VERDICT_DBL_MIN`] (a collapsed edge, or one
/// shorter than about `6.7e-8` of the diagonal), Verdict returns [`VERDICT_DBL_MAX`], and so does
/// this function. A flat hex without collapsed edges gives `0` or less.
pub fn hex_scaled_jacobian(p: &[DVec3; 8]) -> f64 {
    let (centre, s) = elem_scaling(p);
    let mut n = [DVec3::ZERO; 8];
    for (ni, &pi) in n.iter_mut().zip(p) {
        *ni = (pi - centre) / s;
    }
    let normalised = |a: DVec3, b: DVec3, c: DVec3| -> Option<f64> {
        let jacobi = dot(a, cross(b, c));
        let (la, lb, lc) = (len_sq(a), len_sq(b), len_sq(c));
        if la <= VERDICT_DBL_MIN || lb <= VERDICT_DBL_MIN || lc <= VERDICT_DBL_MIN {
            return None;
        }
        Some(jacobi / (la * lb * lc).sqrt())
    };
    let [x, y, z] = hex_principal_axes(&n);
    let mut min = VERDICT_DBL_MAX;
    match normalised(x, y, z) {
        Some(v) => min = min.min(v),
        None => return VERDICT_DBL_MAX,
    }
    for c in &HEX_CORNERS {
        let o = n[c[0]];
        match normalised(n[c[1]] - o, n[c[2]] - o, n[c[3]] - o) {
            Some(v) => {
                if v < min {
                    min = v;
                }
            }
            None => return VERDICT_DBL_MAX,
        }
    }
    fix_range(min)
}

/// Verdict's hex Jacobian (`vtkMeshQuality` hex `Jacobian`): the minimum over the 8 corners of
/// `det[e1 e2 e3]` (the edge vectors at the corner) and of the centre determinant of the principal
/// axes divided by 64 (so that every term is the volume of a unit-parameter cube's image: `1` for
/// the unit cube, `a b c` for an `a x b x c` box). Has the units of a volume; negative when
/// inverted.
///
/// Degenerate: a collapsed element gives `0` or a negative value; results are clamped to
/// `[-VERDICT_DBL_MAX, VERDICT_DBL_MAX]`.
pub fn hex_jacobian(p: &[DVec3; 8]) -> f64 {
    let [x, y, z] = hex_principal_axes(p);
    let mut min = dot(x, cross(y, z)) / 64.0;
    for c in &HEX_CORNERS {
        let o = p[c[0]];
        let j = dot(p[c[1]] - o, cross(p[c[2]] - o, p[c[3]] - o));
        if j < min {
            min = j;
        }
    }
    fix_range(min)
}

/// Verdict's pyramid scaled Jacobian (`vtkMeshQuality` pyramid `ScaledJacobian`, Verdict >= 1.4).
///
/// The minimum [`tet_scaled_jacobian`] `m` of the four corner tets `(0,1,2,4)`, `(0,2,3,4)`,
/// `(0,1,3,4)`, `(1,2,3,4)`, rescaled by `sqrt(2)` (the corner tets of the ideal pyramid, whose
/// faces are equilateral, have `m = sqrt(2)/2`) and folded at 1: `m sqrt(2)` if that is below
/// `1`, else `2 - m sqrt(2)`. `1` for the ideal pyramid (square base, apex at height `a/sqrt(2)`
/// over the centre), in `[0, 1]` for valid input.
///
/// Degenerate and inverted: `0` whenever `m <= 0` (so never negative, unlike the tet and hex
/// measures), which includes a pyramid with one collapsed base edge. When every corner tet's
/// scaled Jacobian is [`VERDICT_DBL_MAX`] (see [`tet_scaled_jacobian`]; e.g. a pyramid smaller
/// than about `2e-15`) the fold makes the result `2 - sqrt(2) * 1e30` (about `-1.414e30`),
/// exactly as VTK reports it.
pub fn pyramid_scaled_jacobian(p: &[DVec3; 5]) -> f64 {
    let t = |a: usize, b: usize, c: usize| tet_scaled_jacobian(&[p[a], p[b], p[c], p[4]]);
    let m = t(0, 1, 2).min(t(0, 2, 3).min(t(0, 1, 3).min(t(1, 2, 3))));
    if m <= 0.0 {
        return 0.0;
    }
    let j = m * 2.0 / std::f64::consts::SQRT_2;
    if j < 1.0 {
        j
    } else {
        1.0 - (j - 1.0)
    }
}

/// Signed volume of a tet (positive in VTK order); `0` for a flat one.
pub fn tet_volume(p: &[DVec3; 4]) -> f64 {
    geom::tet_volume(p[0], p[1], p[2], p[3])
}

/// Signed volume of a pyramid as the sum of the tets `(0,1,2,4)` and `(0,2,3,4)` (its base split on
/// the diagonal `0-2`). This is the decomposition the project's independent checker uses. It is the
/// exact volume when the base is planar; for a warped base VTK's `Volume` (the average of the two
/// diagonal splits) differs from it.
pub fn pyramid_volume(p: &[DVec3; 5]) -> f64 {
    geom::tet_volume(p[0], p[1], p[2], p[4]) + geom::tet_volume(p[0], p[2], p[3], p[4])
}

/// The five tets whose volumes sum to [`hex_volume`].
pub const HEX_VOLUME_TETS: [[usize; 4]; 5] = [[0, 1, 3, 4], [1, 2, 3, 6], [1, 4, 5, 6], [3, 4, 6, 7], [1, 3, 4, 6]];

/// The corners of the central tet of [`HEX_VOLUME_TETS`] (`1, 3, 4, 6`): every hex face holds two
/// of them, and they are the ends of the diagonal the split gives that face.
pub const HEX_SPLIT_CORNERS: [usize; 4] = [1, 3, 4, 6];

/// The diagonal (two corner indices, in the face's order) on which the five-tet split of
/// [`hex_volume`] cuts the hex face with corners `face` (one of `mesh::HEX_FACES`).
pub fn hex_split_diagonal(face: [usize; 4]) -> [usize; 2] {
    let mut d = face.iter().copied().filter(|i| HEX_SPLIT_CORNERS.contains(i));
    [d.next().unwrap_or(face[0]), d.next().unwrap_or(face[2])]
}

/// Signed volume of a hex as the sum of the five tets [`HEX_VOLUME_TETS`]
/// `(0,1,3,4)`, `(1,2,3,6)`, `(1,4,5,6)`, `(3,4,6,7)`, `(1,3,4,6)` — the decomposition the project's
/// independent checker uses. Exact for hexes with planar faces; for warped faces it differs from
/// VTK's `Volume` (24 tets through the face and cell centres).
pub fn hex_volume(p: &[DVec3; 8]) -> f64 {
    HEX_VOLUME_TETS.iter().map(|t| geom::tet_volume(p[t[0]], p[t[1]], p[t[2]], p[t[3]])).sum()
}

/// Gathers the coordinates of `N` nodes, or `None` when an index is out of range.
fn gather<const N: usize>(nodes: &[u32; N], points: &[DVec3]) -> Option<[DVec3; N]> {
    let mut out = [DVec3::ZERO; N];
    for (o, &i) in out.iter_mut().zip(nodes) {
        *o = *points.get(usize::try_from(i).ok()?)?;
    }
    Some(out)
}

/// The signed volume of a cell ([`tet_volume`], [`pyramid_volume`] or [`hex_volume`]).
///
/// Returns NaN when a node index of the cell is out of range of `points`.
pub fn cell_volume(cell: &Cell, points: &[DVec3]) -> f64 {
    match cell {
        Cell::Tet(n) => gather(n, points).map_or(f64::NAN, |p| tet_volume(&p)),
        Cell::Pyramid(n) => gather(n, points).map_or(f64::NAN, |p| pyramid_volume(&p)),
        Cell::Hex(n) => gather(n, points).map_or(f64::NAN, |p| hex_volume(&p)),
    }
}

/// The Verdict scaled Jacobian of a cell ([`tet_scaled_jacobian`], [`pyramid_scaled_jacobian`] or
/// [`hex_scaled_jacobian`], with their values for degenerate elements).
///
/// Returns NaN when a node index of the cell is out of range of `points`.
pub fn cell_scaled_jacobian(cell: &Cell, points: &[DVec3]) -> f64 {
    match cell {
        Cell::Tet(n) => gather(n, points).map_or(f64::NAN, |p| tet_scaled_jacobian(&p)),
        Cell::Pyramid(n) => gather(n, points).map_or(f64::NAN, |p| pyramid_scaled_jacobian(&p)),
        Cell::Hex(n) => gather(n, points).map_or(f64::NAN, |p| hex_scaled_jacobian(&p)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT_HEX: [DVec3; 8] = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 1.0),
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(0.0, 1.0, 1.0),
    ];
    const RIGHT_TET: [DVec3; 4] = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];

    fn regular_tet() -> [DVec3; 4] {
        [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 0.75f64.sqrt(), 0.0),
            DVec3::new(0.5, 3f64.sqrt() / 6.0, (2.0f64 / 3.0).sqrt()),
        ]
    }

    fn square_pyramid(h: f64) -> [DVec3; 5] {
        [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::new(0.5, 0.5, h)]
    }

    fn mirrored<const N: usize>(p: &[DVec3; N]) -> [DVec3; N] {
        p.map(|q| DVec3::new(-q.x, q.y, q.z))
    }

    fn near(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
    }

    #[test]
    fn unit_cube_and_box() {
        assert!(near(hex_scaled_jacobian(&UNIT_HEX), 1.0));
        assert!(near(hex_jacobian(&UNIT_HEX), 1.0));
        assert!(near(hex_volume(&UNIT_HEX), 1.0));
        // An a x b x c box: every corner is a right angle, every corner Jacobian is a b c.
        let b = UNIT_HEX.map(|q| q * DVec3::new(2.0, 0.5, 3.0));
        assert!(near(hex_scaled_jacobian(&b), 1.0));
        assert!(near(hex_jacobian(&b), 3.0));
        assert!(near(hex_volume(&b), 3.0));
    }

    #[test]
    fn sheared_hex() {
        // x += y/2. At every corner (and at the centre) the three edge directions are (1,0,0),
        // (1/2,1,0), (0,0,1) up to sign: det 1, lengths 1, sqrt(5)/2, 1, so SJ = 2/sqrt(5).
        // The shear keeps volumes: Jacobian and volume 1.
        let h = UNIT_HEX.map(|q| DVec3::new(q.x + 0.5 * q.y, q.y, q.z));
        assert!(near(hex_scaled_jacobian(&h), 2.0 / 5f64.sqrt()));
        assert!(near(hex_jacobian(&h), 1.0));
        assert!(near(hex_volume(&h), 1.0));
    }

    #[test]
    fn inverted_hexes() {
        assert!(near(hex_scaled_jacobian(&mirrored(&UNIT_HEX)), -1.0));
        assert!(near(hex_jacobian(&mirrored(&UNIT_HEX)), -1.0));
        assert!(hex_volume(&mirrored(&UNIT_HEX)) < 0.0);
        // Corner 6 pushed to the inside: its corner Jacobian is negative.
        let mut p = UNIT_HEX;
        p[6] = DVec3::splat(0.3);
        assert!(hex_scaled_jacobian(&p) < 0.0);
        assert!(hex_jacobian(&p) < 0.0);
    }

    #[test]
    fn degenerate_hexes() {
        // Flat: the vertical edges collapse, and Verdict reports its 1e30.
        let mut flat = UNIT_HEX;
        for q in &mut flat[4..] {
            q.z = 0.0;
        }
        assert_eq!(hex_scaled_jacobian(&flat), VERDICT_DBL_MAX);
        assert!(is_verdict_undefined(hex_scaled_jacobian(&flat)));
        assert_eq!(hex_jacobian(&flat), 0.0);
        assert_eq!(hex_volume(&flat), 0.0);
        // Nearly flat but a box: still perfectly shaped.
        let mut thin = UNIT_HEX;
        for q in &mut thin[4..] {
            q.z = 1e-6;
        }
        assert!(near(hex_scaled_jacobian(&thin), 1.0));
        assert!(near(hex_jacobian(&thin), 1e-6));
        // NaN coordinates do not panic.
        let mut nan = UNIT_HEX;
        nan[3].x = f64::NAN;
        let _ = (hex_scaled_jacobian(&nan), hex_jacobian(&nan), hex_volume(&nan));
    }

    #[test]
    fn regular_tet_measures() {
        let t = regular_tet();
        assert!(near(tet_scaled_jacobian(&t), 1.0));
        assert!(near(tet_radius_ratio(&t), 1.0));
        assert!(near(tet_radius_edge_ratio(&t), 6f64.sqrt() / 4.0));
        let (lo, hi) = tet_dihedral_angles(&t);
        let d = (1.0f64 / 3.0).acos().to_degrees();
        assert!((d - 70.528_779_365_509_3).abs() < 1e-9);
        assert!(near(lo, d) && near(hi, d));
        assert!(near(tet_verdict_min_angle(&t), d));
        assert!(near(tet_volume(&t), 2f64.sqrt() / 12.0));
        assert!(near(tet_scaled_jacobian(&mirrored(&t)), -1.0));
    }

    #[test]
    fn right_corner_tet() {
        // Jacobian 1 at node 0; the largest edge-length product is at nodes 1..3: 1*sqrt2*sqrt2.
        assert!(near(tet_scaled_jacobian(&RIGHT_TET), 2f64.sqrt() / 2.0));
        let (lo, hi) = tet_dihedral_angles(&RIGHT_TET);
        assert!(near(lo, (1.0 / 3f64.sqrt()).acos().to_degrees()));
        assert!(near(hi, 90.0));
        // Circumcentre (1/2,1/2,1/2): R = sqrt(3)/2, shortest edge 1.
        assert!(near(tet_radius_edge_ratio(&RIGHT_TET), 3f64.sqrt() / 2.0));
        // Inradius 3V/A = (1/2) / (3/2 + sqrt(3)/2); CR/(3 IR) = (3 + sqrt 3) sqrt 3 / 6.
        assert!(near(tet_radius_ratio(&RIGHT_TET), (3.0 + 3f64.sqrt()) * 3f64.sqrt() / 6.0));
        assert!(near(tet_volume(&RIGHT_TET), 1.0 / 6.0));
    }

    #[test]
    fn verdict_min_angle_is_not_the_min_dihedral() {
        // Dihedral angles: 126.20 at 0-1 and 1-2, 26.565 (= atan(1/2)) at 0-2, 28.30 at 0-3 and
        // 2-3, 159.72 at 1-3. Verdict (and VTK, which gives 20.28421231314793 here) takes
        // 180 - 159.72 at edge 1-3.
        let t = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.5, 0.1, 0.05),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, 0.2, 0.0),
        ];
        assert!(tet_volume(&t) > 0.0);
        let (lo, hi) = tet_dihedral_angles(&t);
        assert!(near(lo, 0.5f64.atan().to_degrees()));
        assert!((hi - 159.715_787_686_852).abs() < 1e-9);
        assert!((tet_verdict_min_angle(&t) - 20.284_212_313_147_93).abs() < 1e-9);
        assert!(near(tet_verdict_min_angle(&t), 180.0 - hi));
    }

    #[test]
    fn degenerate_tets() {
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert_eq!(tet_scaled_jacobian(&flat), 0.0);
        assert_eq!(tet_radius_ratio(&flat), VERDICT_DBL_MAX);
        assert_eq!(tet_radius_edge_ratio(&flat), f64::INFINITY);
        assert_eq!(tet_dihedral_angles(&flat), (0.0, 180.0));
        assert_eq!(tet_verdict_min_angle(&flat), 0.0);
        assert_eq!(tet_volume(&flat), 0.0);
        let pairs = [DVec3::ZERO, DVec3::ZERO, DVec3::X, DVec3::X];
        assert_eq!(tet_scaled_jacobian(&pairs), VERDICT_DBL_MAX);
        assert_eq!(tet_verdict_min_angle(&pairs), VERDICT_DBL_MAX);
        assert_eq!(tet_dihedral_angles(&pairs), (0.0, 180.0));
        assert_eq!(tet_radius_edge_ratio(&pairs), f64::INFINITY);
        let one = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ZERO];
        assert_eq!(tet_scaled_jacobian(&one), 0.0);
        // Tiny elements are scale-normalised: same value as the unit one.
        let small = RIGHT_TET.map(|q| q * 1e-12);
        assert!(near(tet_scaled_jacobian(&small), 2f64.sqrt() / 2.0));
    }

    #[test]
    fn square_pyramids() {
        // Ideal (equilateral sides): height 1/sqrt2 gives 1.
        assert!(near(pyramid_scaled_jacobian(&square_pyramid(0.5f64.sqrt())), 1.0));
        // Height 1/2: each corner tet (e.g. 0,1,2,apex) has Jacobian 1/2 and largest edge-length
        // product sqrt(1 * 2 * 3/4) at node 0, so SJ = sqrt2 (1/2) / sqrt(3/2) = 1/sqrt3; the
        // pyramid value is sqrt2 / sqrt3.
        assert!(near(pyramid_scaled_jacobian(&square_pyramid(0.5)), (2.0f64 / 3.0).sqrt()));
        // Too tall: folded back below 1.
        let tall = pyramid_scaled_jacobian(&square_pyramid(3.0));
        assert!(tall > 0.0 && tall < 1.0);
        assert_eq!(pyramid_scaled_jacobian(&square_pyramid(0.0)), 0.0);
        assert_eq!(pyramid_scaled_jacobian(&square_pyramid(-0.7)), 0.0);
        assert!(near(pyramid_volume(&square_pyramid(0.6)), 0.2));
        assert!(pyramid_volume(&square_pyramid(-0.6)) < 0.0);
        let tiny = square_pyramid(0.7).map(|q| q * 1e-16);
        assert!(pyramid_scaled_jacobian(&tiny) < -1e29);
    }

    #[test]
    fn cell_dispatch_and_bad_indices() {
        let mut points = UNIT_HEX.to_vec();
        points.push(DVec3::new(0.5, 0.5, 1.5));
        let hex = Cell::Hex([0, 1, 2, 3, 4, 5, 6, 7]);
        let pyr = Cell::Pyramid([4, 5, 6, 7, 8]);
        let tet = Cell::Tet([0, 1, 3, 4]);
        assert!(near(cell_volume(&hex, &points), 1.0));
        assert!(near(cell_volume(&pyr, &points), 1.0 / 6.0));
        assert!(near(cell_volume(&tet, &points), 1.0 / 6.0));
        assert!(near(cell_scaled_jacobian(&hex, &points), 1.0));
        assert!(near(cell_scaled_jacobian(&tet, &points), 2f64.sqrt() / 2.0));
        assert!(cell_scaled_jacobian(&pyr, &points) > 0.0);
        let bad = Cell::Tet([0, 1, 2, 99]);
        assert!(cell_volume(&bad, &points).is_nan());
        assert!(cell_scaled_jacobian(&bad, &points).is_nan());
        assert!(cell_scaled_jacobian(&Cell::Hex([u32::MAX; 8]), &points).is_nan());
    }

    mod props {
        use super::*;
        use glam::{DQuat, EulerRot};
        use proptest::prelude::*;

        fn perturbed<const N: usize>(base: [DVec3; N], d: f64) -> impl Strategy<Value = [DVec3; N]> {
            proptest::collection::vec(-d..d, 3 * N).prop_map(move |v| {
                let mut p = base;
                for (i, q) in p.iter_mut().enumerate() {
                    *q += DVec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
                }
                p
            })
        }

        /// A rotation, a uniform scale and a translation of up to 100 element sizes. (A
        /// translation fixed in absolute terms would, at the smallest scales, test only the
        /// cancellation of floating point, not the invariance of the measures.)
        fn motion() -> impl Strategy<Value = (DQuat, f64, DVec3)> {
            (
                (-3.2..3.2f64, -3.2..3.2f64, -3.2..3.2f64),
                -3.0..3.0f64,
                (-100.0..100.0f64, -100.0..100.0f64, -100.0..100.0f64),
            )
                .prop_map(|((a, b, c), s, (x, y, z))| {
                    let scale = 10f64.powf(s);
                    (DQuat::from_euler(EulerRot::XYZ, a, b, c), scale, DVec3::new(x, y, z) * scale)
                })
        }

        fn apply<const N: usize>(p: &[DVec3; N], (r, s, t): (DQuat, f64, DVec3)) -> [DVec3; N] {
            p.map(|q| r * q * s + t)
        }

        fn same(a: f64, b: f64) -> bool {
            (a - b).abs() <= 1e-9
        }

        proptest! {
            #[test]
            fn tet_sj_invariant_bounded_and_odd(p in perturbed(regular_tet(), 0.3), m in motion()) {
                let sj = tet_scaled_jacobian(&p);
                prop_assert!(sj <= 1.0 + 1e-12);
                prop_assert!(same(tet_scaled_jacobian(&apply(&p, m)), sj));
                prop_assert!(same(tet_radius_ratio(&apply(&p, m)) / tet_radius_ratio(&p), 1.0));
                let (lo, hi) = tet_dihedral_angles(&p);
                let (lo2, hi2) = tet_dihedral_angles(&apply(&p, m));
                prop_assert!(same(lo, lo2) && same(hi, hi2));
                let mirrored_sj = tet_scaled_jacobian(&mirrored(&p));
                prop_assert!(same(mirrored_sj, -sj));
                if sj.abs() > 1e-9 {
                    prop_assert!(mirrored_sj.signum() == -sj.signum());
                }
            }

            #[test]
            fn hex_sj_invariant_bounded_and_sign_flips(p in perturbed(UNIT_HEX, 0.3), m in motion()) {
                let sj = hex_scaled_jacobian(&p);
                prop_assert!(sj <= 1.0 + 1e-12);
                prop_assert!(same(hex_scaled_jacobian(&apply(&p, m)), sj));
                let s = m.1;
                prop_assert!(same(hex_jacobian(&apply(&p, m)) / (s * s * s), hex_jacobian(&p)));
                prop_assert!(same(hex_volume(&apply(&p, m)) / (s * s * s), hex_volume(&p)));
                let mirrored_sj = hex_scaled_jacobian(&mirrored(&p));
                prop_assert!(mirrored_sj <= 1.0 + 1e-12);
                if sj > 1e-9 {
                    // Every corner of a valid hex is positive, so every corner of its mirror is
                    // negative.
                    prop_assert!(mirrored_sj < 0.0);
                }
            }

            #[test]
            fn pyramid_sj_invariant_and_bounded(p in perturbed(square_pyramid(0.7), 0.3), m in motion()) {
                let sj = pyramid_scaled_jacobian(&p);
                prop_assert!((0.0..=1.0 + 1e-12).contains(&sj));
                prop_assert!(same(pyramid_scaled_jacobian(&apply(&p, m)), sj));
                // Pyramids report 0, not a negative value, once inverted.
                prop_assert_eq!(pyramid_scaled_jacobian(&mirrored(&p)), 0.0);
            }
        }
    }

    #[test]
    fn beta_of_square_and_folded_quads() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::X + DVec3::Y, DVec3::Y];
        assert!((quad_beta(&sq) - 3f64.sqrt() / 2.0).abs() < 1e-14);
        // Fold the square along its diagonal 0-2 by 90 degrees: opposite corner normals are
        // then perpendicular, so beta is 0.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let mid = DVec3::new(0.5, 0.5, 0.0);
        let up = DVec3::new(-h, h, 0.0) * h; // half-diagonal, perpendicular to 0-2, in the plane
        let folded = [DVec3::ZERO, mid - up, DVec3::new(1.0, 1.0, 0.0), mid + DVec3::new(0.0, 0.0, up.length())];
        assert!(quad_beta(&folded).abs() < 1e-12);
        // A reflex (arrow-head) quad is negative.
        let arrow = [DVec3::ZERO, DVec3::new(1.0, 0.2, 0.0), DVec3::new(0.3, 0.3, 0.0), DVec3::new(0.2, 1.0, 0.0)];
        assert!(quad_beta(&arrow) < 0.0);
        let equi = triangle_quality(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.75f64.sqrt(), 0.0));
        assert!((equi - 1.0).abs() < 1e-14);
    }
}
