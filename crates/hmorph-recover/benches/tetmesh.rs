//! The whole tet mesh stage per fixture.
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("tetmesh");
    g.sample_size(10);
    for name in ["cutblock", "cube_cyls", "cube_cyls_fine"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(format!("{name}.obj"));
        let Ok(s) = hmorph_io::read_surface(&path) else { continue };
        let Ok(p) = prepare_surface(s, &CheckOptions::default()) else { continue };
        g.bench_with_input(BenchmarkId::new("fixture", name), &p, |b, p| {
            b.iter(|| tetmesh(&p.mesh, p.report.enclosed_volume, &mut TetOps::default()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
