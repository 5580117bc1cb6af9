//! Reading speed of the OBJ and MSH readers on the bundled fixtures.
#![allow(missing_docs)] // criterion_group! generates an undocumented public function

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hmorph_io::{read_msh_surface, read_msh_volume, read_obj, write_msh_surface, write_msh_volume};
use hmorph_topo::{Cell, DVec3, VolumeMesh};
use std::hint::black_box;

fn fixture(name: &str) -> Vec<u8> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/").to_string() + name;
    std::fs::read(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

/// An n x n x n block of unit hexes, for a volume MSH of known size.
fn hex_block(n: u32) -> VolumeMesh {
    let id = |i: u32, j: u32, k: u32| (k * (n + 1) + j) * (n + 1) + i;
    let mut points = Vec::new();
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                points.push(DVec3::new(i as f64, j as f64, k as f64) * 0.1);
            }
        }
    }
    let mut cells = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                cells.push(Cell::Hex([
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ]));
            }
        }
    }
    VolumeMesh { points, cells, levels: None }
}

fn bench_read(c: &mut Criterion) {
    let mut g = c.benchmark_group("read");
    for name in ["cube_cyls.obj", "cube_cyls_fine.obj"] {
        let data = fixture(name);
        g.throughput(Throughput::Bytes(data.len() as u64));
        g.bench_function(format!("obj/{name}"), |b| b.iter(|| read_obj(black_box(&data)).expect("fixture reads")));
    }

    let surface = read_obj(&fixture("cube_cyls_fine.obj")).expect("fixture reads");
    let mut msh = Vec::new();
    write_msh_surface(&mut msh, &surface).expect("surface writes");
    g.throughput(Throughput::Bytes(msh.len() as u64));
    g.bench_function("msh/surface_cube_cyls_fine", |b| {
        b.iter(|| read_msh_surface(black_box(&msh)).expect("msh reads"))
    });

    let mut vol = Vec::new();
    write_msh_volume(&mut vol, &hex_block(30)).expect("volume writes");
    g.throughput(Throughput::Bytes(vol.len() as u64));
    g.bench_function("msh/volume_hex_block_30", |b| b.iter(|| read_msh_volume(black_box(&vol)).expect("msh reads")));
    g.finish();
}

criterion_group!(benches, bench_read);
criterion_main!(benches);
