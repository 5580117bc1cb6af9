#!/usr/bin/env bash
# The robustness sweep of docs/tetmesh.md: gmsh surfaces of several solids, algorithms and sizes
# (tools/quasi_structured.py), each through `hmorph tetmesh` (checked with --tri-boundary) and a
# single `hmorph mesh` run, both judged by the shared checker. One line per surface.
#   tools/gmsh_sweep.sh OUTDIR "cone tube void" "6 8 11" "0.15 0.25"
set -u
out=$1; solids=$2; algorithms=$3; sizes=$4
gmsh_py=${GMSH_PY:-$HOME/.venvs/gmsh/bin/python}
check_py=${CHECK_PY:-$HOME/.venvs/check/bin/python}
here="$(cd "$(dirname "$0")/.." && pwd)"
hmorph=${HMORPH:-$here/target/release/hmorph}
check="$here/../shared/tools/check_mesh.py"
mkdir -p "$out"
verdict() { "$check_py" "$check" "$@" 2>&1 | python3 -c 'import json,sys; d=json.load(sys.stdin); print(("ok" if d["ok"] else "BAD " + str(d["problems"][:2])), d.get("hex_pct_volume"), d.get("min_dihedral_deg"))' 2>&1; }
for s in $solids; do for a in $algorithms; do for h in $sizes; do
  b="$out/${s}_a${a}_h$h"
  timeout 120 "$gmsh_py" "$here/tools/quasi_structured.py" "$s" "$h" "$b.obj" --algorithm "$a" > /dev/null 2>&1 || { echo "$b: gmsh gave no surface"; continue; }
  if timeout 300 "$hmorph" tetmesh "$b.obj" -o "$b.t.vtu" > "$b.log" 2>&1; then t=$(verdict "$b.obj" "$b.t.vtu" --tri-boundary); else t=$(tail -1 "$b.log"); fi
  if timeout 600 "$hmorph" mesh "$b.obj" -o "$b.vtu" --tries 1 --resume-passes 0 --hole-passes 0 --quiet > "$b.log" 2>&1; then m=$(verdict "$b.obj" "$b.vtu"); else m=$(tail -1 "$b.log"); fi
  echo "$b: tet mesh: $t | mesh: $m"
  rm -f "$b.t.vtu" "$b.vtu"
done; done; done
