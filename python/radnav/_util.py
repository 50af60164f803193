"""Argument checks and shaping shared by the public modules."""

from __future__ import annotations

import numbers
import os
from typing import Any, Optional, Tuple

import numpy as np


def as_batch(a: Any, name: str, width: Optional[int] = None) -> Tuple[np.ndarray, bool]:
    """``a`` as a C-contiguous float64 (M, N) array and whether it was one row (N,)."""
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected an array of numbers ({e})") from None
    single = arr.ndim == 1
    if single:
        arr = arr[np.newaxis, :]
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected shape (M, N) or (N,), got {arr.shape}")
    if width is not None and arr.shape[1] != width:
        raise ValueError(f"{name}: expected {width} values per row, got {arr.shape[1]}")
    return np.ascontiguousarray(arr), single


def per_row(a: Any, name: str, m: int) -> Optional[np.ndarray]:
    """None, or a scalar / (M,) array broadcast to a contiguous float64 (M,) array."""
    if a is None:
        return None
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected a number or an array of numbers ({e})") from None
    if arr.ndim > 1:
        raise ValueError(f"{name}: expected a number or shape ({m},), got {arr.shape}")
    try:
        return np.ascontiguousarray(np.broadcast_to(arr, (m,)))
    except ValueError:
        raise ValueError(f"{name}: expected a number or shape ({m},), got {arr.shape}") from None


def per_row_vector(a: Any, name: str, m: int, k: int) -> Optional[np.ndarray]:
    """None, or a scalar / (K,) / (M, K) array broadcast to a contiguous (M, K) array."""
    if a is None:
        return None
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected an array of numbers ({e})") from None
    try:
        return np.ascontiguousarray(np.broadcast_to(arr, (m, k)))
    except ValueError:
        raise ValueError(
            f"{name}: expected a number, shape ({k},) or ({m}, {k}), got {arr.shape}"
        ) from None


def number(x: Any, name: str) -> float:
    """A real number (not a bool), as float."""
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name}: expected a number, got {type(x).__name__}")
    return float(x)


def opt_number(x: Any, name: str) -> Optional[float]:
    return None if x is None else number(x, name)


def integer(x: Any, name: str) -> int:
    """An integer (not a bool)."""
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {type(x).__name__}")
    return int(x)


def opt_integer(x: Any, name: str) -> Optional[int]:
    return None if x is None else integer(x, name)


def text(x: Any, name: str) -> str:
    if not isinstance(x, str):
        raise TypeError(f"{name}: expected a string, got {type(x).__name__}")
    return x


def scenario_arg(scenario: Any) -> Optional[str]:
    """A scenario given as a path (str or os.PathLike) or as TOML text."""
    if scenario is None:
        return None
    if isinstance(scenario, os.PathLike):
        return os.fspath(scenario)
    return text(scenario, "scenario")


def angles(x: Any, name: str) -> list:
    """One angle or a sequence of angles, degrees, as a list of floats."""
    try:
        arr = np.atleast_1d(np.asarray(x, dtype=np.float64))
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name}: expected a number or a sequence of numbers ({e})") from None
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a number or a sequence of numbers")
    return [float(v) for v in arr]


def matrix_p0(p0: Any) -> np.ndarray:
    """P0 given as p0 (P0 = p0·I) or as a 2×2 matrix, as a contiguous (2, 2) array."""
    arr = np.asarray(p0, dtype=np.float64)
    if arr.ndim == 0:
        v = float(arr)
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"--p0 must be finite and > 0, got {v:g}")
        return np.eye(2) * v
    if arr.shape != (2, 2):
        raise ValueError(f"p0: a number (P0 = p0·I) or a 2×2 matrix, got shape {arr.shape}")
    return np.ascontiguousarray(arr)


def vector_x0(x0: Any) -> np.ndarray:
    arr = np.ascontiguousarray(np.atleast_1d(np.asarray(x0, dtype=np.float64)))
    if arr.shape != (2,):
        raise ValueError(
            f"--x0 needs two comma-separated values (amplitude,rate), got {arr.size}"
        )
    return arr


def squeeze(d: dict, single: bool) -> dict:
    """Drop the leading batch dimension of every array when the input had none."""
    if not single:
        return d
    out = {}
    for k, v in d.items():
        out[k] = v[0] if isinstance(v, np.ndarray) and v.ndim >= 1 else v
    return out
