//! `hmorph quality MESH`: per element kind, count, shares by count and by volume, and the Verdict
//! scaled Jacobian (min, mean, histogram).

use crate::error::CliError;
use hmorph_topo::quality::{cell_scaled_jacobian, cell_volume};
use hmorph_topo::{CellKind, VolumeMesh};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;

/// Upper edges of the scaled-Jacobian histogram bins; the first bin holds everything `<= 0`.
const BIN_EDGES: [f64; 11] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

/// The statistics of one element kind.
#[derive(Serialize, Debug, Default)]
pub struct KindStats {
    /// Number of elements.
    pub count: usize,
    /// Sum of their volumes.
    pub volume: f64,
    /// Minimum scaled Jacobian.
    pub min_sj: f64,
    /// Mean scaled Jacobian.
    pub mean_sj: f64,
    /// Percentage of all elements.
    pub share_count_pct: f64,
    /// Percentage of the total volume.
    pub share_volume_pct: f64,
    /// Counts of scaled Jacobians in `(-inf, 0], (0, 0.1], ..., (0.9, 1]`.
    pub histogram: Vec<usize>,
}

/// The whole report.
#[derive(Serialize, Debug, Default)]
pub struct QualityReport {
    /// Per kind present, keyed by `"hex"`, `"pyramid"`, `"tet"`.
    pub kinds: BTreeMap<&'static str, KindStats>,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of elements of all kinds.
    pub elements: usize,
    /// Total volume.
    pub volume: f64,
}

/// Computes the report of a volume mesh.
pub fn report(mesh: &VolumeMesh) -> QualityReport {
    let mut r = QualityReport { nodes: mesh.points.len(), elements: mesh.cells.len(), ..Default::default() };
    let mut sums: BTreeMap<CellKind, f64> = BTreeMap::new();
    for c in &mesh.cells {
        let k = r.kinds.entry(c.kind().name()).or_insert_with(|| KindStats {
            min_sj: f64::INFINITY,
            histogram: vec![0; BIN_EDGES.len()],
            ..Default::default()
        });
        let sj = cell_scaled_jacobian(c, &mesh.points);
        let vol = cell_volume(c, &mesh.points);
        k.count += 1;
        k.volume += vol;
        k.min_sj = k.min_sj.min(sj);
        *sums.entry(c.kind()).or_insert(0.0) += sj;
        let bin = BIN_EDGES.iter().position(|&e| sj <= e).unwrap_or(BIN_EDGES.len() - 1);
        k.histogram[bin] += 1;
        r.volume += vol;
    }
    for (kind, sum) in sums {
        if let Some(k) = r.kinds.get_mut(kind.name()) {
            k.mean_sj = sum / k.count as f64;
            k.share_count_pct = 100.0 * k.count as f64 / r.elements as f64;
            k.share_volume_pct = if r.volume != 0.0 { 100.0 * k.volume / r.volume } else { 0.0 };
        }
    }
    r
}

/// Prints the per-kind table (count, shares by count and by volume, scaled Jacobian), each line
/// after `indent`: the one table `quality` and `mesh` both print.
pub fn print_kinds(kinds: &BTreeMap<&'static str, KindStats>, indent: &str) -> Result<(), CliError> {
    out!("{indent}{:<8} {:>9} {:>9} {:>9} {:>8} {:>8}", "kind", "count", "% count", "% volume", "SJ min", "SJ mean");
    for (name, k) in kinds {
        out!(
            "{indent}{:<8} {:>9} {:>9.2} {:>9.2} {:>8.4} {:>8.4}",
            name,
            k.count,
            k.share_count_pct,
            k.share_volume_pct,
            k.min_sj,
            k.mean_sj
        );
    }
    Ok(())
}

/// Reads the mesh and prints its report.
pub fn run(path: &Path, json: bool) -> Result<ExitCode, CliError> {
    let mesh = hmorph_io::read_volume(path)?;
    if mesh.cells.is_empty() {
        return Err(CliError::input(path, "no tet, pyramid or hex cells"));
    }
    let r = report(&mesh);
    if json {
        super::print_json(&r)?;
        return Ok(ExitCode::SUCCESS);
    }
    out!("{}: {} nodes, {} elements, volume {}", path.display(), r.nodes, r.elements, r.volume);
    print_kinds(&r.kinds, "")?;
    for (name, k) in &r.kinds {
        let bins: Vec<String> = k.histogram.iter().map(|n| n.to_string()).collect();
        out!("{name} scaled Jacobian histogram (<=0, then tenths up to 1): {}", bins.join(" "));
    }
    Ok(ExitCode::SUCCESS)
}
