//! Local smoothing throughput: one row node and one corner node of a hex block with a tet front,
//! perturbed and smoothed once per iteration.
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, Criterion};
use hmorph_smooth::smooth_node;
use hmorph_topo::mesh::build::kuhn_tets;
use hmorph_topo::mesh::NodeId;
use hmorph_topo::{DVec3, Mesh, NodeTag};

const N: usize = 4;

fn id(x: usize, y: usize, z: usize) -> NodeId {
    (x + (N + 1) * (y + (N + 1) * z)) as NodeId
}

/// Hex cells where `x < 2, y < 3, z < 2`, Kuhn tets elsewhere, outer nodes fixed.
fn grid() -> Mesh {
    let mut m = Mesh::new();
    for z in 0..=N {
        for y in 0..=N {
            for x in 0..=N {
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
                if x < 2 && y < 3 && z < 2 {
                    m.add_hex([c[0], c[1], c[3], c[2], c[4], c[5], c[7], c[6]], 0).expect("hex");
                } else {
                    for t in kuhn_tets(&m, c) {
                        m.add_tet(t).expect("Kuhn tets conform");
                    }
                }
            }
        }
    }
    m
}

fn bench(c: &mut Criterion) {
    let base = grid();
    for (name, n) in [("row", id(1, 1, 2)), ("corner", id(2, 3, 2))] {
        let mut m = base.clone();
        let home = m.pos(n);
        c.bench_function(&format!("smooth_node {name}"), |b| {
            b.iter(|| {
                m.set_pos(n, home + DVec3::new(0.1, -0.05, 0.08));
                smooth_node(&mut m, n, None).expect("smoothable")
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
