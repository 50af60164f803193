# The private extension module; the public API is radnav.lander, radnav.transit and
# radnav.filter, which check and shape the arguments before calling these.
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

__version__: str

_F1 = npt.NDArray[np.float64]

def beams(psi_deg: list[float], phi_deg: list[float]) -> _F1: ...
def velocity(range_rates_mps: _F1, psi_deg: list[float], phi_deg: list[float]) -> dict[str, Any]: ...
def normal(ranges_m: _F1, method: str, psi_deg: list[float], phi_deg: list[float]) -> dict[str, Any]: ...
def resolve(
    residues_m: _F1,
    half_wavelengths_m: list[float],
    method: str,
    prior_m: Optional[_F1],
    prior_sigma_m: Optional[_F1],
    sigmas_m: Optional[_F1],
    max_range_m: float,
    k: int,
    delta: float,
    failure_rate: Optional[float],
    sigma_rel: Optional[float],
    sigma_min_range_m: Optional[float],
    ratios: Optional[list[int]],
    threads: int,
) -> dict[str, Any]: ...
def rust_resolve_loop_ns(residues_m: _F1, half_wavelengths_m: list[float], method: str, repeats: int) -> float: ...
def simulate(preset: str, scenario: Optional[str], seed: Optional[int], allow_large: bool) -> dict[str, Any]: ...
def preset_names() -> list[str]: ...
def preset_text(name: str) -> str: ...
def montecarlo(
    preset: str,
    scenario: Optional[str],
    descents: int,
    seed: int,
    method: str,
    noise_rel: Optional[float],
    beams: int,
    threads: Optional[int],
    shard: Optional[str],
    progress: bool,
    allow_large: bool,
) -> dict[str, Any]: ...
def solve(
    times_s: _F1,
    a_m: float,
    b_m: float,
    sigma_t_s: Optional[_F1],
    x0_m: float,
    y0_m: float,
    closure_tol: float,
) -> dict[str, Any]: ...
def simulate_pass(preset: str, scenario: Optional[str], seed: int, pass_index: int) -> dict[str, Any]: ...
def process(
    t_s: _F1,
    channels: _F1,
    a_m: float,
    b_m: float,
    threshold: Optional[float],
    filter: str,
    noise_sigma: Optional[float],
    preset: str,
    scenario: Optional[str],
) -> dict[str, Any]: ...
def kalman(y: _F1, dt: float, q: float, r: float, x0: _F1, p0: _F1, innovations: bool) -> dict[str, Any]: ...
def dual(
    y: _F1, dt: float, q_narrow: float, q_wide: float, r: float, x0: _F1, p0: _F1, alpha: float, beta: float
) -> dict[str, Any]: ...
def imm(
    y: _F1, dt: float, q_narrow: float, q_wide: float, r: float, x0: _F1, p0: _F1, switch_prob: float
) -> dict[str, Any]: ...
