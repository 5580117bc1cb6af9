//! Per-stage statistics of every bundled fixture, pinned as insta snapshots
//! (`tests/snapshots/statistics__*.snap`): after each stage, per element kind the number, the
//! shares by count and by volume and the scaled Jacobian (3 decimals), the nodes, and the stage's
//! report (every counter: recovery, failed fronts by reason, seams, transformations, pyramids).
//! Any change in results is a diff a reviewer sees. Besides, each stage's mesh fills exactly the
//! volume the surface encloses.
//!
//! Update with `INSTA_UPDATE=always cargo test -p hmorph-pipeline --test statistics` and review
//! the `.snap` diff.

use hmorph_pipeline::{
    front_then_pyramids, read_surface, smooth_stage, tetmesh_stage, FrontThenPyramids, RunOptions, Snapshot,
};
use hmorph_smooth::global::element_quality;
use hmorph_topo::mesh::ElemRef;
use hmorph_topo::quality::{cell_scaled_jacobian, cell_volume};
use hmorph_topo::{DVec3, NodeTag};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;

/// One element kind after a stage.
#[derive(Serialize)]
struct Kind {
    count: usize,
    pct_count: String,
    pct_volume: String,
    min_sj: String,
    mean_sj: String,
}

/// One stage's statistics.
#[derive(Serialize)]
struct StageStats {
    kinds: BTreeMap<&'static str, Kind>,
    nodes: usize,
    report: Value,
}

/// The kinds of `snap`'s mesh, checking on the way that they fill the enclosed volume.
fn stage_stats(snap: &Snapshot, report: Value, name: &str) -> StageStats {
    let vol = snap.to_volume();
    let mut sums: BTreeMap<&'static str, (usize, f64, f64, f64)> = BTreeMap::new();
    let mut total = 0.0;
    for c in &vol.cells {
        let (v, sj) = (cell_volume(c, &vol.points), cell_scaled_jacobian(c, &vol.points));
        assert!(sj > 0.0, "{name}: an element with scaled Jacobian {sj} after {}", snap.stage);
        let e = sums.entry(c.kind().name()).or_insert((0, 0.0, f64::INFINITY, 0.0));
        e.0 += 1;
        e.1 += v;
        e.2 = e.2.min(sj);
        e.3 += sj;
        total += v;
    }
    // A warped quad encloses a volume that depends on its diagonal; the tet stage may take the
    // other diagonal of a nearly planar one within `VOLUME_BUDGET` of the whole (docs/tetmesh.md).
    let want = snap.enclosed_volume;
    let tol = hmorph_recover::tetmesh::VOLUME_BUDGET * want;
    assert!((total - want).abs() <= tol, "{name}: volume {total} vs {want} after {}", snap.stage);
    let n = vol.cells.len() as f64;
    let kinds = sums
        .into_iter()
        .map(|(k, (count, v, min, sum))| {
            let kind = Kind {
                count,
                pct_count: format!("{:.2}", 100.0 * count as f64 / n),
                pct_volume: format!("{:.2}", 100.0 * v / total),
                min_sj: format!("{min:.3}"),
                mean_sj: format!("{:.3}", sum / count as f64),
            };
            (k, kind)
        })
        .collect();
    StageStats { kinds, nodes: vol.points.len(), report }
}

/// A report as JSON with its wall-clock figures dropped and its other floats rounded, so the
/// snapshot pins counts and shapes, not clocks or the last bits of a sum.
fn pinned(report: &impl Serialize) -> Value {
    fn walk(v: &mut Value) {
        match v {
            Value::Object(m) => {
                m.retain(|k, _| !k.starts_with("seconds"));
                m.values_mut().for_each(walk);
            }
            Value::Number(x) if x.is_f64() => {
                let f = x.as_f64().unwrap_or(f64::NAN);
                *v = Value::String(if f == 0.0 || f.abs() >= 1e-3 { format!("{f:.4}") } else { format!("{f:.2e}") });
            }
            _ => {}
        }
    }
    let mut v = serde_json::to_value(report).expect("reports serialize");
    walk(&mut v);
    v
}

fn pin_every_stage(name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name);
    let surface = read_surface(&path).expect("bundled fixture");
    // The tet mesh `hmorph mesh` makes for the front: with the first layer seeded.
    let tets = tetmesh_stage(&surface, &hmorph_recover::TetMeshOptions::for_front()).unwrap();
    let mut stages = BTreeMap::new();
    stages.insert("1_tetmesh", stage_stats(&tets, pinned(&tets.tetmesh), name));
    // The front and the pyramids as the pipeline runs them: where the pyramids leave a quad
    // open, the front runs again with that quad kept free of hexes (`front_retries`); where they
    // give hexes back, it is resumed from its mesh with those hexes back in tets
    // (`front_resumes`, the passes that led to the result kept).
    let FrontThenPyramids { front, pyramids, .. } =
        front_then_pyramids(tets, &RunOptions::default(), &mut |_| {}).unwrap();
    let mut front_report = pinned(&front.front);
    if let Value::Object(m) = &mut front_report {
        m.insert("front_retries".into(), Value::from(front.front_retries));
        m.insert("front_resumes".into(), Value::from(front.front_resumes));
    }
    stages.insert("2_front", stage_stats(&front, front_report, name));
    stages.insert("3_pyramids", stage_stats(&pyramids, pinned(&pyramids.pyramids), name));
    let smoothed = smooth_stage(pyramids.clone(), &Default::default()).unwrap();
    global_smoothing_keeps_its_promises(&pyramids, &smoothed, name);
    stages.insert("4_smooth", stage_stats(&smoothed, pinned(&smoothed.smoothing), name));
    insta::assert_yaml_snapshot!(name.replace('.', "_"), stages);
}

/// What the last global smoothing promises against the mesh as the pyramids left it: the least
/// scaled Jacobian of the tets and of the pyramids does not fall (each kind is held to its own
/// minimum) and the least of at least one of the two rises; no hex gets
/// worse (so neither does their minimum), no boundary node moves, and the elements are the same
/// ones (smoothing moves nodes only). A strict rise of both minima is not promised: on cutblock's
/// mesh of 2026-12-17 the worst pyramid has its base on a hex at its own floor and its apex on the
/// mesh's worst tet, which no single-node move can raise (docs/smoothing.md). Issue 9's bar, the
/// minima against `--no-global-smooth`, is checked by the CLI's test
/// `global_smoothing_raises_the_worst_tets_and_pyramids_and_no_hex_falls` on blocky.
fn global_smoothing_keeps_its_promises(before: &Snapshot, after: &Snapshot, name: &str) {
    let (b, a) = (&before.mesh, &after.mesh);
    let q = |m: &hmorph_topo::Mesh, e: ElemRef| element_quality(m, e, u32::MAX, DVec3::ZERO);
    let min = |m: &hmorph_topo::Mesh, es: &[ElemRef]| es.iter().map(|&e| q(m, e)).fold(f64::INFINITY, f64::min);
    let tets: Vec<ElemRef> = b.tet_ids().map(ElemRef::tet).collect();
    let pyramids: Vec<ElemRef> = b.pyramid_ids().map(ElemRef::pyramid).collect();
    assert_eq!(tets, a.tet_ids().map(ElemRef::tet).collect::<Vec<_>>(), "{name}: the same tets");
    assert_eq!(pyramids, a.pyramid_ids().map(ElemRef::pyramid).collect::<Vec<_>>(), "{name}: the same pyramids");
    let mut rose = false;
    let mut any = false;
    for es in [&tets, &pyramids] {
        if es.is_empty() {
            continue;
        }
        any = true;
        let (mb, ma) = (min(b, es), min(a, es));
        assert!(ma >= mb, "{name}: the least scaled Jacobian fell ({mb} -> {ma})");
        rose |= ma > mb;
    }
    assert!(rose || !any, "{name}: neither the least tet nor the least pyramid rose");
    for h in b.hex_ids() {
        let (qb, qa) = (q(b, ElemRef::hex(h)), q(a, ElemRef::hex(h)));
        assert!(qa >= qb, "{name}: hex {h} went from {qb} to {qa}");
    }
    for n in b.node_ids().filter(|&n| b.node(n).tag == NodeTag::Boundary) {
        assert_eq!(b.pos(n), a.pos(n), "{name}: boundary node {n} moved");
    }
}

#[test]
fn cube() {
    pin_every_stage("cube.obj");
}

#[test]
fn penta() {
    pin_every_stage("penta.obj");
}

#[test]
fn blocky() {
    pin_every_stage("blocky.obj");
}

#[test]
fn cutblock() {
    pin_every_stage("cutblock.obj");
}

#[test]
fn cube_cyls() {
    pin_every_stage("cube_cyls.obj");
}

#[test]
fn cube_cyls_fine() {
    pin_every_stage("cube_cyls_fine.obj");
}
