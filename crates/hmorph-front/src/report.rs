//! What a run of the advancing front did: hexes formed, fronts failed by reason, what edge
//! determination and recovery did, and every transformation applied.

use crate::error::FailReason;
use hmorph_recover::recovery::RecoveryStats;
use hmorph_tetops::Counters;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Counters of a run (or of the steps taken so far).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrontReport {
    /// Hexes formed.
    pub hexes: u64,
    /// Proto-hexes attempted (formed or failed).
    pub attempts: u64,
    /// Proto-hexes given up, by reason (a front may fail more than once).
    pub failures: BTreeMap<FailReason, u64>,
    /// Seams made (3.12), each merging two fronts into a face between two hexes.
    pub seams: u64,
    /// Of those, the ones that started as case 1 (one common edge).
    pub seams_case1: u64,
    /// Of those, the ones whose two quads split on different diagonals: the merged face was made
    /// planar (its kept node moved onto the plane of the other three) and its nodes pinned.
    pub seams_planar: u64,
    /// Seams backed off, by reason.
    pub seam_refusals: BTreeMap<crate::seam::SeamRefusal, u64>,
    /// Side edges taken by closure resolution (categories 1 and 2 of 3.8.2).
    pub closures: u64,
    /// Existing fronts reused as side or top faces of a hex.
    pub reused_faces: u64,
    /// Faces recovered from the tets (3.8.3, 3.9).
    pub recovered_faces: u64,
    /// Reused faces of kept hexes made planar (or found planar already) and pinned because the
    /// hex splits them on the other diagonal than the element beyond
    /// (`FrontOptions::flatten_mismatched`).
    pub flattened_faces: u64,
    /// Of the kept hexes with faces made planar, those on the numbering with more faces to
    /// flatten, because the faces of the one with fewer could not be (a warped input quad among
    /// them, say).
    #[serde(default)]
    pub flattened_other_numbering: u64,
    /// Hexes formed on the picked front as their base after the proto-hex on the largest front
    /// of the proto-hex (3.6's base) failed (`FrontOptions::own_base_on_failure`).
    #[serde(default)]
    pub own_base_hexes: u64,
    /// Base corners to which two side fronts gave different top nodes, merged into one
    /// (`FrontOptions::merge_conflicting_tops`, `seam::merge_tops`).
    #[serde(default)]
    pub top_merges: u64,
    /// Top merges backed off, by reason (the proto-hex then stays failed with `Topology`).
    #[serde(default)]
    pub top_merge_refusals: BTreeMap<crate::seam::SeamRefusal, u64>,
    /// Hexes formed on a second try with a fold's front node as a top node
    /// (`FrontOptions::snap_folds`).
    #[serde(default)]
    pub fold_snaps: u64,
    /// Of the `Fold` failures, those of a new face of four fixed nodes folded onto an input
    /// quad along an edge (`crate::fold::edge_folded_onto`).
    #[serde(default)]
    pub edge_folds: u64,
    /// Side fronts of kept hexes left out of their proto-hex because a neighbouring side front
    /// gave their shared corner another top node (`FrontOptions::drop_conflicting_sides`).
    pub dropped_sides: u64,
    /// Warped live fronts made planar when the front ended (`FrontOptions::flatten_left`).
    #[serde(default)]
    pub left_flattened: u64,
    /// Nodes relocated by edge determination to shorten an edge (3.8.1).
    pub relocations: u64,
    /// Nodes added by edge determination (edge split, face split).
    pub nodes_added: u64,
    /// Interior nodes removed with the tets inside a hex.
    pub nodes_removed: u64,
    /// What the recoveries of kept hexes did (flips, perturbations).
    pub recovery: RecoveryStats,
    /// Smoothing moves made (whole or backed off) after hex formation (3.11).
    pub smoothing_moves: u64,
    /// Fronts reclassified after a hex (3.13) whose state changed.
    pub reclassified: u64,
    /// Flips kept by cleanup (6c), near fronts that failed before and at the start of levels.
    pub cleanup_flips: u64,
    /// Tet-only nodes moved by the start-of-level smoothing (6c).
    pub cleanup_moves: u64,
    /// Failed fronts put back on their lists at the start of a level.
    pub retried: u64,
    /// Levels started (each with a cleanup of all remaining tets).
    pub levels_started: u64,
    /// Every transformation applied and kept during the run (tetops' counters, run only).
    pub transformations: Counters,
    /// Live fronts at the end (still facing tets: failed, or never reached).
    pub fronts_left: u64,
    /// Highest front level reached.
    pub max_level: u32,
}

/// Two counts by key, summed.
fn maps<K: Ord + Copy>(a: &BTreeMap<K, u64>, b: &BTreeMap<K, u64>) -> BTreeMap<K, u64> {
    let mut m = a.clone();
    for (k, v) in b {
        *m.entry(*k).or_insert(0) += v;
    }
    m
}

impl FrontReport {
    /// Counts one failure for `reason`.
    pub fn fail(&mut self, reason: FailReason) {
        *self.failures.entry(reason).or_insert(0) += 1;
    }

    /// Total failures over all reasons.
    pub fn total_failures(&self) -> u64 {
        self.failures.values().sum()
    }

    /// The counters of this run followed by `later`, a run resumed on its mesh
    /// ([`crate::Advancer::resume`]): every count summed, the fronts left and the highest level
    /// as the later run ends.
    pub fn then(&self, later: &FrontReport) -> FrontReport {
        let mut recovery = self.recovery;
        recovery += later.recovery;
        FrontReport {
            hexes: self.hexes + later.hexes,
            attempts: self.attempts + later.attempts,
            failures: maps(&self.failures, &later.failures),
            seams: self.seams + later.seams,
            seams_case1: self.seams_case1 + later.seams_case1,
            seams_planar: self.seams_planar + later.seams_planar,
            seam_refusals: maps(&self.seam_refusals, &later.seam_refusals),
            closures: self.closures + later.closures,
            reused_faces: self.reused_faces + later.reused_faces,
            recovered_faces: self.recovered_faces + later.recovered_faces,
            flattened_faces: self.flattened_faces + later.flattened_faces,
            flattened_other_numbering: self.flattened_other_numbering + later.flattened_other_numbering,
            own_base_hexes: self.own_base_hexes + later.own_base_hexes,
            top_merges: self.top_merges + later.top_merges,
            top_merge_refusals: maps(&self.top_merge_refusals, &later.top_merge_refusals),
            fold_snaps: self.fold_snaps + later.fold_snaps,
            edge_folds: self.edge_folds + later.edge_folds,
            dropped_sides: self.dropped_sides + later.dropped_sides,
            left_flattened: self.left_flattened + later.left_flattened,
            relocations: self.relocations + later.relocations,
            nodes_added: self.nodes_added + later.nodes_added,
            nodes_removed: self.nodes_removed + later.nodes_removed,
            recovery,
            smoothing_moves: self.smoothing_moves + later.smoothing_moves,
            reclassified: self.reclassified + later.reclassified,
            cleanup_flips: self.cleanup_flips + later.cleanup_flips,
            cleanup_moves: self.cleanup_moves + later.cleanup_moves,
            retried: self.retried + later.retried,
            levels_started: self.levels_started + later.levels_started,
            transformations: self.transformations.plus(&later.transformations),
            fronts_left: later.fronts_left,
            max_level: self.max_level.max(later.max_level),
        }
    }
}
