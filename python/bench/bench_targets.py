"""The three speed targets of the Python package, measured side by side in one run.

1. radnav.filter.kalman on 1 000 series of 10 000 samples against FilterPy's
   KalmanFilter loop per sample (FilterPy timed on a subset of the series: its cost per
   sample does not depend on the batch).
2. radnav.lander.resolve on 1e6 epochs: the CPU cost per epoch of the call (one
   thread) against the plain Rust loop over the same resolver call in the same process
   (radnav._radnav.rust_resolve_loop_ns: no Python, no output arrays); wall times beside.
3. Two Python threads each running lander.montecarlo against one (the GIL is released).

Usage (in an environment with radnav and filterpy installed):
    python python/bench/bench_targets.py [--quick] [--json]
Wall-clock figures: on a shared machine they vary with the load; the script prints the
load average before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import threading
import time

import numpy as np

import radnav
from radnav import _radnav


def best_of(n, f):
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def bench_kalman(m, s, fp_series, repeats):
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(1)
    y = rng.normal(0, 1, (m, s))
    kw = dict(dt=0.001, q=1.0, r=0.01, x0=(0.0, 0.0), p0=1.0)
    t_rn = best_of(repeats, lambda: radnav.filter.kalman(y, **kw))
    t_rn1 = best_of(repeats, lambda: radnav.filter.kalman(y[:1], **kw))
    dt = 0.001
    F = np.array([[1.0, dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    Q = np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])

    def fp():
        for i in range(fp_series):
            kf = KalmanFilter(dim_x=2, dim_z=1)
            kf.F, kf.H, kf.Q, kf.R = F, H, Q, np.array([[0.01]])
            kf.x = np.zeros((2, 1))
            kf.P = np.eye(2)
            for v in y[i]:
                kf.predict()
                kf.update(v)

    t_fp = best_of(1, fp)
    ns_rn = t_rn * 1e9 / (m * s)
    ns_fp = t_fp * 1e9 / (fp_series * s)
    return {
        "series": m,
        "samples": s,
        "radnav_s": t_rn,
        "radnav_ns_per_sample": ns_rn,
        "radnav_one_series_ns_per_sample": t_rn1 * 1e9 / s,
        "filterpy_series_timed": fp_series,
        "filterpy_ns_per_sample": ns_fp,
        "speedup": ns_fp / ns_rn,
        "target_speedup": 1000,
    }


def bench_resolve(m, repeats):
    rng = np.random.default_rng(2)
    out = {}
    for method, l, sig in (
        ("seed", [2438.0, 1829.0], 0.01),
        ("crt", [2438.0, 1829.0], 0.005),
        ("ml", [2438.0, 1829.0, 1463.0], 0.005),
    ):
        n = m if method != "ml" else m // 4
        d = rng.uniform(100, 7000, n)
        b = np.ascontiguousarray(np.mod(d[:, None] * (1 + rng.normal(0, sig, (n, len(l)))), np.array(l)))
        # Interleaved (the load of a shared machine drifts between blocks), by the
        # process's CPU time: what the call costs a core, whichever thread runs it (with
        # threads=1 the rows run on one worker thread). Medians and bests of the repeats.
        rust, one, wall1, allt = [], [], [], []
        for _ in range(repeats):
            c = time.process_time()
            _radnav.rust_resolve_loop_ns(b, l, method, 1)
            rust.append((time.process_time() - c) * 1e9 / n)
            c, w = time.process_time(), time.perf_counter()
            radnav.lander.resolve(b, l, method, threads=1)
            one.append((time.process_time() - c) * 1e9 / n)
            wall1.append((time.perf_counter() - w) * 1e9 / n)
            allt.append(best_of(1, lambda: radnav.lander.resolve(b, l, method)) * 1e9 / n)
        med = statistics.median
        out[method] = {
            "epochs": n,
            "repeats": repeats,
            "rust_loop_cpu_ns_per_epoch": med(rust),
            "python_one_thread_cpu_ns_per_epoch": med(one),
            "python_one_thread_wall_ns_per_epoch": med(wall1),
            "python_all_threads_wall_ns_per_epoch": med(allt),
            "ratio_one_thread": med(one) / med(rust),
            "best_rust_loop_cpu_ns_per_epoch": min(rust),
            "best_python_one_thread_cpu_ns_per_epoch": min(one),
            "best_ratio_one_thread": min(one) / min(rust),
            "target_ratio": 2.0,
        }
    return out


def bench_montecarlo(descents):
    kw = dict(descents=descents, seed=1, threads=1)
    radnav.lander.montecarlo(descents=8, seed=1, threads=1)  # warm-up
    t = time.perf_counter()
    radnav.lander.montecarlo(**kw)
    one = time.perf_counter() - t
    ts = [threading.Thread(target=radnav.lander.montecarlo, kwargs=kw) for _ in range(2)]
    t = time.perf_counter()
    for th in ts:
        th.start()
    for th in ts:
        th.join()
    two = time.perf_counter() - t

    # The GIL during a trial: the rate of a pure-Python loop in the main thread while a
    # trial runs in another thread, against its rate alone (0 would mean the GIL is held
    # for the whole trial; on one free core the two threads share it, about 0.5).
    def spin(seconds):
        n, end = 0, time.perf_counter() + seconds
        while time.perf_counter() < end:
            n += 1
        return n

    alone = spin(0.5) / 0.5
    th = threading.Thread(target=radnav.lander.montecarlo, kwargs=kw)
    th.start()
    t = time.perf_counter()
    n = 0
    while th.is_alive():
        n += spin(0.05)
    during = n / (time.perf_counter() - t)
    th.join()
    # The parallelism the machine gives this process now: a two-thread parallel section
    # (resolve on all threads) against one thread.
    b = np.mod(np.random.default_rng(3).uniform(100, 7000, (400_000, 1)) * np.ones(2), [2438.0, 1829.0])
    b = np.ascontiguousarray(b)
    t1 = best_of(3, lambda: radnav.lander.resolve(b, [2438.0, 1829.0], threads=1))
    t2 = best_of(3, lambda: radnav.lander.resolve(b, [2438.0, 1829.0], threads=2))
    return {
        "descents_per_thread": descents,
        "one_thread_s": one,
        "two_threads_s": two,
        "ratio": two / one,
        "target_ratio": 1.3,
        "cores": os.cpu_count(),
        "python_loop_rate_during_trial": during / alone,
        "two_thread_speedup_available": t1 / t2,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--only", choices=["kalman", "resolve", "montecarlo"], help="one target alone")
    ap.add_argument("--repeats", type=int, help="repeats of the resolve target (default 7)")
    a = ap.parse_args()
    load0 = os.getloadavg()
    res = {
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, {platform.platform()}",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "radnav": radnav.__version__,
        "started_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "load_before": load0,
    }
    runs = {
        "kalman": lambda: bench_kalman(50, 2000, 2, 1) if a.quick else bench_kalman(1000, 10_000, 5, 3),
        "resolve": lambda: bench_resolve(100_000 if a.quick else 1_000_000, a.repeats or (1 if a.quick else 7)),
        "montecarlo": lambda: bench_montecarlo(32 if a.quick else 1024),
    }
    for name, run in runs.items():
        if a.only in (None, name):
            res[name] = run()
    res["load_after"] = os.getloadavg()
    if a.json:
        print(json.dumps(res))
        return
    print(f"machine: {res['machine']}; load {load0[0]:.1f} → {res['load_after'][0]:.1f}")
    k = res.get("kalman")
    if k:
        print(
            f"kalman {k['series']}×{k['samples']}: radnav {k['radnav_s']:.3f} s "
            f"({k['radnav_ns_per_sample']:.2f} ns/sample; one series {k['radnav_one_series_ns_per_sample']:.2f}), "
            f"FilterPy {k['filterpy_ns_per_sample'] / 1000:.1f} µs/sample → {k['speedup']:.0f}× (target ≥ 1000×)"
        )
    for meth, r in res.get("resolve", {}).items():
        print(
            f"resolve {meth} {r['epochs']} epochs, CPU per epoch, median of {r['repeats']}: "
            f"Rust loop {r['rust_loop_cpu_ns_per_epoch']:.1f} ns, "
            f"Python call {r['python_one_thread_cpu_ns_per_epoch']:.1f} ns (1 thread, ×{r['ratio_one_thread']:.2f}; target ≤ 2; "
            f"best {r['best_rust_loop_cpu_ns_per_epoch']:.1f} → {r['best_python_one_thread_cpu_ns_per_epoch']:.1f} ns, "
            f"×{r['best_ratio_one_thread']:.2f}); "
            f"wall {r['python_one_thread_wall_ns_per_epoch']:.1f} ns (1 thread), {r['python_all_threads_wall_ns_per_epoch']:.1f} ns (all threads)"
        )
    mc = res.get("montecarlo")
    if mc:
        print(
            f"montecarlo {mc['descents_per_thread']} descents: one thread {mc['one_thread_s']:.2f} s, "
            f"two Python threads {mc['two_threads_s']:.2f} s → ×{mc['ratio']:.2f} (target < 1.3); "
            f"a Python loop runs at {mc['python_loop_rate_during_trial']:.2f} of its rate during a trial; "
            f"two threads give ×{mc['two_thread_speedup_available']:.2f} on a parallel section now"
        )


if __name__ == "__main__":
    main()
