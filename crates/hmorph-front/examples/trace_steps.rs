//! Steps through the advancing front on one surface and prints, per layer, the hexes formed, and
//! per level of the picked front, its failures by reason and base state (the 4-bit field of
//! 3.5), with the seconds spent in steps that formed a hex, failed, or seamed.
//! `cargo run --release -p hmorph-front --example trace_steps SURFACE`; `TRACE_V=1` also prints
//! every failure with the centre of its front, `TRACE_SIZE=1` the mean hex edge per layer, and
//! `TRACE_NO_FOLDS=1` runs without `FrontOptions::refuse_folds` (the other runs use the default options); `TRACE_DEEP=1` counts the hexes by
//! band of ten layers and by how many of their faces they share with other hexes.
mod common;

use hmorph_front::{Advancer, FrontOptions, Step};
use std::collections::BTreeMap;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: trace_steps SURFACE")?;
    let (mut mesh, mut ops, _) = common::tet_mesh_of(std::path::Path::new(&path))?;
    // `TRACE_NO_FOLDS=1`: without `FrontOptions::refuse_folds` (on by default).
    let opts = FrontOptions { refuse_folds: std::env::var("TRACE_NO_FOLDS").is_err(), ..FrontOptions::default() };
    let mut adv = Advancer::new(&mesh, &ops, opts)?;
    let mut hexes: BTreeMap<u32, u32> = BTreeMap::new();
    let mut edges: BTreeMap<u32, (f64, u32)> = BTreeMap::new();
    let mut fails: BTreeMap<(u32, String, u8), u32> = BTreeMap::new();
    let verbose = std::env::var("TRACE_V").is_ok();
    // Seconds in steps that formed a hex, failed, or seamed (seams and top merges).
    let mut seconds = [0.0f64; 3];
    loop {
        let t = Instant::now();
        let Some(step) = adv.step(&mut mesh, &mut ops) else { break };
        let dt = t.elapsed().as_secs_f64();
        match step {
            Step::Hex { hex, .. } => {
                seconds[0] += dt;
                *hexes.entry(mesh.hex(hex).level).or_default() += 1;
                if std::env::var("TRACE_SIZE").is_ok() {
                    let p = mesh.hex(hex).v.map(|n| mesh.pos(n));
                    let e = hmorph_topo::mesh::HEX_EDGES.iter().map(|&[i, j]| p[i].distance(p[j])).sum::<f64>() / 12.0;
                    let en = edges.entry(mesh.hex(hex).level).or_insert((0.0, 0));
                    en.0 += e;
                    en.1 += 1;
                }
            }
            Step::Failed { front, reason } => {
                seconds[1] += dt;
                let Some(f) = adv.fronts().get(front) else { continue };
                *fails.entry((f.level, format!("{reason:?}"), f.state)).or_default() += 1;
                if verbose {
                    let c = f.quad.iter().map(|&n| mesh.pos(n)).sum::<hmorph_topo::DVec3>() / 4.0;
                    println!(
                        "fail level {} state {:04b} {reason:?} at {:.3} {:.3} {:.3}",
                        f.level, f.state, c.x, c.y, c.z
                    );
                }
            }
            Step::Seam { .. } | Step::TopMerge { .. } => seconds[2] += dt,
        }
    }
    println!("hexes per layer {hexes:?}");
    if std::env::var("TRACE_DEEP").is_ok() {
        let mut faces: BTreeMap<[u32; 4], u32> = BTreeMap::new();
        for h in mesh.hex_ids() {
            for f in hmorph_topo::mesh::HEX_FACES {
                let mut k = f.map(|i| mesh.hex(h).v[i]);
                k.sort_unstable();
                *faces.entry(k).or_default() += 1;
            }
        }
        let mut hist: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for h in mesh.hex_ids() {
            let shared = hmorph_topo::mesh::HEX_FACES
                .iter()
                .filter(|f| {
                    let mut k = f.map(|i| mesh.hex(h).v[i]);
                    k.sort_unstable();
                    faces[&k] > 1
                })
                .count() as u32;
            let band = mesh.hex(h).level / 10;
            *hist.entry((band, shared)).or_default() += 1;
        }
        println!("(level band of 10, faces shared with hexes): count {hist:?}");
    }
    if !edges.is_empty() {
        let m: Vec<String> = edges.iter().map(|(l, (e, n))| format!("{l}: {:.3}", e / *n as f64)).collect();
        println!("mean hex edge per layer {}", m.join(", "));
    }
    println!("seconds in steps: hex {:.3}, failed {:.3}, seam {:.3}", seconds[0], seconds[1], seconds[2]);
    for ((l, r, s), n) in &fails {
        println!("level {l} {r} state {s:04b}: {n}");
    }
    Ok(())
}
