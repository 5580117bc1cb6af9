//! Closure resolution (3.8.2): the category of a candidate edge, the lambda traversal of the
//! fronts, the modifier chi and the quad metric beta of eq. 3.

use crate::front::FrontId;
use crate::state::STATE_ANGLE;
use crate::store::Fronts;
use hmorph_topo::mesh::NodeId;
use hmorph_topo::quality::quad_beta;
use hmorph_topo::{DVec3, Mesh};
use rustc_hash::FxHashMap;
use std::cell::RefCell;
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
    if fronts.fronts_with_edge(k, m).next().is_some() {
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
///
/// The search runs only as far as the questions asked need (see [`Lambda::is_zero`] and
/// [`Lambda::reached`]), and every answer is the one the whole search would give: values only
/// fall, a value once 0 stays 0, a front once reached stays reached, and once the search pops a
/// front at 1 no front can reach 0 any more (the 0-1 search keeps its fronts at 0 ahead of those
/// at 1). Most questions are about fronts next to the base, answered within a few steps of the
/// up to [`LAMBDA_VISITS`] the whole search takes.
#[derive(Clone, Debug, Default)]
pub struct Lambda {
    search: RefCell<Search>,
}

/// The state of the 0-1 breadth-first search of [`Lambda`].
#[derive(Clone, Debug, Default)]
struct Search {
    /// Looked up only, never iterated, so the hash order cannot reach any output.
    values: FxHashMap<FrontId, u8>,
    queue: VecDeque<(FrontId, u8)>,
    visits: usize,
    /// The search is over.
    done: bool,
    /// A front at 1 has been popped: no value becomes 0 from now on.
    past_zeros: bool,
}

impl Lambda {
    /// The traversal from `base` (a 0-1 breadth-first search, at most [`LAMBDA_VISITS`] fronts),
    /// not yet run: it runs as the questions need.
    pub fn from_base(base: FrontId) -> Lambda {
        // Sized for a typical search (a few dozen fronts popped, four neighbours each), so that
        // it seldom grows.
        let mut values = FxHashMap::with_capacity_and_hasher(128, Default::default());
        values.insert(base, 0);
        let mut queue = VecDeque::with_capacity(64);
        queue.push_back((base, 0u8));
        let search = Search { values, queue, ..Search::default() };
        Lambda { search: RefCell::new(search) }
    }

    /// Whether lambda of front `f` is 0.
    pub fn is_zero(&self, mesh: &Mesh, fronts: &Fronts, f: FrontId) -> bool {
        let mut s = self.search.borrow_mut();
        loop {
            if s.values.get(&f) == Some(&0) {
                return true;
            }
            if s.done || s.past_zeros {
                return false;
            }
            s.step(mesh, fronts);
        }
    }

    /// Whether lambda of front `f` is below 2 (the traversal reaches it).
    pub fn reached(&self, mesh: &Mesh, fronts: &Fronts, f: FrontId) -> bool {
        let mut s = self.search.borrow_mut();
        loop {
            if s.values.contains_key(&f) {
                return true;
            }
            if s.done {
                return false;
            }
            s.step(mesh, fronts);
        }
    }

    /// Lambda of front `f` (`u8::MAX` if not reached), after the whole search.
    pub fn of(&self, mesh: &Mesh, fronts: &Fronts, f: FrontId) -> u8 {
        let mut s = self.search.borrow_mut();
        while !s.done {
            s.step(mesh, fronts);
        }
        s.values.get(&f).copied().unwrap_or(u8::MAX)
    }
}

impl Search {
    /// One pop of the search.
    fn step(&mut self, mesh: &Mesh, fronts: &Fronts) {
        let Some((f, l)) = self.queue.pop_front() else {
            self.done = true;
            return;
        };
        if l >= 1 {
            self.past_zeros = true;
        }
        if self.values.get(&f).is_some_and(|&x| x < l) {
            return;
        }
        self.visits += 1;
        if self.visits > LAMBDA_VISITS {
            self.done = true;
            return;
        }
        for (g, alpha) in fronts.adjacents_cached(mesh, f).into_iter().flatten() {
            // A reflex edge (the front folds away from the tets) leads out of the plane, not
            // along it: see `REFLEX_ANGLE`.
            if alpha > REFLEX_ANGLE {
                continue;
            }
            let w = u8::from(alpha < STATE_ANGLE);
            let nl = l + w;
            if nl > 1 || self.values.get(&g).is_some_and(|&x| x <= nl) {
                continue;
            }
            self.values.insert(g, nl);
            if w == 0 {
                self.queue.push_front((g, nl));
            } else {
                self.queue.push_back((g, nl));
            }
        }
    }
}

/// The modifier chi of 3.8.2 for candidate edge `k-m` of the given category.
///
/// - Category 1: 1 when every front having the edge is in the base's own plane (lambda 0): the
///   side of the hex would lie along a front it does not close against. Otherwise 0.
/// - Category 2: 1 when any front at `N_m` has lambda below 2 (the node is on the base's plane or
///   on a wall next to it, not on an opposite front). Otherwise 0.
/// - Category 3: 0.
pub fn chi(mesh: &Mesh, fronts: &Fronts, lambda: &Lambda, cat: Category, k: NodeId, m: NodeId) -> f64 {
    match cat {
        Category::FrontEdge => {
            let mut on = fronts.fronts_with_edge(k, m).peekable();
            if on.peek().is_some() && on.all(|f| lambda.is_zero(mesh, fronts, f)) {
                1.0
            } else {
                0.0
            }
        }
        Category::FrontNode => {
            if fronts.at_node(m).iter().any(|&f| lambda.reached(mesh, fronts, f)) {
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

#[cfg(test)]
mod lambda_tests {
    use super::*;
    use crate::{Advancer, FrontOptions};
    use hmorph_tetops::TetOps;
    use hmorph_topo::surface::{generate, prepare_surface, CheckOptions};

    /// The search that stops as soon as a question is answered gives, for every front and every
    /// base, the answers of the whole search: on blocky's fronts part way through the advance
    /// (walls, steps and folds of every kind), asked in a scrambled order so that answers come
    /// at every stage of the search.
    #[test]
    fn lazy_answers_are_those_of_the_whole_search() {
        let p = prepare_surface(generate::blocky(), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default()).unwrap();
        for _ in 0..150 {
            adv.step(&mut mesh, &mut ops);
        }
        let fronts = adv.fronts();
        let live: Vec<FrontId> =
            (0..fronts.len() as FrontId).filter(|&f| fronts.get(f).is_some_and(|x| x.is_live())).collect();
        assert!(live.len() > 100, "{} live fronts", live.len());
        let (mut zeros, mut ones) = (0, 0);
        for (i, &base) in live.iter().enumerate().step_by(7) {
            let whole = Lambda::from_base(base);
            let lazy_zero = Lambda::from_base(base);
            let lazy_reached = Lambda::from_base(base);
            for k in 0..live.len() {
                let f = live[(k * 31 + i) % live.len()];
                let v = whole.of(&mesh, fronts, f);
                assert_eq!(lazy_zero.is_zero(&mesh, fronts, f), v == 0, "base {base}, front {f}");
                assert_eq!(lazy_reached.reached(&mesh, fronts, f), v < 2, "base {base}, front {f}");
                zeros += usize::from(v == 0);
                ones += usize::from(v == 1);
            }
        }
        assert!(zeros > 0 && ones > 0, "{zeros} at 0, {ones} at 1");
    }
}
