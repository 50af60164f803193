#!/usr/bin/env python3
"""The statistical trial as a numpy user would write it (SPEC A.4 (a), A.7), for timing
against `radnav lander montecarlo`.

Same model as radnav's `paper-2mps` preset: four beams ψ = 70°, φ = 135°, 45°, −45°,
−135°; five-direction beam pattern with ω per beam and descent uniform in [7°, 8°]
(unit side vectors); level plane; 2 m/s from 4500 m; slots of 40.992 ms, beams in turn,
frequency rotation f1 → f2 → f3 per cycle (L = 2438, 1829, 1463 m); relative noise
σ_rel; the seed's scan (k = 4, Δ = 0.05, D̃ = 7300 m) on each beam's consecutive
residues with D_last the beam's previous range; switch to f4 (L = 800 m) once the
largest latest range is below 600 m; f4 residues resolved against D_last.

The statistics radnav's summary reports are computed too, so that both do the same
work: measurements and errors per frequency pair and per 500 m altitude band, the
squared error of the right resolutions per band, the SPEC A.4 pair prediction
erfc(M/(2√2·√(σ1² + σ2²))) summed per pair (scipy.special.erfc when scipy is installed,
else the Numerical Recipes erfcc in numpy, fractional error < 1.2e-7), and the
premature switches to f4 (a beam's latest range wrong at the switch).

Vectorised the way one would: all descents of a block at once (arrays of shape
(descents, beams)), the slot loop in Python over time, the scan vectorised over the
candidates. It uses numpy's own random generator (so its counts are statistically, not
bit-for-bit, comparable to radnav's). Prints one JSON line with the timing.

    python3 benches/compare/numpy_trial.py --descents 20 --sigma-rel 0.01
"""
import argparse
import json
import math
import time

import numpy as np

try:
    from scipy.special import erfc as _erfc

    ERFC = "scipy"
except ImportError:  # numpy alone: Numerical Recipes' erfcc (fractional error < 1.2e-7)
    ERFC = "numpy-nr"

    def _erfc(x):
        z = np.abs(x)
        t = 1.0 / (1.0 + 0.5 * z)
        p = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (
            -0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (
                -0.82215223 + t * 0.17087277))))))))
        r = t * np.exp(p)
        return np.where(x >= 0.0, r, 2.0 - r)


def common_step(l1, l2):
    """SPEC A.4: the pair's near-integer ratio p : q (q ≤ 12) and step M = (L1/p + L2/q)/2."""
    for qq in range(1, 13):
        pp = round(l1 / l2 * qq)
        if pp > 0 and abs(l1 / l2 - pp / qq) < 1e-3 * (l1 / l2) and math.gcd(pp, qq) == 1:
            return 0.5 * (l1 / pp + l2 / qq)
    raise ValueError("no near-integer ratio")


def beam_dirs(omega):
    """(descents, 4, 5, 3) unit directions: four side directions and the axis."""
    psi = math.radians(70.0)
    phis = np.radians([135.0, 45.0, -45.0, -135.0])
    u = np.stack([-np.sin(psi) * np.ones(4), np.cos(psi) * np.cos(phis), -np.cos(psi) * np.sin(phis)], axis=1)
    ex = np.array([1.0, 0.0, 0.0])
    e1 = np.cross(u, ex)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(e1, u)
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    t = np.tan(omega)[..., None]  # (D, 4, 1)
    q = np.stack([u + e1 * t, u - e1 * t, u + e2 * t, u - e2 * t, np.broadcast_to(u, t.shape[:-1] + (3,))], axis=2)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def run(descents, sigma_rel, seed):
    rng = np.random.default_rng(seed)
    L = np.array([2438.0, 1829.0, 1463.0, 800.0])
    K, DELTA, DMAX = 4, 0.05, 7300.0
    slot = 0.040992
    h0, v = 4500.0, 2.0
    n_slots = int(math.ceil((h0 / v) / slot))
    nb = 4
    omega = rng.uniform(math.radians(7.0), math.radians(8.0), size=(descents, nb))
    q = beam_dirs(omega)
    g = np.mean(1.0 / q[..., 0] * -1.0, axis=2)  # mean of 1/(−n·q), level plane n = +X
    # Per pair: candidate x values and the scan constants.
    pairs = {}
    for fo in range(3):
        fn = (fo + 1) % 3
        l1, l2 = L[fo], L[fn]
        xs = np.arange(0, K * int(DMAX // l1) + int(DMAX // l2) + 1)
        pairs[(fo, fn)] = (l1, l2, xs.astype(float), l1 + K * l2, common_step(l1, l2), fo)
    d_last = np.broadcast_to(h0 / np.sin(math.radians(70.0)), (descents, nb)).copy()
    last_b = np.full((descents, nb), np.nan)
    last_sigma = np.zeros((descents, nb))
    last_wrong = np.zeros((descents, nb), dtype=bool)
    switched = np.zeros(descents, dtype=bool)
    premature = 0
    errors = 0
    measurements = 0
    # per pair (f1f2, f2f3, f3f1): measurements, errors, predicted errors
    pair_m = np.zeros(3, dtype=np.int64)
    pair_e = np.zeros(3, dtype=np.int64)
    pair_p = np.zeros(3)
    # per 500 m altitude band: measurements, resolutions, errors, squared error of the
    # right ones
    band_m = np.zeros(10, dtype=np.int64)
    band_r = np.zeros(10, dtype=np.int64)
    band_e = np.zeros(10, dtype=np.int64)
    band_sq = np.zeros(10)
    k = 0
    cycle = 0
    while k < n_slots:
        f_rot = cycle % 3
        for b in range(nb):
            if k >= n_slots:
                break
            t = k * slot
            h = h0 - v * t
            d = h * g[:, b]
            l_now = np.where(switched, L[3], L[f_rot])
            sigma = sigma_rel * d
            noisy = d + sigma * rng.standard_normal(descents)
            bres = np.mod(noisy, l_now)
            n_true = np.round((noisy - bres) / l_now)
            measurements += descents
            band = min(int(max(h, 0.0) // 500.0), 9)
            band_m[band] += descents
            if cycle > 0:
                # f4 (switched descents): against D_last.
                n_f4 = np.maximum(0.0, np.round((d_last[:, b] - bres) / l_now))
                # Rotation pair: the seed's scan vectorised over candidates.
                fo = (cycle - 1) % 3
                l1, l2, xs, den, m_step, pi = pairs[(fo, f_rot)]
                b1 = last_b[:, b][:, None]
                b2 = bres[:, None]
                nbar = (xs[None, :] * l2 + b2 - b1) / den
                n1 = np.floor(nbar + 0.5)
                delta = nbar - n1
                n2 = xs[None, :] - K * n1
                ok = (n1 >= 0) & (n2 >= 0) & (n1 * l1 + b1 <= DMAX)
                a = np.where(ok, np.abs(delta), np.inf)
                order = np.argsort(a, axis=1, kind="stable")
                ib, is_ = order[:, 0], order[:, 1]
                rows = np.arange(descents)
                db = n1[rows, ib] * l1 + b1[:, 0]
                ds = n1[rows, is_] * l1 + b1[:, 0]
                margin = np.abs(delta[rows, ib] - delta[rows, is_])
                take_best = (margin >= DELTA) | (np.abs(db - d_last[:, b]) <= np.abs(ds - d_last[:, b]))
                n_pair = np.where(take_best, n2[rows, ib], n2[rows, is_])
                n = np.where(switched, n_f4, n_pair)
                rng_m = n * l_now + bres
                wrong = n != n_true
                n_wrong = int(np.count_nonzero(wrong))
                errors += n_wrong
                band_r[band] += descents
                band_e[band] += n_wrong
                e = rng_m - d
                band_sq[band] += float(np.sum(np.where(wrong, 0.0, e * e)))
                # the pair resolutions (not yet on f4) and their SPEC A.4 prediction
                rot = ~switched
                pair_m[pi] += int(np.count_nonzero(rot))
                pair_e[pi] += int(np.count_nonzero(wrong & rot))
                se = np.sqrt(last_sigma[:, b] ** 2 + sigma ** 2)
                pair_p[pi] += float(np.sum(np.where(rot, _erfc(m_step / (2.0 * math.sqrt(2.0) * se)), 0.0)))
                last_wrong[:, b] = wrong
                d_last[:, b] = rng_m
            last_b[:, b] = bres
            last_sigma[:, b] = sigma
            k += 1
        # switch test at the end of the cycle
        if cycle > 0:
            now = ~switched & (d_last.max(axis=1) < 600.0)
            premature += int(np.count_nonzero(now & last_wrong.any(axis=1)))
            switched |= now
        cycle += 1
    names = ["f1f2", "f2f3", "f3f1"]
    stats = {
        "by_pair": {names[i]: {"measurements": int(pair_m[i]), "errors": int(pair_e[i]),
                               "predicted_errors": float(pair_p[i])} for i in range(3)},
        "predicted_errors": float(pair_p.sum()),
        "premature_f4_switches": premature,
        "by_band": [{"measurements": int(band_m[i]), "errors": int(band_e[i]),
                     "rms_m": math.sqrt(band_sq[i] / max(band_r[i] - band_e[i], 1))} for i in range(10)],
        "erfc": ERFC,
    }
    return measurements, errors, stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--descents", type=int, default=20)
    ap.add_argument("--sigma-rel", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    m, e, stats = run(a.descents, a.sigma_rel, a.seed)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    print(json.dumps({
        "tool": "numpy",
        "descents": a.descents,
        "measurements": m,
        "resolution_errors": e,
        "wall_s": wall,
        "cpu_s": cpu,
        "ns_per_measurement_wall": wall * 1e9 / m,
        "ns_per_measurement_cpu": cpu * 1e9 / m,
        "numpy": np.__version__,
        **stats,
    }))


if __name__ == "__main__":
    main()
