#!/bin/sh
# One run of every figure in docs/BENCHMARKS.md, "Kalman filters and Wald's test":
# criterion (wall clock), the per-core throughput example (thread CPU time), FilterPy.
# Usage, from the repository root: sh benches/kalman_benchmarks.sh
set -e
date -u
uptime
cargo bench -p radnav-estimation --bench kalman
cargo run --release -p radnav-estimation --example throughput
python3 benches/python/filterpy_kalman.py
uptime
