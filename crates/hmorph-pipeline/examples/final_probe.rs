//! How much the final mesh's hex share depends on the exact tet mesh the front starts from: each
//! fixture's tet stage runs with the refinement's radius factor at `PROBE_N` (default 5) evenly
//! spaced values from 0.8 to 1.0 (0.9 is the default), the whole pipeline on each (front,
//! pyramids, global smoothing, as `hmorph mesh` runs it), and one line per fixture gives the
//! hexes and the hex share by volume of each run, their mean and the mean's standard error. The
//! front's result moves by a few percent with any change of order, so a change is judged by these
//! means, not by one run (docs/front.md).
//! `cargo run --release -p hmorph-pipeline --example final_probe blocky.obj cutblock.obj`.

use hmorph_pipeline::{read_surface, run_to, tetmesh_stage, RunOptions, Stage};
use hmorph_recover::refine::RefineOptions;
use hmorph_recover::TetMeshOptions;
use hmorph_topo::quality::hex_volume;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for name in std::env::args().skip(1) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(&name);
        let surface = read_surface(&path)?;
        let mut line = format!("{name}:");
        let n: usize = std::env::var("PROBE_N").ok().and_then(|v| v.parse().ok()).unwrap_or(5).max(2);
        let factors: Vec<f64> = (0..n).map(|i| 0.8 + 0.2 * i as f64 / (n - 1) as f64).collect();
        let mut shares = Vec::with_capacity(n);
        for &rf in &factors {
            let refine = RefineOptions { radius_factor: rf, ..RefineOptions::default() };
            let tets = tetmesh_stage(&surface, &TetMeshOptions { refine })?;
            let done = run_to(tets, Stage::Smooth, &RunOptions::default(), &mut |_| {})?;
            let m = &done.mesh;
            let hv: f64 = m.hex_ids().map(|h| hex_volume(&m.hex(h).v.map(|n| m.pos(n)))).sum();
            let share = 100.0 * hv / done.enclosed_volume;
            shares.push(share);
            line += &format!(" [{rf:.3}: {} hexes, {share:.1}%]", m.hex_count());
        }
        let mean = shares.iter().sum::<f64>() / n as f64;
        let var = shares.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        println!("{line} mean {mean:.2}% (standard error {:.2})", (var / n as f64).sqrt());
    }
    Ok(())
}
