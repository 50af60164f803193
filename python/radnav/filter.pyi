from typing import Any, Sequence

import numpy.typing as npt

def kalman(
    y: npt.ArrayLike,
    *,
    dt: float,
    q: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: npt.ArrayLike,
    innovations: bool = False,
) -> dict[str, npt.NDArray[Any]]: ...
def dual(
    y: npt.ArrayLike,
    *,
    dt: float,
    q_narrow: float,
    q_wide: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: npt.ArrayLike,
    alpha: float = 0.01,
    beta: float = 0.01,
) -> dict[str, npt.NDArray[Any]]: ...
def imm(
    y: npt.ArrayLike,
    *,
    dt: float,
    q_narrow: float,
    q_wide: float,
    r: float,
    x0: Sequence[float] = (0.0, 0.0),
    p0: npt.ArrayLike,
    switch_prob: float = 0.01,
) -> dict[str, npt.NDArray[Any]]: ...
