//! How much the final mesh's hex share depends on the exact tet mesh the front starts from: each
//! fixture's tet stage runs with the refinement's radius factor at `PROBE_N` (default 5) evenly
//! spaced values from 0.8 to 1.0 (0.9 is the default), the whole pipeline on each (front,
//! pyramids, global smoothing, as `hmorph mesh` runs it), and one line per fixture gives the
//! hexes and the hex share by volume of each run, their mean and the mean's standard error. The
//! front's result moves by a few percent with any change of order, so a change is judged by these
//! means, not by one run (docs/front.md).
//! `cargo run --release -p hmorph-pipeline --example final_probe blocky.obj cutblock.obj`.
//! `PROBE_LOG` prints the seconds of each run on stderr; `PROBE_RESUME` sets the resume passes;
//! `PROBE_FRONT` changes front options, `name=value` separated by commas (see `front_options`), to
//! measure a change of option against the defaults without building anything else;
//! `PROBE_STOP=front` stops each run after the front (the front's own share, no pyramids), and
//! `PROBE_LOG` then also gives the front's seconds.

use hmorph_pipeline::{read_surface, run_to, tetmesh_stage, RunOptions, Stage};
use hmorph_recover::TetMeshOptions;
use hmorph_topo::quality::hex_volume;
use std::path::Path;

/// One run: hexes, hex share by volume (%), reruns of the front.
type Run = Result<(usize, f64, usize), String>;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for name in std::env::args().skip(1) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(&name);
        let surface = read_surface(&path)?;
        let mut line = format!("{name}:");
        let n: usize = std::env::var("PROBE_N").ok().and_then(|v| v.parse().ok()).unwrap_or(5).max(2);
        // `PROBE_RF`: that one radius factor only (to look at one run of a probe again).
        let factors: Vec<f64> = match std::env::var("PROBE_RF").ok().and_then(|v| v.parse().ok()) {
            Some(rf) => vec![rf],
            None => (0..n).map(|i| 0.8 + 0.2 * i as f64 / (n - 1) as f64).collect(),
        };
        let n = factors.len();
        // The runs are independent: `PROBE_THREADS` (default 2) of them at a time.
        let threads: usize = std::env::var("PROBE_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(2).max(1);
        let run = |rf: f64| -> Run {
            let t0 = std::time::Instant::now();
            struct Done(f64, std::time::Instant);
            impl Drop for Done {
                fn drop(&mut self) {
                    if std::env::var_os("PROBE_LOG").is_some() {
                        eprintln!("rf {:.4} took {:.1} s", self.0, self.1.elapsed().as_secs_f64());
                    }
                }
            }
            let _done = Done(rf, t0);
            // `PROBE_FL`: the first layer's offset (default `TetMeshOptions::for_front`'s).
            let mut refine = TetMeshOptions::for_front().refine;
            refine.radius_factor = rf;
            if let Some(f) = std::env::var("PROBE_FL").ok().and_then(|v| v.parse().ok()) {
                refine.first_layer = f;
            }
            let tets = tetmesh_stage(&surface, &TetMeshOptions { refine }).map_err(|e| e.to_string())?;
            // `PROBE_RESUME`: the resume passes (default `RunOptions`'s).
            let mut opts = RunOptions::default();
            if let Some(n) = std::env::var("PROBE_RESUME").ok().and_then(|v| v.parse().ok()) {
                opts.resume_passes = n;
            }
            // `PROBE_HOLES`: the hole passes after them.
            if let Some(n) = std::env::var("PROBE_HOLES").ok().and_then(|v| v.parse().ok()) {
                opts.hole_passes = n;
            }
            if let Ok(spec) = std::env::var("PROBE_FRONT") {
                front_options(&mut opts.front, &spec)?;
            }
            let stop = match std::env::var("PROBE_STOP").as_deref() {
                Ok("front") => Stage::Front,
                _ => Stage::Smooth,
            };
            let t_front = std::time::Instant::now();
            let done = run_to(tets, stop, &opts, &mut |_| {}).map_err(|e| e.to_string())?;
            if stop == Stage::Front && std::env::var_os("PROBE_LOG").is_some() {
                eprintln!("rf {rf:.4}: front {:.3} s", t_front.elapsed().as_secs_f64());
            }
            let m = &done.mesh;
            let hv: f64 = m.hex_ids().map(|h| hex_volume(&m.hex(h).v.map(|n| m.pos(n)))).sum();
            Ok((m.hex_count(), 100.0 * hv / done.enclosed_volume, done.front_retries))
        };
        let results: Vec<Run> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let (run, factors) = (&run, &factors);
                    scope.spawn(move || {
                        factors.iter().skip(t).step_by(threads).map(|&rf| (rf, run(rf))).collect::<Vec<_>>()
                    })
                })
                .collect();
            let mut all: Vec<(f64, Run)> = handles.into_iter().flat_map(|h| h.join().unwrap_or_default()).collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0));
            all.into_iter().map(|(_, r)| r).collect()
        });
        let mut shares = Vec::with_capacity(n);
        for (&rf, r) in factors.iter().zip(results) {
            let (hexes, share, retries) = r?;
            shares.push(share);
            // A front that had to be rerun with fewer hexes (the pyramids could not close it) is
            // marked with its number of reruns.
            let rerun = if retries > 0 { format!(", {retries} reruns") } else { String::new() };
            line += &format!(" [{rf:.3}: {hexes} hexes, {share:.1}%{rerun}]");
        }
        let mean = shares.iter().sum::<f64>() / n as f64;
        let var = shares.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64;
        println!("{line} mean {mean:.2}% (standard error {:.2})", (var / n as f64).sqrt());
    }
    Ok(())
}

/// Sets the front options `spec` names (`name=value,...`; angles in degrees).
fn front_options(o: &mut hmorph_front::FrontOptions, spec: &str) -> Result<(), String> {
    for item in spec.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = item.split_once('=').ok_or(format!("PROBE_FRONT: {item} is not name=value"))?;
        let num = || v.parse::<f64>().map_err(|e| format!("PROBE_FRONT: {item}: {e}"));
        let flag = || Ok::<bool, String>(num()? != 0.0);
        match k {
            "epsilon_deg" => o.epsilon = num()?.to_radians(),
            "epsilon_b_deg" => o.epsilon_b = num()?.to_radians(),
            "epsilon_i_deg" => o.epsilon_i = num()?.to_radians(),
            "beta_b" => o.beta_b = num()?,
            "max_length_ratio" => o.max_length_ratio = num()?,
            "min_hex_quality" => o.min_hex_quality = num()?,
            "min_edge_ratio" => o.min_edge_ratio = num()?,
            "max_attempts" => o.max_attempts = num()? as u32,
            "smoothing_passes" => o.smoothing_passes = num()? as usize,
            "seam_angle_deg" => o.seam_angle = num()?.to_radians(),
            "min_projection_ratio" => o.min_projection_ratio = num()?,
            "cleanup" => o.cleanup = flag()?,
            "level_cleanup" => o.level_cleanup = flag()?,
            "retry_failed" => o.retry_failed = flag()?,
            "seams" => o.seams = flag()?,
            "drop_conflicting_sides" => o.drop_conflicting_sides = flag()?,
            "merge_conflicting_tops" => o.merge_conflicting_tops = flag()?,
            "refuse_folds" => o.refuse_folds = flag()?,
            "snap_folds" => o.snap_folds = flag()?,
            "split_by_parity" => o.split_by_parity = flag()?,
            "own_base_on_failure" => o.own_base_on_failure = flag()?,
            "level_seeds" => o.level_seeds = num()?,
            "last_seeded_level" => o.last_seeded_level = num()? as u32,
            "flatten_left" => o.flatten_left = flag()?,
            _ => return Err(format!("PROBE_FRONT: no option {k}")),
        }
    }
    Ok(())
}
