"""Where traps exist: the half-period map of the RFT equation and the onset of localization.

The velocity depends on time only through tau = 2 omega t + 2 phi0, so the flow over half a
period, X -> P(X), maps a trial onto itself one drag pattern later. P is increasing (solutions
of a 1D equation cannot cross), so a trial that meets a fixed point P(X*) = X* can never pass
it: a fixed point is an oscillatory trap (a T/2-periodic orbit), and a landscape without one
lets every trial through. P(X) - X depends on X only through the phases of the landscape's
terms, (q_b X + psi_b, q_p X + psi_p) on a 2-torus (docs/physics/rft.md, "Where traps exist"):

- rational beta: the phases stay on one closed curve of the torus; traps exist iff
  min P(X) - X <= 0 over one common period, and then every trial ends in one (all or nothing).
- irrational beta: the phases fill the torus; traps exist somewhere iff P - X < 0 somewhere
  on the torus, and a trial is trapped when it first reaches such a region.

This module integrates with scipy's adaptive DOP853, independently of the backend's fixed-step
engines, so tests and the documented critical values do not rest on the code they check.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from undulate.backends.rft.model import (
    Landscape,
    Undulator,
    velocity_closed_form,
    velocity_coefficients,
)

FloatArray = NDArray[np.float64]


def half_period_displacement(
    landscape: Landscape, body: Undulator, x0_m: FloatArray, tolerance_m: float = 1e-11
) -> FloatArray:
    """P(X0) - X0 [m] for each start X0 (n,), from tau = 0 over half a period."""
    coefficients = velocity_coefficients(landscape, body)
    x0 = np.asarray(x0_m, dtype=float)

    def rhs(t: float, x: FloatArray) -> FloatArray:
        return velocity_closed_form(coefficients, x, t, 0.0)

    solution = solve_ivp(
        rhs, (0.0, body.period_s / 2.0), x0, method="DOP853", rtol=1e-12, atol=tolerance_m
    )
    if not solution.success:
        raise RuntimeError(f"half-period map: {solution.message}")
    return np.asarray(solution.y[:, -1] - x0)


def min_displacement_on_torus(
    delta: float,
    gamma: float,
    beta: float,
    body: Undulator,
    base_spacing_m: float,
    n_phases: int = 48,
) -> float:
    """Min over an n x n grid of the torus of (P - X) / lambda: negative iff traps exist.

    For irrational beta. The start X0 runs over one base period (base phase q_b X0) and the
    perturbing term's phase psi_p over [0, 2 pi) independently, which covers the torus.
    """
    q_b = 2.0 * math.pi / base_spacing_m
    x0 = base_spacing_m * np.arange(n_phases) / n_phases
    worst = math.inf
    for psi_p in 2.0 * math.pi * np.arange(n_phases) / n_phases:
        landscape = Landscape.from_terms([(delta, q_b, 0.0), (gamma, q_b * beta, float(psi_p))])
        worst = min(worst, float(np.min(half_period_displacement(landscape, body, x0))))
    return worst / body.wavelength_m


def min_displacement_on_curve(
    landscape: Landscape, body: Undulator, period_m: float, n_points: int = 240
) -> float:
    """Min over one landscape period of (P(X) - X) / lambda: traps exist iff it is <= 0."""
    x0 = period_m * np.arange(n_points) / n_points
    return float(np.min(half_period_displacement(landscape, body, x0))) / body.wavelength_m


def critical_ratio(
    has_traps: Callable[[float], bool], low: float, high: float, rtol: float = 1e-3
) -> float:
    """The smallest Gamma/Delta in [low, high] with traps, by bisection (has_traps monotone)."""
    if has_traps(low) or not has_traps(high):
        raise ValueError(f"traps must be absent at Gamma/Delta = {low} and present at {high}")
    while high - low > rtol * high:
        middle = 0.5 * (low + high)
        if has_traps(middle):
            high = middle
        else:
            low = middle
    return 0.5 * (low + high)
