#!/usr/bin/env bash
# Streamed against in-memory sweeps (docs/BENCHMARKS.md "Streaming"): a 400 x 250 quad grid (100k
# quads) over 100 layers both ways (10M hexes), then streamed over 1000 layers (100M hexes, about
# 13 GB of binary MSH, deleted at once). Each run is its own process, so each peak is its own.
#   bench/stream_sweep.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
build="${1:-build}"
out="${2:-/tmp}"
bench="${build}/bench/bench_stream_sweep"
"${bench}" memory 400 250 100 "${out}"
"${bench}" stream 400 250 100 "${out}"
"${bench}" stream 400 250 1000 "${out}"
