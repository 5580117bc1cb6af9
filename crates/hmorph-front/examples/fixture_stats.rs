//! Prints, per fixture, what the advancing front makes of it: hexes, hex share by volume, the
//! least hex scaled Jacobian, the time of the front alone, the failures by reason, and whether
//! the final mesh validates. `cargo run --release -p hmorph-front --example fixture_stats`.

mod common;

use hmorph_front::{advance, FrontOptions};
use hmorph_topo::quality::{hex_scaled_jacobian, hex_volume};
use hmorph_topo::validate;
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let default = ["cube.obj", "penta.obj", "blocky.obj", "cutblock.obj", "cube_cyls.obj", "cube_cyls_fine.obj"];
    let names: Vec<String> = if names.is_empty() { default.iter().map(|s| s.to_string()).collect() } else { names };
    for name in names {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(&name);
        let (mut mesh, mut ops, enclosed) = common::tet_mesh_of(&path)?;
        let tets0 = mesh.tet_count();
        let t0 = Instant::now();
        let report = advance(&mut mesh, &mut ops, &FrontOptions::default())?;
        let secs = t0.elapsed().as_secs_f64();
        let mut hv = 0.0;
        let mut min_sj = f64::INFINITY;
        for h in mesh.hex_ids() {
            let pts = mesh.hex(h).v.map(|n| mesh.pos(n));
            hv += hex_volume(&pts);
            min_sj = min_sj.min(hex_scaled_jacobian(&pts));
        }
        let violations = validate(&mesh).len();
        println!(
            "{name}: tets before {tets0}, hexes {}, tets left {}, hex volume {:.2}%, min hex SJ {:.3}, {:.3} s ({:.0} hexes/s), violations {violations}",
            mesh.hex_count(),
            mesh.tet_count(),
            100.0 * hv / enclosed,
            min_sj,
            secs,
            report.hexes as f64 / secs.max(1e-9)
        );
        println!("  {}", serde_json::to_string(&report)?);
    }
    Ok(())
}
