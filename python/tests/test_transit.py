"""radnav.transit against a numpy forward model and the command line's own output."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import radnav
from conftest import same

A, B = 300.0, 400.0


def crossing_times(p0, v, r, a=A, b=B):
    """Entry and exit of the three channel circles by a track p0 + v·t (numpy)."""
    out = []
    for c in (np.array([b, a]), np.array([b, -a]), np.array([-b, -a])):
        d = c - p0
        vv = v @ v
        dv = d @ v
        disc = dv * dv - vv * (d @ d - r * r)
        assert disc > 0
        s = np.sqrt(disc)
        out += [(dv - s) / vv, (dv + s) / vv]
    return np.array(out)


def draw_tracks(rng, m):
    tracks, times = [], []
    while len(tracks) < m:
        ang = rng.uniform(-0.5, 0.5) + (np.pi if rng.random() < 0.5 else 0.0)
        speed = rng.uniform(500, 5000)
        v = speed * np.array([np.cos(ang), np.sin(ang)])
        y = rng.uniform(-150, 150)
        r = rng.uniform(700, 900)
        p0 = np.array([0.0, y]) - v * rng.uniform(-0.2, 0.2)
        try:
            t = crossing_times(p0, v, r)
        except AssertionError:
            continue
        tracks.append((p0, v, r))
        times.append(t)
    return tracks, np.array(times)


def test_solve_recovers_the_tracks_of_the_forward_model():
    rng = np.random.default_rng(11)
    tracks, times = draw_tracks(rng, 300)
    out = radnav.transit.solve(times, A, B)
    for i, (p0, v, r) in enumerate(tracks):
        np.testing.assert_allclose([out["l_mps"][i], out["m_mps"][i]], v, rtol=1e-7, atol=1e-6)
        np.testing.assert_allclose(out["r_m"][i], r, rtol=1e-7)
        np.testing.assert_allclose(out["v_f_mps"][i], np.hypot(*v), rtol=1e-7)
        # The reported point lies on the track at t0.
        p = p0 + v * out["t0_s"][i]
        np.testing.assert_allclose([out["x0_m"][i], out["y0_m"][i]], p, atol=1e-5 * np.hypot(*v))
    assert set(out["pair"]) <= {"1-2", "2-3"}


def test_solve_matches_the_cli_with_and_without_sigmas(cli):
    rng = np.random.default_rng(12)
    _, times = draw_tracks(rng, 60)
    out = radnav.transit.solve(times, A, B, x0_m=10.0)
    ans = cli.lines(["transit", "solve", "--a-m", A, "--b-m", B, "--x0-m", 10], [{"times_s": t.tolist()} for t in times])
    for i, a in enumerate(ans):
        for k in ["l_mps", "m_mps", "x0_m", "y0_m", "t0_s", "r_m", "v_f_mps", "mu_deg", "offset_m", "closure_s"]:
            same(out[k][i], a[k], 1e-12, f"{i}.{k}")
        assert out["pair"][i] == a["pair"]
    noisy = times + rng.normal(0, 1e-4, times.shape)
    out = radnav.transit.solve(noisy, A, B, sigma_t_s=1e-4)
    ans = cli.lines(["transit", "solve", "--a-m", A, "--b-m", B, "--sigma-t-s", "1e-4"], [{"times_s": t.tolist()} for t in noisy])
    for i, a in enumerate(ans):
        same(out["l_mps"][i], a["l_mps"], 1e-12)
        for k in ["v_f_mps", "mu_deg", "r_m", "t0_s"]:
            same(out["sigma_" + k][i], a["sigma"][k], 1e-9, f"{i}.sigma.{k}")
        for k in ["l_mps", "m_mps", "offset_m", "r_m", "x0_m", "y0_m", "t0_s", "v_f_mps", "mu_deg", "chi2", "p_value"]:
            same(out["lsq_" + k][i], a["lsq"][k], 1e-9, f"{i}.lsq.{k}")


def test_solve_errors(cli):
    msg = cli.error(["transit", "solve", "--a-m", "-1", "--b-m", "400"])
    with pytest.raises(ValueError) as e:
        radnav.transit.solve(np.zeros(6), -1.0, 400.0)
    assert str(e.value) == msg
    with pytest.raises(ValueError, match="6 values per row"):
        radnav.transit.solve(np.zeros((2, 5)), A, B)
    with pytest.raises(ValueError, match="^row 0: "):
        radnav.transit.solve([[0, 1, 2, 3, 4, 5]], A, B)


def read_echoes(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t_s", "ch1", "ch2", "ch3"]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return data[:, 0], data[:, 1:].T.copy()


@pytest.fixture(scope="module")
def paper_pass(tmp_path_factory, cli):
    out = tmp_path_factory.mktemp("pass")
    cli.run(["transit", "simulate", "--preset", "paper", "--seed", "4", "--out", out])
    return out


def test_simulate_equals_the_cli_files(paper_pass):
    t, ch = read_echoes(paper_pass / "echoes.csv")
    d = radnav.transit.simulate("paper", seed=4)
    assert d["channels"].shape == (3, t.size)
    np.testing.assert_array_equal(d["channels"], ch)
    np.testing.assert_allclose(d["t_s"], t, rtol=0, atol=6e-10)
    truth = json.loads((paper_pass / "truth.json").read_text())
    same(d["truth"], truth)


@pytest.mark.parametrize("filt", ["dual", "raw", "imm"])
def test_process_equals_the_cli_json(cli, paper_pass, filt):
    truth = json.loads((paper_pass / "truth.json").read_text())
    a, b = truth["a_m"], truth["b_m"]
    want = cli.json(["transit", "process", paper_pass / "echoes.csv", "--a-m", a, "--b-m", b, "--filter", filt, "--json"])
    t, ch = read_echoes(paper_pass / "echoes.csv")
    got = radnav.transit.process(t, ch, a, b, filter=filt)
    # Every key of the command line's result, with its value (computed from the same
    # samples, so to the last bit but for the JSON round trip).
    same(got, want, rel=1e-12)
    assert got["filtered"].shape == ch.shape


def test_process_errors(cli, paper_pass):
    t, ch = read_echoes(paper_pass / "echoes.csv")
    msg = cli.error(["transit", "process", paper_pass / "echoes.csv", "--a-m", "4000", "--b-m", "4000", "--threshold", "1.5"])
    with pytest.raises(ValueError) as e:
        radnav.transit.process(t, ch, 4000.0, 4000.0, threshold=1.5)
    assert str(e.value) == msg
    with pytest.raises(ValueError, match="unknown filter"):
        radnav.transit.process(t, ch, 4000.0, 4000.0, filter="bogus")
    with pytest.raises(ValueError, match="uniform"):
        t2 = t.copy()
        t2[5] += 0.3 * (t[1] - t[0])
        radnav.transit.process(t2, ch, 4000.0, 4000.0)
    with pytest.raises(ValueError, match="shape"):
        radnav.transit.process(t, ch[:2], 4000.0, 4000.0)
