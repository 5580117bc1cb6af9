//! Global smoothing of the finished mixed mesh (paper 3.14, which leaves its metric open).
//!
//! **The measure.** Every element is measured by its scaled Jacobian, which is the worst of its
//! corner Jacobians, each normalised so that the ideal element's corner scores 1 (Verdict: the
//! tet's corner determinant over its edge lengths times `sqrt(2)`, so the regular tet is 1; the
//! pyramid's corner tets rescaled by `sqrt(2)`, so the pyramid with equilateral sides is 1; the
//! hex's corners and centre over their edge lengths, so any box is 1). A corner of a tet and a
//! corner of a hex are so on one scale: 1 is the element's ideal, 0 flat, below 0 inverted. It
//! is also the measure the user reads in the summary and `check_mesh.py` reports, so a move that
//! improves it improves what is judged.
//!
//! **The smoother** (Freitag & Ollivier-Gooch's combined scheme). Every interior node in turn,
//! worst star first (boundary nodes never move):
//! 1. a constrained Laplacian step towards the centroid of the node's edge neighbours (the whole
//!    way, half, a quarter), kept where it raises the star's mean quality without lowering its
//!    worst element;
//! 2. where the star's worst element is still below [`GlobalOptions::optimise_below`], a local
//!    optimisation of the max-min objective (their objective, by a compass search instead of
//!    their active-set ascent): steps along the three axes and along the gradient of the worst
//!    element, from a fifth of the shortest edge at the node down to a 256th of it, each kept
//!    only if the star's worst element rises by more than [`MIN_GAIN`].
//!
//! Every move must also keep (a) every tet and every hex and pyramid corner in the star positive
//! by the exact predicate and every element's scaled Jacobian above 0, and (b) every hex at or
//! above its own scaled Jacobian from before smoothing, less [`GlobalOptions::hex_allowance`]
//! (0 by default), and never below the worst hex of the mesh before, and (c) every tet and every
//! pyramid at or above the worst of its kind before, so that a node serving one kind's worst
//! element cannot push another kind below its minimum. (b) is what the paper's
//! metric lacked: a max-min objective alone lets a good hex next to a bad tet give up quality
//! down to the tet's level, and the paper saw exactly that, the hexes next to the tets getting
//! worse. Here no hex gets worse by default, and the hexes' minimum can never fall. Sweeps
//! repeat over the nodes that moved and their neighbours, up to [`GlobalOptions::sweeps`].
//! See `docs/smoothing.md` for the figures and the settings that were measured.

use hmorph_tetops::{plan_relocate, TetOps};
use hmorph_topo::geom::orient3d;
use hmorph_topo::mesh::{ElemKind, ElemRef, NodeId, HEX_CORNERS, HEX_EDGES, PYRAMID_CORNERS, TET_EDGES};
use hmorph_topo::quality::{hex_scaled_jacobian, tet_scaled_jacobian_unscaled};
use hmorph_topo::{DVec3, Mesh, NodeTag};
use serde::{Deserialize, Serialize};

/// The least rise of a star's worst element that counts as an improvement (below it, a move is
/// rounding, and accepting it would let sweeps run on for nothing).
pub const MIN_GAIN: f64 = 1e-6;

/// Below this scaled Jacobian a candidate's corners are checked with the exact predicate too.
const EXACT_BELOW: f64 = 1e-3;

/// Most rounds of the compass search at one node.
const MAX_ROUNDS: usize = 48;

/// The edges of a pyramid (base, then to the apex).
const PYRAMID_EDGES: [[usize; 2]; 8] = [[0, 1], [1, 2], [2, 3], [3, 0], [0, 4], [1, 4], [2, 4], [3, 4]];

/// Settings of [`smooth_globally`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GlobalOptions {
    /// Most sweeps over the nodes (the first visits every interior node, each later one the
    /// neighbours of the nodes that moved in the one before).
    pub sweeps: usize,
    /// Whether to run the local optimisation after the Laplacian step (off: the constrained
    /// Laplacian alone).
    pub optimise: bool,
    /// In the optimisation, how much the star's sum of qualities may fall per unit its worst
    /// element rises (so a move that lifts the worst tet a little cannot wreck its neighbours);
    /// `f64::INFINITY`: the worst element alone decides.
    pub mean_trade: f64,
    /// The last this many sweeps drop the `mean_trade` limit, for the worst elements that need
    /// more than their neighbours give freely.
    pub pure_sweeps: usize,
    /// How much of its own scaled Jacobian from before smoothing a hex may give up to improve
    /// its neighbours (never below the worst hex of the mesh before smoothing).
    pub hex_allowance: f64,
    /// The local optimisation runs at nodes whose worst element is below this scaled Jacobian
    /// (Freitag & Ollivier-Gooch's combined smoother: the Laplacian everywhere, the optimisation
    /// where the Laplacian leaves poor elements).
    pub optimise_below: f64,
}

impl Default for GlobalOptions {
    fn default() -> Self {
        GlobalOptions {
            sweeps: 6,
            optimise: true,
            optimise_below: 0.3,
            mean_trade: 3.0,
            pure_sweeps: 2,
            hex_allowance: 0.0,
        }
    }
}

/// Count and scaled Jacobian of one element kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KindQuality {
    /// Elements of the kind.
    pub count: usize,
    /// The least scaled Jacobian (`0` with none).
    pub min_sj: f64,
    /// The mean scaled Jacobian (`0` with none).
    pub mean_sj: f64,
}

/// Quality per kind: tets, pyramids, hexes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshQuality {
    /// The tets.
    pub tet: KindQuality,
    /// The pyramids.
    pub pyramid: KindQuality,
    /// The hexes.
    pub hex: KindQuality,
}

/// What [`smooth_globally`] did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GlobalReport {
    /// Quality per kind before.
    pub before: MeshQuality,
    /// Quality per kind after.
    pub after: MeshQuality,
    /// Sweeps run.
    pub sweeps: usize,
    /// Nodes visited, over all sweeps.
    pub visits: usize,
    /// Moves kept from the Laplacian step.
    pub laplacian_moves: usize,
    /// Moves kept from the local optimisation.
    pub optimisation_moves: usize,
}

/// The scaled Jacobian of element `e` with node `n` at `p` (the measure of the module docs).
/// Tets and pyramids skip Verdict's rescaling to a unit box (the same value to a few ulps, see
/// `tet_scaled_jacobian_unscaled`): this runs for every candidate position.
pub fn element_quality(mesh: &Mesh, e: ElemRef, n: NodeId, p: DVec3) -> f64 {
    let v = mesh.elem_nodes(e);
    let at = |m: NodeId| if m == n { p } else { mesh.pos(m) };
    match e.kind() {
        ElemKind::Tet => tet_scaled_jacobian_unscaled(&[at(v[0]), at(v[1]), at(v[2]), at(v[3])]),
        ElemKind::Pyramid => pyramid_quality(&[at(v[0]), at(v[1]), at(v[2]), at(v[3]), at(v[4])]),
        ElemKind::Hex => hex_scaled_jacobian(&std::array::from_fn(|i| at(v[i]))),
    }
}

/// Verdict's pyramid scaled Jacobian (`hmorph_topo::quality::pyramid_scaled_jacobian`) on the
/// unscaled corner tets.
fn pyramid_quality(p: &[DVec3; 5]) -> f64 {
    let t = |a: usize, b: usize, c: usize| tet_scaled_jacobian_unscaled(&[p[a], p[b], p[c], p[4]]);
    let m = t(0, 1, 2).min(t(0, 2, 3)).min(t(0, 1, 3)).min(t(1, 2, 3));
    if m <= 0.0 {
        return 0.0;
    }
    let j = m * std::f64::consts::SQRT_2;
    if j < 1.0 {
        j
    } else {
        2.0 - j
    }
}

/// The quality per kind of the whole mesh.
pub fn mesh_quality(mesh: &Mesh) -> MeshQuality {
    let mut q = MeshQuality::default();
    let mut sums = [0.0f64; 3];
    let mut mins = [f64::INFINITY; 3];
    let mut add = |i: usize, k: &mut KindQuality, sj: f64| {
        k.count += 1;
        sums[i] += sj;
        mins[i] = mins[i].min(sj);
    };
    for t in mesh.tet_ids() {
        add(0, &mut q.tet, element_quality(mesh, ElemRef::tet(t), NodeId::MAX, DVec3::ZERO));
    }
    for p in mesh.pyramid_ids() {
        add(1, &mut q.pyramid, element_quality(mesh, ElemRef::pyramid(p), NodeId::MAX, DVec3::ZERO));
    }
    for h in mesh.hex_ids() {
        add(2, &mut q.hex, element_quality(mesh, ElemRef::hex(h), NodeId::MAX, DVec3::ZERO));
    }
    for (i, k) in [&mut q.tet, &mut q.pyramid, &mut q.hex].into_iter().enumerate() {
        if k.count > 0 {
            k.min_sj = mins[i];
            k.mean_sj = sums[i] / k.count as f64;
        }
    }
    q
}

/// The star of one node and what a candidate position is judged against.
struct Star {
    elems: Vec<ElemRef>,
    /// The least scaled Jacobian each hex may end with, by hex slot.
    hex_floor: Vec<f64>,
    /// The least scaled Jacobian a tet, and a pyramid, may end with: the worst of its kind before
    /// smoothing, so that neither kind's minimum can fall while a node serves another kind.
    tet_floor: f64,
    pyramid_floor: f64,
}

impl Star {
    /// The star with the node at `p`: its worst element's quality and index, and the sum of
    /// its qualities. `None` if some element would be at or below `above` (so a candidate that
    /// cannot win is dropped at its first bad element), if some tet or hex or pyramid corner
    /// would not be positive by the exact predicate, or if a hex would fall below its floor.
    ///
    /// `first`, the index of an element likely to be the worst (the worst at a position nearby),
    /// is looked at before the others: where it is at or below `above` the answer is `None` at
    /// once, as the whole look would give; otherwise the look is the usual one, in star order
    /// (so the sum is the same to the bit).
    fn judge(&self, mesh: &Mesh, n: NodeId, p: DVec3, above: f64, first: Option<usize>) -> Option<Judged> {
        // NaN is not above either.
        let not_above = |q: f64| q.partial_cmp(&above.max(0.0)) != Some(std::cmp::Ordering::Greater);
        // The first element's measure, kept for the look below (the same value).
        let mut known: Option<(usize, f64)> = None;
        if let Some((i, &e)) = first.and_then(|i| self.elems.get(i).map(|e| (i, e))) {
            let q = element_quality(mesh, e, n, p);
            if not_above(q) {
                return None;
            }
            known = Some((i, q));
        }
        let at = |m: NodeId| if m == n { p } else { mesh.pos(m) };
        let mut j = Judged { worst: f64::INFINITY, index: 0, sum: 0.0 };
        for (i, &e) in self.elems.iter().enumerate() {
            let q = match known {
                Some((k, q)) if k == i => q,
                _ => element_quality(mesh, e, n, p),
            };
            let floor = match e.kind() {
                ElemKind::Hex => self.hex_floor[e.slot() as usize],
                ElemKind::Tet => self.tet_floor,
                ElemKind::Pyramid => self.pyramid_floor,
            };
            if not_above(q) || q < floor {
                return None;
            }
            // A scaled Jacobian this far above 0 leaves no doubt about any corner's sign (the
            // floating-point error is some 1e-15); only nearly flat elements need the exact test.
            if q < EXACT_BELOW {
                let v = mesh.elem_nodes(e);
                let corners: &[[usize; 4]] = match e.kind() {
                    ElemKind::Tet => &[[0, 1, 2, 3]],
                    ElemKind::Hex => &HEX_CORNERS,
                    ElemKind::Pyramid => &PYRAMID_CORNERS,
                };
                if !corners.iter().all(|c| orient3d(at(v[c[0]]), at(v[c[1]]), at(v[c[2]]), at(v[c[3]])) > 0.0) {
                    return None;
                }
            }
            j.sum += q;
            if q < j.worst {
                j.worst = q;
                j.index = i;
            }
        }
        Some(j)
    }
}

/// A candidate position's verdict (see [`Star::judge`]).
#[derive(Clone, Copy, Debug)]
struct Judged {
    worst: f64,
    index: usize,
    sum: f64,
}

/// The nodes joined to `n` by an element edge (ascending, each once).
pub(crate) fn edge_neighbours(mesh: &Mesh, n: NodeId, out: &mut Vec<NodeId>) {
    out.clear();
    for &e in mesh.star(n) {
        let v = mesh.elem_nodes(e);
        let edges: &[[usize; 2]] = match e.kind() {
            ElemKind::Tet => &TET_EDGES,
            ElemKind::Hex => &HEX_EDGES,
            ElemKind::Pyramid => &PYRAMID_EDGES,
        };
        for &[a, b] in edges {
            if v[a] == n {
                out.push(v[b]);
            } else if v[b] == n {
                out.push(v[a]);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
}

/// The direction in which moving node `n` from `p` raises the quality of element `e` fastest:
/// the gradient of its scaled Jacobian, by central differences over `h`.
fn ascent(mesh: &Mesh, e: ElemRef, n: NodeId, p: DVec3, h: f64) -> Option<DVec3> {
    let d = |axis: DVec3| element_quality(mesh, e, n, p + axis * h) - element_quality(mesh, e, n, p - axis * h);
    let g = DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z));
    let len = g.length();
    (len > 0.0 && len.is_finite()).then(|| g / len)
}

/// Smooths every interior node of `mesh` (see the module docs) and reports the quality per kind
/// before and after. The mesh stays valid after every move; boundary nodes never move; no
/// element's scaled Jacobian ends at or below 0, no hex below the worst hex before.
pub fn smooth_globally(mesh: &mut Mesh, ops: &mut TetOps, opts: &GlobalOptions) -> GlobalReport {
    smooth_globally_except(mesh, ops, opts, &[])
}

/// [`smooth_globally`], leaving the nodes in `frozen` (sorted ascending) where they are.
pub fn smooth_globally_except(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    opts: &GlobalOptions,
    frozen: &[NodeId],
) -> GlobalReport {
    let movable = |mesh: &Mesh, n: NodeId| mesh.node(n).tag == NodeTag::Interior && frozen.binary_search(&n).is_err();
    let before = mesh_quality(mesh);
    let mut report = GlobalReport { before, ..GlobalReport::default() };
    let mut hex_floor = vec![f64::INFINITY; mesh.hex_ids().last().map_or(0, |h| h as usize + 1)];
    for h in mesh.hex_ids() {
        let own = element_quality(mesh, ElemRef::hex(h), NodeId::MAX, DVec3::ZERO);
        hex_floor[h as usize] = (own - opts.hex_allowance).max(before.hex.min_sj);
    }
    let mut star =
        Star { elems: Vec::new(), hex_floor, tet_floor: before.tet.min_sj, pyramid_floor: before.pyramid.min_sj };
    let mut nb: Vec<NodeId> = Vec::new();
    let mut moved_nb: Vec<NodeId> = Vec::new();
    // Worst star first, so the worst elements get the first say; ties by node id.
    let mut nodes: Vec<(f64, NodeId)> = mesh
        .node_ids()
        .filter(|&n| movable(mesh, n) && !mesh.star(n).is_empty())
        .map(|n| (star_worst(mesh, n), n))
        .collect();
    nodes.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut order: Vec<NodeId> = nodes.into_iter().map(|(_, n)| n).collect();
    for sweep in 0..opts.sweeps {
        if order.is_empty() {
            break;
        }
        report.sweeps += 1;
        moved_nb.clear();
        for &n in &order {
            report.visits += 1;
            star.elems.clear();
            star.elems.extend_from_slice(mesh.star(n));
            let old = mesh.pos(n);
            let Some(now) = star.judge(mesh, n, old, f64::NEG_INFINITY, None) else { continue };
            edge_neighbours(mesh, n, &mut nb);
            if nb.is_empty() {
                continue;
            }
            // The constrained Laplacian step: kept where it raises the star's mean and does not
            // lower its worst element.
            let mut best = (now, old);
            let centroid = nb.iter().map(|&m| mesh.pos(m)).sum::<DVec3>() / nb.len() as f64;
            for f in [1.0, 0.5, 0.25] {
                let p = old.lerp(centroid, f);
                if let Some(j) = star.judge(mesh, n, p, best.0.worst - MIN_GAIN, Some(best.0.index)) {
                    if j.worst >= best.0.worst && j.sum > best.0.sum + MIN_GAIN {
                        best = (j, p);
                        break;
                    }
                }
            }
            // The optimisation, where the worst element is bad enough to need it: the worst
            // element decides, within the mean trade (none in the last `pure_sweeps` sweeps).
            let trade = if sweep + opts.pure_sweeps >= opts.sweeps { f64::INFINITY } else { opts.mean_trade };
            let wins = |j: &Judged, best: &Judged| {
                j.worst > best.worst + MIN_GAIN && j.sum >= best.sum - trade * (j.worst - best.worst)
            };
            let from_laplacian = best.1 != old;
            let mut from_optimisation = false;
            if opts.optimise && best.0.worst < opts.optimise_below {
                let h = nb.iter().map(|&m| mesh.pos(m).distance(old)).fold(f64::INFINITY, f64::min);
                let mut step = 0.2 * h;
                // Each round either improves by MIN_GAIN or halves the step; the cap only bounds
                // a pathological plateau.
                let mut rounds = 0;
                while step >= h / 256.0 && rounds < MAX_ROUNDS {
                    rounds += 1;
                    let mut dirs = [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z, DVec3::ZERO];
                    // The worst element's ascent at the current best position.
                    dirs[6] = ascent(mesh, star.elems[best.0.index], n, best.1, 1e-3 * h).unwrap_or(DVec3::ZERO);
                    let mut improved = false;
                    for d in dirs {
                        if d == DVec3::ZERO {
                            continue;
                        }
                        let p = best.1 + d * step;
                        if let Some(j) = star.judge(mesh, n, p, best.0.worst + MIN_GAIN, Some(best.0.index)) {
                            if wins(&j, &best.0) {
                                best = (j, p);
                                improved = true;
                                from_optimisation = true;
                            }
                        }
                    }
                    if !improved {
                        step *= 0.5;
                    }
                }
            }
            if best.1 == old {
                continue;
            }
            let Ok((plan, fraction)) = plan_relocate(mesh, n, best.1) else { continue };
            // The target passed `judge` (exactly where an element is nearly flat; elsewhere no
            // sign is in doubt), so the relocation's own exact test lets it go the whole way.
            if fraction < 1.0 || ops.apply(mesh, &plan).is_err() {
                continue;
            }
            if from_optimisation {
                report.optimisation_moves += 1;
            } else if from_laplacian {
                report.laplacian_moves += 1;
            }
            moved_nb.extend(nb.iter().copied().filter(|&m| movable(mesh, m)));
            moved_nb.push(n);
        }
        moved_nb.sort_unstable();
        moved_nb.dedup();
        std::mem::swap(&mut order, &mut moved_nb);
    }
    report.after = mesh_quality(mesh);
    report
}

/// The worst element at node `n` as it stands.
fn star_worst(mesh: &Mesh, n: NodeId) -> f64 {
    let p = mesh.pos(n);
    mesh.star(n).iter().map(|&e| element_quality(mesh, e, n, p)).fold(f64::INFINITY, f64::min)
}
