#!/usr/bin/env bash
# Streamed against in-memory sweeps (docs/BENCHMARKS.md "Streaming"): a 400 x 250 quad grid (100k
# quads) over 100 layers both ways (10M hexes), then streamed over 1000 layers (100M hexes, about
# 13 GB of binary MSH, deleted at once). Each run is its own process, so each peak is its own.
# With ELEMENT hex20 or hex27: second-order hexes, a 200 x 100 grid over 100 layers both ways (2M
# hexes; in memory the mid nodes are placed over the whole mesh), then streamed over 1000 layers.
#   bench/stream_sweep.sh [BUILD_DIR] [OUT_DIR] [ELEMENT]
set -euo pipefail
build="${1:-build}"
out="${2:-/tmp}"
element="${3:-hex8}"
bench="${build}/bench/bench_stream_sweep"
if [ "${element}" = hex8 ]; then
  "${bench}" memory 400 250 100 "${out}"
  "${bench}" stream 400 250 100 "${out}"
  "${bench}" stream 400 250 1000 "${out}"
else
  "${bench}" memory 200 100 100 "${out}" "${element}"
  "${bench}" stream 200 100 100 "${out}" "${element}"
  "${bench}" stream 200 100 1000 "${out}" "${element}"
fi
