"""radnav.filter against FilterPy's KalmanFilter loop and the command line's output."""

from __future__ import annotations

import numpy as np
import pytest

import radnav
from conftest import same

filterpy = pytest.importorskip("filterpy.kalman")


def cv(dt, q, r):
    F = np.array([[1.0, dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    return F, H, Q, np.array([[r]])


def filterpy_run(y, dt, q, r, x0, p0):
    kf = filterpy.KalmanFilter(dim_x=2, dim_z=1)
    kf.F, kf.H, kf.Q, kf.R = cv(dt, q, r)
    kf.x = np.array(x0, dtype=float).reshape(2, 1)
    kf.P = np.eye(2) * p0
    xs, ps, nis = [], [], []
    for v in y:
        kf.predict()
        if np.isnan(v):
            nis.append(np.nan)
        else:
            kf.update(np.array([[v]]))
            nis.append((kf.y.T @ np.linalg.inv(kf.S) @ kf.y).item())
        xs.append(kf.x.ravel().copy())
        ps.append(kf.P.copy())
    return np.array(xs), np.array(ps), np.array(nis)


def series(rng, m, s, dt=0.01):
    t = np.arange(s) * dt
    sig = np.exp(-((t[None, :] - rng.uniform(0.2, 0.8, (m, 1)) * t[-1]) ** 2) / 0.02)
    return sig + rng.normal(0, 0.1, (m, s))


def test_kalman_equals_filterpy_on_batches_with_missing_samples():
    rng = np.random.default_rng(21)
    y = series(rng, 6, 400)
    y[:, 50:60] = np.nan
    y[2, ::7] = np.nan
    out = radnav.filter.kalman(y, dt=0.01, q=3.0, r=0.01, x0=(0.1, -0.2), p0=2.0)
    assert out["x"].shape == (6, 400, 2) and out["P"].shape == (6, 400, 2, 2)
    for i in range(6):
        x, p, nis = filterpy_run(y[i], 0.01, 3.0, 0.01, (0.1, -0.2), 2.0)
        np.testing.assert_allclose(out["x"][i], x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out["P"][i], p, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(out["nis"][i], nis, rtol=1e-9, atol=1e-12)
    one = radnav.filter.kalman(y[3], dt=0.01, q=3.0, r=0.01, x0=(0.1, -0.2), p0=2.0)
    np.testing.assert_array_equal(one["x"], out["x"][3])


def test_kalman_without_missing_samples_shares_p_and_equals_filterpy():
    rng = np.random.default_rng(25)
    y = series(rng, 4, 300)
    out = radnav.filter.kalman(y, dt=0.01, q=3.0, r=0.01, p0=2.0, innovations=True)
    assert out["P"].shape == (4, 300, 2, 2) and out["innovation_var"].shape == (4, 300)
    for i in range(4):
        x, p, nis = filterpy_run(y[i], 0.01, 3.0, 0.01, (0.0, 0.0), 2.0)
        np.testing.assert_allclose(out["x"][i], x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out["P"][i], p, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(out["nis"][i], nis, rtol=1e-9, atol=1e-12)
        one = radnav.filter.kalman(y[i], dt=0.01, q=3.0, r=0.01, p0=2.0, innovations=True)
        for k in one:
            np.testing.assert_array_equal(one[k], out[k][i])


def test_kalman_matches_the_cli(cli):
    rng = np.random.default_rng(22)
    y = series(rng, 1, 200)[0]
    out = radnav.filter.kalman(y, dt=0.01, q=1.0, r=0.1, x0=(0.0, 0.0), p0=1.0, innovations=True)
    ans = cli.lines(["filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--x0", "0,0", "--p0", "1"], [{"y": v} for v in y])
    for k, a in enumerate(ans):
        same(out["x"][k].tolist(), a["x"], 1e-12)
        same(out["P"][k].tolist(), a["p"], 1e-12)
        same(out["nis"][k], a["nis"], 1e-12)
        same(out["innovation"][k], a["innovation"], 1e-12)


def test_kalman_errors(cli):
    msg = cli.error(["filter", "kalman", "--dt", "0", "--q", "1", "--r", "0.1", "--p0", "1"])
    with pytest.raises(ValueError) as e:
        radnav.filter.kalman([1.0], dt=0.0, q=1.0, r=0.1, p0=1.0)
    assert str(e.value) == msg
    msg = cli.error(["filter", "kalman", "--dt", "0.01", "--q", "1", "--r", "0.1", "--p0", "-1"])
    with pytest.raises(ValueError) as e:
        radnav.filter.kalman([1.0], dt=0.01, q=1.0, r=0.1, p0=-1.0)
    assert str(e.value) == msg


DUAL = dict(dt=0.001, q_narrow=1.0, q_wide=1e6, r=0.01, x0=(0.0, 0.0), p0=1.0)
DUAL_ARGS = ["--dt", "0.001", "--q-narrow", "1", "--q-wide", "1e6", "--r", "0.01", "--x0", "0,0", "--p0", "1"]


def test_dual_matches_the_cli(cli):
    rng = np.random.default_rng(23)
    y = series(rng, 3, 300, dt=0.001)
    y[:, 150:] += 2.0  # a step the wide filter follows
    out = radnav.filter.dual(y, alpha=0.01, beta=0.01, **DUAL)
    for i in range(3):
        ans = cli.lines(["filter", "dual", *DUAL_ARGS, "--alpha", "0.01", "--beta", "0.01"], [{"y": v} for v in y[i]])
        for k, a in enumerate(ans):
            same(out["x"][i, k].tolist(), a["x"], 1e-12)
            assert out["choice"][i, k] == a["choice"]
            same(out["llr"][i, k], a["llr"], 1e-9)
            assert bool(out["decision"][i, k]) == (a["decision"] is not None)
            same(out["x_narrow"][i, k].tolist(), a["x_narrow"], 1e-12)
        assert out["switches"][i] == ans[-1]["switches"]
    assert out["wide"].any()


def test_imm_matches_the_cli(cli):
    rng = np.random.default_rng(24)
    y = series(rng, 2, 300, dt=0.001)
    out = radnav.filter.imm(y, switch_prob=0.02, **DUAL)
    for i in range(2):
        ans = cli.lines(["filter", "imm", *DUAL_ARGS, "--switch-prob", "0.02"], [{"y": v} for v in y[i]])
        for k, a in enumerate(ans):
            same(out["x"][i, k].tolist(), a["x"], 1e-12)
            same(out["P"][i, k].tolist(), a["p"], 1e-12)
            same(out["mu"][i, k].tolist(), a["mu"], 1e-12)
            same(out["log_likelihood"][i, k], a["log_likelihood"], 1e-12)
    np.testing.assert_allclose(out["mu"].sum(axis=-1), 1.0, atol=1e-12)


def test_dual_and_imm_errors(cli):
    msg = cli.error(["filter", "dual", "--dt", "0.001", "--q-narrow", "5", "--q-wide", "1", "--r", "0.01", "--p0", "1"])
    with pytest.raises(ValueError) as e:
        radnav.filter.dual([1.0], dt=0.001, q_narrow=5.0, q_wide=1.0, r=0.01, p0=1.0)
    assert str(e.value) == msg
    with pytest.raises(ValueError, match="no missing samples"):
        radnav.filter.imm([1.0, np.nan], **DUAL)
    with pytest.raises(ValueError, match="--switch-prob"):
        radnav.filter.imm([1.0], switch_prob=1.5, **DUAL)
