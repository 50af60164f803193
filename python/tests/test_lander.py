"""radnav.lander against numpy, brute force and the command line's own output."""

from __future__ import annotations

import math

import numpy as np
import pytest

import radnav
from conftest import same

L2 = [2438.0, 1829.0]
L3 = [2438.0, 1829.0, 1463.0]


def formula_beams(psi_deg, phi_deg):
    psi = np.radians(np.broadcast_to(psi_deg, np.shape(phi_deg)))
    phi = np.radians(phi_deg)
    return np.stack(
        [-np.sin(psi), np.cos(psi) * np.cos(phi), -np.cos(psi) * np.sin(phi)], axis=1
    )


def test_beams_follow_the_spec_formula():
    u = radnav.lander.beams()
    assert u.shape == (4, 3)
    np.testing.assert_allclose(u, formula_beams(70.0, [135, 45, -45, -135]), rtol=0, atol=1e-15)
    rng = np.random.default_rng(1)
    psi = rng.uniform(5, 85, 5)
    phi = rng.uniform(-180, 180, 5)
    u = radnav.lander.beams(psi, phi)
    np.testing.assert_allclose(u, formula_beams(psi, phi), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-15)


def test_velocity_is_the_least_squares_fit(cli):
    rng = np.random.default_rng(2)
    m = 200
    u = radnav.lander.beams(65.0)
    v = rng.normal(0, 30, (m, 3))
    rates = -(v @ u.T) + rng.normal(0, 0.05, (m, 4))
    rates[:20, 1] = np.nan  # a lost beam: three beams, no error velocity
    out = radnav.lander.velocity(rates, psi_deg=65.0)
    assert out["velocity_mps"].shape == (m, 3)
    for i in range(m):
        ok = ~np.isnan(rates[i])
        want, *_ = np.linalg.lstsq(-u[ok], rates[i, ok], rcond=None)
        np.testing.assert_allclose(out["velocity_mps"][i], want, rtol=1e-9, atol=1e-9)
    assert np.isnan(out["error_velocity_mps"][:20]).all()
    assert np.isfinite(out["error_velocity_mps"][20:]).all()
    assert (out["beams_used"][:20] == 3).all() and (out["beams_used"][20:] == 4).all()
    ans = cli.lines(
        ["lander", "velocity", "--psi-deg", "65"],
        [{"beam_range_rates_mps": [None if np.isnan(x) else x for x in r]} for r in rates[:40]],
    )
    for i, a in enumerate(ans):
        same(out["velocity_mps"][i].tolist(), a["velocity_mps"], 1e-13)
        same(out["error_velocity_mps"][i], a["error_velocity_mps"], 1e-9)
        same(out["residuals_mps"][i].tolist(), a["residuals_mps"], 1e-9)


def test_velocity_single_row_and_errors(cli):
    one = radnav.lander.velocity([-1.8794, -1.8794, -1.8794, -1.8794])
    assert one["velocity_mps"].shape == (3,)
    with pytest.raises(ValueError) as e:
        radnav.lander.velocity([[1.0, np.nan, np.nan, 1.0]])
    assert str(e.value).startswith("row 0: ")
    msg = cli.error(["lander", "velocity", "--psi-deg", "95"], "")
    with pytest.raises(ValueError, match=None) as e:
        radnav.lander.velocity([[1.0, 1.0, 1.0, 1.0]], psi_deg=95.0)
    assert str(e.value) == msg
    with pytest.raises(TypeError):
        radnav.lander.velocity([["a", "b", "c", "d"]])


def plane_ranges(u, n, h):
    c = u @ n
    return -h / c


@pytest.mark.parametrize("method", ["lsq", "seed"])
def test_normal_recovers_the_plane_and_matches_the_cli(cli, method):
    rng = np.random.default_rng(3)
    u = radnav.lander.beams()
    m = 100
    normals = []
    ranges = []
    heights = rng.uniform(100, 4000, m)
    for i in range(m):
        n = np.array([1.0, *rng.normal(0, 0.15, 2)])
        n /= np.linalg.norm(n)
        normals.append(n)
        # The instrument is above the plane {p: n·p = -h}: the normal toward +X.
        ranges.append(plane_ranges(u, n, heights[i]) * (1 + rng.normal(0, 1e-3, 4)))
    ranges = np.array(ranges)
    out = radnav.lander.normal(ranges, method=method)
    if method == "lsq":
        # Brute force: the plane fit of SPEC A.6 by numpy: 1/D_i = u_i·g, g = −n/h.
        for i in range(m):
            g, *_ = np.linalg.lstsq(u, 1.0 / ranges[i], rcond=None)
            want = -g / np.linalg.norm(g)
            np.testing.assert_allclose(out["normal"][i], want, atol=1e-9)
            np.testing.assert_allclose(out["height_m"][i], 1 / np.linalg.norm(g), rtol=1e-9)
        # Noise-free ranges: the plane itself.
        exact = np.array([plane_ranges(u, normals[i], heights[i]) for i in range(m)])
        o = radnav.lander.normal(exact, method="lsq")
        np.testing.assert_allclose(o["normal"], np.array(normals), atol=1e-12)
        np.testing.assert_allclose(o["height_m"], heights, rtol=1e-12)
    ans = cli.lines(
        ["lander", "normal", "--method", method], [{"ranges_m": r.tolist()} for r in ranges]
    )
    for i, a in enumerate(ans):
        same(out["normal"][i].tolist(), a["normal"], 1e-12)
        same(out["theta_xy_deg"][i], a["theta_xy_deg"], 1e-9)
        same(out["theta_xz_deg"][i], a["theta_xz_deg"], 1e-9)
        if "height_m" in a:
            same(out["height_m"][i], a["height_m"], 1e-12)


def draw_epochs(rng, l, m, sigma_rel, d_max=7000.0):
    d = rng.uniform(50, d_max, m)
    eps = d[:, None] * rng.normal(0, sigma_rel, (m, len(l)))
    b = np.mod(d[:, None] + eps, np.array(l))
    return d, b


def cli_resolve(cli, method, l, rows, extra=()):
    args = ["lander", "resolve", "--method", method, "--half-wavelengths-m", ",".join(map(str, l)), *extra]
    return cli.lines(args, rows)


def check_against_cli(out, ans):
    assert len(ans) == len(out["range_m"])
    for i, a in enumerate(ans):
        assert "error" not in a, a
        same(out["range_m"][i], a["range_m"], 1e-12, f"row {i} range_m")
        assert out["n"][i].tolist() == a["n"], i
        assert out["status"][i] == a["status"], i
        same(out["margin"][i], a["margin"], 1e-9, f"row {i} margin")


def test_seed_resolve_matches_the_cli_with_and_without_prior(cli):
    rng = np.random.default_rng(4)
    d, b = draw_epochs(rng, L2, 300, 0.01)
    prior = d + rng.normal(0, 40, d.size)
    prior[::3] = np.nan
    out = radnav.lander.resolve(b, L2, "seed", d_last_m=prior)
    rows = []
    for i in range(len(d)):
        r = {"residues_m": b[i].tolist()}
        if not np.isnan(prior[i]):
            r["prior_m"] = prior[i]
        rows.append(r)
    check_against_cli(out, cli_resolve(cli, "seed", L2, rows))
    # Noise-free epochs within the bound: the true range (brute force: every candidate).
    d0 = rng.uniform(50, 7200, 200)
    b0 = np.mod(d0[:, None], np.array(L2))
    o0 = radnav.lander.resolve(b0, L2, "seed", k=-1)
    ok = o0["status"] == "fixed"
    assert ok.mean() > 0.9
    np.testing.assert_allclose(o0["range_m"][ok], d0[ok], rtol=1e-9)


def test_crt_resolve_matches_the_cli_and_brute_force(cli):
    rng = np.random.default_rng(5)
    d, b = draw_epochs(rng, L3, 300, 0.003)
    out = radnav.lander.resolve(b, L3, "crt")
    ans = cli_resolve(cli, "crt", L3, [{"residues_m": r.tolist()} for r in b])
    check_against_cli(out, ans)
    for i, a in enumerate(ans):
        assert bool(out["inside"][i]) == a["inside"]
        same(out["bound_m"][i], a["bound_m"], 1e-12)
    # Brute force: the range below D̃ whose residues are nearest (every 0.5 m).
    grid = np.arange(0.0, 7300.0, 0.5)
    for i in range(40):
        dist = np.zeros_like(grid)
        for j, lj in enumerate(L3):
            e = np.mod(grid - b[i, j], lj)
            dist = np.maximum(dist, np.minimum(e, lj - e))
        best = grid[np.argmin(dist)]
        if out["inside"][i]:
            assert abs(out["range_m"][i] - best) < 0.01 * best + 30, (i, out["range_m"][i], best)


def test_ml_resolve_matches_the_cli_with_sigmas_and_priors(cli):
    rng = np.random.default_rng(6)
    d, b = draw_epochs(rng, L3, 200, 0.005)
    sig = np.maximum(d, 50)[:, None] * 0.005 * np.ones(3)
    prior = d + rng.normal(0, 30, d.size)
    prior[::2] = np.nan
    psig = np.where(np.isnan(prior), np.nan, 30.0)
    out = radnav.lander.resolve(b, L3, "ml", sigmas_m=sig, prior_m=prior, prior_sigma_m=psig)
    rows = []
    for i in range(len(d)):
        r = {"residues_m": b[i].tolist(), "sigmas_m": sig[i].tolist()}
        if not np.isnan(prior[i]):
            r["prior_m"] = prior[i]
            r["prior_sigma_m"] = 30.0
        rows.append(r)
    ans = cli_resolve(cli, "ml", L3, rows)
    check_against_cli(out, ans)
    for i, a in enumerate(ans):
        same(out["cost_best"][i], a["cost_best"], 1e-9)
        same(out["cost_second"][i], a["cost_second"], 1e-9)
        same(out["p_wrong"][i], a["p_wrong"], 1e-9)


def test_resolve_errors_carry_the_cli_message(cli):
    msg = cli.error(["lander", "resolve", "--method", "seed", "--half-wavelengths-m", "2438,1829,1463"])
    with pytest.raises(ValueError) as e:
        radnav.lander.resolve([[1.0, 2.0, 3.0]], L3, "seed")
    assert str(e.value) == msg
    msg = cli.error(["lander", "resolve", "--method", "seed", "--half-wavelengths-m", "2438,1829", "--delta", "2"])
    with pytest.raises(ValueError) as e:
        radnav.lander.resolve([[1.0, 2.0]], L2, "seed", delta=2.0)
    assert str(e.value) == msg
    # A bad row: the message of the command line's error line, with the row.
    bad = {"residues_m": [3000.0, 1.0]}
    a = cli_resolve(cli, "seed", L2, [bad])[0]
    with pytest.raises(ValueError) as e:
        radnav.lander.resolve([[1.0, 2.0], [3000.0, 1.0]], L2, "seed")
    assert a["error"].startswith("line 1: ")
    assert str(e.value) == "row 1: " + a["error"][len("line 1: "):]
    with pytest.raises(ValueError, match="prior_sigma_m given without prior_m"):
        radnav.lander.resolve([[1.0, 2.0]], L2, "ml", prior_sigma_m=3.0)
    with pytest.raises(TypeError):
        radnav.lander.resolve([[1.0, 2.0]], L2, "seed", k=1.5)
    with pytest.raises(ValueError):
        radnav.lander.resolve([[1.0, 2.0]], L2, "nope")


@pytest.mark.parametrize("method,l", [("seed", L2), ("crt", L3), ("ml", L3)])
def test_resolve_answers_every_row_of_a_large_batch(method, l):
    # More rows than one chunk of the parallel loop: the last rows are answered too.
    rng = np.random.default_rng(8)
    d = rng.uniform(50, 7200, 30000)
    b = np.mod(d[:, None], np.array(l))
    out = radnav.lander.resolve(b, l, method, k=-1) if method == "seed" else radnav.lander.resolve(b, l, method)
    ok = out["status"] == "fixed"
    assert ok[-1000:].mean() > 0.5
    np.testing.assert_allclose(out["range_m"][ok], d[ok], rtol=1e-6)
    # The contract of the arrays: str statuses, int64 integers (M, K), plain arrays.
    assert out["status"].dtype == np.dtype("<U6") and out["status"].shape == (30000,)
    assert set(np.unique(out["status"])) <= {"fixed", "prior", "held", "failed"}
    assert out["n"].dtype == np.int64 and out["n"].shape == (30000, len(l))
    if method == "crt":
        assert out["inside"].dtype == np.bool_
    for v in out.values():
        assert v.flags.c_contiguous and v.flags.writeable and v.flags.owndata
    for i in (0, 12345, 29999):
        one = radnav.lander.resolve(b[i], l, method, k=-1) if method == "seed" else radnav.lander.resolve(b[i], l, method)
        for key in one:
            np.testing.assert_array_equal(one[key], out[key][i])


def test_resolve_of_no_rows_gives_empty_arrays():
    out = radnav.lander.resolve(np.empty((0, 3)), L3, "ml")
    assert out["range_m"].shape == (0,) and out["n"].shape == (0, 3)
    assert out["status"].shape == (0,) and out["p_wrong"].shape == (0,)


def test_resolve_is_independent_of_the_thread_count():
    rng = np.random.default_rng(7)
    _, b = draw_epochs(rng, L2, 20000, 0.01)
    a = radnav.lander.resolve(b, L2, "seed", threads=1)
    c = radnav.lander.resolve(b, L2, "seed")
    for k in a:
        np.testing.assert_array_equal(a[k], c[k])


def test_help_reads_like_the_cli():
    doc = radnav.lander.resolve.__doc__
    for word in ["seed", "crt", "ml", "half_wavelengths_m", "max_range_m", "fixed", "held", "margin", "m"]:
        assert word in doc


def read_csv(path):
    import csv

    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_simulate_gives_the_cli_tables_and_summary(cli, tmp_path):
    out = tmp_path / "run"
    cli.run(["lander", "simulate", "--preset", "paper-50mps", "--seed", "3", "--out", out])
    d = radnav.lander.simulate("paper-50mps", seed=3)
    for name, key in (("measurements.csv", "measurements"), ("estimates.csv", "estimates")):
        header, rows = read_csv(out / name)
        cols = d[key]
        assert list(cols) == header
        for j, h in enumerate(header):
            col = cols[h]
            assert len(col) == len(rows)
            cells = [r[j] for r in rows]
            if col.dtype.kind == "U":
                assert col.tolist() == cells, h
            elif col.dtype.kind == "i":
                assert col.tolist() == [int(c) for c in cells], h
            else:
                want = np.array([float(c) if c else np.nan for c in cells])
                np.testing.assert_array_equal(col, want, err_msg=h)
    import json

    summary = json.loads((out / "summary.json").read_text())
    summary.pop("files")
    same(d["summary"], summary)


def test_simulate_takes_a_scenario_file_or_text(tmp_path):
    text = radnav.lander.preset("paper-50mps")
    p = tmp_path / "s.toml"
    p.write_text(text)
    a = radnav.lander.simulate(scenario=p, seed=2)
    b = radnav.lander.simulate(scenario=text, seed=2)
    np.testing.assert_array_equal(a["measurements"]["range_m"], b["measurements"]["range_m"])
    with pytest.raises(ValueError):
        radnav.lander.simulate(scenario=text.replace("seed = 1", "seed = 1\nbogus_key = 3"))


VOLATILE = {"wall_s", "ns_per_slot_per_core", "threads"}


@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"method": "crt", "noise_rel": 0.03},
        {"beams": 1, "shard": "1/3"},
    ],
)
def test_montecarlo_equals_the_cli_summary(cli, extra):
    args = ["lander", "montecarlo", "--preset", "paper-2mps", "--descents", "24", "--seed", "9", "--json"]
    for k, v in extra.items():
        args += [f"--{k.replace('_', '-')}", v]
    want = cli.json(args)
    got = radnav.lander.montecarlo("paper-2mps", descents=24, seed=9, **extra)
    assert set(got) == set(want)
    for k in want:
        if k not in VOLATILE:
            same(got[k], want[k], path=k)


def test_montecarlo_is_the_same_on_two_python_threads():
    import threading

    res = [None, None]

    def run(i):
        res[i] = radnav.lander.montecarlo(descents=16, seed=4, threads=1)

    ts = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for k in res[0]:
        if k not in VOLATILE:
            assert res[0][k] == res[1][k], k


def test_montecarlo_errors():
    with pytest.raises(ValueError, match="--descents: must be at least 1"):
        radnav.lander.montecarlo(descents=0, seed=1)
    with pytest.raises(ValueError, match="--beams"):
        radnav.lander.montecarlo(descents=1, seed=1, beams=2)
    with pytest.raises(ValueError, match="--shard"):
        radnav.lander.montecarlo(descents=1, seed=1, shard="3/2")
    with pytest.raises(TypeError):
        radnav.lander.montecarlo(descents="10", seed=1)


def test_ctrl_c_stops_montecarlo_with_keyboardinterrupt(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    code = (
        "import radnav, sys, time\n"
        "print('start', flush=True)\n"
        "t = time.time()\n"
        "try:\n"
        "    radnav.lander.montecarlo(descents=10**7, seed=1, threads=1)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', round(time.time() - t, 1), flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    try:
        rc = p.wait(timeout=60)
    finally:
        p.kill()
    assert rc == 3
    assert p.stdout.read().startswith("interrupted")
