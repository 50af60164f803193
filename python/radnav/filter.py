"""The SPEC B.6 filters on sample series: a Kalman filter, the dual filter and the IMM.

Model (constant velocity, sampling interval h = ``dt``): Φ = [[1, h], [0, 1]],
H = [1, 0], Q = q·[[h³/3, h²/2], [h²/2, h]], R = r; state (amplitude, rate); each sample
is one step: predict, then update (Joseph form). A NaN sample is missing: predict only,
no update (its ``nis``, ``llr``, ``log_likelihood`` are NaN). Series (rows of ``y``) run
in parallel with the GIL released.

Functions: :func:`kalman`, :func:`dual`, :func:`imm`.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from . import _radnav
from ._util import as_batch, matrix_p0, number, squeeze, vector_x0

__all__ = ["dual", "imm", "kalman"]


def kalman(
    y: Any,
    *,
    dt: float,
    q: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: Any,
    innovations: bool = False,
) -> dict:
    """One Kalman filter of the SPEC B.6 constant-velocity model per series.

    ``radnav filter kalman --dt H --q Q --r R --x0 a,b --p0 P`` on whole series.

    Parameters
    ----------
    y : array_like, shape (S,) or (M, S)
        Samples (amplitude units); NaN marks a missing sample (predict only).
    dt : float
        Sampling interval h, s (> 0).
    q : float
        Process noise spectral density q (≥ 0), amplitude²/s³.
    r : float
        Measurement noise variance R = σ² (> 0), amplitude².
    x0 : sequence of 2 floats, default (0, 0)
        Initial state (amplitude, rate/s).
    p0 : float or array_like (2, 2)
        Initial covariance: P0 = p0·I for a number (> 0), or the matrix.
    innovations : bool, default False
        Also return the rest of the command line's output line: the innovations, their
        variances, the log-likelihoods and the gains.

    Returns
    -------
    dict
        ``x`` (…, S, 2): updated state x(i|i); ``P`` (…, S, 2, 2): its covariance;
        ``nis`` (…, S): normalised innovation squared z²/s (NaN where y is missing);
        with ``innovations``, ``innovation`` (…, S): z = y − H x(i|i−1),
        ``innovation_var`` (…, S): s, ``log_likelihood`` (…, S): ln N(z; 0, s) and
        ``gain`` (…, S, 2): K = P(i|i) Hᵀ / r (all NaN where y is missing).

    Notes
    -----
    The covariance recursion does not depend on the samples: when no sample is missing,
    every series has the same P (and ``innovation_var``, ``gain``), computed once and
    returned as a read-only broadcast view of shape (M, S, 2, 2) (``np.array(out["P"])``
    makes a writable copy).
    """
    a, single = as_batch(y, "y")
    m, s = a.shape
    d = _radnav.kalman(
        a,
        number(dt, "dt"),
        number(q, "q"),
        number(r, "r"),
        vector_x0(x0),
        matrix_p0(p0),
        bool(innovations),
    )
    if d.pop("shared"):
        for k in ("P", "innovation_var", "gain"):
            if k in d:
                d[k] = np.broadcast_to(d[k], (m,) + d[k].shape[1:])
    return squeeze(d, single)


def dual(
    y: Any,
    *,
    dt: float,
    q_narrow: float,
    q_wide: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: Any,
    alpha: float = 0.01,
    beta: float = 0.01,
) -> dict:
    """The dual filter of SPEC B.6: narrow and wide Kalman filters, Wald's test choosing.

    ``radnav filter dual --dt H --q-narrow Q1 --q-wide Q2 --r R --alpha A --beta B
    --x0 a,b --p0 P`` on whole series. The output starts on the narrow filter.

    Parameters
    ----------
    y : array_like, shape (S,) or (M, S)
        Samples; NaN marks a missing sample: both filters predict, the test adds
        nothing and the output stays on its filter.
    dt : float
        Sampling interval h, s (> 0).
    q_narrow, q_wide : float
        Process noise densities of the narrow (≥ 0) and wide (> q_narrow) filters,
        amplitude²/s³.
    r : float
        Measurement noise variance R (> 0), amplitude².
    x0, p0
        Initial state and covariance, as in :func:`kalman`.
    alpha : float, default 0.01
        Wald's α = P(output wide | narrow model true), in (0, 1).
    beta : float, default 0.01
        Wald's β = P(output narrow | wide model true), in (0, 1), α + β < 1.

    Returns
    -------
    dict
        ``x`` (…, S, 2) and ``P`` (…, S, 2, 2): the chosen filter's state and
        covariance; ``nis`` (…, S): the chosen filter's normalised innovation squared
        (NaN where y is missing); ``choice`` (…, S) str ("narrow" or "wide"); ``wide``
        (…, S) bool; ``llr`` (…, S): S(i), the log-likelihood ratio of the sample (NaN
        where y is missing); ``sum`` (…, S): Σ S since the last decision, after the
        sample; ``decision`` (…, S) bool: the test decided at this sample;
        ``x_narrow``, ``x_wide`` (…, S, 2); ``switches`` (…,) int64: decisions that
        changed the output.
    """
    a, single = as_batch(y, "y")
    d = _radnav.dual(
        a,
        number(dt, "dt"),
        number(q_narrow, "q_narrow"),
        number(q_wide, "q_wide"),
        number(r, "r"),
        vector_x0(x0),
        matrix_p0(p0),
        number(alpha, "alpha"),
        number(beta, "beta"),
    )
    d.pop("shared")
    d["choice"] = np.where(d["wide"], "wide", "narrow")
    return squeeze(d, single)


def imm(
    y: Any,
    *,
    dt: float,
    q_narrow: float,
    q_wide: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: Any,
    switch_prob: float = 0.01,
) -> dict:
    """The IMM estimator (Blom & Bar-Shalom) over the narrow and wide models.

    ``radnav filter imm --dt H --q-narrow Q1 --q-wide Q2 --r R --switch-prob p
    --x0 a,b --p0 P`` on whole series: Markov matrix [[1 − p, p], [p, 1 − p]], initial
    mode probabilities ½, ½.

    Parameters
    ----------
    y : array_like, shape (S,) or (M, S)
        Samples; NaN marks a missing sample: mixing and the models' predictions, no
        update, the mode probabilities follow the Markov chain alone (μ_j ← Σ_i p_ij μ_i).
    dt, q_narrow, q_wide, r, x0, p0
        As in :func:`dual`.
    switch_prob : float, default 0.01
        Probability of switching model between two samples, in (0, 1).

    Returns
    -------
    dict
        ``x`` (…, S, 2) and ``P`` (…, S, 2, 2): combined estimate and covariance;
        ``mu`` (…, S, 2): mode probabilities (narrow, wide); ``log_likelihood`` (…, S):
        ln p(y | past) (NaN where y is missing).
    """
    a, single = as_batch(y, "y")
    d = _radnav.imm(
        a,
        number(dt, "dt"),
        number(q_narrow, "q_narrow"),
        number(q_wide, "q_wide"),
        number(r, "r"),
        vector_x0(x0),
        matrix_p0(p0),
        number(switch_prob, "switch_prob"),
    )
    d.pop("shared")
    return squeeze(d, single)
