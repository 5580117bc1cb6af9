//! The advancing front alone per fixture, from the tet mesh (made once, cloned for each run); the
//! throughput is in hexes, so criterion reports hexes per second (issue goal: 5,000 on
//! cube_cyls_fine).
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use hmorph_front::{advance, FrontOptions};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("front");
    g.sample_size(10);
    for name in ["blocky", "cube_cyls", "cube_cyls_fine"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(format!("{name}.obj"));
        let Ok(s) = hmorph_io::read_surface(&path) else { continue };
        let Ok(p) = prepare_surface(s, &CheckOptions::default()) else { continue };
        let Ok((mesh, _)) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut TetOps::default()) else { continue };
        let mut once = mesh.clone();
        let Ok(r) = advance(&mut once, &mut TetOps::default(), &FrontOptions::default()) else { continue };
        g.throughput(Throughput::Elements(r.hexes));
        g.bench_with_input(BenchmarkId::new("fixture", name), &mesh, |b, mesh| {
            b.iter_batched(
                || mesh.clone(),
                |mut m| advance(&mut m, &mut TetOps::default(), &FrontOptions::default()),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
