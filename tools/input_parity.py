#!/usr/bin/env python3
"""How far a quad surface's own diagonals let the hexes on it agree (docs/front.md, "Warped input
quads and the hexes' parity").

The volume a surface encloses is measured on each quad's 0-2 split (check_mesh.py, and hmorph),
so a hex on a warped input quad must split that face on its 0-2 diagonal: the quad's node order
fixes the hex's split. Two such hexes side by side split their shared face alike only if the two
quads' 0-2 diagonals end at the same node of their shared edge. This counts, over the edges
between two warped quads, those where they do (agree) and where they do not (disagree: the face
the two hexes share must then be made planar, or one of them cannot be a hex).

With HOLES (the `hole ...` lines of `HOLES_V=1 cargo run --release -p hmorph-front --example
holes SURFACE`), it also prints the share of input quads left without a hex, by how many of
their edges disagree.

    python3 tools/input_parity.py SURFACE.obj [HOLES.txt]

Needs numpy (the check_mesh venv has it).
"""
import sys
from collections import defaultdict

import numpy as np


def read_obj(path):
    verts, faces = [], []
    for line in open(path):
        s = line.split()
        if not s:
            continue
        if s[0] == "v":
            verts.append([float(x) for x in s[1:4]])
        elif s[0] == "f":
            faces.append([int(x.split("/")[0]) - 1 for x in s[1:]])
    return np.array(verts), faces


def is_warped(V, f):
    """hmorph's rule (docs/tetmesh.md): warped if |orient3d| > 1e-10 of the longest edge cubed."""
    if len(f) != 4:
        return False
    a, b, c, d = (V[i] for i in f)
    e = max(np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(d - c), np.linalg.norm(a - d))
    return abs(np.dot(b - a, np.cross(c - a, d - a))) > 1e-10 * e**3


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    V, F = read_obj(sys.argv[1])
    warped = [is_warped(V, f) for f in F]
    by_edge = defaultdict(list)
    for q, f in enumerate(F):
        for k in range(len(f)):
            u, v = f[k], f[(k + 1) % len(f)]
            by_edge[(min(u, v), max(u, v))].append(q)
    agree = disagree = 0
    conflicts = [0] * len(F)
    for (u, _v), qs in sorted(by_edge.items()):
        if len(qs) != 2 or not (warped[qs[0]] and warped[qs[1]]):
            continue
        a, b = qs
        if (u in (F[a][0], F[a][2])) == (u in (F[b][0], F[b][2])):
            agree += 1
        else:
            disagree += 1
            conflicts[a] += 1
            conflicts[b] += 1
    print(f"{sys.argv[1]}: {sum(warped)} of {len(F)} quads warped; edges between two warped quads: "
          f"{agree} agree, {disagree} disagree")
    if len(sys.argv) == 3:
        centres = np.array([V[f].mean(axis=0) for f in F])
        holes = set()
        for line in open(sys.argv[2]):
            s = line.split()
            if not s or s[0] != "hole":
                continue
            i = s.index("at")
            p = np.array([float(x) for x in s[i + 1:i + 4]])
            holes.add(int(np.argmin(np.linalg.norm(centres - p, axis=1))))
        table = defaultdict(lambda: [0, 0])
        for q in range(len(F)):
            key = f"warped, {conflicts[q]} edges disagree" if warped[q] else "planar"
            table[key][0] += 1
            table[key][1] += q in holes
        for key, (n, h) in sorted(table.items()):
            print(f"  {key}: {n} quads, {h} without a hex ({100 * h / n:.0f} %)")


if __name__ == "__main__":
    main()
