//! Reading files written by meshio and by VTK itself (tests/data, made by make_data.py).

use hmorph_io::{read_surface, read_volume};
use hmorph_topo::{Cell, DVec3, Face, SurfaceMesh, VolumeMesh};
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// The volume of make_data.py (VOL_POINTS, HEX, PYR, TET).
fn vol_expected() -> VolumeMesh {
    let mut p = vec![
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
        [3.1, 0.1, 0.3],
    ];
    p[1][0] = 1.0 / 3.0 + 0.6666666666666666;
    VolumeMesh {
        points: p.iter().map(|a| DVec3::from_array(*a)).collect(),
        cells: vec![
            Cell::Hex([0, 1, 2, 3, 4, 5, 6, 7]),
            Cell::Hex([1, 8, 9, 2, 5, 11, 10, 6]),
            Cell::Pyramid([4, 5, 6, 7, 12]),
            Cell::Tet([8, 13, 9, 11]),
        ],
        levels: None,
    }
}

fn surf_points() -> Vec<DVec3> {
    [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a))
    .collect()
}

fn surf_expected() -> SurfaceMesh {
    SurfaceMesh {
        points: surf_points(),
        faces: vec![
            Face::Quad([0, 1, 5, 4]),
            Face::Quad([1, 2, 6, 5]),
            Face::Quad([2, 3, 7, 6]),
            Face::Quad([3, 0, 4, 7]),
            Face::Tri([0, 3, 2]),
            Face::Tri([0, 2, 1]),
            Face::Tri([4, 5, 6]),
            Face::Tri([4, 6, 7]),
        ],
    }
}

/// Points equal within `tol` (0 for bit-exact files).
fn assert_points(got: &[DVec3], want: &[DVec3], tol: f64, file: &str) {
    assert_eq!(got.len(), want.len(), "{file}: point count");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        if tol == 0.0 {
            assert_eq!(g, w, "{file}: point {i}");
        } else {
            assert!((*g - *w).abs().max_element() <= tol, "{file}: point {i}: {g} vs {w}");
        }
    }
}

fn check_volume(name: &str, tol: f64, with_levels: bool) {
    let m = read_volume(&data(name)).unwrap_or_else(|e| panic!("{e}"));
    let want = vol_expected();
    assert_points(&m.points, &want.points, tol, name);
    assert_eq!(m.cells, want.cells, "{name}: cells");
    if with_levels {
        assert_eq!(m.levels, Some(vec![0, 1, -1, -1]), "{name}: levels");
    } else {
        assert_eq!(m.levels, None, "{name}: levels");
    }
}

#[test]
fn vtu_written_by_meshio() {
    check_volume("vol_meshio_zlib.vtu", 0.0, true);
    check_volume("vol_meshio_raw.vtu", 0.0, true);
    check_volume("vol_meshio_ascii.vtu", 0.0, true);
    // float32 points: within float32 rounding of the float64 originals.
    check_volume("vol_meshio_f32.vtu", 1e-6, true);
}

#[test]
fn vtu_written_by_vtk() {
    for f in [
        "vol_vtk_appended_raw_zlib.vtu",
        "vol_vtk_appended_b64_zlib_u32.vtu",
        "vol_vtk_appended_raw_none_u32.vtu",
        "vol_vtk_appended_b64_none.vtu",
        "vol_vtk_binary_zlib.vtu",
        "vol_vtk_binary_none_u32.vtu",
    ] {
        check_volume(f, 0.0, true);
    }
    // VTK's ASCII output prints a limited number of digits.
    check_volume("vol_vtk_ascii.vtu", 1e-9, true);
}

#[test]
fn vtk_legacy_written_by_vtk() {
    check_volume("vol_vtk51_bin.vtk", 0.0, true);
    check_volume("vol_vtk42_bin.vtk", 0.0, true);
    check_volume("vol_vtk51_ascii.vtk", 1e-9, true);
    check_volume("vol_vtk42_ascii.vtk", 1e-9, true);
}

#[test]
fn msh_written_by_meshio() {
    for f in ["vol_meshio22_ascii.msh", "vol_meshio22_bin.msh", "vol_meshio41_ascii.msh", "vol_meshio41_bin.msh"] {
        check_volume(f, 0.0, false);
    }
}

#[test]
fn surfaces_written_by_meshio_and_vtk() {
    let want = surf_expected();
    for f in [
        "surf_meshio22_ascii.msh",
        "surf_meshio41_bin.msh",
        "surf_meshio_zlib.vtu",
        "surf_vtk_polydata_ascii.vtk",
        "surf_vtk_polydata_bin.vtk",
    ] {
        let m = read_surface(&data(f)).unwrap_or_else(|e| panic!("{e}"));
        assert_points(&m.points, &want.points, 0.0, f);
        assert_eq!(m.faces, want.faces, "{f}: faces");
    }
}

#[test]
fn msh_sparse_tags_parametric_nodes_and_skipped_elements() {
    // Tags 40 30 20 10 map to indices 0..3 in order of appearance; point and line elements are
    // skipped; the parametric block's u v values are not taken for coordinates.
    let m = read_surface(&data("surf_sparse41.msh")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        m.points,
        vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0)
        ]
    );
    assert_eq!(m.faces, vec![Face::Quad([0, 1, 2, 3])]);

    let m = read_surface(&data("surf_sparse22.msh")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.points.len(), 4);
    assert_eq!(m.points[2], DVec3::new(1.0, 1.0, 0.0));
    assert_eq!(m.faces, vec![Face::Tri([0, 1, 2]), Face::Tri([0, 2, 3])]);
}

#[test]
fn surface_read_from_a_volume_file_is_rejected_with_a_reason() {
    let e = read_surface(&data("vol_vtk51_bin.vtk")).unwrap_err().to_string();
    assert!(e.contains("volume cell"), "{e}");
    // A volume MSH has no triangles or quads of its own.
    let e = read_surface(&data("vol_meshio41_ascii.msh")).unwrap_err().to_string();
    assert!(e.contains("no triangles or quads"), "{e}");
}
