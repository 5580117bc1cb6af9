//! `hmorph tetmesh SURFACE -o OUT`: the boundary-constrained tet mesh of a surface (paper steps
//! 2-3), validated before it is written.

use crate::error::CliError;
use hmorph_recover::{tetmesh_with, TetMeshOptions, TetMeshReport};
use hmorph_tetops::{Counters, TetOps};
use hmorph_topo::quality::tet_dihedral_angles;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::validate;
use serde::Serialize;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// What `tetmesh` prints (and `--json` writes as one object).
#[derive(Serialize, Debug)]
pub struct TetMeshSummary {
    /// Nodes of the tet mesh.
    pub nodes: usize,
    /// Tets.
    pub tets: usize,
    /// Nodes of the input surface.
    pub surface_nodes: usize,
    /// Interior nodes added by recovery (Steiner points).
    pub steiner_points: usize,
    /// Smallest dihedral angle, degrees.
    pub min_dihedral_deg: f64,
    /// Smallest Verdict scaled Jacobian.
    pub min_sj: f64,
    /// Mean Verdict scaled Jacobian.
    pub mean_sj: f64,
    /// Enclosed volume of the surface.
    pub volume: f64,
    /// The stage's own report (recovery counts, seconds per phase).
    pub stage: TetMeshReport,
    /// Transformations applied.
    pub transformations: Counters,
    /// Seconds reading and checking the surface.
    pub seconds_check: f64,
    /// Seconds for the whole stage.
    pub seconds_total: f64,
}

/// Runs the stage on `surface` and writes `output`.
pub fn run(surface: &Path, output: &Path, json: bool, tet_opts: &TetMeshOptions) -> Result<ExitCode, CliError> {
    // An output name the writers do not know fails now, not after the meshing.
    hmorph_io::check_volume_output(output)?;
    let t0 = Instant::now();
    let s = hmorph_io::read_surface(surface)?;
    let prepared = prepare_surface(s, &CheckOptions::default())
        .map_err(|source| CliError::Surface { path: surface.to_path_buf(), source })?;
    let seconds_check = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut ops = TetOps::default();
    let (mesh, report) = tetmesh_with(&prepared.mesh, prepared.report.enclosed_volume, &mut ops, tet_opts)
        .map_err(|e| CliError::input(surface, e.to_string()))?;
    let seconds_total = t1.elapsed().as_secs_f64();
    let violations = validate(&mesh);
    if let Some(v) = violations.first() {
        return Err(CliError::input(
            surface,
            format!("internal error: the tet mesh is invalid ({} violations, first {v:?})", violations.len()),
        ));
    }
    let min_dihedral = mesh.tet_ids().map(|t| tet_dihedral_angles(&mesh.tet_points(t)).0).fold(180.0, f64::min);
    let vol = mesh.to_volume();
    // The same statistics `hmorph quality` prints.
    let stats = super::quality::report(&vol);
    let (min_sj, mean_sj) = stats.kinds.get("tet").map_or((f64::NAN, f64::NAN), |k| (k.min_sj, k.mean_sj));
    hmorph_io::write_volume(output, &vol, &super::convert::standard_cell_data(&vol))?;
    let summary = TetMeshSummary {
        nodes: mesh.node_count(),
        tets: mesh.tet_count(),
        surface_nodes: prepared.mesh.points.len(),
        steiner_points: report.steiner_points_kept,
        min_dihedral_deg: min_dihedral,
        min_sj,
        mean_sj,
        volume: prepared.report.enclosed_volume,
        stage: report,
        transformations: ops.counters,
        seconds_check,
        seconds_total,
    };
    if json {
        super::print_json(&summary)?;
    } else {
        let s = &summary;
        out!(
            "{} -> {}: {} tets, {} nodes ({} Steiner points inside)",
            surface.display(),
            output.display(),
            s.tets,
            s.nodes,
            s.steiner_points
        );
        out!("  min dihedral {:.2} deg, scaled Jacobian min {:.4} mean {:.4}", s.min_dihedral_deg, s.min_sj, s.mean_sj);
        let r = &s.stage;
        out!(
            "  recovery: {} edges and {} faces missing, {} flips, {} slivers, {} diagonals flipped",
            r.missing_edges,
            r.missing_faces,
            r.recovery.flips,
            r.slivers,
            r.flipped_diagonals
        );
        out!(
            "  seconds: check {:.3}, Delaunay {:.3}, recovery {:.3}, exterior {:.3}, stage {:.3}",
            s.seconds_check,
            r.seconds_delaunay,
            r.seconds_recovery,
            r.seconds_exterior,
            s.seconds_total
        );
    }
    Ok(ExitCode::SUCCESS)
}
