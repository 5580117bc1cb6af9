//! hmorph's Verdict measures against the values the installed VTK (vtkMeshQuality) gives for the
//! same elements. The reference data is made by `tools/verdict_reference.py`; this test only reads
//! the JSON it wrote and needs no Python.

use hmorph_topo::quality::{
    hex_jacobian, hex_scaled_jacobian, hex_volume, pyramid_scaled_jacobian, pyramid_volume, tet_dihedral_angles,
    tet_radius_ratio, tet_scaled_jacobian, tet_verdict_min_angle, tet_volume,
};
use hmorph_topo::DVec3;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Reference {
    vtk_version: String,
    elements: Vec<Element>,
    mixed_vtu: Mixed,
}

#[derive(Deserialize)]
struct Element {
    kind: String,
    label: String,
    points: Vec<[f64; 3]>,
    planar_faces: bool,
    vtk: BTreeMap<String, f64>,
    #[serde(default)]
    dihedral_min_max: Option<[f64; 2]>,
}

#[derive(Deserialize)]
struct Mixed {
    per_kind: BTreeMap<String, KindSummary>,
}

#[derive(Deserialize)]
struct KindSummary {
    count: usize,
    min_scaled_jacobian: f64,
    mean_scaled_jacobian: f64,
    inverted: usize,
}

fn load() -> Reference {
    let text = include_str!("data/verdict_reference.json");
    serde_json::from_str(text).expect("verdict_reference.json parses")
}

/// Equal to 1e-9 relative, or 1e-12 absolute near 0.
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn points<const N: usize>(e: &Element) -> [DVec3; N] {
    assert_eq!(e.points.len(), N, "{}: node count", e.label);
    std::array::from_fn(|i| DVec3::from_array(e.points[i]))
}

struct Checker {
    failures: Vec<String>,
    checked: usize,
}

impl Checker {
    fn check(&mut self, e: &Element, measure: &str, ours: f64) {
        let vtk = e.vtk[measure];
        self.checked += 1;
        if !close(ours, vtk) {
            self.failures.push(format!("{} '{}' {measure}: hmorph {ours:e}, VTK {vtk:e}", e.kind, e.label));
        }
    }
}

#[test]
fn every_measure_matches_vtk() {
    let r = load();
    assert!(r.vtk_version.starts_with("9."), "made with VTK {}", r.vtk_version);
    let mut c = Checker { failures: Vec::new(), checked: 0 };
    let mut seen = BTreeMap::<&str, usize>::new();
    for e in &r.elements {
        *seen.entry(e.kind.as_str()).or_default() += 1;
        match e.kind.as_str() {
            "tet" => {
                let p = points::<4>(e);
                c.check(e, "ScaledJacobian", tet_scaled_jacobian(&p));
                c.check(e, "MinAngle", tet_verdict_min_angle(&p));
                c.check(e, "RadiusRatio", tet_radius_ratio(&p));
                c.check(e, "Volume", tet_volume(&p));
            }
            "hex" => {
                let p = points::<8>(e);
                c.check(e, "ScaledJacobian", hex_scaled_jacobian(&p));
                c.check(e, "Jacobian", hex_jacobian(&p));
                // VTK splits a hex into 24 tets through its face centres; with planar faces every
                // split gives the polyhedron's volume, otherwise the two legitimately differ.
                if e.planar_faces {
                    c.check(e, "Volume", hex_volume(&p));
                }
            }
            "pyramid" => {
                let p = points::<5>(e);
                c.check(e, "ScaledJacobian", pyramid_scaled_jacobian(&p));
                if e.planar_faces {
                    c.check(e, "Volume", pyramid_volume(&p));
                }
                // VTK's pyramid volume splits the base through its centroid, which is the mean of
                // the two diagonal splits; this holds for warped bases too.
                let other = tet_volume(&[p[0], p[1], p[3], p[4]]) + tet_volume(&[p[1], p[2], p[3], p[4]]);
                c.check(e, "Volume", 0.5 * (pyramid_volume(&p) + other));
            }
            k => panic!("unknown kind {k}"),
        }
    }
    assert!(seen.values().all(|&n| n >= 30), "element counts {seen:?}");
    assert!(c.checked > 500);
    assert!(c.failures.is_empty(), "{} of {} differ:\n{}", c.failures.len(), c.checked, c.failures.join("\n"));
}

#[test]
fn reference_covers_degenerate_and_inverted_elements() {
    // The comparison above is only meaningful if the set exercises Verdict's special values.
    let r = load();
    let count = |kind: &str, f: &dyn Fn(f64) -> bool| {
        r.elements.iter().filter(|e| e.kind == kind && f(e.vtk["ScaledJacobian"])).count()
    };
    for kind in ["tet", "hex"] {
        assert!(count(kind, &|v| v < 0.0) >= 5, "{kind}: inverted");
        assert!(count(kind, &|v| v >= 1e30) >= 3, "{kind}: undefined (1e30)");
        assert!(count(kind, &|v| (v - 1.0).abs() < 1e-12) >= 2, "{kind}: perfect");
    }
    assert!(count("pyramid", &|v| v == 0.0) >= 3, "pyramid: inverted or flat");
    assert!(count("pyramid", &|v| v < -1e29) >= 1, "pyramid: collapsed");
}

#[test]
fn true_dihedral_angles_match_numpy() {
    let r = load();
    let mut n = 0;
    for e in r.elements.iter().filter(|e| e.kind == "tet") {
        let (lo, hi) = tet_dihedral_angles(&points::<4>(e));
        match e.dihedral_min_max {
            Some([rlo, rhi]) => {
                assert!(
                    (lo - rlo).abs() < 1e-9 && (hi - rhi).abs() < 1e-9,
                    "{}: ({lo}, {hi}) vs ({rlo}, {rhi})",
                    e.label
                );
                n += 1;
            }
            None => assert_eq!((lo, hi), (0.0, 180.0), "{}", e.label),
        }
    }
    assert!(n > 60);
}

#[test]
fn mixed_vtu_summary_matches_the_elements() {
    // The summary that VTK computed on verdict_mixed.vtu agrees with the per-element values, so a
    // later test can rely on it for the file.
    let r = load();
    for (kind, s) in &r.mixed_vtu.per_kind {
        let vals: Vec<f64> = r
            .elements
            .iter()
            .filter(|e| &e.kind == kind)
            .map(|e| e.vtk["ScaledJacobian"])
            .filter(|v| v.abs() < 1e30)
            .collect();
        assert_eq!(vals.len(), s.count, "{kind}");
        let min = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        assert!(close(min, s.min_scaled_jacobian), "{kind} min");
        assert!(close(mean, s.mean_scaled_jacobian), "{kind} mean");
        assert_eq!(vals.iter().filter(|&&v| v < 0.0).count(), s.inverted, "{kind}");
    }
    assert_eq!(r.mixed_vtu.per_kind.len(), 3);
}
