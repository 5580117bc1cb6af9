//! Closure resolution (3.8.2): the category of a candidate edge, the lambda traversal of the
//! fronts, the modifier chi and the quad metric beta of eq. 3.

use crate::front::FrontId;
use crate::state::STATE_ANGLE;
use crate::store::Fronts;
use hmorph_topo::mesh::NodeId;
use hmorph_topo::quality::quad_beta;
use hmorph_topo::{DVec3, Mesh};
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

/// The three conditions of a candidate edge `N_k - N_m` (3.8.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Category {
    /// (1) The edge is an edge of an existing front.
    FrontEdge,
    /// (2) Only `N_m` lies on an existing front.
    FrontNode,
    /// (3) Neither.
    Free,
}

/// The category of edge `k-m` (both ends nodes of the mesh).
pub fn category(fronts: &Fronts, k: NodeId, m: NodeId) -> Category {
    if !fronts.with_edge(k, m).is_empty() {
        Category::FrontEdge
    } else if fronts.node_on_front(m) {
        Category::FrontNode
    } else {
        Category::Free
    }
}

/// Above this alpha (`5 pi / 4`, the mirror of `3 pi / 4` about the coplanar `pi`) an edge is
/// reflex: the front folds away from the tets there. The lambda traversal does not cross it.
/// "The front faces in the same topological plane" (3.8.2) are those reached across edges near
/// `pi`; crossing a reflex edge at 0 cost put the walls beyond a step of the front into the
/// base's plane or next to it, so chi rejected the closures that fill a concave corner: on the
/// cube, once levels counted layers, the last cells of the outer layer failed (60 hexes, not 64).
/// Measured, with the paper's constants: cube 64 hexes (100%), blocky 91.2%, cutblock 74.8%.
pub const REFLEX_ANGLE: f64 = 1.25 * std::f64::consts::PI;

/// Most fronts the lambda traversal visits: it only needs the fronts near the base (the values
/// are read at the fronts of a candidate `N_m`, an edge away from the base).
pub const LAMBDA_VISITS: usize = 256;

/// The lambda values of 3.8.2 from the base: 0 for the fronts reached from the base across
/// edges where alpha is at least `3 pi / 4` (the same topological plane), one more across each
/// edge where alpha is below it. Only 0 and 1 are told apart from the rest: [`chi`] asks
/// whether lambda is 0 and whether it is below 2, so fronts at 2 and fronts not reached both hold
/// `u8::MAX` (at least 2), and the traversal never expands a front at 2. The search pops fronts
/// in order of lambda, so leaving those out does not change any value at 0 or 1, only the time.
#[derive(Clone, Debug, Default)]
pub struct Lambda {
    /// Looked up only, never iterated, so the hash order cannot reach any output.
    values: FxHashMap<FrontId, u8>,
}

impl Lambda {
    /// Runs the traversal from `base` (a 0-1 breadth-first search, at most [`LAMBDA_VISITS`]
    /// fronts).
    pub fn from_base(mesh: &Mesh, fronts: &Fronts, base: FrontId) -> Lambda {
        let mut lam: FxHashMap<FrontId, u8> = FxHashMap::default();
        lam.insert(base, 0);
        let mut queue = VecDeque::from([(base, 0u8)]);
        let mut visits = 0;
        while let Some((f, l)) = queue.pop_front() {
            if lam.get(&f).is_some_and(|&x| x < l) {
                continue;
            }
            visits += 1;
            if visits > LAMBDA_VISITS {
                break;
            }
            for (g, alpha) in fronts.adjacents_cached(mesh, f).into_iter().flatten() {
                // A reflex edge (the front folds away from the tets) leads out of the plane, not
                // along it: see `REFLEX_ANGLE`.
                if alpha > REFLEX_ANGLE {
                    continue;
                }
                let w = u8::from(alpha < STATE_ANGLE);
                let nl = l + w;
                if nl > 1 || lam.get(&g).is_some_and(|&x| x <= nl) {
                    continue;
                }
                lam.insert(g, nl);
                if w == 0 {
                    queue.push_front((g, nl));
                } else {
                    queue.push_back((g, nl));
                }
            }
        }
        Lambda { values: lam }
    }

    /// Lambda of front `f` (`u8::MAX` if not reached).
    pub fn of(&self, f: FrontId) -> u8 {
        self.values.get(&f).copied().unwrap_or(u8::MAX)
    }
}

/// The modifier chi of 3.8.2 for candidate edge `k-m` of the given category.
///
/// - Category 1: 1 when every front having the edge is in the base's own plane (lambda 0): the
///   side of the hex would lie along a front it does not close against. Otherwise 0.
/// - Category 2: 1 when any front at `N_m` has lambda below 2 (the node is on the base's plane or
///   on a wall next to it, not on an opposite front). Otherwise 0.
/// - Category 3: 0.
pub fn chi(fronts: &Fronts, lambda: &Lambda, cat: Category, k: NodeId, m: NodeId) -> f64 {
    match cat {
        Category::FrontEdge => {
            let on = fronts.with_edge(k, m);
            if !on.is_empty() && on.iter().all(|&f| lambda.of(f) == 0) {
                1.0
            } else {
                0.0
            }
        }
        Category::FrontNode => {
            if fronts.at_node(m).iter().any(|&f| lambda.of(f) < 2) {
                1.0
            } else {
                0.0
            }
        }
        Category::Free => 0.0,
    }
}

/// Eq. 3: the least quad metric beta of the quads a selection would form; 1 when it forms none
/// yet (state 0).
pub fn beta(quads: &[[DVec3; 4]]) -> f64 {
    quads.iter().map(quad_beta).fold(1.0, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn beta_of_no_quad_is_one_and_of_a_square_is_its_corner_quality() {
        assert_eq!(beta(&[]), 1.0);
        let sq = [DVec3::ZERO, DVec3::X, DVec3::X + DVec3::Y, DVec3::Y];
        assert!((beta(&[sq]) - 3f64.sqrt() / 2.0).abs() < 1e-12);
        // A folded quad (one node pulled through) scores below zero.
        let folded = [DVec3::ZERO, DVec3::X, DVec3::new(0.2, 0.2, 0.0), DVec3::Y];
        assert!(beta(&[sq, folded]) < 0.0);
    }
}
