//! The hex numbering of the paper's Figure 6, seen from one corner.
//!
//! The paper numbers a hex's nodes relative to the node `N_s` being smoothed: `P_0 = N_s`, `P_1`,
//! `P_3`, `P_4` its three edge neighbours, `P_2`, `P_5`, `P_7` the far corners of the three faces at
//! `N_s` (`P_2` on the face `0-1-3`, `P_5` on `0-1-4`, `P_7` on `0-3-4`) and `P_6` the opposite
//! corner. Equation 7 pins this down: `P_3 - P_2`, `P_4 - P_5` and `P_7 - P_6` must be the edges
//! parallel to `P_1 - P_0`, which is exactly VTK's pattern with `N_s` put at node 0. The frame is
//! therefore VTK's unit-cube pattern reflected so that `N_s` is at the origin; a reflection only
//! mirrors it, and every equation using it (5-7, 9-10) is symmetric in the three directions.

/// Unit-cube coordinates of the VTK hex nodes (and of the local Figure 6 nodes, same pattern).
const COORDS: [[u8; 3]; 8] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];

/// The node index (VTK or local, same pattern) at unit-cube coordinates `c`.
fn index_of(c: [u8; 3]) -> usize {
    // The inverse of COORDS: x + 2y + 4z is 0 1 3 2 4 5 7 6 for the VTK nodes 0..8.
    const INV: [usize; 8] = [0, 1, 3, 2, 4, 5, 7, 6];
    INV[((c[0] & 1) + 2 * (c[1] & 1) + 4 * (c[2] & 1)) as usize]
}

/// The Figure 6 frame of a hex seen from its VTK corner `corner` (`0..8`): entry `l` is the VTK
/// index of local node `P_l`, so entry 0 is `corner`. `None` for a corner outside `0..8`.
pub fn hex_frame(corner: usize) -> Option<[usize; 8]> {
    let c = *COORDS.get(corner)?;
    Some(std::array::from_fn(|l| {
        let lc = COORDS[l];
        index_of([c[0] ^ lc[0], c[1] ^ lc[1], c[2] ^ lc[2]])
    }))
}

/// The local node at the "union" of two local nodes' coordinates: the far corner of the face
/// spanned at `P_0` by two edge neighbours, or the neighbour shared by `a` and `b`.
pub fn local_join(a: usize, b: usize) -> Option<usize> {
    let (ca, cb) = (COORDS.get(a)?, COORDS.get(b)?);
    Some(index_of([ca[0] | cb[0], ca[1] | cb[1], ca[2] | cb[2]]))
}

/// The local edge neighbours of `P_0`: `P_1`, `P_3`, `P_4`.
pub const NEIGHBOURS: [usize; 3] = [1, 3, 4];

#[cfg(test)]
mod tests {
    use super::*;
    use hmorph_topo::mesh::HEX_EDGES;

    fn adjacent(a: usize, b: usize) -> bool {
        HEX_EDGES.iter().any(|e| (e[0] == a && e[1] == b) || (e[0] == b && e[1] == a))
    }

    #[test]
    fn every_frame_is_a_relabelling_that_keeps_edges() {
        for corner in 0..8 {
            let f = hex_frame(corner).unwrap();
            assert_eq!(f[0], corner);
            let mut sorted = f;
            sorted.sort_unstable();
            assert_eq!(sorted, [0, 1, 2, 3, 4, 5, 6, 7], "corner {corner}: a permutation");
            // Local edges are VTK edges: the frame is a symmetry of the cube.
            for e in HEX_EDGES {
                assert!(adjacent(f[e[0]], f[e[1]]), "corner {corner}: local edge {e:?}");
            }
        }
        assert_eq!(hex_frame(8), None);
    }

    #[test]
    fn figure_6_roles() {
        // From corner 6 (1,1,1): neighbours 7, 5, 2 at local 1, 3, 4; far corner 0.
        let f = hex_frame(6).unwrap();
        assert_eq!([f[1], f[3], f[4]], [7, 5, 2]);
        assert_eq!(f[6], 0);
        assert_eq!(local_join(1, 3), Some(2));
        assert_eq!(local_join(1, 4), Some(5));
        assert_eq!(local_join(3, 4), Some(7));
        assert_eq!(local_join(9, 1), None);
    }
}
