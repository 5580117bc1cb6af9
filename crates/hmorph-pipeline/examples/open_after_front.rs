//! The pyramids on a front snapshot (`hmorph mesh --stop-after front --snapshot DIR`), and what
//! is at each quad they leave open: `open_after_front DIR/front.hmorph`.
use hmorph_pipeline::Snapshot;
use hmorph_topo::mesh::ElemKind;
use hmorph_topo::quality::tet_scaled_jacobian;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: open_after_front SNAPSHOT")?;
    let snap = Snapshot::read(Path::new(&path))?;
    let mut m = snap.mesh.clone();
    let t = std::time::Instant::now();
    let r = hmorph_pyramid::form_pyramids(&mut m, &mut hmorph_tetops::TetOps::default());
    println!("pyramids {:.2} s: {r:?}", t.elapsed().as_secs_f64());
    for id in hmorph_pyramid::quads_facing_tets(&m) {
        let s = hmorph_pyramid::site(&m, id)?;
        let c = m.constraint(id);
        println!("open quad {id} ({:?}): base {:?}", c.kind, s.base);
        for &n in &s.base {
            let (mut t, mut p, mut h, mut w) = (0, 0, 0, f64::INFINITY);
            for e in m.star(n) {
                match e.kind() {
                    ElemKind::Tet => {
                        t += 1;
                        w = w.min(tet_scaled_jacobian(&m.tet_points(e.slot())));
                    }
                    ElemKind::Pyramid => p += 1,
                    ElemKind::Hex => h += 1,
                }
            }
            println!(
                "  node {n} {:?} {:.5}: {t} tets (worst {w:.2e}), {p} pyramids, {h} hexes",
                m.node(n).tag,
                m.pos(n)
            );
        }
        for (k, &tt) in s.tets.iter().enumerate() {
            println!(
                "  tet {tt} sj {:.2e}, apex {} {:?}",
                tet_scaled_jacobian(&m.tet_points(tt)),
                s.apex[k],
                m.node(s.apex[k]).tag
            );
        }
    }
    Ok(())
}
