#!/usr/bin/env python3
"""Time FilterPy's KalmanFilter on the SPEC B.6 constant-velocity model and compare with
radnav's criterion figure for one filter step.

The model and signal match benches/criterion/kalman.rs (h = 1e-4 s,
q = 10, r = 0.01, a train of Gaussian pulses in white noise, x0 = 0, P0 = I); one step is
predict() then update(y), as in `radnav filter kalman`.

Usage (from the repository root, right after the Rust bench, so both come from one run):
    cargo bench -p radnav-bench --bench kalman
    python3 benches/compare/filterpy_kalman.py [--samples 20000] [--repeats 5]
Reads target/criterion/kalman/single_cv_filter/new/estimates.json (median) when present
and prints the ratio FilterPy ns/step ÷ radnav ns/step.
"""
import argparse, json, os, platform, subprocess, sys, time

try:
    import numpy as np
    import filterpy
    from filterpy.kalman import KalmanFilter
except ImportError:
    subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", "numpy", "filterpy"])
    import numpy as np
    import filterpy
    from filterpy.kalman import KalmanFilter

H, Q, SIGMA = 1e-4, 10.0, 0.1
RUST_SAMPLES = 100_000  # samples per criterion iteration (benches/criterion/kalman.rs)


def signal(n):
    rng = np.random.default_rng(2024)
    t = (np.arange(n) % 10_000) * H - 0.5
    return np.exp(-0.5 * (t / 0.02) ** 2) + rng.normal(0, SIGMA, n)


def time_filterpy(ys):
    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, H], [0.0, 1.0]])
    kf.H = np.array([[1.0, 0.0]])
    kf.Q = Q * np.array([[H**3 / 3, H**2 / 2], [H**2 / 2, H]])
    kf.R = np.array([[SIGMA**2]])
    kf.x = np.zeros((2, 1))
    kf.P = np.eye(2)
    zs = [np.array([[y]]) for y in ys]
    t0, c0 = time.perf_counter(), time.thread_time()
    for z in zs:
        kf.predict()
        kf.update(z)
    return (time.perf_counter() - t0) / len(ys), (time.thread_time() - c0) / len(ys)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--criterion-dir", default="target/criterion")
    a = ap.parse_args()
    ys = signal(a.samples)
    runs = [time_filterpy(ys) for _ in range(a.repeats)]
    wall = sorted(r[0] for r in runs)[len(runs) // 2]
    cpu = sorted(r[1] for r in runs)[len(runs) // 2]
    print(f"python {platform.python_version()}, numpy {np.__version__}, filterpy {filterpy.__version__}")
    print(f"FilterPy KalmanFilter predict()+update(): median wall {wall * 1e9:.0f} ns/step "
          f"({1 / wall / 1e3:.1f} k samples/s), thread CPU {cpu * 1e9:.0f} ns/step, "
          f"over {a.repeats} runs of {a.samples} samples")
    for bench in ("single_cv_filter", "single_cv_filter_full_covariance"):
        est = os.path.join(a.criterion_dir, "kalman", bench, "new", "estimates.json")
        if not os.path.exists(est):
            print(f"no criterion estimate at {est}: run the Rust bench first")
            continue
        with open(est) as f:
            e = json.load(f)
        rust = e["median"]["point_estimate"] / RUST_SAMPLES  # ns per step
        print(f"radnav kalman/{bench} (criterion median, wall): {rust:.2f} ns/step "
              f"({1e3 / rust:.1f} M samples/s); FilterPy/radnav wall ratio {wall * 1e9 / rust:.0f}x")


if __name__ == "__main__":
    main()
