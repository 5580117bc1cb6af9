//! The holes of the first layer: the input quads still facing tets when the front ends, counted
//! by the kind of front beside their four edges (`hex`: a hex face, `hole`: another such input
//! quad; `<` when alpha is below 3 pi / 4, so it is a side front) and by their failure history.
//! `cargo run --release -p hmorph-front --example holes SURFACE`; `HOLES_V=1` prints each hole
//! with its centre, `HOLE_DUMP=ID,ID` the nodes of those fronts and of the fronts beside them
//! (`*`: a fixed node).
mod common;

use hmorph_front::{Advancer, FrontOptions, Step};
use std::collections::BTreeMap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: holes SURFACE")?;
    let (mut mesh, mut ops, _) = common::tet_mesh_of(std::path::Path::new(&path))?;
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default())?;
    let mut history: BTreeMap<u32, Vec<String>> = BTreeMap::new();
    while let Some(step) = adv.step(&mut mesh, &mut ops) {
        if let Step::Failed { front, reason } = step {
            history.entry(front).or_default().push(format!("{reason:?}"));
        }
    }
    let fronts = adv.fronts();
    let mut kinds: BTreeMap<String, u32> = BTreeMap::new();
    let mut by_hist: BTreeMap<String, u32> = BTreeMap::new();
    let mut n = 0;
    for (id, f) in fronts.all().iter().enumerate() {
        if f.level != 0 || !f.is_live() {
            continue;
        }
        n += 1;
        let adj = fronts.adjacents_cached(&mesh, id as u32);
        let mut k = Vec::new();
        for a in adj.iter() {
            match a {
                None => k.push("none".to_string()),
                Some((g, alpha)) => {
                    let g = fronts.get(*g).unwrap();
                    let t = if g.level > 0 {
                        "hex"
                    } else if g.is_live() {
                        "hole"
                    } else {
                        "in"
                    };
                    let deg = alpha.to_degrees();
                    let b = if deg < 135.0 { "<" } else { ">" };
                    k.push(format!("{t}{b}"));
                }
            }
        }
        k.sort();
        *kinds.entry(k.join(",")).or_default() += 1;
        let h = history.get(&(id as u32)).cloned().unwrap_or_default();
        *by_hist.entry(format!("{:?} / {}", f.status, h.join(" "))).or_default() += 1;
        if std::env::var("HOLES_V").is_ok() {
            let c = f.quad.iter().map(|&n| mesh.pos(n)).sum::<hmorph_topo::DVec3>() / 4.0;
            println!(
                "hole {id} state {:04b} {:?} at {:.3} {:.3} {:.3} nbrs {}",
                f.state,
                f.status,
                c.x,
                c.y,
                c.z,
                k.join(",")
            );
        }
    }
    if let Ok(d) = std::env::var("HOLE_DUMP") {
        for id in d.split(',').map(|x| x.parse::<u32>().unwrap()) {
            let f = fronts.get(id).unwrap();
            let show = |q: [u32; 4]| {
                q.iter()
                    .map(|&n| {
                        let p = mesh.pos(n);
                        format!(
                            "{n}{}({:.3},{:.3},{:.3})",
                            if mesh.node(n).tag.is_movable() { "" } else { "*" },
                            p.x,
                            p.y,
                            p.z
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            println!("front {id} level {} {:?}: {}", f.level, f.status, show(f.quad));
            for (i, a) in fronts.adjacents_cached(&mesh, id).iter().enumerate() {
                if let Some((g, al)) = a {
                    let gf = fronts.get(*g).unwrap();
                    println!(
                        "  edge {i} alpha {:.1}: front {g} level {} {:?}: {}",
                        al.to_degrees(),
                        gf.level,
                        gf.status,
                        show(gf.quad)
                    );
                }
            }
        }
    }
    println!("holes {n}");
    let mut v: Vec<_> = kinds.into_iter().collect();
    v.sort_by_key(|x| std::cmp::Reverse(x.1));
    for (k, c) in v.iter().take(25) {
        println!("{c:5} {k}");
    }
    let mut v: Vec<_> = by_hist.into_iter().collect();
    v.sort_by_key(|x| std::cmp::Reverse(x.1));
    for (k, c) in v.iter().take(25) {
        println!("{c:5} {k}");
    }
    Ok(())
}
