//! The smoothing of one node: the target from the equations of its kind, then the move through
//! tetops' node relocation, kept only where the worst hex scaled Jacobian at the node does not fall.

use crate::classify::{corner_of, fan_locals, laplacian_neighbours, surroundings, NodeKind, Surroundings};
use crate::corner::{hex_contribution, mean, DIRECTIONS};
use crate::error::SmoothError;
use crate::frame::hex_frame;
use crate::row::{edge_contribution, EdgeFan};
use glam::DVec3;
use hmorph_tetops::{plan_relocate, Refusal};
use hmorph_topo::mesh::{edge_key, ElemKind, ElemRef, HeldPlanes, NodeId};
use hmorph_topo::quality::{hex_scaled_jacobian, is_verdict_undefined};
use hmorph_topo::{Mesh, NodeTag};

/// How many times a move that would lower the worst hex scaled Jacobian is halved before it is
/// refused (the last fraction tried is `2^-QUALITY_BACKOFFS` of the first).
pub const QUALITY_BACKOFFS: u32 = 12;

/// The current proto-hex, as eq. 7 needs it: the edges it made (`c_k = 0` on them) and the state
/// of its base front (paper 3.5, a bit field; for state 0, `c_k = 1` on every edge).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ProtoHex {
    /// Edges made by the current proto-hex, either orientation.
    pub new_edges: Vec<[NodeId; 2]>,
    /// The state bit field of the proto-hex's base front; only whether it is 0 matters here.
    pub base_state: u8,
}

impl ProtoHex {
    /// Eq. 7's `c_k` for the edge `a-b`: 0 if the current proto-hex made it (and its base front is
    /// not in state 0), else 1.
    pub fn c(&self, a: NodeId, b: NodeId) -> f64 {
        let k = edge_key(a, b);
        if self.base_state != 0 && self.new_edges.iter().any(|e| edge_key(e[0], e[1]) == k) {
            0.0
        } else {
            1.0
        }
    }
}

/// Why a move was not made in full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// The whole move to the target was made.
    Kept,
    /// Node relocation backed off so that no tet or hex corner inverts.
    BackedOffInversion,
    /// The move was halved until the worst hex scaled Jacobian at the node no longer fell.
    BackedOffQuality,
    /// No move was made.
    Refused(Refused),
}

/// Why no move was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refused {
    /// The node may not move (an input node, or a pinned one held to three planes).
    FixedNode,
    /// The equations give no position (every term degenerate, e.g. a corner hex whose three
    /// directions all consist of new edges).
    NoTarget,
    /// Every fraction of the move inverts a neighbouring element.
    WouldInvert,
    /// Every fraction tried lowers the worst hex scaled Jacobian at the node.
    QualityWouldFall,
    /// The move of a pinned node would leave one of the planar hex faces it is held to off
    /// its plane.
    PlaneWouldWarp,
}

/// What [`smooth_node`] did with one node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothMove {
    /// The node.
    pub node: NodeId,
    /// Its kind, which chose the equations.
    pub kind: NodeKind,
    /// Its position before.
    pub from: DVec3,
    /// The position the equations give (`None` for a fixed node or no target).
    pub target: Option<DVec3>,
    /// Its position after (equal to `from` when refused).
    pub to: DVec3,
    /// The fraction of the way from `from` to `target` that was made (0 when refused).
    pub fraction: f64,
    /// Whether the move was made in full, backed off, or refused, and why.
    pub outcome: Outcome,
    /// The worst hex scaled Jacobian at the node before (`+inf` without hexes; a degenerate
    /// hex, Verdict's `1e30`, counts as `-inf`).
    pub worst_sj_before: f64,
    /// The same after; never below `worst_sj_before`.
    pub worst_sj_after: f64,
}

/// The worst Verdict scaled Jacobian of the hexes at `n`, with `n` at `p`: `+inf` without hexes
/// (or for a node that does not exist), `-inf` if one is degenerate (Verdict's `1e30`) or NaN.
pub fn worst_hex_sj_at(mesh: &Mesh, n: NodeId, p: DVec3) -> f64 {
    let mut hint = usize::MAX;
    worst_hex_sj_at_least(mesh, n, p, f64::NEG_INFINITY, &mut hint)
}

/// [`worst_hex_sj_at`] where only a worst of at least `bar` is wanted exactly: it stops at the
/// first hex below `bar` and returns that hex's value (so the result is below `bar` exactly when
/// the worst is). The smoothing's quality back-off asks this at every fraction it tries, and
/// most tries it refuses fail on one hex: the element of the star at index `*hint` (the one
/// that fell below the bar last time) is measured first, and the index of the one that falls
/// below is left there. The minimum does not depend on the order.
fn worst_hex_sj_at_least(mesh: &Mesh, n: NodeId, p: DVec3, bar: f64, hint: &mut usize) -> f64 {
    let mut worst = f64::INFINITY;
    if !mesh.node_exists(n) {
        return worst;
    }
    let star = mesh.star(n);
    let sj_of = |e: ElemRef| {
        let v = mesh.hex(e.slot()).v;
        let pts = v.map(|m| if m == n { p } else { mesh.pos(m) });
        let sj = hex_scaled_jacobian(&pts);
        if is_verdict_undefined(sj) || sj.is_nan() {
            f64::NEG_INFINITY
        } else {
            sj
        }
    };
    let first = star.get(*hint).copied().filter(|e| e.kind() == ElemKind::Hex);
    if let Some(e) = first {
        worst = sj_of(e);
        if worst < bar {
            return worst;
        }
    }
    for (i, &e) in star.iter().enumerate() {
        if e.kind() != ElemKind::Hex || i == *hint && first.is_some() {
            continue;
        }
        worst = worst.min(sj_of(e));
        if worst < bar {
            *hint = i;
            return worst;
        }
    }
    worst
}

/// The positions of hex `h` in the Figure 6 frame of its node `n`.
fn local_points(mesh: &Mesh, h: u32, n: NodeId) -> Option<([DVec3; 8], [NodeId; 8])> {
    let frame = corner_of(mesh, h, n).and_then(hex_frame)?;
    let v = mesh.hex(h).v;
    let ids = frame.map(|i| v[i]);
    Some((ids.map(|m| mesh.pos(m)), ids))
}

/// Eq. 5-7 for a corner node: the mean of the contributions of its hexes (`None` if there are
/// none, or the surroundings do not match the node's star).
pub fn corner_target(mesh: &Mesh, s: &Surroundings, proto: Option<&ProtoHex>) -> Option<DVec3> {
    if !matches_star(mesh, s) {
        return None;
    }
    let mut contributions = Vec::with_capacity(s.hexes.len());
    for &h in &s.hexes {
        let Some((local, ids)) = local_points(mesh, h, s.node) else { continue };
        let c: [[f64; 3]; 3] = std::array::from_fn(|d| {
            std::array::from_fn(|k| {
                let (a, b) = DIRECTIONS[d].1[k];
                proto.map_or(1.0, |p| p.c(ids[a], ids[b]))
            })
        });
        if let Some(p) = hex_contribution(&local, &c) {
            contributions.push(p);
        }
    }
    mean(&contributions)
}

/// The eq. 9-18 data of the all-hex edge `n-m` around `hexes` (live hexes using `n`; `None` if one
/// of them does not have `n-m` as an edge).
pub fn edge_fan(mesh: &Mesh, n: NodeId, m: NodeId, hexes: &[u32]) -> Option<EdgeFan> {
    if !mesh.node_exists(m) || !mesh.node_exists(n) {
        return None;
    }
    let mut fan = EdgeFan {
        pj: mesh.pos(m),
        hexes: Vec::with_capacity(hexes.len()),
        ring: Vec::new(),
        opposite_lengths: Vec::new(),
        planes: Vec::with_capacity(hexes.len()),
    };
    let mut ring_ids: Vec<NodeId> = Vec::new();
    for &h in hexes {
        let (frame, lm, a, c) = fan_locals(mesh, h, n, m)?;
        let v = mesh.hex(h).v;
        let ids = frame.map(|i| v[i]);
        fan.hexes.push(ids.map(|x| mesh.pos(x)));
        fan.planes.push([mesh.pos(ids[a[0]]), mesh.pos(ids[c]), mesh.pos(ids[a[1]])]);
        for ak in a {
            // Each face at the edge is seen by two hexes: take it once.
            if ring_ids.contains(&ids[ak]) {
                continue;
            }
            ring_ids.push(ids[ak]);
            let b = crate::frame::local_join(ak, lm)?;
            fan.ring.push(mesh.pos(ids[ak]));
            fan.opposite_lengths.push((mesh.pos(ids[b]) - mesh.pos(ids[ak])).length());
        }
    }
    Some(fan)
}

/// Eq. 5 and 8-19 for a row node: the mean over its all-hex edges of `P_s + Delta_i` (`None` if
/// no edge gives one, or the surroundings do not match the node's star).
pub fn row_target(mesh: &Mesh, s: &Surroundings) -> Option<DVec3> {
    if !matches_star(mesh, s) {
        return None;
    }
    let ps = mesh.pos(s.node);
    let contributions: Vec<DVec3> = s
        .all_hex_edges
        .iter()
        .filter_map(|e| edge_fan(mesh, s.node, e.other, &e.hexes))
        .filter_map(|fan| edge_contribution(ps, &fan))
        .collect();
    mean(&contributions)
}

/// The position the equations of the node's kind give, without moving it (`None` for a fixed node,
/// when every term is degenerate, or when the surroundings do not match the node's star).
pub fn target(mesh: &Mesh, s: &Surroundings, proto: Option<&ProtoHex>) -> Option<DVec3> {
    if !matches_star(mesh, s) {
        return None;
    }
    match s.kind {
        NodeKind::Fixed => None,
        NodeKind::TetLaplacian | NodeKind::HexLaplacian => {
            let nb: Vec<DVec3> = laplacian_neighbours(mesh, s).into_iter().map(|m| mesh.pos(m)).collect();
            mean(&nb)
        }
        NodeKind::Corner => corner_target(mesh, s, proto),
        NodeKind::Row => row_target(mesh, s),
    }
}

/// Smooths node `n` once (paper 3.11): classifies it, computes its target, and moves it through
/// node relocation. The move backs off where a tet or hex corner would invert, then is halved
/// until the worst hex scaled Jacobian at the node does not fall; if none of that works it is
/// refused. A fixed node never moves; a pinned one only within the planes of the planar hex faces
/// at it ([`HeldPlanes`]: those it was pinned for are among them), and only where they all stay
/// planar. `proto` gives the new-edge flags of eq. 7 (none: all
/// `c_k = 1`). On an error the mesh is unchanged.
pub fn smooth_node(mesh: &mut Mesh, n: NodeId, proto: Option<&ProtoHex>) -> Result<SmoothMove, SmoothError> {
    let s = surroundings(mesh, n)?;
    smooth_with(mesh, &s, proto)
}

/// [`smooth_node`] with surroundings the caller already has (see [`surroundings`]). Whatever the
/// surroundings say, the checks cover every element at the node.
pub fn smooth_with(mesh: &mut Mesh, s: &Surroundings, proto: Option<&ProtoHex>) -> Result<SmoothMove, SmoothError> {
    let n = s.node;
    if !mesh.node_exists(n) {
        return Err(SmoothError::NoSuchNode(n));
    }
    if !matches_star(mesh, s) {
        return Err(SmoothError::StaleSurroundings(n));
    }
    let from = mesh.pos(n);
    let before = worst_hex_sj_at(mesh, n, from);
    let mv = SmoothMove {
        node: n,
        kind: s.kind,
        from,
        target: None,
        to: from,
        fraction: 0.0,
        outcome: Outcome::Refused(Refused::FixedNode),
        worst_sj_before: before,
        worst_sj_after: before,
    };
    if s.kind == NodeKind::Fixed {
        return Ok(mv);
    }
    if mesh.node(n).tag == NodeTag::Pinned {
        // A pinned node moves only within the planes of the planar hex faces at it (those it
        // was pinned for among them), and only if they all stay planar.
        let held = HeldPlanes::at(mesh, n, &[]);
        if held.rank() == 3 {
            return Ok(mv);
        }
        mesh.unpin_node(n);
        let moved = move_towards_target(mesh, s, proto, mv, Some(&held));
        mesh.pin_node(n);
        let mut moved = moved?;
        if moved.to != from && !held.hold(mesh) {
            put_back(mesh, &mut moved, Refused::PlaneWouldWarp);
        }
        return Ok(moved);
    }
    if !mesh.node(n).tag.is_movable() {
        return Ok(mv);
    }
    move_towards_target(mesh, s, proto, mv, None)
}

/// The move of [`smooth_with`] of a movable node, its target first taken onto `held`'s planes
/// if given.
fn move_towards_target(
    mesh: &mut Mesh,
    s: &Surroundings,
    proto: Option<&ProtoHex>,
    mut mv: SmoothMove,
    held: Option<&HeldPlanes>,
) -> Result<SmoothMove, SmoothError> {
    let (n, from, before) = (s.node, mv.from, mv.worst_sj_before);
    let onto_planes = |t: DVec3| match held {
        Some(h) => h.nearest(t, None, 1e-9 * (1.0 + from.length())),
        None => Some(t),
    };
    let Some(goal) = target(mesh, s, proto).and_then(onto_planes).filter(|t| t.is_finite()) else {
        mv.outcome = Outcome::Refused(Refused::NoTarget);
        return Ok(mv);
    };
    mv.target = Some(goal);
    let (first, safe) = match plan_relocate(mesh, n, goal) {
        Ok(planned) => planned,
        Err(Refusal::InvertedElement(_)) => {
            mv.outcome = Outcome::Refused(Refused::WouldInvert);
            return Ok(mv);
        }
        Err(Refusal::FixedNode(_)) => return Ok(mv),
        Err(e) => return Err(e.into()),
    };
    let at = |t: f64| from + (goal - from) * t;
    let mut fraction = safe;
    let mut found = None;
    let mut hint = usize::MAX;
    for _ in 0..=QUALITY_BACKOFFS {
        let worst = worst_hex_sj_at_least(mesh, n, at(fraction), before, &mut hint);
        if worst >= before {
            found = Some(worst);
            break;
        }
        fraction *= 0.5;
    }
    let Some(worst_there) = found else {
        mv.outcome = Outcome::Refused(Refused::QualityWouldFall);
        return Ok(mv);
    };
    // The relocation itself. Without a quality back-off it is the first plan, which goes to
    // `at(safe)`, a point its own check found valid. Else a fraction of a feasible move is
    // feasible (the feasible set is convex), so a new plan makes the whole of it; its own
    // back-off would only shorten it.
    let (plan, f2) = if fraction == safe { (first, 1.0) } else { plan_relocate(mesh, n, at(fraction))? };
    plan.apply(mesh)?;
    mv.to = mesh.pos(n);
    mv.fraction = fraction * f2;
    // Where the node went exactly where the loop measured it (the usual case), that measure holds.
    mv.worst_sj_after = if mv.to == at(fraction) { worst_there } else { worst_hex_sj_at(mesh, n, mv.to) };
    if mv.worst_sj_after < before {
        // Only reachable if the relocation shortened the move below the checked fraction.
        put_back(mesh, &mut mv, Refused::QualityWouldFall);
        return Ok(mv);
    }
    mv.outcome = if mv.fraction >= 1.0 {
        Outcome::Kept
    } else if safe < 1.0 && fraction == safe {
        Outcome::BackedOffInversion
    } else {
        Outcome::BackedOffQuality
    };
    Ok(mv)
}

/// Undoes a move already made: the node back where it was, the move recorded as refused for `why`.
fn put_back(mesh: &mut Mesh, mv: &mut SmoothMove, why: Refused) {
    mesh.set_pos(mv.node, mv.from);
    mv.to = mv.from;
    mv.fraction = 0.0;
    mv.worst_sj_after = mv.worst_sj_before;
    mv.outcome = Outcome::Refused(why);
}

/// Whether every element the surroundings name is in the node's star, so reading them is safe.
fn matches_star(mesh: &Mesh, s: &Surroundings) -> bool {
    if !mesh.node_exists(s.node) {
        return false;
    }
    let star = mesh.star(s.node);
    let max = hmorph_topo::mesh::ElemRef::MAX_SLOT;
    let has = |e: hmorph_topo::mesh::ElemRef| star.contains(&e);
    s.hexes.iter().all(|&h| h <= max && has(hmorph_topo::mesh::ElemRef::hex(h)))
        && s.tets.iter().all(|&t| t <= max && has(hmorph_topo::mesh::ElemRef::tet(t)))
        && s.all_hex_edges.iter().all(|e| e.hexes.iter().all(|h| s.hexes.contains(h)))
}

/// Gauss-Seidel passes of [`smooth_node`] over `nodes`, in order, `passes` times; returns every
/// move made or refused, in order. Stops at the first error (the moves before it stay made).
pub fn smooth_nodes(
    mesh: &mut Mesh,
    nodes: &[NodeId],
    proto: Option<&ProtoHex>,
    passes: usize,
) -> Result<Vec<SmoothMove>, SmoothError> {
    let mut out = Vec::with_capacity(nodes.len() * passes);
    for _ in 0..passes {
        for &n in nodes {
            out.push(smooth_node(mesh, n, proto)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn c_k_of_the_proto_hex() {
        let p = ProtoHex { new_edges: vec![[3, 7], [9, 2]], base_state: 0b0001 };
        assert_eq!(p.c(3, 7), 0.0);
        assert_eq!(p.c(7, 3), 0.0, "either orientation");
        assert_eq!(p.c(2, 9), 0.0);
        assert_eq!(p.c(3, 9), 1.0);
        // State 0: every c_k is 1.
        let s0 = ProtoHex { base_state: 0, ..p };
        assert_eq!(s0.c(3, 7), 1.0);
        assert_eq!(ProtoHex::default().c(3, 7), 1.0);
    }

    /// The early exit of the back-off: below the bar exactly when the worst is, the worst itself
    /// otherwise, whatever hex the hint names first. Four hexes round a corner node, moved to
    /// points that spoil one hex or another.
    #[test]
    fn worst_at_least_a_bar_agrees_with_the_worst() {
        let mut m = Mesh::new();
        let mut id = std::collections::HashMap::new();
        for x in 0..3 {
            for y in 0..3 {
                for z in 0..2 {
                    let p = DVec3::new(x as f64, y as f64, z as f64);
                    id.insert((x, y, z), m.add_node(p, NodeTag::Interior));
                }
            }
        }
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let c = |dx: usize, dy: usize, z: usize| id[&(x + dx, y + dy, z)];
            m.add_hex(
                [c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0), c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
                0,
            )
            .unwrap();
        }
        let n = id[&(1, 1, 0)];
        let mut tried = 0;
        for p in [
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.4, 0.9, 0.1),
            DVec3::new(0.5, 1.6, -0.2),
            DVec3::new(1.9, 1.9, 0.3),
        ] {
            let worst = worst_hex_sj_at(&m, n, p);
            for bar in [-2.0, worst - 1e-9, worst, worst + 1e-9, 2.0] {
                for start in [usize::MAX, 0, 1, 2, 3] {
                    let mut hint = start;
                    let w = worst_hex_sj_at_least(&m, n, p, bar, &mut hint);
                    assert_eq!(w < bar, worst < bar, "at {p}, bar {bar}, hint {start}");
                    if worst >= bar {
                        assert_eq!(w, worst, "at {p}, bar {bar}, hint {start}");
                    }
                    tried += 1;
                }
            }
        }
        assert_eq!(tried, 100);
    }
}
