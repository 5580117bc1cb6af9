//! `hmorph diagonals SURFACE -o OUT`: the warped quads' `0-2` diagonals made to agree, so that
//! the hexes on them can (`hmorph_topo::surface::diagonals`, docs/surface.md).

use crate::error::CliError;
use hmorph_topo::surface::{orient_diagonals, prepare_surface, CheckOptions, Face};
use std::path::Path;
use std::process::ExitCode;

/// Checks the surface as `hmorph mesh` would (a surface it refuses is refused here with the same
/// error), chooses the turns on the surface as checked (duplicate nodes merged, outward), and
/// writes the file's own nodes and faces with those quads turned; prints what changed: the edges
/// between warped quads whose diagonals disagree, before and after, and the volume the surface
/// encloses on its `0-2` splits, which is what the turns change.
pub fn run(input: &Path, output: &Path, json: bool) -> Result<ExitCode, CliError> {
    let mut surface = hmorph_io::read_surface(input)?;
    let prepared = prepare_surface(surface.clone(), &CheckOptions::default())
        .map_err(|source| CliError::Surface { path: input.to_path_buf(), source })?;
    let mut turned = prepared.mesh.clone();
    let report = orient_diagonals(&mut turned);
    // The checks keep every face at its index (merging renames nodes, a reversed component
    // keeps each face's first node), and turning a quad means the same in either orientation:
    // its other diagonal becomes 0-2.
    for (face, (after, before)) in surface.faces.iter_mut().zip(turned.faces.iter().zip(&prepared.mesh.faces)) {
        if after != before {
            if let Face::Quad([a, b, c, d]) = *face {
                *face = Face::Quad([b, c, d, a]);
            }
        }
    }
    hmorph_io::write_surface(output, &surface)?;
    if json {
        super::print_json(&report)?;
    } else {
        let r = &report;
        let change = (r.volume_after - r.volume_before) / r.volume_before.abs().max(f64::MIN_POSITIVE);
        out!(
            "{} -> {}: {} warped quads, {} edges between two of them; diagonals disagree on {} -> {}; {} quads turned",
            input.display(),
            output.display(),
            r.warped_quads,
            r.warped_edges,
            r.disagreeing_before,
            r.disagreeing_after,
            r.turned_quads
        );
        out!("  enclosed volume (0-2 splits) {:.9} -> {:.9} ({change:+.3e} relative)", r.volume_before, r.volume_after);
    }
    Ok(ExitCode::SUCCESS)
}
