//! Interior nodes (paper 3.3): a size field from the boundary, and Delaunay insertion of interior
//! points until the tets match it. The size at a surface node is the mean length of its surface
//! edges; inside it is interpolated linearly over the tet that holds a point. A tet whose
//! circumradius exceeds the local size (as a regular tet of edge `h` has, `sqrt(6)/4 h`, with
//! some slack) gets a node at its circumcentre, unless that lies outside the tets, across a
//! constrained face, or closer than half the size to a node. Insertions respect constrained faces,
//! so the boundary stays. Spacing the nodes at the quad size matters to the front: surplus nodes
//! bunch up ahead of it (the paper's section 5).

use hmorph_tetops::{locate_by_walk, Inserter, Location, TetOps};
use hmorph_topo::mesh::*;
use hmorph_topo::surface::SurfaceMesh;
use hmorph_topo::{DVec3, Mesh};
use rstar::primitives::GeomWithData;
use rstar::RTree;

/// Settings of the refinement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RefineOptions {
    /// A tet is refined when its circumradius exceeds `radius_factor` times the local size.
    pub radius_factor: f64,
    /// A new node must be at least `min_distance_factor` times the local size from every node of
    /// the tet that holds it.
    pub min_distance_factor: f64,
    /// Most interior nodes added, as a multiple of the surface's node count.
    pub max_nodes_factor: usize,
    /// Most sweeps over the tets.
    pub max_sweeps: usize,
    /// How fast the size grows away from the surface: with `g > 0` the size at a point is that of
    /// the nearest surface node plus `g` times the distance to it, so the interior of a large
    /// part fills with larger tets (a size field graded at rate `g`). `0` (the default) is the
    /// paper's field: the boundary sizes interpolated linearly, the local quad size everywhere.
    pub grading: f64,
    /// The first layer of interior nodes seeded before the refinement: each surface node whose
    /// faces lie within 30 degrees of their mean normal gets an interior node at `first_layer`
    /// times its size along the inward normal, and each concave edge node one along each face's
    /// normal and their sum (see [`seed_first_layer`]); `0`, the default of the stage on its own,
    /// seeds none. The pipeline's front asks for [`FIRST_LAYER`]
    /// ([`TetMeshOptions::for_front`](crate::TetMeshOptions::for_front)).
    #[serde(default)]
    pub first_layer: f64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            radius_factor: 0.9,
            min_distance_factor: 0.6,
            max_nodes_factor: 20,
            max_sweeps: 30,
            grading: 0.0,
            first_layer: 0.0,
        }
    }
}

/// The size field the refinement reads: the sizes of the nodes so far (by node id), interpolated
/// over the tet that holds a point, or, when graded, the size of the nearest surface node grown
/// linearly with the distance to it.
struct Field<'a> {
    size: &'a mut Vec<f64>,
    graded: Option<(SurfaceSizes, f64)>,
}

/// The surface nodes' positions, each with its size, for nearest-node queries.
type SurfaceSizes = RTree<GeomWithData<[f64; 3], f64>>;

impl Field<'_> {
    fn at(&self, mesh: &Mesh, t: TetId, p: DVec3) -> f64 {
        match &self.graded {
            Some((tree, rate)) => tree
                .nearest_neighbor(&p.to_array())
                .map_or(0.0, |s| s.data + rate * DVec3::from_array(*s.geom()).distance(p)),
            None => size_at(mesh, self.size, t, p),
        }
    }
}

/// The size at each surface node: the mean length of its surface edges.
pub fn surface_sizes(surface: &SurfaceMesh) -> Vec<f64> {
    let mut sum = vec![0.0; surface.points.len()];
    let mut count = vec![0usize; surface.points.len()];
    for f in &surface.faces {
        let n = f.nodes();
        for i in 0..n.len() {
            let (a, b) = (n[i] as usize, n[(i + 1) % n.len()] as usize);
            let l = surface.points[a].distance(surface.points[b]);
            // Each edge is seen from both of its faces: both ends count it twice, which the mean
            // does not mind.
            for x in [a, b] {
                sum[x] += l;
                count[x] += 1;
            }
        }
    }
    sum.iter().zip(&count).map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 }).collect()
}

/// The circumcentre of the tet on `p` and its circumradius; `None` for a flat tet (a nearly flat
/// one's centre may be far off or not finite: callers check it).
pub(crate) fn circumcentre(p: [DVec3; 4]) -> Option<(DVec3, f64)> {
    let (a, b, c) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let d = 2.0 * a.dot(b.cross(c));
    if d == 0.0 {
        return None;
    }
    let x = (b.cross(c) * a.length_squared() + c.cross(a) * b.length_squared() + a.cross(b) * c.length_squared()) / d;
    Some((p[0] + x, x.length()))
}

/// The size at `p` inside tet `t`, by barycentric interpolation of its nodes' sizes.
fn size_at(mesh: &Mesh, size: &[f64], t: TetId, p: DVec3) -> f64 {
    let v = mesh.tet(t).v;
    let q = mesh.tet_points(t);
    let vol = hmorph_topo::geom::tet_volume(q[0], q[1], q[2], q[3]);
    if vol <= 0.0 {
        return v.iter().map(|&n| size[n as usize]).sum::<f64>() / 4.0;
    }
    let mut h = 0.0;
    for i in 0..4 {
        let mut r = q;
        r[i] = p;
        let w = (hmorph_topo::geom::tet_volume(r[0], r[1], r[2], r[3]) / vol).clamp(0.0, 1.0);
        h += w * size[v[i] as usize];
    }
    h
}

/// Adds interior nodes until the tets match the size field; `size` holds the size of every
/// node so far (by node id) and grows with the new ones. Returns how many nodes were added.
pub fn refine(mesh: &mut Mesh, ops: &mut TetOps, size: &mut Vec<f64>, opts: &RefineOptions) -> usize {
    let graded = (opts.grading > 0.0).then(|| {
        let surface: Vec<GeomWithData<[f64; 3], f64>> = mesh
            .node_ids()
            .filter(|&n| mesh.node(n).tag == NodeTag::Boundary)
            .map(|n| GeomWithData::new(mesh.pos(n).to_array(), size.get(n as usize).copied().unwrap_or(0.0)))
            .collect();
        (RTree::bulk_load(surface), opts.grading)
    });
    let field = Field { size, graded };
    let budget = opts.max_nodes_factor * mesh.node_count().max(1);
    let mut kernel = Inserter::default();
    let mut added = 0;
    let mut candidates: Vec<TetId> = Vec::new();
    // The tets found small enough for the field (or flat), by id, with their nodes: nodes never
    // move here and the field at a point never changes, so such a tet, while it stands with the
    // same nodes, would be found so again. Later sweeps skip them (the same mesh, and on a large
    // model the difference between a sweep over every tet and one over the few that are new).
    let mut settled: Vec<[NodeId; 4]> = Vec::new();
    for _ in 0..opts.max_sweeps {
        let mut this_sweep = 0;
        candidates.clear();
        candidates.extend(mesh.tet_ids());
        for &t in &candidates {
            if added >= budget {
                return added;
            }
            if !mesh.tet_exists(t) || settled.get(t as usize) == Some(&mesh.tet(t).v) {
                continue;
            }
            let q = mesh.tet_points(t);
            let centroid = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            let fits = circumcentre(q).and_then(|(c, r)| {
                let h = field.at(mesh, t, centroid);
                (h > 0.0 && r > opts.radius_factor * h).then_some(c)
            });
            let Some(c) = fits else {
                if settled.len() <= t as usize {
                    settled.resize(t as usize + 1, [NONE; 4]);
                }
                settled[t as usize] = mesh.tet(t).v;
                continue;
            };
            // The circumcentre if it is inside the tets, else the centroid.
            let mut placed = None;
            for p in [c, centroid] {
                let Ok(Location::Tet(holder)) = locate_by_walk(mesh, p, t) else {
                    continue;
                };
                let hp = field.at(mesh, holder, p);
                let near = mesh.tet(holder).v.iter().any(|&n| mesh.pos(n).distance(p) < opts.min_distance_factor * hp);
                if near {
                    continue;
                }
                if let Ok((n, _)) = kernel.insert(mesh, p, holder) {
                    placed = Some((n, hp));
                    break;
                }
            }
            if let Some((n, hp)) = placed {
                if field.size.len() <= n as usize {
                    field.size.resize(n as usize + 1, 0.0);
                }
                field.size[n as usize] = hp;
                ops.counters.insert += 1;
                added += 1;
                this_sweep += 1;
            }
        }
        if this_sweep == 0 {
            break;
        }
    }
    added
}

/// The [`RefineOptions::first_layer`] of a tet mesh for the front: seeds 0.7 local quad sizes
/// inward. Over 36 tet meshes per surface the final hex share rose by 1.5 (blocky), 0.7
/// (cutblock), 1.6 (cube_cyls) and 0.2 (generated plate and 8-cube) points against no seeds;
/// 0.6, 0.8 and 1.0 gained less, 1.2 lost; the concave edges' seeds added 0.9 on blocky and
/// moved the others by noise (docs/tetmesh.md). The stage on its own seeds none:
/// the thin layer of tets under the seeds lowers its mean scaled Jacobian (cube_cyls 0.595 ->
/// 0.553, under TetGen's 0.565) and, on cube_cyls_fine, leaves three flat tets at a quad with a
/// 168 degree corner (1.6 degrees) where the nodes next to flat tets found no room.
pub const FIRST_LAYER: f64 = 0.7;

/// Faces at a surface node whose unit normals all lie within this angle (radians) of the node's
/// mean normal make the node smooth (30 degrees); on a feature node, faces within it of a group's
/// mean normal make one group.
const SMOOTH_NODE_ANGLE: f64 = std::f64::consts::FRAC_PI_6;

/// Seeds the first layer of interior nodes, `factor` times a surface node's size inward of it:
///
/// - first, for each smooth surface node `n` (its faces within 30 degrees of their mean normal),
///   the point `n - factor * size(n) * normal(n)`, the normal outward and area-weighted;
/// - then, for each feature node, its faces grouped by normal (each within 30 degrees of its
///   group's mean), the point along each group's inward normal and, with two groups or more,
///   along the sum of their unit normals: at a concave edge these are the inner corners of the
///   hexes on either face and of the hex between them; at a convex edge they fall on the
///   surface's own nodes or beside the face nodes' seeds, and the checks below drop them.
///
/// A seed is inserted Delaunay-style within the constraints where it lies inside the tets and at
/// least `min_distance_factor` times the size from every surface node, every seed already placed
/// and every node of the tet that holds it. Seeds are tried in that order, node by node, so the
/// result is deterministic; where two seeds coincide (the face nodes on either side of a box's
/// edge seed the same point) the first one stands.
///
/// Why: the front's first layer takes its top nodes from the tet stage's interior nodes nearest
/// each base corner's upright direction (3.8.1). With the refinement's nodes alone those lie
/// anywhere, so the hexes at one surface node pick different tops and leave holes in the first
/// layer (docs/front.md, "Where the first layer is missing"). A node a layer's height inward of
/// each surface node is the top every hex at that node wants. The paper allows any boundary
/// conforming tet mesher here (3.3: "an advancing front scheme"), and an advancing front places
/// just such a layer. Returns how many nodes were added.
pub fn seed_first_layer(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    surface: &SurfaceMesh,
    size: &mut Vec<f64>,
    factor: f64,
    min_distance_factor: f64,
) -> usize {
    if factor <= 0.0 {
        return 0;
    }
    let np = surface.points.len();
    let mut normal = vec![DVec3::ZERO; np];
    let mut faces_at: Vec<Vec<DVec3>> = vec![Vec::new(); np];
    for f in &surface.faces {
        let a = crate::boundary::face_area_normal(f, |i| surface.points[i as usize]);
        let unit = a.normalize_or_zero();
        for &i in f.nodes() {
            normal[i as usize] += a;
            faces_at[i as usize].push(unit);
        }
    }
    let surface_tree: RTree<[f64; 3]> = RTree::bulk_load(surface.points.iter().map(|p| p.to_array()).collect());
    let mut seeds: RTree<[f64; 3]> = RTree::new();
    let cos_smooth = SMOOTH_NODE_ANGLE.cos();
    let mut kernel = Inserter::default();
    let mut added = 0;
    let mut dirs: Vec<DVec3> = Vec::new();
    // (running sum, unit mean) of each group of a feature node's face normals.
    let mut groups: Vec<(DVec3, DVec3)> = Vec::new();
    for feature_pass in [false, true] {
        for n in 0..np {
            let mean = normal[n].normalize_or_zero();
            let h = size.get(n).copied().unwrap_or(0.0);
            if mean == DVec3::ZERO || h <= 0.0 {
                continue;
            }
            let smooth = faces_at[n].iter().all(|u| u.dot(mean) >= cos_smooth);
            dirs.clear();
            if !feature_pass && smooth {
                dirs.push(mean);
            } else if feature_pass && !smooth {
                groups.clear();
                for &u in &faces_at[n] {
                    match groups.iter_mut().find(|g| g.1.dot(u) >= cos_smooth) {
                        Some(g) => {
                            g.0 += u;
                            g.1 = g.0.normalize_or_zero();
                        }
                        None => groups.push((u, u)),
                    }
                }
                dirs.extend(groups.iter().map(|g| g.1));
                if groups.len() >= 2 {
                    dirs.push(groups.iter().map(|g| g.1).sum::<DVec3>());
                }
            }
            for &d in &dirs {
                let p = surface.points[n] - d * (factor * h);
                if let Some(new) =
                    try_seed(mesh, &mut kernel, n as NodeId, p, min_distance_factor * h, &surface_tree, &seeds)
                {
                    if size.len() <= new as usize {
                        size.resize(new as usize + 1, 0.0);
                    }
                    size[new as usize] = h;
                    seeds.insert(p.to_array());
                    ops.counters.insert += 1;
                    added += 1;
                }
            }
        }
    }
    added
}

/// One seed of [`seed_first_layer`] from surface node `from`: inserted at `p` if that lies inside
/// the tets and at least `min_d` from every surface node, every seed so far and the nodes of the
/// tet that holds it; the new node.
fn try_seed(
    mesh: &mut Mesh,
    kernel: &mut Inserter,
    from: NodeId,
    p: DVec3,
    min_d: f64,
    surface: &RTree<[f64; 3]>,
    seeds: &RTree<[f64; 3]>,
) -> Option<NodeId> {
    let min_d2 = min_d * min_d;
    let near = |tree: &RTree<[f64; 3]>| {
        tree.nearest_neighbor(&p.to_array()).is_some_and(|q| DVec3::from_array(*q).distance_squared(p) < min_d2)
    };
    if !p.is_finite() || near(surface) || near(seeds) {
        return None;
    }
    let start = mesh.tets_around(from).next()?;
    let Ok(Location::Tet(holder)) = locate_by_walk(mesh, p, start) else {
        return None;
    };
    if mesh.tet(holder).v.iter().any(|&v| mesh.pos(v).distance_squared(p) < min_d2) {
        return None;
    }
    kernel.insert(mesh, p, holder).ok().map(|(new, _)| new)
}
