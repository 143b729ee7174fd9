#!/usr/bin/env bash
# Runs two builds of rigidsweep side by side, alternating, so that a change can be judged by ratios
# on a shared machine: bench_sweep_million and bench_deform_bars 10000 twice each, bench_deform_bars
# 100000 once, and whole `rigidsweep deform` / `rigidsweep sweep` processes on the bundled examples
# three times (wall seconds). The meshes each build wrote are left in OUT for `cmp`.
#   bench/compare_builds.sh BEFORE_BUILD_DIR AFTER_BUILD_DIR [OUT]
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: $0 BEFORE_BUILD_DIR AFTER_BUILD_DIR [OUT]" >&2; exit 2; }
before="$1"; after="$2"; out="${3:-$(mktemp -d)}"
examples="$(cd "$(dirname "${BASH_SOURCE[0]}")/../examples" && pwd)"
mkdir -p "${out}"
dir_of() { [[ "$1" == before ]] && echo "${before}" || echo "${after}"; }
for round in 1 2; do
  for v in before after; do
    d="$(dir_of "$v")"
    echo "=== bench_sweep_million, ${v}, round ${round}"; "${d}/bench/bench_sweep_million" | tail -3
    echo "=== bench_deform_bars 10000, ${v}, round ${round}"; "${d}/bench/bench_deform_bars" 10000 | tail -3
  done
done
for v in before after; do
  echo "=== bench_deform_bars 100000, ${v}"; "$(dir_of "$v")/bench/bench_deform_bars" 100000 | tail -3
done
run() {  # label, then the command
  local label="$1"; shift
  local t0="${EPOCHREALTIME}"
  "$@" > /dev/null
  awk -v a="${t0}" -v b="${EPOCHREALTIME}" -v l="${label}" 'BEGIN { printf "%s %.2f s\n", l, b - a }' 
}
for round in 1 2 3; do
  for v in before after; do
    cli="$(dir_of "$v")/bin/rigidsweep"
    run "deform bar ${v}" "${cli}" deform "${examples}/bar.obj" --handles "${examples}/bar_bend90.json" -o "${out}/bar_${v}.obj"
    run "deform figure ${v}" "${cli}" deform "${examples}/figure.msh" --handles "${examples}/figure_wave.json" -o "${out}/figure_${v}.msh"
    run "sweep circle_to_square ${v}" "${cli}" sweep "${examples}/sweep_circle_to_square.json" -o "${out}/circle_to_square_${v}.msh"
    run "sweep deep_star ${v}" "${cli}" sweep "${examples}/sweep_deep_star.json" -o "${out}/deep_star_${v}.msh"
  done
done
echo "meshes in ${out}"
