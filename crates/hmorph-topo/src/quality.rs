//! Element quality: Verdict's metrics (Knupp, SAND2007-1751) and the paper's quad metric beta.

use crate::geom::{triangle_area_normal, triangle_normal};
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_of_square_and_folded_quads() {
        let sq = [DVec3::ZERO, DVec3::X, DVec3::X + DVec3::Y, DVec3::Y];
        assert!((quad_beta(&sq) - 3f64.sqrt() / 2.0).abs() < 1e-14);
        // Fold the square along its diagonal 0-2 by 90 degrees: opposite corner normals are
        // then perpendicular, so beta is 0.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let mid = DVec3::new(0.5, 0.5, 0.0);
        let up = DVec3::new(-h, h, 0.0) * h; // half-diagonal, perpendicular to 0-2, in the plane
        let folded = [
            DVec3::ZERO,
            mid - up,
            DVec3::new(1.0, 1.0, 0.0),
            mid + DVec3::new(0.0, 0.0, up.length()),
        ];
        assert!(quad_beta(&folded).abs() < 1e-12);
        // A reflex (arrow-head) quad is negative.
        let arrow = [
            DVec3::ZERO,
            DVec3::new(1.0, 0.2, 0.0),
            DVec3::new(0.3, 0.3, 0.0),
            DVec3::new(0.2, 1.0, 0.0),
        ];
        assert!(quad_beta(&arrow) < 0.0);
        let equi = triangle_quality(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.75f64.sqrt(), 0.0));
        assert!((equi - 1.0).abs() < 1e-14);
    }
}
