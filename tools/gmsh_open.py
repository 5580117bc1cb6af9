#!/usr/bin/env python3
"""Opens an MSH file with gmsh itself (the `gmsh` package from PyPI) and prints one JSON line: the
physical groups with their names and the element counts per dimension and type. Exits 1 if gmsh
cannot open the file or the file lacks the physical volume "volume" and surface "boundary"
hmorph writes.

    python3 -m venv ~/.venvs/gmsh && ~/.venvs/gmsh/bin/pip install gmsh
    ~/.venvs/gmsh/bin/python tools/gmsh_open.py OUT.msh
"""
import json
import sys

import gmsh


def main(path):
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(path)
        groups = {
            gmsh.model.getPhysicalName(dim, tag): {"dim": dim, "tag": tag}
            for dim, tag in gmsh.model.getPhysicalGroups()
        }
        names = {2: "faces", 3: "cells"}
        counts = {}
        for dim in (2, 3):
            types, tags, _ = gmsh.model.mesh.getElements(dim)
            for t, ts in zip(types, tags):
                name = gmsh.model.mesh.getElementProperties(t)[0]
                counts.setdefault(names[dim], {})[name] = len(ts)
        nodes = len(gmsh.model.mesh.getNodes()[0])
    finally:
        gmsh.finalize()
    ok = groups.get("volume", {}).get("dim") == 3 and groups.get("boundary", {}).get("dim") == 2
    print(json.dumps({"file": path, "physical_groups": groups, "elements": counts, "nodes": nodes, "ok": ok}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
