//! `cargo run --release -p hmorph-pyramid --example open_quads SURFACE`: the pyramid stage on
//! the surface's tet mesh, and what is at each quad it leaves open.

use hmorph_pyramid::{form_pyramids, site};
use hmorph_tetops::TetOps;
use hmorph_topo::mesh::ElemKind;
use hmorph_topo::quality::tet_scaled_jacobian;
use hmorph_topo::surface::{prepare_surface, CheckOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let input = std::env::args().nth(1).ok_or("usage: open_quads SURFACE")?;
    let s = hmorph_io::read_surface(&PathBuf::from(&input))?;
    let p = prepare_surface(s, &CheckOptions::default())?;
    let mut ops = TetOps::default();
    let (mut mesh, _) = hmorph_recover::tetmesh(&p.mesh, p.report.enclosed_volume, &mut ops)?;
    let r = form_pyramids(&mut mesh, &mut ops);
    println!("{input}: quads {} left {}", r.quads, r.quads_left);
    for id in hmorph_pyramid::quads_facing_tets(&mesh) {
        let s = site(&mesh, id)?;
        let q = s.base.map(|n| mesh.pos(n));
        let c = (q[0] + q[1] + q[2] + q[3]) / 4.0;
        let nrm = hmorph_topo::geom::quad_diagonal_normal(q);
        let h = (0..4).map(|i| q[i].distance(q[(i + 1) % 4])).sum::<f64>() / 4.0;
        println!("quad {id}: base {:?} centroid {c:.4} normal {nrm:.3} h {h:.4}", s.base);
        for (k, &t) in s.tets.iter().enumerate() {
            let a = s.apex[k];
            println!(
                "  tet {t} sj {:.4} apex {a} {:?} height {:.4} h",
                tet_scaled_jacobian(&mesh.tet_points(t)),
                mesh.node(a).tag,
                (mesh.pos(a) - c).dot(nrm) / h
            );
        }
        for &n in &s.base {
            let st = mesh.star(n);
            let (mut t, mut py, mut hx) = (0, 0, 0);
            let mut worst = f64::INFINITY;
            for e in st {
                match e.kind() {
                    ElemKind::Tet => {
                        t += 1;
                        worst = worst.min(tet_scaled_jacobian(&mesh.tet_points(e.slot())));
                    }
                    ElemKind::Pyramid => py += 1,
                    ElemKind::Hex => hx += 1,
                }
            }
            println!(
                "  node {n} {:?} at {:.4}: {t} tets (worst sj {worst:.4}), {py} pyramids, {hx} hexes",
                mesh.node(n).tag,
                mesh.pos(n)
            );
        }
        // Apex points in front of the quad: valid pyramids, and fans of the tets at its nodes
        // (carved to what the point sees) that keep its two tets.
        let (u, v) = ((q[2] - q[0]).normalize(), (q[3] - q[1]).normalize());
        let mut region: Vec<u32> = s.base.iter().flat_map(|&n| mesh.tets_around(n)).collect();
        region.sort_unstable();
        region.dedup();
        let mut ring = region.clone();
        for &t in &region {
            for n in mesh.tet(t).v {
                ring.extend(mesh.tets_around(n));
            }
        }
        ring.sort_unstable();
        ring.dedup();
        let (mut valid, mut fans, mut fans_ring, mut tried) = (0, 0, 0, 0);
        let mut best = (f64::NEG_INFINITY, hmorph_topo::DVec3::ZERO);
        for iz in 1..=20 {
            for iu in -6..=6 {
                for iv in -6..=6 {
                    tried += 1;
                    let p = c + nrm * (iz as f64 * 0.03 * h) + u * (iu as f64 * 0.06 * h) + v * (iv as f64 * 0.06 * h);
                    let pts = [q[0], q[1], q[2], q[3], p];
                    let corners = [(0, 1, 3), (1, 2, 0), (2, 3, 1), (3, 0, 2)];
                    let pos =
                        corners.iter().all(|&(a, b, d)| hmorph_topo::geom::is_positive(pts[a], pts[b], pts[d], p));
                    let sj = hmorph_topo::quality::pyramid_scaled_jacobian(&pts);
                    if !pos || sj <= 1e-4 {
                        continue;
                    }
                    valid += 1;
                    if sj > best.0 {
                        best = (sj, p);
                    }
                    for (reg, count) in [(&region, &mut fans), (&ring, &mut fans_ring)] {
                        if let Ok(r) = hmorph_tetops::star_shaped_within(&mesh, reg.clone(), &s.tets, p) {
                            if hmorph_tetops::Plan::fan(&mesh, &r, p).is_ok() {
                                *count += 1;
                            }
                        }
                    }
                }
            }
        }
        println!("  apex points: {tried} tried, {valid} valid pyramids (best sj {:.3}), {fans} fans of the node tets, {fans_ring} of the ring", best.0);
        // Why the best point fails: the first tet of the carve that would drop a kept one.
        match hmorph_tetops::star_shaped_within(&mesh, region.clone(), &s.tets, best.1) {
            Ok(r) => println!(
                "  best point: carve keeps {} of {} tets; fan {:?}",
                r.len(),
                region.len(),
                hmorph_tetops::Plan::fan(&mesh, &r, best.1).err()
            ),
            Err(t) => println!("  best point: carve must drop kept tet {t}"),
        }
    }
    Ok(())
}
