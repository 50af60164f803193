#!/usr/bin/env python3
"""The seed method's (f1, f2) failure probability on the real lattice, beside the SPEC A.4
pair formula, summed over one descent's (f1, f2) resolutions.

Why: the full 200 000-descent trial at sigma_rel = 0.03 counts 0.26 % more (f1, f2)
errors for `seed` than the pair formula 2Q(M/(2 sigma_e)) predicts (26 Poisson sigma),
while `crt` matches the formula. This script computes, independently of radnav's
resolvers, what SPEC A.4 (a)'s steps imply.

The model (SPEC A.4 (a), k = 4, D~ = 7300 m, printed L1 = 2438, L2 = 1829 m): delta of a
candidate is exactly (D2 - D1)/(L1 + k L2), so the scan keeps the admissible candidate
whose two ranges agree best. A competitor (n1 + a, n2 + b) of the true integers shifts
D2 - D1 by o = b L2 - a L1 and beats the truth iff |e + o| < |e|, e = v - u the difference
of the two measured ranges u = D1 + eps1, v = D2 + eps2. The nearest competitors are
(n1 + 1, n2 + 1) with o = L2 - L1 = -609 m (boundary e > 304.5 m) and, on the other side,
(n1 - 1, n2 - 1) with o = +609 m (e < -304.5 m, admissible when n1, n2 >= 1) or
(n1 + 2, n2 + 3) with o = 3 L2 - 2 L1 = +611 m (e < -305.5 m) — not +-M/2 = +-304.79 m,
the formula's boundary, because 2438 : 1829 is not exactly 4 : 3. (Every |delta_best -
delta_second| here is >= 0.0624 > Delta = 0.05, so D_last never enters.) The failure
probability of one resolution is integrated exactly over eps2 (normal CDF per n2 piece)
and numerically over eps1 (midpoint rule, NU points over +-8 sigma1), with the wraps of
both measured ranges and the admissibility rules (n >= 0, n1 L1 + B1 <= D~, x in
0..=x_max) applied per piece.

Usage (from the repository root):
    cargo build --release -p radnav-cli
    target/release/radnav lander simulate --preset paper-2mps --seed 1 --out /tmp/sim
    python3 tests/python/seed_pair_lattice.py /tmp/sim/measurements.csv 0.03 [NU]

Measured (2026-12-13, NU = 300 and 600 agree to 5 digits): sigma_rel 0.03 — formula
504.398, lattice 505.709 per descent, ratio 1.00260 (the trial: 1.00255); sigma_rel 0.01
— ratio 1.0222. Pure Python, no dependencies; about 5 minutes for NU = 300.
"""
import csv
import math
import sys

L1, L2, D_MAX, K = 2438.0, 1829.0, 7300.0, 4
DEN = L1 + K * L2
M = 0.5 * (L1 / 4 + L2 / 3)  # the trial's common step (radnav-lander common_step_m)
X_MAX = K * int(D_MAX // L1) + int(D_MAX // L2)


def q(z):
    return 0.5 * math.erfc(z / math.sqrt(2.0))


def boundaries(n1, n2, b1):
    """(b_plus, b_minus): the truth loses iff e > b_plus or e < -b_minus."""
    x_true = n2 + K * n1
    b_plus = b_minus = math.inf
    for x in range(0, X_MAX + 1):
        if x == x_true:
            continue
        # the scan's candidate for this x: n1' = round(n1_bar'), n1_bar' = n1_bar +
        # (x - x_true) L2 / den with n1_bar within |delta| < 0.1 of n1 (the rounding of
        # (x - x_true) L2 / den is never near a half-integer for the offsets that matter)
        a = round((x - x_true) * L2 / DEN)
        b = (x - x_true) - K * a
        n1c, n2c = n1 + a, n2 + b
        if n1c < 0 or n2c < 0 or n1c * L1 + b1 > D_MAX:
            continue
        o = b * L2 - a * L1
        if o < 0:
            b_plus = min(b_plus, -o / 2)
        elif o > 0:
            b_minus = min(b_minus, o / 2)
    return b_plus, b_minus


def normal_mass(lo, hi, mean, sigma):
    if hi <= lo:
        return 0.0
    r = sigma * math.sqrt(2.0)
    return 0.5 * (math.erf((hi - mean) / r) - math.erf((lo - mean) / r))


def failure_probability(d1, d2, s1, s2, nu):
    h = 16.0 * s1 / nu
    total = 0.0
    for i in range(nu):
        e1 = -8.0 * s1 + h * (i + 0.5)
        weight = math.exp(-0.5 * (e1 / s1) ** 2) * h / (s1 * math.sqrt(2 * math.pi))
        u = d1 + e1
        n1 = math.floor(u / L1)
        b1 = u - n1 * L1
        p = 0.0
        lo_n2 = max(math.floor((d2 - 9 * s2) / L2), 0)
        for n2 in range(lo_n2, math.floor((d2 + 9 * s2) / L2) + 1):
            b_plus, b_minus = boundaries(n1, n2, b1)
            v_lo, v_hi = n2 * L2, (n2 + 1) * L2
            p += normal_mass(max(v_lo, u + b_plus), v_hi, d2, s2)
            p += normal_mass(v_lo, min(v_hi, u - b_minus), d2, s2)
        total += weight * p
    return total


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    path, rel = sys.argv[1], float(sys.argv[2])
    nu = int(sys.argv[3]) if len(sys.argv) > 3 else 300
    last = {}
    pairs = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            beam, freq, d = r["beam"], r["frequency"], float(r["true_range_m"])
            prev = last.get(beam)
            last[beam] = (freq, d)
            if freq == "f2" and prev is not None and prev[0] == "f1":
                pairs.append((prev[1], d))
    formula = lattice = 0.0
    for d1, d2 in pairs:
        s1, s2 = rel * d1, rel * d2
        formula += 2.0 * q(M / 2.0 / math.hypot(s1, s2))
        lattice += failure_probability(d1, d2, s1, s2, nu)
    print(
        f"sigma_rel {rel}: {len(pairs)} (f1,f2) resolutions; predicted failures per descent: "
        f"pair formula {formula:.4f}, seed on the real lattice {lattice:.4f}, "
        f"ratio {lattice / formula:.5f}"
    )


if __name__ == "__main__":
    main()
