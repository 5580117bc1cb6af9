//! The whole pipeline per bundled fixture: tet mesh, front, pyramids, global smoothing (`cargo bench -p
//! hmorph-pipeline`). cube_cyls_fine is measured with the CLI's own timings instead (one run takes
//! some 15 s; see docs/benchmarks.md).
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, Criterion};
use hmorph_pipeline::{read_surface, run_to, tetmesh_stage, Stage};
use std::path::Path;

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name)
}

fn pipeline(c: &mut Criterion) {
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10);
    for name in ["cube.obj", "penta.obj", "blocky.obj", "cutblock.obj", "cube_cyls.obj"] {
        let surface = read_surface(&fixture(name)).expect("bundled fixture");
        g.bench_function(name, |b| {
            b.iter(|| {
                let tets = tetmesh_stage(&surface, &Default::default()).expect("tet mesh");
                run_to(tets, Stage::Smooth, &Default::default(), &mut |_| {}).expect("front, pyramids, smoothing")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
