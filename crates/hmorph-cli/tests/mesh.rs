//! `hmorph mesh` as a product: equal runs write equal files (mesh, report, snapshots), the front
//! stops at --max-hexes and --time-limit with a finished mesh, a run resumed with --from from any
//! snapshot it wrote gives its result (the kept try's, with several tries), --stop-after stops at
//! any stage, several surfaces mesh in one call with one bad input reported apart, and `table2`
//! prints the paper's figures beside ours.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn hmorph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hmorph")).args(args).output().expect("the binary runs")
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures").join(name).to_string_lossy().into_owned()
}

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).expect("valid JSON")
}

/// Every file under `dir`, relative path and bytes, sorted.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn equal_runs_write_equal_meshes_reports_and_snapshots() {
    let root = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    // Both runs write to the same paths (the report names its output), one after the other.
    let dir = root.path().join("run");
    for _ in 0..2 {
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        std::fs::create_dir(&dir).unwrap();
        for ext in ["vtu", "msh"] {
            let stdout = ok(&hmorph(&[
                "mesh",
                &fixture("blocky.obj"),
                "-o",
                s(&dir.join(format!("blocky.{ext}"))),
                "--report",
                s(&dir.join(format!("blocky.{ext}.json"))),
                "--snapshot",
                s(&dir.join(format!("snap-{ext}"))),
            ]));
            assert!(stdout.contains("hexes") && stdout.contains("% volume"), "{stdout}");
        }
        runs.push(files(&dir));
    }
    assert_eq!(runs[0].len(), 2 + 2 + 2 * 4, "two meshes, two reports, four snapshots each");
    for ((pa, a), (pb, b)) in runs[0].iter().zip(&runs[1]) {
        assert_eq!(pa, pb);
        assert!(a == b, "{} differs between two runs", pa.display());
    }
    // Without --report-timings the report holds no wall-clock figure; with it, it does.
    let r = read_json(&dir.join("blocky.vtu.json"));
    let text = r.to_string();
    assert!(!text.contains("seconds") && !text.contains("hexes_per_second"), "{text}");
    assert_eq!(r["stage"], "smooth");
    assert_eq!(r["front_end"], "finished");
    let timed = root.path().join("timed.json");
    ok(&hmorph(&[
        "mesh",
        &fixture("cube.obj"),
        "-o",
        s(&root.path().join("cube.vtu")),
        "--report",
        s(&timed),
        "--report-timings",
        "--quiet",
    ]));
    let t = read_json(&timed);
    assert!(t["seconds"]["tetmesh"].as_f64().unwrap() > 0.0 && t["hexes_per_second"].as_f64().unwrap() > 0.0);
}

#[test]
fn max_hexes_stops_the_front_and_the_pyramids_finish_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (out, report) = (dir.path().join("cutblock.vtu"), dir.path().join("cutblock.json"));
    let run = hmorph(&["mesh", &fixture("cutblock.obj"), "-o", s(&out), "--report", s(&report), "--max-hexes", "50"]);
    let stdout = ok(&run);
    assert!(stdout.contains("stopped at --max-hexes"), "{stdout}");
    assert!(run.stderr.is_empty(), "no progress bar when stderr is not a terminal");
    let r = read_json(&report);
    assert_eq!(r["front"]["hexes"], 50);
    assert_eq!(r["front_end"], "max_hexes");
    assert_eq!(r["pyramids"]["quads_left"], 0, "every quad facing tets got its pyramid");
    // The mesh written holds what the report says, and fills the surface.
    let q: serde_json::Value = serde_json::from_str(&ok(&hmorph(&["quality", "--json", s(&out)]))).unwrap();
    let hexes = 50 - r["pyramids"]["hexes_dissolved"].as_u64().unwrap();
    assert_eq!(q["kinds"]["hex"]["count"].as_u64().unwrap(), hexes);
    assert!(q["kinds"]["pyramid"]["count"].as_u64().unwrap() > 0);
    let (v, want) = (q["volume"].as_f64().unwrap(), r["enclosed_volume"].as_f64().unwrap());
    assert!((v - want).abs() <= 1e-9 * want, "volume {v} vs {want}");
    for k in ["hex", "pyramid", "tet"] {
        assert!(q["kinds"][k]["min_sj"].as_f64().unwrap() > 0.0, "{k}");
    }
}

#[test]
fn a_time_limit_stops_the_front_with_a_finished_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (out, report) = (dir.path().join("cube.vtu"), dir.path().join("cube.json"));
    // The tet stage alone takes longer than this: the front stops before its first hex, and
    // every input quad becomes a pyramid's base.
    ok(&hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--report", s(&report), "--time-limit", "0.000001"]));
    let r = read_json(&report);
    assert_eq!(r["front_end"], "time_limit");
    assert_eq!(r["front"]["hexes"], 0);
    assert_eq!(r["kinds"]["pyramid"]["count"], 96);
    assert_eq!(r["pyramids"]["quads_left"], 0);
    for bad in ["0", "-1", "nan", "soon"] {
        let run = hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--time-limit", bad]);
        assert_eq!(run.status.code(), Some(2), "{bad}: clap's usage error");
    }
}

#[test]
fn stop_after_and_from_split_the_run_without_changing_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    ok(&hmorph(&["mesh", &fixture("penta.obj"), "-o", s(&p("whole.vtu")), "--snapshot", s(&p("snap"))]));
    // Stop after the tet mesh: the tets alone.
    let stdout =
        ok(&hmorph(&["mesh", &fixture("penta.obj"), "-o", s(&p("tets.vtu")), "--stop-after", "tetmesh", "-q"]));
    assert!(stdout.contains("after the tetmesh stage"), "{stdout}");
    let q: serde_json::Value = serde_json::from_str(&ok(&hmorph(&["quality", "--json", s(&p("tets.vtu"))]))).unwrap();
    assert!(q["kinds"].get("hex").is_none() && q["kinds"]["tet"]["count"].as_u64().unwrap() > 0);
    // Each later stage from a snapshot gives the whole run's mesh, byte for byte.
    for (snap, out) in [("tetmesh", "from_tets.vtu"), ("front", "from_front.vtu"), ("pyramids", "from_pyramids.vtu")] {
        let snapshot = p("snap").join(format!("{snap}.hmorph"));
        ok(&hmorph(&["mesh", "--from", s(&snapshot), "-o", s(&p(out))]));
        assert!(std::fs::read(p(out)).unwrap() == std::fs::read(p("whole.vtu")).unwrap(), "from {snap}");
    }
    // A stage cannot run backwards, and a damaged snapshot is refused; neither writes a mesh.
    let back = hmorph(&[
        "mesh",
        "--from",
        s(&p("snap").join("smooth.hmorph")),
        "-o",
        s(&p("back.vtu")),
        "--stop-after",
        "front",
    ]);
    assert_eq!(back.status.code(), Some(1));
    let mut bytes = std::fs::read(p("snap").join("front.hmorph")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 1;
    std::fs::write(p("damaged.hmorph"), &bytes).unwrap();
    let damaged = hmorph(&["mesh", "--from", s(&p("damaged.hmorph")), "-o", s(&p("damaged.vtu"))]);
    assert_eq!(damaged.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&damaged.stderr);
    assert!(stderr.lines().count() == 1 && stderr.contains("damaged.hmorph"), "{stderr}");
    assert!(!p("back.vtu").exists() && !p("damaged.vtu").exists());
}

#[test]
fn several_surfaces_mesh_in_one_call_and_a_bad_one_does_not_stop_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("open.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
    let out = dir.path().join("out/");
    let run = hmorph(&[
        "mesh",
        &fixture("penta.obj"),
        s(&bad),
        &fixture("cube.obj"),
        "-o",
        s(&out),
        "--format",
        "msh",
        "--report",
        s(&dir.path().join("reports")),
        "--jobs",
        "2",
    ]);
    assert_eq!(run.status.code(), Some(1), "one input failed");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(lines[0].contains("penta.msh: 80 elements (80 hexes"), "{stdout}");
    assert!(lines[1].contains("cube.msh: 64 elements (64 hexes"), "{stdout}");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.lines().count() == 1 && stderr.contains("open.obj"), "{stderr}");
    assert!(out.join("penta.msh").exists() && out.join("cube.msh").exists() && !out.join("open.msh").exists());
    assert!(dir.path().join("reports/cube.json").exists() && !dir.path().join("reports/open.json").exists());
    // The MSH file names the volume and the boundary as physical groups and reads back.
    let msh = std::fs::read_to_string(out.join("cube.msh")).unwrap();
    assert!(msh.contains("$PhysicalNames") && msh.contains("\"volume\"") && msh.contains("\"boundary\""));
    let q: serde_json::Value =
        serde_json::from_str(&ok(&hmorph(&["quality", "--json", s(&out.join("cube.msh"))]))).unwrap();
    assert_eq!(q["kinds"]["hex"]["count"], 64);
    // Two inputs whose outputs would share a name are refused before anything runs.
    let clash = hmorph(&["mesh", &fixture("cube.obj"), &fixture("cube.obj"), "-o", s(&dir.path().join("clash/"))]);
    assert_eq!(clash.status.code(), Some(1));
}

#[test]
fn table2_prints_the_papers_figures_beside_ours() {
    let rows: serde_json::Value = serde_json::from_str(&ok(&hmorph(&["table2", "--json"]))).unwrap();
    let rows = rows.as_array().unwrap();
    let models: Vec<&str> = rows.iter().map(|r| r["model"].as_str().unwrap()).collect();
    assert_eq!(models, ["Blocky", "Penta", "Cutblock", "Cube w/cyls"]);
    // The paper's column is Table 2's; Penta is the one model meshed exactly as the paper did.
    assert_eq!(rows[2]["paper"]["hexes"][2], 97.18);
    assert_eq!(rows[1]["hmorph"], rows[1]["paper"]);
    for r in rows {
        let h = &r["hmorph"];
        let sum: f64 = ["tets", "pyramids", "hexes"].iter().map(|k| h[k][2].as_f64().unwrap()).sum();
        assert!((sum - 100.0).abs() < 1e-9, "{}: volume shares sum to {sum}", r["model"]);
        assert!(h["hexes"][0].as_u64().unwrap() > 0);
    }
}

#[test]
fn global_smoothing_raises_the_worst_tets_and_pyramids_and_no_hex_falls() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let run = |name: &str, extra: &[&str]| {
        let (out, report) = (p(&format!("{name}.vtu")), p(&format!("{name}.json")));
        // The default four tries, as issue 9's bar is stated: with one, both runs' worst pyramid
        // is one wedge between two hex faces at a surface edge, 0.0106 against 0.0113 at the
        // pyramid stage's floor of 0.01, so the comparison would be of two of its floor's cases.
        let args = ["mesh", &fixture("cutblock.obj"), "-o", s(&out), "--report", s(&report)];
        ok(&hmorph(&[&args[..], extra].concat()));
        read_json(&report)
    };
    let on = run("on", &[]);
    let off = run("off", &["--no-global-smooth"]);
    assert_eq!(on["stage"], "smooth");
    assert_eq!(off["stage"], "pyramids");
    assert!(off["smoothing"].is_null());
    // The last stage's own before and after: the worst tet rises, the worst pyramid and hex do
    // not fall. (Not against the run without smoothing: the smoothing before the pyramids makes
    // that run's pyramid stage a different one.) The worst pyramid may stay: since the pyramid
    // stage's room guards (2026-12-25) it is a wedge on a hex face with three input nodes at the
    // edge x = 3, y = 2, 0.0107, whose shape those fixed nodes hold.
    let g = &on["smoothing"];
    let sj = |when: &str, k: &str| g[when][k]["min_sj"].as_f64().unwrap();
    assert!(sj("after", "tet") > sj("before", "tet"), "tet: {} against {}", sj("after", "tet"), sj("before", "tet"));
    for k in ["pyramid", "hex"] {
        assert!(sj("after", k) >= sj("before", k), "{k}: {} against {}", sj("after", k), sj("before", k));
    }
    // Issue 9's bar, against the run without any global smoothing: the worst tet and pyramid are
    // better. (Not the worst hex: the two runs' pyramid stages push different quads into their
    // hexes, down to the push's floor of 0.2, so on blocky the smoothed run's worst hex, 0.549,
    // is one the unsmoothed run never made; every hex the last pass sees is checked above.)
    let kind = |r: &serde_json::Value, k: &str| r["kinds"][k]["min_sj"].as_f64().unwrap();
    for k in ["tet", "pyramid"] {
        assert!(kind(&on, k) > kind(&off, k), "{k}: {} against {} unsmoothed", kind(&on, k), kind(&off, k));
    }
    // The report's after is the mesh written (to the few ulps between the smoother's unscaled
    // measure and Verdict's).
    let close = |a: &serde_json::Value, b: &serde_json::Value| {
        let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
        (a - b).abs() <= 1e-12 * b.abs()
    };
    assert!(close(&g["after"]["tet"]["min_sj"], &on["kinds"]["tet"]["min_sj"]));
    assert!(close(&g["after"]["pyramid"]["min_sj"], &on["kinds"]["pyramid"]["min_sj"]));
    // The smoothing before the pyramids was kept. (Whether it keeps more hexes than forming the
    // pyramids on the unsmoothed mesh varies with the front's result: on blocky it used to, and
    // since the front flattens faces it does not; cutblock and cube_cyls still gain, see
    // docs/smoothing.md.)
    assert_eq!(on["smoothing_before_pyramids"]["kept"], true);
}

#[test]
fn a_bad_output_name_fails_before_the_meshing_and_a_failed_report_takes_the_mesh_back() {
    let dir = tempfile::tempdir().unwrap();
    let run = hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&dir.path().join("cube.foo"))]);
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("cube.foo") && stderr.contains("unknown file extension"), "{stderr}");
    assert!(run.stdout.is_empty(), "nothing was meshed");
    let out = dir.path().join("cube.vtu");
    let run = hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--report", s(&dir.path().join("no/r.json"))]);
    assert_eq!(run.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&run.stderr).contains("r.json"));
    assert!(!out.exists(), "no mesh without its report");
}

/// `--tries N` runs the pipeline from N tet meshes and keeps the best; the report lists every
/// try. On the cube every try is all-hex, so the first of them (the default tet mesh) is kept.
#[test]
fn tries_are_listed_in_the_report_and_the_best_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let (out, report) = (dir.path().join("cube.vtu"), dir.path().join("cube.json"));
    let stdout = ok(&hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--report", s(&report)]));
    assert!(stdout.contains("tries: 4 tet meshes") && stdout.contains("kept try 1"), "{stdout}");
    let r = read_json(&report);
    let tries = r["tries"].as_array().unwrap();
    assert_eq!(tries.len(), 4, "four by default");
    assert_eq!(r["chosen_try"], 0);
    // The 4 x 4 cube-sphere's second tet mesh gives a better mesh than its first (92.28 % of the
    // volume in hexes against 91.16 %): that try is kept, the report says so, and its tet snapshot
    // resumes to the same mesh, byte for byte.
    let sphere = dir.path().join("sphere.obj");
    ok(&hmorph(&["generate", "sphere", "--n", "4", "-o", s(&sphere)]));
    let (sphere_vtu, snap) = (dir.path().join("sphere.vtu"), dir.path().join("snap"));
    let sphere_report = dir.path().join("sphere.json");
    ok(&hmorph(&[
        "mesh",
        s(&sphere),
        "-o",
        s(&sphere_vtu),
        "--report",
        s(&sphere_report),
        "--tries",
        "2",
        "--snapshot",
        s(&snap),
    ]));
    let b = read_json(&sphere_report);
    assert_eq!(b["chosen_try"], 1);
    assert_eq!(b["tet_options"]["refine"]["radius_factor"], b["tries"][1]["radius_factor"]);
    let resumed = dir.path().join("resumed.vtu");
    ok(&hmorph(&["mesh", "--from", s(&snap.join("tetmesh.hmorph")), "-o", s(&resumed), "-q"]));
    assert!(std::fs::read(&resumed).unwrap() == std::fs::read(&sphere_vtu).unwrap(), "the kept try resumed differs");
    // A run that stops before the pyramids takes one try.
    let tets_report = dir.path().join("tets.json");
    ok(&hmorph(&[
        "mesh",
        &fixture("cube.obj"),
        "-o",
        s(&dir.path().join("tets.vtu")),
        "--report",
        s(&tets_report),
        "--stop-after",
        "front",
    ]));
    assert_eq!(read_json(&tets_report)["tries"].as_array().unwrap().len(), 1);
    for t in tries {
        assert_eq!(t["hexes"], 64);
        assert!(t["error"].is_null());
    }
    assert_eq!(r["tet_options"]["refine"]["radius_factor"], tries[0]["radius_factor"]);
    ok(&hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--report", s(&report), "--tries", "1"]));
    let r = read_json(&report);
    assert_eq!(r["tries"].as_array().unwrap().len(), 1);
    assert_eq!(r["kinds"]["hex"]["count"], 64);
    for bad in ["0", "17", "two"] {
        let run = hmorph(&["mesh", &fixture("cube.obj"), "-o", s(&out), "--tries", bad]);
        assert_eq!(run.status.code(), Some(2), "{bad}: clap's usage error");
    }
}

/// A surface with a triangle is refused by `hmorph mesh` before any stage runs (H-Morph's front
/// starts from quads), in one line naming the file and the face, with nothing written; the tet
/// stage alone takes it.
#[test]
fn a_surface_with_a_triangle_is_refused_by_mesh_and_taken_by_tetmesh() {
    let dir = tempfile::tempdir().unwrap();
    let cube = std::fs::read_to_string(fixture("cube.obj")).unwrap();
    // The cube's first quad split into two triangles on its 0-2 diagonal.
    let mut first = true;
    let mixed: String = cube
        .lines()
        .map(|l| {
            if l.starts_with("f ") && std::mem::replace(&mut first, false) {
                let v: Vec<&str> = l.split_whitespace().skip(1).collect();
                format!("f {} {} {}\nf {} {} {}\n", v[0], v[1], v[2], v[0], v[2], v[3])
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let input = dir.path().join("mixed.obj");
    std::fs::write(&input, mixed).unwrap();
    let out = dir.path().join("mixed.vtu");
    let run = hmorph(&["mesh", s(&input), "-o", s(&out), "--quiet"]);
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("mixed.obj") && err.contains("face 0 is a triangle"), "{err}");
    assert!(!out.exists(), "nothing written");
    ok(&hmorph(&["tetmesh", s(&input), "-o", s(&out)]));
    assert!(out.exists());
}
