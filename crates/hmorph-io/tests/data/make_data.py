"""Reference files for hmorph-io's reader tests, written by meshio and by VTK itself.

Run with the check venv:  /root/.venvs/check/bin/python crates/hmorph-io/tests/data/make_data.py
The meshes here must match `vol_expected()` / `surf_expected()` in tests/reference.rs.
"""
import os
import numpy as np
import meshio
import vtk
from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray

HERE = os.path.dirname(os.path.abspath(__file__))

# Volume: two hexes side by side, a pyramid on top of the first, a tet beside them.
# Coordinates with non-trivial binary fractions test exact float64 transport.
VOL_POINTS = np.array([
    [0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1],
    [2, 0, 0], [2, 1, 0], [2, 1, 1], [2, 0, 1],
    [0.5, 0.5, 1.7], [3.1, 0.1, 0.3],
], dtype=np.float64)
VOL_POINTS[1, 0] = 1.0 / 3.0 + 0.6666666666666666  # not exactly representable in float32
HEX = [[0, 1, 2, 3, 4, 5, 6, 7], [1, 8, 9, 2, 5, 11, 10, 6]]
PYR = [[4, 5, 6, 7, 12]]
TET = [[8, 13, 9, 11]]
LEVEL_HEX = [0, 1]
LEVEL_PYR = [-1]
LEVEL_TET = [-1]

# Surface: a unit cube, four quads and two quads split into triangles (outward).
SURF_POINTS = np.array([
    [0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1],
], dtype=np.float64)
SURF_QUADS = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
SURF_TRIS = [[0, 3, 2], [0, 2, 1], [4, 5, 6], [4, 6, 7]]


def vol_meshio(points_dtype=np.float64):
    return meshio.Mesh(
        VOL_POINTS.astype(points_dtype),
        [("hexahedron", np.array(HEX)), ("pyramid", np.array(PYR)), ("tetra", np.array(TET))],
        cell_data={"level": [np.array(LEVEL_HEX, dtype=np.int32),
                             np.array(LEVEL_PYR, dtype=np.int32),
                             np.array(LEVEL_TET, dtype=np.int32)]},
    )


def surf_meshio():
    return meshio.Mesh(SURF_POINTS, [("quad", np.array(SURF_QUADS)), ("triangle", np.array(SURF_TRIS))])


def out(name):
    return os.path.join(HERE, name)


def meshio_files():
    m = vol_meshio()
    meshio.write(out("vol_meshio_zlib.vtu"), m, binary=True, compression="zlib")
    meshio.write(out("vol_meshio_raw.vtu"), m, binary=True, compression=None)
    meshio.write(out("vol_meshio_ascii.vtu"), m, binary=False)
    meshio.write(out("vol_meshio_f32.vtu"), vol_meshio(np.float32), binary=True, compression="zlib")
    mg = meshio.Mesh(m.points, m.cells)  # gmsh writers want gmsh:* cell data only
    meshio.write(out("vol_meshio22_ascii.msh"), mg, file_format="gmsh22", binary=False)
    meshio.write(out("vol_meshio22_bin.msh"), mg, file_format="gmsh22", binary=True)
    # meshio's 4.1 writer needs each node's entity.
    mg.point_data["gmsh:dim_tags"] = np.tile([3, 1], (len(VOL_POINTS), 1))
    ones = [np.ones(len(c.data), dtype=int) for c in mg.cells]
    geo = [np.full(len(c.data), i + 1) for i, c in enumerate(mg.cells)]  # one entity per block
    mg.cell_data = {"gmsh:physical": ones, "gmsh:geometrical": geo}
    meshio.write(out("vol_meshio41_ascii.msh"), mg, file_format="gmsh", binary=False)
    meshio.write(out("vol_meshio41_bin.msh"), mg, file_format="gmsh", binary=True)
    s = surf_meshio()
    meshio.write(out("surf_meshio22_ascii.msh"), s, file_format="gmsh22", binary=False)
    s41 = surf_meshio()
    s41.point_data["gmsh:dim_tags"] = np.tile([2, 1], (len(SURF_POINTS), 1))
    ones = [np.ones(len(c.data), dtype=int) for c in s41.cells]
    geo = [np.full(len(c.data), i + 1) for i, c in enumerate(s41.cells)]
    s41.cell_data = {"gmsh:physical": ones, "gmsh:geometrical": geo}
    meshio.write(out("surf_meshio41_bin.msh"), s41, file_format="gmsh", binary=True)
    meshio.write(out("surf_meshio_zlib.vtu"), s, binary=True, compression="zlib")


def vtk_grid():
    g = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_to_vtk(VOL_POINTS, deep=True))
    g.SetPoints(pts)
    for cells, t in [(HEX, vtk.VTK_HEXAHEDRON), (PYR, vtk.VTK_PYRAMID), (TET, vtk.VTK_TETRA)]:
        for c in cells:
            ids = vtk.vtkIdList()
            for v in c:
                ids.InsertNextId(v)
            g.InsertNextCell(t, ids)
    lv = numpy_to_vtk(np.array(LEVEL_HEX + LEVEL_PYR + LEVEL_TET, dtype=np.int32), deep=True)
    lv.SetName("level")
    g.GetCellData().AddArray(lv)
    return g


def vtk_xml(name, mode, encode=False, zlib=True, header64=True):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetFileName(out(name))
    w.SetInputData(vtk_grid())
    getattr(w, "SetDataModeTo" + mode)()
    if mode == "Appended":
        w.SetEncodeAppendedData(1 if encode else 0)
    if zlib:
        w.SetCompressorTypeToZLib()
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    assert w.Write() == 1


def vtk_files():
    vtk_xml("vol_vtk_appended_raw_zlib.vtu", "Appended", encode=False, zlib=True)
    vtk_xml("vol_vtk_appended_b64_zlib_u32.vtu", "Appended", encode=True, zlib=True, header64=False)
    vtk_xml("vol_vtk_appended_raw_none_u32.vtu", "Appended", encode=False, zlib=False, header64=False)
    vtk_xml("vol_vtk_appended_b64_none.vtu", "Appended", encode=True, zlib=False)
    vtk_xml("vol_vtk_binary_zlib.vtu", "Binary", zlib=True)
    vtk_xml("vol_vtk_binary_none_u32.vtu", "Binary", zlib=False, header64=False)
    vtk_xml("vol_vtk_ascii.vtu", "Ascii", zlib=False)
    for version, tag in [(51, "51"), (42, "42")]:
        for binary in [False, True]:
            w = vtk.vtkUnstructuredGridWriter()
            w.SetFileName(out(f"vol_vtk{tag}_{'bin' if binary else 'ascii'}.vtk"))
            w.SetInputData(vtk_grid())
            w.SetFileVersion(version)
            if binary:
                w.SetFileTypeToBinary()
            else:
                w.SetFileTypeToASCII()
            assert w.Write() == 1
    # POLYDATA surface.
    pd = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToFloat()  # float32 points: exact here since the cube's coordinates are 0/1
    pts.SetData(numpy_to_vtk(SURF_POINTS.astype(np.float32), deep=True))
    pd.SetPoints(pts)
    polys = vtk.vtkCellArray()
    for f in SURF_QUADS + SURF_TRIS:
        polys.InsertNextCell(len(f), f)
    pd.SetPolys(polys)
    for binary in [False, True]:
        w = vtk.vtkPolyDataWriter()
        w.SetFileName(out(f"surf_vtk_polydata_{'bin' if binary else 'ascii'}.vtk"))
        w.SetInputData(pd)
        if binary:
            w.SetFileTypeToBinary()
        assert w.Write() == 1


def hand_files():
    # MSH 4.1 with sparse, shuffled node tags, a parametric node block, points and lines to skip.
    with open(out("surf_sparse41.msh"), "w") as f:
        f.write("""$MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
2 4 10 40
0 1 0 1
40
0 0 0
2 1 1 3
30
20
10
1 0 0 0.5 0.5
1 1 0 0.5 0.5
0 1 0 0.5 0.5
$EndNodes
$Elements
3 4 1 9
0 1 15 1
9 40
1 1 1 1
8 40 30
2 1 3 1
5 40 30 20 10
$EndElements
""")
    # MSH 2.2 with sparse node tags and physical/elementary tags.
    with open(out("surf_sparse22.msh"), "w") as f:
        f.write("""$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
2 7 "skin"
$EndPhysicalNames
$Nodes
4
100 0 0 0
7 1 0 0
55 1 1 0
3 0 1 0
$EndNodes
$Elements
3
1 15 2 0 1 100
2 2 2 7 1 100 7 55
3 2 2 7 1 100 55 3
$EndElements
""")


if __name__ == "__main__":
    meshio_files()
    vtk_files()
    hand_files()
