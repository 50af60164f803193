from os import PathLike
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

DEFAULT_PHI_DEG: tuple[float, float, float, float]
STATUS: npt.NDArray[np.str_]

def beams(
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Sequence[float] = ...,
) -> npt.NDArray[np.float64]: ...
def velocity(
    range_rates_mps: npt.ArrayLike,
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Optional[Sequence[float]] = None,
) -> dict[str, npt.NDArray[Any]]: ...
def normal(
    ranges_m: npt.ArrayLike,
    method: Literal["lsq", "seed", "seed-literal"] = "lsq",
    psi_deg: Union[float, Sequence[float]] = 70.0,
    phi_deg: Optional[Sequence[float]] = None,
) -> dict[str, npt.NDArray[Any]]: ...
def resolve(
    residues_m: npt.ArrayLike,
    half_wavelengths_m: Sequence[float],
    method: Literal["seed", "crt", "ml"] = "seed",
    *,
    prior_m: Optional[npt.ArrayLike] = None,
    prior_sigma_m: Optional[npt.ArrayLike] = None,
    sigmas_m: Optional[npt.ArrayLike] = None,
    max_range_m: Optional[float] = None,
    k: int = 4,
    delta: float = 0.05,
    d_last_m: Optional[npt.ArrayLike] = None,
    failure_rate: Optional[float] = None,
    sigma_rel: Optional[float] = None,
    sigma_min_range_m: Optional[float] = None,
    ratios: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
) -> dict[str, npt.NDArray[Any]]: ...
def presets() -> list[str]: ...
def preset(name: str) -> str: ...
def simulate(
    preset: str = "paper-2mps",
    *,
    scenario: Union[str, PathLike[str], None] = None,
    seed: Optional[int] = 1,
    allow_large: bool = False,
) -> dict[str, Any]: ...
def montecarlo(
    preset: str = "paper-2mps",
    *,
    descents: int,
    seed: int,
    scenario: Union[str, PathLike[str], None] = None,
    method: Literal["seed", "crt", "ml"] = "seed",
    noise_rel: Optional[float] = None,
    beams: int = 4,
    threads: Optional[int] = None,
    shard: Optional[str] = None,
    progress: bool = False,
    allow_large: bool = False,
) -> dict[str, Any]: ...
