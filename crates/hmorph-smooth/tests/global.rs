//! Global smoothing of a mixed mesh (`hmorph_smooth::global`, issue 9): on a block of hexes in
//! Kuhn tets whose interior nodes are jittered, the worst tet rises, no hex gets worse, boundary
//! nodes stay, every element stays positive, and the report's figures are the mesh's.

mod common;

use common::{hex_front_grid, violations, Rng};
use hmorph_smooth::global::{element_quality, mesh_quality, smooth_globally, GlobalOptions};
use hmorph_tetops::{plan_relocate, TetOps};
use hmorph_topo::mesh::ElemRef;
use hmorph_topo::{DVec3, Mesh, NodeTag};

/// The grid with every interior node moved by up to `a` along each axis (each move only as far
/// as every element at the node stays positive).
fn jittered(a: f64, seed: u64) -> Mesh {
    let mut m = hex_front_grid();
    let mut rng = Rng(seed);
    let mut ops = TetOps::default();
    let nodes: Vec<_> = m.node_ids().filter(|&n| m.node(n).tag == NodeTag::Interior).collect();
    for n in nodes {
        let target = m.pos(n) + rng.vec(a);
        if let Ok((plan, _)) = plan_relocate(&m, n, target) {
            ops.apply(&mut m, &plan).unwrap();
        }
    }
    assert!(violations(&m).is_empty());
    m
}

fn quality(m: &Mesh, e: ElemRef) -> f64 {
    element_quality(m, e, u32::MAX, DVec3::ZERO)
}

#[test]
fn the_worst_tet_rises_and_no_hex_gets_worse() {
    for seed in [1, 2, 3] {
        let before = jittered(0.3, seed);
        let mut m = before.clone();
        let report = smooth_globally(&mut m, &mut TetOps::default(), &GlobalOptions::default());
        assert!(violations(&m).is_empty(), "seed {seed}");
        assert_eq!(report.before, mesh_quality(&before));
        assert_eq!(report.after, mesh_quality(&m));
        assert!(report.after.tet.min_sj > report.before.tet.min_sj + 0.01, "seed {seed}: {report:?}");
        assert!(report.after.tet.mean_sj > report.before.tet.mean_sj, "seed {seed}: {report:?}");
        for h in before.hex_ids() {
            assert!(quality(&m, ElemRef::hex(h)) >= quality(&before, ElemRef::hex(h)), "seed {seed}: hex {h}");
        }
        for t in m.tet_ids() {
            assert!(quality(&m, ElemRef::tet(t)) > 0.0);
        }
        for n in before.node_ids().filter(|&n| before.node(n).tag == NodeTag::Boundary) {
            assert_eq!(before.pos(n), m.pos(n));
        }
        assert!(report.laplacian_moves + report.optimisation_moves > 0);
    }
}

#[test]
fn an_allowance_lets_hexes_give_up_that_much_and_no_more() {
    let before = jittered(0.3, 4);
    let opts = GlobalOptions { hex_allowance: 0.05, ..GlobalOptions::default() };
    let mut m = before.clone();
    let report = smooth_globally(&mut m, &mut TetOps::default(), &opts);
    assert!(report.after.hex.min_sj >= report.before.hex.min_sj);
    for h in before.hex_ids() {
        assert!(quality(&m, ElemRef::hex(h)) >= quality(&before, ElemRef::hex(h)) - 0.05 - 1e-12);
    }
}

#[test]
fn the_laplacian_alone_never_lowers_the_worst_element() {
    let before = jittered(0.3, 5);
    let mut m = before.clone();
    let opts = GlobalOptions { optimise: false, ..GlobalOptions::default() };
    let report = smooth_globally(&mut m, &mut TetOps::default(), &opts);
    assert_eq!(report.optimisation_moves, 0);
    assert!(report.laplacian_moves > 0);
    let worst = |q: &hmorph_smooth::MeshQuality| q.tet.min_sj.min(q.hex.min_sj);
    assert!(worst(&report.after) >= worst(&report.before));
    assert!(report.after.tet.mean_sj > report.before.tet.mean_sj);
}

#[test]
fn smoothing_is_deterministic() {
    let mut a = jittered(0.3, 6);
    let mut b = a.clone();
    let ra = smooth_globally(&mut a, &mut TetOps::default(), &GlobalOptions::default());
    let rb = smooth_globally(&mut b, &mut TetOps::default(), &GlobalOptions::default());
    assert_eq!(ra, rb);
    assert!(a.node_ids().all(|n| a.pos(n) == b.pos(n)));
}
