#!/usr/bin/env python3
"""Reference values of Verdict element quality, computed with the installed VTK's vtkMeshQuality.

Run with the project's check environment (VTK, meshio, numpy):

    /root/.venvs/check/bin/python tools/verdict_reference.py

Writes, deterministically (fixed seed, no timestamps):

- crates/hmorph-topo/tests/data/verdict_reference.json: every element (kind, VTK-ordered
  coordinates written with repr() so they round-trip exactly) with the value VTK gives for each
  measure hmorph_topo::quality matches, plus the true dihedral angles computed here with numpy
  (VTK's tet "MinAngle" is not the minimum dihedral angle, see docs/quality.md);
- crates/hmorph-topo/tests/data/verdict_mixed.vtu: the elements whose scaled Jacobian VTK defines
  (not 1e30) as one mixed mesh of tets, pyramids and hexes (some inverted), written with meshio,
  with the per-kind count / min / mean scaled Jacobian that VTK computes on that file after reading
  it back, stored in the JSON under "mixed_vtu".

crates/hmorph-topo/tests/verdict.rs checks hmorph's implementation against the JSON; it does not
need Python.
"""

import json
import math
import os
import sys

import meshio
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "crates", "hmorph-topo", "tests", "data")
SEED = 20240611

VTK_TYPE = {"tet": vtk.VTK_TETRA, "pyramid": vtk.VTK_PYRAMID, "hex": vtk.VTK_HEXAHEDRON}
SETTER = {"tet": "Tet", "pyramid": "Pyramid", "hex": "Hex"}
MEASURES = {
    "tet": ["ScaledJacobian", "MinAngle", "RadiusRatio", "Volume"],
    "hex": ["ScaledJacobian", "Jacobian", "Volume"],
    "pyramid": ["ScaledJacobian", "Volume"],
}
MESHIO_TYPE = {"tet": "tetra", "pyramid": "pyramid", "hex": "hexahedron"}

UNIT_HEX = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)
IDEAL_PYRAMID = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, math.sqrt(0.5)]], dtype=float
)
REGULAR_TET = np.array(
    [[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0], [0.5, math.sqrt(3) / 6, math.sqrt(2.0 / 3.0)]],
    dtype=float,
)
RIGHT_TET = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)


def grid_of(kind, pts):
    ug = vtk.vtkUnstructuredGrid()
    p = vtk.vtkPoints()
    p.SetDataTypeToDouble()
    for x in pts:
        p.InsertNextPoint(float(x[0]), float(x[1]), float(x[2]))
    ug.SetPoints(p)
    ug.InsertNextCell(VTK_TYPE[kind], len(pts), list(range(len(pts))))
    return ug


def vtk_measure(kind, pts, measure):
    f = vtk.vtkMeshQuality()
    f.SetInputData(grid_of(kind, pts))
    getattr(f, "Set%sQualityMeasureTo%s" % (SETTER[kind], measure))()
    f.Update()
    v = float(vtk_to_numpy(f.GetOutput().GetCellData().GetArray("Quality"))[0])
    if not math.isfinite(v):
        sys.exit("VTK returned a non-finite %s %s for %r" % (kind, measure, pts.tolist()))
    return v


def dihedrals(p):
    """True dihedral angles (degrees) at the six edges, or None if a face has zero area."""
    out = []
    for i, j in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]:
        k, l = [m for m in range(4) if m not in (i, j)]
        e = p[j] - p[i]
        n1 = np.cross(e, p[k] - p[i])
        n2 = np.cross(e, p[l] - p[i])
        if not n1.any() or not n2.any():
            return None
        out.append(math.degrees(math.atan2(np.linalg.norm(np.cross(n1, n2)), n1.dot(n2))))
    return out


def faces_planar(kind, p):
    """Whether every quad face is planar (to rounding), so that all tet splits give one volume."""
    quads = {
        "hex": [(0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)],
        "pyramid": [(0, 1, 2, 3)],
        "tet": [],
    }[kind]
    scale = max(np.linalg.norm(p - p[0], axis=1).max(), 1e-300)
    for a, b, c, d in quads:
        vol = abs(np.cross(p[b] - p[a], p[c] - p[a]).dot(p[d] - p[a]))
        if vol > 1e-12 * scale**3:
            return False
    return True


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def place(rng, p, scale_range=(0.1, 10.0)):
    """A random rigid motion and uniform scale: keeps every scale-free measure."""
    s = math.exp(rng.uniform(math.log(scale_range[0]), math.log(scale_range[1])))
    return (p @ random_rotation(rng).T) * s + rng.uniform(-5, 5, size=3)


def mirror(kind, p):
    """The same element inverted: nodes reflected through the plane x = 0."""
    q = p.copy()
    q[:, 0] = -q[:, 0]
    return q


def elements(rng):
    out = []

    def add(kind, p, label):
        out.append((kind, np.asarray(p, dtype=float), label))

    # --- tets
    add("tet", REGULAR_TET, "regular")
    add("tet", RIGHT_TET, "right corner")
    add("tet", place(rng, REGULAR_TET), "regular, placed")
    for i in range(40):
        p = rng.normal(size=(4, 3))
        add("tet", p, "random %d" % i)  # either orientation
    for i in range(15):
        add("tet", place(rng, REGULAR_TET + rng.uniform(-0.3, 0.3, size=(4, 3))), "distorted %d" % i)
    for h in [1e-3, 1e-6, 1e-9, 1e-13]:
        add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, h]], "cap, height %g" % h)
        add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, h], [1, 1, -h]], "sliver, height %g" % h)
    add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], "flat")
    add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.25, 0.25, 0]], "flat, point inside")
    add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]], "collapsed edge")
    add("tet", [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 1]], "zero-area face")
    add("tet", [[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0]], "two coincident pairs")
    add("tet", [[0.5, 0.5, 0.5]] * 4, "all nodes coincident")
    add("tet", RIGHT_TET * 1e-16, "tiny (1e-16)")
    add("tet", RIGHT_TET * 1e-12, "small (1e-12)")
    add("tet", [[0, 0, 0], [1e-9, 0, 0], [0, 1, 0], [0, 0, 1]], "short edge 1e-9")
    add("tet", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 50]], "needle")
    for i in range(8):
        p = place(rng, REGULAR_TET + rng.uniform(-0.3, 0.3, size=(4, 3)))
        add("tet", mirror("tet", p), "inverted %d" % i)

    # --- hexes
    add("hex", UNIT_HEX, "unit cube")
    add("hex", UNIT_HEX * [2.0, 0.5, 3.0], "box")
    shear = np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    add("hex", UNIT_HEX @ shear.T, "sheared x += y/2")
    for i in range(8):
        a = np.eye(3) + rng.uniform(-0.4, 0.4, size=(3, 3))
        if np.linalg.det(a) <= 0.1:
            a = np.eye(3)
        add("hex", place(rng, UNIT_HEX @ a.T), "affine %d" % i)
    for i in range(30):
        add("hex", place(rng, UNIT_HEX + rng.uniform(-0.25, 0.25, size=(8, 3))), "distorted %d" % i)
    for i in range(6):
        add("hex", mirror("hex", place(rng, UNIT_HEX + rng.uniform(-0.2, 0.2, size=(8, 3)))), "inverted %d" % i)
    p = UNIT_HEX.copy()
    p[6] = [0.3, 0.3, 0.3]
    add("hex", p, "corner 6 pushed inside (locally inverted)")
    p = UNIT_HEX.copy()
    p[4:, 2] = 1e-7
    add("hex", p, "nearly flat, height 1e-7")
    p = UNIT_HEX.copy()
    p[4:, 2] = 0.0
    add("hex", p, "flat")
    p = UNIT_HEX.copy()
    p[1] = p[0]
    add("hex", p, "collapsed edge 0-1")
    for e in [1e-7, 5e-8]:
        p = UNIT_HEX.copy()
        p[1] = [e, 0, 0]
        add("hex", p, "short edge 0-1, %g" % e)
    add("hex", UNIT_HEX * 1e-16, "tiny (1e-16)")
    add("hex", UNIT_HEX * 1e-12, "small (1e-12)")
    p = UNIT_HEX.copy()
    p[6] = [1.0, 1.0, 1.8]
    p[4] = [0.0, 0.0, 0.4]
    add("hex", p, "warped top")

    # --- pyramids
    add("pyramid", IDEAL_PYRAMID, "ideal")
    add("pyramid", place(rng, IDEAL_PYRAMID), "ideal, placed")
    for h in [0.2, 0.5, 1.0, 2.0, 1e-6]:
        q = IDEAL_PYRAMID.copy()
        q[4, 2] = h
        add("pyramid", q, "apex height %g" % h)
    for i in range(25):
        add("pyramid", place(rng, IDEAL_PYRAMID + rng.uniform(-0.25, 0.25, size=(5, 3))), "distorted %d" % i)
    for i in range(4):
        add("pyramid", mirror("pyramid", place(rng, IDEAL_PYRAMID)), "inverted %d" % i)
    q = IDEAL_PYRAMID.copy()
    q[4] = [0.5, 0.5, 0.0]
    add("pyramid", q, "flat")
    q = IDEAL_PYRAMID.copy()
    q[4] = [1.7, 0.5, 0.3]
    add("pyramid", q, "apex outside the base")
    q = IDEAL_PYRAMID.copy()
    q[1] = q[0]
    add("pyramid", q, "collapsed base edge")
    add("pyramid", IDEAL_PYRAMID * 1e-16, "tiny (1e-16)")
    q = IDEAL_PYRAMID.copy()
    q[2, 2] = 0.3
    add("pyramid", q, "warped base")
    return out


def main():
    rng = np.random.default_rng(SEED)
    els = elements(rng)
    records = []
    for kind, p, label in els:
        rec = {
            "kind": kind,
            "label": label,
            "points": [[float(c) for c in x] for x in p],
            "planar_faces": faces_planar(kind, p),
            "vtk": {m: vtk_measure(kind, p, m) for m in MEASURES[kind]},
        }
        if kind == "tet":
            d = dihedrals(p)
            rec["dihedral_min_max"] = [min(d), max(d)] if d is not None else None
        records.append(rec)

    # The mixed mesh: every element whose VTK scaled Jacobian is defined, nodes not shared.
    points, blocks = [], {"tet": [], "pyramid": [], "hex": []}
    for rec in records:
        if abs(rec["vtk"]["ScaledJacobian"]) >= 1e30:
            continue
        base = len(points)
        points.extend(rec["points"])
        blocks[rec["kind"]].append(list(range(base, base + len(rec["points"]))))
    cells = [(MESHIO_TYPE[k], np.array(v, dtype=np.int64)) for k, v in blocks.items() if v]
    vtu = os.path.join(DATA, "verdict_mixed.vtu")
    meshio.write(vtu, meshio.Mesh(np.array(points, dtype=float), cells))

    # What VTK itself says about that file (read back, so the ordering through meshio is checked).
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(vtu)
    reader.Update()
    f = vtk.vtkMeshQuality()
    f.SetInputConnection(reader.GetOutputPort())
    f.SetTetQualityMeasureToScaledJacobian()
    f.SetPyramidQualityMeasureToScaledJacobian()
    f.SetHexQualityMeasureToScaledJacobian()
    f.Update()
    out = f.GetOutput()
    q = vtk_to_numpy(out.GetCellData().GetArray("Quality"))
    types = np.array([out.GetCellType(i) for i in range(out.GetNumberOfCells())])
    summary = {}
    for kind in ["tet", "pyramid", "hex"]:
        vals = q[types == VTK_TYPE[kind]]
        expect = [r["vtk"]["ScaledJacobian"] for r in records
                  if r["kind"] == kind and abs(r["vtk"]["ScaledJacobian"]) < 1e30]
        if not np.allclose(np.sort(vals), np.sort(expect), rtol=1e-12, atol=1e-14):
            sys.exit("the VTU read back does not give the per-element %s values" % kind)
        summary[kind] = {
            "count": int(vals.size),
            "min_scaled_jacobian": float(vals.min()),
            "mean_scaled_jacobian": float(vals.mean()),
            "inverted": int((vals < 0).sum()),
        }

    doc = {
        "generator": "tools/verdict_reference.py",
        "vtk_version": vtk.vtkVersion.GetVTKVersion(),
        "seed": SEED,
        "elements": records,
        "mixed_vtu": {"file": "verdict_mixed.vtu", "per_kind": summary},
    }
    with open(os.path.join(DATA, "verdict_reference.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    print("%d elements; mixed mesh %s" % (len(records), summary))


if __name__ == "__main__":
    main()
