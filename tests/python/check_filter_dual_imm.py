#!/usr/bin/env python3
"""Compare `radnav filter dual` and `radnav filter imm` with independent Python versions.

dual: two FilterPy KalmanFilters (narrow q_n, wide q_w; the SPEC B.6 model) and Wald's
test written here from SPEC B.6: S = ln sqrt(S1/S2) + y1^2/(2 S1) - y2^2/(2 S2),
ln A = ln((1-beta)/alpha), ln B = ln(beta/(1-alpha)), output starts narrow, the sum
restarts at the sample after each decision. Compared per line: the chosen filter, S,
the decisions, the switch count, both filters' states and the output state.

imm: FilterPy's IMMEstimator over the same two filters, Markov matrix
[[1-p, p], [p, 1-p]], mu0 = (1/2, 1/2); per line predict() then update(y). Compared per
line: combined x, P and the mode probabilities mu.

Usage (from the repository root):
    cargo build --release -p radnav-cli
    python3 tests/python/check_filter_dual_imm.py [PATH_TO_RADNAV] [--cases N] [--seed S]
"""
import argparse, json, math, subprocess, sys

try:
    import numpy as np
    from filterpy.kalman import KalmanFilter, IMMEstimator
except ImportError:
    subprocess.check_call([sys.executable, "-m", "pip", "install", "--quiet", "numpy", "filterpy"])
    import numpy as np
    from filterpy.kalman import KalmanFilter, IMMEstimator

TOL = 1e-9


def kf(h, q, r, x0, p0):
    f = KalmanFilter(dim_x=2, dim_z=1)
    f.F = np.array([[1.0, h], [0.0, 1.0]])
    f.H = np.array([[1.0, 0.0]])
    f.Q = q * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
    f.R = np.array([[r]])
    f.x = np.array([[x0[0]], [x0[1]]])
    f.P = p0 * np.eye(2)
    return f


def run(binary, args, ys):
    inp = "".join(json.dumps({"y": y}) + "\n" for y in ys)
    p = subprocess.run([binary] + args, input=inp, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"radnav {args} failed ({p.returncode}): {p.stderr.strip()}")
    return [json.loads(l) for l in p.stdout.splitlines()]


def err(a, b):
    return abs(a - b) / max(1.0, abs(b))


def fail(msg):
    print("FAIL " + msg)
    sys.exit(1)


def signal(rng, n, h, r):
    t = np.arange(n) * h
    c, w = t.mean(), max(0.05 * (t[-1] + h), 3 * h)
    pulse = rng.uniform(0.5, 5) * np.exp(-0.5 * ((t - c) / w) ** 2)
    return [float(v) for v in pulse + rng.normal(0, math.sqrt(r), n)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binary", nargs="?", default="target/release/radnav")
    ap.add_argument("--cases", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    total_switches = 0
    worst = 0.0
    for case in range(a.cases):
        h = float(10 ** rng.uniform(-4, -2))
        r = float(10 ** rng.uniform(-4, -1))
        qn = float(10 ** rng.uniform(-2, 2))
        qw = qn * float(10 ** rng.uniform(3, 7))
        x0 = [float(rng.normal(0, 0.3)), 0.0]
        p0 = float(10 ** rng.uniform(-2, 1))
        alpha, beta = float(rng.uniform(0.001, 0.1)), float(rng.uniform(0.001, 0.1))
        n = int(rng.integers(200, 1500))
        ys = signal(rng, n, h, r)
        common = [f"--dt={h!r}", f"--q-narrow={qn!r}", f"--q-wide={qw!r}", f"--r={r!r}",
                  f"--x0={x0[0]!r},{x0[1]!r}", f"--p0={p0!r}"]
        # --- dual ---
        got = run(a.binary, ["filter", "dual"] + common + [f"--alpha={alpha!r}", f"--beta={beta!r}"], ys)
        f1, f2 = kf(h, qn, r, x0, p0), kf(h, qw, r, x0, p0)
        ln_a, ln_b = math.log((1 - beta) / alpha), math.log(beta / (1 - alpha))
        total, choice, switches = 0.0, "narrow", 0
        for i, (y, o) in enumerate(zip(ys, got)):
            for f in (f1, f2):
                f.predict()
                f.update(np.array([[y]]))
            z1, s1, z2, s2 = f1.y[0, 0], f1.S[0, 0], f2.y[0, 0], f2.S[0, 0]
            s_k = 0.5 * math.log(s1 / s2) + 0.5 * z1 * z1 / s1 - 0.5 * z2 * z2 / s2
            total += s_k
            decided = None
            if total >= ln_a:
                decided = "wide"
            elif total <= ln_b:
                decided = "narrow"
            if decided is not None:
                if decided != choice:
                    switches += 1
                choice = decided
                total = 0.0
            e = max(err(o["llr"], s_k), err(o["x_narrow"][0], f1.x[0, 0]), err(o["x_wide"][0], f2.x[0, 0]),
                    err(o["x_narrow"][1], f1.x[1, 0]), err(o["x_wide"][1], f2.x[1, 0]),
                    err(o["innovation_var_narrow"], s1), err(o["innovation_var_wide"], s2))
            worst = max(worst, e)
            if e > TOL:
                fail(f"dual case {case} line {i + 1}: differs by {e:.3e}: {o}")
            if o["choice"] != choice or (o["decision"] is None) != (decided is None) or o["switches"] != switches:
                fail(f"dual case {case} line {i + 1}: radnav {o['choice']}/{o['decision']}/{o['switches']}, "
                     f"expected {choice}/{decided}/{switches} (sum {total})")
            want = f1.x if choice == "narrow" else f2.x
            if max(err(o["x"][k], want[k, 0]) for k in range(2)) > TOL:
                fail(f"dual case {case} line {i + 1}: output is not the chosen filter's state")
        total_switches += switches
        # --- imm ---
        p = float(10 ** rng.uniform(-3, -1))
        got = run(a.binary, ["filter", "imm"] + common + [f"--switch-prob={p!r}"], ys)
        imm = IMMEstimator([kf(h, qn, r, x0, p0), kf(h, qw, r, x0, p0)], np.array([0.5, 0.5]),
                           np.array([[1 - p, p], [p, 1 - p]]))
        for i, (y, o) in enumerate(zip(ys, got)):
            imm.predict()
            imm.update(np.array([[y]]))
            e = max([err(o["x"][k], imm.x[k, 0]) for k in range(2)]
                    + [err(o["p"][j][k], imm.P[j, k]) for j in range(2) for k in range(2)]
                    + [err(o["mu"][k], imm.mu[k]) for k in range(2)])
            worst = max(worst, e)
            if e > TOL:
                fail(f"imm case {case} line {i + 1}: differs by {e:.3e}: radnav {o} filterpy x={imm.x.ravel()} "
                     f"P={imm.P.tolist()} mu={imm.mu}")
    print(f"ok: {a.cases} cases of dual (Wald, {total_switches} switches in all) and IMM agree with "
          f"FilterPy-based references; worst relative difference {worst:.2e}")
    if total_switches == 0:
        fail("no switches in any case: the dual check exercised nothing")


if __name__ == "__main__":
    main()
