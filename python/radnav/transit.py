"""Part B: the three-beam transit radar (SPEC B.1–B.8).

Picture plane: OX horizontal toward increasing azimuth, OY toward increasing elevation;
channel centres 1 (b, a), 2 (b, −a), 3 (−b, −a); the six times
``[tA, tB, tC, tD, tE, tF]`` are the entry and exit of channels 1, 2, 3. Units: metres,
seconds, m/s, degrees in the key names.

Functions: :func:`solve`, :func:`simulate`, :func:`process`.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import _radnav
from ._util import as_batch, integer, number, opt_number, per_row_vector, scenario_arg, squeeze, text

__all__ = ["process", "simulate", "solve"]


def solve(
    times_s: Any,
    a_m: float,
    b_m: float,
    *,
    sigma_t_s: Any = None,
    x0_m: float = 0.0,
    y0_m: float = 0.0,
    closure_tol: float = 1e-3,
) -> dict:
    """Track, velocity and beam radius from six crossing times (SPEC B.2).

    ``radnav transit solve --a-m A --b-m B [--x0-m 0] [--y0-m 0] [--sigma-t-s S]`` on a
    batch.

    Parameters
    ----------
    times_s : array_like, shape (M, 6) or (6,)
        Crossing times [tA, tB, tC, tD, tE, tF], s.
    a_m, b_m : float
        Beam offsets a (along OY) and b (along OX), m, > 0.
    sigma_t_s : float or array_like (6,) or (M, 6), optional
        Standard deviation of each crossing time, s: adds the closed form's 1-σ errors
        (Jacobian propagation) and the weighted least-squares fit of all six times.
    x0_m : float, default 0
        X0 of the reported track point when channels 1–2 are used (pair "1-2"), m.
    y0_m : float, default 0
        Y0 of the reported track point when channels 2–3 are used (pair "2-3"), m.
    closure_tol : float, default 1e-3
        Without ``sigma_t_s``: largest accepted mismatch of the redundant duration,
        relative to the mean duration (a row beyond it is an error).

    Returns
    -------
    dict of arrays (M,)
        ``l_mps``, ``m_mps``: track velocity (m/s); ``x0_m``, ``y0_m``: a point of the
        track (m) passed at ``t0_s`` (s); ``r_m``: beam cross-section radius (m);
        ``v_f_mps``: speed in the picture plane (m/s); ``mu_deg``: track direction
        (degrees); ``offset_m``: signed distance of the track from the origin (m);
        ``closure_s``; ``pair`` (str, "1-2" or "2-3"). With ``sigma_t_s`` also
        ``sigma_v_f_mps``, ``sigma_mu_deg``, ``sigma_r_m``, ``sigma_x0_m`` /
        ``sigma_y0_m`` (NaN for the fixed coordinate), ``sigma_t0_s``, and the
        least-squares ``lsq_l_mps``, ``lsq_m_mps``, ``lsq_offset_m``, ``lsq_r_m``,
        ``lsq_x0_m``, ``lsq_y0_m``, ``lsq_t0_s``, ``lsq_v_f_mps``, ``lsq_mu_deg``,
        ``lsq_chi2`` (1 degree of freedom), ``lsq_p_value``, ``lsq_iterations``.

    Raises
    ------
    ValueError
        Bad offsets (``--a-m/--b-m: ...``), or a row whose times do not fit
        (``row I: ...``).
    """
    t, single = as_batch(times_s, "times_s", 6)
    m = t.shape[0]
    sig = per_row_vector(sigma_t_s, "sigma_t_s", m, 6)
    d = _radnav.solve(
        t,
        number(a_m, "a_m"),
        number(b_m, "b_m"),
        sig,
        number(x0_m, "x0_m"),
        number(y0_m, "y0_m"),
        number(closure_tol, "closure_tol"),
    )
    d["pair"] = np.array(d["pair"], dtype=str)
    return squeeze(d, single)


def simulate(
    preset: str = "paper",
    *,
    scenario: Any = None,
    seed: int = 1,
    pass_index: int = 0,
) -> dict:
    """Simulate a pass: the echo envelopes of the three channels (SPEC B.5).

    ``radnav transit simulate [--preset NAME | --scenario FILE] [--seed N] [--pass P]``
    without the files.

    Parameters
    ----------
    preset : str, default "paper"
        A built-in scenario (``paper``; ``iss``, ``debris``: passes from real orbits);
        ignored with ``scenario``.
    scenario : str or os.PathLike, optional
        A scenario file (TOML) or the TOML text itself.
    seed : int, default 1
        Seed of the random streams.
    pass_index : int, default 0
        Pass index (a second key of the random streams).

    Returns
    -------
    dict
        ``t_s`` (S,): sample times, s (uniform); ``channels`` (3, S): envelope samples
        of channels 1, 2, 3 (the columns ch1, ch2, ch3 of echoes.csv); ``truth``: the
        truth.json dict (``a_m``, ``b_m``, ``l_mps``, ``m_mps``, ``x0_m``, ``y0_m``,
        ``v_f_mps``, ``mu_deg``, ``times_s``, ``threshold``, ``sample_rate_hz``, …).
    """
    s = integer(seed, "seed")
    p = integer(pass_index, "pass_index")
    if s < 0 or p < 0:
        raise ValueError("seed and pass_index must be ≥ 0")
    return _radnav.simulate_pass(text(preset, "preset"), scenario_arg(scenario), s, p)


def process(
    t_s: Any,
    channels: Any,
    a_m: float,
    b_m: float,
    *,
    threshold: Optional[float] = None,
    filter: str = "dual",  # noqa: A002  (the command line's name)
    noise_sigma: Optional[float] = None,
    preset: str = "paper",
    scenario: Any = None,
) -> dict:
    """Process the echoes of one pass: threshold, filter, crossing times, track (B.6–B.7).

    ``radnav transit process echoes.csv --a-m A --b-m B [--threshold F]
    [--filter dual] [--noise-sigma S] --json``: the same result dict, from arrays.

    Parameters
    ----------
    t_s : array_like, shape (S,)
        Sample times, s, uniformly spaced (as the t_s column of echoes.csv).
    channels : array_like, shape (3, S)
        Envelope samples of channels 1, 2, 3.
    a_m, b_m : float
        Beam offsets a (along OY) and b (along OX), m.
    threshold : float, optional
        Threshold as a fraction of the largest peak over the channels, in (0, 1)
        (default: the scenario's).
    filter : {"raw", "narrow", "wide", "dual", "imm", "narrow-rts"}, default "dual"
        The signal the crossings are found on.
    noise_sigma : float, optional
        Noise σ of the raw samples (default: estimated from the data).
    preset, scenario
        Filter tuning (q's, α, β, hysteresis) from this preset or scenario.

    Returns
    -------
    dict
        The command line's ``--json`` keys: ``filter``, ``l_mps``, ``m_mps``,
        ``v_f_mps``, ``mu_deg``, ``r_m``, ``x0_m``, ``y0_m``, ``t0_s``, ``method``,
        ``times_s`` (bias-corrected crossing times, s), ``measured_times_s`` (as
        found), ``durations_s``, ``offsets_s``, ``threshold``, ``threshold_level``,
        ``peak``, ``noise_sigma``, ``switches``, ``samples``, ``t_a_s`` … ``t_f_s``,
        ``closed_form``, ``lsq`` (when they exist); for a calibrated filter also
        ``sigma`` (dict of 1σ: m/s, deg, m), ``chi2``, ``sigmas_t_s``, ``timing_bias_s``,
        ``timing_covariance_s2`` (6×6, s²) and ``calibration_replicas``; for ``raw``
        instead ``uncalibrated`` (the reason; no σ is given); and ``filtered`` (3, S):
        the filtered channels.
    """
    t = np.ascontiguousarray(np.asarray(t_s, dtype=np.float64))
    if t.ndim != 1:
        raise ValueError(f"t_s: expected shape (S,), got {t.shape}")
    ch = np.ascontiguousarray(np.asarray(channels, dtype=np.float64))
    if ch.ndim != 2:
        raise ValueError(f"channels: expected shape (3, S), got {ch.shape}")
    return _radnav.process(
        t,
        ch,
        number(a_m, "a_m"),
        number(b_m, "b_m"),
        opt_number(threshold, "threshold"),
        text(filter, "filter"),
        opt_number(noise_sigma, "noise_sigma"),
        text(preset, "preset"),
        scenario_arg(scenario),
    )
