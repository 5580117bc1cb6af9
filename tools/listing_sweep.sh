#!/usr/bin/env bash
# The listing sweep of docs/tetmesh.md ("Every quad listed from another node"): every fixture with
# each face listed from another node (tools/rotate_listing.py, seeds 1 to 6; 1 to 3 on
# cube_cyls_qs_fine), each through `hmorph tetmesh`. One line per run: fixture, seed, then either
# "ok", tets, min dihedral, mean scaled Jacobian, edge restarts, quads turned for the edges,
# faces recovered from outside; or "refused" and the stage's one-line error.
#   tools/listing_sweep.sh OUTDIR
set -u
out=$1
here="$(cd "$(dirname "$0")/.." && pwd)"
hmorph=${HMORPH:-$here/target/release/hmorph}
mkdir -p "$out"
for f in "$here"/fixtures/*.obj; do
  n=$(basename "$f" .obj)
  seeds="1 2 3 4 5 6"
  [ "$n" = cube_cyls_qs_fine ] && seeds="1 2 3"
  for s in $seeds; do
    python3 "$here/tools/rotate_listing.py" "$f" "$out/${n}_$s.obj" "$s"
    if json=$("$hmorph" tetmesh "$out/${n}_$s.obj" -o "$out/${n}_$s.vtu" --json 2>"$out/${n}_$s.err"); then
      echo "$json" | python3 -c "
import json, sys
d = json.load(sys.stdin); st = d['stage']
print('$n', $s, 'ok', d['tets'], round(d['min_dihedral_deg'], 2), round(d['mean_sj'], 3),
      st['edge_restarts'], st['diagonals_turned_for_edges'], st['faces_from_outside'])"
    else
      echo "$n $s refused $(head -c 200 "$out/${n}_$s.err")"
    fi
  done
done
