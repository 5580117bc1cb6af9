//! Which steps of the front make pairs of live fronts meet below the seam angle (the wedges the
//! pyramid stage finds no room in), and which steps close them: after every step, the pairs of
//! live fronts adjacent at an edge with alpha under 30 degrees, by the number of nodes the two
//! share, and whether one of the two is a front the step made (`new face`) or both were there
//! before (`old fronts`: nodes moved under them). The last step (`end`) is the flattening of the
//! fronts left. `cargo run --release -p hmorph-front --example folds_trace SURFACE`.
mod common;
use hmorph_front::{Advancer, FrontOptions, Step};
use std::collections::{BTreeMap, BTreeSet};
fn pairs(adv: &Advancer, mesh: &hmorph_topo::Mesh) -> BTreeSet<(u32, u32, usize)> {
    let fronts = adv.fronts();
    let mut out = BTreeSet::new();
    for (id, f) in fronts.all().iter().enumerate() {
        if !f.is_live() {
            continue;
        }
        for a in fronts.adjacents_cached(mesh, id as u32).iter().flatten() {
            let (g, alpha) = *a;
            if g as usize <= id || alpha.to_degrees() >= 30.0 {
                continue;
            }
            let Some(gf) = fronts.get(g).filter(|gf| gf.is_live()) else { continue };
            let shared = f.quad.iter().filter(|n| gf.quad.contains(n)).count();
            out.insert((id as u32, g, shared));
        }
    }
    out
}
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage")?;
    let (mut mesh, mut ops, _) = common::tet_mesh_of(std::path::Path::new(&path))?;
    let mut adv = Advancer::new(&mesh, &ops, FrontOptions::default())?;
    let mut before = pairs(&adv, &mesh);
    let mut made: BTreeMap<String, u32> = BTreeMap::new();
    let mut gone: BTreeMap<String, u32> = BTreeMap::new();
    println!("at start {}", before.len());
    loop {
        let nf = adv.fronts().len() as u32;
        let step = adv.step(&mut mesh, &mut ops);
        let after = pairs(&adv, &mesh);
        let kind = match &step {
            None => "end (flatten_left)".to_string(),
            Some(Step::Hex { .. }) => "hex".into(),
            Some(Step::Seam { .. }) => "seam".into(),
            Some(Step::TopMerge { .. }) => "topmerge".into(),
            Some(Step::Failed { .. }) => "failed".into(),
        };
        for p in after.difference(&before) {
            let new_face = p.0 >= nf || p.1 >= nf;
            let k = format!("{kind} shared{} {}", p.2, if new_face { "new face" } else { "old fronts" });
            *made.entry(k).or_default() += 1;
        }
        for p in before.difference(&after) {
            *gone.entry(format!("{kind} shared{}", p.2)).or_default() += 1;
        }
        before = after;
        if step.is_none() {
            break;
        }
    }
    println!("at end {}", before.len());
    println!("made:");
    for (k, v) in made {
        println!("{v:6} {k}");
    }
    println!("gone:");
    for (k, v) in gone {
        println!("{v:6} {k}");
    }
    Ok(())
}
