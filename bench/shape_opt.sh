#!/usr/bin/env bash
# The cost of the sweep's shape-optimisation stage (issue 15) beside the projection's, as users run
# it: whole `rigidsweep sweep` processes with the defaults and with --no-optimize, alternating,
# REPEATS rounds each (default 3), medians (docs/BENCHMARKS.md, "Shape optimisation").
#
#   bench/shape_opt.sh [BUILD_DIR] [REPEATS]
#
# Cases: examples/quality/*.json (the issue's quality cases, ~6k quads x 10 layers) and the 1M-hex
# sweep of bench/sweep_million.cpp (the 60 x 27 O-grid disk, 10 201 nodes, onto a square of side
# 1.6, length 3, 100 layers), whose O-grid is written here as a .msh. Outputs are binary MSH 4.1.
# Stage times and SJ come from each process's report (--report). A build without the stage (no
# --no-optimize flag) gives its defaults' row only.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$here/build}" && pwd)
repeats=${2:-3}
exe=$build/bin/rigidsweep
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here"/examples/quality/*.json "$here"/examples/quality/*.msh "$work/"
rm -f "$work"/impossible_*.json

exec /usr/bin/python3 - "$exe" "$work" "$repeats" <<'EOF'
import json, math, os, statistics, subprocess, sys, time

exe, work, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])


def ogrid(n, nr, radius=1.0, core_fraction=0.5):
    """make_ogrid_disk (src/mesh/generators.cpp) with its defaults: start angle -135 deg."""
    a = core_fraction * radius
    pts = [(-a + 2 * a * i / n, -a + 2 * a * j / n) for j in range(n + 1) for i in range(n + 1)]
    nc, np_ = n + 1, 4 * n

    def core(p):
        p %= np_
        s, k = divmod(p, n)
        return [k, n + k * nc, (n - k) + n * nc, (n - k) * nc][s]

    start = -0.75 * math.pi
    for r in range(1, nr + 1):
        w = r / nr
        for p in range(np_):
            th = start + 2 * math.pi * p / np_
            c = (radius * math.cos(th), radius * math.sin(th))
            q = pts[core(p)]
            pts.append(c if r == nr else ((1 - w) * q[0] + w * c[0], (1 - w) * q[1] + w * c[1]))
    quads = [(i + j * nc, i + j * nc + 1, i + j * nc + nc + 1, i + j * nc + nc) for j in range(n) for i in range(n)]

    def ring(r, p):
        return core(p) if r == 0 else nc * nc + (r - 1) * np_ + p % np_

    for r in range(nr):
        for p in range(np_):
            q = (ring(r, p), ring(r + 1, p), ring(r + 1, p + 1), ring(r, p + 1))
            x = [pts[v] for v in q]
            area = sum(x[k][0] * x[(k + 1) % 4][1] - x[(k + 1) % 4][0] * x[k][1] for k in range(4))
            quads.append(q if area > 0 else (q[0], q[3], q[2], q[1]))
    return pts, quads


def write_msh(path, pts, quads):
    with open(path, "w") as f:
        f.write("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n")
        f.write(f"$Nodes\n{len(pts)}\n")
        f.writelines(f"{k + 1} {x!r} {y!r} 0\n" for k, (x, y) in enumerate(pts))
        f.write(f"$EndNodes\n$Elements\n{len(quads)}\n")
        f.writelines(f"{k + 1} 3 2 1 1 {q[0] + 1} {q[1] + 1} {q[2] + 1} {q[3] + 1}\n" for k, q in enumerate(quads))
        f.write("$EndElements\n")


pts, quads = ogrid(60, 27)
write_msh(os.path.join(work, "ogrid_60x27.msh"), pts, quads)
with open(os.path.join(work, "million.json"), "w") as f:
    json.dump({"source": {"mesh": "ogrid_60x27.msh"},
               "target": {"loops": [[[-0.8, -0.8], [0.8, -0.8], [0.8, 0.8], [-0.8, 0.8]]]},
               "path": {"type": "extrude", "direction": [0, 0, 1], "length": 3.0, "layers": 100}}, f)

cases = sorted(f[:-5] for f in os.listdir(work) if f.endswith(".json") and f != "million.json") + ["million"]


def run(name, flags):
    rep = os.path.join(work, "rep.json")
    t0 = time.perf_counter()
    p = subprocess.run([exe, "sweep", name + ".json", "-o", "out.msh", "--binary", "--report", rep, "-q", *flags],
                       cwd=work, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        return None, p.stderr.strip()
    r = json.load(open(rep))
    shape = r["projection"].get("shape") or {}
    nan = float("nan")  # no stage (a build before it, or --no-optimize)
    ran = bool(shape.get("ran"))
    return {"total": wall, "projection": r["times"]["projection"], "shape": shape.get("seconds", 0.0) if ran else nan,
            "before": shape.get("min_sj_before", r["projection"]["min_planar_scaled_jacobian"]),
            "after": shape.get("min_sj_after", nan) if ran else nan,
            "hex": r["hexes"]["min_scaled_jacobian"], "hexes": r["hexes"]["hexes"]}, ""


def fmt(x, spec):
    return "—" if math.isnan(x) else format(x, spec)


print("| case | hexes | run | whole process s | projection s | shape stage s | end face min SJ before | after | hex min SJ | total / --no-optimize |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name in cases:
    runs = {"defaults": [], "--no-optimize": []}
    note = ""
    for _ in range(repeats):
        for label, flags in (("defaults", []), ("--no-optimize", ["--no-optimize"])):
            if label == "--no-optimize" and note:
                continue
            res, err = run(name, flags)
            if res is None:
                if label == "defaults":
                    raise SystemExit(f"{name}: {err}")
                note = err
                continue
            runs[label].append(res)
    med = {label: {k: statistics.median(r[k] for r in rs) for k in rs[0]}
           for label, rs in runs.items() if rs}
    for label, m in med.items():
        ratio = (f"{m['total'] / med['--no-optimize']['total']:.2f}" if label == "defaults" and "--no-optimize" in med
                 else "")
        print(f"| {name} | {int(m['hexes']):,} | {label} | {m['total']:.2f} | {m['projection']:.3f} | "
              f"{fmt(m['shape'], '.3f')} | {m['before']:.4f} | {fmt(m['after'], '.4f')} | {m['hex']:.4f} | {ratio} |", flush=True)
    if note:
        print(f"| {name} | | --no-optimize | not run: {note.splitlines()[0][:80]} | | | | | | |", flush=True)
EOF
