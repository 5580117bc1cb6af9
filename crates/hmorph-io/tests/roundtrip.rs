//! Write -> read round trips for every format, the MSH boundary, atomic writes and error texts.

use hmorph_io::*;
use hmorph_topo::geom::orient3d;
use hmorph_topo::{Cell, DVec3, Face, SurfaceMesh, VolumeMesh};
use std::path::Path;

/// Two hexes, a pyramid on the first and a tet, all positively oriented, with coordinates that
/// have long decimal expansions (so that only exact formatting round-trips them).
fn volume() -> VolumeMesh {
    let s = 0.1 + 0.2; // 0.30000000000000004
    let mut p: Vec<DVec3> = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
        [2.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [2.0, 1.0, 1.0],
        [2.0, 0.0, 1.0],
        [0.5, 0.5, 1.7],
        [0.5, 0.5, -1.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a) * s)
    .collect();
    p[12].x = std::f64::consts::PI / 10.0;
    p[13].y = 1e-300;
    VolumeMesh {
        points: p,
        cells: vec![
            Cell::Hex([0, 1, 2, 3, 4, 5, 6, 7]),
            Cell::Pyramid([4, 5, 6, 7, 12]),
            Cell::Hex([1, 8, 9, 2, 5, 11, 10, 6]),
            Cell::Tet([0, 2, 1, 13]),
        ],
        levels: Some(vec![0, -1, 3, -1]),
    }
}

fn surface() -> SurfaceMesh {
    SurfaceMesh {
        points: vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0 / 3.0, 0.0, 0.0),
            DVec3::new(1.0 / 3.0, 2.0 / 7.0, 0.0),
            DVec3::new(0.0, 2.0 / 7.0, 0.0),
            DVec3::new(0.1, 0.1, -1e17),
        ],
        faces: vec![
            Face::Quad([0, 1, 2, 3]),
            Face::Tri([0, 4, 1]),
            Face::Tri([1, 4, 2]),
            Face::Tri([2, 4, 3]),
            Face::Tri([3, 4, 0]),
        ],
    }
}

fn cell_data() -> Vec<CellData> {
    vec![
        CellData { name: "quality".into(), values: CellValues::Float(vec![0.5, 1.0 / 3.0, 1.0, -0.25]) },
        CellData { name: "id".into(), values: CellValues::Int(vec![7, 8, 9, 10]) },
    ]
}

#[test]
fn volume_round_trips_exactly_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let m = volume();
    for ext in ["vtu", "msh", "vtk"] {
        let path = dir.path().join(format!("v.{ext}"));
        write_volume(&path, &m, &cell_data()).unwrap();
        let r = read_volume(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.points, m.points, "{ext}: points are bit-exact");
        assert_eq!(r.cells, m.cells, "{ext}: cells in input order");
        // MSH carries no cell data; VTU and VTK carry `level`.
        let levels = if ext == "msh" { None } else { m.levels.clone() };
        assert_eq!(r.levels, levels, "{ext}: levels");
    }
}

#[test]
fn vtu_inline_base64_round_trips() {
    let m = volume();
    let mut buf = Vec::new();
    write_vtu_volume(&mut buf, &m, &[], VtuEncoding::InlineBase64).unwrap();
    assert!(!buf.windows(13).any(|w| w == b"<AppendedData"));
    let r = read_vtu_volume(&buf).unwrap();
    assert_eq!(r, m);
}

#[test]
fn surface_round_trips_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let s = surface();
    for ext in ["obj", "msh", "vtk", "vtu"] {
        let path = dir.path().join(format!("s.{ext}"));
        write_surface(&path, &s).unwrap();
        let r = read_surface(&path).unwrap_or_else(|e| panic!("{e}"));
        // OBJ (tobj) numbers points by first use; compare faces by their coordinates.
        assert_eq!(r.faces.len(), s.faces.len(), "{ext}");
        for (fr, fs) in r.faces.iter().zip(&s.faces) {
            let cr: Vec<DVec3> = fr.nodes().iter().map(|&v| r.points[v as usize]).collect();
            let cs: Vec<DVec3> = fs.nodes().iter().map(|&v| s.points[v as usize]).collect();
            assert_eq!(cr, cs, "{ext}: face coordinates are bit-exact");
        }
        if ext != "obj" {
            assert_eq!(r, s, "{ext}");
        }
    }
}

#[test]
fn obj_output_is_one_based_v_and_f_lines() {
    let mut buf = Vec::new();
    write_obj(&mut buf, &surface()).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.contains("\nv 0.3333333333333333 0.2857142857142857 0.0\n"), "{text}");
    assert!(text.contains("\nf 1 2 3 4\n"), "{text}");
    assert!(text.contains("\nf 1 5 2\n"), "{text}");
}

#[test]
fn obj_fixture_reads_as_closed_quads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/cube_cyls.obj");
    let s = read_surface(&path).unwrap();
    let n_f = std::fs::read_to_string(&path).unwrap().lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(s.faces.len(), n_f);
    // Every edge of a closed surface is used exactly twice.
    let mut edges = std::collections::BTreeMap::new();
    for f in &s.faces {
        let n = f.nodes();
        for i in 0..n.len() {
            let (a, b) = (n[i], n[(i + 1) % n.len()]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    assert!(edges.values().all(|&c| c == 2));
}

#[test]
fn msh_boundary_is_the_outward_faces_of_single_cells() {
    let m = volume();
    let b = boundary_faces(&m.cells);
    // 2 hexes sharing a quad (10 quads left), a pyramid on hex 0's top (its 4 triangles; the
    // shared quad goes), a tet under hex 0's bottom (its face (0,2,1) is a triangle that matches
    // no quad, so all 4 of its faces and the bottom quad stay).
    let quads = b.iter().filter(|f| matches!(f, Face::Quad(_))).count();
    let tris = b.len() - quads;
    assert_eq!((quads, tris), (9, 8));
    // Outward: the cell centroid lies on the inner side of each of its boundary faces.
    for c in &m.cells {
        let centre = c.nodes().iter().map(|&v| m.points[v as usize]).sum::<DVec3>() / c.nodes().len() as f64;
        for f in hmorph_io::faces::cell_faces(c) {
            let p: Vec<DVec3> = f.nodes().iter().map(|&v| m.points[v as usize]).collect();
            assert!(orient3d(p[0], p[1], p[2], centre) < 0.0, "{f:?} of {c:?}");
        }
    }
    // read_surface of the written MSH gives exactly these faces, in order.
    let mut buf = Vec::new();
    write_msh_volume(&mut buf, &m).unwrap();
    let s = read_msh_surface(&buf).unwrap();
    let coords = |pts: &[DVec3], f: &Face| -> Vec<DVec3> { f.nodes().iter().map(|&v| pts[v as usize]).collect() };
    assert_eq!(s.faces.len(), b.len());
    for (fs, fb) in s.faces.iter().zip(&b) {
        assert_eq!(coords(&s.points, fs), coords(&m.points, fb));
    }
}

#[test]
fn msh_writer_follows_the_41_layout() {
    let mut buf = Vec::new();
    write_msh_volume(&mut buf, &volume()).unwrap();
    let t = String::from_utf8(buf.clone()).unwrap();
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(&lines[..3], &["$MeshFormat", "4.1 0 8", "$EndMeshFormat"]);
    assert!(t.contains("$PhysicalNames\n2\n2 2 \"boundary\"\n3 1 \"volume\"\n$EndPhysicalNames"));
    assert!(t.contains("$Entities\n0 0 1 1\n1 "));
    // 17 boundary faces (tri and quad blocks) + 4 cells (hex, pyramid, tet blocks): 5 blocks,
    // tags 1..21 in input order.
    assert!(t.contains("$Elements\n5 21 1 21\n2 1 2 8\n5 5 6 13\n"), "{t}");
    assert!(t.contains("\n3 1 5 2\n18 1 2 3 4 5 6 7 8\n20 2 9 10 3 6 12 11 7\n"), "{t}");
    // Deterministic output.
    let mut again = Vec::new();
    write_msh_volume(&mut again, &volume()).unwrap();
    assert_eq!(buf, again);
}

#[test]
fn failing_write_leaves_no_file_and_keeps_an_old_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut bad = volume();
    bad.cells.push(Cell::Tet([0, 1, 2, 99]));
    for ext in ["vtu", "msh", "vtk"] {
        let path = dir.path().join(format!("bad.{ext}"));
        let e = write_volume(&path, &bad, &[]).unwrap_err().to_string();
        assert!(e.contains("uses point 99"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "{ext}: nothing left");
    }
    // Wrong cell-data length: an existing file stays as it was.
    let path = dir.path().join("keep.vtu");
    std::fs::write(&path, b"old").unwrap();
    let short = [CellData { name: "x".into(), values: CellValues::Int(vec![1]) }];
    let e = write_volume(&path, &volume(), &short).unwrap_err().to_string();
    assert!(e.contains("has 1 values for 4 cells"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // A missing directory.
    let e = write_volume(&dir.path().join("no/such/v.vtu"), &volume(), &[]).unwrap_err().to_string();
    assert!(e.contains("cannot write"), "{e}");
}

#[test]
fn error_messages_name_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let e = read_surface(&p("y.foo")).unwrap_err().to_string();
    assert!(e.ends_with("y.foo: unknown file extension '.foo' (expected .obj, .msh, .vtk, .vtu, .gltf, .glb)"), "{e}");
    let e = read_surface(&p("z.obj")).unwrap_err().to_string();
    assert!(e.ends_with("z.obj: cannot read: No such file or directory"), "{e}");
    std::fs::write(p("e.vtu"), b"").unwrap();
    assert!(read_volume(&p("e.vtu")).unwrap_err().to_string().ends_with("e.vtu: empty file"));
    std::fs::write(p("x.msh"), b"$MeshFormat\n3.0 0 8\n$EndMeshFormat\n").unwrap();
    let e = read_volume(&p("x.msh")).unwrap_err().to_string();
    assert!(e.ends_with("x.msh: line 2: unsupported MSH version 3.0 (supported: 2.2, 4.1)"), "{e}");
    std::fs::write(p("cube.obj"), b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# c\nf 1 2 3\nf 1 2\n").unwrap();
    let e = read_surface(&p("cube.obj")).unwrap_err().to_string();
    assert!(e.ends_with("cube.obj: line 7: face has 2 vertices (at least 3 needed)"), "{e}");
    assert_eq!(e.lines().count(), 1);
}

fn obj_err(text: &str) -> String {
    read_obj(text.as_bytes()).unwrap_err().to_string()
}

#[test]
fn obj_errors_carry_line_numbers() {
    let v = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 2 2 0\n";
    assert_eq!(
        obj_err(&format!("{v}f 1 2 3 4 5\n")),
        "line 6: face 1 has 5 vertices (only triangles and quads are supported)"
    );
    assert_eq!(obj_err(&format!("{v}f 1 2 9\n")), "line 6: vertex index 9 out of range (the file has 5 vertices)");
    assert_eq!(
        obj_err(&format!("{v}f 1 2 -9\n")),
        "line 6: relative vertex index -9 reaches before the first of 5 defined so far"
    );
    assert_eq!(obj_err(&format!("{v}f 0 1 2\n")), "line 6: face index 0 (OBJ indices start at 1)");
    assert_eq!(obj_err("v 0 0\nf 1 1 1\n"), "line 1: vertex has 2 numbers (expected x y z, optionally w or r g b)");
    assert_eq!(obj_err("v 0 nan 0\nf 1 1 1\n"), "line 1: vertex has a non-finite coordinate");
    assert_eq!(obj_err("v 0 inf 0\nf 1 1 1\n"), "line 1: vertex has a non-finite coordinate");
    assert_eq!(obj_err("v 0 x 0\nf 1 1 1\n"), "line 1: vertex coordinate 'x' is not a number");
    assert_eq!(obj_err(v), "no faces (no 'f' lines)");
    assert_eq!(obj_err("v 0 0 0\n\u{0}\u{1}\nf 1 1 \u{ff}"), "line 3: face index '\u{ff}' is not an integer");
    let e = read_obj(b"v 0 0 0\n\x80\n").unwrap_err().to_string();
    assert!(e.starts_with("line 2: not text"), "{e}");
    assert_eq!(obj_err("  \n"), "empty file");
    // Relative indices and v/vt/vn forms are accepted.
    let s = read_obj(format!("{v}vt 0 0\nvn 0 0 1\nf -3/1/1 -2/1/1 -1//1\n").as_bytes()).unwrap();
    assert_eq!(s.faces.len(), 1);
    assert_eq!(s.points, vec![DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(2.0, 2.0, 0.0)]);
}

#[test]
fn msh_errors() {
    let head = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
    let nodes = "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n";
    let e = |s: &str| read_msh_surface(s.as_bytes()).unwrap_err().to_string();
    assert_eq!(
        e(&format!("{head}{nodes}$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 7\n$EndElements\n")),
        "element 1 uses undefined node 7"
    );
    assert_eq!(
        e(&format!("{head}{nodes}$Elements\n1 1 1 1\n2 1 2 1\n1 1 2\n$EndElements\n")),
        "line 17: element line ends before a node"
    );
    assert_eq!(e(&format!("{head}{nodes}")), "no $Elements section");
    assert_eq!(
        e(&format!("{head}{nodes}$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n")),
        "line 18: unexpected end of file, expected $EndElements"
    );
    assert_eq!(
        e("$MeshFormat\n4.1 1 8\n\0\0\0\x01\n$EndMeshFormat\n"),
        "big-endian binary MSH is not supported (only little-endian)"
    );
    assert_eq!(e("hello\n"), "line 1: expected a section like $Nodes, found 'hello'");
    let bad = nodes.replace("0 1 0\n$End", "0 nan 0\n$End");
    assert_eq!(e(&format!("{head}{bad}")), "line 12: non-finite y coordinate (NaN)");
}

#[test]
fn glb_and_gltf_read_with_node_transforms() {
    // One triangle, translated by (10, 0, 0) and mirrored in x (det < 0): winding is reversed.
    let pos: Vec<u8> = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let json = |uri: &str| {
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
            "nodes":[{{"translation":[10,0,0],"children":[1]}},{{"mesh":0,"scale":[-1,1,1]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}],
            "bufferViews":[{{"buffer":0,"byteLength":36}}],
            "buffers":[{{"byteLength":36{uri}}}]}}"#
        )
    };
    use base64::Engine;
    let b64 = base64::engine::general_purpose::STANDARD.encode(&pos);
    let gltf_text = json(&format!(r#","uri":"data:application/octet-stream;base64,{b64}""#));
    let s = read_gltf(gltf_text.as_bytes(), None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.points, vec![DVec3::new(10.0, 0.0, 0.0), DVec3::new(9.0, 0.0, 0.0), DVec3::new(10.0, 1.0, 0.0)]);
    assert_eq!(s.faces, vec![Face::Tri([0, 2, 1])]);

    // The same as GLB, with the buffer in the binary chunk.
    let mut j = json("").into_bytes();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((12 + 8 + j.len() + 8 + pos.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(j.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&j);
    glb.extend_from_slice(&(pos.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&pos);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.glb");
    std::fs::write(&path, &glb).unwrap();
    assert_eq!(read_surface(&path).unwrap(), s);

    // Other primitive modes are refused.
    let lines = gltf_text.replace(r#""attributes""#, r#""mode":1,"attributes""#);
    let e = read_gltf(lines.as_bytes(), None).unwrap_err().to_string();
    assert!(e.contains("only Triangles"), "{e}");
}
