"""The RFT model: closed forms against quadrature, signs, scalings, the beta = 1/2 term."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

from undulate.backends.rft import model
from undulate.backends.rft.model import Landscape, Undulator

LAMBDA, PERIOD = 0.309, 2.0
A = LAMBDA / 2
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def body(length_wavelengths: float = 1.0, b_over_lambda: float = 0.18) -> Undulator:
    return Undulator(b_over_lambda * LAMBDA, LAMBDA, PERIOD, length_wavelengths * LAMBDA, 9)


def landscape(beta: float, delta: float = 3.3, gamma: float = 2.1, phase: float = 0.7) -> Landscape:
    q_b = 2 * math.pi / A
    return Landscape.from_terms([(delta, q_b, 0.3), (gamma, beta * q_b, phase)])


def samples(n: int = 300):
    rng = np.random.default_rng(11)
    return rng.uniform(-2.0, 5.0, n), rng.uniform(0.0, 7.0, n), rng.uniform(0.0, 2 * math.pi, n)


# Both sides are exact up to round-off: the Gauss-Legendre panels are a quarter of the shortest
# wavelength in the integrand, where 16 nodes converge to about 1e-15. 1e-12 leaves room for
# the cancellation between terms of opposite sign.
TOL = 1e-12


@pytest.mark.parametrize("beta", [0.5, 2 / 3, GOLDEN, 1.37])
@pytest.mark.parametrize("length", [1.0, 0.73, 1.6])
def test_velocity_closed_form_matches_quadrature(beta, length):
    land, undulator = landscape(beta), body(length)
    x, t, phase = samples()
    closed = model.velocity_closed_form(model.velocity_coefficients(land, undulator), x, t, phase)
    numeric = model.velocity_quadrature(land, undulator, x, t, phase)
    assert np.max(np.abs(closed - numeric)) <= TOL * np.max(np.abs(numeric))


@pytest.mark.parametrize("beta", [0.5, GOLDEN])
@pytest.mark.parametrize("length", [1.0, 1.3])
def test_acceleration_closed_form_matches_quadrature_and_the_chain_rule(beta, length):
    land, undulator = landscape(beta), body(length)
    c = model.velocity_coefficients(land, undulator)
    x, t, phase = samples()
    closed = model.acceleration_closed_form(c, x, t, phase)
    numeric = model.acceleration_quadrature(land, undulator, x, t, phase)
    assert np.max(np.abs(closed - numeric)) <= TOL * np.max(np.abs(numeric))
    # dU/dt along the flow by central differences: O(h^2) = 1e-12 relative, then round-off
    # 1e-16 / 1e-6: so 1e-8 relative.
    h = 1e-6
    u = model.velocity_closed_form(c, x, t, phase)
    forward = model.velocity_closed_form(c, x + h * u, t + h, phase)
    backward = model.velocity_closed_form(c, x - h * u, t - h, phase)
    assert np.max(np.abs((forward - backward) / (2 * h) - closed)) <= 1e-8 * np.max(np.abs(closed))


@pytest.mark.parametrize("beta", [0.5, 2 / 3, GOLDEN])
@pytest.mark.parametrize("length", [1.0, 1.6])
def test_bending_moments_closed_form_matches_quadrature(beta, length):
    land, undulator = landscape(beta), body(length)
    rng = np.random.default_rng(5)
    x = rng.uniform(0, 4, (4, 37))
    t = np.linspace(0, 3, 37)
    phase = rng.uniform(0, 2 * math.pi, 4)
    u = rng.uniform(-0.5, 1.5, (4, 37))  # any velocity: the law is linear in U
    closed = model.bending_moments_closed_form(land, undulator, x, u, t, phase, 2.5)
    numeric = model.bending_moments_quadrature(land, undulator, x, u, t, phase, 2.5)
    assert closed.shape == (4, 37, 9)
    assert np.max(np.abs(closed - numeric)) <= TOL * np.max(np.abs(numeric))


@pytest.mark.parametrize("beta", [0.5, GOLDEN])
@pytest.mark.parametrize("length", [1.0, 1.6])
def test_compiled_bending_moments_are_the_closed_form_at_the_closed_form_velocity(beta, length):
    """The kernel evaluates the same closed forms in another order: round-off apart."""
    land, undulator = landscape(beta), body(length)
    c = model.velocity_coefficients(land, undulator)
    rng = np.random.default_rng(8)
    x = rng.uniform(0, 4, (5, 41))
    t = np.linspace(0, 3, 41)
    phase = rng.uniform(0, 2 * math.pi, 5)
    u = model.velocity_closed_form(c, x, t, phase[:, None])
    closed = model.bending_moments_closed_form(land, undulator, x, u, t, phase, 2.5)
    compiled = model.bending_moments_compiled(land, undulator, c, x, t, phase, 2.5)
    assert compiled.shape == (5, 41, 9)
    assert np.max(np.abs(compiled - closed)) <= TOL * np.max(np.abs(closed))
    # each trial alone gives the same bits as in the batch
    alone = model.bending_moments_compiled(land, undulator, c, x[3:4], t, phase[3:4], 2.5)
    np.testing.assert_array_equal(alone[0], compiled[3])


def test_bending_moment_is_the_moment_of_the_head_segment_forces():
    """One joint, one instant, by scipy's adaptive quadrature of the Gray-Hancock forces.

    The element at s moves with v = (U, ydot); tangent t = (1, y')/|.|, normal n = (-y', 1)/|.|;
    f = -C_L (v.t) t - C_N (v.n) n, and the moment about the joint is r_x f_y - r_y f_x with
    r = (s - s_m, y - y_m). The closed form is this to first order in b at fixed U: its relative
    error falls as b², by 100 for each 10 times smaller amplitude.
    """
    land, undulator = landscape(GOLDEN), body()
    x, u_m_s, t, phase = 1.234, 0.21, 0.77, 0.4
    joint = undulator.joint_positions_m()[0]
    k, omega = undulator.k_per_m, undulator.omega_rad_s

    def exact_moment(b: float) -> float:
        def density(s: float) -> float:
            theta = k * s + omega * t + phase
            y, slope = b * math.sin(theta), b * k * math.cos(theta)
            ydot = b * omega * math.cos(theta)
            y_joint = b * math.sin(k * joint + omega * t + phase)
            norm = math.hypot(1.0, slope)
            tangent, normal = (1.0 / norm, slope / norm), (-slope / norm, 1.0 / norm)
            along = u_m_s * tangent[0] + ydot * tangent[1]
            across = u_m_s * normal[0] + ydot * normal[1]
            c_l, c_n = 3.0, 3.0 * float(land.xi(x + s))  # C_L = 3
            f_x = -c_l * along * tangent[0] - c_n * across * normal[0]
            f_y = -c_l * along * tangent[1] - c_n * across * normal[1]
            return (s - joint) * f_y - (y - y_joint) * f_x

        return quad(density, joint, undulator.length_m / 2, epsabs=1e-18, epsrel=1e-13)[0]

    errors = []
    for scale in (0.1, 0.01, 0.001):
        thin = dataclasses.replace(undulator, amplitude_m=undulator.amplitude_m * scale)
        got = model.bending_moments_closed_form(
            land, thin, np.array([[x]]), np.array([[u_m_s]]), np.array([t]), np.array([phase]), 3.0
        )[0, 0, 0]
        errors.append(abs(got - exact_moment(thin.amplitude_m)) / abs(got))
    assert errors[2] < 1e-6
    assert errors[0] / errors[1] == pytest.approx(100, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(100, rel=0.05)


def test_moment_kernel_branches_agree_where_they_meet():
    z = np.array([0.2499999, 0.2500001, -0.2499999, -0.2500001])
    g = model._moment_kernel(z)
    exact = (np.exp(1j * z) * (1 - 1j * z) - 1) / z**2
    # The closed expression loses about 1e-16 / z^2 = 2e-15 to cancellation here.
    assert np.max(np.abs(g - exact)) < 1e-14
    assert model._moment_kernel(np.array([0.0]))[0] == pytest.approx(0.5, abs=1e-16)


def test_wave_travels_head_to_tail_and_uniform_anisotropy_drives_the_head_first():
    undulator = body()
    # A crest at k s + omega t + phi0 = pi/2 moves at ds/dt = -omega/k: toward the tail.
    t = np.linspace(0, 0.1, 3)
    crest = (math.pi / 2 - undulator.omega_rad_s * t) / undulator.k_per_m
    assert np.all(np.diff(crest) < 0)
    assert np.allclose(undulator.lateral_displacement_m(crest, t, 0.0), undulator.amplitude_m)
    # Uniform xi: a q = 0 term with phase pi/2 is the constant xi0 - 1. Gray and Hancock:
    # U = (b^2 k omega / L) (xi0 - 1) int cos^2 = b^2 k omega (xi0 - 1) / 2 for L = lambda.
    for xi0 in (1.8, 0.6):
        flat = Landscape.from_terms([(xi0 - 1.0, 0.0, math.pi / 2)])
        u = model.velocity_closed_form(model.velocity_coefficients(flat, undulator), 0.3, 0.2, 0.1)
        expected = (
            undulator.amplitude_m**2 * undulator.k_per_m * undulator.omega_rad_s * (xi0 - 1) / 2
        )
        assert u == pytest.approx(expected, rel=1e-13)
        assert (u > 0) == (xi0 > 1)  # xi > 1: opposite to the wave, i.e. head first (+x)


def test_beta_half_perturbation_has_no_thrust_for_a_body_one_wavelength_long():
    """Period a / beta = 2a = lambda = L: S(q_p) and S(q_p +- 2k) all vanish."""
    c = model.velocity_coefficients(landscape(0.5, gamma=5.0), body())
    scale = np.max(np.abs([c.p_m_s, c.g_m_s, c.h_m_s]))
    assert np.max(np.abs([c.p_m_s[1], c.g_m_s[1], c.h_m_s[1]])) < 1e-15 * scale
    # ... but not for another body length.
    c = model.velocity_coefficients(landscape(0.5, gamma=5.0), body(1.3))
    assert np.max(np.abs([c.p_m_s[1], c.g_m_s[1], c.h_m_s[1]])) > 1e-3 * scale


def test_base_term_of_period_lambda_gives_no_thrust():
    """The paper's Eq. 4 as printed: sin(pi x / a) has period 2a = lambda: no velocity at all."""
    printed = Landscape.from_terms([(3.3, math.pi / A, 0.0)])
    x, t, phase = samples()
    u = model.velocity_closed_form(model.velocity_coefficients(printed, body()), x, t, phase)
    assert np.max(np.abs(u)) < 1e-15


def test_lock_parameter_is_pi_squared_b_squared_delta():
    for length in (1.0, 1.5, 2.0):  # any multiple of lambda/2
        undulator = body(length, 0.13)
        eps = model.lock_parameter(landscape(GOLDEN, delta=2.7), undulator, A)
        assert eps == pytest.approx(math.pi**2 * 0.13**2 * 2.7, rel=1e-12)


def test_velocity_depends_on_amplitude_and_landscape_only_through_b_squared_delta():
    x, t, phase = samples()
    u1 = model.velocity_closed_form(
        model.velocity_coefficients(landscape(GOLDEN, 3.0, 1.5), body(b_over_lambda=0.2)),
        x,
        t,
        phase,
    )
    u2 = model.velocity_closed_form(
        model.velocity_coefficients(landscape(GOLDEN, 12.0, 6.0), body(b_over_lambda=0.1)),
        x,
        t,
        phase,
    )
    assert np.max(np.abs(u1 - u2)) <= 1e-14 * np.max(np.abs(u1))


def test_modules_on_wave_are_a_pitch_apart_along_the_curve_head_first():
    undulator = body()
    t = np.array([0.0, 0.4, 1.3])
    s = undulator.modules_on_wave_m(t, 0.9, 0.055, 10)
    assert s.shape == (3, 10)
    assert np.all(np.diff(s, axis=1) < 0)  # head (s = +L/2 side) first
    slope = undulator.amplitude_m * undulator.k_per_m
    for row, time in zip(s, t, strict=True):
        theta = undulator.omega_rad_s * time + 0.9

        def speed(x: float, theta: float = theta) -> float:
            return math.sqrt(1 + (slope * math.cos(undulator.k_per_m * x + theta)) ** 2)

        arcs = [quad(speed, row[j + 1], row[j])[0] for j in range(9)]
        # Tabulated arc length, linear inverse on 8192 intervals: error ~ 1e-8 m.
        assert np.allclose(arcs, 0.055, atol=1e-7)
        middle = quad(speed, 0.0, row[4])[0] - quad(speed, row[5], 0.0)[0]
        assert middle == pytest.approx(0.0, abs=1e-7)  # centered on s = 0 in arc length
