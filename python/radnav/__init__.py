"""radnav: radar navigation measurements, numpy in, numpy out.

Part A, the four-beam lunar-landing radar: :mod:`radnav.lander` (beams, velocity,
surface normal, range ambiguity resolution, descent simulation, statistical trial).
Part B, the three-beam transit radar: :mod:`radnav.transit` (track from six crossing
times, simulated passes, the echo processing chain). The SPEC B.6 filters on sample
series: :mod:`radnav.filter`.

Conventions (as the ``radnav`` command line, SPEC section 6): SI units named in every
key (``_m``, ``_s``, ``_mps``, ``_deg``); arrays are float64 with a leading batch
dimension M (a single case may be given without it and comes back without it); NaN marks
a missing measurement on input and a ``null`` of the command line on output. Results
are dicts of arrays. Bad arguments raise ``ValueError`` (or ``TypeError``) with the
command line's message. The work runs in Rust with the GIL released.
"""

from . import filter, lander, transit  # noqa: A004  (the module is named as the CLI's)
from ._radnav import __version__

__all__ = ["__version__", "filter", "lander", "transit"]
