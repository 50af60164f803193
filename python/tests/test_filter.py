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
    full = radnav.filter.kalman(y, dt=0.01, q=3.0, r=0.01, x0=(0.1, -0.2), p0=2.0, innovations=True)
    missing = np.isnan(y)
    for k in ("innovation", "innovation_var", "log_likelihood"):
        assert np.isnan(full[k][missing]).all() and not np.isnan(full[k][~missing]).any(), k
    assert np.isnan(full["gain"][missing]).all() and full["gain"].shape == (6, 400, 2)
    np.testing.assert_allclose(full["gain"][~missing], full["P"][~missing][:, :, 0] / 0.01, rtol=1e-15)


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
        same(out["innovation_var"][k], a["innovation_var"], 1e-12)
        same(out["log_likelihood"][k], a["log_likelihood"], 1e-12)
        same(out["gain"][k].tolist(), a["gain"], 1e-12)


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
            same(out["sum"][i, k], a["sum"], 1e-9)
            z, v = (a["innovation_wide"], a["innovation_var_wide"]) if a["choice"] == "wide" else (a["innovation_narrow"], a["innovation_var_narrow"])
            same(out["nis"][i, k], z * z / v, 1e-9)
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
    for f in (radnav.filter.kalman, radnav.filter.dual, radnav.filter.imm):
        kw = dict(dt=0.001, q=1.0, r=0.01, p0=1.0) if f is radnav.filter.kalman else DUAL
        with pytest.raises(ValueError, match=r"^series 1: sample 2: "):
            f([[1.0, 2.0, 3.0], [1.0, np.nan, np.inf]], **kw)
    with pytest.raises(ValueError, match="--switch-prob"):
        radnav.filter.imm([1.0], switch_prob=1.5, **DUAL)


def filterpy_kf(dt, q, r, x0, p0):
    kf = filterpy.KalmanFilter(dim_x=2, dim_z=1)
    kf.F, kf.H, kf.Q, kf.R = cv(dt, q, r)
    kf.x = np.array(x0, dtype=float).reshape(2, 1)
    kf.P = np.eye(2) * p0
    return kf


def filterpy_nis(kf):
    return (kf.y.T @ np.linalg.inv(kf.S) @ kf.y).item()


def filterpy_dual(y, dt, q_narrow, q_wide, r, x0, p0, alpha, beta):
    """The dual filter of SPEC B.6 on two FilterPy filters: a NaN sample is predicted
    only, adds nothing to Wald's sum and leaves the choice."""
    kn, kw = filterpy_kf(dt, q_narrow, r, x0, p0), filterpy_kf(dt, q_wide, r, x0, p0)
    ln_a, ln_b = np.log((1 - beta) / alpha), np.log(beta / (1 - alpha))
    wide, total, switches = False, 0.0, 0
    out = {k: [] for k in ("x", "P", "nis", "wide", "llr", "sum", "decision", "x_narrow", "x_wide")}
    for v in y:
        kn.predict()
        kw.predict()
        llr, decision = np.nan, False
        if not np.isnan(v):
            kn.update(np.array([[v]]))
            kw.update(np.array([[v]]))
            nn, nw = filterpy_nis(kn), filterpy_nis(kw)
            llr = 0.5 * np.log(kn.S[0, 0] / kw.S[0, 0]) + 0.5 * (nn - nw)
            total += llr
            if total >= ln_a or total <= ln_b:
                now = bool(total >= ln_a)
                switches += now != wide
                wide, total, decision = now, 0.0, True
        chosen = kw if wide else kn
        out["x"].append(chosen.x.ravel().copy())
        out["P"].append(chosen.P.copy())
        out["nis"].append(np.nan if np.isnan(v) else filterpy_nis(chosen))
        out["wide"].append(wide)
        out["llr"].append(llr)
        out["sum"].append(total)
        out["decision"].append(decision)
        out["x_narrow"].append(kn.x.ravel().copy())
        out["x_wide"].append(kw.x.ravel().copy())
    res = {k: np.array(v) for k, v in out.items()}
    res["switches"] = switches
    return res


def test_dual_treats_nan_as_missing_like_filterpy_predict_without_update():
    rng = np.random.default_rng(26)
    y = series(rng, 4, 400, dt=0.001)
    y[:, 200:] += 2.0  # a step the wide filter follows
    y[:, 100:115] = np.nan
    y[1, 195:230] = np.nan  # missing across the step, while the test may be deciding
    y[2, ::5] = np.nan
    out = radnav.filter.dual(y, alpha=0.01, beta=0.01, **DUAL)
    assert out["P"].shape == (4, 400, 2, 2) and out["nis"].shape == (4, 400)
    for i in range(4):
        want = filterpy_dual(y[i], 0.001, 1.0, 1e6, 0.01, (0.0, 0.0), 1.0, 0.01, 0.01)
        np.testing.assert_array_equal(out["wide"][i], want["wide"])
        np.testing.assert_array_equal(out["decision"][i], want["decision"])
        assert out["switches"][i] == want["switches"]
        for k in ("x", "x_narrow", "x_wide", "nis", "llr", "sum"):
            np.testing.assert_allclose(out[k][i], want[k], rtol=1e-9, atol=1e-9, err_msg=k)
        np.testing.assert_allclose(out["P"][i], want["P"], rtol=1e-9, atol=1e-15)
        missing = np.isnan(y[i])
        assert np.isnan(out["llr"][i][missing]).all() and not out["decision"][i][missing].any()
        assert not np.isnan(out["llr"][i][~missing]).any()
    assert (out["switches"] >= 1).all() and out["wide"][:, -1].all()
    np.testing.assert_array_equal(out["choice"], np.where(out["wide"], "wide", "narrow"))


def filterpy_imm(y, dt, q_narrow, q_wide, r, x0, p0, p):
    """FilterPy's IMMEstimator, predict then update, a NaN sample predicted only. FilterPy's
    predict leaves the mode probabilities at the last update's; radnav's follow the Markov
    chain through a missing sample (μ ← μ·Π, the prior of the next sample), set here."""
    from filterpy.kalman import IMMEstimator

    pi = np.array([[1 - p, p], [p, 1 - p]])
    imm = IMMEstimator(
        [filterpy_kf(dt, q_narrow, r, x0, p0), filterpy_kf(dt, q_wide, r, x0, p0)], np.array([0.5, 0.5]), pi
    )
    xs, ps, mus, lls = [], [], [], []
    for v in y:
        imm.predict()
        if np.isnan(v):
            imm.mu = imm.cbar.copy()
            imm._compute_mixing_probabilities()
            imm._compute_state_estimate()
            lls.append(np.nan)
        else:
            cbar = imm.cbar.copy()
            imm.update(np.array([[v]]))
            lls.append(np.log(cbar @ imm.likelihood))
        xs.append(imm.x.ravel().copy())
        ps.append(imm.P.copy())
        mus.append(imm.mu.copy())
    return np.array(xs), np.array(ps), np.array(mus), np.array(lls)


def test_imm_equals_filterpy_and_treats_nan_as_missing():
    rng = np.random.default_rng(27)
    y = series(rng, 3, 300, dt=0.001)
    y[:, 150:] += 1.0
    y[0, 140:170] = np.nan
    y[2, ::4] = np.nan
    out = radnav.filter.imm(y, switch_prob=0.02, **DUAL)
    for i in range(3):
        x, p, mu, ll = filterpy_imm(y[i], 0.001, 1.0, 1e6, 0.01, (0.0, 0.0), 1.0, 0.02)
        np.testing.assert_allclose(out["x"][i], x, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(out["P"][i], p, rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(out["mu"][i], mu, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(out["log_likelihood"][i], ll, rtol=1e-9, atol=1e-9)
    # Series 1 has no missing sample: the plain FilterPy loop, unchanged.
    assert not np.isnan(out["log_likelihood"][1]).any()
    np.testing.assert_allclose(out["mu"].sum(axis=-1), 1.0, atol=1e-12)
