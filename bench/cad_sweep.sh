#!/usr/bin/env bash
# The CAD sweep as users run it: whole `rigidsweep sweep FILE.step` processes, per-stage times from
# the report and peak memory from /usr/bin/time (docs/BENCHMARKS.md, "CAD sweep").
#
#   bench/cad_sweep.sh [BUILD_DIR] [PINS...]
#
# Makes an assembly of a block with N pins (N + 1 volumes, examples/cad/make_cad_examples.py) for
# each N in PINS (default 100), sweeps it with the defaults, then sweeps examples/cad/cylinder.step
# and loft_circle_square.step at sizes that give about one million hexes. Prints one markdown row per run.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
shift || true
pins=("$@")
[ ${#pins[@]} -eq 0 ] && pins=(100)
exe=$build/bin/rigidsweep
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

row() {  # name, step file, extra options...
  local name=$1 file=$2
  shift 2
  /usr/bin/time -f "%e %M" -o "$work/time" "$exe" sweep "$file" -o "$work/out.msh" --binary \
    --report "$work/report.json" -q "$@"
  read -r wall rss < "$work/time"
  /usr/bin/python3 - "$work/report.json" "$name" "$wall" "$rss" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
t = r["times"]
vols = len(r["volumes"])
total = t["sweep_total"]
print(f"| {sys.argv[2]} | {vols} | {r['hexes']['hexes']:,} | {t['import']:.2f} | {t['classify']:.3f} | "
      f"{t['surface_meshing']:.2f} | {t['linking']:.2f} | {t['projection']:.2f} | {t['layers']:.2f} | "
      f"{t['assembly']:.2f} | {t['check']:.2f} | {t['write']:.2f} | {float(sys.argv[3]):.2f} | "
      f"{100 * t['in_gmsh'] / total:.0f}% | {int(sys.argv[4]) / 1024:.0f} |")
EOF
}

echo "| case | volumes | hexes | import s | classify s | surface mesh s | linking s | projection s | layers s | hexes s | check s | write s | whole process s | inside Gmsh | peak MiB |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for n in "${pins[@]}"; do
  /usr/bin/python3 "$here/examples/cad/make_cad_examples.py" "$work" --pins "$n" > /dev/null 2>&1
  row "pins_block_$n (defaults)" "$work/pins_block_$n.step"
done
row "cylinder r 0.5 h 2, --size 0.0118" "$here/examples/cad/cylinder.step" --size 0.0118
# The peer: Gmsh's own extrusion of the same disc, same size and layer count, whole process.
layers=$(/usr/bin/python3 -c "import json; print(json.load(open('$work/report.json'))['volumes'][0]['layers'])")
/usr/bin/time -f "%e %M" -o "$work/time" /usr/bin/python3 "$here/bench/gmsh_extrude.py" 0.5 2 0.0118 "$layers" \
  "$work/gmsh.msh" > "$work/gmsh.txt"
read -r wall rss < "$work/time"
echo "| Gmsh extrusion of the same disc (bench/gmsh_extrude.py, $layers layers): $(cat "$work/gmsh.txt") | | | | | | | | | | | | $wall | 100% | $((rss / 1024)) |"
row "loft circle -> square, --size 0.0105" "$here/examples/cad/loft_circle_square.step" --size 0.0105
