//! `cargo run --release -p hmorph-pyramid --example pyramids_on_tetmesh SURFACE OUT.vtu`: the tet
//! mesh of a surface with a pyramid on every boundary quad, written for inspection (and for
//! `check_mesh.py`, which then sees the input quads themselves as the boundary).

use hmorph_pyramid::form_pyramids;
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (Some(input), Some(output)) = (args.next(), args.next()) else {
        return Err("usage: pyramids_on_tetmesh SURFACE OUT.vtu".into());
    };
    let s = hmorph_io::read_surface(&PathBuf::from(&input))?;
    let p = prepare_surface(s, &CheckOptions::default())?;
    let mut ops = TetOps::default();
    let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops)?;
    let r = form_pyramids(&mut mesh, &mut ops);
    println!("{input}: {r:?}");
    let v = hmorph_topo::validate(&mesh);
    if !v.is_empty() {
        return Err(format!("{} violations, first {:?}", v.len(), v[0]).into());
    }
    hmorph_io::write_volume(&PathBuf::from(output), &mesh.to_volume(), &[])?;
    Ok(())
}
