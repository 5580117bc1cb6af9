//! The paper's constants and their level schedules (eq. 2 and eq. 4), and the options of a run.

use std::f64::consts::PI;

/// Options of the advancing front. The defaults are the paper's values where it gives one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontOptions {
    /// `epsilon` of 3.8.1: the largest angle between `V_k` and an edge selected as is (`pi/6`).
    pub epsilon: f64,
    /// `epsilon_b` of eq. 2 (`pi/6`).
    pub epsilon_b: f64,
    /// `epsilon_i` of eq. 2 (`pi/3`).
    pub epsilon_i: f64,
    /// `beta_b` of eq. 4 (0.25).
    pub beta_b: f64,
    /// `beta_i` of eq. 4 (-0.5).
    pub beta_i: f64,
    /// An edge longer than this many `h` is shortened (1.5, 3.8.1).
    pub max_length_ratio: f64,
    /// Smallest Verdict scaled Jacobian a new hex may have (not in the paper, which asks for
    /// "valid hexahedra"; 0 would accept any positive hex).
    pub min_hex_quality: f64,
    /// Smallest edge a hex may have, as a fraction of the size of the surface quad its layers grew
    /// from (`Front::size`). Not in the paper; without it a front converging into a narrowing
    /// region (or into a cluster of small tets) keeps making smaller hexes and never ends.
    pub min_edge_ratio: f64,
    /// Most proto-hexes tried on one front before it stays failed.
    pub max_attempts: u32,
    /// Most tets the flood fill of 3.10 may collect before the region counts as open.
    pub max_region_tets: usize,
    /// Smoothing passes over the proto-hex's nodes after a hex is formed (3.11).
    pub smoothing_passes: usize,
    /// Whether to run the local cleanup of step 6c: flips near a front that failed before.
    pub cleanup: bool,
    /// Whether to run the start-of-level cleanup of step 6c: flips of all remaining tets and a
    /// sweep of smoothing of the tet-only nodes.
    pub level_cleanup: bool,
    /// Whether failed fronts of lower levels are tried again (up to `max_attempts`) when a new
    /// level starts, after its cleanup (on by default: the cleanup and the hexes since may have
    /// made room; cutblock 74.8% -> 77.8% by volume, cube_cyls 61.6% -> 64.3%).
    pub retry_failed: bool,
    /// Most hexes to form (`usize::MAX`: no limit); for stepping through a run in tests.
    pub max_hexes: usize,
    /// Whether two live fronts that meet at an angle below `seam_angle` are seamed (3.12).
    pub seams: bool,
    /// The angle `epsilon` of 3.12 below which two adjacent fronts are seamed (`pi/6`, the
    /// paper's `epsilon` of 3.8.1; 3.12 does not give its own value).
    pub seam_angle: f64,
    /// Whether a proto-hex whose reused faces disagree on its split may make the faces on the
    /// other diagonal planar and pin their nodes ([`crate::planar`]) instead of failing with
    /// `DiagonalMismatch`. Not in the paper, whose volume is not measured on a fixed split.
    pub flatten_mismatched: bool,
    /// Whether, where two side fronts give the corner between them different top nodes, the one
    /// meeting the base at the smaller angle stays a side and the other is left out (its side
    /// of the hex is then determined and recovered as if it were open) instead of failing the
    /// proto-hex with `Topology`. Not in the paper, whose step 6b only says such a front is not
    /// processed. Off by default: it gains on cube_cyls (56.3 -> 57.9 % final, mean of 12 tet
    /// meshes) but costs the generated plate with holes 12 points (65.9 -> 53.4 %), see
    /// docs/front.md. With `refuse_folds` on as well, most such hexes are refused: the side
    /// left out meets the new face beside it over three nodes at a small angle, a fold.
    pub drop_conflicting_sides: bool,
    /// Whether, where two side fronts give the corner between them different top nodes (the
    /// proto-hex fails step 6b with `Topology`), the two nodes are merged like the nodes of a
    /// seam (`seam::merge_tops`, both nodes movable) and the front is tried again. Not in the
    /// paper, whose step 6b only says such a front is not processed. On by default: over 36 tet
    /// meshes each it gains 0.3 to 0.5 points on blocky, cutblock, cube_cyls and the plate and
    /// 1.7 on the 8 x 8 x 8 cube (docs/front.md).
    pub merge_conflicting_tops: bool,
    /// Whether a hex is refused (`FailReason::Fold`) when one of its new faces would lie folded
    /// onto a live front over three shared nodes, their normals within `seam_angle` of opposite
    /// (`crate::fold`). Not in the paper: such a wedge takes no pyramid, so the pyramid stage
    /// gives one of the two hexes back. On by default: with `min_projection_ratio` (without it
    /// the fronts it leaves failing can converge into ever smaller hexes: a generated sphere ran
    /// 48 levels instead of 14) the final share over 36 tet meshes each gains 1.9 points on
    /// blocky, 0.7 on cutblock, 1.1 on cube_cyls and 1.6 on the plate, the 8 x 8 x 8 cube the
    /// same (docs/front.md, "Folded faces"). Also refused: a new face of four fixed nodes within
    /// `seam_angle` of a live input quad across a shared edge (`fold::edge_folded_onto`), a wedge
    /// nothing can ever open (over 36 tet meshes the generated plate +3.8 points; blocky and the
    /// 8-cube never meet one, cutblock and cube_cyls only on a few meshes).
    pub refuse_folds: bool,
    /// The least `h` of 3.8.1, as a fraction of the size of the surface quad the front's layers
    /// grew from (`Front::size`). Not in the paper, whose `h` is the mean of the proto-hex's
    /// known side edges: in a region where hexes came out small those keep the next ones small,
    /// layer after layer (with `refuse_folds`, a generated star ran 69 levels of hexes a quarter
    /// of the surface size). 0.5 by default: alone it changes the fixtures' final shares by noise
    /// (36 tet meshes each), and with `refuse_folds` it keeps the sphere at 15 levels and the star
    /// at 13 (docs/front.md).
    pub min_projection_ratio: f64,
    /// Whether, where a hex is refused for a fold (`refuse_folds`) and the new face's unshared
    /// node is a top node that edge determination chose, the proto-hex is tried once more (in
    /// the same step) with the folded-onto front's unshared node as that corner's top node: the
    /// new face is then that front, the closure 3.8.2 looks for, found after the fact. Not in
    /// the paper. On by default: over 36 tet meshes each the final share gains 0.8 points on
    /// blocky, cube_cyls and the 8 x 8 x 8 cube and 1.4 on the plate, cutblock the same
    /// (-0.2 (0.3)); the generated 7 x 7 x 7 cube becomes all-hex (docs/front.md, "Folds snapped
    /// onto the front").
    pub snap_folds: bool,
    /// Whether a proto-hex whose reused faces allow both of its five-tet splits (none of them
    /// has a diagonal that matters) takes the one that puts its nodes on the side of the split
    /// (the central tet's nodes or the others) that the hexes already at those nodes put them
    /// on, rather than the one its base's diagonal gives. Two hexes that agree at the nodes of a
    /// face split it alike, so a later hex between them finds its reused faces' diagonals
    /// consistent instead of failing with `DiagonalMismatch`. Not in the paper, whose volume is
    /// not measured on a fixed split. On by default: over 36 tet meshes each the final share
    /// gains 1.2 points on cutblock, 1.6 on cube_cyls and 1.3 on the plate, blocky -0.2 (4 of 36
    /// meshes change), the 8-cube the same (docs/front.md, "The split by parity").
    pub split_by_parity: bool,
    /// Whether, where the faces `flatten_mismatched` would make planar for the numbering with
    /// fewer of them cannot be (a warped input quad among them, whose diagonal is the surface's),
    /// the other numbering's faces are tried, in a checkpoint of their own, before the
    /// proto-hex fails with `DiagonalMismatch`. On by default: on a sphere most such failures
    /// had a warped input quad as the face to flatten, and the final share over 8 tet meshes
    /// rises from 65.4 to 76.6 % (the star 63.6 to 76.5 %, the torus +4.4 over 24), blocky,
    /// cutblock and cube_cyls +0.4 to +0.5 over 72 (docs/front.md, "Either numbering").
    pub flatten_either_numbering: bool,
    /// Whether a front whose proto-hex fails on 3.6's base (the largest front of the proto-hex,
    /// when that is not the picked front) gets a second proto-hex on itself as the base, from
    /// the mesh as it was. Not in the paper, which builds on the largest front only. On by
    /// default: over 36 tet meshes the final share rises on blocky by 1.6 points (the default
    /// CLI all-hex, 750 hexes), cutblock 5.0, cube_cyls 4.7, the plate 17.5, the 8-cube 1.7
    /// (docs/front.md, "The picked front as the base").
    pub own_base_on_failure: bool,
    /// At the start of each level from 1 to [`FrontOptions::last_seeded_level`], an interior node
    /// is seeded this many front sizes inward of each node of the level's live fronts
    /// (`crate::layer_seeds`); 0 seeds none. Not in the paper; the tet stage seeds the first
    /// layer at the same 0.7. Over 36 tet meshes each the final share gains 0.46 points on
    /// cutblock (standard error 0.13), 0.25 on cube_cyls (0.18), 0.13 on blocky, 0.15 on the
    /// 8-cube, and loses 0.19 (0.14) on the plate (docs/front.md, "Seeds for the later layers").
    pub level_seeds: f64,
    /// The last level whose start seeds nodes (`level_seeds`). 2 by default: on cutblock the
    /// fronts of levels 1 and 2 find 0.39 and 0.54 nodes ahead of them per front, level 3 1.4;
    /// seeding every level made cube_cyls_fine's run take 90 s instead of 33 (the pyramids then
    /// had 6,500 quads facing tets to close instead of 4,600), for the same share elsewhere.
    pub last_seeded_level: u32,
    /// Whether, when no front is left to try, the live fronts inside the volume that are warped
    /// are made planar where their free nodes can go onto a plane within the flattening's bounds
    /// (`planar::flatten_leaving_free`; the nodes stay free): the pyramids on them then have
    /// room above both splits. Not in the paper, which had no pyramid stage of this kind. On by
    /// default: over 36 tet meshes the final share gains 0.57 points on cutblock (standard error
    /// 0.11), 0.58 on cube_cyls (0.17), 0.11 on cutblock_qs (0.05), with blocky, the plate and
    /// the 8-cube unchanged (docs/front.md, "The fronts left made planar").
    pub flatten_left: bool,
}

impl Default for FrontOptions {
    fn default() -> Self {
        FrontOptions {
            epsilon: PI / 6.0,
            epsilon_b: PI / 6.0,
            epsilon_i: PI / 3.0,
            beta_b: 0.25,
            beta_i: -0.5,
            max_length_ratio: 1.5,
            min_hex_quality: 0.2,
            min_edge_ratio: 0.1,
            max_attempts: 3,
            max_region_tets: 4096,
            smoothing_passes: 1,
            cleanup: false,
            level_cleanup: true,
            retry_failed: true,
            max_hexes: usize::MAX,
            seams: true,
            seam_angle: PI / 6.0,
            flatten_mismatched: true,
            drop_conflicting_sides: false,
            merge_conflicting_tops: true,
            refuse_folds: true,
            snap_folds: true,
            split_by_parity: true,
            flatten_either_numbering: true,
            own_base_on_failure: true,
            min_projection_ratio: 0.5,
            level_seeds: 0.7,
            last_seeded_level: 2,
            flatten_left: true,
        }
    }
}

impl FrontOptions {
    /// Eq. 2: the relaxed `epsilon` for closure edges (categories 1 and 2) at base level `l`.
    pub fn closure_epsilon(&self, l: u32) -> f64 {
        if l <= 4 {
            self.epsilon_b + (self.epsilon_i - self.epsilon_b) * l as f64 / 4.0
        } else {
            // Printed as epsilon_b; read as epsilon_i, like eq. 4, since the text says the
            // relaxation is for edges away from the boundary (see docs/front.md).
            self.epsilon_i
        }
    }

    /// Eq. 4: the least `beta` a closure edge may have at base level `l`.
    pub fn beta_threshold(&self, l: u32) -> f64 {
        if l <= 4 {
            self.beta_b + (self.beta_i - self.beta_b) * l as f64 / 4.0
        } else {
            self.beta_i
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_of_eq_2_and_eq_4() {
        let o = FrontOptions::default();
        assert!((o.closure_epsilon(0) - PI / 6.0).abs() < 1e-15);
        assert!((o.closure_epsilon(2) - PI / 4.0).abs() < 1e-15);
        assert!((o.closure_epsilon(4) - PI / 3.0).abs() < 1e-15);
        assert!((o.closure_epsilon(5) - PI / 3.0).abs() < 1e-15);
        assert!((o.beta_threshold(0) - 0.25).abs() < 1e-15);
        assert!((o.beta_threshold(2) + 0.125).abs() < 1e-15);
        assert!((o.beta_threshold(4) + 0.5).abs() < 1e-15);
        assert!((o.beta_threshold(9) + 0.5).abs() < 1e-15);
    }
}
