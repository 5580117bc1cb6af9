//! No bytes make a reader panic: truncated prefixes of valid files and random garbage, fed to
//! every reader, give errors.

use hmorph_io::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

fn data(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A reader under test: does it accept the bytes?
type Reader = Box<dyn Fn(&[u8]) -> bool>;

/// Runs every reader on `bytes`; returns how many accepted it, failing on any panic.
fn all_readers(bytes: &[u8], label: &str) -> usize {
    let readers: [(&str, Reader); 8] = [
        ("obj", Box::new(|b| read_obj(b).is_ok())),
        ("msh surface", Box::new(|b| read_msh_surface(b).is_ok())),
        ("msh volume", Box::new(|b| read_msh_volume(b).is_ok())),
        ("vtk surface", Box::new(|b| read_vtk_surface(b).is_ok())),
        ("vtk volume", Box::new(|b| read_vtk_volume(b).is_ok())),
        ("vtu surface", Box::new(|b| read_vtu_surface(b).is_ok())),
        ("vtu volume", Box::new(|b| read_vtu_volume(b).is_ok())),
        ("gltf", Box::new(|b| read_gltf(b, None).is_ok())),
    ];
    let mut ok = 0;
    for (name, r) in &readers {
        match catch_unwind(AssertUnwindSafe(|| r(bytes))) {
            Ok(true) => ok += 1,
            Ok(false) => {}
            Err(_) => panic!("{name} reader panicked on {label} ({} bytes)", bytes.len()),
        }
    }
    ok
}

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
}

fn written_files() -> Vec<(String, Vec<u8>)> {
    use hmorph_topo::{Cell, DVec3, VolumeMesh};
    let m = VolumeMesh {
        points: (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64)).collect(),
        cells: vec![Cell::Hex([0, 1, 3, 2, 4, 5, 7, 6])],
        levels: Some(vec![0]),
    };
    let mut out = Vec::new();
    let mut b = Vec::new();
    write_vtu_volume(&mut b, &m, &[], VtuEncoding::AppendedRaw).unwrap();
    out.push(("own raw.vtu".to_string(), b));
    let mut b = Vec::new();
    write_vtu_volume(&mut b, &m, &[], VtuEncoding::InlineBase64).unwrap();
    out.push(("own b64.vtu".to_string(), b));
    let mut b = Vec::new();
    write_msh_volume(&mut b, &m).unwrap();
    out.push(("own.msh".to_string(), b));
    let mut b = Vec::new();
    write_vtk_volume(&mut b, &m, &[]).unwrap();
    out.push(("own.vtk".to_string(), b));
    out
}

#[test]
fn truncated_files_are_errors_not_panics() {
    let mut files: Vec<(String, Vec<u8>)> = [
        "vol_meshio_zlib.vtu",
        "vol_vtk_appended_raw_zlib.vtu",
        "vol_vtk_appended_b64_zlib_u32.vtu",
        "vol_vtk_binary_none_u32.vtu",
        "vol_meshio22_bin.msh",
        "vol_meshio41_bin.msh",
        "vol_meshio41_ascii.msh",
        "surf_meshio41_bin.msh",
        "vol_vtk51_bin.vtk",
        "vol_vtk42_bin.vtk",
        "surf_vtk_polydata_bin.vtk",
    ]
    .iter()
    .map(|n| (n.to_string(), data(n)))
    .collect();
    files.extend(written_files());
    for (name, bytes) in &files {
        assert!(all_readers(bytes, name) >= 1, "{name} reads whole");
        // Binary and end-marked formats: every prefix that loses real content must fail. (Legacy
        // VTK ends in optional CELL_DATA, so its prefixes are only required not to panic.)
        let legacy = name.ends_with(".vtk");
        let end = bytes.trim_ascii_end().len();
        let step = (end / 300).max(1);
        for cut in (0..end).step_by(step) {
            let ok = all_readers(&bytes[..cut], name);
            if !legacy {
                assert_eq!(ok, 0, "{name} cut at {cut} of {end} was accepted");
            }
        }
    }
}

#[test]
fn legacy_vtk_prefixes_before_the_cell_types_end_fail() {
    for name in ["vol_vtk51_bin.vtk", "vol_vtk42_bin.vtk", "vol_vtk51_ascii.vtk"] {
        let bytes = data(name);
        let end = bytes.windows(9).position(|w| w == b"CELL_DATA").unwrap();
        // Up to the last CELL_TYPES value (the final byte of the block may be a whitespace).
        let types = bytes.windows(10).position(|w| w == b"CELL_TYPES").unwrap();
        for cut in (0..types + 12).chain(types + 12..end.saturating_sub(3)) {
            assert_eq!(all_readers(&bytes[..cut], name), 0, "{name} cut at {cut}");
        }
    }
}

#[test]
fn random_garbage_is_rejected() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let prefixes: [&[u8]; 8] = [
        b"",
        b"v 0 0 0\nf ",
        b"$MeshFormat\n4.1 1 8\n\x01\0\0\0\n$EndMeshFormat\n$Nodes\n",
        b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Elements\n",
        b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n",
        b"<VTKFile type=\"UnstructuredGrid\" compressor=\"vtkZLibDataCompressor\"><UnstructuredGrid><Piece NumberOfPoints=\"2\" NumberOfCells=\"1\"><Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">",
        b"glTF\x02\0\0\0",
        b"{\"asset\":{\"version\":\"2.0\"},\"meshes\":[",
    ];
    for round in 0..400 {
        let len = (rng.next() % 600) as usize;
        let mut bytes = prefixes[round % prefixes.len()].to_vec();
        let text = round % 3 == 0;
        for _ in 0..len {
            let r = rng.next();
            bytes.push(if text { b" 0123456789.-e\nvf/$<>\"="[(r % 23) as usize] } else { r as u8 });
        }
        if round % 5 == 0 {
            bytes.extend_from_slice(b"\n</VTKFile>");
        }
        assert_eq!(all_readers(&bytes, &format!("garbage round {round}")), 0, "round {round}");
    }
}
