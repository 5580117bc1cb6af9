#![allow(missing_docs)] // criterion_group! generates undocumented items.
//! Timing of `prepare_surface` on large all-quad surfaces (the self-intersection search dominates).

use criterion::{criterion_group, criterion_main, Criterion};
use hmorph_topo::surface::generate::cube;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::DVec3;

fn bench(c: &mut Criterion) {
    // 6 * 130^2 = 101,400 quads, rotated so that no face is axis-aligned.
    let mut m = cube(130, 1.0);
    let rot = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    for p in &mut m.points {
        *p = rot * *p;
    }
    let mut g = c.benchmark_group("prepare_surface");
    g.sample_size(10);
    g.bench_function("cube_101400_quads", |b| {
        b.iter(|| prepare_surface(m.clone(), &CheckOptions::default()).map(|p| p.report.quads))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
