//! How much the front's result depends on the exact tet mesh it starts from: each fixture's tet
//! stage is run with the refinement's radius factor at 0.8, 0.85, 0.9 (the default), 0.95 and
//! 1.0 (fewer interior nodes as it grows), and the front on each; one line per fixture with the
//! tets, hexes, hex share by volume and levels of each run. A front that only reaches its figure
//! at one setting is lucky, not robust. `cargo run --release -p hmorph-front --example
//! robust_probe cube.obj penta.obj`.

use hmorph_front::{advance, FrontOptions};
use hmorph_recover::refine::RefineOptions;
use hmorph_recover::{tetmesh_with, TetMeshOptions};
use hmorph_tetops::TetOps;
use hmorph_topo::quality::hex_volume;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::Path;

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    for name in names {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(&name);
        let s = hmorph_io::read_surface(&path).unwrap();
        let p = prepare_surface(s, &CheckOptions::default()).unwrap();
        let mut line = format!("{name}:");
        for rf in [0.8, 0.85, 0.9, 0.95, 1.0] {
            let refine = RefineOptions { radius_factor: rf, ..RefineOptions::default() };
            let mut ops = TetOps::default();
            let (mut mesh, _) =
                tetmesh_with(&p.mesh, p.report.enclosed_volume, &mut ops, &TetMeshOptions { refine }).unwrap();
            let tets0 = mesh.tet_count();
            let r = advance(&mut mesh, &mut ops, &FrontOptions::default()).unwrap();
            let hv: f64 = mesh.hex_ids().map(|h| hex_volume(&mesh.hex(h).v.map(|n| mesh.pos(n)))).sum();
            line += &format!(
                " [{rf}: {tets0}t {}h {:.1}% L{}]",
                r.hexes,
                100.0 * hv / p.report.enclosed_volume,
                r.max_level
            );
        }
        println!("{line}");
    }
}
