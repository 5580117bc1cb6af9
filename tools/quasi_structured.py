#!/usr/bin/env python3
"""Writes an all-quad surface of a CAD solid meshed by gmsh (the `gmsh` package on PyPI) as an OBJ,
each component oriented outward of the solid (a cavity's wall into the cavity). By default with
gmsh's quasi-structured quads (algorithm 11). The shared fixtures are gmsh's Frontal-Delaunay quads
with Blossom recombination, with a quarter of their nodes irregular; the paper's surfaces were
Q-Morph's regular rows (its section 3.1). The `_qs` fixtures are the same solids with few
irregular nodes, to tell how much of the gap to Table 2 is the surface mesh. The other solids
and `--algorithm` (5 Delaunay, 6 Frontal-Delaunay, 8 Frontal-Delaunay for quads, all with Blossom
recombination; 9 packing of parallelograms; 11) are the robustness sweeps of docs/tetmesh.md
(`tools/gmsh_sweep.sh`).

    python3 -m venv ~/.venvs/gmsh && ~/.venvs/gmsh/bin/pip install gmsh numpy
    ~/.venvs/gmsh/bin/python tools/quasi_structured.py cutblock 0.34 fixtures/cutblock_qs.obj
    ~/.venvs/gmsh/bin/python tools/quasi_structured.py cube_cyls 0.34 fixtures/cube_cyls_qs.obj
    ~/.venvs/gmsh/bin/python tools/quasi_structured.py fillet 0.12 /tmp/fillet.obj --algorithm 8

gmsh's output is not bit-for-bit the same from run to run: the committed fixtures are the files,
not this script's next run. Prints the quad count and the histogram of quads per node. Where
Blossom leaves triangles, the mesh is made again at twice the size with gmsh's all-quad
subdivision.
"""
import collections
import sys

import gmsh
import numpy as np


def solid(name):
    occ = gmsh.model.occ
    if name == "cutblock":
        # a 3 x 2 x 1.5 box with a slot 1 wide and 0.75 deep across it (the shared fixture's solid)
        box = occ.addBox(0, 0, 0, 3, 2, 1.5)
        occ.cut([(3, box)], [(3, occ.addBox(1, -1, 0.75, 1, 4, 1))])
    elif name == "cube_cyls":
        # the 2-cube bored along x and y by cylinders of radius 0.5 through its centre
        box = occ.addBox(0, 0, 0, 2, 2, 2)
        bores = [occ.addCylinder(-1, 1, 1, 4, 0, 0, 0.5), occ.addCylinder(1, -1, 1, 0, 4, 0, 0.5)]
        occ.cut([(3, box)], [(3, c) for c in bores])
    elif name in OTHER_SOLIDS:
        OTHER_SOLIDS[name](occ)
    else:
        sys.exit(f"unknown solid {name} (cutblock, cube_cyls, {', '.join(OTHER_SOLIDS)})")
    occ.synchronize()


def _cut(occ, a, b):
    occ.cut([(3, a)], [(3, x) for x in b])


def _fillet(occ):
    box = occ.addBox(0, 0, 0, 2, 1.5, 1)
    occ.synchronize()
    occ.fillet([box], [e[1] for e in gmsh.model.getEntities(1)], [0.25])


# The sweeps' other solids, each a function of gmsh's OCC kernel.
OTHER_SOLIDS = {
    "cylinder": lambda occ: occ.addCylinder(0, 0, 0, 0, 0, 2, 0.7),
    "sphere": lambda occ: occ.addSphere(0, 0, 0, 1),
    "torus": lambda occ: occ.addTorus(0, 0, 0, 1, 0.35),
    "cone": lambda occ: occ.addCone(0, 0, 0, 0, 0, 1.5, 0.8, 0.3),
    "holeplate": lambda occ: _cut(occ, occ.addBox(0, 0, 0, 3, 2, 0.6), [occ.addCylinder(1.5, 1, -1, 0, 0, 3, 0.5)]),
    "twoholes": lambda occ: _cut(
        occ, occ.addBox(0, 0, 0, 4, 2, 1), [occ.addCylinder(x, 1, -1, 0, 0, 3, 0.4) for x in (1, 3)]
    ),
    "lbracket": lambda occ: occ.fuse([(3, occ.addBox(0, 0, 0, 3, 1, 0.5))], [(3, occ.addBox(0, 0, 0, 0.5, 1, 2))]),
    "boxcyl": lambda occ: occ.fuse([(3, occ.addBox(0, 0, 0, 2, 2, 1))], [(3, occ.addCylinder(1, 1, 1, 0, 0, 1, 0.6))]),
    "void": lambda occ: _cut(occ, occ.addBox(0, 0, 0, 2, 2, 2), [occ.addBox(0.6, 0.6, 0.6, 0.8, 0.8, 0.8)]),
    "island": lambda occ: (
        _cut(occ, occ.addBox(0, 0, 0, 3, 3, 3), [occ.addBox(0.5, 0.5, 0.5, 2, 2, 2)]),
        occ.addBox(1.1, 1.1, 1.1, 0.8, 0.8, 0.8),
    ),
    "twoboxes": lambda occ: (occ.addBox(0, 0, 0, 1, 1, 1), occ.addBox(2, 0, 0, 1, 1, 1)),
    "thinplate": lambda occ: occ.addBox(0, 0, 0, 3, 2, 0.15),
    "slab": lambda occ: occ.addBox(0, 0, 0, 2, 2, 0.06),
    "wedge": lambda occ: occ.addWedge(0, 0, 0, 2, 1, 1),
    "sharpwedge": lambda occ: occ.addWedge(0, 0, 0, 2, 1, 0.2),
    "tube": lambda occ: _cut(occ, occ.addCylinder(0, 0, 0, 0, 0, 2, 0.8), [occ.addCylinder(0, 0, -1, 0, 0, 4, 0.5)]),
    "spherehole": lambda occ: _cut(occ, occ.addSphere(0, 0, 0, 1), [occ.addCylinder(0, 0, -2, 0, 0, 4, 0.3)]),
    "smallhole": lambda occ: _cut(occ, occ.addCylinder(0, 0, 0, 0, 0, 1, 1), [occ.addCylinder(0.8, 0, -1, 0, 0, 3, 0.08)]),
    "fillet": _fillet,
}


def quads_of_mesh():
    tags, coords, _ = gmsh.model.mesh.getNodes()
    points = coords.reshape(-1, 3)
    index = {t: i for i, t in enumerate(tags)}
    quads = []
    for dim, tag in gmsh.model.getEntities(2):
        for kind, _, nodes in zip(*gmsh.model.mesh.getElements(dim, tag)):
            if kind != 3:
                raise ValueError("the mesh has elements other than quads")
            quads += [[index[n] for n in q] for q in nodes.reshape(-1, 4)]
    used = sorted({n for q in quads for n in q})
    renumber = {old: new for new, old in enumerate(used)}
    return points[used], [[renumber[n] for n in q] for q in quads]


def orient(points, quads):
    """Each surface of the CAD model has its own orientation: make them agree within each
    component, then each component outward of the solid: positive volume where it is nested in an
    even number of other components' boxes (an outer wall, an island), negative where odd (a
    cavity's wall)."""
    by_edge = collections.defaultdict(list)
    for i, q in enumerate(quads):
        for k in range(4):
            by_edge[frozenset((q[k], q[(k + 1) % 4]))].append(i)
    flip = [None] * len(quads)
    for start in range(len(quads)):
        if flip[start] is not None:
            continue
        flip[start] = False
        stack = [start]
        while stack:
            i = stack.pop()
            q = quads[i][::-1] if flip[i] else quads[i]
            for k in range(4):
                a, b = q[k], q[(k + 1) % 4]
                for j in by_edge[frozenset((a, b))]:
                    if j != i and flip[j] is None:
                        r = quads[j]
                        flip[j] = any(r[m] == a and r[(m + 1) % 4] == b for m in range(4))
                        stack.append(j)
    quads = [q[::-1] if f else q for q, f in zip(quads, flip)]
    component = list(range(len(points)))

    def root(x):
        while component[x] != x:
            component[x] = component[component[x]]
            x = component[x]
        return x

    for q in quads:
        for n in q[1:]:
            component[root(n)] = root(q[0])
    members = collections.defaultdict(list)
    for i, q in enumerate(quads):
        members[root(q[0])].append(i)
    boxes = {}
    for c, ids in members.items():
        p = points[[n for i in ids for n in quads[i]]]
        boxes[c] = (p.min(0), p.max(0))
    for c, ids in members.items():
        depth = sum(1 for d in members if d != c and (boxes[d][0] < boxes[c][0]).all() and (boxes[d][1] > boxes[c][1]).all())
        volume = sum(np.dot(points[quads[i][0]], np.cross(points[quads[i][k]], points[quads[i][k + 1]])) / 6 for i in ids for k in (1, 2))
        if (volume > 0) != (depth % 2 == 0):
            for i in ids:
                quads[i] = quads[i][::-1]
    return quads


def main(name, size, out, algorithm):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    solid(name)
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.Algorithm", algorithm)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    if algorithm != 11:
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)  # Blossom
    gmsh.model.mesh.generate(2)
    try:
        points, quads = quads_of_mesh()
    except ValueError:
        gmsh.model.mesh.clear()
        gmsh.option.setNumber("Mesh.MeshSizeMin", 2 * size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * size)
        gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 1)
        gmsh.model.mesh.generate(2)
        points, quads = quads_of_mesh()
    gmsh.finalize()
    quads = orient(points, quads)
    with open(out, "w") as f:
        for p in points:
            f.write(f"v {p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
        for q in quads:
            f.write("f " + " ".join(str(n + 1) for n in q) + "\n")
    per_node = collections.Counter(collections.Counter(n for q in quads for n in q).values())
    print(f"{out}: {len(quads)} quads, {len(points)} nodes, quads per node {sorted(per_node.items())}")


if __name__ == "__main__":
    args = sys.argv[1:]
    algorithm = 11
    if "--algorithm" in args:
        i = args.index("--algorithm")
        algorithm = int(args[i + 1])
        del args[i : i + 2]
    if len(args) != 3:
        sys.exit("usage: quasi_structured.py SOLID SIZE OUT.obj [--algorithm N]")
    main(args[0], float(args[1]), args[2], algorithm)
