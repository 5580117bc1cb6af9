//! Debug aid: prints every failed step of the front on one fixture with the front's quad.
use hmorph_front::{Advancer, FrontOptions, Step};
use hmorph_recover::tetmesh;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let s = hmorph_io::read_surface(std::path::Path::new(&path)).unwrap();
    let p = prepare_surface(s, &CheckOptions::default()).unwrap();
    let mut ops = TetOps::default();
    let (mut mesh, _) = tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
    let mut n = 0;
    while let Some(step) = adv.step(&mut mesh, &mut ops) {
        n += 1;
        match step {
            Step::Failed { front, reason } => {
                let f = adv.fronts().get(front).unwrap();
                let c = f.quad.iter().map(|&m| mesh.pos(m)).sum::<hmorph_topo::DVec3>() / 4.0;
                eprintln!(
                    "{n} FAIL {front} {reason:?} level {} state {:04b} at {c:.3} failures {}",
                    f.level, f.state, f.failures
                );
            }
            Step::Hex { hex, picked, base } => {
                let c = mesh.hex(hex).v.iter().map(|&m| mesh.pos(m)).sum::<hmorph_topo::DVec3>() / 8.0;
                eprintln!("{n} HEX {hex} picked {picked} base {base} at {c:.3}");
            }
        }
    }
}
