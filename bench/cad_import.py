#!/usr/bin/python3
"""Where the CAD import's time goes on an assembly of many separate volumes (docs/BENCHMARKS.md,
"CAD import of an assembly").

    /usr/bin/python3 bench/cad_import.py [--build DIR] [--before DIR] [N ...]   # default 100 200 500 1000 pins

For each N, makes a grid of N separate pins (examples/cad/make_cad_examples.py --grid, r 0.3,
height 1, pitch 1) and times with Debian's python3-gmsh (OpenCASCADE kernel), each in a fresh
model: importShapes with Geometry.OCCImportLabels = 0 (no names read: where the STEP reader's
time goes; the sweep needs the names, so this is a measurement only); importShapes as the library
calls it; one fragment of all the volumes (what import_model() did); the fragment per
bounding-box cluster (what it does now: boxes, sweep and prune, one fragment per
cluster of two or more; here every pin is its own cluster, so no fragment is called); writing the fragmented model as BREP; importing that BREP. With
--build DIR (a build folder: DIR/bin/rigidsweep), also the whole `rigidsweep sweep FILE --dry-run`
process (import with the names, classification, nothing meshed) with that build and, with
--before DIR, with a second build (the one before a change), run alternately. Prints one
markdown row per N, each figure the least of two runs.
"""
import os
import subprocess
import sys
import tempfile
import time

import gmsh

here = os.path.dirname(os.path.abspath(__file__))
occ = gmsh.model.occ


def grid_of(n):
    # The most square nx x ny with nx * ny == n (25 x 40 for 1000, as bench/mpi_assembly.sh).
    nx = int(n ** 0.5)
    while n % nx:
        nx -= 1
    return min(nx, n // nx), max(nx, n // nx)


def timed(f):
    t = time.perf_counter()
    r = f()
    return time.perf_counter() - t, r


def fresh():
    gmsh.model.remove() if gmsh.model.list() else None
    gmsh.model.add("bench")


def clusters(vols, tol):
    # Bounding boxes that overlap or touch within tol, joined by sweep and prune on x + union-find.
    boxes = {v: occ.getBoundingBox(3, v) for _, v in vols}
    order = sorted(boxes, key=lambda v: boxes[v][0])
    parent = {v: v for v in order}

    def find(v):
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    active = []
    for v in order:
        b = boxes[v]
        active = [w for w in active if boxes[w][3] >= b[0] - tol]
        for w in active:
            c = boxes[w]
            if all(c[k] >= b[k] - tol and b[k + 3] >= c[k] - tol for k in range(3)):
                parent[find(v)] = find(w)
        active.append(v)
    out = {}
    for v in order:
        out.setdefault(find(v), []).append(v)
    return list(out.values())


def measure(step, n, work):
    fresh()
    gmsh.option.setNumber("Geometry.OCCImportLabels", 0)
    t_nolab, _ = timed(lambda: (occ.importShapes(step, True), occ.synchronize()))
    gmsh.option.setNumber("Geometry.OCCImportLabels", 1)
    fresh()
    t_imp, _ = timed(lambda: (occ.importShapes(step, True), occ.synchronize()))
    vols = gmsh.model.getEntities(3)
    t_frag, _ = timed(lambda: (occ.fragment(vols[:1], vols[1:]), occ.synchronize()))
    brep = os.path.join(work, "x.brep")
    t_wb, _ = timed(lambda: gmsh.write(brep))
    fresh()
    t_rb, _ = timed(lambda: (occ.importShapes(brep, True), occ.synchronize()))
    fresh()
    occ.importShapes(step, True)
    occ.synchronize()
    vols = gmsh.model.getEntities(3)

    def clustered():
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(-1, -1)
        size = ((x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2) ** 0.5
        for c in clusters(vols, 1e-5 * size):
            if len(c) > 1:
                occ.fragment([(3, c[0])], [(3, v) for v in c[1:]])
        occ.synchronize()

    t_cl, _ = timed(clustered)
    assert len(gmsh.model.getEntities(3)) == n
    return t_nolab, t_imp, t_frag, t_cl, t_wb, t_rb


def dry_run(build, step, *extra):
    t = time.perf_counter()
    subprocess.run([os.path.join(build, "bin", "rigidsweep"), "sweep", step, "--dry-run", "-q", *extra],
                   check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv):
    args = argv[1:]
    builds = {}
    for flag in ("--build", "--before"):
        if flag in args:
            i = args.index(flag)
            builds[flag] = args[i + 1]
            del args[i:i + 2]
    ns = [int(a) for a in args] or [100, 200, 500, 1000]
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    cli_cols = ""
    if "--before" in builds:
        cli_cols += " dry-run, names, before s |"
    if "--build" in builds:
        cli_cols += " dry-run, names s | dry-run, --no-cad-names s |"
    print("| pins | importShapes s | importShapes, no labels s | one fragment s | clustered: cluster + fragments s | write BREP s | import BREP s |" + cli_cols)
    print("|---|---|---|---|---|---|---|" + "---|" * cli_cols.count("|"))
    with tempfile.TemporaryDirectory() as work:
        for n in ns:
            nx, ny = grid_of(n)
            subprocess.run(["/usr/bin/python3", os.path.join(here, "..", "examples", "cad", "make_cad_examples.py"),
                            work, "--grid", str(nx), str(ny)], check=True, stdout=subprocess.DEVNULL)
            step = os.path.join(work, f"pin_grid_{nx}x{ny}.step")
            # The least of two runs: the machine is shared.
            t_nolab, t_imp, t_frag, t_cl, t_wb, t_rb = map(min, zip(*(measure(step, n, work) for _ in range(2))))
            row = f"| {n} | {t_imp:.2f} | {t_nolab:.2f} | {t_frag:.2f} | {t_cl:.2f} | {t_wb:.2f} | {t_rb:.2f} |"
            runs = []
            for _ in range(2):
                r = []
                if "--before" in builds:
                    r.append(dry_run(builds["--before"], step))
                if "--build" in builds:
                    r.append(dry_run(builds["--build"], step))
                    r.append(dry_run(builds["--build"], step, "--no-cad-names"))
                runs.append(r)
            for t in map(min, zip(*runs)):
                row += f" {t:.2f} |"
            print(row, flush=True)
    gmsh.finalize()


if __name__ == "__main__":
    main(sys.argv)
