//! Quadrilateral subdivision (paper 3.2): each quad becomes two triangles on the diagonal that
//! maximises the smaller of the two triangles' minimum angles.

use glam::DVec3;
use hmorph_topo::geom::Diagonal;

/// The smallest angle (radians) of the triangle `(a, b, c)`; 0 for a degenerate one.
pub fn min_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let angle = |p: DVec3, q: DVec3, r: DVec3| {
        let (u, v) = (q - p, r - p);
        let d = u.length() * v.length();
        if d == 0.0 {
            0.0
        } else {
            (u.dot(v) / d).clamp(-1.0, 1.0).acos()
        }
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}

/// The diagonal of quad `q` whose two triangles have the larger minimum angle (ties: `0-2`).
pub fn best_diagonal(q: [DVec3; 4]) -> Diagonal {
    let worst = |d: Diagonal| {
        let [t0, t1] = d.triangles(q);
        min_angle(t0[0], t0[1], t0[2]).min(min_angle(t1[0], t1[1], t1[2]))
    };
    if worst(Diagonal::D13) > worst(Diagonal::D02) {
        Diagonal::D13
    } else {
        Diagonal::D02
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_short_diagonal_of_a_rhombus_wins() {
        // A rhombus long along x: the diagonal 1-3 (short) gives fatter triangles.
        let q = [
            DVec3::new(-2.0, 0.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        assert_eq!(best_diagonal(q), Diagonal::D13);
        let r = [q[1], q[2], q[3], q[0]];
        assert_eq!(best_diagonal(r), Diagonal::D02);
        let eq = min_angle(DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.75f64.sqrt(), 0.0));
        assert!((eq - std::f64::consts::FRAC_PI_3).abs() < 1e-12);
    }
}
