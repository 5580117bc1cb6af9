//! What is at each quad the pyramid stage leaves open:
//! `cargo run --release -p hmorph-pipeline --example open_quads INPUT`, where `INPUT` is a
//! surface (the pyramids go on its tet mesh alone, every input quad facing tets) or a front
//! snapshot (`hmorph mesh --stop-after front --snapshot DIR` writes `DIR/front.hmorph`).
//!
//! Per open quad: its nodes with the tets (and the worst of them), pyramids and hexes at each;
//! the quad's two tets; and a lattice of apex points in front of it, counting those that give
//! a valid pyramid and those from which the tets at its nodes (and a ring further out), carved
//! to what the point sees, fan validly (docs/pyramid.md, "The carved last resort").

use hmorph_pipeline::Snapshot;
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::{ElemKind, TetId};
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use hmorph_topo::{DVec3, Mesh};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let input = std::env::args().nth(1).ok_or("usage: open_quads SURFACE|SNAPSHOT")?;
    let path = Path::new(&input);
    let mut mesh = if path.extension().is_some_and(|e| e == "hmorph") {
        Snapshot::read(path)?.mesh
    } else {
        let p = prepare_surface(hmorph_io::read_surface(path)?, &CheckOptions::default())?;
        hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut TetOps::default())?.0
    };
    let t = std::time::Instant::now();
    let r = hmorph_pyramid::form_pyramids(&mut mesh, &mut TetOps::default());
    println!(
        "{input}: pyramids {:.2} s, {} quads, {} left open: {r:?}",
        t.elapsed().as_secs_f64(),
        r.quads,
        r.quads_left
    );
    for id in hmorph_pyramid::quads_facing_tets(&mesh) {
        describe(&mesh, id)?;
    }
    Ok(())
}

fn describe(m: &Mesh, id: u32) -> Result<(), Box<dyn std::error::Error>> {
    let s = hmorph_pyramid::site(m, id)?;
    let q = s.base.map(|n| m.pos(n));
    let c = (q[0] + q[1] + q[2] + q[3]) / 4.0;
    let normal = hmorph_topo::geom::quad_diagonal_normal(q);
    let h = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).sum::<f64>() / 4.0;
    println!(
        "open quad {id} ({:?}): base {:?}, centroid {c:.5}, normal {normal:.3}, mean edge {h:.4}",
        m.constraint(id).kind,
        s.base
    );
    for &n in &s.base {
        let (mut tets, mut pyramids, mut hexes, mut worst) = (0, 0, 0, f64::INFINITY);
        for e in m.star(n) {
            match e.kind() {
                ElemKind::Tet => {
                    tets += 1;
                    worst = worst.min(tet_scaled_jacobian(&m.tet_points(e.slot())));
                }
                ElemKind::Pyramid => pyramids += 1,
                ElemKind::Hex => hexes += 1,
            }
        }
        println!(
            "  node {n} {:?} {:.5}: {tets} tets (worst {worst:.2e}), {pyramids} pyramids, {hexes} hexes",
            m.node(n).tag,
            m.pos(n)
        );
    }
    for (k, &t) in s.tets.iter().enumerate() {
        let a = s.apex[k];
        println!(
            "  tet {t}: scaled Jacobian {:.2e}, fourth node {a} {:?} at {:.4} mean edges over the quad",
            tet_scaled_jacobian(&m.tet_points(t)),
            m.node(a).tag,
            (m.pos(a) - c).dot(normal) / h
        );
    }
    // The lattice: heights 0.03 to 0.6 mean edges, offsets up to 0.36 along each diagonal.
    let (u, v) = ((q[2] - q[0]).normalize_or_zero(), (q[3] - q[1]).normalize_or_zero());
    let around = |nodes: &mut dyn Iterator<Item = u32>| {
        let mut r: Vec<TetId> = nodes.flat_map(|n| m.tets_around(n)).collect();
        r.sort_unstable();
        r.dedup();
        r
    };
    let stars = around(&mut s.base.iter().copied());
    let ring = around(&mut stars.iter().flat_map(|&t| m.tet(t).v));
    let (mut tried, mut valid, mut fans, mut fans_ring) = (0, 0, 0, 0);
    let mut best = f64::NEG_INFINITY;
    for iz in 1..=20 {
        for iu in -6..=6 {
            for iv in -6..=6 {
                tried += 1;
                let p = c + (normal * (iz as f64 * 0.03) + u * (iu as f64 * 0.06) + v * (iv as f64 * 0.06)) * h;
                let pts: [DVec3; 5] = [q[0], q[1], q[2], q[3], p];
                let corners = hmorph_topo::mesh::PYRAMID_CORNERS;
                let positive =
                    corners.iter().all(|k| hmorph_topo::geom::is_positive(pts[k[0]], pts[k[1]], pts[k[2]], pts[k[3]]));
                let sj = hmorph_topo::quality::pyramid_scaled_jacobian(&pts);
                if !positive || sj <= 1e-4 {
                    continue;
                }
                valid += 1;
                best = best.max(sj);
                for (region, count) in [(&stars, &mut fans), (&ring, &mut fans_ring)] {
                    let carved = hmorph_tetops::star_shaped_within(m, region.clone(), &s.tets, p);
                    if carved.is_ok_and(|r| hmorph_tetops::Plan::fan(m, &r, p).is_ok()) {
                        *count += 1;
                    }
                }
            }
        }
    }
    println!(
        "  apex points: {tried} tried, {valid} give a valid pyramid (best scaled Jacobian {best:.3}), {fans} a valid carved fan of the tets at its nodes, {fans_ring} of those and a ring more"
    );
    Ok(())
}
