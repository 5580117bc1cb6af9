//! `hmorph table2`: meshes the bundled fixtures of the paper's models (built into the binary, so
//! it runs anywhere) and prints the paper's Table 2 beside hmorph's figures.

use super::quality::{report, QualityReport};
use crate::error::CliError;
use hmorph_pipeline::{check_surface, run_tries, Stage, DEFAULT_TRIES};
use rayon::prelude::*;
use serde::Serialize;
use std::process::ExitCode;

/// One column of Table 2: a model's figures.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Column {
    /// Tets: number, % of elements, % of volume.
    pub tets: (usize, f64, f64),
    /// Pyramids: number, % of elements, % of volume.
    pub pyramids: (usize, f64, f64),
    /// Hexes: number, % of elements, % of volume.
    pub hexes: (usize, f64, f64),
    /// Elements of all kinds.
    pub elements: usize,
    /// Nodes.
    pub nodes: usize,
}

/// A model of Table 2: its name there, the bundled fixture, and the paper's column.
struct Model {
    name: &'static str,
    fixture: &'static str,
    surface: &'static str,
    paper: Column,
}

/// The paper's Table 2 (Owen & Saigal 2000), for the four models bundled (the Throw model is
/// not available).
const MODELS: [Model; 4] = [
    Model {
        name: "Blocky",
        fixture: "blocky.obj",
        surface: include_str!("../../../../fixtures/blocky.obj"),
        paper: Column {
            tets: (0, 0.0, 0.0),
            pyramids: (0, 0.0, 0.0),
            hexes: (758, 100.0, 100.0),
            elements: 758,
            nodes: 1252,
        },
    },
    Model {
        name: "Penta",
        fixture: "penta.obj",
        surface: include_str!("../../../../fixtures/penta.obj"),
        paper: Column {
            tets: (0, 0.0, 0.0),
            pyramids: (0, 0.0, 0.0),
            hexes: (80, 100.0, 100.0),
            elements: 80,
            nodes: 155,
        },
    },
    Model {
        name: "Cutblock",
        fixture: "cutblock.obj",
        surface: include_str!("../../../../fixtures/cutblock.obj"),
        paper: Column {
            tets: (243, 24.4, 1.37),
            pyramids: (114, 11.45, 1.45),
            hexes: (639, 64.16, 97.18),
            elements: 996,
            nodes: 1047,
        },
    },
    Model {
        name: "Cube w/cyls",
        fixture: "cube_cyls.obj",
        surface: include_str!("../../../../fixtures/cube_cyls.obj"),
        paper: Column {
            tets: (5888, 66.82, 7.58),
            pyramids: (0, 0.0, 0.0),
            hexes: (2924, 33.18, 92.42),
            elements: 8812,
            nodes: 4922,
        },
    },
];

/// The column of a finished mesh's quality report.
fn column(r: &QualityReport) -> Column {
    let kind = |k: &str| r.kinds.get(k).map_or((0, 0.0, 0.0), |k| (k.count, k.share_count_pct, k.share_volume_pct));
    Column { tets: kind("tet"), pyramids: kind("pyramid"), hexes: kind("hex"), elements: r.elements, nodes: r.nodes }
}

/// One model meshed: the paper's column and ours.
#[derive(Serialize, Debug)]
pub struct Row {
    /// The model's name in Table 2.
    pub model: &'static str,
    /// The bundled fixture meshed.
    pub fixture: &'static str,
    /// The paper's figures.
    pub paper: Column,
    /// hmorph's.
    pub hmorph: Column,
}

/// Meshes every model with the default options and prints the table (or JSON).
pub fn run(json: bool) -> Result<ExitCode, CliError> {
    let rows: Vec<Result<Row, CliError>> = MODELS
        .par_iter()
        .map(|m| {
            let surface = hmorph_io::read_obj(m.surface.as_bytes())
                .map_err(|k| hmorph_io::IoError::new(std::path::Path::new(m.fixture), k))?;
            let surface = check_surface(surface, m.fixture)?;
            // As `hmorph mesh` runs by default: the best of its tries.
            let tries = run_tries(
                &surface,
                &hmorph_recover::TetMeshOptions::for_front(),
                &Default::default(),
                Stage::Smooth,
                DEFAULT_TRIES,
                false,
                &|_, _| {},
            )?;
            let done = &tries.best.result;
            Ok(Row { model: m.name, fixture: m.fixture, paper: m.paper, hmorph: column(&report(&done.to_volume())) })
        })
        .collect();
    let rows = rows.into_iter().collect::<Result<Vec<Row>, CliError>>()?;
    if json {
        super::print_json(&rows)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut header = format!("{:<6} {:<10}", "", "");
    for r in &rows {
        header += &format!(" | {:^23}", r.model);
    }
    out!("{header}");
    let mut sub = format!("{:<6} {:<10}", "", "");
    for _ in &rows {
        sub += &format!(" | {:>11} {:>11}", "paper", "hmorph");
    }
    out!("{sub}");
    type Cell = fn(&Column) -> String;
    let lines: [(&str, &str, Cell); 8] = [
        ("Tets", "Number/%", |c| format!("{}/{:.2}", c.tets.0, c.tets.1)),
        ("", "% Volume", |c| format!("{:.2}", c.tets.2)),
        ("Pyrs", "Number/%", |c| format!("{}/{:.2}", c.pyramids.0, c.pyramids.1)),
        ("", "% Volume", |c| format!("{:.2}", c.pyramids.2)),
        ("Hexes", "Number/%", |c| format!("{}/{:.2}", c.hexes.0, c.hexes.1)),
        ("", "% Volume", |c| format!("{:.2}", c.hexes.2)),
        ("Total", "Elements", |c| c.elements.to_string()),
        ("", "Nodes", |c| c.nodes.to_string()),
    ];
    for (kind, what, cell) in lines {
        let mut line = format!("{kind:<6} {what:<10}");
        for r in &rows {
            line += &format!(" | {:>11} {:>11}", cell(&r.paper), cell(&r.hmorph));
        }
        out!("{line}");
    }
    out!("The paper's Throw model is not bundled. hmorph's column: `hmorph mesh FIXTURE` with default options.");
    Ok(ExitCode::SUCCESS)
}
