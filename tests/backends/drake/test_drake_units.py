"""The Drake backend's pure-Python parts: options, friction pairing, recording, start, refusals.

None of these import pydrake; they run in the fast test step.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from undulate import registry
from undulate.backends.base import BackendError, get_backend
from undulate.backends.drake import DrakeBackend, DrakeOptions
from undulate.backends.drake.backend import (
    commanded_state,
    start_lateral_offset_m,
    start_ramp,
)
from undulate.backends.drake.recording import interpolate_steps, sample_times_s, step_of_sample
from undulate.backends.drake.scene import pair_friction_settings
from undulate.scenario import ScenarioError, configurations, trial_specs, validate_scenario


def config_of(data=None):
    return configurations(validate_scenario(data or {}, "test"))[0]


def test_importing_the_package_does_not_import_pydrake():
    code = "import sys, undulate.backends.drake; print('pydrake' in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "False"


def test_registry_resolves_the_drake_backend():
    assert get_backend("drake") is DrakeBackend
    assert DrakeBackend.name == "drake"
    assert "drake" in registry.names("backends")


def test_a_misspelt_option_names_its_path():
    with pytest.raises(ScenarioError, match=r"backends\.drake\.time_step"):
        DrakeBackend.options_from({"time_step": 0.01}, "s.yaml")
    with pytest.raises(ScenarioError, match=r"backends\.drake\.contact_model"):
        DrakeBackend.options_from({"contact_model": "soft"}, "s.yaml")


def test_scenario_section_reaches_the_backend():
    config = config_of({"backends": {"drake": {"contact_model": "point", "time_step_s": 0.005}}})
    backend = DrakeBackend.for_configuration(config)
    assert backend.options == DrakeOptions(contact_model="point", time_step_s=0.005)


@pytest.mark.parametrize(
    "targets", [(0.4, 0.4, 0.0), (0.4, 0.2, 0.1), (0.1, 0.6, 0.3), (0.0, 0.0, 0.0)]
)
def test_pair_friction_reproduces_each_target_under_drakes_rule(targets):
    # Drake combines mu_a and mu_b as 2 mu_a mu_b / (mu_a + mu_b) (harmonic mean); each
    # robot-terrain pair must come out at exactly the layout's coefficient.
    floor, boulder, wall = targets
    layout = config_of(
        {
            "terrain": {
                "kind": "aubry_andre",
                "floor_friction": floor,
                "boulder_friction": boulder,
                "wall_friction": wall,
            }
        }
    ).layout()
    robot, terrain = pair_friction_settings(layout)
    for name, target in zip(("floor", "boulder", "wall"), targets, strict=True):
        mu = terrain[name]
        combined = 0.0 if robot + mu == 0 else 2 * robot * mu / (robot + mu)
        assert combined == pytest.approx(target, abs=1e-12), name
        assert mu >= 0


def test_interpolation_is_exact_for_straight_lines():
    dt = 0.01
    steps = np.arange(11) * dt
    values = np.stack([3.0 * steps - 1.0, -2.0 * steps], axis=-1)  # (K, 2), linear in time
    samples = sample_times_s(500.0, 0.1)
    got = interpolate_steps(samples, dt, values)
    assert got == pytest.approx(np.stack([3.0 * samples - 1.0, -2.0 * samples], axis=-1), abs=1e-12)


def test_sample_times_cover_the_end_inclusively():
    times = sample_times_s(500.0, 20.0)
    assert len(times) == 10001
    assert times[0] == 0.0 and times[-1] == pytest.approx(20.0)
    assert np.diff(times) == pytest.approx(np.full(10000, 0.002))


def test_a_sample_holds_the_actuation_of_the_step_that_contains_it():
    # The log at t_n carries the actuation applied over (t_{n-1}, t_n].
    dt = 0.01
    samples = np.array([0.0, 0.002, 0.01, 0.0100001, 0.018, 0.02])
    assert list(step_of_sample(samples, dt)) == [0, 1, 1, 2, 2, 2]


def test_start_ramp_is_smooth_and_complete():
    ramp_s = 2.0
    t = np.linspace(0.0, 3.0, 3001)
    r, dr = start_ramp(t, ramp_s)
    assert r[0] == 0.0 and r[-1] == 1.0 and np.all(np.diff(r) >= 0)
    # The derivative matches the finite difference of r (second-order central difference).
    central = np.gradient(r, t)
    inside = (t > 0.01) & (t < ramp_s - 0.01)
    assert dr[inside] == pytest.approx(central[inside], abs=2e-6)
    assert start_ramp(t, 0.0)[0] == pytest.approx(np.ones_like(t))


def test_command_starts_straight_and_reaches_the_gait():
    config = config_of()
    options = DrakeOptions(start_ramp_cycles=1.0)
    t = np.array([0.0, 2.5, 7.3])
    q, v = commanded_state(config, options, t, 1.1)
    gait = config.scenario.gait
    assert q[0] == pytest.approx(np.zeros(9)) and v[0] == pytest.approx(np.zeros(9))
    assert q[1:] == pytest.approx(gait.joint_angles_rad(t[1:], 9, 1.1))
    assert v[1:] == pytest.approx(gait.joint_velocities_rad_s(t[1:], 9, 1.1))


@pytest.mark.parametrize("height_d", [0.0, 0.5, 1.0])
def test_straight_start_clears_boulders_and_wall(height_d):
    config = config_of({"terrain": {"kind": "aubry_andre", "perturbing_top_height_d": height_d}})
    layout = config.layout()
    y = start_lateral_offset_m(config, layout, DrakeOptions())
    half_width = 0.5 * config.scenario.robot.module_width_m
    # Closed form: the widest boulder is the tallest one's equator within the module height,
    # radius sqrt(r^2 - (clip(z_c, 0, H) - z_c)^2).
    r = layout.boulder_radii_m.max()
    z_c = layout.boulder_centers_m[:, 2].max()
    boulder = math.sqrt(r**2 - (min(max(z_c, 0.0), 0.034) - z_c) ** 2)
    wall = 0.5 * layout.channel_width_m
    assert y - half_width > boulder
    assert y + half_width < wall
    assert y == pytest.approx(0.5 * (boulder + wall))


def test_a_module_too_wide_for_the_side_gap_is_refused():
    config = config_of({"robot": {"module_width_m": 0.05}})
    with pytest.raises(BackendError, match="does not fit"):
        start_lateral_offset_m(config, config.layout(), DrakeOptions())


def test_drag_landscape_is_refused_with_one_line():
    config = config_of({"terrain": {"kind": "drag_landscape"}})
    with pytest.raises(BackendError) as error:
        DrakeBackend().run_trial(config, trial_specs(config, 1)[0])
    assert "\n" not in str(error.value) and "drag" in str(error.value)
