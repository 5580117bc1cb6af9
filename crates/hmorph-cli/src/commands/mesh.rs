//! `hmorph mesh SURFACE -o OUT [--report R.json]`: the whole pipeline: the boundary-constrained tet
//! mesh (paper steps 2-3), the advancing front that turns it into hexes (steps 4-6), and the
//! pyramids on every quad still facing tets (step 8), so the mesh written conforms with standard
//! elements. The mesh is validated before anything is written; the summary gives, per element
//! kind, the number and the share by count and by volume, as the paper's Table 2 does.

use super::quality::KindStats;
use crate::error::CliError;
use hmorph_front::{advance, FrontOptions, FrontReport};
use hmorph_pyramid::{form_pyramids, PyramidReport};
use hmorph_recover::{tetmesh_with, TetMeshOptions, TetMeshReport};
use hmorph_tetops::TetOps;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::{validate_with, ValidateOptions};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Seconds per stage.
#[derive(Serialize, Debug, Default)]
pub struct Seconds {
    /// Reading and checking the surface.
    pub check: f64,
    /// The tet mesh.
    pub tetmesh: f64,
    /// The advancing front.
    pub front: f64,
    /// The pyramids.
    pub pyramids: f64,
    /// Validating and writing the mesh.
    pub write: f64,
}

/// What `mesh` prints, and `--report` writes as one JSON object.
#[derive(Serialize, Debug)]
pub struct MeshSummary {
    /// The input surface.
    pub surface: String,
    /// The mesh written.
    pub output: String,
    /// Nodes of the final mesh.
    pub nodes: usize,
    /// Elements of all kinds.
    pub elements: usize,
    /// Per kind present (`"hex"`, `"pyramid"`, `"tet"`): count, shares, scaled Jacobian.
    pub kinds: BTreeMap<&'static str, KindStats>,
    /// Sum of the elements' volumes.
    pub volume: f64,
    /// The volume the input surface encloses.
    pub enclosed_volume: f64,
    /// The tet mesh stage's report.
    pub tetmesh: TetMeshReport,
    /// The advancing front's report.
    pub front: FrontReport,
    /// The pyramid stage's report.
    pub pyramids: PyramidReport,
    /// Seconds per stage.
    pub seconds: Seconds,
    /// Hexes formed per second of the front stage.
    pub hexes_per_second: f64,
}

/// Runs the pipeline on `surface`, writes `output` and, if asked, the JSON `report`.
pub fn run(
    surface: &Path,
    output: &Path,
    report: Option<&Path>,
    tet_opts: &TetMeshOptions,
) -> Result<ExitCode, CliError> {
    let mut seconds = Seconds::default();
    let t = Instant::now();
    let s = hmorph_io::read_surface(surface)?;
    let prepared = prepare_surface(s, &CheckOptions::default())
        .map_err(|source| CliError::Surface { path: surface.to_path_buf(), source })?;
    seconds.check = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut ops = TetOps::default();
    let (mut mesh, tet_report) = tetmesh_with(&prepared.mesh, prepared.report.enclosed_volume, &mut ops, tet_opts)
        .map_err(|e| CliError::input(surface, e.to_string()))?;
    seconds.tetmesh = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let front = advance(&mut mesh, &mut ops, &FrontOptions::default())
        .map_err(|e| CliError::input(surface, format!("advancing front: {e}")))?;
    seconds.front = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let pyramids = form_pyramids(&mut mesh, &mut ops);
    seconds.pyramids = t.elapsed().as_secs_f64();

    let t = Instant::now();
    // The finished mesh's checks: every input quad a hex or pyramid face and every element
    // positive in floating point too, so what is written is what check_mesh and solvers accept.
    let violations = validate_with(&mesh, &ValidateOptions::finished());
    if let Some(v) = violations.first() {
        return Err(CliError::input(
            surface,
            format!("internal error: the mesh is invalid ({} violations, first {v:?})", violations.len()),
        ));
    }
    let vol = mesh.to_volume();
    let stats = super::quality::report(&vol);
    hmorph_io::write_volume(output, &vol, &super::convert::standard_cell_data(&vol))?;
    seconds.write = t.elapsed().as_secs_f64();

    let hexes_per_second = if seconds.front > 0.0 { front.hexes as f64 / seconds.front } else { 0.0 };
    let summary = MeshSummary {
        surface: surface.display().to_string(),
        output: output.display().to_string(),
        nodes: stats.nodes,
        elements: stats.elements,
        kinds: stats.kinds,
        volume: stats.volume,
        enclosed_volume: prepared.report.enclosed_volume,
        tetmesh: tet_report,
        front,
        pyramids,
        seconds,
        hexes_per_second,
    };
    if let Some(r) = report {
        let json = serde_json::to_string_pretty(&summary).map_err(|e| CliError::Output(e.to_string()))?;
        hmorph_io::write_text(r, &json)?;
    }
    print(&summary)?;
    Ok(ExitCode::SUCCESS)
}

fn print(s: &MeshSummary) -> Result<(), CliError> {
    out!("{} -> {}: {} elements, {} nodes", s.surface, s.output, s.elements, s.nodes);
    super::quality::print_kinds(&s.kinds, "  ")?;
    let f = &s.front;
    out!(
        "  front: {} hexes, {} attempts, {} failed, {} fronts left, {} levels",
        f.hexes,
        f.attempts,
        f.total_failures(),
        f.fronts_left,
        f.max_level
    );
    let p = &s.pyramids;
    out!(
        "  pyramids: {} quads facing tets: {} merged, {} after a transformation, {} on a new apex; \
         {} fitted once the pyramids around them were redone; {} hexes back to tets (with {} pyramids) \
         where no pyramid fit; {} quads left",
        p.quads,
        p.merged,
        p.transformed,
        p.apex,
        p.room_retries,
        p.hexes_dissolved,
        p.pyramids_undone,
        p.quads_left
    );
    let t = &s.seconds;
    out!(
        "  seconds: check {:.3}, tet mesh {:.3}, front {:.3} ({:.0} hexes/s), pyramids {:.3}, write {:.3}",
        t.check,
        t.tetmesh,
        t.front,
        s.hexes_per_second,
        t.pyramids,
        t.write
    );
    Ok(())
}
