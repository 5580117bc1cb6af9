//! Seeds for the next layer (not in the paper): at the start of levels 1 to
//! `FrontOptions::last_seeded_level` (2), an interior node a layer's height inward of each node
//! of the level's live fronts, where no node stands near that point already. The tet stage seeds the first layer the same way
//! (`hmorph_recover::refine::seed_first_layer`); without seeds, the fronts of the later layers
//! find half as many nodes ahead of them as the first, and fail for it (docs/front.md, "Seeds
//! for the later layers").

use crate::store::Fronts;
use hmorph_tetops::{locate_by_walk, Inserter, Location, TetOps};
use hmorph_topo::mesh::{NodeId, NodeTag};
use hmorph_topo::{DVec3, Mesh};

/// Normals within this angle of their group's mean form one group (the tet stage's
/// `SMOOTH_NODE_ANGLE`): one group is a smooth node, two or more a feature.
const SMOOTH_ANGLE_DEG: f64 = 30.0;

/// A seed is kept only this many front sizes or more from the nodes of every tet at a node of the
/// tet that holds it (the tet stage's `min_distance_factor`), and only where the point
/// this many sizes beyond it lies in a tet too: where a front stands closer than that on the
/// other side, the hexes there close onto its nodes and want none in between.
pub const MIN_DISTANCE_FACTOR: f64 = 0.6;

/// Seeds the layer on the live fronts of `level`, `factor` front sizes inward (0 seeds none).
///
/// For each node of those fronts that is not an input node, in id order, the unit normals of
/// its live fronts of that level are grouped (each within 30 degrees of its group's mean). A
/// seed goes along each group's mean and, at a feature (two groups or more), along their sum, at
/// `factor` times the fronts' mean size from the node. It is kept if it lies in a tet, at least
/// [`MIN_DISTANCE_FACTOR`] sizes from every node of the tets at that tet's nodes, and the point
/// that many sizes beyond it lies in a tet too. Each is a Delaunay insertion within the
/// constraints, so the tets' region, the fronts and the hexes do not change. Returns how many
/// nodes were added. Deterministic; the mesh stays valid.
pub fn seed_level(mesh: &mut Mesh, ops: &mut TetOps, fronts: &Fronts, level: u32, factor: f64) -> usize {
    if factor <= 0.0 {
        return 0;
    }
    let of_level = |g: &u32| fronts.get(*g).is_some_and(|f| f.is_live() && f.level == level);
    let mut nodes: Vec<NodeId> = fronts
        .all()
        .iter()
        .filter(|f| f.is_live() && f.level == level)
        .flat_map(|f| f.quad)
        .filter(|&n| mesh.node(n).tag != NodeTag::Boundary)
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    let cos_smooth = SMOOTH_ANGLE_DEG.to_radians().cos();
    let mut kernel = Inserter::default();
    let mut added = 0;
    // (running sum, unit mean) of each group of normals at a node.
    let mut groups: Vec<(DVec3, DVec3)> = Vec::new();
    let mut dirs: Vec<DVec3> = Vec::new();
    for n in nodes {
        groups.clear();
        let (mut size, mut count) = (0.0, 0usize);
        for f in fronts.at_node(n).iter().filter(|g| of_level(g)).filter_map(|&g| fronts.get(g)) {
            let u = f.normal(mesh).normalize_or_zero();
            size += f.size;
            count += 1;
            match groups.iter_mut().find(|g| g.1.dot(u) >= cos_smooth) {
                Some(g) => {
                    g.0 += u;
                    g.1 = g.0.normalize_or_zero();
                }
                None => groups.push((u, u)),
            }
        }
        if count == 0 || size <= 0.0 {
            continue;
        }
        let h = size / count as f64;
        dirs.clear();
        dirs.extend(groups.iter().map(|g| g.1).filter(|d| *d != DVec3::ZERO));
        if groups.len() >= 2 {
            // Where the layers from both sides of a feature meet: each moved in by a size.
            dirs.push(groups.iter().map(|g| g.1).sum::<DVec3>());
        }
        for &d in &dirs {
            if try_seed(mesh, &mut kernel, n, d, factor * h, MIN_DISTANCE_FACTOR * h).is_some() {
                ops.counters.insert += 1;
                added += 1;
            }
        }
    }
    added
}

/// One seed from node `from` at `offset` times `d` (a unit normal, or a sum of them): inserted if that point lies in a tet, at
/// least `min_d` from the nodes of every tet at a node of that tet, and the point `min_d` times `d`
/// further lies in a tet too; the new node.
fn try_seed(mesh: &mut Mesh, kernel: &mut Inserter, from: NodeId, d: DVec3, offset: f64, min_d: f64) -> Option<NodeId> {
    let o = mesh.pos(from);
    let p = o + d * offset;
    if !p.is_finite() {
        return None;
    }
    let start = mesh.tets_around(from).next()?;
    if !matches!(locate_by_walk(mesh, o + d * (offset + min_d), start), Ok(Location::Tet(_))) {
        return None;
    }
    let Ok(Location::Tet(holder)) = locate_by_walk(mesh, p, start) else {
        return None;
    };
    let min_d2 = min_d * min_d;
    let too_close = |t| mesh.tet(t).v.iter().any(|&v| mesh.pos(v).distance_squared(p) < min_d2);
    if mesh.tet(holder).v.iter().any(|&v| mesh.tets_around(v).any(too_close)) {
        return None;
    }
    kernel.insert(mesh, p, holder).ok().map(|(new, _)| new)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Advancer, FrontOptions};
    use hmorph_topo::quality::tet_volume;
    use hmorph_topo::surface::{generate, prepare_surface, CheckOptions};
    use hmorph_topo::validate;

    /// On the 6 x 6 x 6 cube, once the first layer is built: the level-1 fronts are the faces of
    /// the inner 4 x 4 x 4 box. Seeds go in, each `factor` sizes inward of a front node along its
    /// normal (or the sum of them at the inner box's edges and corners), none near another node,
    /// and the mesh stays valid with the tets' volume unchanged.
    #[test]
    fn seeds_of_a_level_lie_a_layer_inward_of_its_fronts_and_apart() {
        let p = prepare_surface(generate::cube(6, 1.0), &CheckOptions::default()).unwrap();
        let mut ops = TetOps::default();
        let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops).unwrap();
        let opts = FrontOptions { level_seeds: 0.0, ..FrontOptions::default() };
        let mut adv = Advancer::new(&mesh, &ops, opts).unwrap();
        while adv.fronts().next_level() == Some(0) {
            adv.step(&mut mesh, &mut ops).unwrap();
        }
        assert_eq!(adv.fronts().next_level(), Some(1), "the first layer must leave fronts to seed");
        let tet_volume_of = |m: &Mesh| m.tet_ids().map(|t| tet_volume(&m.tet_points(t))).sum::<f64>();
        let before_volume = tet_volume_of(&mesh);
        let before: Vec<NodeId> = mesh.node_ids().collect();
        let factor = 0.7;
        let added = seed_level(&mut mesh, &mut ops, adv.fronts(), 1, factor);
        assert!(validate(&mesh).is_empty());
        assert!((tet_volume_of(&mesh) - before_volume).abs() < 1e-12);
        let new: Vec<NodeId> = mesh.node_ids().filter(|n| !before.contains(n)).collect();
        assert_eq!(new.len(), added);
        assert!(added >= 8, "too few seeds ({added}) to check anything");
        let h = 1.0 / 6.0;
        assert!(adv.fronts().all().iter().all(|f| (f.size - h).abs() < 1e-12), "every front keeps the surface's size");
        let fronts: Vec<&crate::Front> = adv.fronts().all().iter().filter(|f| f.is_live() && f.level == 1).collect();
        for &s in &new {
            let x = mesh.pos(s);
            // From some front node, along the inward normal of one of its fronts (a unit one,
            // or a sum of two or three at the inner box's edges and corners, about sqrt 2 and
            // sqrt 3 long): a layer's height inward.
            let from_a_front_node = fronts.iter().any(|f| {
                f.quad.iter().any(|&n| {
                    let d = (x - mesh.pos(n)) / (factor * f.size);
                    let len = d.length();
                    let inward = d.dot(f.normal(&mesh)) > 0.5 * len;
                    inward && ((len - 1.0).abs() < 1e-9 || (1.3..1.8).contains(&len))
                })
            });
            assert!(from_a_front_node, "seed {s} at {x} is no layer's height from a front node");
            for m in mesh.node_ids().filter(|&m| m != s) {
                let linked = mesh.tets_around(s).any(|t| mesh.tet(t).v.contains(&m));
                if linked {
                    assert!(
                        mesh.pos(m).distance(x) >= MIN_DISTANCE_FACTOR * h - 1e-12,
                        "seed {s} is too close to {m}: {} h, new {}",
                        mesh.pos(m).distance(x) / h,
                        new.contains(&m)
                    );
                }
            }
        }
    }
}
