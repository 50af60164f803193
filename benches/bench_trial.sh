#!/bin/bash
# The statistical-trial benchmark of docs/BENCHMARKS.md: radnav (1 thread) and the numpy
# trial one after the other, both in CPU time. Build first: cargo build --release -p radnav-cli
cd "$(git rev-parse --show-toplevel)"
/usr/bin/time -f "radnav_user_s %U wall_s %e" ./target/release/radnav lander montecarlo \
    --preset paper-2mps --descents 64 --seed 1 --threads 1 --json 2>&1 | tail -2
OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python3 benches/numpy_trial.py --descents 200 --sigma-rel 0.01
