//! Corner nodes (paper 3.11.1, eq. 5-7): each adjacent hex proposes a position for `N_s` from the
//! averaged edge vectors in its three directions, and the proposals are averaged.

use glam::DVec3;

/// The three directions of a hex at `P_0` (Figure 6 numbering): for each, the neighbour `P_b` the
/// estimate starts from and the three edges parallel to `P_0-P_b` not at `P_0`, each as
/// `(near, far)`: `near` on `P_0`'s side, so `near - far` points from `P_b`'s side to `P_0`'s.
/// Direction I is eq. 7 as printed; J and K are "defined similarly".
pub const DIRECTIONS: [(usize, [(usize, usize); 3]); 3] =
    [(1, [(3, 2), (4, 5), (7, 6)]), (3, [(1, 2), (4, 7), (5, 6)]), (4, [(1, 5), (3, 7), (2, 6)])];

/// Eq. 7: `V = P_b + sum_k c_k (near_k - far_k) / sum_k c_k`, the position of `P_0` seen from its
/// neighbour `P_b` along the average edge vector of one direction. `c_k` is 0 for an edge made by
/// the current proto-hex and 1 otherwise. `None` when every `c_k` is zero (the state-1 case: the
/// term is then factored out of eq. 6) or an input is not finite.
pub fn direction_estimate(base: DVec3, edges: &[(DVec3, DVec3, f64); 3]) -> Option<DVec3> {
    let mut sum = DVec3::ZERO;
    let mut weight = 0.0;
    for &(near, far, c) in edges {
        if c != 0.0 {
            sum += c * (near - far);
            weight += c;
        }
    }
    let v = base + sum / weight;
    (weight != 0.0 && v.is_finite()).then_some(v)
}

/// Eq. 6: the contribution `P_i = (V_I + V_J + V_K) / 3` of one hex, given its nodes in the
/// Figure 6 frame of `N_s` (`local[0]` is `N_s`, unused) and `c[d][k]`, the weight of the `k`-th
/// edge of direction `d` in [`DIRECTIONS`]. A direction whose weights are all zero is factored
/// out (the mean is over the others); `None` when no direction is left.
pub fn hex_contribution(local: &[DVec3; 8], c: &[[f64; 3]; 3]) -> Option<DVec3> {
    let mut sum = DVec3::ZERO;
    let mut count = 0u32;
    for ((base, edges), cd) in DIRECTIONS.iter().zip(c) {
        let e = std::array::from_fn(|k| (local[edges[k].0], local[edges[k].1], cd[k]));
        if let Some(v) = direction_estimate(local[*base], &e) {
            sum += v;
            count += 1;
        }
    }
    (count > 0).then(|| sum / f64::from(count))
}

/// Eq. 5: `P_s = sum_i P_i / n`, the mean of the contributions; `None` when there are none.
pub fn mean(points: &[DVec3]) -> Option<DVec3> {
    if points.is_empty() {
        return None;
    }
    let m = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    m.is_finite().then_some(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube in the local frame, `P_0` at the origin, then `P_0` displaced.
    fn cube() -> [DVec3; 8] {
        [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ]
    }

    #[test]
    fn eq7_by_hand() {
        // P1 = (2,0,0); edges (near - far): (-1,0,0), (-2,0,0), (-3,1,0) with weights 1, 1, 0.
        let base = DVec3::new(2.0, 0.0, 0.0);
        let e = [
            (DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0), 1.0),
            (DVec3::new(0.0, 0.0, 1.0), DVec3::new(2.0, 0.0, 1.0), 1.0),
            (DVec3::new(0.0, 1.0, 1.0), DVec3::new(3.0, 0.0, 1.0), 0.0),
        ];
        // (2,0,0) + ((-1,0,0) + (-2,0,0)) / 2 = (0.5, 0, 0).
        assert_eq!(direction_estimate(base, &e), Some(DVec3::new(0.5, 0.0, 0.0)));
        // All three weights 1: (2,0,0) + (-6,1,0)/3 = (0, 1/3, 0).
        let all = e.map(|(a, b, _)| (a, b, 1.0));
        let v = direction_estimate(base, &all).unwrap();
        assert!((v - DVec3::new(0.0, 1.0 / 3.0, 0.0)).length() < 1e-15);
        // State 1: every edge of the direction is new, the denominator is zero.
        let none = e.map(|(a, b, _)| (a, b, 0.0));
        assert_eq!(direction_estimate(base, &none), None);
    }

    #[test]
    fn eq6_recovers_a_box_corner_and_factors_out_a_new_direction() {
        // A 2 x 3 x 4 box: P0 is the origin whatever the other nodes say.
        let mut p = cube().map(|q| q * DVec3::new(2.0, 3.0, 4.0));
        p[0] = DVec3::new(0.3, -0.2, 0.1); // P0's own position is never used
        let ones = [[1.0; 3]; 3];
        assert!(hex_contribution(&p, &ones).unwrap().length() < 1e-15);
        // Shear the top (z = 4) nodes by +1 in x: V_I and V_J see the sheared edges averaged,
        // V_K starts from P4 = (1,0,4) and goes down the sheared verticals (-1,0,-4) three times.
        for i in [4, 5, 6, 7] {
            p[i].x += 1.0;
        }
        // By hand: V_I = P1 + ((P3-P2) + (P4-P5) + (P7-P6))/3 = (2,0,0) + (-2,0,0) = 0.
        //          V_J = P3 + ((P1-P2) + (P4-P7) + (P5-P6))/3 = (0,3,0) + (0,-3,0) = 0.
        //          V_K = P4 + ((P1-P5) + (P3-P7) + (P2-P6))/3 = (1,0,4) + (-1,0,-4) = 0.
        assert!(hex_contribution(&p, &ones).unwrap().length() < 1e-15);
        // Move P5 and P6 (the far top edge in I) by +1 in y and make direction K all new: then
        // P_i = (V_I + V_J) / 2 with V_I = (2,0,0) + ((-2,0,0) + (-2,-1,0) + (-2,-1,0))/3
        // = (0,-2/3,0) and V_J = (0,3,0) + ((0,-3,0) + (0,-3,0) + (0,-3,0))/3 = 0 (P5 and P6 moved
        // together), so P_i = (0,-1/3,0).
        p[5].y += 1.0;
        p[6].y += 1.0;
        let c = [[1.0; 3], [1.0; 3], [0.0; 3]];
        let got = hex_contribution(&p, &c).unwrap();
        assert!((got - DVec3::new(0.0, -1.0 / 3.0, 0.0)).length() < 1e-15, "{got}");
        assert_eq!(hex_contribution(&p, &[[0.0; 3]; 3]), None);
    }

    #[test]
    fn eq5_is_the_mean() {
        let pts = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), DVec3::new(0.0, 0.0, 3.0)];
        assert_eq!(mean(&pts), Some(DVec3::new(1.0 / 3.0, 2.0 / 3.0, 1.0)));
        assert_eq!(mean(&[]), None);
    }
}
