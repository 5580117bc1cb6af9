//! A structured test mesh: a block of unit hexes with a front, and Kuhn tets filling the rest.

#![allow(dead_code)]

use hmorph_topo::mesh::build::kuhn_tets;
use hmorph_topo::mesh::{ElemRef, NodeId};
use hmorph_topo::{validate, DVec3, Mesh, NodeTag, Violation};

/// Cells per axis of the test grid.
pub const N: usize = 4;

/// The node at grid point `(x, y, z)`.
pub fn id(x: usize, y: usize, z: usize) -> NodeId {
    let k = N + 1;
    (x + k * (y + k * z)) as NodeId
}

/// The grid position of node `n`.
pub fn grid_pos(n: NodeId) -> DVec3 {
    let k = (N + 1) as u32;
    DVec3::new((n % k) as f64, ((n / k) % k) as f64, (n / (k * k)) as f64)
}

/// Whether cell `(x, y, z)` is a hex: the block `x < 2, y < 3, z < 2`. Its front (the faces
/// towards the tets) has a convex corner at (2,3,2), convex edges along x = 2, z = 2 and at
/// y = 3, and flat parts on x = 2, z = 2 and y = 3.
pub fn is_hex(x: usize, y: usize, z: usize) -> bool {
    x < 2 && y < 3 && z < 2
}

/// The `N^3` grid on `[0, N]^3`: outer nodes fixed, hex cells where `is_hex`, the other cells
/// split into their six Kuhn tets (conforming with each other and with the hexes' quads).
pub fn hex_front_grid() -> Mesh {
    hex_front_grid_with(is_hex)
}

/// Whether cell `(x, y, z)` is a hex in the L-shaped block `x < 2 or z < 2`: its front has a
/// concave edge along `x = 2, z = 2`, where the nodes have two all-hex edges.
pub fn is_hex_l(x: usize, _y: usize, z: usize) -> bool {
    x < 2 || z < 2
}

/// The grid of [`hex_front_grid`] with the hex cells chosen by `hex`.
pub fn hex_front_grid_with(hex: fn(usize, usize, usize) -> bool) -> Mesh {
    let mut m = Mesh::new();
    let k = N + 1;
    for z in 0..k {
        for y in 0..k {
            for x in 0..k {
                let outer = x == 0 || y == 0 || z == 0 || x == N || y == N || z == N;
                let tag = if outer { NodeTag::Boundary } else { NodeTag::Interior };
                m.add_node(DVec3::new(x as f64, y as f64, z as f64), tag);
            }
        }
    }
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let c: [NodeId; 8] = std::array::from_fn(|i| id(x + (i & 1), y + ((i >> 1) & 1), z + ((i >> 2) & 1)));
                if hex(x, y, z) {
                    m.add_hex([c[0], c[1], c[3], c[2], c[4], c[5], c[7], c[6]], 0).unwrap();
                } else {
                    for t in kuhn_tets(&m, c) {
                        m.add_tet(t).unwrap();
                    }
                }
            }
        }
    }
    m
}

/// The violations that matter here: everything but the volume bookkeeping (warped hex quads
/// split on another diagonal than the tets' make the element volumes disagree slightly).
pub fn violations(m: &Mesh) -> Vec<Violation> {
    validate(m).into_iter().filter(|v| !matches!(v, Violation::VolumeMismatch { .. })).collect()
}

/// Whether every tet and every hex corner at node `n` is positive (exact predicate).
pub fn star_positive(m: &Mesh, n: NodeId) -> bool {
    hmorph_tetops::star_positive_at(m, n, m.pos(n), &[])
}

/// Every node that some hex uses and some tet uses (the front nodes), ascending.
pub fn front_nodes(m: &Mesh) -> Vec<NodeId> {
    m.node_ids()
        .filter(|&n| {
            let s = m.star(n);
            s.iter().any(|e| e.as_tet().is_some()) && s.iter().any(|e| *e != ElemRef::tet(e.slot()))
        })
        .collect()
}

/// A small deterministic generator (splitmix64).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[-a, a]`.
    pub fn sym(&mut self, a: f64) -> f64 {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * a
    }
    /// A vector uniform in `[-a, a]^3`.
    pub fn vec(&mut self, a: f64) -> DVec3 {
        DVec3::new(self.sym(a), self.sym(a), self.sym(a))
    }
}
