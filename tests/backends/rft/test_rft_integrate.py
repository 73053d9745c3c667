"""The integrators: order, interpolation, agreement of the engines, the default step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from undulate.backends.base import BackendError
from undulate.backends.rft import RFTBackend, integrate
from undulate.scenario import trial_specs

needs_numba = pytest.mark.skipif(not integrate.numba_available(), reason="numba is not installed")


def test_dop853_is_eighth_order():
    """dX/dt = -X + sin t, X(0) = 1: X = 1.5 e^-t + (sin t - cos t) / 2."""

    def velocity(x, t):
        return -x + math.sin(t)

    def acceleration(x, t):
        return -(-x + math.sin(t)) + math.cos(t)

    exact = 1.5 * math.exp(-4.0) + (math.sin(4.0) - math.cos(4.0)) / 2
    errors = []
    for n in (8, 16):
        grid = integrate.dop853_grid(velocity, acceleration, np.array([1.0]), 4.0 / n, n)
        errors.append(abs(grid.x_m[-1, 0] - exact))
    # Halving the step divides an 8th-order error by 2^8 = 256 (asymptotically).
    assert 150 < errors[0] / errors[1] < 450


def test_hermite_quintic_is_exact_for_quintics():
    t = np.linspace(0.0, 2.0, 6)
    coefficients = np.array(
        [[0.3, -1.0], [1.1, 0.2], [-0.7, 0.5], [0.4, 0.1], [0.25, -0.3], [-0.1, 0.05]]
    )
    powers = np.arange(6)

    def poly(time, derivative=0):
        out = np.zeros((time.size, 2))
        for p, c in zip(powers, coefficients, strict=True):
            if p >= derivative:
                factor = math.factorial(p) / math.factorial(p - derivative)
                out += factor * np.outer(time ** (p - derivative), c)
        return out

    grid = integrate.Grid(t, poly(t), poly(t, 1), poly(t, 2))
    t_out = np.linspace(0.0, 2.0, 53)
    assert np.max(np.abs(integrate.hermite_quintic(grid, t_out) - poly(t_out))) < 1e-13


@needs_numba
@pytest.mark.parametrize("gamma_over_delta", [0.0, 0.3])
def test_compiled_kernel_numpy_closed_form_and_quadrature_agree(
    make_config, run_grid, gamma_over_delta
):
    """Three integrations: the compiled angle-addition kernel, numpy on the closed form, numpy
    on quadrature, on ballistic (contracting) trials.

    numpy on the closed form and on quadrature evaluate the same velocity to 1e-13, so they
    agree to round-off. The kernel integrates the phases as state, a different (augmented)
    system with its own O(h^8) truncation error, about 1e-11 lambda at 64 steps per period:
    it may differ by that much.
    """
    grids = {}
    for engine, rhs in (
        ("numba", "closed_form"),
        ("numpy", "closed_form"),
        ("numpy", "quadrature"),
    ):
        config = make_config(
            gamma_over_delta=gamma_over_delta,
            cycles=2.0,
            trials=6,
            rft={"engine": engine, "rhs": rhs},
        )
        _, _, grids[(engine, rhs)] = run_grid(config)
    wavelength = config.wavelength_m
    reference = grids[("numpy", "quadrature")]
    for key, tolerance in ((("numpy", "closed_form"), 1e-12), (("numba", "closed_form"), 1e-10)):
        grid = grids[key]
        speed, accel = np.max(np.abs(reference.v_m_s)), np.max(np.abs(reference.a_m_s2))
        assert np.max(np.abs(grid.x_m - reference.x_m)) / wavelength < tolerance, key
        # velocity and acceleration follow the position through dU/dX ~ 10 / s
        assert np.max(np.abs(grid.v_m_s - reference.v_m_s)) < 100 * tolerance * speed, key
        assert np.max(np.abs(grid.a_m_s2 - reference.a_m_s2)) < 1000 * tolerance * accel, key


@needs_numba
@pytest.mark.parametrize("gamma_over_delta", [0.75, 1.0, 2.0])
def test_default_step_is_within_a_millionth_of_a_wavelength(
    make_config, run_grid, gamma_over_delta
):
    """64 steps per period against 256: the default step's error, transition included.

    The recording rate is chosen not to divide the run, so the step count is not rounded up
    to the samples (`integrate.steps_for`) and exactly 64 steps per period are tested.
    """
    common = {"gamma_over_delta": gamma_over_delta, "trials": 200, "b_over_lambda": 0.184}
    config = make_config(rate_Hz=19.93, **common)
    _, _, coarse = run_grid(config)
    assert coarse.t_s.size == 641
    _, _, fine = run_grid(make_config(rate_Hz=19.93, rft={"steps_per_period": 256}, **common))
    error = np.max(np.abs(coarse.x_m - fine.x_m[::4])) / config.wavelength_m
    assert error < 1e-6


def test_steps_are_rounded_up_to_land_on_every_sample():
    assert integrate.steps_for(20.0, 2.0, 64, 20.0) == (20.0 / 800, 800)  # 400 samples
    assert integrate.steps_for(20.0, 2.0, 64, 500.0) == (20.0 / 640, 640)  # denser: interpolate
    assert integrate.steps_for(20.0, 2.0, 64, 19.93) == (20.0 / 640, 640)  # samples do not divide
    assert integrate.steps_for(20.0, 2.0, 64, None) == (20.0 / 640, 640)


def test_numpy_engine_is_used_without_numba(make_config, monkeypatch):
    monkeypatch.setattr(integrate, "numba_available", lambda: False)
    config = make_config(cycles=1.0, trials=2)
    backend = RFTBackend.for_configuration(config)
    assert backend.engine() == "numpy"
    records = backend.run_trials(config, trial_specs(config))
    assert [r.attrs["engine"] for r in records] == ["numpy", "numpy"]
    config = make_config(cycles=1.0, trials=2, rft={"engine": "numba"})
    with pytest.raises(BackendError, match="numba is not installed"):
        RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))


def test_quadrature_is_not_compiled(make_config):
    config = make_config(rft={"engine": "numba", "rhs": "quadrature"})
    with pytest.raises(BackendError, match="closed form only"):
        RFTBackend.for_configuration(config).engine()
