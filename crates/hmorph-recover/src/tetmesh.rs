//! The boundary-constrained tetrahedralization of a closed surface (paper steps 2-3): quads split
//! on their best diagonal, the Delaunay mesh of the surface's nodes, every boundary edge and face
//! recovered, the outside removed.

use crate::boundary::{is_planar, mesh_of_surface};
use crate::exterior::remove_exterior;
use crate::recovery::{
    recover_edge, recover_triangle, RecoveryError, RecoveryOptions, RecoveryStats,
};
use hmorph_tetops::{delaunay_of_nodes, Refusal, TetOps};
use hmorph_topo::mesh::*;
use hmorph_topo::surface::{Face, SurfaceMesh};
use hmorph_topo::{DVec3, Mesh};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Why the tet mesh could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TetMeshError {
    /// The Delaunay mesh of the surface nodes failed.
    #[error("Delaunay tetrahedralization failed: {0}")]
    Delaunay(Refusal),
    /// A boundary edge or face could not be recovered.
    #[error("boundary recovery failed: {0}")]
    Recovery(RecoveryError),
}

/// Counts and timings of the stage, for reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TetMeshReport {
    /// Boundary edges missing from the Delaunay mesh.
    pub missing_edges: usize,
    /// Boundary faces missing after edge recovery (quads whose other diagonal was present are not
    /// counted: their diagonal is flipped instead).
    pub missing_faces: usize,
    /// Quads whose diagonal was flipped to the one the tets have.
    pub flipped_diagonals: usize,
    /// What recovery did, in all.
    pub recovery: RecoveryStats,
    /// Tets removed outside the surface.
    pub exterior_tets: usize,
    /// How much the volume the boundary encloses changed because warped quads had to take their
    /// other diagonal (0 when every warped quad kept its `0-2` diagonal).
    pub volume_change: f64,
    /// Seconds for the Delaunay mesh of the surface nodes.
    pub seconds_delaunay: f64,
    /// Seconds for edge and face recovery.
    pub seconds_recovery: f64,
    /// Seconds for exterior removal.
    pub seconds_exterior: f64,
}

/// The inward direction at a boundary face (for Steiner points), from its outward normal.
fn inward_of(mesh: &Mesh, f: &Face) -> DVec3 {
    let n = f.nodes();
    let c = n.iter().map(|&i| mesh.pos(i)).sum::<DVec3>() / n.len() as f64;
    let mut normal = DVec3::ZERO;
    for i in 0..n.len() {
        normal += (mesh.pos(n[i]) - c).cross(mesh.pos(n[(i + 1) % n.len()]) - c);
    }
    -normal.normalize_or_zero()
}

/// Builds the boundary-constrained tet mesh of `surface` (checked and outward, as
/// `prepare_surface` returns it), whose enclosed volume is `volume`.
pub fn tetmesh(
    surface: &SurfaceMesh,
    volume: f64,
    ops: &mut TetOps,
) -> Result<(Mesh, TetMeshReport), TetMeshError> {
    let mut report = TetMeshReport::default();
    let mut mesh = mesh_of_surface(surface, volume);
    let nodes: Vec<NodeId> = (0..surface.points.len() as NodeId).collect();
    let t0 = Instant::now();
    let (corners, _) = delaunay_of_nodes(&mut mesh, &nodes, 0.5).map_err(TetMeshError::Delaunay)?;
    report.seconds_delaunay = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let opts = RecoveryOptions::default();
    let ids: Vec<ConstraintId> = mesh.constraint_ids().collect();
    // Edges first: every edge of every face, once.
    let mut edges: Vec<([NodeId; 2], DVec3)> = Vec::new();
    let mut seen = rustc_hash::FxHashSet::default();
    for &id in &ids {
        let c = *mesh.constraint(id);
        let n = c.face.nodes();
        for i in 0..n.len() {
            let e = edge_key(n[i], n[(i + 1) % n.len()]);
            if seen.insert(e) {
                edges.push((e, inward_of(&mesh, &c.face)));
            }
        }
    }
    for &([a, b], inward) in &edges {
        if !mesh.tet_edge_exists(a, b) {
            report.missing_edges += 1;
            let s = recover_edge(&mut mesh, ops, a, b, inward, &opts)
                .map_err(TetMeshError::Recovery)?;
            report.recovery += s;
        }
    }
    // Then faces: a quad takes whichever diagonal the tets offer, else both its triangles on its
    // chosen diagonal are recovered (the diagonals themselves are edges to recover first).
    for &id in &ids {
        let c = *mesh.constraint(id);
        let (t0, t1) = c.triangles();
        let present = |m: &Mesh, d: (&[NodeId; 3], Option<[NodeId; 3]>)| {
            m.triangle_exists(*d.0) && d.1.is_none_or(|t| m.triangle_exists(t))
        };
        if present(&mesh, (&t0, t1)) {
            continue;
        }
        let planar = matches!(c.face, Face::Quad(q) if is_planar(q.map(|n| mesh.pos(n))));
        let planar = planar || matches!(c.face, Face::Tri(_));
        if let (Face::Quad(q), true) = (c.face, planar) {
            let [u0, u1] = c.diagonal.flipped().triangles(q);
            if mesh.triangle_exists(u0) && mesh.triangle_exists(u1) {
                mesh.flip_constraint_diagonal(id);
                report.flipped_diagonals += 1;
                continue;
            }
        }
        report.missing_faces += 1;
        let inward = inward_of(&mesh, &c.face);
        let result = recover_face(&mut mesh, ops, id, inward, &opts);
        match result {
            Ok(s) => report.recovery += s,
            Err(e) => {
                // The other diagonal may recover where this one cannot. For a warped quad that
                // changes the volume the boundary encloses by the quad's warp; the recorded
                // volume follows, and the report keeps the total change.
                let Face::Quad(q) = c.face else {
                    return Err(TetMeshError::Recovery(e));
                };
                mesh.flip_constraint_diagonal(id);
                match recover_face(&mut mesh, ops, id, inward, &opts) {
                    Ok(s) => {
                        report.recovery += s;
                        report.flipped_diagonals += 1;
                        if !planar {
                            let p = q.map(|n| mesh.pos(n));
                            let dv = quad_volume_term(p, c.diagonal.flipped())
                                - quad_volume_term(p, c.diagonal);
                            report.volume_change += dv;
                            if let Some(mut r) = mesh.boundary().cloned() {
                                r.enclosed_volume += dv;
                                mesh.set_boundary(r);
                            }
                        }
                    }
                    Err(_) => {
                        mesh.flip_constraint_diagonal(id);
                        return Err(TetMeshError::Recovery(e));
                    }
                }
            }
        }
    }
    report.seconds_recovery = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    report.exterior_tets = remove_exterior(&mut mesh, &corners);
    report.seconds_exterior = t2.elapsed().as_secs_f64();
    Ok((mesh, report))
}

/// A quad face's term in the divergence-theorem volume, split on diagonal `d`.
fn quad_volume_term(q: [DVec3; 4], d: hmorph_topo::geom::Diagonal) -> f64 {
    d.triangles(q)
        .iter()
        .map(|t| t[0].dot(t[1].cross(t[2])) / 6.0)
        .sum()
}

fn recover_face(
    mesh: &mut Mesh,
    ops: &mut TetOps,
    id: ConstraintId,
    inward: DVec3,
    opts: &RecoveryOptions,
) -> Result<RecoveryStats, RecoveryError> {
    let c = *mesh.constraint(id);
    let (t0, t1) = c.triangles();
    let mut stats = RecoveryStats::default();
    for t in std::iter::once(t0).chain(t1) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !mesh.tet_edge_exists(a, b) {
                stats += recover_edge(mesh, ops, a, b, inward, opts)?;
            }
        }
        stats += recover_triangle(mesh, ops, t, inward, opts)?;
    }
    Ok(stats)
}
