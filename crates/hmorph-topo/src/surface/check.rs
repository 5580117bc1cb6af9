//! The checks of an input surface, in order, each refusing the surface with a [`SurfaceError`]:
//!
//! 1. at least one face; every coordinate finite; every face index in range;
//! 2. merge duplicate nodes ([`super::merge`]), drop unused ones;
//! 3. no degenerate face: no repeated node, and no three nodes of a face exactly collinear (for a
//!    quad, all four corner triangles, i.e. both triangles of both diagonals, must have non-zero
//!    area); every quad convex (each corner turns the way of the quad's normal); no two faces on
//!    the same node set;
//! 4. closed 2-manifold: every edge in exactly two faces; each edge running opposite ways in its
//!    two faces (else the face with the most such edges is named as flipped); one fan per node;
//! 5. no self-intersection ([`super::intersect`]);
//! 6. outward orientation of each component ([`super::orient`]), reversing whole components.

use super::error::SurfaceError;
use super::exact::collinear;
use super::intersect::find_self_intersection;
use super::merge::merge_and_compact;
use super::orient::orient_outward;
use super::report::{ComponentReport, SurfaceReport};
use super::topology::analyse;
use super::{Face, SurfaceMesh};
use crate::quality::quad_beta;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Options of [`prepare_surface`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CheckOptions {
    /// Merge nodes closer than this (Euclidean); `None` merges only bitwise-equal coordinates.
    pub merge_tolerance: Option<f64>,
}

/// An accepted surface: merged, compacted, every component oriented outward; and its report.
#[derive(Clone, Debug, PartialEq)]
pub struct PreparedSurface {
    /// The surface, nodes merged and unused ones dropped (kept nodes in input order), faces in
    /// input order, whole components reversed where they faced inward.
    pub mesh: SurfaceMesh,
    /// What the checks found.
    pub report: SurfaceReport,
}

fn check_input(mesh: &SurfaceMesh, opts: &CheckOptions) -> Result<(), SurfaceError> {
    if mesh.faces.is_empty() {
        return Err(SurfaceError::NoFaces);
    }
    if let Some(t) = opts.merge_tolerance {
        if !(t.is_finite() && t > 0.0) {
            return Err(SurfaceError::InvalidTolerance { tolerance: t });
        }
    }
    if let Some(node) = mesh.points.iter().position(|p| !p.is_finite()) {
        return Err(SurfaceError::NonFiniteCoordinate { node });
    }
    for (face, f) in mesh.faces.iter().enumerate() {
        if let Some(&n) = f.nodes().iter().find(|&&n| n as usize >= mesh.points.len()) {
            return Err(SurfaceError::IndexOutOfRange { face, node: n as u64, count: mesh.points.len() });
        }
    }
    Ok(())
}

fn check_degenerate(points: &[DVec3], faces: &[Face], orig: &[usize]) -> Result<(), SurfaceError> {
    let o = |n: u32| orig.get(n as usize).copied().unwrap_or(n as usize);
    let p = |n: u32| points.get(n as usize).copied().unwrap_or(DVec3::ZERO);
    for (face, f) in faces.iter().enumerate() {
        let ns = f.nodes();
        for i in 0..ns.len() {
            if ns[..i].contains(&ns[i]) {
                return Err(SurfaceError::RepeatedNode { face, node: o(ns[i]) });
            }
        }
        // Every triple of a face's nodes: the triangle itself, or the four corner triangles of
        // a quad (the two triangles of each diagonal).
        let triples: &[[usize; 3]] = match f {
            Face::Tri(_) => &[[0, 1, 2]],
            Face::Quad(_) => &[[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]],
        };
        for t in triples {
            let [a, b, c] = t.map(|i| ns[i]);
            if collinear(p(a), p(b), p(c)) {
                return Err(SurfaceError::ZeroArea { face, nodes: [o(a), o(b), o(c)] });
            }
        }
        if let Face::Quad(q) = f {
            if let Some(i) = reflex_corner(q.map(p)) {
                return Err(SurfaceError::ConcaveQuad { face, node: o(q[i]) });
            }
        }
    }
    let mut keys: Vec<([u32; 4], usize)> = faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let mut k = [u32::MAX; 4];
            for (slot, &n) in k.iter_mut().zip(f.nodes()) {
                *slot = n;
            }
            k.sort_unstable();
            (k, i)
        })
        .collect();
    keys.sort_unstable();
    if let Some(w) = keys.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(SurfaceError::DuplicateFace { first: w[0].1, second: w[1].1 });
    }
    Ok(())
}

/// The first corner of quad `q` that turns against the quad's Newell normal (the cross product of
/// its diagonals), or lies straight: `(q[i+1] - q[i]) x (q[i-1] - q[i])` not pointing the normal's
/// way. On a planar quad every hex or pyramid standing on it then has a corner tet of the wrong
/// sign there (its third edge would have to point out of the volume); on a warped one only an
/// element leaning far sideways could escape that, and none would have any quality. So the quad
/// is degenerate input for a hex mesher. A warped quad passes as long as each corner still turns the quad's way; a corner
/// nearly straight (179 degrees, as on a fine cylinder's rim) passes too. Floating point: the sign
/// is what decides, and a corner this close to straight is rejected or not by rounding, either way
/// a quad no element could stand on with any quality.
fn reflex_corner(q: [DVec3; 4]) -> Option<usize> {
    let normal = (q[2] - q[0]).cross(q[3] - q[1]);
    (0..4).find(|&i| {
        let (prev, here, next) = (q[(i + 3) % 4], q[i], q[(i + 1) % 4]);
        (next - here).cross(prev - here).dot(normal) <= 0.0
    })
}

/// Check `mesh` (see the module documentation for the checks and their order) and return it
/// merged and oriented outward with its report, or the first problem found.
pub fn prepare_surface(mesh: SurfaceMesh, opts: &CheckOptions) -> Result<PreparedSurface, SurfaceError> {
    check_input(&mesh, opts)?;
    let merged = merge_and_compact(mesh, opts.merge_tolerance);
    let orig = merged.original;
    let mut mesh = merged.mesh;
    check_degenerate(&mesh.points, &mesh.faces, &orig)?;
    let topo = analyse(mesh.points.len(), &mesh.faces, &orig)?;
    if let Some((a, b)) = find_self_intersection(&mesh.points, &mesh.faces) {
        return Err(if a == b {
            SurfaceError::FoldedQuad { face: a }
        } else {
            SurfaceError::SelfIntersection { first: a, second: b }
        });
    }
    let orient = orient_outward(&mesh.points, &mut mesh.faces, &topo.component_of_face, topo.components, &orig)?;

    let quads: Vec<[DVec3; 4]> = mesh
        .faces
        .iter()
        .filter_map(|f| match f {
            Face::Quad(q) => Some(q.map(|n| mesh.points.get(n as usize).copied().unwrap_or_default())),
            Face::Tri(_) => None,
        })
        .collect();
    let betas: Vec<f64> = quads.iter().map(quad_beta).collect();
    let (beta_min, beta_mean) = if betas.is_empty() {
        (None, None)
    } else {
        (
            Some(betas.iter().copied().fold(f64::INFINITY, f64::min)),
            Some(betas.iter().sum::<f64>() / betas.len() as f64),
        )
    };
    let mut first_face = vec![usize::MAX; topo.components];
    for (f, &c) in topo.component_of_face.iter().enumerate() {
        first_face[c] = first_face[c].min(f);
    }
    let details: Vec<ComponentReport> = (0..topo.components)
        .map(|c| {
            let [v, e, f] = topo.counts[c];
            let chi = v as i64 - e as i64 + f as i64;
            ComponentReport {
                first_face: first_face[c],
                nodes: v,
                edges: e,
                faces: f,
                euler_characteristic: chi,
                genus: (2 - chi) / 2,
                volume: orient.volumes[c],
                depth: orient.depths[c],
                flipped: orient.flipped[c],
            }
        })
        .collect();
    let flipped_components: Vec<usize> = (0..topo.components).filter(|&c| orient.flipped[c]).collect();
    let diagonals = super::diagonals::diagonal_counts(&mesh);
    let report = SurfaceReport {
        nodes: mesh.points.len(),
        quads: quads.len(),
        triangles: mesh.faces.len() - quads.len(),
        edges: topo.edges,
        components: topo.components,
        euler_characteristic: details.iter().map(|d| d.euler_characteristic).sum(),
        genus: details.iter().map(|d| d.genus).sum(),
        enclosed_volume: orient.volumes.iter().sum(),
        even_quads: quads.len() % 2 == 0,
        warped_quads: diagonals.warped_quads,
        warped_edges_disagreeing: diagonals.disagreeing,
        quad_beta_min: beta_min,
        quad_beta_mean: beta_mean,
        merged_nodes: merged.merged,
        unused_nodes_removed: merged.unused,
        flipped: !flipped_components.is_empty(),
        flipped_components,
        component_details: details,
    };
    Ok(PreparedSurface { mesh, report })
}
