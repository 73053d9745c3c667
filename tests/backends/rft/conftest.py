"""Shared builders for the RFT backend tests."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from undulate.backends.rft import RFTBackend
from undulate.scenario import (
    Configuration,
    configurations,
    initial_conditions,
    trial_specs,
    validate_scenario,
)

#: b / lambda used where a test fixes the amplitude itself (the gait's would be 0.184).
B_OVER_LAMBDA = 0.1


def delta_for(epsilon: float, b_over_lambda: float = B_OVER_LAMBDA) -> float:
    """Delta giving the lock parameter epsilon = pi^2 (b/lambda)^2 Delta (L = lambda)."""
    return epsilon / (math.pi**2 * b_over_lambda**2)


def rft_config(
    *,
    epsilon: float = 1.1,
    gamma_over_delta: float = 0.0,
    beta: float | str = "golden",
    cycles: float = 10.0,
    trials: int = 8,
    rate_Hz: float = 20.0,
    rft: dict[str, Any] | None = None,
    termination: list[dict[str, Any]] | None = None,
    jitter_m: float = 3.1,
    b_over_lambda: float = B_OVER_LAMBDA,
) -> Configuration:
    """One configuration of a drag-landscape scenario with the given lock parameter."""
    options = {"amplitude_over_wavelength": b_over_lambda, "steps_per_period": 64}
    options.update(rft or {})
    data = {
        "name": "rft-test",
        "terrain": {
            "kind": "drag_landscape",
            "delta": delta_for(epsilon, b_over_lambda),
            "gamma_over_delta": gamma_over_delta,
            "beta": beta,
        },
        "gait": {"kind": "serpenoid", "cycles": cycles},
        "termination": termination if termination is not None else [{"kind": "time_limit"}],
        "trials": {"count": trials, "seed": 3, "position_jitter_m": jitter_m},
        "recording": {"rate_Hz": rate_Hz},
        "backends": {"rft": options},
    }
    return configurations(validate_scenario(data, "rft test"))[0]


def grid_positions(config: Configuration, n_trials: int | None = None):
    """(backend, model, grid) for the configuration's trials, integrated by the backend."""
    backend = RFTBackend.for_configuration(config)
    model = backend.model(config)
    starts = [initial_conditions(config, t.rng()) for t in trial_specs(config, n_trials)]
    x0 = np.array([s.com_x_m for s in starts])
    phase = -np.array([s.phase_rad for s in starts])
    return backend, model, backend.integrate(config, model, x0, phase)


@pytest.fixture
def make_config():
    """The `rft_config` builder."""
    return rft_config


@pytest.fixture
def run_grid():
    """The `grid_positions` integrator."""
    return grid_positions
