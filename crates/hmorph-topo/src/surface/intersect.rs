//! Self-intersection of a surface: its faces as triangles (quads split on diagonal 0-2), candidate
//! pairs from a `Bvh` of their boxes, each pair decided exactly.
//!
//! Faces that share nodes legally touch there; such a pair counts as intersecting only when the
//! triangles meet beyond the shared part (see [`super::exact`]).

use super::bvh::{Aabb, Bvh};
use super::exact::{edge_neighbours_overlap, node_neighbours_overlap, triangles_intersect};
use super::Face;
use glam::DVec3;
use rayon::prelude::*;

/// The surface's triangles: quads split on diagonal 0-2, each with the id of its face.
pub fn triangles(faces: &[Face]) -> Vec<([u32; 3], usize)> {
    let mut out = Vec::with_capacity(faces.len() * 2);
    for (f, face) in faces.iter().enumerate() {
        match *face {
            Face::Tri(t) => out.push((t, f)),
            Face::Quad([a, b, c, d]) => {
                out.push(([a, b, c], f));
                out.push(([a, c, d], f));
            }
        }
    }
    out
}

fn pos(points: &[DVec3], t: [u32; 3]) -> Option<[DVec3; 3]> {
    Some([*points.get(t[0] as usize)?, *points.get(t[1] as usize)?, *points.get(t[2] as usize)?])
}

/// Do the (non-degenerate) triangles `s` and `t` meet anywhere their shared nodes do not explain?
fn pair_intersects(points: &[DVec3], s: [u32; 3], t: [u32; 3]) -> bool {
    let (Some(ps), Some(pt)) = (pos(points, s), pos(points, t)) else {
        return false;
    };
    let shared: Vec<(usize, usize)> =
        (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).filter(|&(i, j)| s[i] == t[j]).collect();
    match shared.as_slice() {
        [] => triangles_intersect(ps, pt),
        &[(i, j)] => node_neighbours_overlap(ps[i], ps[(i + 1) % 3], ps[(i + 2) % 3], pt[(j + 1) % 3], pt[(j + 2) % 3]),
        &[(i0, _), (i1, _)] => {
            let wi = 3 - i0 - i1;
            let wj = (0..3).find(|&j| !s.contains(&t[j])).unwrap_or(0);
            edge_neighbours_overlap(ps[i0], ps[i1], ps[wi], pt[wj])
        }
        // The same three nodes: the triangles coincide.
        _ => true,
    }
}

/// The first pair of faces (lowest triangle index, then lowest partner) whose triangles intersect
/// illegally, as `(first, second)` face ids with `first <= second`; `first == second` means a quad
/// whose two triangles overlap. Faces must be non-degenerate and refer to valid nodes.
pub fn find_self_intersection(points: &[DVec3], faces: &[Face]) -> Option<(usize, usize)> {
    let tris = triangles(faces);
    let boxes: Vec<Aabb> = tris.iter().map(|(t, _)| pos(points, *t).map_or(Aabb::EMPTY, |p| Aabb::of(&p))).collect();
    let bvh = Bvh::build(&boxes);
    // The triangles are shared out among threads; `find_map_first` still answers with the pair
    // of the lowest triangle index, so the result does not depend on the thread count.
    (0..tris.len())
        .into_par_iter()
        .map_init(Vec::new, |cand, i| {
            let (ti, fi) = tris[i];
            cand.clear();
            bvh.query(&boxes[i], cand);
            cand.retain(|&j| j as usize > i);
            cand.sort_unstable();
            cand.iter().find_map(|&j| {
                let (tj, fj) = tris[j as usize];
                pair_intersects(points, ti, tj).then(|| (fi.min(fj), fi.max(fj)))
            })
        })
        .find_map_first(|x| x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_surface(pts: &[(f64, f64)]) -> (Vec<DVec3>, Vec<Face>) {
        (pts.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect(), vec![Face::Quad([0, 1, 2, 3])])
    }

    #[test]
    fn reflex_quad_folds_only_when_the_diagonal_is_outside() {
        // Arrow head with its reflex node at 2: diagonal 0-2 is inside, the triangles are apart.
        let (p, f) = quad_surface(&[(0.0, 0.0), (1.0, 0.2), (0.3, 0.3), (0.2, 1.0)]);
        assert_eq!(find_self_intersection(&p, &f), None);
        // The same quad started one node later: reflex node at 1, diagonal 0-2 outside.
        let (p, f) = quad_surface(&[(1.0, 0.2), (0.3, 0.3), (0.2, 1.0), (0.0, 0.0)]);
        assert_eq!(find_self_intersection(&p, &f), Some((0, 0)));
    }

    #[test]
    fn faces_sharing_only_a_node_may_still_cross() {
        // Two triangles sharing node 0; the second pierces the first.
        let p = vec![
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.3, 0.3, -1.0),
            DVec3::new(0.3, 0.3, 1.0),
            DVec3::new(-1.0, -1.0, 0.5),
        ];
        let crossing = vec![Face::Tri([0, 1, 2]), Face::Tri([0, 3, 4])];
        assert_eq!(find_self_intersection(&p, &crossing), Some((0, 1)));
        let apart = vec![Face::Tri([0, 1, 2]), Face::Tri([0, 5, 3])];
        assert_eq!(find_self_intersection(&p, &apart), None);
    }
}
