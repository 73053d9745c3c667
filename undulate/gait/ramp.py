"""The half-cosine amplitude ramp: the one envelope every command that ramps in from rest uses."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


def half_cosine_ramp(
    time_s: NDArray[np.floating], ramp_s: float
) -> tuple[NDArray[np.floating], NDArray[np.floating]]:
    """r(t) = (1 - cos(pi t / T)) / 2 for 0 <= t <= T, 1 after, and dr/dt [1/s].

    Its rate is zero at both ends, so a command multiplied by it starts from rest and joins the
    full gait without a jump in rate. `ramp_s` T <= 0 means no ramp: r = 1, dr/dt = 0.
    """
    import numpy as np

    if ramp_s <= 0:
        return np.ones_like(time_s), np.zeros_like(time_s)
    u = np.clip(time_s / ramp_s, 0.0, 1.0)
    inside = (time_s > 0) & (time_s < ramp_s)
    return 0.5 - 0.5 * np.cos(math.pi * u), np.where(
        inside, 0.5 * math.pi / ramp_s * np.sin(math.pi * u), 0.0
    )
