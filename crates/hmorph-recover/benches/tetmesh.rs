//! The whole tet mesh stage per fixture, and on the large model: the 100,000-quad cube
//! (`generate::cube(129, 1.0)`) at grading 0.5, the comparison with TetGen (about 30 s a
//! run: `cargo bench -p hmorph-recover --bench tetmesh -- large`; TetGen's figure comes from
//! `tools/tetgen_compare.py`, see docs/tetmesh.md).
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hmorph_recover::refine::RefineOptions;
use hmorph_recover::{tetmesh, tetmesh_with, TetMeshOptions};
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

fn large(c: &mut Criterion) {
    let mut g = c.benchmark_group("large");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(300));
    let Ok(p) = prepare_surface(hmorph_topo::surface::generate::cube(129, 1.0), &CheckOptions::default()) else {
        return;
    };
    let opts = TetMeshOptions { refine: RefineOptions { grading: 0.5, ..RefineOptions::default() } };
    g.bench_function("cube_129_grading_0.5", |b| {
        b.iter(|| tetmesh_with(&p.mesh, p.report.enclosed_volume, &mut TetOps::default(), &opts))
    });
    g.finish();
}

criterion_group!(benches, bench, large);
criterion_main!(benches);
