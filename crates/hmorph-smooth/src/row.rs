//! Row nodes (paper 3.11.2, eq. 8-19): for each edge `E_s = N_s-N_j` surrounded by hexes only, a
//! perturbation `Delta_i` of `N_s` that is the mean of a squareness term (built on the
//! isoparametric position) and an angular-smoothness term; eq. 5 then averages the edges.
//!
//! Three equations are garbled in the paper's text; `docs/smoothing.md` gives the readings used
//! here and why: eq. 13 has its two lengths swapped (`l_d` is the *desired* length, the mean of the
//! opposite edges, and `l_a` the *actual* one, `|(P_s)_iso - P_j|`, as in the paving and Q-Morph
//! originals); in eq. 15 `P_jk` is the fourth node of the face of hex `k` at `N_s` across `E_s`;
//! eq. 18 is `Delta_c = P_j + P_b2 - P_s`, `P_b2` being a vector from `P_j`.

use glam::DVec3;

/// Eq. 10: the weight `c_k` of local node `P_k` (Figure 6/7(a) frame of `N_s`) in the
/// isoparametric sum: 2 for the edge neighbours `P_1, P_3, P_4`, -1 for the face-diagonal nodes
/// `P_2, P_5, P_7`, 0 for the opposite node `P_6` (and for `P_0 = N_s` itself, which is unused).
pub const ISO_WEIGHTS: [f64; 8] = [0.0, 2.0, -1.0, 2.0, 2.0, -1.0, 0.0, -1.0];

/// Eq. 9: `(P_s)_iso = sum_j sum_k c_k P_k / (3 n)` over the `n` hexes at `E_s`, each given in the
/// frame of `N_s`. Exact for parallelepipeds: it is the mean of the three face-wise estimates
/// `P_a + P_b - P_ab` of the faces at `N_s`. `None` for no hexes or non-finite input.
pub fn iso_position(hexes: &[[DVec3; 8]]) -> Option<DVec3> {
    if hexes.is_empty() {
        return None;
    }
    let mut sum = DVec3::ZERO;
    for h in hexes {
        for (p, c) in h.iter().zip(ISO_WEIGHTS) {
            if c != 0.0 {
                sum += c * *p;
            }
        }
    }
    let iso = sum / (3.0 * hexes.len() as f64);
    iso.is_finite().then_some(iso)
}

/// Eq. 11: the isoparametric contribution `Delta_a = (P_s)_iso - P_s`.
pub fn isoparametric_delta(ps: DVec3, iso: DVec3) -> DVec3 {
    iso - ps
}

/// Eq. 13, `l_d`: the desired length of `E_s`, the mean length of the edges `E_k` opposite `E_s`
/// on the faces at `E_s`. `None` for no faces or a non-positive mean.
pub fn desired_length(opposite_lengths: &[f64]) -> Option<f64> {
    if opposite_lengths.is_empty() {
        return None;
    }
    let l = opposite_lengths.iter().sum::<f64>() / opposite_lengths.len() as f64;
    (l.is_finite() && l > 0.0).then_some(l)
}

/// Eq. 12: the squareness adjustment `Delta_b = (P_j - P_s) + (Delta_a + P_s - P_j) l_d / l_a`:
/// `N_s` goes to the isoparametric direction seen from `P_j`, at the desired distance `l_d`
/// ([`desired_length`]); `l_a = |(P_s)_iso - P_j|` is the actual one. `None` when `l_a` is zero.
pub fn squareness_delta(ps: DVec3, pj: DVec3, delta_a: DVec3, l_d: f64) -> Option<DVec3> {
    let v = delta_a + ps - pj;
    let l_a = v.length();
    // NaN fails every comparison, so it is refused here too.
    if l_a.is_nan() || l_a <= 0.0 || !l_d.is_finite() {
        return None;
    }
    let d = (pj - ps) + v * (l_d / l_a);
    d.is_finite().then_some(d)
}

/// Where the line through `pj` and `ps` crosses the plane through `tri` (`None` if parallel or
/// degenerate).
fn line_plane(pj: DVec3, ps: DVec3, tri: &[DVec3; 3]) -> Option<DVec3> {
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let d = ps - pj;
    let denom = n.dot(d);
    // Parallel, to a relative tolerance: the crossing would be far away and meaningless.
    if denom.is_nan() || denom.abs() <= 1e-12 * n.length() * d.length() {
        return None;
    }
    let p = pj + d * (n.dot(tri[0] - pj) / denom);
    p.is_finite().then_some(p)
}

/// Eq. 14-18: the angular-smoothness contribution `Delta_c`.
///
/// `ring` holds the nodes `P_k` adjacent to `N_s` on the faces at `E_s` (opposite `P_j` on
/// their face), `planes` the triangles `(P_k, P_jk, P_k+1)` of the planes `Phi_k`, one per hex
/// at `E_s`, and `l_d` the desired length ([`desired_length`]).
/// - eq. 14: `V_b1 = unit(sum_k (P_k - P_j))`, `V_b2 = (unit(P_s - P_j) + V_b1) / 2`;
/// - eq. 15, 17: `P_Q` is the mean of the crossings of the line `E_s` with the planes `Phi_k`,
///   `l_Q = |P_Q - P_j|`; `P_b2 = V_b2 l_c`;
/// - eq. 16: `l_c = (l_Q + l_d) / 2` if `l_d > l_Q`, else `l_d` (and `l_d` when no plane crosses);
/// - eq. 18: `Delta_c = P_j + P_b2 - P_s`.
///
/// `None` when `P_s = P_j`, the ring is empty or its directions cancel.
pub fn angular_delta(ps: DVec3, pj: DVec3, ring: &[DVec3], planes: &[[DVec3; 3]], l_d: f64) -> Option<DVec3> {
    let s: DVec3 = ring.iter().map(|&p| p - pj).sum();
    let v_b1 = s.try_normalize()?;
    let u = (ps - pj).try_normalize()?;
    let v_b2 = (u + v_b1) * 0.5;
    let crossings: Vec<DVec3> = planes.iter().filter_map(|t| line_plane(pj, ps, t)).collect();
    let l_c = match crate::corner::mean(&crossings) {
        Some(p_q) => {
            let l_q = (p_q - pj).length();
            if l_d > l_q {
                0.5 * (l_q + l_d)
            } else {
                l_d
            }
        }
        None => l_d,
    };
    let d = pj + v_b2 * l_c - ps;
    d.is_finite().then_some(d)
}

/// Eq. 19: `Delta_i = (Delta_b + Delta_c) / 2`.
pub fn row_delta(delta_b: DVec3, delta_c: DVec3) -> DVec3 {
    0.5 * (delta_b + delta_c)
}

/// Everything eq. 9-18 need about one all-hex edge `E_s = N_s-N_j`, in positions.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeFan {
    /// `P_j`, the other end of `E_s`.
    pub pj: DVec3,
    /// The hexes around `E_s`, each in the Figure 7(a) frame of `N_s` (entry 0 is `N_s`).
    pub hexes: Vec<[DVec3; 8]>,
    /// The nodes `P_k` adjacent to `N_s` on the `n_f` faces at `E_s`.
    pub ring: Vec<DVec3>,
    /// The lengths `|E_k|` of the edges opposite `E_s` on those faces.
    pub opposite_lengths: Vec<f64>,
    /// The planes `Phi_k` as triangles `(P_k, P_jk, P_k+1)`, one per hex.
    pub planes: Vec<[DVec3; 3]>,
}

/// Eq. 8 for one edge: `P_i = P_s + Delta_i`, with `Delta_i` from eq. 9-19. `None` when a term is
/// undefined (see [`squareness_delta`], [`angular_delta`]).
pub fn edge_contribution(ps: DVec3, fan: &EdgeFan) -> Option<DVec3> {
    let iso = iso_position(&fan.hexes)?;
    let delta_a = isoparametric_delta(ps, iso);
    let l_d = desired_length(&fan.opposite_lengths)?;
    let delta_b = squareness_delta(ps, fan.pj, delta_a, l_d)?;
    let delta_c = angular_delta(ps, fan.pj, &fan.ring, &fan.planes, l_d)?;
    Some(ps + row_delta(delta_b, delta_c))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    fn unit_cube() -> [DVec3; 8] {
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
    fn isoparametric_by_hand() {
        let cube = unit_cube();
        assert!(close(iso_position(&[cube]).unwrap(), DVec3::ZERO));
        // Pull P2 out to (2,2,0): 2((1,0,0)+(0,1,0)+(0,0,1)) - ((2,2,0)+(1,0,1)+(0,1,1)) = (-1,-1,0).
        let mut bent = cube;
        bent[2] = DVec3::new(2.0, 2.0, 0.0);
        // P6 has weight 0.
        bent[6] = DVec3::new(9.0, -7.0, 5.0);
        assert!(close(iso_position(&[bent]).unwrap(), DVec3::new(-1.0, -1.0, 0.0) / 3.0));
        // Two hexes: (0 + (-1,-1,0)) / (3 * 2).
        assert!(close(iso_position(&[cube, bent]).unwrap(), DVec3::new(-1.0, -1.0, 0.0) / 6.0));
        assert_eq!(iso_position(&[]), None);
        let ps = DVec3::new(0.5, 0.0, 0.0);
        assert!(close(isoparametric_delta(ps, DVec3::ZERO), DVec3::new(-0.5, 0.0, 0.0)));
    }

    #[test]
    fn squareness_by_hand() {
        // P_j = (1,1,1), iso = (1,4,5): |iso - P_j| = 5 = l_a. Opposite edges 1,2,3,2: l_d = 2.
        let pj = DVec3::new(1.0, 1.0, 1.0);
        let iso = DVec3::new(1.0, 4.0, 5.0);
        let ps = DVec3::new(1.0, 1.0, 2.0);
        let l_d = desired_length(&[1.0, 2.0, 3.0, 2.0]).unwrap();
        assert_eq!(l_d, 2.0);
        // Delta_b = (P_j - P_s) + (0,3,4) * 2/5 = (0,0,-1) + (0,1.2,1.6) = (0,1.2,0.6).
        let db = squareness_delta(ps, pj, isoparametric_delta(ps, iso), l_d).unwrap();
        assert!(close(db, DVec3::new(0.0, 1.2, 0.6)), "{db}");
        // The moved node is at distance l_d from P_j.
        assert!(((ps + db - pj).length() - 2.0).abs() < 1e-12);
        // iso on P_j: no direction.
        assert_eq!(squareness_delta(ps, pj, pj - ps, l_d), None);
        assert_eq!(desired_length(&[]), None);
    }

    #[test]
    fn angular_by_hand() {
        // P_j at the origin, the ring (+-1,0,1), (0,+-1,1): V_b1 = (0,0,1).
        let ring = [
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(-1.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
            DVec3::new(0.0, -1.0, 1.0),
        ];
        // One plane Phi: z = 1.
        let planes = [[DVec3::new(1.0, 0.0, 1.0), DVec3::new(1.0, 1.0, 1.0), DVec3::new(0.0, 1.0, 1.0)]];
        // P_s at 45 degrees: u = (1,0,1)/sqrt2, V_b2 = (1/(2 sqrt2), 0, (1 + 1/sqrt2)/2).
        let ps = DVec3::new(0.5, 0.0, 0.5);
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let v_b2 = DVec3::new(0.5 * r, 0.0, 0.5 * (1.0 + r));
        // The line t (1,0,1) meets z = 1 at (1,0,1): l_Q = sqrt 2. l_d = 1 < l_Q: l_c = 1.
        let dc = angular_delta(ps, DVec3::ZERO, &ring, &planes, 1.0).unwrap();
        assert!(close(dc, v_b2 - ps), "{dc}");
        // l_d = 2 > l_Q: l_c = (sqrt2 + 2) / 2.
        let dc = angular_delta(ps, DVec3::ZERO, &ring, &planes, 2.0).unwrap();
        assert!(close(dc, v_b2 * (0.5 * (2f64.sqrt() + 2.0)) - ps), "{dc}");
        // No plane crossing the line (a plane containing it): l_c = l_d.
        let along = [[DVec3::ZERO, DVec3::new(1.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 1.0)]];
        let dc = angular_delta(ps, DVec3::ZERO, &ring, &along, 2.0).unwrap();
        assert!(close(dc, v_b2 * 2.0 - ps), "{dc}");
        // Eq. 18 as read is translation invariant: translate everything, same Delta_c.
        let t = DVec3::new(3.0, -2.0, 7.0);
        let ring_t = ring.map(|p| p + t);
        let planes_t = planes.map(|tri| tri.map(|p| p + t));
        let dc_t = angular_delta(ps + t, t, &ring_t, &planes_t, 1.0).unwrap();
        assert!(close(dc_t, v_b2 - ps));
        // Degenerate: P_s on P_j, or a ring that cancels.
        assert_eq!(angular_delta(DVec3::ZERO, DVec3::ZERO, &ring, &planes, 1.0), None);
        let flat = [DVec3::X, -DVec3::X];
        assert_eq!(angular_delta(ps, DVec3::ZERO, &flat, &planes, 1.0), None);
    }

    #[test]
    fn eq19_and_eq8_on_a_grid_fan() {
        assert!(close(row_delta(DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0)), DVec3::new(0.5, 1.0, 0.0)));
        // Four unit cubes around E_s = (0,0,1)-(0,0,0), N_s at the top end, in N_s's frame.
        let pj = DVec3::ZERO;
        let ns = DVec3::new(0.0, 0.0, 1.0);
        let mut hexes = Vec::new();
        let mut planes = Vec::new();
        for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
            // Frame of N_s: P1 = +x side, P3 = +y side, P4 = down the edge to P_j.
            let e = [DVec3::new(sx, 0.0, 0.0), DVec3::new(0.0, sy, 0.0), DVec3::new(0.0, 0.0, -1.0)];
            let c = unit_cube();
            hexes.push(c.map(|q| ns + e[0] * q.x + e[1] * q.y + e[2] * q.z));
            planes.push([ns + e[0], ns + e[0] + e[1], ns + e[1]]);
        }
        let ring = vec![ns + DVec3::X, ns - DVec3::X, ns + DVec3::Y, ns - DVec3::Y];
        let fan = EdgeFan { pj, hexes, ring, opposite_lengths: vec![1.0; 4], planes };
        // At its grid position the node is a fixed point.
        assert!(close(edge_contribution(ns, &fan).unwrap(), ns));
        // Pushed along E_s: iso = N_s, Delta_b and Delta_c both bring it back exactly.
        let up = DVec3::new(0.0, 0.0, 1.3);
        assert!(close(edge_contribution(up, &fan).unwrap(), ns));
        // Pushed sideways by (0.2, 0, 0): Delta_b brings it to (0,0,1); Delta_c to P_j + V_b2
        // with u = (0.2,0,1)/|.|, so the result is the mean of the two.
        let side = DVec3::new(0.2, 0.0, 1.0);
        let u = side.normalize();
        let expect = 0.5 * (ns + (u + DVec3::Z) * 0.5);
        assert!(close(edge_contribution(side, &fan).unwrap(), expect));
        assert!((expect - ns).length() < 0.3 * (side - ns).length(), "it contracts");
    }
}
