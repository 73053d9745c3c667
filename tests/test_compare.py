"""compare_runs lines up real run directories of two backends; write_comparison writes them."""

from __future__ import annotations

from types import SimpleNamespace
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

from undulate import api
from undulate.backends.base import Backend, finish_trajectory
from undulate.compare import compare_runs, write_comparison
from undulate.gait.kinematics import chain_points_m
from undulate.metrics import TABLES_VERSION, build_tables
from undulate.scenario import initial_conditions, trial_specs, validate_scenario
from undulate.store import RunStore, write_tables
from undulate.trajectory import Outcome, Trajectory


class SlidingBackend(Backend):
    """The commanded shape sliding along +x at `speed` wavelengths per period."""

    name: ClassVar[str] = "sliding_fast"
    speed: ClassVar[float] = 1.0

    def run_trial(self, config, trial):
        rng = trial.rng()
        start = initial_conditions(config, rng)
        scenario = config.scenario
        n = scenario.robot.n_joints
        t = np.arange(0.0, scenario.gait.duration_s + 1e-9, 1.0 / scenario.recording.rate_Hz)
        command = scenario.gait.joint_angles_rad(t, n, start.phase_rad)
        x = start.com_x_m + self.speed * config.wavelength_m / config.period_s * t
        shape = chain_points_m(command, scenario.robot.link_pitch_m)
        points = np.concatenate(
            [shape + np.stack([x, 0 * x], -1)[:, None], np.full((t.size, n + 1, 1), 0.017)], -1
        )
        record = Trajectory(
            time_s=t,
            outcome=Outcome.TIME_LIMIT,
            reason="time_limit",
            wavelength_m=config.wavelength_m,
            period_s=config.period_s,
            com_m=points.mean(axis=1),
            body_points_m=points,
            joint_angles_rad=command,
            commanded_angles_rad=command,
            joint_torques_Nm=np.zeros_like(command),
            attrs={"duration_s": scenario.gait.duration_s},
        )
        return finish_trajectory(
            record, scenario.termination, config.termination_context(config.layout())
        )


class SlowSlidingBackend(SlidingBackend):
    name: ClassVar[str] = "sliding_slow"
    speed: ClassVar[float] = 0.5


SCENARIO = {
    "name": "compare-test",
    "gait": {"kind": "serpenoid", "cycles": 4},
    "terrain": {"kind": "aubry_andre", "channel_length_m": 10.0},
    "recording": {"rate_Hz": 50.0},
    "trials": {"count": 3, "seed": 2},
    "sweep": {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": [0.0, 0.5]}]},
}


def run_in_process(scenario, backend, run_dir):
    """What `undulate run` writes, without worker processes: shards, then the tables."""
    store = RunStore.open(run_dir, scenario, backend=backend)
    instance = backend()
    for config in store.configurations:
        trials = trial_specs(config)
        records = instance.run_trials(config, trials)
        for trial, record in zip(trials, records, strict=True):
            record.attrs.update(
                config_index=config.index, trial_index=trial.trial_index, seed=trial.seed
            )
            record.attrs["backend"] = backend.name
        store.write_shard(config.index, records)
    per_trial, per_config = build_tables(
        (c, store.trajectories(c.index)) for c in store.configurations
    )
    write_tables(per_trial, per_config, run_dir)
    store.mark_tables_written(TABLES_VERSION)
    store.close()
    return run_dir


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    scenario = validate_scenario(SCENARIO, "compare-test")
    return [
        run_in_process(scenario, b, root / b.name) for b in (SlidingBackend, SlowSlidingBackend)
    ]


def test_metrics_line_up_per_backend_against_the_swept_parameter(runs):
    table = compare_runs(runs)
    assert table.index.name == "terrain.perturbing_top_height_d"
    assert list(table.index) == [0.0, 0.5]
    speed = table["D_per_period_mean_lambda"]
    assert list(speed.columns) == ["sliding_fast", "sliding_slow"]
    # Each toy slides at its own prescribed speed whatever the boulders: 1 and 1/2 wavelengths
    # per period. (The metric counts completed periods of a 4-cycle trial, so exactly.)
    assert np.allclose(speed["sliding_fast"], 1.0, rtol=1e-6)
    assert np.allclose(speed["sliding_slow"], 0.5, rtol=1e-6)
    assert table.attrs["scenario_differences"] == []


def stand_in(run_dir, scenario):
    """A loaded run with another scenario: what compare_runs reads of a RunResults."""
    loaded = api.load(run_dir)
    return SimpleNamespace(
        run_dir=loaded.run_dir, backend="other", per_config=loaded.per_config, scenario=scenario
    )


def test_a_different_sweep_cannot_be_lined_up(runs):
    other = dict(SCENARIO, sweep={"axes": [{"parameter": "terrain.beta", "values": [0.5]}]})
    beta = stand_in(runs[1], validate_scenario(other, "other"))
    with pytest.raises(ValueError, match="sweep different parameters"):
        compare_runs([runs[0], beta])


def test_scenarios_that_differ_beyond_the_backend_are_flagged(runs):
    heavy = stand_in(
        runs[1], validate_scenario(dict(SCENARIO, robot={"module_mass_kg": 0.05}), "h")
    )
    with pytest.warns(UserWarning, match="robot.module_mass_kg"):
        table = compare_runs([runs[0], heavy])
    assert table.attrs["scenario_differences"] == ["robot.module_mass_kg"]


def test_two_runs_of_one_backend_are_told_apart_by_directory(runs):
    table = compare_runs([runs[0], runs[0]], metrics=["termination_probability"])
    name = runs[0].name
    assert list(table.columns.get_level_values(1)) == [f"sliding_fast ({name})"] * 2


def test_write_comparison_writes_the_csv_and_a_figure_per_metric(runs, tmp_path):
    metrics = ["D_per_period_mean_lambda", "D_per_period_std_lambda", "termination_probability"]
    paths = write_comparison(runs, tmp_path / "cmp", metrics)
    csv = pd.read_csv(tmp_path / "cmp" / "comparison.csv")
    assert "D_per_period_mean_lambda[sliding_slow]" in csv.columns
    assert (tmp_path / "cmp" / "compare_D_per_period_mean_lambda.png") in paths
    # The std is drawn as error bars, not as a figure of its own.
    assert not (tmp_path / "cmp" / "compare_D_per_period_std_lambda.png").exists()
    assert len(paths) == 3 and all(p.stat().st_size > 1000 for p in paths[1:])


def test_compare_by_default_shows_the_headline_metrics_with_n_and_errors(runs, tmp_path):
    found = api.compare(runs)
    assert found.out_dir == runs[0].parent / f"compare-{runs[0].name}-vs-{runs[1].name}"
    drawn = sorted(p.name for p in found.written if p.suffix == ".png")
    assert "compare_D_per_period_mean_lambda.png" in drawn
    assert "compare_n_trials.png" not in drawn and "compare_msd_fit_start_periods.png" not in drawn
    assert len(drawn) <= 5  # the headline metrics only
    titles = [title for title, _, _ in found.tables]
    assert titles[:2] == ["D/period [λ]", "P(terminated)"]
    _, headers, rows = found.tables[0]
    assert headers == ["h/d", "sliding_fast (n = 3)", "sliding_slow (n = 3)"]
    assert rows[0][1].startswith("1 ± ") and rows[0][2].startswith("0.5 ± ")


def test_undulate_compare_prints_one_warning_line_and_fits_80_columns(runs, tmp_path):
    import subprocess
    import sys

    heavy = tmp_path / "heavy"
    scenario = validate_scenario(dict(SCENARIO, robot={"module_mass_kg": 0.05}), "heavy")
    run_in_process(scenario, SlowSlidingBackend, heavy)
    result = subprocess.run(
        [sys.executable, "-m", "undulate.cli", "compare", str(runs[0]), str(heavy)],
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "COLUMNS": "80"},
    )
    assert result.returncode == 0, result.stderr
    warning_lines = [line for line in result.stderr.splitlines() if "warning" in line]
    assert warning_lines == ["warning: the runs' scenarios also differ in: robot.module_mass_kg"]
    assert "Traceback" not in result.stderr and "warnings.warn" not in result.stderr
    table_lines = [line for line in result.stdout.splitlines() if line[:1] in "┏┃┡│└"]
    assert table_lines and max(len(line) for line in table_lines) <= 80
    assert f"compare-{runs[0].name}-vs-heavy" in result.stdout
