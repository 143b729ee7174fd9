#!/usr/bin/python3
"""Whole `rigidsweep deform` processes with the default options against `--solver local-global`,
on the bundled examples and on Gmsh-made unstructured cases (issue 16): iterations, why the run
stopped, energy, inverted elements after the raw solve, wall time (median of ROUNDS, the solvers
alternating so that load changes hit both).

    bench/solver_cases.py CLI [ROUNDS] [SOLVERS]     (SOLVERS: comma-separated, default auto,local-global)

Cases made here with Gmsh 4.8 (triangles: algorithm 6; quads: algorithm 6 + Blossom):
  tri bar 4x1 bent 90°       the right end turned 90° about its centre, placed on the isometric arc
  tri bar compressed          the right end moved to 55% of the length and lifted by a quarter of it
  quad disk, half turned 120° the right half turned 120° about the centre, the left half held
Each run uses --no-untangle, so what is timed is the solver and the inverted count is its own.
"""
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "apps"))
import quad_disk as qd  # noqa: E402


def gmsh_bar(path, size=0.02):
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("bar")
        gmsh.model.occ.addRectangle(0, 0, 0, 4, 1)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.model.mesh.generate(2)
        gmsh.write(path)
    finally:
        gmsh.finalize()


def bar_handles(kind):
    left = {"name": "left end", "region": {"box": [-0.05, -0.05, 0.05, 1.05]}}
    right = {"name": "right end", "region": {"box": [3.95, -0.05, 4.05, 1.05]}}
    if kind == "bend90":
        r = 4.0 / (math.pi / 2)  # the isometric arc of the centre line
        end = (r, 0.5 + r)       # where the end's centre lands, turned by 90°
        right.update({"rotate_deg": 90, "about": [4.0, 0.5], "translate": [end[0] - 4.0, end[1] - 0.5]})
    else:
        right.update({"translate": [-1.8, 1.0]})
    return {"handles": [left, right]}


def main():
    cli = os.path.abspath(sys.argv[1])
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    solvers = (sys.argv[3] if len(sys.argv) > 3 else "auto,local-global").split(",")
    work = tempfile.mkdtemp(prefix="rs_solver_cases_")
    ex = os.path.join(ROOT, "examples")
    gmsh_bar(os.path.join(work, "bar_tri.msh"))
    qd.make_disk(os.path.join(work, "disk.msh"))
    for kind in ("bend90", "compress"):
        with open(os.path.join(work, f"bar_{kind}.json"), "w") as f:
            json.dump(bar_handles(kind), f)
    qd.write_handles(os.path.join(work, "turn120.json"), "turn120")
    cases = [
        ("bar.obj, bar_bend90.json", os.path.join(ex, "bar.obj"), os.path.join(ex, "bar_bend90.json")),
        ("bar.obj, bar_bend180.json", os.path.join(ex, "bar.obj"), os.path.join(ex, "bar_bend180.json")),
        ("disk_quads.msh, disk_quads_twist.json", os.path.join(ex, "disk_quads.msh"),
         os.path.join(ex, "disk_quads_twist.json")),
        ("figure.msh, figure_wave.json", os.path.join(ex, "figure.msh"), os.path.join(ex, "figure_wave.json")),
        ("plate_holes.msh, plate_holes_shear.json", os.path.join(ex, "plate_holes.msh"),
         os.path.join(ex, "plate_holes_shear.json")),
        ("Gmsh tri bar, bent 90°", os.path.join(work, "bar_tri.msh"), os.path.join(work, "bar_bend90.json")),
        ("Gmsh tri bar, compressed to 55%, lifted", os.path.join(work, "bar_tri.msh"),
         os.path.join(work, "bar_compress.json")),
        ("Gmsh quad disk, right half turned 120°", os.path.join(work, "disk.msh"),
         os.path.join(work, "turn120.json")),
    ]
    print(f"| case | vertices | solver | iterations | stop | energy | inverted | wall s (median of {rounds}) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, mesh, handles in cases:
        walls = {s: [] for s in solvers}
        reports = {}
        for _ in range(rounds):
            for s in solvers:
                rep = os.path.join(work, "r.json")
                args = [cli, "deform", mesh, "--handles", handles, "-o", os.path.join(work, "o.vtu"),
                        "--report", rep, "-q", "--no-untangle"]
                if s != "auto":
                    args += ["--solver", s]
                t0 = time.perf_counter()
                p = subprocess.run(args, capture_output=True, text=True)
                walls[s].append(time.perf_counter() - t0)
                if p.returncode != 0:
                    print(f"{label} {s}: exit {p.returncode}: {p.stderr.strip()}", file=sys.stderr)
                    continue
                reports[s] = json.load(open(rep))
        for s in solvers:
            r = reports.get(s)
            if not r:
                continue
            name = s if s != "auto" else f"auto ({r.get('solver_used', '?')})"
            print(f"| {label} | {r['mesh']['vertices']} | {name} | {r['iterations']} | {r['stop_reason']} | "
                  f"{r['energy']:.10g} | {r['inverted_count']} | {statistics.median(walls[s]):.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
