#!/bin/bash
# The statistical-trial benchmark of docs/PERFORMANCE.md: radnav (1 thread) and the numpy
# trial (benches/compare/numpy_trial.py, the same statistics), alternated ROUNDS times in one
# shell, both in CPU time per measurement. radnav's figure is the whole process (start-up,
# tables and output included) and, beside it, its own loop figure (ns_per_slot_per_core,
# wall time of the loop); the ratio is numpy's over radnav's whole-process figure.
#
#   cargo build --release -p radnav-cli
#   benches/bench_trial.sh [ROUNDS] [NUMPY_DESCENTS] [RADNAV_DESCENTS]
#
# Defaults: 3 rounds, numpy on one block of 1000 descents (numpy's time per measurement
# falls with the block size: the Python loop runs once per slot whatever the block; 1000
# is 30 % faster than 200), radnav on 640 descents.
set -euo pipefail
cd "$(git rev-parse --show-toplevel)"
ROUNDS=${1:-3}
ND=${2:-1000}
RD=${3:-640}
BIN=./target/release/radnav
[ -x "$BIN" ] || { echo "build first: cargo build --release -p radnav-cli" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for r in $(seq "$ROUNDS"); do
    /usr/bin/time -f "%U %S" -o "$tmp/time" "$BIN" lander montecarlo --preset paper-2mps \
        --descents "$RD" --seed "$r" --threads 1 --json >"$tmp/radnav.json" 2>/dev/null
    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python3 benches/compare/numpy_trial.py \
        --descents "$ND" --sigma-rel 0.01 --seed "$r" >"$tmp/numpy.json"
    python3 - "$tmp" "$r" <<'EOF'
import json, sys
tmp, r = sys.argv[1], sys.argv[2]
u, s = map(float, open(f"{tmp}/time").read().split()[-2:])
rad = json.load(open(f"{tmp}/radnav.json"))
npy = json.load(open(f"{tmp}/numpy.json"))
rad_ns = (u + s) * 1e9 / rad["measurements"]
np_ns = npy["ns_per_measurement_cpu"]
print(f"round {r}: radnav {rad_ns:.1f} ns CPU per measurement (process; loop "
      f"{rad['ns_per_slot_per_core']:.1f} ns), numpy {np_ns:.1f} ns "
      f"(block {npy['descents']}, erfc {npy['erfc']}): {np_ns / rad_ns:.1f}x per core")
EOF
done
