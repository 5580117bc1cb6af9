#!/usr/bin/env python3
"""A mutation fuzz of the `hmorph` binary: the brief's rule 5 (bad input gets one line naming the
file and what is wrong, a non-zero exit, no partial output file, never a panic), checked on
mutated copies of small fixtures.

Usage: fuzz_cli.py [--bin target/release/hmorph] [--seed S] [--runs N] [--mode bytes|geometry]
                   [--keep DIR] [SURFACE ...]

- `bytes` (the default) mutates the file's text: truncation, flipped bytes, lines deleted,
  repeated, swapped or made up, numbers replaced by nan, inf, huge, negative or empty ones. The
  seeds are cube and penta as OBJ, and cube converted to MSH, VTK and VTU by `hmorph convert`.
  Each mutant goes to `check`, `tetmesh` or `mesh --tries 1`.
- `geometry` keeps the file well formed and moves nodes: one node by up to 0.8, or every node by
  up to 0.01 to 0.2 (OBJ seeds, cube and penta unless SURFACEs are given). Each mutant goes to
  `tetmesh` or `mesh --tries 1`. A surface the check accepts should mesh; a failure names the
  stage that gave up.

A run is a problem when the binary panics or dies of a signal, times out (60 s), writes more or
less than one line on a failure, leaves out the file's name, writes the output file on a
failure, says "internal error", or (geometry mode) fails after the surface check passed. Each
problem's mutant is kept in `--keep` (a temporary directory by default) and printed. The last
lines count the exit codes per command and the messages, numbers masked.

Measured on 2026-12-25 (docs/surface.md, "Degenerate faces"): the same byte mutations from an
earlier script of this session, 3,800 runs, and this tool's bytes mode, 300 runs: no problem; geometry mode found concave quads that the tet stage or the pyramids failed on, now
refused by the check, and leaves quads warped by 55 to 95 degrees between their triangles, where
`mesh` ends with "no pyramid fits ... the surface is too thin, warped or folded there".
"""

import argparse
import collections
import os
import random
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUMBERS = ["nan", "inf", "-inf", "1e308", "-1e308", "0", "-0", "1e-320", "99999999999", "-1", "-99",
           "1.5", "4294967295", "18446744073709551616", "", "x", "0x10"]
JUNK = [b"f 1 2 3 4 5", b"f 1 1 1 1", b"v 0 0", b"f", b"v nan 0 0", b"f -1 -2 -3 -4", b"f 0 1 2 3",
        b"\x00\xff", b"vt 0 0", b"g x", b"f 1/1/1 2//2 3 4"]
# The messages of a surface refused by the check (geometry mode expects these to be the only
# failures).
REFUSALS = ("self-intersection", "degenerate face", "open surface", "non-manifold", "duplicate faces",
            "flipped", "encloses zero volume", "nested")


def mutate_bytes(rng, data):
    lines = data.split(b"\n")
    k = rng.randrange(9)
    if k == 0 and len(data) > 1:
        return data[: rng.randrange(len(data))]
    if k == 1:
        b = bytearray(data)
        for _ in range(rng.randint(1, 5)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if k == 2 and len(lines) > 1:
        del lines[rng.randrange(len(lines))]
    elif k == 3:
        i = rng.randrange(len(lines))
        lines.insert(i, lines[i])
    elif k in (4, 5, 6):
        for _ in range(rng.randint(1, 3)):
            i = rng.randrange(len(lines))
            tokens = re.split(rb'(\s+|/|"|<|>)', lines[i])
            numeric = [j for j, t in enumerate(tokens) if re.fullmatch(rb"-?[0-9.eE+-]+", t or b"-")]
            if numeric:
                tokens[rng.choice(numeric)] = rng.choice(NUMBERS).encode()
                lines[i] = b"".join(tokens)
    elif k == 7:
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(JUNK))
    return b"\n".join(lines)


def mutate_geometry(rng, data):
    lines = data.split(b"\n")
    vertices = [i for i, l in enumerate(lines) if l.startswith(b"v ")]
    one = rng.random() < 0.5
    amplitude = rng.choice([0.01, 0.03, 0.08, 0.2]) * (4 if one else 1)
    for i in [rng.choice(vertices)] if one else vertices:
        xs = [float(t) + rng.uniform(-amplitude, amplitude) for t in lines[i].split()[1:4]]
        lines[i] = ("v %.17g %.17g %.17g" % tuple(xs)).encode()
    return b"\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("surfaces", nargs="*")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "hmorph"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--mode", choices=["bytes", "geometry"], default="bytes")
    ap.add_argument("--keep")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    work = tempfile.mkdtemp(prefix="hmorph-fuzz-")
    keep = args.keep or work
    os.makedirs(keep, exist_ok=True)
    seeds = [(p, os.path.splitext(p)[1][1:]) for p in args.surfaces]
    if not seeds:
        seeds = [(os.path.join(ROOT, "fixtures", f), "obj") for f in ("cube.obj", "penta.obj")]
        if args.mode == "bytes":
            for ext in ("msh", "vtk", "vtu"):
                out = os.path.join(work, "cube." + ext)
                subprocess.run([args.bin, "convert", seeds[0][0], out], capture_output=True, check=True)
                seeds.append((out, ext))
    codes, messages, problems = collections.Counter(), collections.Counter(), 0
    for run in range(args.runs):
        src, ext = rng.choice(seeds)
        with open(src, "rb") as f:
            data = f.read()
        if args.mode == "bytes":
            for _ in range(rng.randint(1, 3)):
                data = mutate_bytes(rng, data)
        else:
            data = mutate_geometry(rng, data)
        path = os.path.join(work, f"m{run}.{ext}")
        with open(path, "wb") as f:
            f.write(data)
        out = os.path.join(work, f"o{run}.vtu")
        commands = [[args.bin, "tetmesh", path, "-o", out], [args.bin, "mesh", path, "-o", out, "--tries", "1", "-q"]]
        if args.mode == "bytes":
            commands.append([args.bin, "check", path])
        cmd = rng.choice(commands)
        try:
            r = subprocess.run(cmd, capture_output=True, timeout=60)
        except subprocess.TimeoutExpired:
            r = None
        problem = None
        err = "" if r is None else r.stderr.decode(errors="replace")
        if r is None:
            problem = "timeout"
        else:
            codes[(cmd[1], r.returncode)] += 1
            lines = [l for l in err.strip().split("\n") if l]
            if r.returncode < 0 or r.returncode == 101 or "panicked" in err:
                problem = "panic or signal"
            elif r.returncode != 0:
                messages[re.sub(r"[0-9]+", "N", lines[0].split(": ", 2)[-1] if lines else "")[:90]] += 1
                if len(lines) != 1:
                    problem = "not one line"
                elif os.path.basename(path) not in lines[0]:
                    problem = "file not named"
                elif "internal error" in lines[0]:
                    problem = "internal error"
                elif cmd[1] != "check" and os.path.exists(out):
                    problem = "output written on failure"
                elif args.mode == "geometry" and not any(s in lines[0] for s in REFUSALS):
                    problem = "failed after the check"
        if problem:
            problems += 1
            kept = os.path.join(keep, f"m{run}.{ext}")
            os.replace(path, kept)
            print(f"{problem}: {' '.join(cmd[1:2])} {kept}: {err.strip()[:300]}", flush=True)
        elif os.path.exists(path):
            os.remove(path)
        if os.path.exists(out):
            os.remove(out)
    print(f"{args.runs} runs, {problems} problems; exit codes {dict(sorted(codes.items()))}")
    for m, c in messages.most_common(30):
        print(f"{c:6d}  {m}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
