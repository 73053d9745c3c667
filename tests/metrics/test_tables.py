"""The per-trial and per-configuration tables, their CSV files, and the metric plugin contract."""

import math
import os
import stat

import numpy as np
import pandas as pd
import pytest

from metrics.helpers import PERIOD_S, times, trajectory
from undulate import registry
from undulate.metrics import (
    CONFIG_COLUMNS,
    SUMMARY_COLUMNS,
    TRIAL_COLUMNS,
    MetricUndefined,
    build_tables,
    configuration_metrics,
    protocol_duration_s,
    summary_table,
    trial_metrics,
)
from undulate.scenario import configurations, validate_scenario
from undulate.store import read_tables, write_tables
from undulate.trajectory import Outcome

SWEEP = "terrain.perturbing_top_height_d"


@pytest.fixture(scope="module")
def configs():
    scenario = validate_scenario(
        {
            "gait": {"kind": "serpenoid", "frequency_Hz": 1 / PERIOD_S, "cycles": 10},
            "sweep": {"axes": [{"parameter": SWEEP, "values": [0.0, 0.65]}]},
        },
        "test",
    )
    return configurations(scenario)


def full_trial(index, speed=1.0, outcome=Outcome.TIME_LIMIT, periods=10.0, **kw):
    t = times(periods)
    sway = 0.05 * np.sin(4 * np.pi * t / PERIOD_S)
    torque = np.sin(2 * np.pi * t / PERIOD_S) + 0.2 * np.sin(6 * np.pi * t / PERIOD_S)
    record = trajectory(
        t, speed * t / PERIOD_S + sway, outcome=outcome, torque_head_Nm=torque, angles=True, **kw
    )
    record.attrs.update(trial_index=index, seed=1000 + index, backend="test")
    return record


def test_build_tables_has_the_documented_columns_and_values(configs):
    groups = [
        (configs[0], (full_trial(i, speed=0.9 + 0.05 * i) for i in range(4))),
        (
            configs[1],
            [full_trial(0, periods=3.0, outcome=Outcome.TERMINATED), full_trial(1, speed=0.2)],
        ),
    ]
    per_trial, per_config = build_tables(groups, plugins={})
    assert list(per_trial.columns) == ["config_index", "trial_index", SWEEP, *TRIAL_COLUMNS]
    assert list(per_config.columns) == ["config_index", SWEEP, *CONFIG_COLUMNS]
    assert per_trial[SWEEP].tolist() == [0.0] * 4 + [0.65] * 2
    first = per_config.iloc[0]
    assert first["n_trials"] == 4 and first["termination_probability"] == 0.0
    assert first["D_per_period_mean_lambda"] == pytest.approx(np.mean([0.9, 0.95, 1.0, 1.05]))
    assert first["D_per_period_std_lambda"] == pytest.approx(np.std([0.9, 0.95, 1.0, 1.05], ddof=1))
    assert first["msd_exponent"] == pytest.approx(2.0, abs=0.02)  # ballistic with a small sway
    # head torque a fundamental plus a third harmonic of 0.2: (1 + 0.04) / 1
    assert first["P_broad_over_P0_mean"] == pytest.approx(1.04, rel=1e-9)
    assert math.isnan(first["alpha"]) and "alpha: 4 finite travel distances" in first["undefined"]
    second = per_config.iloc[1]
    assert second["termination_probability"] == 0.5
    # the terminated trial traveled 3 wavelengths and stays there for the 10-period protocol
    stopped = per_trial[(per_trial.config_index == 1) & (per_trial.trial_index == 0)].iloc[0]
    assert stopped["D_per_period_lambda"] == pytest.approx(0.3, abs=1e-3)
    assert stopped["tracking_lag_s"] == pytest.approx(0.04, abs=1e-3)
    assert stopped["gait_frequency_Hz"] == pytest.approx(0.5, rel=3e-3)
    assert stopped["undefined"] == (
        "torque_spectrum: the torque record spans 3 gait periods; the spectrum needs 5"
    )


def test_tables_round_trip_through_csv(configs, tmp_path):
    per_trial, per_config = build_tables(
        [(configs[0], [full_trial(i) for i in range(3)]), (configs[1], [])], plugins={}
    )
    paths = write_tables(per_trial, per_config, tmp_path)
    assert [p.name for p in paths] == ["per_trial.csv", "per_config.csv"]
    back_trial, back_config = read_tables(tmp_path)
    pd.testing.assert_frame_equal(back_trial, per_trial, check_dtype=False)
    pd.testing.assert_frame_equal(back_config, per_config, check_dtype=False)
    plain = pd.read_csv(tmp_path / "per_config.csv")  # what any pandas user does
    assert plain.loc[1, "n_trials"] == 0 and math.isnan(plain.loc[1, "msd_exponent"])
    header = (tmp_path / "per_trial.csv").read_text().splitlines()[0]
    assert header.startswith(f"config_index,trial_index,{SWEEP},seed")  # one plain header line


def test_an_empty_ensemble_gives_a_clear_row(configs):
    _, per_config = build_tables([(configs[0], [])], plugins={})
    row = per_config.iloc[0]
    assert row["n_trials"] == 0 and row["undefined"] == "all: no trials"
    assert math.isnan(row["D_per_period_mean_lambda"]) and math.isnan(
        row["termination_probability"]
    )
    per_trial, per_config = build_tables([], plugins={})
    assert per_trial.empty and list(per_config.columns) == ["config_index", *CONFIG_COLUMNS]
    assert configuration_metrics([], pd.DataFrame())["undefined"] == "all: no trials"


def test_missing_channels_make_their_metrics_nan_with_reasons():
    t = times(10)
    joints_only = trajectory(
        t, angles=True, period_s=math.nan, wavelength_m=math.nan
    )  # a servo log
    row = trial_metrics(joints_only, plugins={})
    assert row["period_source"] == "commanded_angles"
    assert row["tracking_rms_error_rad"] > 0 and row["gait_frequency_Hz"] == pytest.approx(
        0.5, rel=3e-3
    )
    for column in ("D_m", "D_lambda", "D_per_period_lambda", "n_trap_episodes", "P_broad_over_P0"):
        assert math.isnan(row[column]), column
    assert "travel: this trajectory has no com_m channel" in row["undefined"]
    assert "torque_spectrum: this trajectory has no joint_torques_Nm channel" in row["undefined"]


def test_a_trial_that_ends_in_its_first_period_gives_a_row_with_reasons():
    record = full_trial(0, periods=0.02, outcome=Outcome.TERMINATED)  # 5 samples, 0.04 s
    row = trial_metrics(record, duration_s=10 * PERIOD_S, plugins={})
    travelled = 0.02 + 0.05 * np.sin(4 * np.pi * 0.02)  # X at the end, sway included
    assert row["D_per_period_lambda"] == pytest.approx(travelled / 10)  # localized: held 10 periods
    for column in ("gait_frequency_Hz", "P_broad_over_P0", "n_trap_episodes", "tracking_lag_s"):
        assert math.isnan(row[column]), column
    assert row["n_backward_events"] == 0  # a 0.02-period record shows no reversal
    for group in ("gait_frequency_Hz:", "torque_spectrum:", "trapping:", "tracking_lag_s:"):
        assert group in row["undefined"]


def test_an_empty_record_and_all_failed_ensemble(configs):
    failed = trajectory(np.array([0.0]), outcome=Outcome.FAILED)
    row = trial_metrics(failed, plugins={})
    assert row["outcome"] == "failed" and row["undefined"] == "all: the record has 1 sample(s)"
    _, per_config = build_tables([(configs[0], [failed])], plugins={})
    assert per_config.iloc[0]["n_failed"] == 1
    assert "every trial failed" in per_config.iloc[0]["undefined"]


def test_trajectory_of_another_configuration_is_refused(configs):
    record = full_trial(0)
    record.attrs["config_index"] = 1
    with pytest.raises(ValueError, match="grouped under configuration 0"):
        build_tables([(configs[0], [record])], plugins={})


def test_summary_table_is_sweep_then_summary_columns(configs):
    _, per_config = build_tables([(configs[0], [full_trial(0)])], plugins={})
    assert list(summary_table(per_config).columns) == ["config_index", SWEEP, *SUMMARY_COLUMNS]


def test_protocol_duration_is_the_shortest_time_limit(configs):
    assert protocol_duration_s(configs[0]) == pytest.approx(10 * PERIOD_S)
    scenario = validate_scenario(
        {"termination": [{"kind": "time_limit", "cycles": 4}, {"kind": "exit"}]}, "test"
    )
    config = configurations(scenario)[0]
    assert protocol_duration_s(config) == pytest.approx(4 * config.period_s)


class PeakHeight:
    """A plugin with its own configuration summary."""

    def __call__(self, trajectory):
        trajectory.require("com_m")
        return {"x_end_m": float(trajectory.com_m[-1, 0]), "label": "ok"}

    def per_configuration(self, trial_rows):
        return {"x_end_max_m": float(trial_rows["peak__x_end_m"].max())}


def test_plugin_columns_and_failures(configs):
    def broken(trajectory):
        raise RuntimeError("boom")

    def no_torque(trajectory):
        raise MetricUndefined("not today")

    plugins = {
        "peak": PeakHeight(),
        "broken": broken,
        "lazy": no_torque,
        "mean": lambda tr: {"one": 1},
    }
    with pytest.warns(UserWarning, match="metric plugin 'broken' failed"):
        per_trial, per_config = build_tables(
            [(configs[0], [full_trial(0), full_trial(1)])], plugins=plugins
        )
    assert per_trial["peak__label"].tolist() == ["ok", "ok"]
    assert "plugin broken: failed: RuntimeError: boom" in per_trial.loc[0, "undefined"]
    assert "plugin lazy: not today" in per_trial.loc[0, "undefined"]
    assert per_config.loc[0, "peak__x_end_max_m"] == pytest.approx(per_trial["peak__x_end_m"].max())
    assert per_config.loc[0, "mean__one_mean"] == 1 and per_config.loc[0, "mean__one_std"] == 0
    with pytest.warns(UserWarning, match="'bad' failed"):
        row = trial_metrics(full_trial(0), plugins={"bad": lambda tr: {"x": [1, 2]}})
    assert (
        "plugin bad: failed: TypeError: a metric value must be a number or a string"
        in row["undefined"]
    )


class EndInBatches:
    """x at the end of each record, by the call and by a batch that drops every other record."""

    def __init__(self, batch_error=None):
        self.batch_error = batch_error
        self.batched = 0

    def __call__(self, trajectory):
        trajectory.require("com_m")
        if trajectory.attrs["trial_index"] == 2:
            raise MetricUndefined("trial 2 is not measured")
        return {"x_m": float(trajectory.com_m[-1, 0])}

    def batch(self, trajectories):
        if self.batch_error is not None:
            raise self.batch_error
        found = []
        for k, record in enumerate(trajectories):
            if k % 2:
                found.append(None)  # left to the call
            elif record.attrs["trial_index"] == 2:
                found.append(MetricUndefined("trial 2 is not measured"))
            else:
                found.append({"x_m": float(record.com_m[-1, 0])})
                self.batched += 1
        return found


def test_a_plugin_batch_gives_the_rows_its_call_gives(configs):
    records = [full_trial(i, speed=0.9 + 0.05 * i) for i in range(6)]
    called, _ = build_tables(
        [(configs[0], records)], plugins={"end": lambda tr: EndInBatches()(tr)}
    )
    batched_plugin = EndInBatches()
    batched, _ = build_tables([(configs[0], records)], plugins={"end": batched_plugin})
    assert batched_plugin.batched == 2  # trials 0 and 4 from the batch, 2 undefined there
    pd.testing.assert_frame_equal(batched, called)
    assert "plugin end: trial 2 is not measured" in batched.loc[2, "undefined"]
    assert np.isnan(batched.loc[2, "end__x_m"])

    failing = EndInBatches(batch_error=RuntimeError("no batch today"))
    with pytest.warns(UserWarning, match="'end': batch failed .*no batch today.*one record at a"):
        fallen_back, _ = build_tables([(configs[0], records)], plugins={"end": failing})
    pd.testing.assert_frame_equal(fallen_back, called)


def test_registered_plugins_run_by_default(configs):
    registry.register("metrics", "end_x", lambda tr: {"m": float(tr.com_m[-1, 0])})
    try:
        row = trial_metrics(full_trial(0))
    finally:
        registry.unregister("metrics", "end_x")
    assert "end_x__m" in row
    assert row["torque_load__peak_joint"] == 1  # built-in plugins: the head carries the torque
    assert "plugin body_excursion: this trajectory has no body_points_m channel" in row["undefined"]


def test_a_shape_drawn_from_joint_angles_is_not_a_position(configs):
    """A replayed joint log may carry body points from kinematics: no travel, no termination."""
    from undulate.gait import chain_points_m

    t = times(10)
    log = trajectory(t, angles=True)
    shape = chain_points_m(log.joint_angles_rad, 0.055)
    log.body_points_m = np.concatenate([shape, np.zeros(shape.shape[:2] + (1,))], axis=2)
    log.attrs.update(trial_index=0, body_points_source="joint_angle_kinematics")
    row = trial_metrics(log, plugins={})
    assert math.isnan(row["D_m"]) and math.isnan(row["D_per_period_lambda"])
    assert "com_m" in row["undefined"]
    _, per_config = build_tables([(configs[0], [log])], plugins={})
    config_row = per_config.iloc[0]
    assert math.isnan(config_row["termination_probability"])
    assert "no trial has body positions" in config_row["undefined"]
    measured = trajectory(t, angles=True)
    measured.body_points_m = log.body_points_m + np.array([0.001, 0.0, 0.0]) * t[:, None, None]
    assert trial_metrics(measured, plugins={})["D_m"] == pytest.approx(0.001 * t[-1])


def test_tables_are_written_atomically_readable_and_also_as_parquet(configs, tmp_path):
    per_trial, per_config = build_tables(
        [(configs[0], [full_trial(i) for i in range(3)]), (configs[1], [])], plugins={}
    )
    umask = os.umask(0o022)
    try:
        write_tables(per_trial, per_config, tmp_path)
        write_tables(per_trial, per_config, tmp_path)  # rewriting replaces, leaves nothing behind
    finally:
        os.umask(umask)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["per_config.csv", "per_config.parquet", "per_trial.csv", "per_trial.parquet"]
    for name in names:  # a collaborator can read them (not mkstemp's 0600)
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name
    back = pd.read_parquet(tmp_path / "per_trial.parquet")
    pd.testing.assert_frame_equal(back, per_trial)
    assert pd.read_parquet(tmp_path / "per_config.parquet")["n_trials"].tolist() == [3, 0]


def test_a_column_of_text_and_numbers_is_written_to_parquet_as_text(tmp_path):
    pyarrow_parquet = pytest.importorskip("pyarrow.parquet")
    per_config = pd.DataFrame({"config_index": [0, 1], "terrain.beta": ["golden", 0.5]})
    write_tables(pd.DataFrame({"config_index": [0, 1]}), per_config, tmp_path)
    stored = pyarrow_parquet.read_table(tmp_path / "per_config.parquet").to_pandas()
    assert list(stored["terrain.beta"]) == ["golden", "0.5"]
    assert list(stored["config_index"]) == [0, 1]
