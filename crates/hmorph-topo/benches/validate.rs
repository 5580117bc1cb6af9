//! The validator on Freudenthal grids of unit cubes (6 tets per cube).
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use hmorph_topo::mesh::build::kuhn_grid;
use hmorph_topo::validate;

fn bench_validate(c: &mut Criterion) {
    let mut g = c.benchmark_group("validate");
    g.sample_size(10);
    for n in [10usize, 25] {
        let m = kuhn_grid(n);
        g.throughput(Throughput::Elements(m.tet_count() as u64));
        g.bench_with_input(BenchmarkId::new("kuhn_grid_tets", m.tet_count()), &m, |b, m| {
            b.iter(|| {
                let v = validate(m);
                assert!(v.is_empty());
                v
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_validate);
criterion_main!(benches);
