//! `hmorph diagonals SURFACE -o OUT`: the warped quads' `0-2` diagonals made to agree, so that
//! the hexes on them can (`hmorph_topo::surface::diagonals`, docs/surface.md).

use crate::error::CliError;
use hmorph_topo::surface::{orient_diagonals, prepare_surface, CheckOptions};
use std::path::Path;
use std::process::ExitCode;

/// Checks the surface as `hmorph mesh` would (a surface it refuses is refused here with the same
/// error), then writes the file's own nodes and faces with the warped quads turned, and prints
/// what changed: the edges between warped quads whose diagonals disagree, before and after, and
/// the volume the surface encloses on its `0-2` splits, which is what the turns change.
pub fn run(input: &Path, output: &Path, json: bool) -> Result<ExitCode, CliError> {
    let mut surface = hmorph_io::read_surface(input)?;
    prepare_surface(surface.clone(), &CheckOptions::default())
        .map_err(|source| CliError::Surface { path: input.to_path_buf(), source })?;
    let report = orient_diagonals(&mut surface);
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
        out!(
            "  enclosed volume (0-2 splits) {:.9} -> {:.9} ({change:+.3e} relative)",
            r.volume_before.abs(),
            r.volume_after.abs()
        );
    }
    Ok(ExitCode::SUCCESS)
}
