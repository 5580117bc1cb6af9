//! The insertion order: biased randomised rounds (BRIO), each sorted along a Hilbert curve.

use glam::DVec3;

/// The BRIO insertion order of `points`: rounds of geometrically growing size (each point's
/// round drawn from a fixed-seed hash of its index, so the order is deterministic), each round
/// sorted along a Hilbert curve.
pub fn brio_order(points: &[DVec3]) -> Vec<usize> {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in points.iter().filter(|p| p.is_finite()) {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let ext = (hi - lo).max_element().max(f64::MIN_POSITIVE);
    let mut keyed: Vec<(u32, u64, usize)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let q = ((*p - lo) / ext * 65535.0).clamp(DVec3::ZERO, DVec3::splat(65535.0));
            let h = hilbert_index([q.x as u32, q.y as u32, q.z as u32], 16);
            // Round r holds about half of the points of round r + 1: the last round is about half.
            let r = splitmix64(i as u64 ^ 0x9e37_79b9_7f4a_7c15);
            let round = 32 - (r as u32 | 1).leading_zeros().min(31);
            (round, h, i)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|k| k.2).collect()
}

fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Position along the 3D Hilbert curve of the cell `x` (each coordinate below `2^bits`), by
/// Skilling's transposition algorithm ("Programming the Hilbert curve", 2004).
pub fn hilbert_index(mut x: [u32; 3], bits: u32) -> u64 {
    let m = 1u32 << (bits - 1);
    // Inverse undo of the excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for xi in x.iter_mut() {
        *xi ^= t;
    }
    // Interleave the transposed bits, most significant first.
    let mut h = 0u64;
    for b in (0..bits).rev() {
        for xi in x {
            h = (h << 1) | ((xi >> b) & 1) as u64;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every cell of the `2^bits` grid, in curve order.
    fn curve(bits: u32) -> Vec<[u32; 3]> {
        let n = 1u32 << bits;
        let mut cells: Vec<(u64, [u32; 3])> = (0..n * n * n)
            .map(|i| {
                let c = [i % n, (i / n) % n, i / (n * n)];
                (hilbert_index(c, bits), c)
            })
            .collect();
        cells.sort_unstable();
        for w in cells.windows(2) {
            assert_ne!(w[0].0, w[1].0, "two cells share index {}", w[0].0);
        }
        assert!(cells.iter().all(|c| c.0 < 1u64 << (3 * bits)));
        cells.into_iter().map(|c| c.1).collect()
    }

    #[test]
    fn hilbert_curve_steps_between_face_neighbours() {
        for bits in 1..=4 {
            let cells = curve(bits);
            for w in cells.windows(2) {
                let d: u32 = (0..3).map(|k| w[0][k].abs_diff(w[1][k])).sum();
                assert_eq!(d, 1, "{:?} -> {:?} is not a face step (bits {bits})", w[0], w[1]);
            }
        }
    }
}
