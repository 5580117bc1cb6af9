//! Outward orientation of a closed, consistently oriented, non-self-intersecting surface.
//!
//! Rule: a component at nesting depth `k` (the number of other components that enclose it) is
//! outward when its signed volume has the sign of `(-1)^k`: the outer skin encloses positive
//! volume, a cavity inside it negative, an island inside the cavity positive again. A component
//! with the wrong sign is reversed whole and reported; a single flipped face is an error found
//! earlier (see [`super::topology`]).
//!
//! Nesting is decided for one node of each component by casting a segment from it to a point far
//! outside every box of the surface, in one of a fixed sequence of directions, counting the exact
//! transversal crossings with each other component's triangles (parity = inside). A ray that
//! touches an edge or node, or runs in a triangle's plane through it, is discarded for the next
//! direction. The node cannot lie on another component: the surface has been checked free of
//! intersections.

use super::error::SurfaceError;
use super::exact::{ray_crossing, Crossing};
use super::intersect::triangles;
use super::Face;
use glam::DVec3;

/// Signed volume enclosed by each component, by the divergence theorem over its triangles (quads
/// split on diagonal 0-2), relative to `r`: the sum of `det(a - r, b - r, c - r)` divided by 6 once
/// at the end, so that a surface on a dyadic grid gets its volume exactly.
pub fn component_volumes(
    points: &[DVec3],
    faces: &[Face],
    component_of_face: &[usize],
    components: usize,
    r: DVec3,
) -> Vec<f64> {
    let mut sum = vec![0.0f64; components];
    for (t, f) in triangles(faces) {
        let p = |i: usize| points.get(t[i] as usize).copied().unwrap_or(r) - r;
        if let Some(s) = component_of_face.get(f).and_then(|&c| sum.get_mut(c)) {
            *s += p(0).dot(p(1).cross(p(2)));
        }
    }
    sum.into_iter().map(|s| s / 6.0).collect()
}

/// Directions for the rays: a fixed pseudo-random sequence (no axis-aligned ones, which would
/// run along the faces of grid-like surfaces).
fn direction(k: u64) -> DVec3 {
    let mut s = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(k + 1);
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    loop {
        let d = DVec3::new(next(), next(), next());
        let l = d.length();
        if l > 0.1 && l <= 1.0 {
            return d / l;
        }
    }
}

const MAX_RAYS: u64 = 64;

/// The nesting depth of each component. `node_of` gives one node of each component.
pub fn nesting_depths(
    points: &[DVec3],
    faces: &[Face],
    component_of_face: &[usize],
    node_of: &[usize],
    orig: &[usize],
) -> Result<Vec<usize>, SurfaceError> {
    let n = node_of.len();
    if n <= 1 {
        return Ok(vec![0; n]);
    }
    let tris = triangles(faces);
    let (lo, hi) = points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
    let reach = 4.0 * ((hi - lo).length() + 1.0);
    let mut depth = vec![0; n];
    for (c, &node) in node_of.iter().enumerate() {
        let p = points.get(node).copied().unwrap_or(DVec3::ZERO);
        let mut decided = false;
        for k in 0..MAX_RAYS {
            let q = p + direction(k) * reach;
            let mut hits = vec![0usize; n];
            let mut ok = true;
            for &(t, f) in &tris {
                let d = component_of_face.get(f).copied().unwrap_or(c);
                if d == c {
                    continue;
                }
                let Some(tp) =
                    (|| Some([*points.get(t[0] as usize)?, *points.get(t[1] as usize)?, *points.get(t[2] as usize)?]))(
                    )
                else {
                    continue;
                };
                match ray_crossing(p, q, tp) {
                    Crossing::Miss => {}
                    Crossing::Hit => hits[d] += 1,
                    Crossing::Degenerate => {
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                depth[c] = hits.iter().filter(|&&h| h % 2 == 1).count();
                decided = true;
                break;
            }
        }
        if !decided {
            return Err(SurfaceError::NestingUndecided { component: c, node: orig.get(node).copied().unwrap_or(node) });
        }
    }
    Ok(depth)
}

/// Outcome of [`orient_outward`].
pub struct Orientation {
    /// Per component: signed volume after orientation (negative for cavities).
    pub volumes: Vec<f64>,
    /// Per component: nesting depth.
    pub depths: Vec<usize>,
    /// Per component: whether it was reversed.
    pub flipped: Vec<bool>,
}

/// Reverse every component whose signed volume has the wrong sign for its nesting depth.
pub fn orient_outward(
    points: &[DVec3],
    faces: &mut [Face],
    component_of_face: &[usize],
    components: usize,
    orig: &[usize],
) -> Result<Orientation, SurfaceError> {
    let (lo, hi) = points.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
    let centre = if points.is_empty() { DVec3::ZERO } else { (lo + hi) * 0.5 };
    let mut volumes = component_volumes(points, faces, component_of_face, components, centre);
    let mut first_face = vec![usize::MAX; components];
    for (f, &c) in component_of_face.iter().enumerate() {
        if let Some(slot) = first_face.get_mut(c) {
            *slot = (*slot).min(f);
        }
    }
    for (c, &v) in volumes.iter().enumerate() {
        if v == 0.0 {
            return Err(SurfaceError::ZeroVolume { component: c, face: first_face[c] });
        }
    }
    let node_of: Vec<usize> =
        first_face.iter().map(|&f| faces.get(f).and_then(|x| x.nodes().first()).map_or(0, |&n| n as usize)).collect();
    let depths = nesting_depths(points, faces, component_of_face, &node_of, orig)?;
    let flipped: Vec<bool> = (0..components).map(|c| (volumes[c] > 0.0) != (depths[c] % 2 == 0)).collect();
    for (f, face) in faces.iter_mut().enumerate() {
        if component_of_face.get(f).is_some_and(|&c| flipped[c]) {
            *face = face.reversed();
        }
    }
    for (v, &fl) in volumes.iter_mut().zip(&flipped) {
        if fl {
            *v = -*v;
        }
    }
    Ok(Orientation { volumes, depths, flipped })
}
