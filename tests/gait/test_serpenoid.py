import math

import numpy as np
import pytest

from undulate.gait import SerpenoidGait, chain_points_m


def test_joint_angles_follow_eq_1_with_the_footnote_factor():
    gait = SerpenoidGait(amplitude_deg=50, frequency_Hz=0.5)
    t = np.array([0.0, 0.3, 1.7])
    n = 9
    angles = gait.joint_angles_rad(t, n, phase_rad=0.4)
    m = np.arange(1, n + 1)
    expected = math.radians(50) * np.sin(
        2 * math.pi * m[None, :] / n * (n + 1) / n - 2 * math.pi * 0.5 * t[:, None] + 0.4
    )
    assert np.allclose(angles, expected, rtol=0, atol=1e-15)
    plain = SerpenoidGait(finite_joint_correction=False).joint_angles_rad(t, n, 0.0)
    assert np.allclose(plain[0], math.radians(50) * np.sin(2 * math.pi * m / n))


def test_velocity_is_the_derivative_of_the_angle():
    gait = SerpenoidGait(ramp_in_cycles=1.5)
    t = np.linspace(0.01, 5, 400)
    h = 1e-6
    numeric = (gait.joint_angles_rad(t + h, 9, 1.0) - gait.joint_angles_rad(t - h, 9, 1.0)) / (
        2 * h
    )
    # Central difference error ~ h^2 |f'''| ~ 1e-12 * (2 pi f)^3 A; round-off ~ 1e-16 / h = 1e-10.
    assert np.allclose(gait.joint_velocities_rad_s(t, 9, 1.0), numeric, atol=1e-8)


def test_ramp_starts_at_zero_and_reaches_full_amplitude():
    gait = SerpenoidGait(ramp_in_cycles=1.0)
    assert np.all(gait.joint_angles_rad(np.array([0.0]), 9, 1.0) == 0)
    late = gait.joint_angles_rad(np.linspace(2, 4, 500), 9, 0.0)
    assert np.abs(late).max() == pytest.approx(math.radians(50), rel=1e-3)


def test_wave_travels_from_head_to_tail():
    gait = SerpenoidGait()
    step = gait.spatial_phase_step_rad(9)
    dt = step / gait.omega_rad_s  # time for the pattern to move one joint tail-ward
    a0 = gait.joint_angles_rad(np.array([0.0]), 9)[0]
    a1 = gait.joint_angles_rad(np.array([dt]), 9)[0]
    assert np.allclose(a1[1:], a0[:-1])


def test_body_wavelength_matches_the_chain_kinematics():
    gait = SerpenoidGait()
    pitch = 0.055
    wavelength = gait.body_wavelength_m(9, pitch)
    # Independent check: a long chain (many wavelengths) driven by the same gait; the x extent
    # per wavelength of arc, averaged over phase, is the projected wavelength.
    n_long = 400
    long_gait = SerpenoidGait(finite_joint_correction=False)
    step = gait.spatial_phase_step_rad(9)
    m = np.arange(1, n_long + 1)
    phases = np.linspace(0, 2 * math.pi, 16, endpoint=False)
    extents = []
    for phase in phases:
        angles = math.radians(50) * np.sin(step * m + phase)[None, :]
        points = chain_points_m(angles, pitch)[0]
        extents.append(points[0, 0] - points[-1, 0])
    waves = n_long * step / (2 * math.pi)
    # End effects are one wavelength in ~ 45: 2 % tolerance.
    assert np.mean(extents) / waves == pytest.approx(wavelength, rel=0.02)
    assert long_gait.kind == "serpenoid"
    assert wavelength == pytest.approx(0.309, abs=0.002)


def test_chain_points_of_a_straight_chain():
    points = chain_points_m(np.zeros((1, 3)), 0.05)[0]
    assert np.allclose(points[:, 1], 0)
    assert np.allclose(points[:, 0], [0.075, 0.025, -0.025, -0.075])
