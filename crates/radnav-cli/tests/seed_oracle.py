#!/usr/bin/env python3
"""Independent oracle for `radnav lander resolve --method seed` (SPEC A.4 (a)), written
from the SPEC's steps with plain Python floats. Feeds thousands of noisy cases over the
three seed pairs (both printed and exact-c half-wavelengths) and several k through the
CLI and compares status, n, range and margin exactly.
Usage: seed_oracle.py [PATH_TO_RADNAV] [CASES_PER_SETTING]"""
import json, math, random, subprocess, sys

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/debug/radnav"
N = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
C = 299792458.0
PRINTED = [2438.0, 1829.0, 1463.0]
EXACT = [C / (2 * f) for f in (61.52e3, 82.03e3, 102.50e3)]

def seed(L1, L2, B1, B2, k, Dt, Delta, Dlast):
    if k == -1:
        xs = range(-math.floor(Dt / L1), math.floor(Dt / L2) + 1)
    elif k == 0:
        xs = range(0, math.floor(Dt / L2) + 1)
    else:
        xs = range(0, k * math.floor(Dt / L1) + math.floor(Dt / L2) + 1)
    c = []
    for x in xs:
        nb = (x * L2 + B2 - B1) / (L1 + k * L2)
        n1 = math.floor(nb + 0.5)
        d = nb - n1
        n2 = x - k * n1
        if n1 < 0 or n2 < 0 or n1 * L1 + B1 > Dt:
            continue
        c.append((abs(d), x, n1, n2, d))
    c.sort(key=lambda t: (t[0], t[1]))
    if not c:
        return ("failed", [], None, None)
    if len(c) == 1:
        return ("fixed", [c[0][2], c[0][3]], c[0][2] * L1 + B1, None)
    b, s = c[0], c[1]
    m = abs(b[4] - s[4])
    if m >= Delta:
        return ("fixed", [b[2], b[3]], b[2] * L1 + B1, m)
    if Dlast is None:
        return ("failed", [b[2], b[3]], b[2] * L1 + B1, m)
    db, ds = b[2] * L1 + B1, s[2] * L1 + B1
    pick = b if abs(db - Dlast) <= abs(ds - Dlast) else s
    return ("prior", [pick[2], pick[3]], pick[2] * L1 + B1, m)

rng = random.Random(20261213)
bad = total = 0
for Ls in (PRINTED, EXACT):
    for (i, j) in ((0, 1), (1, 2), (2, 0)):
        L1, L2 = Ls[i], Ls[j]
        for k in (-1, 0, 1, 2, 4):
            for Delta in (0.05, 0.1):
                cases, lines = [], []
                for _ in range(N):
                    D = rng.uniform(0, 7300)
                    s = rng.choice([0.0, 0.005, 0.01, 0.03]) * D
                    B1 = (D + rng.gauss(0, s)) % L1
                    B2 = (D + rng.gauss(0, s)) % L2
                    if rng.random() < 0.1:  # grid values: exact ties happen
                        B1 = float(rng.randrange(int(L1)))
                        B2 = float(rng.randrange(int(L2)))
                    if B1 >= L1 or B2 >= L2:
                        continue
                    Dlast = rng.choice([None, D + rng.gauss(0, 100), B1 + L1 * (rng.randrange(3) + 0.5)])
                    inp = {"residues_m": [B1, B2]}
                    if Dlast is not None:
                        inp["prior_m"] = Dlast
                    cases.append((B1, B2, Dlast))
                    lines.append(json.dumps(inp))
                p = subprocess.run([BIN, "lander", "resolve", "--method", "seed", "--half-wavelengths-m",
                                    f"{L1!r},{L2!r}", "--max-range-m", "7300", f"--k={k}", "--delta", repr(Delta)],
                                   input="\n".join(lines) + "\n", capture_output=True, text=True)
                outs = [json.loads(l) for l in p.stdout.splitlines()]
                assert len(outs) == len(cases), p.stderr
                for (B1, B2, Dl), o in zip(cases, outs):
                    total += 1
                    st, n, rng_m, m = seed(L1, L2, B1, B2, k, 7300.0, Delta, Dl)
                    ok = o["status"] == st and o["n"] == n and (rng_m is None or o["range_m"] == rng_m) \
                        and (m is None and o["margin"] is None or o["margin"] == m)
                    if not ok:
                        bad += 1
                        if bad < 10:
                            print("MISMATCH", L1, L2, k, Delta, B1, B2, Dl, o, (st, n, rng_m, m))
print(f"{total} cases, {bad} mismatches")
sys.exit(1 if bad else 0)
