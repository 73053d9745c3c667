"""The RFT backend as a backend: registry, scenarios, records, terrains, termination, options."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from undulate import registry
from undulate.api import validate
from undulate.backends.base import BackendError, get_backend
from undulate.backends.rft import RFTBackend, integrate
from undulate.backends.rft.mapping import boulder_calibration, landscape_for
from undulate.metrics import trial_metrics
from undulate.scenario import (
    ScenarioError,
    configurations,
    initial_conditions,
    load_scenario,
    trial_specs,
    validate_scenario,
)
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.terrain.base import TerrainSpec
from undulate.terrain.drag_landscape import DragLandscapeTerrain
from undulate.testing import check_backend
from undulate.trajectory import Outcome

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = [
    ROOT / "scenarios" / f"rft_{name}.yaml" for name in ("golden", "beta_half", "beta_two_thirds")
]


#: The golden scenario records no joint angles; some tests need every channel.
EVERY_CHANNEL = "recording.channels=[com_m,body_points_m,joint_angles_rad,joint_torques_Nm]"


def test_conformance_checks_pass_on_boulders_and_on_the_drag_landscape():
    check_backend("rft")  # the default conformance scenario: aubry_andre boulders
    check_backend("rft", SCENARIOS[0])


def test_records_only_the_channels_the_scenario_asks_for():
    scenario = load_scenario(SCENARIOS[0], ["trials.count=2"])
    assert scenario.recording.channels == ["com_m", "joint_torques_Nm"]
    config = configurations(scenario)[1]
    for record in RFTBackend.for_configuration(config).run_trials(config, trial_specs(config)):
        assert record.channels == ("com_m", "joint_torques_Nm")


def test_a_stored_record_without_the_body_gets_it_rebuilt_for_the_viewers(tmp_path):
    """The golden scenario stores no body points; the viewers get the recorded ones back."""
    from undulate import api

    every = ["recording.channels=[com_m,body_points_m,joint_angles_rad,joint_torques_Nm]"]
    runs = {}
    for name, overrides in (("lean", []), ("full", every)):
        api.run(
            SCENARIOS[0],
            "rft",
            overrides=overrides,
            trials=3,
            workers=1,
            out=tmp_path / name,
            progress=False,
        )
        runs[name] = api.load(tmp_path / name)
    for config_index in (0, 6):  # Gamma = 0 (locked) and Gamma/Delta = 1 (traps)
        for trial in range(3):
            lean = runs["lean"].trajectory(config_index, trial)
            assert lean.body_points_m is None and "derived_channels" not in lean.attrs
            rebuilt = runs["lean"].trajectory(config_index, trial, derived=True)
            recorded = runs["full"].trajectory(config_index, trial)
            assert rebuilt.attrs["derived_channels"] == ["body_points_m", "joint_angles_rad"]
            np.testing.assert_array_equal(rebuilt.com_m, recorded.com_m)
            # both are float32 in the file; the rebuilt ones start from the float32 center, so
            # they may differ by the rounding of an 8 m coordinate (5e-7 m), never more
            np.testing.assert_allclose(rebuilt.body_points_m, recorded.body_points_m, atol=2e-6)
            np.testing.assert_allclose(
                rebuilt.joint_angles_rad, recorded.joint_angles_rad, atol=1e-6
            )
            # a record that has its channels gets nothing rebuilt
            complete = runs["full"].trajectory(config_index, trial, derived=True)
            assert "derived_channels" not in complete.attrs


def test_runs_the_golden_scenario_from_the_registry():
    scenario = load_scenario(
        SCENARIOS[0],
        [
            "trials.count=3",
            "recording.channels=[com_m,body_points_m,joint_angles_rad,joint_torques_Nm]",
        ],
    )
    backend_cls = get_backend("rft")
    assert backend_cls is RFTBackend
    configs = configurations(scenario)
    for config in (configs[0], configs[6]):
        trials = trial_specs(config)
        records = backend_cls.for_configuration(config).run_trials(config, trials)
        assert len(records) == 3
        n_joints = config.scenario.robot.n_joints
        rate = config.scenario.recording.rate_Hz
        n_samples = int(round(config.scenario.gait.duration_s * rate)) + 1
        for trial, record in zip(trials, records, strict=True):
            start = initial_conditions(config, trial.rng())
            assert record.attrs["backend"] == "rft"
            assert record.attrs["config_index"] == config.index
            assert record.attrs["trial_index"] == trial.trial_index
            assert record.attrs["seed"] == trial.seed
            assert record.outcome is Outcome.TIME_LIMIT and record.reason == "time_limit"
            assert record.wavelength_m == config.wavelength_m
            assert record.period_s == config.period_s
            assert np.allclose(record.time_s, np.arange(n_samples) / rate)
            assert record.com_m.shape == (n_samples, 3)
            assert record.com_m[0, 0] == pytest.approx(start.com_x_m, abs=1e-15)
            assert np.all(record.com_m[:, 1:] == 0)
            assert record.body_points_m.shape == (n_samples, n_joints + 1, 3)
            assert np.all(
                record.body_points_m[:, 0, 0] > record.body_points_m[:, -1, 0]
            )  # head first
            assert record.joint_angles_rad.shape == (n_samples, n_joints)
            assert record.joint_torques_Nm.shape == (n_samples, n_joints)
            assert record.commanded_angles_rad is None
            assert np.all(np.isfinite(record.joint_torques_Nm))


def test_body_points_lie_on_the_prescribed_wave():
    config = configurations(load_scenario(SCENARIOS[0], ["trials.count=1", EVERY_CHANNEL]))[0]
    trial = trial_specs(config)[0]
    backend = RFTBackend.for_configuration(config)
    record = backend.run_trial(config, trial)
    body = backend.model(config).body
    phase = -initial_conditions(config, trial.rng()).phase_rad
    s = record.body_points_m[..., 0] - record.com_m[:, :1]
    expected = body.lateral_displacement_m(s, record.time_s[:, None], phase)
    assert np.max(np.abs(record.body_points_m[..., 1] - expected)) < 1e-12
    # Default amplitude: the gait's heading amplitude is the slope amplitude b k.
    heading = config.scenario.gait.heading_amplitude_rad(config.scenario.robot.n_joints)
    assert body.amplitude_m * body.k_per_m == pytest.approx(heading, rel=1e-12)


def test_modules_are_one_pitch_apart_in_arc_length_along_the_wave():
    """The tabulated chain against a direct quadrature of the arc length between neighbours."""
    config = configurations(load_scenario(SCENARIOS[0], ["trials.count=1"]))[0]
    body, robot = RFTBackend.for_configuration(config).model(config).body, config.scenario.robot
    time_s = np.linspace(0.0, body.period_s, 37)
    s = body.modules_on_wave_m(time_s, 0.9, robot.link_pitch_m, robot.n_modules)  # (T, modules)
    theta = body.omega_rad_s * time_s[:, None] + 0.9
    # Gauss-Legendre on each gap: the integrand sqrt(1 + (b k cos(k s + theta))^2) is smooth
    nodes, weights = np.polynomial.legendre.leggauss(40)
    head, tail = s[:, :-1, None], s[:, 1:, None]
    mid, half = (head + tail) / 2, (head - tail) / 2
    slope = (
        body.amplitude_m
        * body.k_per_m
        * np.cos(body.k_per_m * (mid + half * nodes) + theta[..., None])
    )
    gaps = half[..., 0] * (np.sqrt(1 + slope**2) @ weights)
    # the table's linear interpolation is good to 1e-7 m; the quadrature to round-off
    np.testing.assert_allclose(gaps, robot.link_pitch_m, atol=1e-7)
    centered = s[:, robot.n_modules // 2 - 1 : robot.n_modules // 2 + 1].mean(axis=1)
    assert np.max(np.abs(centered)) < 0.5 * robot.link_pitch_m  # the chain straddles s = 0


def test_the_shipped_golden_sweep_reads_a_pure_tone_at_gamma_zero_after_the_settling():
    """Gamma = 0: each record settles from its random start onto the locked state, then its head
    torque is a pure tone. The metrics leave out the stated start transient (one period)."""
    ratios = {}
    for cycles in (1.0, 0.0):
        scenario = load_scenario(
            SCENARIOS[0], ["trials.count=12", f"backends.rft.start_transient_cycles={cycles}"]
        )
        config = configurations(scenario)[0]
        assert config.values == {"terrain.gamma_over_delta": 0.0}
        records = RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))
        assert {r.attrs["start_transient_s"] for r in records} == {cycles * config.period_s}
        ratios[cycles] = [trial_metrics(r)["P_broad_over_P0"] for r in records]
    np.testing.assert_allclose(ratios[1.0], 1.0, atol=1e-3)
    assert np.mean(ratios[0.0]) > 1.2  # the whole record, settling included, is not a tone


def test_run_trial_is_one_row_of_run_trials():
    config = configurations(load_scenario(SCENARIOS[0], ["trials.count=3"]))[4]
    backend = RFTBackend.for_configuration(config)
    trials = trial_specs(config)
    batch = backend.run_trials(config, trials)
    single = backend.run_trial(config, trials[2])
    for name in ("com_m", "body_points_m", "joint_angles_rad", "joint_torques_Nm"):
        assert np.array_equal(getattr(single, name), getattr(batch[2], name))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_sweep_gamma_over_delta_and_keep_the_full_record(path):
    scenario = validate(path)
    assert isinstance(scenario.terrain, DragLandscapeTerrain)
    assert scenario.sweep.axes[0].parameter == "terrain.gamma_over_delta"
    values = scenario.sweep.axes[0].values
    assert values[0] == 0 and values[-1] == 2
    assert scenario.trials.count >= 200
    assert [rule.kind for rule in scenario.termination] == ["time_limit"]
    assert "rft" in scenario.backends


def test_boulders_map_to_drag_by_exposed_height():
    """The height_ratio map: Gamma/Delta = h/s; each row's term is zero at its boulders,
    positive behind them (the flank the body reaches first) and negative ahead."""
    terrain = AubryAndreTerrain(
        base_top_height_d=0.2, perturbing_top_height_d=0.5, perturbing_offset_m=0.01
    )
    landscape, delta, gamma, spacing = landscape_for(
        terrain, 0.31, boulder_drag_per_d=16.5, boulder_map="height_ratio"
    )
    assert (delta, gamma) == (16.5 * 0.2, 16.5 * 0.5)
    assert gamma / delta == pytest.approx(0.5 / 0.2)
    assert spacing == pytest.approx(0.155)
    layout = terrain.layout(0.31)
    for row, amplitude in ((0, delta), (1, gamma)):
        term = row_term(landscape, row)
        centers = layout.boulder_centers_m[layout.boulder_rows == row, 0][:5]
        assert np.allclose(term(centers), 0.0, atol=1e-12 * amplitude)
        assert np.all(term(centers - 1e-3) > 0) and np.all(term(centers + 1e-3) < 0)
    flat = AubryAndreTerrain(perturbing_top_height_d=0.0)
    for boulder_map in ("height_ratio", "calibrated"):
        assert landscape_for(flat, 0.31, 16.5, boulder_map)[0].n_terms == 1


def row_term(landscape, index):
    def term(x):
        return landscape.amplitudes[index] * np.sin(
            landscape.wavenumbers_per_m[index] * x + landscape.phases_rad[index]
        )

    return term


@pytest.mark.parametrize("boulder_map", ["calibrated", "height_ratio"])
def test_boulder_scenario_runs_with_the_mapped_drag(boulder_map):
    """The calibrated map is the default; each map's Gamma/Delta reaches the records."""
    overrides = ["trials.count=2"]
    if boulder_map != "calibrated":
        overrides.append(f"backends.rft.boulder_map={boulder_map}")
    scenario = load_scenario(ROOT / "scenarios" / "aa_golden.yaml", overrides)
    config = configurations(scenario)[2]
    records = RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))
    assert len(records) == 2
    h = config.scenario.terrain.perturbing_top_height_d
    s = config.scenario.terrain.base_top_height_d
    per_h = (
        boulder_calibration().gamma_over_delta_per_h_over_d
        if boulder_map == "calibrated"
        else 1 / s
    )
    assert records[0].attrs["gamma"] / records[0].attrs["delta"] == pytest.approx(per_h * h)


class _FlatTerrain(TerrainSpec):
    kind: Literal["rft_test_flat"] = "rft_test_flat"

    def layout(self, body_wavelength_m, rng=None):
        return DragLandscapeTerrain().layout(body_wavelength_m, rng)


def test_other_terrains_raise_a_one_line_backend_error():
    registry.register("terrains", "rft_test_flat", _FlatTerrain)
    try:
        config = configurations(
            validate_scenario({"terrain": {"kind": "rft_test_flat"}}, "flat terrain test")
        )[0]
        with pytest.raises(BackendError) as error:
            RFTBackend.for_configuration(config).run_trials(config, trial_specs(config, 1))
        message = str(error.value)
        assert "rft_test_flat" in message and "\n" not in message
    finally:
        registry.unregister("terrains", "rft_test_flat")


def test_trapped_rule_in_the_scenario_ends_the_trial(make_config):
    config = make_config(
        gamma_over_delta=2.0,
        trials=3,
        termination=[{"kind": "trapped"}, {"kind": "time_limit"}],
    )
    records = RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))
    for record in records:
        assert record.outcome is Outcome.TERMINATED and record.reason == "trapped"
        assert record.time_s[-1] < config.scenario.gait.duration_s
        assert record.attrs["rft_localized"] is True  # classified on the full simulated run


def test_a_diverging_trial_fails_without_stopping_the_others(make_config):
    config = make_config(trials=2, rft={"amplitude_over_wavelength": 0.1})
    data = config.scenario.resolved_dict()
    data["terrain"]["delta"] = 1e308
    config = configurations(validate_scenario(data, "overflow"))[0]
    records = RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))
    assert [r.outcome for r in records] == [Outcome.FAILED, Outcome.FAILED]
    assert all("diverged" in r.reason and "\n" not in r.reason for r in records)


def test_options_are_strict_and_named_in_errors(tmp_path):
    text = SCENARIOS[0].read_text().replace("steps_per_period: 64", "steps_per_periods: 64")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"backends\.rft\.steps_per_periods"):
        validate(path)


def test_torque_scale_is_the_drag_coefficient(make_config):
    one = make_config(trials=1, cycles=1.0)
    three = make_config(trials=1, cycles=1.0, rft={"drag_coefficient_N_s_per_m2": 3.0})
    a = RFTBackend.for_configuration(one).run_trials(one, trial_specs(one))[0]
    b = RFTBackend.for_configuration(three).run_trials(three, trial_specs(three))[0]
    assert np.allclose(b.joint_torques_Nm, 3.0 * a.joint_torques_Nm, rtol=1e-14, atol=0)
    assert np.array_equal(a.com_m, b.com_m)
    assert math.isfinite(float(np.max(np.abs(a.joint_torques_Nm))))


@pytest.mark.skipif(not integrate.numba_available(), reason="numba is not installed")
def test_a_trial_is_bit_identical_whatever_it_is_batched_with():
    """Shards of any composition give the same records: the compiled kernel treats each trial
    on its own, and the executors rely on it."""
    config = configurations(load_scenario(SCENARIOS[0], ["trials.count=70", EVERY_CHANNEL]))[6]
    backend = RFTBackend.for_configuration(config)
    trials = trial_specs(config)
    batch = backend.run_trials(config, trials)
    for alone, together in (
        (backend.run_trials(config, trials[60:])[9], batch[69]),
        (backend.run_trial(config, trials[33]), batch[33]),
    ):
        for name in ("com_m", "body_points_m", "joint_angles_rad", "joint_torques_Nm"):
            assert np.array_equal(getattr(alone, name), getattr(together, name))


def test_the_landscape_attached_for_the_viewers_is_the_model_s_over_the_whole_channel():
    scenario = validate(ROOT / "scenarios" / "rft_golden.yaml")
    config = configurations(scenario)[3]
    backend = RFTBackend.for_configuration(config)
    attached = backend.configuration_data(config)["drag_anisotropy"]
    x_m, xi = np.asarray(attached["x_m"]), np.asarray(attached["xi"])
    np.testing.assert_array_equal(xi, backend.model(config).landscape.xi(x_m))
    assert np.all(np.diff(x_m) > 0)
    assert x_m[0] <= -config.wavelength_m + 1e-12
    assert x_m[-1] >= config.layout().channel_length_m + config.wavelength_m - 1e-12


def test_a_single_worker_runs_in_this_process_and_gives_the_same_tables(tmp_path):
    """RFT cannot abort its process, so one worker is no worker: nothing to start or send."""
    from undulate import api

    one = api.plan_run(SCENARIOS[0], RFTBackend, trials=4, workers=1, out=tmp_path / "one")
    assert one.execution.executor == "inline"
    drake = api.plan_run(SCENARIOS[0], api.resolve_backend("drake"), workers=1, out=tmp_path)
    assert drake.execution.executor == "local"  # an engine that can abort keeps its worker
    api.run(one, progress=False)
    api.run(SCENARIOS[0], "rft", trials=4, workers=2, out=tmp_path / "two", progress=False)
    for name in ("per_trial.csv", "per_config.csv"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()
