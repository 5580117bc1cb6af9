#!/usr/bin/env python3
"""Writes an OBJ surface with every face listed from another of its nodes (docs/tetmesh.md,
"Every quad listed from another node").

The faces stay the same faces with the same orientation; only the node each is listed from
changes, by a seeded random offset. So the edges reach the tet stage in another order, and each
warped quad's 0-2 split (on which the enclosed volume is measured) may be its other diagonal. A
sweep over seeds tests that the tet stage does not depend on the listing.

usage: rotate_listing.py IN.obj OUT.obj SEED
"""
import random
import sys


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__.strip().splitlines()[-1])
    src, dst, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
    rng = random.Random(seed)
    out = []
    with open(src) as f:
        for line in f:
            p = line.split()
            if p and p[0] == "f":
                idx = p[1:]
                k = rng.randrange(len(idx))
                out.append("f " + " ".join(idx[k:] + idx[:k]) + "\n")
            else:
                out.append(line)
    with open(dst, "w") as f:
        f.writelines(out)


if __name__ == "__main__":
    main()
