from os import PathLike
from typing import Any, Literal, Optional, Union

import numpy.typing as npt

def solve(
    times_s: npt.ArrayLike,
    a_m: float,
    b_m: float,
    *,
    sigma_t_s: Optional[npt.ArrayLike] = None,
    x0_m: float = 0.0,
    y0_m: float = 0.0,
    closure_tol: float = 1e-3,
) -> dict[str, npt.NDArray[Any]]: ...
def simulate(
    preset: str = "paper",
    *,
    scenario: Union[str, PathLike[str], None] = None,
    seed: int = 1,
    pass_index: int = 0,
) -> dict[str, Any]: ...
def process(
    t_s: npt.ArrayLike,
    channels: npt.ArrayLike,
    a_m: float,
    b_m: float,
    *,
    threshold: Optional[float] = None,
    filter: Literal["raw", "narrow", "wide", "dual", "imm", "narrow-rts"] = "dual",
    noise_sigma: Optional[float] = None,
    preset: str = "paper",
    scenario: Union[str, PathLike[str], None] = None,
) -> dict[str, Any]: ...
