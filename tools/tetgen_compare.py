#!/usr/bin/env python3
"""TetGen reference figures for a closed quad (or mixed) OBJ surface.

Usage: tetgen_compare.py SURFACE.obj [--switches pq1.414YQ] [--runs 3]

Reads the OBJ (``v`` and ``f`` lines; ``f`` may use ``i/t/n`` and negative indices), splits each
quad into two triangles on the diagonal whose two triangles have the larger minimum angle (ties:
diagonal 0-2; the rule hmorph uses), runs ``tetgen.TetGen(points, faces).tetrahedralize(
switches=...)`` ``--runs`` times and prints one JSON line:

    surface, switches, surface_nodes, surface_triangles, tets, nodes, steiner (nodes - surface
    nodes), min_dihedral_deg (true dihedral angles, numpy), scaled_jacobian_mean and _min
    (Verdict, via vtkMeshQuality, after orienting every tet positively), degenerate (tets of
    zero volume), negative_as_output (tets TetGen returned with negative VTK orientation),
    seconds (best wall clock of the runs, tetrahedralize() alone).

Needs numpy, tetgen (PyVista's bindings) and vtk: ``python3 -m venv /root/.venvs/tetgen &&
/root/.venvs/tetgen/bin/pip install tetgen vtk numpy``. Reference data only: no Rust test runs it.
"""

import argparse
import contextlib
import json
import os
import sys
import time

import numpy as np
import tetgen
import vtk
from vtk.util import numpy_support


def read_obj(path):
    points, faces = [], []
    with open(path, encoding="utf-8") as f:
        for line in f:
            parts = line.split()
            if not parts or parts[0].startswith("#"):
                continue
            if parts[0] == "v":
                points.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                idx = []
                for tok in parts[1:]:
                    i = int(tok.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(points) + i)
                faces.append(idx)
    return np.asarray(points, dtype=float), faces


def min_angle(p, tri):
    a, b, c = (p[i] for i in tri)
    worst = np.pi
    for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
        e1, e2 = v - u, w - u
        cos = np.dot(e1, e2) / (np.linalg.norm(e1) * np.linalg.norm(e2))
        worst = min(worst, np.arccos(np.clip(cos, -1.0, 1.0)))
    return worst


def triangulate(points, faces):
    tris = []
    for f in faces:
        if len(f) == 3:
            tris.append(f)
        elif len(f) == 4:
            d02 = [[f[0], f[1], f[2]], [f[0], f[2], f[3]]]
            d13 = [[f[0], f[1], f[3]], [f[1], f[2], f[3]]]
            q02 = min(min_angle(points, t) for t in d02)
            q13 = min(min_angle(points, t) for t in d13)
            tris.extend(d02 if q02 >= q13 else d13)
        else:
            sys.exit(f"face with {len(f)} nodes: only triangles and quads")
    return np.asarray(tris, dtype=np.int32)


def signed_volumes(nodes, tets):
    a, b, c, d = (nodes[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def min_dihedral_deg(nodes, tets):
    """Smallest true dihedral angle over all tets: at edge (i, j) it is pi minus the angle
    between the outward normals of the two faces through that edge."""
    p = [nodes[tets[:, k]] for k in range(4)]
    # Outward normal of the face opposite vertex k (tets are positively oriented here).
    opp = {0: (1, 2, 3), 1: (0, 3, 2), 2: (0, 1, 3), 3: (0, 2, 1)}
    normals = {}
    for k, (i, j, l) in opp.items():
        n = np.cross(p[j] - p[i], p[l] - p[i])
        normals[k] = n / np.linalg.norm(n, axis=1)[:, None]
    worst = np.inf
    for k, l in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)):
        cos = np.clip(np.einsum("ij,ij->i", normals[k], normals[l]), -1.0, 1.0)
        worst = min(worst, float(np.min(np.pi - np.arccos(cos))))
    return float(np.degrees(worst))


def scaled_jacobian(nodes, tets):
    grid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    pts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(nodes), deep=True))
    grid.SetPoints(pts)
    conn = np.hstack([np.full((len(tets), 1), 4, dtype=np.int64), tets.astype(np.int64)])
    cells = vtk.vtkCellArray()
    cells.ImportLegacyFormat(numpy_support.numpy_to_vtkIdTypeArray(conn.ravel(), deep=True))
    grid.SetCells(vtk.VTK_TETRA, cells)
    q = vtk.vtkMeshQuality()
    q.SetInputData(grid)
    q.SetTetQualityMeasureToScaledJacobian()
    q.Update()
    vals = numpy_support.vtk_to_numpy(q.GetOutput().GetCellData().GetArray("Quality"))
    return float(np.mean(vals)), float(np.min(vals))


@contextlib.contextmanager
def quiet_stdout():
    """TetGen's C++ side prints to file descriptor 1 even with Q; keep stdout one JSON line."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("surface")
    ap.add_argument("--switches", default="pq1.414YQ")
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    points, faces = read_obj(args.surface)
    tris = triangulate(points, faces)
    used = np.unique(tris)
    best, nodes, tets = None, None, None
    for _ in range(max(1, args.runs)):
        tg = tetgen.TetGen(points, tris)
        with quiet_stdout():
            t0 = time.perf_counter()
            nodes, tets = tg.tetrahedralize(switches=args.switches)[:2]
            dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    tets = np.asarray(tets, dtype=np.int64)
    vol = signed_volumes(nodes, tets)
    # Orient every tet positively (VTK convention) before measuring; count the degenerate ones.
    neg = vol < 0
    tets[neg] = tets[neg][:, [0, 2, 1, 3]]
    degenerate = int(np.count_nonzero(vol == 0.0))
    sj_mean, sj_min = scaled_jacobian(nodes, tets)
    print(json.dumps({
        "surface": args.surface,
        "switches": args.switches,
        "surface_nodes": int(len(used)),
        "surface_triangles": int(len(tris)),
        "tets": int(len(tets)),
        "nodes": int(len(nodes)),
        "steiner": int(len(nodes) - len(used)),
        "min_dihedral_deg": round(min_dihedral_deg(nodes, tets), 3),
        "scaled_jacobian_mean": round(sj_mean, 4),
        "scaled_jacobian_min": round(sj_min, 4),
        "degenerate": degenerate,
        "negative_as_output": int(np.count_nonzero(neg)),
        "seconds": round(best, 3),
    }))


if __name__ == "__main__":
    main()
