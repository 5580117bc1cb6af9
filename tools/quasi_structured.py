#!/usr/bin/env python3
"""Writes a quasi-structured all-quad surface of one of the fixture solids (gmsh's algorithm 11,
"Quasi-structured Quad", from the `gmsh` package on PyPI) as an OBJ, oriented outward. The shared
fixtures are gmsh's Frontal-Delaunay quads with Blossom recombination, with a quarter of their
nodes irregular; the paper's surfaces were Q-Morph's regular rows (its section 3.1). These are the
same solids with few irregular nodes, to tell how much of the gap to Table 2 is the surface mesh.

    python3 -m venv ~/.venvs/gmsh && ~/.venvs/gmsh/bin/pip install gmsh numpy
    ~/.venvs/gmsh/bin/python tools/quasi_structured.py cutblock 0.34 fixtures/cutblock_qs.obj
    ~/.venvs/gmsh/bin/python tools/quasi_structured.py cube_cyls 0.34 fixtures/cube_cyls_qs.obj

gmsh's output is not bit-for-bit the same from run to run: the committed fixtures are the files,
not this script's next run. Prints the quad count and the histogram of quads per node.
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
    else:
        sys.exit(f"unknown solid {name} (cutblock, cube_cyls)")
    occ.synchronize()


def quads_of_mesh():
    tags, coords, _ = gmsh.model.mesh.getNodes()
    points = coords.reshape(-1, 3)
    index = {t: i for i, t in enumerate(tags)}
    quads = []
    for dim, tag in gmsh.model.getEntities(2):
        for kind, _, nodes in zip(*gmsh.model.mesh.getElements(dim, tag)):
            if kind != 3:
                sys.exit("the mesh has elements other than quads")
            quads += [[index[n] for n in q] for q in nodes.reshape(-1, 4)]
    used = sorted({n for q in quads for n in q})
    renumber = {old: new for new, old in enumerate(used)}
    return points[used], [[renumber[n] for n in q] for q in quads]


def orient(points, quads):
    """Each surface of the CAD model has its own orientation: make them agree, then outward."""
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
    volume = sum(np.dot(points[q[0]], np.cross(points[q[k]], points[q[k + 1]])) / 6 for q in quads for k in (1, 2))
    return quads if volume > 0 else [q[::-1] for q in quads]


def main(name, size, out):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    solid(name)
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.Algorithm", 11)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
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
    if len(sys.argv) != 4:
        sys.exit("usage: quasi_structured.py cutblock|cube_cyls SIZE OUT.obj")
    main(sys.argv[1], float(sys.argv[2]), sys.argv[3])
