//! Edge determination (3.8.1) with closure resolution (3.8.2): the side edge `E_k` from base node
//! `N_k` to its top node, selected among the tet edges at `N_k` or made by a transformation.

use crate::closure::{beta, category, chi, Category, Lambda};
use crate::error::FailReason;
use crate::params::FrontOptions;
use crate::proto::ProtoHex;
use crate::state::adjacent;
use crate::store::Fronts;
use hmorph_tetops::{plan_swap23, TetOps};
use hmorph_topo::mesh::{NodeId, TetId, NONE};
use hmorph_topo::{DVec3, Mesh, NodeTag};
use std::f64::consts::PI;

/// Fronts whose angle to the base exceeds this are left out of `V_k` (3.8.1).
pub const V_EXCLUDE_ANGLE: f64 = 5.0 * PI / 4.0;

/// A barycentric share below this puts `V_k` on a face of the tet rather than inside it.
const ON_FACE: f64 = 0.05;

/// The ideal projection `V_k` at base node `k`: the mean of the base's normal and the normals of
/// the fronts adjacent to the base at the two base edges at `N_k`, leaving out those at an
/// angle above `5 pi / 4`. Unit length (the base normal if the mean vanishes).
pub fn projection(mesh: &Mesh, fronts: &Fronts, proto: &ProtoHex, k: usize) -> DVec3 {
    let Some(base) = fronts.get(proto.base) else { return DVec3::ZERO };
    let nb = base.normal(mesh);
    let mut sum = nb;
    for (a, b) in [(proto.b(k + 3), proto.b(k)), (proto.b(k), proto.b(k + 1))] {
        let Some(i) = base.index_of(a).filter(|&i| base.quad[(i + 1) % 4] == b) else { continue };
        if let Some((g, alpha)) = adjacent(mesh, fronts, proto.base, i) {
            if alpha <= V_EXCLUDE_ANGLE {
                if let Some(other) = fronts.get(g) {
                    sum += other.normal(mesh);
                }
            }
        }
    }
    let v = sum.normalize_or_zero();
    if v == DVec3::ZERO {
        nb
    } else {
        v
    }
}

/// The length `h` of 3.8.1: the mean length of the side edges known so far (the proto-hex's edges
/// in the same topological direction), or the square root of the base's area in state 0.
pub fn ideal_length(mesh: &Mesh, fronts: &Fronts, proto: &ProtoHex) -> f64 {
    let area = fronts.get(proto.base).map_or(0.0, |f| f.area(mesh));
    if proto.base_state == 0 {
        return area.sqrt();
    }
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..4 {
        if let Some(t) = proto.t(k) {
            sum += mesh.pos(proto.b(k)).distance(mesh.pos(t));
            n += 1;
        }
    }
    if n == 0 {
        area.sqrt()
    } else {
        sum / n as f64
    }
}

/// The quads of the proto-hex that choosing `m` as top node `k` would complete (eq. 3's input):
/// the sides before and at `k`, then the top, those whose four nodes are then known, in the
/// first `.1` entries. (A fixed array: this runs for every closure candidate.)
fn quads_with(mesh: &Mesh, proto: &ProtoHex, k: usize, m: NodeId) -> ([[DVec3; 4]; 3], usize) {
    let mut nodes = proto.nodes;
    nodes[4 + k] = m;
    let top = |j: usize| Some(nodes[4 + j % 4]).filter(|&n| n != NONE);
    let side = |j: usize| Some([nodes[j % 4], nodes[(j + 1) % 4], top(j + 1)?, top(j)?]);
    let mut out = [[DVec3::ZERO; 4]; 3];
    let mut len = 0;
    let quads = [side((k + 3) % 4), side(k), (|| Some([top(0)?, top(1)?, top(2)?, top(3)?]))()];
    for q in quads.into_iter().flatten() {
        out[len] = q.map(|n| mesh.pos(n));
        len += 1;
    }
    (out, len)
}

/// The distinct other ends of the tet edges at `n`, ascending.
fn neighbours(mesh: &Mesh, n: NodeId) -> Vec<NodeId> {
    let mut v: Vec<NodeId> = mesh.tets_around(n).flat_map(|t| mesh.tet(t).v).filter(|&x| x != n).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// What edge determination did at one base node, for the report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeWork {
    /// Closure edges taken (categories 1 and 2).
    pub closures: u32,
    /// Nodes relocated to shorten an edge.
    pub relocations: u32,
    /// Nodes added (edge split, face split).
    pub nodes_added: u32,
}

/// What edge determination reads: the fronts, the proto-hex so far, the lambda values of its base
/// and the options.
#[derive(Clone, Copy, Debug)]
pub struct EdgeInputs<'a> {
    /// The fronts.
    pub fronts: &'a Fronts,
    /// The proto-hex so far.
    pub proto: &'a ProtoHex,
    /// Lambda from its base (3.8.2), computed on first use: only closure candidates need it.
    pub lambda: &'a std::cell::OnceCell<Lambda>,
    /// The options.
    pub opts: &'a FrontOptions,
}

/// Determines side edge `k` of the proto-hex and returns its top node; the caller records it.
/// The mesh may have been transformed (relocation, swap23, splits), always validly.
pub fn determine(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    inp: &EdgeInputs<'_>,
    k: usize,
    work: &mut EdgeWork,
) -> Result<NodeId, FailReason> {
    let EdgeInputs { fronts, proto, lambda, opts } = *inp;
    let nk = proto.b(k);
    let p = mesh.pos(nk);
    let v = projection(mesh, fronts, proto, k);
    // Not below `min_projection_ratio` of the surface quad's size the layers grew from: where
    // `h` comes from a converging region's small hexes it would otherwise keep them small.
    let size = fronts.get(proto.base).map_or(0.0, |f| f.size);
    let h = ideal_length(mesh, fronts, proto).max(opts.min_projection_ratio * size);
    if v == DVec3::ZERO || h.is_nan() || h <= 0.0 {
        return Err(FailReason::EdgeDetermination);
    }
    let eps_closure = opts.closure_epsilon(proto.level);
    let beta_t = opts.beta_threshold(proto.level);
    // (category, -score, theta, node): the best candidate is the least.
    let mut best_closure: Option<(Category, f64, NodeId)> = None;
    let mut best_free: Option<(f64, NodeId)> = None;
    for m in neighbours(mesh, nk) {
        if proto.nodes.contains(&m) || mesh.quad_with_diagonal(nk, m).is_some() {
            continue;
        }
        let d = mesh.pos(m) - p;
        let len = d.length();
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        let theta = (v.dot(d) / len).clamp(-1.0, 1.0).acos();
        let cat = category(fronts, nk, m);
        match cat {
            Category::FrontEdge | Category::FrontNode => {
                if theta >= eps_closure {
                    continue;
                }
                let (quads, n) = quads_with(mesh, proto, k, m);
                let beta_m = beta(&quads[..n]);
                // chi is 0 or 1 and only lowers the score: where beta alone is under the
                // threshold or cannot beat the best closure so far, chi cannot change the choice,
                // and its lambda search (a tenth of the front's time) is not run.
                if beta_m < beta_t || best_closure.is_some_and(|(c, bb, _)| c < cat || (c == cat && beta_m <= bb)) {
                    continue;
                }
                let lam = lambda.get_or_init(|| Lambda::from_base(proto.base));
                let b = beta_m - chi(mesh, fronts, lam, cat, nk, m);
                if b < beta_t {
                    continue;
                }
                let better = match best_closure {
                    None => true,
                    Some((c, bb, _)) => cat < c || (cat == c && b > bb),
                };
                if better {
                    best_closure = Some((cat, b, m));
                }
            }
            Category::Free => {
                if theta < opts.epsilon && best_free.is_none_or(|(t, _)| theta < t) {
                    best_free = Some((theta, m));
                }
            }
        }
    }
    if let Some((cat, _, m)) = best_closure {
        work.closures += 1;
        if cat == Category::FrontEdge {
            return Ok(m);
        }
        // A node on an opposite front: too far means a new node on the edge (3.8.1).
        return shorten(mesh, ops, inp, (nk, m, h), work, false);
    }
    if let Some((_, m)) = best_free {
        return shorten(mesh, ops, inp, (nk, m, h), work, true);
    }
    project(mesh, ops, inp, (nk, v, h), work)
}

/// The 1.5 h rule of 3.8.1 on edge `nk-m`: relocate `N_m` towards length `h` if it may move
/// (`movable`: an interior node on no front), else, or if still too long, split the edge at `h`.
fn shorten(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    inp: &EdgeInputs<'_>,
    (nk, m, h): (NodeId, NodeId, f64),
    work: &mut EdgeWork,
    movable: bool,
) -> Result<NodeId, FailReason> {
    let (fronts, opts) = (inp.fronts, inp.opts);
    let p = mesh.pos(nk);
    let len = p.distance(mesh.pos(m));
    if len <= opts.max_length_ratio * h {
        return Ok(m);
    }
    if movable && mesh.node(m).tag == NodeTag::Interior && !fronts.node_on_front(m) {
        let target = p + (mesh.pos(m) - p) * (h / len);
        if relocate_opening(mesh, ops, m, target) {
            work.relocations += 1;
        }
        let now = p.distance(mesh.pos(m));
        if now <= opts.max_length_ratio * h {
            return Ok(m);
        }
    }
    let now = p.distance(mesh.pos(m));
    let change = ops.edge_split(mesh, nk, m, h / now).map_err(|_| FailReason::EdgeDetermination)?;
    work.nodes_added += 1;
    change.new_node.ok_or(FailReason::EdgeDetermination)
}

/// Relocates interior node `n` towards `target` (Table 1's relocation, which backs off where a
/// tet would invert); where it stops short, the far faces of the tets that fold at `target` are
/// flipped away ([`hmorph_tetops::open_link`]) and it moves again. Whether it moved at all. The
/// paper's 3.8.1 relocates `N_m` to length `h`; the flips let it get there where the tets
/// round it, not the hexes, are what stops it.
fn relocate_opening(mesh: &mut Mesh, ops: &mut TetOps, n: NodeId, target: DVec3) -> bool {
    let moved = match ops.relocate(mesh, n, target) {
        Ok(f) if f >= 1.0 => return true,
        Ok(_) => true,
        Err(_) => false,
    };
    let again = hmorph_tetops::open_link(mesh, ops, &[n], target, &[]) && ops.relocate(mesh, n, target).is_ok();
    moved || again
}

/// Where the ray from `p` along `v` leaves the star of `nk`.
enum Hit {
    /// Inside tet `t`, through its face `f` opposite `nk`, at `at`.
    Tet { t: TetId, f: u8, at: DVec3 },
    /// In the plane of a face at `nk`: on edge `a-b` opposite `nk`, at parameter `s` from `a`.
    Face { a: NodeId, b: NodeId, s: f64 },
}

/// Finds the tet of the star of `nk` whose cone holds `v` (3.8.1: all `d_i < 0`), or the face
/// it lies in.
fn locate(mesh: &Mesh, nk: NodeId, v: DVec3) -> Option<Hit> {
    let p = mesh.pos(nk);
    for t in mesh.tets_around(nk) {
        let tet = mesh.tet(t);
        let Some(i) = tet.v.iter().position(|&x| x == nk) else { continue };
        let face = mesh.tet_face(t, i as u8);
        let [a, b, c] = face.map(|n| mesh.pos(n) - p);
        let m = glam::DMat3::from_cols(a, b, c);
        let det = m.determinant();
        if det.abs() < f64::MIN_POSITIVE {
            continue;
        }
        let x = m.inverse() * v;
        let sum = x.x + x.y + x.z;
        if sum.is_nan() || sum <= 0.0 {
            continue;
        }
        let w = [x.x / sum, x.y / sum, x.z / sum];
        if w.iter().any(|&c| c < -1e-12) {
            continue;
        }
        let small: Vec<usize> = (0..3).filter(|&j| w[j] < ON_FACE).collect();
        match small.len() {
            0 => return Some(Hit::Tet { t, f: i as u8, at: p + v / sum }),
            1 => {
                let j = small[0];
                let (u, z) = ((j + 1) % 3, (j + 2) % 3);
                let s = w[z] / (w[u] + w[z]);
                return Some(Hit::Face { a: face[u], b: face[z], s });
            }
            _ => return None,
        }
    }
    None
}

/// No edge within epsilon: form one (Figure 5 b-d). swap23 with the tet beyond if the new edge
/// is within epsilon, else a face split where `V_k` meets the face; an edge split where `V_k`
/// lies in a face. A new node too far away is then relocated towards `h`.
fn project(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    inp: &EdgeInputs<'_>,
    (nk, v, h): (NodeId, DVec3, f64),
    work: &mut EdgeWork,
) -> Result<NodeId, FailReason> {
    let (fronts, opts) = (inp.fronts, inp.opts);
    let p = mesh.pos(nk);
    let hit = locate(mesh, nk, v).ok_or(FailReason::EdgeDetermination)?;
    let new_node = match hit {
        Hit::Tet { t, f, at } => {
            let beyond = mesh.tet(t).adj[f as usize];
            let apex = beyond.tet().map(|u| {
                let face = mesh.tet_face(t, f);
                mesh.tet(u).v.into_iter().find(|x| !face.contains(x)).unwrap_or(NONE)
            });
            let swapped = match apex {
                Some(m) if m != NONE && !fronts.node_on_front(m) => {
                    let d = mesh.pos(m) - p;
                    let theta = (v.dot(d) / d.length()).clamp(-1.0, 1.0).acos();
                    theta < opts.epsilon
                        && plan_swap23(mesh, t, f).and_then(|plan| ops.apply(mesh, &plan)).is_ok()
                        && mesh.tet_edge_exists(nk, m)
                }
                _ => false,
            };
            if let (true, Some(m)) = (swapped, apex) {
                return shorten(mesh, ops, inp, (nk, m, h), work, true);
            }
            let change = ops.face_split(mesh, t, f, at).map_err(|_| FailReason::EdgeDetermination)?;
            change.new_node
        }
        Hit::Face { a, b, s } => {
            if !(s > 0.0 && s < 1.0) {
                return Err(FailReason::EdgeDetermination);
            }
            let change = ops.edge_split(mesh, a, b, s).map_err(|_| FailReason::EdgeDetermination)?;
            change.new_node
        }
    };
    let n = new_node.ok_or(FailReason::EdgeDetermination)?;
    work.nodes_added += 1;
    if !mesh.tet_edge_exists(nk, n) {
        return Err(FailReason::EdgeDetermination);
    }
    // The new node sits where V_k meets the face, which may be far from h: move it along V_k.
    let len = p.distance(mesh.pos(n));
    let off = len > opts.max_length_ratio * h || len < h / opts.max_length_ratio;
    if off && ops.relocate(mesh, n, p + v * h).is_ok() {
        work.relocations += 1;
    }
    Ok(n)
}
