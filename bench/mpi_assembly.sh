#!/usr/bin/env bash
# rigidsweep-mpi on an assembly of many independent volumes (docs/BENCHMARKS.md, "MPI assembly"):
# whole processes, per-stage times from the reports, the speed-up over one rank.
#
#   bench/mpi_assembly.sh [BUILD_DIR] [NX NY] [NP...]
#   bench/mpi_assembly.sh BUILD_DIR pins N [NP...]     # one group: a block with N pins through it
#
# Makes pin_grid_NXxNY.step (NX x NY separate pins r 0.3, height 1, pitch 1: NX * NY volumes, each
# its own group; examples/cad/make_cad_examples.py --grid, at bench time, not committed; default
# 25 x 40 = 1000), sweeps it with serial `rigidsweep sweep` and with `mpirun -np N rigidsweep-mpi
# --gather` for each N (default 1 2), checks that every run wrote the same bytes, and prints one
# markdown row per run and the measured cost per volume.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
if [ "${2:-}" = pins ]; then
  # pins_block_N (make_cad_examples.py --pins N): one group of N + 1 volumes. Serial, then per N
  # ranks the group whole (--no-split) and split (docs/MPI.md "Split groups"), --no-cad-names (the
  # labels' import, the same for every run, would hide the sweep), every run the same bytes.
  n=${3:-400}
  shift 3 || shift $#
  nps=("$@")
  [ ${#nps[@]} -eq 0 ] && nps=(1 2 4)
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  /usr/bin/python3 - "$here/examples/cad" "$work" "$n" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import gmsh, make_cad_examples as m
gmsh.initialize(); gmsh.option.setNumber("General.Terminal", 0)
m.build(sys.argv[2], f"pins_block_{sys.argv[3]}", m.pins_block, int(sys.argv[3])); gmsh.finalize()
PY
  step=$work/pins_block_$n.step
  echo "| run | groups split | import s (max) | sweep s (max / sum) | surface stage s | volume stage s (sum) | gather s | write s | whole process s | peak MiB (max rank) |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  /usr/bin/time -f "%e %M" -o "$work/time" "$build/bin/rigidsweep" sweep "$step" -o "$work/serial.msh" \
    --no-cad-names --report "$work/serial.json" -q
  read -r wall rss < "$work/time"
  /usr/bin/python3 - "$work/serial.json" "$wall" "$rss" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); t = r["times"]
sweep = t["sweep_total"] - t["import"] - t["classify"]
surf = t["surface_meshing"] + t["linking"] + t["projection"]; vol = t["layers"] + t["assembly"] + t["check"]
print(f"| serial rigidsweep sweep | - | {t['import']:.2f} | {sweep:.2f} | {surf:.2f} | {vol:.2f} | - | "
      f"{t['write']:.2f} | {float(sys.argv[2]):.2f} | {int(sys.argv[3]) / 1024:.0f} |")
PY
  for np in "${nps[@]}"; do
    for mode in --no-split split; do
      extra=(); [ "$mode" = --no-split ] && extra=(--no-split)
      /usr/bin/time -f "%e %M" -o "$work/time" mpirun --allow-run-as-root --oversubscribe -np "$np" \
        "$build/bin/rigidsweep-mpi" sweep "$step" -o "$work/np.msh" --gather --no-cad-names \
        --report "$work/np.json" -q "${extra[@]}"
      read -r wall rss < "$work/time"
      cmp -s "$work/np.msh" "$work/serial.msh" || { echo "np $np $mode wrote other bytes than serial" >&2; exit 1; }
      /usr/bin/python3 - "$work/np.json" "$np" "$wall" "$rss" "$mode" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); m = r["mpi"]; s = m["stages"]; t = r["times"]
surf = t["surface_meshing"] + t["linking"] + t["projection"]; vol = t["layers"] + t["assembly"] + t["check"]
nsplit = sum(1 for g in m["groups"] if g["split"])
print(f"| mpirun -np {sys.argv[2]} {sys.argv[5]} | {nsplit} | {s['import']['max']:.2f} | "
      f"{s['sweep']['max']:.2f} / {s['sweep']['sum']:.2f} | {surf:.2f} | {vol:.2f} | {s['gather']:.2f} | "
      f"{s['write']:.2f} | {float(sys.argv[3]):.2f} | {int(sys.argv[4]) / 1024:.0f} |")
PY
    done
  done
  exit 0
fi
nx=${2:-25}
ny=${3:-40}
shift 3 || shift $#
nps=("$@")
[ ${#nps[@]} -eq 0 ] && nps=(1 2)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 "$here/examples/cad/make_cad_examples.py" "$work" --grid "$nx" "$ny" > /dev/null
step=$work/pin_grid_${nx}x${ny}.step

echo "| run | volumes | hexes | import s (max) | classify s (max) | sweep s (max / sum) | gather s | write s | whole process s | peak MiB (max rank) | speed-up |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
/usr/bin/time -f "%e %M" -o "$work/time" "$build/bin/rigidsweep" sweep "$step" -o "$work/serial.msh" \
  --report "$work/serial.json" -q
read -r wall rss < "$work/time"
/usr/bin/python3 - "$work/serial.json" "$wall" "$rss" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); t = r["times"]
sweep = t["sweep_total"] - t["import"] - t["classify"]
print(f"| serial rigidsweep sweep | {len(r['volumes'])} | {r['hexes']['hexes']:,} | {t['import']:.2f} | "
      f"{t['classify']:.2f} | {sweep:.2f} | - | {t['write']:.2f} | {float(sys.argv[2]):.2f} | "
      f"{int(sys.argv[3]) / 1024:.0f} | - |")
PY
first=""
for np in "${nps[@]}"; do
  /usr/bin/time -f "%e %M" -o "$work/time" mpirun --allow-run-as-root --oversubscribe -np "$np" \
    "$build/bin/rigidsweep-mpi" sweep "$step" -o "$work/np$np.msh" --gather --report "$work/np$np.json" -q
  read -r wall rss < "$work/time"
  cmp -s "$work/np$np.msh" "$work/serial.msh" || { echo "np $np wrote other bytes than serial" >&2; exit 1; }
  [ -z "$first" ] && first=$wall
  /usr/bin/python3 - "$work/np$np.json" "$np" "$wall" "$rss" "$first" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); m = r["mpi"]; s = m["stages"]
print(f"| mpirun -np {sys.argv[2]} rigidsweep-mpi | {len(r['volumes'])} | {r['hexes']['hexes']:,} | "
      f"{s['import']['max']:.2f} | {s['classify']['max']:.2f} | {s['sweep']['max']:.2f} / {s['sweep']['sum']:.2f} | "
      f"{s['gather']:.2f} | {s['write']:.2f} | {float(sys.argv[3]):.2f} | {int(sys.argv[4]) / 1024:.0f} | "
      f"{float(sys.argv[5]) / float(sys.argv[3]):.2f} |")
if sys.argv[2] == "1":
    n = len(r["volumes"]); sw = s["sweep"]["sum"]
    hexes = r["hexes"]["hexes"]
    print(f"\nper volume: sweep {1000 * sw / n:.1f} ms, import {1000 * s['import']['max'] / n:.1f} ms, "
          f"classify {1000 * s['classify']['max'] / n:.2f} ms, gather + write {1000 * (s['gather'] + s['write']) / n:.2f} ms; "
          f"{hexes / n:.0f} hexes per volume\n")
PY
done
