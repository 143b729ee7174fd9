#!/bin/bash
# Whole `rigidsweep deform` processes with the default options on a 4:1 triangle bar bent 90°
# (examples/bar_bend90.json's handle boxes), 1 and 2 OpenMP threads, with the wait policy the CLI
# now sets (passive) and with libgomp's own default (GOMP_SPINCOUNT=300000 keeps it: the CLI leaves
# the environment alone when a spin count is given), while BUSY processes keep the cores busy.
# "cli" runs without OMP_NUM_THREADS: what a user gets.
# Runs alternate, so the machine's drift hits every configuration alike; ratios, not seconds.
#   bench/threads_busy.sh CLI [VERTICES] [ROUNDS] [BUSY] [CONFIGS]
# (defaults 100000 3 2 "1 passive,2 passive,1 default,2 default")
set -euo pipefail
cli=${1:?usage: bench/threads_busy.sh path/to/rigidsweep [vertices] [rounds] [busy processes]}
n=${2:-100000}
rounds=${3:-3}
busy=${4:-2}
IFS=, read -r -a configs <<<"${5:-1 passive,2 passive,1 default,2 default}"
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
burners=()
cleanup() {
  for p in "${burners[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT

/usr/bin/python3 - "$n" "$tmp/bar.obj" <<'EOF'
import math, sys
n, path = int(sys.argv[1]), sys.argv[2]
ny = max(1, round(math.sqrt(n / 4.0)) - 1)
nx = 4 * (ny + 1) - 1
with open(path, "w") as f:
    f.write(f"# 4:1 bar [0,4]x[0,1], {nx}x{ny} cells\n")
    for j in range(ny + 1):
        for i in range(nx + 1):
            f.write(f"v {4.0 * i / nx!r} {1.0 * j / ny!r} 0\n")
    vid = lambda i, j: j * (nx + 1) + i + 1
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
            if (i + j) % 2 == 0:
                f.write(f"f {a} {b} {c}\nf {a} {c} {d}\n")
            else:
                f.write(f"f {a} {b} {d}\nf {b} {c} {d}\n")
EOF
verts=$(grep -c '^v ' "$tmp/bar.obj")

for ((k = 0; k < busy; ++k)); do
  (while :; do :; done) &
  burners+=($!)
done

declare -A times
echo "rigidsweep deform, $verts vertices, $busy busy processes, load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "the CLI without OMP_NUM_THREADS: $(env -u OMP_NUM_THREADS "$cli" --version | grep OpenMP)"
for ((r = 1; r <= rounds; ++r)); do
  for c in "${configs[@]}"; do
    read -r t policy <<<"$c"
    envs=(-u OMP_NUM_THREADS)
    [ "$t" != cli ] && envs+=(OMP_NUM_THREADS="$t")
    [ "$policy" = default ] && envs+=(GOMP_SPINCOUNT=300000)
    start=$(date +%s.%N)
    env "${envs[@]}" "$cli" deform "$tmp/bar.obj" --handles "$here/examples/bar_bend90.json" -o "$tmp/out.obj" -q
    end=$(date +%s.%N)
    times[$c]+="$(echo "$end - $start" | bc) "
  done
done
printf '| threads | wait policy | whole process s (%d rounds, in run order) | median |\n|---|---|---|---|\n' "$rounds"
for c in "${configs[@]}"; do
  read -r t policy <<<"$c"
  med=$(tr ' ' '\n' <<<"${times[$c]}" | grep . | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  label=$([ "$policy" = passive ] && echo "passive (the CLI's)" || echo "libgomp's default")
  printf '| %s | %s | %s | %.1f |\n' "$t" "$label" "$(for x in ${times[$c]}; do printf '%.1f ' "$x"; done)" "$med"
done
