"""The quantum Aubry-André model: the wave whose localization transition the robot's resembles.

H = -J sum_i (c_i^+ c_{i+1} + h.c.) + V sum_i cos(2 pi beta i + phi) n_i on L sites (Aubry and
André 1980; the paper's refs. [aubry1980analyticity, dominguez2019aubry]). What theory says:

- irrational beta: every eigenstate is extended for V/J < 2 and exponentially localized for
  V/J > 2 (Aubry duality), with the same Lyapunov exponent gamma = ln(V / 2J) for all of them
  (Thouless' formula), so the inverse participation ratio IPR = sum_i |psi_i|^4 falls as 1/L
  below the transition and stays O(1) above it;
- rational beta = p/q: the potential has period q, so by Bloch's theorem every eigenstate is
  extended at every V/J (IPR ~ 1/L); for beta = 1/2 the bands are E = +-sqrt((V cos phi)^2 +
  (2 J cos k)^2).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: The golden mean (sqrt(5) - 1) / 2, the paper's irrational commensurability.
GOLDEN_BETA = (math.sqrt(5.0) - 1.0) / 2.0


def onsite_potential(n_sites: int, v_over_j: float, beta: float, phase_rad: float) -> FloatArray:
    """(L,) on-site energies V cos(2 pi beta i + phi) in units of J, sites i = 0..L-1."""
    return v_over_j * np.cos(2.0 * math.pi * beta * np.arange(n_sites) + phase_rad)


def eigenstates(
    n_sites: int,
    v_over_j: float,
    beta: float = GOLDEN_BETA,
    phase_rad: float = 0.0,
    *,
    periodic: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues (L,) [J] and normalized eigenvectors (L, L) (columns) of H / J.

    Open boundaries use the tridiagonal solver; periodic ones close the ring with -J between
    sites L-1 and 0 (dense solver).
    """
    from scipy.linalg import eigh_tridiagonal  # here: every run loads the plugin, few solve

    diagonal = onsite_potential(n_sites, v_over_j, beta, phase_rad)
    if not periodic:
        return eigh_tridiagonal(diagonal, -np.ones(n_sites - 1))
    hamiltonian = np.diag(diagonal) - np.eye(n_sites, k=1) - np.eye(n_sites, k=-1)
    hamiltonian[0, -1] = hamiltonian[-1, 0] = -1.0
    return np.linalg.eigh(hamiltonian)


def inverse_participation_ratio(vectors: FloatArray) -> FloatArray:
    """IPR = sum_i |psi_i|^4 / (sum_i |psi_i|^2)^2 of each column: 1/L extended, 1 on one site."""
    weights = np.abs(vectors) ** 2
    return np.sum(weights**2, axis=0) / np.sum(weights, axis=0) ** 2


def mean_ipr(
    n_sites: int,
    v_over_j: float,
    beta: float = GOLDEN_BETA,
    n_phases: int = 4,
    *,
    periodic: bool = False,
) -> float:
    """The IPR averaged over every eigenstate and `n_phases` evenly spaced phases phi."""
    values = [
        inverse_participation_ratio(
            eigenstates(n_sites, v_over_j, beta, 2 * math.pi * k / n_phases, periodic=periodic)[1]
        ).mean()
        for k in range(n_phases)
    ]
    return float(np.mean(values))


def lyapunov_exponent(
    energy_J: float,
    v_over_j: float,
    beta: float = GOLDEN_BETA,
    phase_rad: float = 0.0,
    n_steps: int = 100_000,
) -> float:
    """Growth rate per site of the transfer-matrix product at `energy_J` [1/site].

    psi_{i+1} = (V_i - E) psi_i - psi_{i-1} (H psi = E psi with J = 1); the norm is renormalized
    each step and its log summed. The inverse localization length of states at that energy.
    """
    potential = onsite_potential(n_steps, v_over_j, beta, phase_rad)
    current, previous, log_growth = 1.0, 0.0, 0.0
    for value in potential - energy_J:
        current, previous = value * current - previous, current
        norm = math.hypot(current, previous)
        current, previous = current / norm, previous / norm
        log_growth += math.log(norm)
    return log_growth / n_steps


def thouless_exponent(v_over_j: float) -> float:
    """The closed form for irrational beta: gamma = max(0, ln(V / 2J)) for every state [1/site]."""
    return max(0.0, math.log(v_over_j / 2.0)) if v_over_j > 0 else 0.0


def reference_curve(
    v_over_j: FloatArray | list[float],
    n_sites: int = 610,
    beta: float = GOLDEN_BETA,
    n_phases: int = 4,
) -> dict[str, FloatArray]:
    """Mean IPR against V/J, with the extended level 3/(2(L+1)) and the Thouless exponent.

    Keys: ``v_over_j``, ``mean_ipr``, ``extended_ipr`` (open-chain plane waves), ``lyapunov``.
    610 sites (a Fibonacci number, so beta ~ 377/610) make the transition sharp to a few percent.
    """
    values = np.asarray(v_over_j, dtype=float)
    return {
        "v_over_j": values,
        "mean_ipr": np.array([mean_ipr(n_sites, v, beta, n_phases) for v in values]),
        "extended_ipr": np.full(values.shape, 1.5 / (n_sites + 1)),
        "lyapunov": np.array([thouless_exponent(v) for v in values]),
    }
