//! How much the final mesh's hex share depends on the exact tet mesh the front starts from: each
//! fixture's tet stage runs with the refinement's radius factor at 0.8, 0.85, 0.9 (the default),
//! 0.95 and 1.0, the whole pipeline on each (front, pyramids, global smoothing, as `hmorph mesh`
//! runs it), and one line per fixture gives the hexes and the hex share by volume of each run and
//! their mean. The front's result moves by a few percent with any change of order, so a change is
//! judged by these means, not by one run (docs/front.md).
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
        let mut sum = 0.0;
        let factors = [0.8, 0.85, 0.9, 0.95, 1.0];
        for rf in factors {
            let refine = RefineOptions { radius_factor: rf, ..RefineOptions::default() };
            let tets = tetmesh_stage(&surface, &TetMeshOptions { refine })?;
            let done = run_to(tets, Stage::Smooth, &RunOptions::default(), &mut |_| {})?;
            let m = &done.mesh;
            let hv: f64 = m.hex_ids().map(|h| hex_volume(&m.hex(h).v.map(|n| m.pos(n)))).sum();
            let share = 100.0 * hv / done.enclosed_volume;
            sum += share;
            line += &format!(" [{rf}: {} hexes, {share:.1}%]", m.hex_count());
        }
        println!("{line} mean {:.2}%", sum / factors.len() as f64);
    }
    Ok(())
}
