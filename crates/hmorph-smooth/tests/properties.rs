//! Properties of local smoothing on structured and distorted hex layers with a tet front: random
//! perturbations of the front nodes, then passes of smoothing. Smoothing never inverts a tet or a
//! hex, never lowers the worst hex scaled Jacobian at the node it moves, never moves a fixed node.

mod common;

use common::*;
use hmorph_smooth::*;
use hmorph_topo::mesh::{ElemKind, NodeId};
use hmorph_topo::quality::{hex_scaled_jacobian, tet_scaled_jacobian};
use hmorph_topo::{DVec3, Mesh, NodeTag};
use proptest::prelude::*;

/// The worst hex scaled Jacobian at `n`, computed here independently of the crate.
fn worst_sj(m: &Mesh, n: NodeId) -> f64 {
    m.star(n)
        .iter()
        .filter(|e| e.kind() == ElemKind::Hex)
        .map(|e| hex_scaled_jacobian(&m.hex(e.slot()).v.map(|v| m.pos(v))))
        .fold(f64::INFINITY, f64::min)
}

/// The grid, every interior node jittered by up to `jitter`, then `count` front nodes pushed by
/// up to `push`; `None` if that made an element non-positive.
fn perturbed(seed: u64, jitter: f64, count: usize, push: f64) -> Option<Mesh> {
    // Half the cases on the block (convex front), half on the L (a concave front edge too).
    let mut m = if seed & 1 == 0 { hex_front_grid() } else { hex_front_grid_with(is_hex_l) };
    let mut rng = Rng(seed);
    let interior: Vec<NodeId> = m.node_ids().filter(|&n| m.node(n).tag == NodeTag::Interior).collect();
    for &n in &interior {
        let p = m.pos(n) + rng.vec(jitter);
        m.set_pos(n, p);
    }
    let front: Vec<NodeId> = front_nodes(&m).into_iter().filter(|&n| m.node(n).tag == NodeTag::Interior).collect();
    for _ in 0..count {
        let n = front[(rng.next() % front.len() as u64) as usize];
        let p = m.pos(n) + rng.vec(push);
        m.set_pos(n, p);
    }
    // Valid input only: every element positive, every hex scaled Jacobian positive.
    let ok = violations(&m).is_empty() && m.hex_ids().all(|h| hex_scaled_jacobian(&m.hex(h).v.map(|v| m.pos(v))) > 0.0);
    ok.then_some(m)
}

/// Smooths `nodes` for `passes` passes, checking every move; returns how many moves were made.
fn smooth_and_check(m: &mut Mesh, nodes: &[NodeId], passes: usize) -> Result<usize, TestCaseError> {
    let fixed: Vec<(NodeId, DVec3)> =
        m.node_ids().filter(|&n| m.node(n).tag == NodeTag::Boundary).map(|n| (n, m.pos(n))).collect();
    let mut moved = 0;
    for _ in 0..passes {
        for &n in nodes {
            let before = worst_sj(m, n);
            let from = m.pos(n);
            let mv = smooth_node(m, n, None).map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let after = worst_sj(m, n);
            prop_assert!(after >= before, "node {n} ({:?}): worst hex SJ {before} -> {after}", mv.kind);
            prop_assert_eq!(mv.worst_sj_before, before);
            prop_assert_eq!(mv.worst_sj_after, after);
            prop_assert!(star_positive(m, n), "node {n} ({:?}): an element at it inverted", mv.kind);
            prop_assert!(m
                .star(n)
                .iter()
                .filter_map(|e| e.as_tet())
                .all(|t| tet_scaled_jacobian(&m.tet_points(t)) > 0.0));
            prop_assert_eq!(mv.to, m.pos(n));
            if matches!(mv.outcome, Outcome::Refused(_)) {
                prop_assert_eq!(m.pos(n), from);
            } else if m.pos(n) != from {
                moved += 1;
            }
        }
    }
    prop_assert_eq!(violations(m), vec![]);
    for h in m.hex_ids() {
        prop_assert!(hex_scaled_jacobian(&m.hex(h).v.map(|v| m.pos(v))) > 0.0, "hex {h} inverted");
    }
    for (n, p) in fixed {
        prop_assert_eq!(m.pos(n), p, "fixed node {} moved", n);
    }
    Ok(moved)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// Structured layer, perturbed front nodes; the front nodes (row and corner) are smoothed.
    #[test]
    fn structured_layer(seed in any::<u64>(), count in 1usize..12) {
        let Some(mut m) = perturbed(seed, 0.0, count, 0.35) else { return Err(TestCaseError::reject("invalid input")) };
        let front = front_nodes(&m);
        let moved = smooth_and_check(&mut m, &front, 3)?;
        prop_assert!(moved > 0, "something moves");
    }

    /// Distorted layer (every interior node jittered), perturbed front nodes.
    #[test]
    fn distorted_layer(seed in any::<u64>(), count in 1usize..12) {
        let Some(mut m) = perturbed(seed, 0.15, count, 0.3) else { return Err(TestCaseError::reject("invalid input")) };
        let front = front_nodes(&m);
        smooth_and_check(&mut m, &front, 3)?;
    }

    /// Every node of a distorted mesh, fixed ones included, in random order: Laplacian nodes too.
    #[test]
    fn every_node(seed in any::<u64>()) {
        let Some(mut m) = perturbed(seed, 0.2, 6, 0.3) else { return Err(TestCaseError::reject("invalid input")) };
        let mut nodes: Vec<NodeId> = m.node_ids().collect();
        let mut rng = Rng(seed ^ 0x5eed);
        for i in (1..nodes.len()).rev() {
            nodes.swap(i, (rng.next() % (i as u64 + 1)) as usize);
        }
        smooth_and_check(&mut m, &nodes, 2)?;
    }
}

/// On the structured grid with several front nodes perturbed at once, passes over the front bring
/// every one of them back to the grid. Coupled nodes converge more slowly than a lone one (each
/// is estimated from neighbours that are off too: about 0.8 per pass without the quality rule,
/// 0.9 with it), hence the number of passes.
#[test]
fn several_perturbed_front_nodes_converge_together() {
    let mut m = hex_front_grid();
    let nodes = [id(1, 1, 2), id(2, 1, 2), id(2, 3, 2), id(2, 1, 1), id(1, 3, 1)];
    let mut rng = Rng(7);
    for &n in &nodes {
        let p = m.pos(n) + rng.vec(0.15);
        m.set_pos(n, p);
    }
    assert_eq!(violations(&m), vec![]);
    let front = front_nodes(&m);
    let before: f64 = nodes.iter().map(|&n| (m.pos(n) - grid_pos(n)).length()).fold(0.0, f64::max);
    let moves = smooth_nodes(&mut m, &front, None, 45).unwrap();
    // The quality rule is exercised on the way: some moves are halved, some refused, and those
    // change nothing, while no move lowers the worst hex scaled Jacobian at its node.
    let halved = moves.iter().filter(|mv| mv.outcome == Outcome::BackedOffQuality).count();
    let refused: Vec<&SmoothMove> =
        moves.iter().filter(|mv| mv.outcome == Outcome::Refused(Refused::QualityWouldFall)).collect();
    assert!(halved > 0 && !refused.is_empty(), "{halved} halved, {} refused", refused.len());
    assert!(refused.iter().all(|mv| mv.to == mv.from && mv.fraction == 0.0));
    assert!(moves.iter().all(|mv| mv.worst_sj_after >= mv.worst_sj_before));
    let after: f64 = front.iter().map(|&n| (m.pos(n) - grid_pos(n)).length()).fold(0.0, f64::max);
    println!("worst front node distance {before:.3} -> {after:.2e}");
    assert!(after < 1e-3, "worst distance {after}");
}
