#!/bin/sh
# One run of every figure in docs/PERFORMANCE.md, "Kalman filters and Wald's test":
# criterion (wall clock), the per-core throughput example (thread CPU time), FilterPy.
# Usage, from the repository root: sh benches/kalman_benchmarks.sh
set -e
date -u
uptime
cargo bench -p radnav-bench --bench kalman
cargo run --release -p radnav-bench --bin kalman_throughput
python3 benches/compare/filterpy_kalman.py
uptime
