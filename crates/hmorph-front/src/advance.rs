//! The main loop (step 6 of the paper): pick a front by priority, build a proto-hex on the best
//! base, form the hex, smooth, reclassify; give the proto-hex up cleanly (rollback) on failure.

use crate::edge::{determine, EdgeInputs, EdgeWork};
use crate::error::{FailReason, FrontError};
use crate::faces::{diagonal_matters, recover_quad};
use crate::front::{rotate, Front, FrontId, FrontStatus};
use crate::hexform::{corners_positive, flood, quality, replace};
use crate::params::FrontOptions;
use crate::planar;
use crate::proto::{diagonal_edge, side_diagonal, ProtoHex, BASE_DIAGONAL, TOP_DIAGONAL};
use crate::report::FrontReport;
use crate::state::{adjacent, classify_all, state_from, STATE_ANGLE};
use crate::store::Adjacents;
use crate::store::{is_front_constraint, Fronts};
use hmorph_recover::recovery::{transaction, RecoveryStats};
use hmorph_tetops::{Counters, TetOps};
use hmorph_topo::geom::Diagonal;
use hmorph_topo::mesh::{HexId, NodeId};
use hmorph_topo::Mesh;

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// A hex was formed on base front `base` (picked through front `picked`).
    Hex {
        /// The new hex.
        hex: HexId,
        /// The front that was picked by priority.
        picked: FrontId,
        /// The base the proto-hex was built on (the largest-area front of the proto-hex).
        base: FrontId,
    },
    /// Two fronts were seamed (3.12): they are now one face between two hexes.
    Seam {
        /// The two fronts.
        fronts: [FrontId; 2],
        /// The node the last merge kept.
        node: NodeId,
    },
    /// The proto-hex on front `front` was refused because two side fronts gave one base corner
    /// different top nodes, and the two were merged into `node`; the front is tried again.
    TopMerge {
        /// The front whose proto-hex was refused.
        front: FrontId,
        /// The merged node.
        node: NodeId,
    },
    /// The proto-hex on the picked front was given up; the mesh is exactly as before.
    Failed {
        /// The front that was picked and is now marked failed.
        front: FrontId,
        /// Why.
        reason: FailReason,
    },
}

/// The least tet scaled Jacobian the flattening of the fronts left may leave at a face's nodes
/// (or the least there before, if lower): `--stop-after front` writes the front's mesh as it is.
const LEFT_FLATTEN_TET_FLOOR: f64 = 1e-3;

/// The advancing front over one mesh: the fronts, the options and the counters so far.
#[derive(Clone, Debug)]
pub struct Advancer {
    fronts: Fronts,
    opts: FrontOptions,
    report: FrontReport,
    start: Counters,
    /// The level whose start-of-level cleanup ran last (`None` before the first).
    level: Option<u32>,
    /// Pairs of fronts met at an angle below the seam angle, to seam before the next proto-hex:
    /// (front, adjacent front, edge of the first).
    pending_seams: Vec<(FrontId, FrontId, usize)>,
    /// Pairs already tried (each pair once).
    seams_tried: std::collections::BTreeSet<(FrontId, FrontId)>,
    /// The tets the last start-of-level cleanups could not improve (skipped until something
    /// near them changes).
    unimproved: crate::cleanup::Unimproved,
    /// Regions no new hex may have a node in.
    keep_out: Vec<crate::KeepOut>,
    /// The base corner and its two top nodes where the last proto-hex failed step 6b because two
    /// side fronts disagree (for `FrontOptions::merge_conflicting_tops`).
    conflict: std::cell::Cell<Option<(NodeId, NodeId, NodeId)>>,
    /// Hexes refused because a new face of fixed nodes folds onto an input quad along an edge
    /// (counted where the refusal is decided, which only reads the mesh).
    edge_folds: std::cell::Cell<u64>,
    /// Whether the fronts left were flattened at the end (`FrontOptions::flatten_left`).
    left_flattened: bool,
    /// Reclassification's scratch: per front, the last gathering that listed it, so that the
    /// fronts round a hex are collected once each rather than sorted with their repeats.
    listed: Vec<u64>,
    gathering: u64,
}

/// A hex formed inside the checkpoint, before the front store is updated.
struct Formed {
    hex: HexId,
    proto: ProtoHex,
    /// The hex's layer: the lowest level of the fronts it consumed.
    layer: u32,
    /// Recovered faces: (quad oriented towards its tets, constraint).
    new_faces: Vec<([NodeId; 4], u32)>,
    /// Existing fronts that became faces of the hex.
    consumed: Vec<FrontId>,
    work: EdgeWork,
    recovery: RecoveryStats,
    removed_nodes: u64,
    /// Reused faces made planar for the hex's split.
    flattened: u64,
    /// Whether they were those of the numbering with more of them (the other's could not be).
    other_numbering: bool,
}

impl Advancer {
    /// The initial front (3.4) of a boundary-constrained tet mesh, classified (3.5). The mesh is
    /// not changed.
    pub fn new(mesh: &Mesh, ops: &TetOps, opts: FrontOptions) -> Result<Advancer, FrontError> {
        Ok(Self::with_fronts(mesh, ops, opts, Fronts::from_boundary(mesh)?))
    }

    /// An advancer that goes on from a mixed mesh the front has already worked on (and perhaps
    /// another stage after it: hexes split back into tets, say): its fronts are every quad that
    /// faces tets ([`Fronts::from_mesh`]), at the level above the hex behind it, all queued
    /// again (the failed ones too: the level cleanups of the new run change the tets they failed
    /// on; queueing only those at the hexes split back was measured, docs/pipeline.md).
    pub fn resume(mesh: &Mesh, ops: &TetOps, opts: FrontOptions) -> Result<Advancer, FrontError> {
        Ok(Self::with_fronts(mesh, ops, opts, Fronts::from_mesh(mesh)?))
    }

    fn with_fronts(mesh: &Mesh, ops: &TetOps, opts: FrontOptions, mut fronts: Fronts) -> Advancer {
        classify_all(mesh, &mut fronts);
        Advancer {
            fronts,
            opts,
            report: FrontReport::default(),
            start: ops.counters,
            level: None,
            pending_seams: Vec::new(),
            seams_tried: Default::default(),
            unimproved: Default::default(),
            keep_out: Vec::new(),
            conflict: std::cell::Cell::new(None),
            edge_folds: std::cell::Cell::new(0),
            left_flattened: false,
            listed: Vec::new(),
            gathering: 0,
        }
    }

    /// From now on, no hex is formed with a node in any of `regions` (its proto-hex fails with
    /// `FailReason::KeptOut`). Hexes already formed stay.
    pub fn keep_out(&mut self, regions: &[crate::KeepOut]) {
        self.keep_out.extend_from_slice(regions);
    }

    /// 3.11's local smoothing of `n`. Where tets round the node stop the move short of its
    /// target (the smoother backs off or refuses where a tet would invert), their far faces are
    /// flipped away (`hmorph_tetops::open_link`) and the node is smoothed again: the hexes, not
    /// the tets ahead of the front, are what the smoothing is for. A move into a kept-out region
    /// is undone (the node goes back to where that move started, which is the mesh as it was
    /// before it): the regions stay free of hex nodes after a hex forms as well. The returned
    /// move runs from where the node was to where it is.
    fn smooth_node(
        &self,
        mesh: &mut Mesh,
        ops: &mut TetOps,
        n: NodeId,
        proto: Option<&hmorph_smooth::ProtoHex>,
    ) -> Option<hmorph_smooth::SmoothMove> {
        use hmorph_smooth::{Outcome, Refused};
        let into_kept_out =
            |m: &hmorph_smooth::SmoothMove| m.to != m.from && crate::KeepOut::any_contains(&self.keep_out, m.to);
        let first = hmorph_smooth::smooth_node(mesh, n, proto).ok()?;
        if into_kept_out(&first) {
            mesh.set_pos(n, first.from);
            return None;
        }
        let stopped_by_tets =
            matches!(first.outcome, Outcome::BackedOffInversion | Outcome::Refused(Refused::WouldInvert));
        let Some(goal) = first.target.filter(|_| stopped_by_tets) else { return Some(first) };
        if !hmorph_tetops::open_link(mesh, ops, &[n], goal, &[]) {
            return Some(first);
        }
        let Ok(again) = hmorph_smooth::smooth_node(mesh, n, proto) else { return Some(first) };
        if into_kept_out(&again) {
            mesh.set_pos(n, again.from);
            return Some(first);
        }
        Some(hmorph_smooth::SmoothMove { from: first.from, ..again })
    }

    /// Whether node `n` lies in a region kept free of hexes.
    fn kept_out(&self, mesh: &Mesh, n: NodeId) -> bool {
        crate::KeepOut::any_contains(&self.keep_out, mesh.pos(n))
    }

    /// The fronts.
    pub fn fronts(&self) -> &Fronts {
        &self.fronts
    }

    /// The counters so far (transformations since [`Advancer::new`]).
    pub fn report(&self, ops: &TetOps) -> FrontReport {
        let mut r = self.report.clone();
        r.transformations = ops.counters.since(&self.start);
        r.fronts_left = self.fronts.all().iter().filter(|f| f.is_live()).count() as u64;
        r.edge_folds = self.edge_folds.get();
        r
    }

    /// Takes the next front by priority and tries one proto-hex on it. `None` when every front
    /// is processed or failed (or `max_hexes` is reached). After every step the mesh is valid:
    /// a formed hex is committed whole, a failed one rolled back whole.
    pub fn step(&mut self, mesh: &mut Mesh, ops: &mut TetOps) -> Option<Step> {
        if self.report.hexes as usize >= self.opts.max_hexes {
            return None;
        }
        // 6c: a new level starts with a cleanup of all remaining tets. Level 0 starts from the
        // tet mesh as the tet stage left it (already improved there).
        if let Some(l) = self.fronts.next_level() {
            // The next layer's seeds go in first, so that the cleanup's flips and smoothing shape
            // their tets with the others (seeding after it was measured: no better).
            if self.level.is_some_and(|done| l > done) && l <= self.opts.last_seeded_level {
                self.report.nodes_added +=
                    crate::layer_seeds::seed_level(mesh, ops, &self.fronts, l, self.opts.level_seeds) as u64;
            }
            if self.level.is_some_and(|done| l > done) && self.opts.level_cleanup {
                let (flips, moves) = crate::cleanup::improve_all(mesh, ops, &mut self.unimproved);
                self.report.cleanup_flips += flips as u64;
                self.report.cleanup_moves += moves as u64;
                self.report.levels_started += 1;
            }
            if self.level.is_none_or(|done| l > done) {
                if self.level.is_some() && self.opts.retry_failed {
                    self.retry_failed(l);
                }
                self.level = Some(l);
            }
        }
        if let Some(seamed) = self.seam_pending(mesh, ops) {
            return Some(seamed);
        }
        let Some(picked) = self.fronts.pop() else {
            if self.opts.flatten_left && !self.left_flattened {
                self.left_flattened = true;
                self.report.left_flattened += self.flatten_left(mesh, ops);
            }
            return None;
        };
        // 6c: a front that failed before gets the tets near it improved first.
        if self.opts.cleanup && self.fronts.get(picked).is_some_and(|f| f.failures > 0) {
            let nodes = self.fronts.get(picked).map(|f| f.quad).unwrap_or_default();
            self.report.cleanup_flips += crate::cleanup::improve_near(mesh, ops, &nodes, &mut self.unimproved) as u64;
        }
        self.report.attempts += 1;
        let mut cp = mesh.checkpoint();
        let counters = ops.counters;
        self.conflict.set(None);
        // A hex one of whose new faces folds onto a live front is refused (`crate::fold`); where
        // the fold's node of the new face is one edge determination chose, the proto-hex is
        // tried once more with the front's node there instead (`FrontOptions::snap_folds`).
        let mut attempted = self.attempt_unfolded(mesh, ops, picked, None, None);
        if let Err((_, Some(snap))) = attempted {
            mesh.rollback(cp);
            ops.counters = counters;
            cp = mesh.checkpoint();
            attempted = self.attempt_unfolded(mesh, ops, picked, None, Some(snap));
            if attempted.is_ok() {
                self.report.fold_snaps += 1;
            }
        }
        let mut attempted = attempted.map_err(|(r, _)| r);
        if attempted.is_err() && self.opts.own_base_on_failure {
            // 3.6 takes the largest front of the proto-hex as its base; where the proto-hex on
            // that base fails, the one on the picked front itself, from the mesh as it was (and
            // the base judged on that mesh, not on what the failed attempt left).
            mesh.rollback(cp);
            ops.counters = counters;
            cp = mesh.checkpoint();
            if self.choose_base(mesh, picked) != picked {
                let again = self.attempt_unfolded(mesh, ops, picked, Some(picked), None).map_err(|(r, _)| r);
                if again.is_ok() {
                    self.report.own_base_hexes += 1;
                    attempted = again;
                }
            }
        }
        match attempted {
            Ok(formed) => {
                mesh.commit(cp);
                let base = formed.proto.base;
                let hex = formed.hex;
                self.finish(mesh, ops, formed);
                Some(Step::Hex { hex, picked, base })
            }
            Err(reason) => {
                mesh.rollback(cp);
                ops.counters = counters;
                self.report.fail(reason);
                if let Some(f) = self.fronts.get_mut(picked) {
                    f.status = FrontStatus::Failed(reason);
                    f.failures += 1;
                }
                if reason == FailReason::Topology && self.opts.merge_conflicting_tops {
                    if let Some(step) = self.merge_conflicting_tops(mesh, ops, picked) {
                        return Some(step);
                    }
                }
                Some(Step::Failed { front: picked, reason })
            }
        }
    }

    /// [`Advancer::attempt`], refused with `FailReason::Fold` where a new face would fold onto a
    /// live front (over three nodes, or, with four fixed nodes, onto an input quad along an
    /// edge); then also, on a first try with `FrontOptions::snap_folds`, the base corner and
    /// front node to try instead, where the fold's node of the new face is a top node edge
    /// determination chose (the end of one of the proto-hex's new side edges).
    fn attempt_unfolded(
        &self,
        mesh: &mut Mesh,
        ops: &mut TetOps,
        picked: FrontId,
        base: Option<FrontId>,
        forced: Option<(NodeId, NodeId)>,
    ) -> Result<Formed, (FailReason, Option<(NodeId, NodeId)>)> {
        let formed = self.attempt(mesh, ops, picked, base, forced).map_err(|r| (r, None))?;
        if !self.opts.refuse_folds {
            return Ok(formed);
        }
        let fold = formed.new_faces.iter().find_map(|&(q, _)| {
            crate::fold::folded_onto(mesh, &self.fronts, q, &formed.consumed, self.opts.seam_angle).map(|g| (q, g))
        });
        let Some((q, g)) = fold else {
            // A face of four fixed nodes folded onto an input quad along an edge: refused too, with
            // nothing to snap (no node of it may move).
            let edge_fold = formed.new_faces.iter().any(|&(q, _)| {
                crate::fold::edge_folded_onto(mesh, &self.fronts, q, &formed.consumed, self.opts.seam_angle).is_some()
            });
            if edge_fold {
                self.edge_folds.set(self.edge_folds.get() + 1);
                return Err((FailReason::Fold, None));
            }
            return Ok(formed);
        };
        let snap = || {
            let other = self.fronts.get(g)?.quad;
            let e = *q.iter().find(|n| !other.contains(n))?;
            let x = *other.iter().find(|n| !q.contains(n))?;
            let &[b, _] = formed.proto.new_edges.iter().find(|edge| edge[1] == e)?;
            Some((b, x))
        };
        let first_try = forced.is_none() && self.opts.snap_folds;
        Err((FailReason::Fold, if first_try { snap() } else { None }))
    }

    /// Runs [`Advancer::step`] until it returns `None`.
    pub fn run(&mut self, mesh: &mut Mesh, ops: &mut TetOps) {
        while self.step(mesh, ops).is_some() {}
    }

    /// Tries the pending seams, most recent first, until one is made (its step) or none is left.
    fn seam_pending(&mut self, mesh: &mut Mesh, ops: &mut TetOps) -> Option<Step> {
        while let Some((f, g, i)) = self.pending_seams.pop() {
            let live = |x: FrontId| self.fronts.get(x).is_some_and(|fr| fr.is_live());
            // A pair is queued from both of its fronts; it is tried once.
            if !live(f) || !live(g) || self.seams_tried.contains(&(f.min(g), f.max(g))) {
                continue;
            }
            // The fronts may have moved since the pair was found.
            match adjacent(mesh, &self.fronts, f, i) {
                Some((h, alpha)) if h == g && alpha < self.opts.seam_angle => {}
                _ => continue,
            }
            self.seams_tried.insert((f.min(g), f.max(g)));
            match self.merge_outside(mesh, ops, |mesh, ops, fronts| crate::seam::seam(mesh, ops, fronts, f, g, i)) {
                Ok(done) => {
                    let node = done.keep;
                    self.report.seams += 1;
                    self.report.seams_case1 += u64::from(done.case1);
                    self.report.seams_planar += u64::from(done.planar);
                    self.finish_seam(mesh, ops, done);
                    return Some(Step::Seam { fronts: [f, g], node });
                }
                Err(why) => {
                    *self.report.seam_refusals.entry(why).or_insert(0) += 1;
                }
            }
        }
        None
    }

    /// Runs `merging` (a seam or a top merge) in a transaction: kept only if it succeeds and moves
    /// no node into a kept-out region (a merge must not bring a hex into a ball any more than a
    /// new hex may); otherwise the mesh and counters are as before.
    fn merge_outside(
        &self,
        mesh: &mut Mesh,
        ops: &mut TetOps,
        merging: impl FnOnce(&mut Mesh, &mut TetOps, &Fronts) -> Result<crate::seam::SeamDone, crate::seam::SeamRefusal>,
    ) -> Result<crate::seam::SeamDone, crate::seam::SeamRefusal> {
        let (fronts, keep_out) = (&self.fronts, &self.keep_out);
        transaction(mesh, ops, |mesh, ops| {
            let done = merging(mesh, ops, fronts)?;
            let inside = done.moved.iter().any(|&n| crate::KeepOut::any_contains(keep_out, mesh.pos(n)));
            if inside {
                Err(crate::seam::SeamRefusal::KeptOut)
            } else {
                Ok(done)
            }
        })
    }

    /// After a committed seam: retire the two fronts, rename the fronts the merges touched,
    /// smooth the nodes around the merged node (3.12) and reclassify (3.13).
    fn finish_seam(&mut self, mesh: &mut Mesh, ops: &mut TetOps, done: crate::seam::SeamDone) {
        // The first consumed front's quad (a top merge may consume none).
        let face: Option<[NodeId; 4]> = done.consumed.first().and_then(|&f| self.fronts.get(f)).map(|f| f.quad);
        for &g in &done.consumed {
            self.fronts.retire(g);
        }
        for &(f, q, c) in &done.renamed {
            self.fronts.rename(f, q, c);
        }
        let mut nodes: Vec<NodeId> = done.moved.clone();
        nodes.extend(face.iter().flatten().filter(|&&n| mesh.node_exists(n)));
        nodes.sort_unstable();
        nodes.dedup();
        let mut moved = done.moved.clone();
        for _ in 0..self.opts.smoothing_passes {
            for &n in &nodes {
                if let Some(m) = self.smooth_node(mesh, ops, n, None) {
                    if m.to != m.from {
                        self.report.smoothing_moves += 1;
                        moved.push(n);
                    }
                }
            }
        }
        self.reclassify(mesh, &nodes, &moved, &[]);
    }

    /// Where the side fronts of the proto-hex on `picked`'s base give one base corner two top
    /// nodes (the topology check of step 6b refused it), merges the two (`seam::merge_tops`), so
    /// the proto-hex can take both sides when the front is tried again. `None` if there is no
    /// such conflict or the merge is refused (the mesh is then as before).
    fn merge_conflicting_tops(&mut self, mesh: &mut Mesh, ops: &mut TetOps, picked: FrontId) -> Option<Step> {
        let (corner, x, y) = self.conflict.take()?;
        match self
            .merge_outside(mesh, ops, |mesh, ops, fronts| crate::seam::merge_tops(mesh, ops, fronts, corner, x, y))
        {
            Ok(done) => {
                let node = done.keep;
                self.report.top_merges += 1;
                self.finish_seam(mesh, ops, done);
                // The front gets its try again with the merged corner.
                if let Some(f) = self.fronts.get_mut(picked) {
                    if f.is_live() && f.failures < self.opts.max_attempts {
                        self.fronts.push(picked);
                    }
                }
                Some(Step::TopMerge { front: picked, node })
            }
            Err(why) => {
                *self.report.top_merge_refusals.entry(why).or_insert(0) += 1;
                None
            }
        }
    }

    /// Queues, for seaming, the pairs of front `f` (whose adjacent fronts are `adj`) that meet
    /// at an angle below the seam angle and were not tried before. Only between fronts inside the
    /// volume: a seam with an input quad pulls a hex face onto the input surface beside it, and on
    /// cube_cyls_fine that left input quads among pyramids with no room for an apex (10 quads
    /// facing tets at the end).
    fn queue_seams(&mut self, f: FrontId, adj: &Adjacents) {
        let interior = |x: FrontId| self.fronts.get(x).is_some_and(|fr| fr.is_live() && fr.level > 0);
        if !self.opts.seams || !interior(f) {
            return;
        }
        for (i, a) in adj.iter().enumerate() {
            let Some((g, alpha)) = *a else { continue };
            if alpha < self.opts.seam_angle && interior(g) && !self.seams_tried.contains(&(f.min(g), f.max(g))) {
                self.pending_seams.push((f, g, i));
            }
        }
    }

    /// Before level `l` starts, the failed fronts of lower levels that have tries left go back on
    /// their lists (after the cleanup, their tets may now admit a hex). Each try counts, so this
    /// ends.
    fn retry_failed(&mut self, l: u32) {
        let again: Vec<FrontId> = (0..self.fronts.len() as FrontId)
            .filter(|&f| {
                self.fronts.get(f).is_some_and(|fr| {
                    matches!(fr.status, FrontStatus::Failed(_)) && fr.level < l && fr.failures < self.opts.max_attempts
                })
            })
            .collect();
        for f in again {
            self.report.retried += 1;
            self.fronts.push(f);
        }
    }

    /// Base selection (3.6, size): the largest-area front among the picked one and the fronts
    /// that are faces of its proto-hex (the adjacent fronts at alpha below `3 pi / 4`).
    fn choose_base(&self, mesh: &Mesh, picked: FrontId) -> FrontId {
        let mut best = picked;
        let mut best_area = self.fronts.get(picked).map_or(0.0, |f| f.area(mesh));
        for i in 0..4 {
            if let Some((g, alpha)) = adjacent(mesh, &self.fronts, picked, i) {
                let area = self.fronts.get(g).map_or(0.0, |f| f.area(mesh));
                if alpha < STATE_ANGLE && area > best_area {
                    best = g;
                    best_area = area;
                }
            }
        }
        best
    }

    /// The proto-hex on `base`: rotated so that the base's diagonal is `1-3` (the hex's own
    /// split), with the top nodes its existing side fronts give. Step 6b is done here: the side
    /// fronts must agree on the top nodes and the nodes must be distinct.
    fn proto_on(&self, mesh: &Mesh, base: FrontId) -> Result<ProtoHex, FailReason> {
        let front = self.fronts.get(base).ok_or(FailReason::Topology)?;
        let d = front.diagonal(mesh).ok_or(FailReason::Topology)?;
        let r = if d == Diagonal::D02 { 1 } else { 0 };
        let mut proto = ProtoHex::new(base, front.level, rotate(front.quad, r));
        // The side fronts (alpha below 3 pi / 4). With `FrontOptions::drop_conflicting_sides`,
        // flattest corner first: where two of them give one corner different top nodes, the one
        // at the smaller angle is kept as a side and the other is left out of the proto-hex.
        // (A fixed array, not a vec: this runs for every proto-hex tried.)
        let mut sides = [(0.0f64, 0usize, 0 as FrontId); 4];
        let mut count = 0;
        for k in 0..4 {
            let i = (k + r) % 4;
            let Some((g, alpha)) = adjacent(mesh, &self.fronts, base, i) else { continue };
            if alpha < STATE_ANGLE {
                sides[count] = (alpha, k, g);
                count += 1;
            }
        }
        let sides = &mut sides[..count];
        let drop = self.opts.drop_conflicting_sides;
        if drop {
            sides.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        for &mut (_, k, g) in sides {
            let side = self.fronts.get(g).ok_or(FailReason::Topology)?;
            let (bk, bk1) = (proto.b(k), proto.b(k + 1));
            let j =
                (0..4).find(|&j| side.quad[j] == bk1 && side.quad[(j + 1) % 4] == bk).ok_or(FailReason::Topology)?;
            let tops = [(k, side.quad[(j + 2) % 4]), ((k + 1) % 4, side.quad[(j + 3) % 4])];
            if let Some(&(slot, n)) = tops.iter().find(|&&(slot, n)| proto.t(slot).is_some_and(|x| x != n)) {
                if drop {
                    proto.dropped_sides += 1;
                    continue;
                }
                self.conflict.set(proto.t(slot).map(|x| (proto.b(slot), x, n)));
                return Err(FailReason::Topology);
            }
            for (slot, n) in tops {
                proto.nodes[4 + slot] = n;
            }
            proto.side_fronts[k] = Some(g);
            proto.base_state |= 1 << k;
        }
        let known: Vec<NodeId> = (0..4).filter_map(|k| proto.t(k)).collect();
        for (i, &n) in known.iter().enumerate() {
            if proto.base_quad().contains(&n) || known[..i].contains(&n) {
                return Err(FailReason::Topology);
            }
        }
        Ok(proto)
    }

    /// One proto-hex, inside the caller's checkpoint, on `base` if given, else on 3.6's base for
    /// the picked front.
    fn attempt(
        &self,
        mesh: &mut Mesh,
        ops: &mut TetOps,
        picked: FrontId,
        base: Option<FrontId>,
        forced: Option<(NodeId, NodeId)>,
    ) -> Result<Formed, FailReason> {
        let base = base.unwrap_or_else(|| self.choose_base(mesh, picked));
        let mut proto = self.proto_on(mesh, base)?;
        if proto.nodes.iter().any(|&n| n != hmorph_topo::mesh::NONE && self.kept_out(mesh, n)) {
            return Err(FailReason::KeptOut);
        }
        let mut work = EdgeWork::default();
        // 3.8.1 / 3.8.2: the missing side edges, those next to known top nodes first (their
        // beta then measures a real quad).
        if (0..4).any(|k| proto.t(k).is_none()) {
            let lambda = std::cell::OnceCell::new();
            while let Some(k) = next_unknown(&proto) {
                let m = match forced {
                    Some((b, x)) if proto.b(k) == b && mesh.node_exists(x) => x,
                    _ => {
                        let inp = EdgeInputs { fronts: &self.fronts, proto: &proto, lambda: &lambda, opts: &self.opts };
                        determine(mesh, ops, &inp, k, &mut work)?
                    }
                };
                if proto.nodes.contains(&m) {
                    return Err(FailReason::Topology);
                }
                proto.nodes[4 + k] = m;
                proto.new_edges.push([proto.b(k), m]);
            }
        }
        if !proto.nodes_distinct() {
            return Err(FailReason::Topology);
        }
        if proto.nodes.iter().any(|&n| self.kept_out(mesh, n)) {
            return Err(FailReason::KeptOut);
        }
        // Existing fronts on the side and top quads (closure from another direction, 3.9).
        for k in 0..4 {
            if proto.side_fronts[k].is_none() {
                let q = proto.side_quad(k).ok_or(FailReason::Topology)?;
                proto.side_fronts[k] = self.matching_front(q);
            }
        }
        proto.top_front = self.matching_front(proto.top_quad().ok_or(FailReason::Topology)?);
        // The hex's own split must be the one its reused faces have (see `proto::side_diagonal`).
        let mut flattened = 0;
        let mut other_numbering = false;
        let agrees = self.split_agrees(mesh, &proto);
        if agrees && self.opts.split_by_parity {
            // Free to take either split: the one the hexes at its nodes agree with.
            let turned = proto.rotated();
            if self.split_agrees(mesh, &turned) && parity_score(mesh, &turned) > parity_score(mesh, &proto) {
                proto = turned;
            }
        }
        if !agrees {
            let turned = proto.rotated();
            if self.split_agrees(mesh, &turned) {
                proto = turned;
            } else if self.opts.flatten_mismatched {
                // The numbering with fewer faces to flatten; those then made planar (`planar`).
                // Where they cannot be (a warped input quad among them, say), the other
                // numbering's faces, in a checkpoint of their own.
                let (a, b) = (self.disagreeing(mesh, &proto), self.disagreeing(mesh, &turned));
                let mut order = [(proto.clone(), a), (turned, b)];
                if order[1].1.len() < order[0].1.len() {
                    order.swap(0, 1);
                }
                let mut done = false;
                let tries = if self.opts.flatten_either_numbering { 2 } else { 1 };
                for (k, (numbered, faces)) in order.into_iter().enumerate().take(tries) {
                    let cp = mesh.checkpoint();
                    let counters = ops.counters;
                    let most = if k == 0 { planar::MAX_FLATTEN_MOVE } else { planar::MAX_FLATTEN_MOVE_OTHER_NUMBERING };
                    if faces
                        .iter()
                        .all(|&q| planar::flatten_and_pin_within(mesh, ops, q, self.opts.min_hex_quality, most))
                    {
                        mesh.commit(cp);
                        flattened = faces.len() as u64;
                        other_numbering = k == 1;
                        proto = numbered;
                        done = true;
                        break;
                    }
                    mesh.rollback(cp);
                    ops.counters = counters;
                }
                if !done {
                    return Err(FailReason::DiagonalMismatch);
                }
            } else {
                return Err(FailReason::DiagonalMismatch);
            }
        }
        let mut consumed: Vec<FrontId> = vec![base];
        let mut new_faces = Vec::new();
        let mut recovery = RecoveryStats::default();
        // Outward triangles of the hex's faces, base first (the flood fill starts there).
        let mut tris: Vec<[NodeId; 3]> = Vec::with_capacity(12);
        push_reversed(&mut tris, mesh, self.fronts.get(base))?;
        for k in 0..4 {
            let q = proto.side_quad(k).ok_or(FailReason::Topology)?;
            if let Some(g) = proto.side_fronts[k] {
                if !consumed.contains(&g) {
                    consumed.push(g);
                }
                push_reversed(&mut tris, mesh, self.fronts.get(g))?;
                continue;
            }
            let other = !diagonal_matters(mesh, q);
            let c = recover_quad(mesh, ops, q, side_diagonal(k), other, inward_of(mesh, &proto, q), &mut recovery)
                .ok_or(FailReason::SideRecovery)?;
            proto.side_faces[k] = Some(c);
            new_faces.push((q, c));
        }
        // 3.9: the top, unless a front from the other side is already there.
        let top = proto.top_quad().ok_or(FailReason::Topology)?;
        if let Some(g) = proto.top_front {
            consumed.push(g);
            push_reversed(&mut tris, mesh, self.fronts.get(g))?;
        } else {
            let other = !diagonal_matters(mesh, top);
            let c = recover_quad(mesh, ops, top, TOP_DIAGONAL, other, inward_of(mesh, &proto, top), &mut recovery)
                .ok_or(FailReason::TopRecovery)?;
            proto.top_face = Some(c);
            new_faces.push((top, c));
        }
        for &(_, c) in &new_faces {
            let (a, b) = mesh.constraint(c).triangles();
            tris.push(a);
            tris.extend(b);
        }
        // Every face recovered must still be there once all are (a later recovery could only
        // have flipped a triangle that was not yet constrained, but check rather than assume).
        let tris: [[NodeId; 3]; 12] = tris.try_into().map_err(|_| FailReason::Topology)?;
        if tris.iter().any(|&t| !mesh.triangle_exists(t)) {
            return Err(FailReason::SideRecovery);
        }
        let v = proto.nodes;
        let size = self.fronts.get(proto.base).map_or(0.0, |f| f.size);
        let shortest = hmorph_topo::mesh::HEX_EDGES
            .iter()
            .map(|&[i, j]| mesh.pos(v[i]).distance(mesh.pos(v[j])))
            .fold(f64::INFINITY, f64::min);
        if shortest < self.opts.min_edge_ratio * size {
            return Err(FailReason::TooSmall);
        }
        if !corners_positive(mesh, v) || quality(mesh, v) < self.opts.min_hex_quality {
            return Err(FailReason::HexQuality);
        }
        let region = flood(mesh, &tris, 0, self.opts.max_region_tets)?;
        let before_nodes = mesh.node_count();
        // The hex's layer (3.6: the level counts layers of hexes from the boundary) is the lowest
        // level among the fronts it consumes, not only its base's: the base is the largest front
        // of the proto-hex, often the side of the last hex of the same layer, and a hex built on
        // that side next to an input quad is still in the layer on the boundary.
        let layer = consumed.iter().filter_map(|&g| self.fronts.get(g)).map(|f| f.level).min().unwrap_or(proto.level);
        let hex = replace(mesh, &region, v, layer)?;
        let removed_nodes = (before_nodes - mesh.node_count()) as u64;
        // Each new face must face tets, or it cannot be a front.
        for &(_, c) in &new_faces {
            let (a, b) = mesh.constraint(c).triangles();
            if std::iter::once(a).chain(b).any(|t| mesh.tet_in_front_of(t).is_none()) {
                return Err(FailReason::NoTetBeyond);
            }
        }
        // Consumed fronts face no tets any more; their front constraints go (an input face keeps
        // its boundary constraint), so the constraints are exactly the current front quads and
        // the input surface.
        for &g in &consumed {
            if let Some(c) = self.fronts.get(g).map(|f| f.constraint) {
                if is_front_constraint(mesh, c) {
                    mesh.remove_constraint(c);
                }
            }
        }
        Ok(Formed { hex, proto, layer, new_faces, consumed, work, recovery, removed_nodes, flattened, other_numbering })
    }

    /// Whether every reused face of the proto-hex (base, side and top fronts) whose diagonal
    /// matters splits its quad as the validator's five-tet split of the hex in this numbering does.
    fn split_agrees(&self, mesh: &Mesh, proto: &ProtoHex) -> bool {
        self.disagreeing(mesh, proto).is_empty()
    }

    /// The reused faces of the proto-hex (base, side and top fronts) whose diagonal matters and is
    /// not the one the hex's five-tet split in this numbering gives them.
    fn disagreeing(&self, mesh: &Mesh, proto: &ProtoHex) -> Vec<[NodeId; 4]> {
        let mut faces: Vec<(FrontId, [NodeId; 4], Diagonal)> = vec![(proto.base, proto.base_quad(), BASE_DIAGONAL)];
        for k in 0..4 {
            if let (Some(g), Some(q)) = (proto.side_fronts[k], proto.side_quad(k)) {
                faces.push((g, q, side_diagonal(k)));
            }
        }
        if let (Some(g), Some(q)) = (proto.top_front, proto.top_quad()) {
            faces.push((g, q, TOP_DIAGONAL));
        }
        faces
            .iter()
            .filter(|&&(g, q, d)| {
                let Some(fd) = self.fronts.get(g).and_then(|f| f.diagonal(mesh).map(|fd| (f.quad, fd))) else {
                    return true;
                };
                diagonal_matters(mesh, q) && diagonal_edge(fd.0, fd.1) != diagonal_edge(q, d)
            })
            .map(|&(_, q, _)| q)
            .collect()
    }

    /// A live front on the nodes of `q`, oriented the other way (its tets are the hex's side).
    fn matching_front(&self, q: [NodeId; 4]) -> Option<FrontId> {
        let g = self.fronts.with_nodes(q)?;
        let f = self.fronts.get(g)?;
        let rev = [q[0], q[3], q[2], q[1]];
        (0..4).any(|r| rotate(f.quad, r) == rev).then_some(g)
    }

    /// After a committed hex: retire the consumed fronts, add the new ones, smooth (3.11) and
    /// reclassify (3.13).
    fn finish(&mut self, mesh: &mut Mesh, ops: &mut TetOps, formed: Formed) {
        let Formed {
            proto, layer, new_faces, consumed, work, recovery, removed_nodes, flattened, other_numbering, ..
        } = formed;
        self.report.hexes += 1;
        self.report.flattened_faces += flattened;
        self.report.flattened_other_numbering += u64::from(other_numbering);
        self.report.dropped_sides += u64::from(proto.dropped_sides);
        self.report.closures += u64::from(work.closures);
        self.report.relocations += u64::from(work.relocations);
        self.report.nodes_added += u64::from(work.nodes_added);
        self.report.nodes_removed += removed_nodes;
        self.report.recovery += recovery;
        self.report.recovered_faces += new_faces.len() as u64;
        self.report.reused_faces += (consumed.len() - 1) as u64;
        for &g in &consumed {
            self.fronts.retire(g);
        }
        let level = layer + 1;
        self.report.max_level = self.report.max_level.max(level);
        let size = self.fronts.get(proto.base).map_or(0.0, |f| f.size);
        let mut new_ids = Vec::with_capacity(new_faces.len());
        for (quad, c) in new_faces {
            let id = self.fronts.insert(Front::new(quad, c, level, size));
            new_ids.push(id);
        }
        // 3.11: the hex's nodes, with the proto-hex's new edges (eq. 7's c_k).
        let mut moved: Vec<NodeId> = Vec::new();
        let sp = proto.for_smoothing();
        for _ in 0..self.opts.smoothing_passes {
            for &n in &proto.nodes {
                if let Some(m) = self.smooth_node(mesh, ops, n, Some(&sp)) {
                    if m.to != m.from {
                        self.report.smoothing_moves += 1;
                        moved.push(n);
                    }
                }
            }
        }
        self.reclassify(mesh, &proto.nodes, &moved, &new_ids);
    }

    /// At the end (`FrontOptions::flatten_left`): every live front inside the volume that is
    /// warped and has a movable node is made planar where its movable nodes can go onto a plane
    /// within the flattening's bounds (`planar::flatten_leaving_free`), so that the pyramid on
    /// it has room above both its splits. In front id order; returns how many.
    fn flatten_left(&mut self, mesh: &mut Mesh, ops: &mut TetOps) -> u64 {
        let left: Vec<[NodeId; 4]> =
            self.fronts.all().iter().filter(|f| f.is_live() && f.level > 0).map(|f| f.quad).collect();
        let mut done = 0;
        for q in left {
            if planar::is_planar(mesh, q) || !q.iter().any(|&n| mesh.node(n).tag.is_movable()) {
                continue;
            }
            // The relocations keep every tet positive by the exact predicate; the front's mesh is
            // also handed on as it is (`--stop-after front`), so no tet may end flatter than
            // Verdict reads as positive, nor flatter than it was where it was already that flat.
            let worst_tet = |mesh: &Mesh| {
                q.iter()
                    .flat_map(|&n| mesh.tets_around(n))
                    .map(|t| hmorph_topo::quality::tet_scaled_jacobian(&mesh.tet_points(t)))
                    .fold(f64::INFINITY, f64::min)
            };
            let floor = worst_tet(mesh).min(LEFT_FLATTEN_TET_FLOOR);
            let cp = mesh.checkpoint();
            let counters = ops.counters;
            if planar::flatten_leaving_free(mesh, ops, q, self.opts.min_hex_quality) && worst_tet(mesh) >= floor {
                mesh.commit(cp);
                done += 1;
            } else {
                mesh.rollback(cp);
                ops.counters = counters;
            }
        }
        done
    }

    /// 3.13: the fronts at the hex's nodes and at moved nodes, and their neighbours, get their
    /// state again; those whose state changed go on top of their new list (a failed one gets
    /// another try, up to `max_attempts`). The new fronts go on top last, to be next.
    fn reclassify(&mut self, mesh: &Mesh, hex_nodes: &[NodeId], moved: &[NodeId], new_ids: &[FrontId]) {
        if self.listed.len() < self.fronts.len() {
            self.listed.resize(self.fronts.len(), 0);
        }
        // Each gathering lists a front once (ascending ids after the sort, as a sort and dedup
        // of every mention would give).
        let (fronts, listed) = (&self.fronts, &mut self.listed);
        let mut gather = |gathering: u64, from: &mut dyn Iterator<Item = NodeId>, out: &mut Vec<FrontId>| {
            for n in from {
                for &f in fronts.at_node(n) {
                    if listed[f as usize] != gathering {
                        listed[f as usize] = gathering;
                        out.push(f);
                    }
                }
            }
        };
        self.gathering += 2;
        let (first, second) = (self.gathering, self.gathering + 1);
        let mut near: Vec<FrontId> = Vec::new();
        gather(first, &mut hex_nodes.iter().chain(moved).copied(), &mut near);
        near.sort_unstable();
        // One ring further: a neighbour's normal changes when any of its nodes moved.
        let mut ring: Vec<FrontId> = Vec::new();
        gather(second, &mut near.iter().filter_map(|&f| fronts.get(f)).flat_map(|fr| fr.quad), &mut ring);
        ring.sort_unstable();
        for &f in &ring {
            if new_ids.contains(&f) {
                continue;
            }
            let adj = self.fronts.adjacents_cached(mesh, f);
            self.queue_seams(f, &adj);
            let s = state_from(&adj);
            let Some(front) = self.fronts.get_mut(f) else { continue };
            if front.state == s {
                continue;
            }
            front.state = s;
            let again = match front.status {
                FrontStatus::Active => true,
                FrontStatus::Failed(_) => front.failures < self.opts.max_attempts,
                FrontStatus::Done => false,
            };
            if again {
                self.report.reclassified += 1;
                self.fronts.push(f);
            }
        }
        for &f in new_ids {
            let adj = self.fronts.adjacents_cached(mesh, f);
            self.queue_seams(f, &adj);
            let s = state_from(&adj);
            if let Some(front) = self.fronts.get_mut(f) {
                front.state = s;
            }
            self.fronts.push(f);
        }
    }
}

/// How many of the hexes at the proto-hex's nodes put each node on the same side of their
/// five-tet split (the central tet's nodes `1 3 4 6`, or the others) as this numbering does,
/// less how many put it on the other (`FrontOptions::split_by_parity`). Two hexes that agree at
/// the four nodes of a face split it on the same diagonal.
fn parity_score(mesh: &Mesh, proto: &ProtoHex) -> i32 {
    let mut score = 0;
    for (i, &n) in proto.nodes.iter().enumerate() {
        let want = matches!(i, 1 | 3 | 4 | 6);
        for e in mesh.star(n) {
            if e.kind() != hmorph_topo::mesh::ElemKind::Hex {
                continue;
            }
            let v = mesh.hex(e.slot()).v;
            if let Some(j) = v.iter().position(|&x| x == n) {
                score += if matches!(j, 1 | 3 | 4 | 6) == want { 1 } else { -1 };
            }
        }
    }
    score
}

/// From the centre of face `q` towards the centre of the proto-hex.
fn inward_of(mesh: &Mesh, proto: &ProtoHex, q: [NodeId; 4]) -> hmorph_topo::DVec3 {
    let centre = proto.nodes.iter().map(|&n| mesh.pos(n)).sum::<hmorph_topo::DVec3>() / 8.0;
    let face = q.iter().map(|&n| mesh.pos(n)).sum::<hmorph_topo::DVec3>() / 4.0;
    (centre - face).normalize_or_zero()
}

/// The unknown top slot with the most known neighbours (lowest index among equals).
fn next_unknown(proto: &ProtoHex) -> Option<usize> {
    (0..4)
        .filter(|&k| proto.t(k).is_none())
        .max_by_key(|&k| (usize::from(proto.t(k + 3).is_some()) + usize::from(proto.t(k + 1).is_some()), 3 - k))
}

/// The triangles of front `f`, reversed: oriented out of the hex that is built on its tet side.
fn push_reversed(out: &mut Vec<[NodeId; 3]>, mesh: &Mesh, f: Option<&Front>) -> Result<(), FailReason> {
    let tris = f.and_then(|f| f.triangles(mesh)).ok_or(FailReason::Topology)?;
    for t in tris {
        out.push([t[0], t[2], t[1]]);
    }
    Ok(())
}

/// Runs the advancing front to the end on a boundary-constrained tet mesh (boundary quads as
/// constraints of kind `Boundary`, as `hmorph_recover::tetmesh` makes it). The mesh stays valid
/// throughout; hexes replace tets where a proto-hex succeeds.
pub fn advance(mesh: &mut Mesh, ops: &mut TetOps, opts: &FrontOptions) -> Result<FrontReport, FrontError> {
    let mut adv = Advancer::new(mesh, ops, *opts)?;
    adv.run(mesh, ops);
    Ok(adv.report(ops))
}
