//! One tet mesh of a fixture (at a given refinement radius factor) through the front and the
//! pyramids, printing the front's counters and the pyramid stage's result or error:
//! `cargo run --release -p hmorph-pipeline --example diag_rf cube_cyls.obj 0.863`.
use hmorph_pipeline::stages::{front_stage, pyramid_stage};
use hmorph_pipeline::{read_surface, tetmesh_stage, RunOptions};
use hmorph_recover::refine::RefineOptions;
use hmorph_recover::TetMeshOptions;
use std::path::Path;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let usage = "usage: diag_rf FIXTURE RADIUS_FACTOR";
    let name = std::env::args().nth(1).ok_or(usage)?;
    let rf: f64 = std::env::args().nth(2).ok_or(usage)?.parse()?;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(&name);
    let surface = read_surface(&path)?;
    let refine = RefineOptions { radius_factor: rf, ..RefineOptions::default() };
    let tets = tetmesh_stage(&surface, &TetMeshOptions { refine })?;
    let o = RunOptions::default();
    let front = front_stage(tets, &o.front, &o.limits, &mut |_| {})?;
    println!("front {:?}", front.front.as_ref().map(|r| (r.hexes, r.top_merges, r.seams)));
    let mut m = front.mesh.clone();
    let t = std::time::Instant::now();
    let r = hmorph_pyramid::form_pyramids(&mut m, &mut hmorph_tetops::TetOps::default());
    println!("plain pyramids {:.2} s: {r:?}", t.elapsed().as_secs_f64());
    let t = std::time::Instant::now();
    let res = pyramid_stage(front, o.global.as_ref());
    println!("pyramid stage {:.2} s", t.elapsed().as_secs_f64());
    match res {
        Ok(p) => println!("ok {:?}", p.pyramids),
        Err(e) => println!("err {e}"),
    }
    Ok(())
}
