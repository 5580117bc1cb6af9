//! The pyramid stage alone per fixture, on the mesh the front leaves (made once, cloned for each
//! run); the throughput is in quads facing tets.
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use hmorph_front::{advance, FrontOptions};
use hmorph_pyramid::{form_pyramids, quads_facing_tets};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("pyramids");
    g.sample_size(10);
    for name in ["blocky", "cube_cyls", "cube_cyls_fine"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(format!("{name}.obj"));
        let Ok(s) = hmorph_io::read_surface(&path) else { continue };
        let Ok(p) = prepare_surface(s, &CheckOptions::default()) else { continue };
        let mut ops = TetOps::default();
        let Ok((mut mesh, _)) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops) else { continue };
        if advance(&mut mesh, &mut ops, &FrontOptions::default()).is_err() {
            continue;
        }
        g.throughput(Throughput::Elements(quads_facing_tets(&mesh).len() as u64));
        g.bench_with_input(BenchmarkId::new("fixture", name), &mesh, |b, mesh| {
            b.iter_batched(
                || mesh.clone(),
                |mut m| form_pyramids(&mut m, &mut TetOps::default()),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
