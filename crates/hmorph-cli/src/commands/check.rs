//! `hmorph check SURFACE`: the surface report.

use crate::error::CliError;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::Path;
use std::process::ExitCode;

/// Reads and checks the surface; prints its report. Exits 0 only when the pipeline accepts it.
pub fn run(path: &Path, json: bool, merge_tolerance: Option<f64>) -> Result<ExitCode, CliError> {
    if let Some(t) = merge_tolerance {
        if !(t.is_finite() && t >= 0.0) {
            return Err(CliError::input(path, format!("--merge-tolerance must be a finite distance >= 0, not {t}")));
        }
    }
    let surface = hmorph_io::read_surface(path)?;
    let opts = CheckOptions { merge_tolerance };
    let prepared =
        prepare_surface(surface, &opts).map_err(|source| CliError::Surface { path: path.to_path_buf(), source })?;
    let report = &prepared.report;
    if json {
        super::print_json(report)?;
    } else {
        let r = report;
        out!("{}: accepted", path.display());
        out!("  nodes {}, quads {}, triangles {}, edges {}", r.nodes, r.quads, r.triangles, r.edges);
        out!("  components {}, Euler characteristic {}, genus {}", r.components, r.euler_characteristic, r.genus);
        out!("  enclosed volume {}", r.enclosed_volume);
        if let (Some(min), Some(mean)) = (r.quad_beta_min, r.quad_beta_mean) {
            out!("  quad quality (beta, eq. 3): min {min:.4}, mean {mean:.4}");
        }
        if r.merged_nodes > 0 || r.unused_nodes_removed > 0 {
            out!("  merged {} duplicate nodes, removed {} unused nodes", r.merged_nodes, r.unused_nodes_removed);
        }
        if r.flipped {
            out!("  note: the surface was inward and has been flipped (components {:?})", r.flipped_components);
        }
        if r.warped_edges_disagreeing > 0 {
            out!(
                "  note: {} warped quads; on {} edges between two of them their 0-2 diagonals disagree, which the hexes on them must follow (`hmorph diagonals` turns them, changing the enclosed volume)",
                r.warped_quads,
                r.warped_edges_disagreeing
            );
        }
        if !r.even_quads {
            out!("  note: odd number of quads: no all-hex mesh exists (Mitchell), hex-dominant is still possible");
        }
    }
    Ok(ExitCode::SUCCESS)
}
