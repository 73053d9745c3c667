"""Fixed-step integration of the RFT center-of-mass equation for many trials at once.

Two engines, one tableau (Dormand-Prince 8th order, `dop853`), the same fixed grid:

- ``numba``: `_phase_kernel.integrate_phases` integrates the closed form with the landscape's
  phases carried as state, exp(i q_j X), advanced by angle addition: each transcendental is
  computed once per step, not once per stage (docs/physics/rft.md, "Integration").
- ``numpy``: `dop853_grid` with any velocity function (the closed form, or quadrature for the
  independent check), vectorized over trials.

Both return the positions, velocities and accelerations on the grid; `hermite_quintic` turns
them into positions at the recording times.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from undulate.backends.rft import dop853
from undulate.backends.rft.model import VelocityCoefficients

FloatArray = NDArray[np.float64]
#: velocity(x (n,) [m], t [s]) -> (n,) [m/s]
VelocityFunction = Callable[[FloatArray, float], FloatArray]

#: Steps between exact re-evaluations of the carried phases in the numba kernel: angle
#: addition drifts by about one rounding error per step, so this keeps it below 1e-14.
RESYNC_STEPS = 16
#: Trials per block in the numba kernel: the stage arrays of a block stay in the L1 cache.
BLOCK_TRIALS = 64


@dataclasses.dataclass(frozen=True)
class Grid:
    """Positions on the integration grid, with what interpolation needs.

    Attributes:
        t_s: (S+1,) grid times [s], uniform, t_s[0] = 0.
        x_m, v_m_s, a_m_s2: (S+1, n) position [m], velocity [m/s], acceleration [m/s^2].
    """

    t_s: FloatArray
    x_m: FloatArray
    v_m_s: FloatArray
    a_m_s2: FloatArray


def numba_available() -> bool:
    """Whether the compiled engine can be used."""
    return importlib.util.find_spec("numba") is not None


def dop853_grid(
    velocity: VelocityFunction,
    acceleration: VelocityFunction,
    x0_m: FloatArray,
    step_s: float,
    n_steps: int,
) -> Grid:
    """Integrate dX/dt = velocity(X, t) from t = 0 with `n_steps` fixed DOP853 steps.

    `acceleration(X, t)` (dU/dt along the solution) is evaluated on the grid only, for the
    quintic interpolation. Vectorized over the trials in `x0_m` (n,).
    """
    x = np.array(x0_m, dtype=float)
    n = x.shape[0]
    t: FloatArray = step_s * np.arange(n_steps + 1, dtype=float)
    xs = np.empty((n_steps + 1, n))
    vs = np.empty((n_steps + 1, n))
    stages = np.empty((dop853.N_STAGES, n))
    xs[0] = x
    weights_a = [step_s * dop853.A[i, :i] for i in range(dop853.N_STAGES)]
    weights_b = step_s * dop853.B
    for k in range(n_steps):
        stages[0] = velocity(x, t[k])
        vs[k] = stages[0]
        for i in range(1, dop853.N_STAGES):
            stages[i] = velocity(x + weights_a[i] @ stages[:i], t[k] + dop853.C[i] * step_s)
        x = x + weights_b @ stages
        xs[k + 1] = x
    vs[n_steps] = velocity(x, t[n_steps])
    accel = np.stack([acceleration(xs[k], t[k]) for k in range(n_steps + 1)])
    return Grid(t, xs, vs, accel)


def phase_kernel_grid(
    coefficients: VelocityCoefficients,
    x0_m: FloatArray,
    wave_phase_rad: FloatArray,
    step_s: float,
    n_steps: int,
) -> Grid:
    """The closed form integrated by the compiled angle-addition kernel (needs numba)."""
    from undulate.backends.rft._phase_kernel import integrate_phases

    x0 = np.ascontiguousarray(x0_m, dtype=float)
    n = x0.shape[0]
    tau0 = 2.0 * np.ascontiguousarray(wave_phase_rad, dtype=float)
    xs = np.empty((n_steps + 1, n))
    vs = np.empty((n_steps + 1, n))
    accs = np.empty((n_steps + 1, n))
    integrate_phases(
        x0,
        tau0,
        *coefficients.kernel_arguments(),
        float(step_s),
        int(n_steps),
        dop853.A,
        dop853.B,
        dop853.C,
        RESYNC_STEPS,
        BLOCK_TRIALS,
        xs,
        vs,
        accs,
    )
    grid_t: FloatArray = step_s * np.arange(n_steps + 1, dtype=float)
    return Grid(grid_t, xs, vs, accs)


def hermite_quintic(grid: Grid, t_out_s: FloatArray) -> FloatArray:
    """Positions (R, n) [m] at times `t_out_s` (R,) inside the grid, by quintic Hermite.

    The interpolant matches position, velocity and acceleration at both ends of each step.
    Exact at grid points; the error is O(h^6 X^(6)), far below the integration error.
    """
    t = np.asarray(t_out_s, dtype=float)
    h = float(grid.t_s[1] - grid.t_s[0])
    n_steps = grid.t_s.shape[0] - 1
    index = np.clip(np.floor(t / h).astype(int), 0, n_steps - 1)
    u = np.clip((t - grid.t_s[index]) / h, 0.0, 1.0)[:, None]
    u2, u3 = u * u, u * u * u
    u4, u5 = u3 * u, u3 * u2
    h00 = 1 - 10 * u3 + 15 * u4 - 6 * u5
    h10 = u - 6 * u3 + 8 * u4 - 3 * u5
    h20 = 0.5 * (u2 - 3 * u3 + 3 * u4 - u5)
    h01 = 10 * u3 - 15 * u4 + 6 * u5
    h11 = -4 * u3 + 7 * u4 - 3 * u5
    h21 = 0.5 * (u3 - 2 * u4 + u5)
    x, v, a = grid.x_m, grid.v_m_s, grid.a_m_s2
    return (
        h00 * x[index]
        + h10 * h * v[index]
        + h20 * h * h * a[index]
        + h01 * x[index + 1]
        + h11 * h * v[index + 1]
        + h21 * h * h * a[index + 1]
    )


def steps_for(
    duration_s: float, period_s: float, steps_per_period: int, rate_Hz: float | None = None
) -> tuple[float, int]:
    """(step [s], number of steps): at least `steps_per_period` per period, landing on the end.

    When the recording is coarser than that and its samples divide the run evenly, the count
    is rounded up to a multiple of the sample count, so every sample is a grid point and needs
    no interpolation (quintic interpolation between steps of T/64 errs by up to 3e-7 lambda in
    fast transients, against 1e-10 at the grid points).
    """
    n_steps = max(1, math.ceil(duration_s / period_s * steps_per_period - 1e-9))
    if rate_Hz is not None:
        intervals = duration_s * rate_Hz
        whole = round(intervals)
        if whole >= 1 and abs(intervals - whole) < 1e-9 and whole <= n_steps:
            n_steps = whole * math.ceil(n_steps / whole)
    return duration_s / n_steps, n_steps
