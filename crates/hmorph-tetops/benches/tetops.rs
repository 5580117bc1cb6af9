//! Transformations per second and Delaunay insertion rate.
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hmorph_tetops::{enclosing_box, insert_points, plan_swap23, Counters, TetOps};
use hmorph_topo::mesh::NodeId;
use hmorph_topo::{DVec3, Mesh};

fn random_points(n: usize, mut seed: u64) -> Vec<DVec3> {
    let mut next = move || {
        seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| DVec3::new(next(), next(), next())).collect()
}

fn delaunay(points: &[DVec3]) -> Mesh {
    let (mut m, _) = enclosing_box(points, 0.5);
    let mut c = Counters::default();
    insert_points(&mut m, points, &mut c);
    m
}

fn bench_insertion(c: &mut Criterion) {
    let mut g = c.benchmark_group("delaunay_insertion");
    g.sample_size(10);
    for n in [100_000usize, 1_000_000] {
        let pts = random_points(n, 7);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::new("random_points", n), &pts, |b, pts| b.iter(|| delaunay(pts)));
    }
    g.finish();
}

/// Faces of the mesh where swap23 applies (by their nodes, since tet ids change as tets are
/// replaced), with the edge the swap creates.
fn swappable(m: &Mesh, limit: usize) -> Vec<([NodeId; 3], NodeId, NodeId)> {
    let mut out = Vec::new();
    for t in m.tet_ids() {
        for f in 0..4u8 {
            if let Ok(p) = plan_swap23(m, t, f) {
                let e = p.create[0];
                out.push((m.tet_face(t, f), e[2], e[3]));
                break;
            }
        }
        if out.len() >= limit {
            break;
        }
    }
    out
}

fn bench_swaps(c: &mut Criterion) {
    let mut g = c.benchmark_group("transformations");
    let pts = random_points(17_000, 11);
    let mesh = delaunay(&pts);
    let faces = swappable(&mesh, 1000);
    g.throughput(Throughput::Elements(faces.len() as u64));
    g.bench_function(BenchmarkId::new("swap23_swap32_pairs", mesh.tet_count()), |b| {
        let mut m = mesh.clone();
        let mut ops = TetOps::default();
        b.iter(|| {
            // Each pair leaves the mesh as it was, so the same faces stay swappable.
            let mut done = 0;
            for &(tri, d, e) in &faces {
                let Some(r) = m.tets_on_face(tri).0 else {
                    continue;
                };
                let t = r.tet().unwrap_or(0);
                if ops.swap23(&mut m, t, r.face()).is_ok() && ops.swap32(&mut m, d, e).is_ok() {
                    done += 1;
                }
            }
            assert_eq!(done, faces.len(), "every pair applies and undoes itself");
        })
    });
    g.finish();
}

criterion_group!(benches, bench_insertion, bench_swaps);
criterion_main!(benches);
