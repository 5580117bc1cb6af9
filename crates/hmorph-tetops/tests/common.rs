//! Shared builders for the tetops tests.
#![allow(dead_code)]

use hmorph_topo::geom::tet_volume;
use hmorph_topo::mesh::*;
use hmorph_topo::{DVec3, Mesh, NodeTag};

/// Adds the tets, each put in positive order.
pub fn add_positive(m: &mut Mesh, tets: &[[NodeId; 4]]) {
    for &t in tets {
        let mut t = t;
        let p = t.map(|n| m.pos(n));
        if tet_volume(p[0], p[1], p[2], p[3]) < 0.0 {
            t.swap(0, 1);
        }
        m.add_tet(t).expect("test tets fit");
    }
}

/// Two tets on the triangle (a, b, c) in z = 0, apexes d below and e above.
pub fn bipyramid(e: DVec3) -> (Mesh, [NodeId; 5]) {
    let mut m = Mesh::new();
    let a = m.add_node(DVec3::new(0.0, 0.0, 0.0), NodeTag::Interior);
    let b = m.add_node(DVec3::new(1.0, 0.0, 0.0), NodeTag::Interior);
    let c = m.add_node(DVec3::new(0.0, 1.0, 0.0), NodeTag::Interior);
    let d = m.add_node(DVec3::new(0.3, 0.3, -1.0), NodeTag::Interior);
    let e = m.add_node(e, NodeTag::Interior);
    add_positive(&mut m, &[[a, b, c, d], [a, b, c, e]]);
    (m, [a, b, c, d, e])
}

/// The shell of N tets around the edge (0,0,-h)-(0,0,h) with the ring nodes given.
pub fn ring_shell(ring: &[DVec3], h: f64) -> (Mesh, NodeId, NodeId) {
    let mut m = Mesh::new();
    let a = m.add_node(DVec3::new(0.0, 0.0, -h), NodeTag::Interior);
    let b = m.add_node(DVec3::new(0.0, 0.0, h), NodeTag::Interior);
    let r: Vec<NodeId> = ring.iter().map(|&p| m.add_node(p, NodeTag::Interior)).collect();
    let n = r.len();
    let tets: Vec<[NodeId; 4]> = (0..n).map(|i| [a, b, r[i], r[(i + 1) % n]]).collect();
    add_positive(&mut m, &tets);
    (m, a, b)
}

/// A regular N-gon of radius 1 in z = 0.
pub fn ngon(n: usize) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            DVec3::new(t.cos(), t.sin(), 0.0)
        })
        .collect()
}

/// Sum of the live tets' volumes.
pub fn total_volume(m: &Mesh) -> f64 {
    m.tet_ids()
        .map(|t| {
            let p = m.tet_points(t);
            tet_volume(p[0], p[1], p[2], p[3])
        })
        .sum()
}
