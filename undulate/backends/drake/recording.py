"""From the plant's per-step log to the scenario's recording rate (numpy only).

The discrete plant holds its state at the step times t_n = n dt. Within a step the scheme moves
every generalized position along a straight line (q_{n+1} = q_n + dt N(q) v_{n+1}, velocity
constant over the step), so a sample between two steps is the linear interpolation of the
module centers and joint angles of the two steps around it. The actuation the plant applies is
constant over a step; a sample in (t_{n-1}, t_n] reports the actuation of that step, and the
sample at t = 0 the zero actuation before the first step. Commanded angles are the gait itself,
evaluated at the sample times. docs/physics/drake.md explains the choice.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def sample_times_s(rate_Hz: float, end_s: float) -> NDArray[np.floating]:
    """(T,) recording times k / rate for k = 0.. with k / rate <= end_s (up to 1e-9 s) [s]."""
    n = int(math.floor(end_s * rate_Hz + 1e-9 * rate_Hz)) + 1
    return np.arange(n) / rate_Hz


def interpolate_steps(
    sample_s: NDArray[np.floating], time_step_s: float, step_values: NDArray[np.floating]
) -> NDArray[np.floating]:
    """(T, ...) values at `sample_s` (T,) [s], linear between step values (K, ...) at n dt.

    Every sample must lie within the logged steps: 0 <= sample_s <= (K - 1) dt.
    """
    position = np.asarray(sample_s) / time_step_s
    lower = np.clip(np.floor(position + 1e-9).astype(np.intp), 0, step_values.shape[0] - 1)
    upper = np.minimum(lower + 1, step_values.shape[0] - 1)
    weight = np.clip(position - lower, 0.0, 1.0)
    weight = weight.reshape(weight.shape + (1,) * (step_values.ndim - 1))
    return (1.0 - weight) * step_values[lower] + weight * step_values[upper]


def step_of_sample(sample_s: NDArray[np.floating], time_step_s: float) -> NDArray[np.intp]:
    """(T,) index n of the step (t_{n-1}, t_n] holding each sample (0 for t = 0)."""
    return np.ceil(np.asarray(sample_s) / time_step_s - 1e-9).astype(np.intp)
