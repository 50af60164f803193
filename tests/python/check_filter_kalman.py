#!/usr/bin/env python3
"""Compare `radnav filter kalman` with FilterPy's KalmanFilter on random signals.

FilterPy (an independent implementation) is set up exactly as the CLI contract says
(SPEC B.6 / section 6): F = [[1, h], [0, 1]], H = [[1, 0]], Q = q*[[h^3/3, h^2/2],
[h^2/2, h]], R = r, x = x0, P = p0*I; each line predict() then update(y). FilterPy's
update is the Joseph form. Compared per line: state x, covariance P, innovation (FilterPy
`y`) and its variance (FilterPy `S`), to 1e-9 (absolute, or relative for values > 1).

Usage (from the repository root):
    cargo build --release -p radnav-cli
    python3 tests/python/check_filter_kalman.py [PATH_TO_RADNAV] [--cases N] [--seed S]
Installs filterpy and numpy with pip if they are missing. Exit 0 when all cases agree.
"""
import argparse, json, subprocess, sys

try:
    import numpy as np
    from filterpy.kalman import KalmanFilter
except ImportError:
    subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", "numpy", "filterpy"])
    import numpy as np
    from filterpy.kalman import KalmanFilter

TOL = 1e-9


def filterpy_run(h, q, r, x0, p0, ys):
    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.F = np.array([[1.0, h], [0.0, 1.0]])
    kf.H = np.array([[1.0, 0.0]])
    kf.Q = q * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
    kf.R = np.array([[r]])
    kf.x = np.array([[x0[0]], [x0[1]]])
    kf.P = p0 * np.eye(2)
    out = []
    for y in ys:
        kf.predict()
        kf.update(np.array([[y]]))
        out.append((kf.x.ravel().copy(), kf.P.copy(), float(kf.y[0, 0]), float(kf.S[0, 0])))
    return out


def radnav_run(binary, h, q, r, x0, p0, ys):
    args = [binary, "filter", "kalman", f"--dt={h!r}", f"--q={q!r}", f"--r={r!r}",
            f"--x0={x0[0]!r},{x0[1]!r}", f"--p0={p0!r}"]
    inp = "".join(json.dumps({"y": y}) + "\n" for y in ys)
    p = subprocess.run(args, input=inp, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"radnav failed ({p.returncode}): {p.stderr.strip()}")
    return [json.loads(l) for l in p.stdout.splitlines()]


def err(a, b):
    return abs(a - b) / max(1.0, abs(b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary", nargs="?", default="target/release/radnav")
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--extreme", action="store_true",
                    help="wider parameter ranges (p0 to 1e6, q to 1e8, r from 1e-6, 3000 lines)")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    worst = {"x": 0.0, "p": 0.0, "innovation": 0.0, "innovation_var": 0.0}
    for case in range(a.cases):
        e = a.extreme
        h = float(10 ** rng.uniform(-5 if e else -4, 0))
        q = float(10 ** rng.uniform(-3, 8 if e else 6)) if case % 7 else 0.0
        r = float(10 ** rng.uniform(-6 if e else -4, 1))
        x0 = [float(rng.normal(0, 3)), float(rng.normal(0, 3))]
        p0 = float(10 ** rng.uniform(-3, 6 if e else 4))
        n = int(rng.integers(1, 3000 if e else 400))
        t = np.arange(n) * h
        # a pulse, a ramp and noise, so the filter sees fast and slow parts
        ys = (np.exp(-0.5 * ((t - t.mean()) / (0.1 * (t[-1] + h))) ** 2) * rng.uniform(0.1, 10)
              + rng.normal(0, 1) * t + rng.normal(0, np.sqrt(r), n))
        ys = [float(y) for y in ys]
        ref = filterpy_run(h, q, r, x0, p0, ys)
        got = radnav_run(a.binary, h, q, r, x0, p0, ys)
        assert len(got) == len(ref), f"case {case}: {len(got)} lines, expected {len(ref)}"
        for i, ((x, P, z, S), o) in enumerate(zip(ref, got)):
            e = {
                "x": max(err(o["x"][k], x[k]) for k in range(2)),
                "p": max(err(o["p"][j][k], P[j, k]) for j in range(2) for k in range(2)),
                "innovation": err(o["innovation"], z),
                "innovation_var": err(o["innovation_var"], S),
            }
            for k, v in e.items():
                worst[k] = max(worst[k], v)
                if v > TOL:
                    print(f"FAIL case {case} (h={h}, q={q}, r={r}, x0={x0}, p0={p0}) line {i + 1}: "
                          f"{k} differs by {v:.3e}: radnav {o} filterpy x={x} P={P.tolist()} y={z} S={S}")
                    sys.exit(1)
    print(f"ok: {a.cases} random cases agree with FilterPy; worst relative differences: "
          + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))


if __name__ == "__main__":
    main()
