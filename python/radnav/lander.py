"""Part A: the four-beam lunar-landing radar (SPEC A.1–A.7).

Instrument frame: OX along the lander's axis (toward the ground at a level descent),
beams at angle ψ to the plane OYZ and azimuth φ in it. Units: metres, seconds, m/s,
degrees in the argument and key names.

Functions: :func:`beams`, :func:`velocity`, :func:`normal`, :func:`resolve`,
:func:`simulate`, :func:`montecarlo`, :func:`presets`, :func:`preset`.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _radnav
from ._util import (
    angles,
    as_batch,
    integer,
    number,
    opt_integer,
    opt_number,
    per_row,
    per_row_vector,
    scenario_arg,
    squeeze,
    text,
)

__all__ = [
    "DEFAULT_PHI_DEG",
    "STATUS",
    "beams",
    "montecarlo",
    "normal",
    "preset",
    "presets",
    "resolve",
    "simulate",
    "velocity",
]

#: The seed's beam azimuths φ, degrees (SPEC A.1).
DEFAULT_PHI_DEG = (135.0, 45.0, -45.0, -135.0)
#: The resolution statuses (the values of the ``status`` array of :func:`resolve`).
STATUS = np.array(["fixed", "prior", "held", "failed"])


def _beam_args(psi_deg: Any, phi_deg: Any) -> tuple:
    phi = angles(DEFAULT_PHI_DEG if phi_deg is None else phi_deg, "phi_deg")
    return angles(psi_deg, "psi_deg"), phi


def beams(
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Sequence[float] = DEFAULT_PHI_DEG,
) -> np.ndarray:
    """Unit vectors of the beams in the instrument frame (SPEC A.1).

    Parameters
    ----------
    psi_deg : float or sequence of float, default 70
        Beam angle ψ to the plane OYZ, degrees, each in (0, 90): one value for all
        beams, or one per beam.
    phi_deg : sequence of float, default (135, 45, -45, -135)
        Beam azimuths φ in the OYZ plane, degrees, one per beam (at least 3).

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        u_i = (−sin ψ_i, cos ψ_i cos φ_i, −cos ψ_i sin φ_i), dimensionless.

    Raises
    ------
    ValueError
        An angle out of range, not finite, fewer than three beams, or ψ and φ of
        different lengths (the command line's ``--psi-deg``/``--phi-deg`` messages).
    """
    psi, phi = _beam_args(psi_deg, phi_deg)
    return _radnav.beams(psi, phi).reshape(-1, 3)


def velocity(
    range_rates_mps: Any,
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Optional[Sequence[float]] = None,
) -> dict:
    """Velocity vector from beam range rates by least squares (SPEC A.5).

    ``radnav lander velocity [--psi-deg 70] [--phi-deg ...]`` on a batch.

    Parameters
    ----------
    range_rates_mps : array_like, shape (M, N) or (N,)
        Range rate of each beam, m/s (positive receding); NaN marks a lost beam (at
        least three beams needed).
    psi_deg : float or sequence of float, default 70
        Beam angle ψ to the plane OYZ, degrees, each in (0, 90).
    phi_deg : sequence of float, optional
        Beam azimuths φ, degrees; default the seed's (135, 45, -45, -135).

    Returns
    -------
    dict
        ``velocity_mps`` (M, 3): velocity in the instrument frame, m/s;
        ``error_velocity_mps`` (M,): the error velocity, m/s (NaN with three beams:
        no redundancy); ``residuals_mps`` (M, N): fit residual per beam, m/s (NaN for a
        lost beam); ``beams_used`` (M,) int64.

    Raises
    ------
    ValueError
        Bad beam angles, a wrong number of columns, or a row with fewer than three
        beams (the message names the row).
    """
    psi, phi = _beam_args(psi_deg, phi_deg)
    a, single = as_batch(range_rates_mps, "range_rates_mps")
    m, n = a.shape
    d = _radnav.velocity(a, psi, phi)
    d["velocity_mps"] = d["velocity_mps"].reshape(m, 3)
    d["residuals_mps"] = d["residuals_mps"].reshape(m, n)
    return squeeze(d, single)


def normal(
    ranges_m: Any,
    method: str = "lsq",
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Optional[Sequence[float]] = None,
) -> dict:
    """Surface normal, tilt angles and height from beam slant ranges (SPEC A.6).

    ``radnav lander normal [--psi-deg 70] [--method seed|lsq]`` on a batch.

    Parameters
    ----------
    ranges_m : array_like, shape (M, N) or (N,)
        Slant range of each beam, m; NaN marks a lost beam (``lsq`` only).
    method : {"lsq", "seed", "seed-literal"}, default "lsq"
        ``lsq``: least-squares plane fit (gives the height); ``seed``: the seed's
        averaged cross products, corrected triangle list; ``seed-literal``: the seed's
        printed triangle list. ``seed`` needs the four beams.
    psi_deg, phi_deg
        Beam angles, degrees, as in :func:`beams`.

    Returns
    -------
    dict
        ``normal`` (M, 3): unit normal toward the instrument (+X);
        ``theta_xy_deg``, ``theta_xz_deg`` (M,): tilt of the normal from OX in the
        planes OXY and OXZ, degrees; ``height_m`` (M,): height above the plane along
        the normal, m; ``planarity`` (M,): fit residual (NaN with three beams);
        ``beams_used`` (M,) int64.
    """
    method = text(method, "method")
    psi, phi = _beam_args(psi_deg, phi_deg)
    a, single = as_batch(ranges_m, "ranges_m")
    m = a.shape[0]
    d = _radnav.normal(a, method, psi, phi)
    d["normal"] = d["normal"].reshape(m, 3)
    return squeeze(d, single)


def resolve(
    residues_m: Any,
    half_wavelengths_m: Sequence[float],
    method: str = "seed",
    *,
    prior_m: Any = None,
    prior_sigma_m: Any = None,
    sigmas_m: Any = None,
    max_range_m: Optional[float] = None,
    k: int = 4,
    delta: float = 0.05,
    d_last_m: Any = None,
    failure_rate: Optional[float] = None,
    sigma_rel: Optional[float] = None,
    sigma_min_range_m: Optional[float] = None,
    ratios: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
) -> dict:
    """Range ambiguity resolution (SPEC A.4), one epoch per row.

    ``radnav lander resolve --method seed|crt|ml --half-wavelengths-m L1,L2[,L3…]
    [--max-range-m 7300] [--k 4] [--delta 0.05]`` on a batch: each row is one input
    line ``{"residues_m": [...], "prior_m": D?, "prior_sigma_m": s?, "sigmas_m": [...]?}``.

    Parameters
    ----------
    residues_m : array_like, shape (M, K) or (K,)
        Residues B_i ∈ [0, L_i) of the range on each frequency, m, in the order of
        ``half_wavelengths_m`` (seed: the older measurement first).
    half_wavelengths_m : sequence of float
        Half-wavelengths L_i, m (seed: exactly two).
    method : {"seed", "crt", "ml"}, default "seed"
        ``seed``: the seed's scan over candidates, two frequencies (SPEC A.4 a);
        ``crt``: closed-form robust CRT, two or more frequencies (A.4 b); ``ml``: joint
        maximum likelihood with prior and integrity test (A.4 c).
    prior_m : float or array_like (M,), optional
        Prior range, m (seed: D_last); NaN in a row means no prior for that row.
    prior_sigma_m : float or array_like (M,), optional
        Standard deviation of the prior, m (``ml`` needs it with ``prior_m``).
    sigmas_m : array_like (K,) or (M, K), optional
        ``ml``: standard deviations of the residues, m (default: relative sigma
        σ_i = σ_rel·max(D, sigma_min_range_m)).
    max_range_m : float, default 7300
        Range bound D̃, m; it must lie below the unambiguous range of the
        half-wavelengths (7315 m for 2438, 1829).
    k : int, default 4
        seed: the integer k ≥ -1.
    delta : float, default 0.05
        seed: the margin Δ in (0, 1).
    d_last_m : float or array_like (M,), optional
        The seed's name for ``prior_m`` (give one of the two).
    failure_rate : float, optional
        ml: failure rate of the ratio test (default 1e-6).
    sigma_rel : float, optional
        ml: relative residue sigma when ``sigmas_m`` is not given (default 0.02).
    sigma_min_range_m : float, optional
        ml: smallest range the relative sigma is applied to, m (default 50).
    ratios : sequence of int, optional
        crt: integer ratios Γ_i of the half-wavelengths (default: found from them).
    threads : int, optional
        Worker threads (default: all cores); the result does not depend on it.

    Returns
    -------
    dict
        ``range_m`` (M,): the resolved range, m (NaN only when ``failed`` without a
        candidate); ``n`` (M, K) int64: the integers n_i; ``status`` (M,) str:
        ``fixed``, ``prior``, ``held`` or ``failed``; ``margin`` (M,): seed
        |δ_best − δ_second|, crt the distance of the decision from the edge of the
        guaranteed region (m of residue error), ml the ratio-test statistic (NaN when
        there is no second candidate). crt adds ``inside`` (M,) bool and ``bound_m``
        (M,); ml adds ``cost_best``, ``cost_second``, ``p_wrong`` (M,).

    Raises
    ------
    ValueError
        A bad configuration (the command line's message, e.g. ``--method seed: ...``)
        or a bad row (``row I: ...``: a residue outside [0, L), a prior sigma without
        a prior, ...). ``held``, ``prior`` and ``failed`` are answers, not errors.
    """
    method = text(method, "method")
    try:
        lw = [float(x) for x in np.atleast_1d(np.asarray(half_wavelengths_m, dtype=np.float64))]
    except (TypeError, ValueError) as e:
        raise TypeError(f"half_wavelengths_m: expected a sequence of numbers ({e})") from None
    b, single = as_batch(residues_m, "residues_m")
    m, kk = b.shape
    if d_last_m is not None:
        if prior_m is not None:
            raise ValueError("give prior_m or d_last_m (the seed's name for it), not both")
        prior_m = d_last_m
    prior = per_row(prior_m, "prior_m", m)
    prior_sigma = per_row(prior_sigma_m, "prior_sigma_m", m)
    sig = per_row_vector(sigmas_m, "sigmas_m", m, kk)
    mr = 7300.0 if max_range_m is None else number(max_range_m, "max_range_m")
    rat = None if ratios is None else [integer(g, "ratios") for g in ratios]
    th = opt_integer(threads, "threads")
    if th is not None and th < 0:
        raise ValueError(f"threads: must be ≥ 0, got {th}")
    d = _radnav.resolve(
        b,
        lw,
        method,
        prior,
        prior_sigma,
        sig,
        mr,
        integer(k, "k"),
        number(delta, "delta"),
        opt_number(failure_rate, "failure_rate"),
        opt_number(sigma_rel, "sigma_rel"),
        opt_number(sigma_min_range_m, "sigma_min_range_m"),
        rat,
        th or 0,
    )
    return squeeze(d, single)


def presets() -> list:
    """Names of the built-in lander scenarios (``radnav lander presets``)."""
    return list(_radnav.preset_names())


def preset(name: str) -> str:
    """A built-in scenario as editable TOML text (``radnav lander preset NAME``)."""
    return _radnav.preset_text(text(name, "name"))


def _table(cols: dict) -> dict:
    return {k: (v if isinstance(v, np.ndarray) else np.array(v, dtype=str)) for k, v in cols.items()}


def simulate(
    preset: str = "paper-2mps",
    *,
    scenario: Any = None,
    seed: Optional[int] = 1,
    allow_large: bool = False,
) -> dict:
    """Fly a simulated descent and process it (SPEC A.2, A.3, A.7).

    ``radnav lander simulate [--preset NAME | --scenario FILE] [--seed N]`` without the
    files: the tables of ``measurements.csv`` and ``estimates.csv`` as columns and the
    ``summary.json`` as a dict.

    Parameters
    ----------
    preset : str, default "paper-2mps"
        A built-in scenario (:func:`presets` lists them); ignored with ``scenario``.
    scenario : str or os.PathLike, optional
        A scenario file (TOML) or the TOML text itself (text with a newline or ``=``).
    seed : int or None, default 1
        The descent's seed (None: the scenario's own).
    allow_large : bool, default False
        Run a descent beyond the limits (more than 1e8 slots, outputs above 2 GB).

    Returns
    -------
    dict
        ``measurements``: {column: array}, one row per slot, the columns of
        measurements.csv (``slot``, ``t_s``, ``altitude_m``, ``beam`` (1-based),
        ``frequency`` ("f1"…), ``half_wavelength_m``, ``true_range_m``,
        ``axis_range_m``, ``residue_m``, ``range_m``, ``range_error_m``, ``status``,
        ``n``, ``n_true``, ``paired_with``, ``margin``, ``resolution_error`` (0/1),
        ``true_range_rate_mps``, ``range_rate_mps``, ``doppler_hz``); ``estimates``:
        one row per cycle, the columns of estimates.csv (velocities in m/s, angles in
        degrees, heights in m); ``summary``: the summary.json dict (without its list of
        files). An empty CSV cell
        is NaN (numbers) or "" (labels).
    """
    s = None if seed is None else integer(seed, "seed")
    if s is not None and s < 0:
        raise ValueError(f"seed: must be ≥ 0, got {s}")
    d = _radnav.simulate(text(preset, "preset"), scenario_arg(scenario), s, bool(allow_large))
    d["measurements"] = _table(d["measurements"])
    d["estimates"] = _table(d["estimates"])
    return d


def montecarlo(
    preset: str = "paper-2mps",
    *,
    descents: int,
    seed: int,
    scenario: Any = None,
    method: str = "seed",
    noise_rel: Optional[float] = None,
    beams: int = 4,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    progress: bool = False,
    allow_large: bool = False,
) -> dict:
    """Statistical trial: many descents, error counts beside the SPEC A.4 predictions.

    ``radnav lander montecarlo --descents N --seed S [--method seed|crt|ml]
    [--noise-rel σ] [--beams 4|1] [--threads T] [--shard I/N] --json``: the same summary
    dict, equal in every counter for the same arguments (deterministic on any thread
    count). The GIL is released while the descents fly; Ctrl-C stops the run between
    rounds of batches with ``KeyboardInterrupt``.

    Parameters
    ----------
    preset : str, default "paper-2mps"
        A built-in scenario; ignored with ``scenario``.
    descents : int
        Number of descents of the whole trial (all shards together), ≥ 1.
    seed : int
        The trial's seed: descent r draws from streams keyed by (seed, r, stream).
    scenario : str or os.PathLike, optional
        A scenario file (TOML) or the TOML text itself.
    method : {"seed", "crt", "ml"}, default "seed"
        Resolution method.
    noise_rel : float, optional
        Override the range noise by relative noise σ_rel in [0, 1) (ε = D·ξ).
    beams : int, default 4
        Beams counted: 4 (all) or 1 (beam 1 only, as the seed counted).
    threads : int, optional
        Worker threads (None or 0: all cores; capped at the machine's parallelism).
    shard : str, optional
        "I/N": run only the I-th contiguous slice of the descents.
    progress : bool, default False
        Show a progress bar on stderr.
    allow_large : bool, default False
        Run a descent beyond the limits.

    Returns
    -------
    dict
        The ``--json`` summary: ``descents``, ``measurements``, ``resolution_errors``,
        ``failure_rate``, ``failure_rate_ci95``, ``predicted_errors``, ``by_pair``,
        ``other_pairs``, ``final_frequency``, ``first``, ``failed``, ``held``,
        ``premature_f4_switches``, ``switches``, ``by_band`` (altitude bands of 500 m,
        ``rms_error_m`` in m), ``measurements_per_descent``, ``slots_simulated``,
        ``ns_per_slot_per_core``, ``wall_s`` (s), ``threads``, ``method``, ``seed``,
        ``beams``, ``noise_rel``, ``scenario``, ``shard``.
    """
    n = integer(descents, "descents")
    s = integer(seed, "seed")
    if n < 0:
        raise ValueError(f"--descents: must be at least 1, got {n}")
    if s < 0:
        raise ValueError(f"seed: must be ≥ 0, got {s}")
    th = opt_integer(threads, "threads")
    if th is not None and th < 0:
        raise ValueError(f"threads: must be ≥ 0, got {th}")
    return _radnav.montecarlo(
        text(preset, "preset"),
        scenario_arg(scenario),
        n,
        s,
        text(method, "method"),
        opt_number(noise_rel, "noise_rel"),
        integer(beams, "beams"),
        th,
        None if shard is None else text(shard, "shard"),
        bool(progress),
        bool(allow_large),
    )
