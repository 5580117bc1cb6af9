//! The `hmorph` binary end to end: the fixtures pass `check`, bad input gets one clear line and a
//! non-zero exit (never a panic), `quality` matches VTK's Verdict, `convert` round-trips, and the
//! generated fixtures are reproduced byte for byte.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn hmorph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hmorph")).args(args).output().expect("the binary runs")
}

fn fixture(name: &str) -> String {
    root().join("fixtures").join(name).to_string_lossy().into_owned()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn every_fixture_passes_check() {
    for name in ["cutblock.obj", "cube_cyls.obj", "cube_cyls_fine.obj", "penta.obj", "blocky.obj", "cube.obj"] {
        let r = json(&hmorph(&["check", "--json", &fixture(name)]));
        assert_eq!(r["components"], 1, "{name}");
        assert_eq!(r["flipped"], false, "{name}");
        assert!(r["enclosed_volume"].as_f64().unwrap() > 0.0, "{name}");
        assert_eq!(r["triangles"], 0, "{name} is all quads");
    }
    let vol = |name: &str| json(&hmorph(&["check", "--json", &fixture(name)]))["enclosed_volume"].as_f64().unwrap();
    assert_eq!(vol("cube.obj"), 1.0, "the cube's volume is exact");
    assert_eq!(vol("blocky.obj"), 750.0, "one per unit cell");
    // A regular pentagon of circumradius 1, height 1: (5/2) sin(72 deg).
    let penta = 2.5 * (72f64).to_radians().sin();
    assert!((vol("penta.obj") - penta).abs() < 1e-12 * penta);
    let cutblock = json(&hmorph(&["check", "--json", &fixture("cutblock.obj")]));
    assert_eq!(cutblock["genus"], 0);
    let cyls = json(&hmorph(&["check", "--json", &fixture("cube_cyls.obj")]));
    assert_eq!(cyls["genus"], 3, "two intersecting bores through a cube");
}

/// Runs `check` on a file with `contents` and returns (exit code, stderr).
fn check_bytes(name: &str, contents: &[u8]) -> (i32, String) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, contents).unwrap();
    let out = hmorph(&["check", path.to_str().unwrap()]);
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn assert_refused(name: &str, contents: &[u8], expect: &str) {
    let (code, err) = check_bytes(name, contents);
    assert!(code == 1 || code == 2, "{name}: exit code {code}");
    assert_eq!(err.lines().count(), 1, "{name}: one line, got {err:?}");
    assert!(err.contains(name), "{name}: the message names the file: {err}");
    assert!(err.contains(expect), "{name}: {err:?} should say {expect:?}");
    assert!(!err.contains("panicked"), "{name}: {err}");
}

const TET: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";

#[test]
fn bad_input_gets_one_clear_line() {
    let cutblock = std::fs::read_to_string(fixture("cutblock.obj")).unwrap();
    assert_refused("empty.obj", b"", "empty");
    let garbage: Vec<u8> = (0..400u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    assert_refused("garbage.obj", &garbage, "line");
    assert_refused("truncated.obj", &cutblock.as_bytes()[..2000], "line");
    assert_refused("nofaces.obj", TET.as_bytes(), "no faces");
    assert_refused(
        "nan.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n",
        "non-finite",
    );
    assert_refused("range.obj", format!("{TET}f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 9\n").as_bytes(), "out of range");
    // The cutblock with its first face removed, and with its first face reversed.
    let mut first = true;
    let hole: String = cutblock
        .lines()
        .filter(|l| !(l.starts_with("f ") && std::mem::replace(&mut first, false)))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_refused("hole.obj", hole.as_bytes(), "open surface");
    let mut first = true;
    let flipped: String = cutblock
        .lines()
        .map(|l| {
            if l.starts_with("f ") && std::mem::replace(&mut first, false) {
                let mut idx: Vec<&str> = l.split_whitespace().skip(1).collect();
                idx.reverse();
                format!("f {}\n", idx.join(" "))
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_refused("flipped.obj", flipped.as_bytes(), "flipped");
    // Two unit cubes sharing one edge.
    let mut s = String::new();
    for o in [0.0, 1.0] {
        for i in 0..8 {
            s += &format!("v {} {} {}\n", o + (i & 1) as f64, o + ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        }
    }
    for o in [0, 8] {
        for q in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            s += &format!("f {} {} {} {}\n", q[0] + o + 1, q[1] + o + 1, q[2] + o + 1, q[3] + o + 1);
        }
    }
    assert_refused("nonmanifold.obj", s.as_bytes(), "non-manifold");
    // The cube with the centre of its top face moved inside the triangle of the other three nodes
    // of one of its quads: that quad has a reflex corner.
    let cube = std::fs::read_to_string(fixture("cube.obj")).unwrap();
    assert!(cube.contains("\nv 0.5 0.5 1.0\n"));
    let concave = cube.replace("\nv 0.5 0.5 1.0\n", "\nv 0.7 0.7 1.0\n");
    assert_refused("concave.obj", concave.as_bytes(), "not convex");
    assert_refused("mesh.foo", b"v 0 0 0\n", "unknown file extension");
    let out = hmorph(&["check", "/nonexistent/missing.obj"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.obj"));
}

#[test]
fn quality_matches_vtk_verdict() {
    let data = root().join("crates/hmorph-topo/tests/data");
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data.join("verdict_reference.json")).unwrap()).unwrap();
    let ours = json(&hmorph(&["quality", "--json", data.join("verdict_mixed.vtu").to_str().unwrap()]));
    let per_kind = reference["mixed_vtu"]["per_kind"].as_object().unwrap();
    assert_eq!(per_kind.len(), 3);
    for (kind, want) in per_kind {
        let got = &ours["kinds"][kind.as_str()];
        assert_eq!(got["count"], want["count"], "{kind}");
        for (ours_key, vtk_key) in [("min_sj", "min_scaled_jacobian"), ("mean_sj", "mean_scaled_jacobian")] {
            let (g, w) = (got[ours_key].as_f64().unwrap(), want[vtk_key].as_f64().unwrap());
            assert!((g - w).abs() <= 1e-9 * w.abs().max(1e-3), "{kind} {ours_key}: ours {g}, VTK {w}");
        }
    }
}

#[test]
fn convert_round_trips_through_every_volume_format() {
    let dir = tempfile::tempdir().unwrap();
    let src = root().join("crates/hmorph-topo/tests/data/verdict_mixed.vtu");
    let original = hmorph_io::read_volume(&src).unwrap();
    let mut prev = src.clone();
    for ext in ["msh", "vtk", "vtu"] {
        let next = dir.path().join(format!("m.{ext}"));
        let out = hmorph(&["convert", prev.to_str().unwrap(), next.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let back = hmorph_io::read_volume(&next).unwrap();
        assert_eq!(back.points, original.points, "{ext}: points");
        assert_eq!(back.cells, original.cells, "{ext}: cells");
        prev = next;
    }
    // A failed write leaves nothing behind.
    let bad = dir.path().join("no/such/dir/m.vtu");
    let out = hmorph(&["convert", src.to_str().unwrap(), bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!bad.exists());
}

#[test]
fn generated_fixtures_are_reproduced_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    for (shape, args) in [("penta", vec!["penta"]), ("blocky", vec!["blocky"]), ("cube", vec!["cube", "--n", "4"])] {
        let out_path = dir.path().join(format!("{shape}.obj"));
        let mut a = vec!["generate"];
        a.extend(args.iter());
        a.extend(["-o", out_path.to_str().unwrap()]);
        let out = hmorph(&a);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let fresh = std::fs::read(&out_path).unwrap();
        let committed = std::fs::read(fixture(&format!("{shape}.obj"))).unwrap();
        assert!(fresh == committed, "fixtures/{shape}.obj differs from `hmorph generate {shape}`");
    }
}

#[test]
fn tetmesh_writes_a_valid_conforming_tet_mesh() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["cube.obj", "penta.obj", "cutblock.obj"] {
        let out_path = dir.path().join(name.replace(".obj", ".vtu"));
        let r = json(&hmorph(&["tetmesh", &fixture(name), "-o", out_path.to_str().unwrap(), "--json"]));
        let vol = hmorph_io::read_volume(&out_path).unwrap();
        assert_eq!(r["tets"].as_u64().unwrap() as usize, vol.cells.len(), "{name}");
        assert!(r["min_sj"].as_f64().unwrap() > 0.0, "{name}");
        // Its volume is the surface's, and `quality` agrees on the count.
        let q = json(&hmorph(&["quality", "--json", out_path.to_str().unwrap()]));
        let v = q["volume"].as_f64().unwrap();
        let want = r["volume"].as_f64().unwrap();
        assert!((v - want).abs() <= 1e-9 * want, "{name}: {v} vs {want}");
        assert_eq!(q["kinds"]["tet"]["count"], r["tets"]);
    }
    // A bad surface is refused before anything is written.
    let bad = dir.path().join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let out_path = dir.path().join("bad.vtu");
    let out = hmorph(&["tetmesh", bad.to_str().unwrap(), "-o", out_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!out_path.exists());
}

#[test]
fn a_closed_stdout_is_an_error_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_hmorph"))
        .args(["check", &fixture("cutblock.obj")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_ne!(out.status.code(), Some(101), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn tetmesh_output_is_byte_identical_run_to_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    for i in 0..2 {
        let out_path = dir.path().join(format!("run{i}.vtu"));
        let out = hmorph(&["tetmesh", &fixture("cube_cyls.obj"), "-o", out_path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        bytes.push(std::fs::read(&out_path).unwrap());
    }
    assert!(bytes[0] == bytes[1], "two runs on the same input differ");
}

#[test]
fn mesh_forms_hexes_and_reports_them_like_table_2() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["penta.obj", "cube.obj"] {
        let out_path = dir.path().join(name.replace(".obj", ".vtu"));
        let report_path = dir.path().join(name.replace(".obj", ".json"));
        let out = hmorph(&[
            "mesh",
            &fixture(name),
            "-o",
            out_path.to_str().unwrap(),
            "--report",
            report_path.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report_path).unwrap()).unwrap();
        // The report's counts are the written mesh's, as `quality` reads it back.
        let q = json(&hmorph(&["quality", "--json", out_path.to_str().unwrap()]));
        assert_eq!(q["kinds"]["hex"]["count"], r["kinds"]["hex"]["count"], "{name}");
        let kept = r["front"]["hexes"].as_u64().unwrap() - r["pyramids"]["hexes_dissolved"].as_u64().unwrap();
        assert_eq!(
            kept,
            r["kinds"]["hex"]["count"].as_u64().unwrap(),
            "{name}: every hex formed and kept is in the mesh"
        );
        assert_eq!(r["pyramids"]["quads_left"], 0, "{name}: the mesh conforms");
        assert!(r["kinds"]["hex"]["min_sj"].as_f64().unwrap() > 0.0, "{name}");
        let shares: f64 =
            ["hex", "pyramid", "tet"].iter().filter_map(|k| r["kinds"][k]["share_volume_pct"].as_f64()).sum();
        assert!((shares - 100.0).abs() < 1e-9, "{name}: shares {shares}");
        let (v, want) = (q["volume"].as_f64().unwrap(), r["enclosed_volume"].as_f64().unwrap());
        assert!((v - want).abs() <= 1e-9 * want, "{name}: volume {v} vs {want}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("hex") && stdout.contains("% volume"), "{name}: {stdout}");
    }
    // A bad surface: one line, exit 1, neither mesh nor report written.
    let bad = dir.path().join("open.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
    let (out_path, report_path) = (dir.path().join("open.vtu"), dir.path().join("open.json"));
    let out = hmorph(&[
        "mesh",
        bad.to_str().unwrap(),
        "-o",
        out_path.to_str().unwrap(),
        "--report",
        report_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("open.obj"), "{stderr}");
    assert!(!out_path.exists() && !report_path.exists());
}

#[test]
fn mesh_output_is_byte_identical_run_to_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    for i in 0..2 {
        let out_path = dir.path().join(format!("run{i}.vtu"));
        let out = hmorph(&["mesh", &fixture("penta.obj"), "-o", out_path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        bytes.push(std::fs::read(&out_path).unwrap());
    }
    assert!(bytes[0] == bytes[1], "two runs on the same input differ");
}

#[test]
fn diagonals_bring_cube_cyls_warped_quads_into_agreement() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("cube_cyls_d.obj");
    let r = json(&hmorph(&["diagonals", &fixture("cube_cyls.obj"), "-o", out_path.to_str().unwrap(), "--json"]));
    // Counted independently by tools/input_parity.py on the fixture: 327 warped quads, 622
    // edges between two of them, 317 of which disagree.
    assert_eq!((r["warped_quads"].as_u64(), r["warped_edges"].as_u64()), (Some(327), Some(622)));
    assert_eq!(r["disagreeing_before"], 317);
    assert_eq!(r["disagreeing_after"], 0, "the bores' warped quads form a two-colourable patch");
    let before = hmorph_io::read_surface(Path::new(&fixture("cube_cyls.obj"))).unwrap();
    let after = hmorph_io::read_surface(&out_path).unwrap();
    // The reader numbers nodes by first use, so faces are compared by their nodes' positions.
    let key = |p: hmorph_topo::DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    let at = |s: &hmorph_topo::surface::SurfaceMesh| {
        let mut pts: Vec<[u64; 3]> = s.points.iter().map(|&p| key(p)).collect();
        pts.sort_unstable();
        pts
    };
    assert_eq!(at(&after), at(&before), "no node moves");
    assert_eq!(after.faces.len(), before.faces.len());
    let mut turned = 0;
    for (a, b) in after.faces.iter().zip(&before.faces) {
        let x: Vec<[u64; 3]> = a.nodes().iter().map(|&i| key(after.points[i as usize])).collect();
        let y: Vec<[u64; 3]> = b.nodes().iter().map(|&i| key(before.points[i as usize])).collect();
        let k = (0..y.len()).find(|&k| (0..y.len()).all(|i| x[i] == y[(i + k) % y.len()]));
        assert!(matches!(k, Some(0) | Some(1)), "the same quad, from its first or second node");
        turned += usize::from(k == Some(1));
    }
    assert_eq!(r["turned_quads"].as_u64(), Some(turned as u64));
    // `check` counts them too, and measures the turned surface's volume on its own: the one
    // reported.
    let given = json(&hmorph(&["check", "--json", &fixture("cube_cyls.obj")]));
    assert_eq!((given["warped_quads"].as_u64(), given["warped_edges_disagreeing"].as_u64()), (Some(327), Some(317)));
    let checked = json(&hmorph(&["check", "--json", out_path.to_str().unwrap()]));
    assert_eq!((checked["warped_quads"].as_u64(), checked["warped_edges_disagreeing"].as_u64()), (Some(327), Some(0)));
    let v = checked["enclosed_volume"].as_f64().unwrap();
    let want = r["volume_after"].as_f64().unwrap();
    assert!((v - want).abs() <= 1e-12 * want, "{v} vs {want}");
    assert!((want - r["volume_before"].as_f64().unwrap()).abs() > 1e-4, "the turned slivers change it");
    // `mesh` reports them too: the twisted prism's six edges between warped quads all disagree
    // (tools/input_parity.py), and none once turned.
    let twisted = dir.path().join("twisted.obj");
    assert!(hmorph(&["generate", "twisted", "-o", twisted.to_str().unwrap()]).status.success());
    let turned = dir.path().join("twisted_d.obj");
    assert!(hmorph(&["diagonals", twisted.to_str().unwrap(), "-o", turned.to_str().unwrap()]).status.success());
    for (surface, want) in [(&twisted, 6), (&turned, 0)] {
        let report = dir.path().join("twisted.json");
        let vtu = dir.path().join("twisted.vtu");
        let (s, v, r) = (surface.to_str().unwrap(), vtu.to_str().unwrap(), report.to_str().unwrap());
        let out = hmorph(&["mesh", s, "-o", v, "--report", r, "--stop-after", "tetmesh", "-q"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
        assert_eq!(summary["warped_edges_disagreeing"], want, "{s}");
    }
    // A surface `mesh` refuses is refused here too, and nothing is written.
    let bad = dir.path().join("open.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let bad_out = dir.path().join("open_d.obj");
    let out = hmorph(&["diagonals", bad.to_str().unwrap(), "-o", bad_out.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
    assert!(!bad_out.exists());
}
