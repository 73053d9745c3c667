"""The replay backend on small logs the tests write: mapping, units, clocks, gaps, outcomes."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from undulate import api
from undulate.backends.replay import ReplayBackend
from undulate.logs import LogFormatError
from undulate.logs.export import write_joint_csv, write_motive_csv
from undulate.scenario import ScenarioError, configurations, trial_specs
from undulate.trajectory import Outcome

ROOT = Path(__file__).resolve().parents[3]
FREQUENCY_HZ = 0.8
AMPLITUDE_DEG = 30.0


def _scenario(tmp_path: Path, replay: dict, **sections) -> Path:
    data = {
        "name": "replay_test",
        "robot": {"n_joints": 4},
        "termination": [],
        "trials": {"count": 1, "randomize_phase": False},
        "recording": {"rate_Hz": 50.0},
        "backends": {"replay": replay},
    }
    data.update(sections)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _replay(path: Path):
    """What `undulate run` does with a scenario file: validate (reads the logs), then replay."""
    scenario = api.validate(path)
    config = configurations(scenario)[0]
    section = ReplayBackend.anchor_section(scenario.backends["replay"], path.parent)
    backend = ReplayBackend(ReplayBackend.options_from(section))
    return backend.run_trials(config, trial_specs(config))


def _wave_deg(time_s, n_joints=4, lag_s=0.0):
    """A travelling wave [deg], joint m lagging by m/4 of a cycle."""
    phase = 2 * np.pi * FREQUENCY_HZ * (time_s[:, None] - lag_s) - np.pi / 2 * np.arange(n_joints)
    return AMPLITUDE_DEG * np.sin(phase)


def _cmu_like_pair(folder: Path, name="run", clock_offset_s=0.5):
    """Commands every 8 ms on one clock, states every 10 ms on another, 0.1 s behind."""
    folder.mkdir(parents=True, exist_ok=True)
    t_cmd = np.arange(0.0, 6.0, 0.008)
    t_state = np.arange(0.0, 6.2, 0.010)
    write_joint_csv(folder / f"{name}_commands.csv", 1.7e9 + t_cmd, _wave_deg(t_cmd))
    write_joint_csv(
        folder / f"{name}_states.csv",
        1.7e9 + clock_offset_s + t_state,
        _wave_deg(t_state, lag_s=0.1),
    )


def test_joint_log_pair_on_two_clocks(tmp_path):
    _cmu_like_pair(tmp_path / "logs")
    path = _scenario(
        tmp_path,
        {
            "reader": "joint_csv",
            "files": [{"commands": "logs/run_commands.csv", "states": "logs/run_states.csv"}],
            "angle_unit": "deg",
            "time_offsets_s": {"joint_angles_rad": -0.5},  # the states clock runs 0.5 s ahead
            "period_s": "unknown",
        },
    )
    (trajectory,) = _replay(path)
    t = trajectory.time_s
    assert t[0] == 0.0 and np.allclose(np.diff(t), 0.02)
    # The overlap of the two aligned clocks: commands 0..5.992 s, states 0..6.19 s.
    assert t[-1] == pytest.approx(5.98, abs=1e-9)
    commanded = np.radians(_wave_deg(t))
    achieved = np.radians(_wave_deg(t, lag_s=0.1))
    # Linear interpolation error is at most h^2/8 max|f''| = h^2/8 A (2 pi f)^2 for spacing h.
    bound = 0.010**2 / 8 * math.radians(AMPLITUDE_DEG) * (2 * np.pi * FREQUENCY_HZ) ** 2
    assert np.max(np.abs(trajectory.commanded_angles_rad - commanded)) <= bound * 1.01
    assert np.max(np.abs(trajectory.joint_angles_rad - achieved)) <= bound * 1.01
    assert trajectory.com_m is None and trajectory.joint_torques_Nm is None
    assert math.isnan(trajectory.period_s) and trajectory.attrs["period_source"] == "unknown"
    assert trajectory.outcome is Outcome.TIME_LIMIT
    assert "no body positions" in trajectory.reason and "undefined" in trajectory.reason
    assert "travel distance, MSD and trapping" in trajectory.attrs["undefined_metrics"]
    assert trajectory.attrs["body_points_source"] == "joint_angle_kinematics"
    assert trajectory.body_points_m.shape == (t.size, 5, 3)
    assert "interpolated linearly" in trajectory.attrs["resampled"]
    assert "samples outside the replayed span" in trajectory.attrs["dropped"]
    attrs = trajectory.attrs
    assert (attrs["config_index"], attrs["trial_index"], attrs["backend"]) == (0, 0, "replay")


def test_implied_shape_counts_only_planar_joints(tmp_path):
    # Angles only on joints 1 and 3, planar_joints [2, 4]: the implied body is straight, so its
    # points lie on the x axis one link pitch apart, centered (closed form, no kinematics code).
    t = np.arange(0.0, 1.0, 0.01)
    angles = np.zeros((t.size, 4))
    angles[:, 0] = 0.4 * np.sin(2 * np.pi * t)
    angles[:, 2] = 0.3
    write_joint_csv(tmp_path / "s.csv", t, angles)
    path = _scenario(
        tmp_path,
        {"files": "s.csv", "planar_joints": [2, 4]},
        robot={"n_joints": 4, "link_pitch_m": 0.05, "module_height_m": 0.03},
        recording={"rate_Hz": 100.0},
    )
    (trajectory,) = _replay(path)
    points = trajectory.body_points_m
    expected_x = 0.05 * (2 - np.arange(5))  # head at +0.1 m, tail at -0.1 m
    np.testing.assert_allclose(
        points[..., 0], np.broadcast_to(expected_x, points.shape[:2]), atol=1e-12
    )
    np.testing.assert_allclose(points[..., 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(points[..., 2], 0.015)
    assert trajectory.com_m is None  # a shape, not a measured position


def test_log_time_base_keeps_samples_exactly(tmp_path):
    t = np.cumsum(np.random.default_rng(2).uniform(0.009, 0.011, 300))
    angles = np.random.default_rng(3).normal(size=(300, 4))
    write_joint_csv(tmp_path / "s.csv", t, angles)
    path = _scenario(tmp_path, {"files": "s.csv", "rate_Hz": "log", "implied_shape": False})
    (trajectory,) = _replay(path)
    np.testing.assert_array_equal(trajectory.joint_angles_rad, angles)
    np.testing.assert_allclose(trajectory.time_s, t - t[0], atol=1e-12)
    assert "kept as recorded" in trajectory.attrs["resampled"]
    assert trajectory.body_points_m is None and trajectory.attrs["body_points_source"] == "none"


def test_glob_gives_one_trial_per_file_set_in_sorted_order(tmp_path):
    for k in range(2):
        _cmu_like_pair(tmp_path / "logs", name=f"run{k}", clock_offset_s=0.0)
    files = {"commands": "logs/run*_commands.csv", "states": "logs/run*_states.csv"}
    path = _scenario(tmp_path, {"files": files, "angle_unit": "deg"}, trials={"count": 2})
    first, second = _replay(path)
    assert (
        "run0_commands.csv" in first.attrs["source"] and "run1_states.csv" in second.attrs["source"]
    )
    assert second.attrs["trial_index"] == 1
    too_many = _scenario(tmp_path, {"files": files}, trials={"count": 3})
    with pytest.raises(ScenarioError, match=r"trials.count is 3 but backends.replay.files holds 2"):
        _replay(too_many)
    # A run asking for more trials than recordings is refused before anything is written.
    out = tmp_path / "run"
    with pytest.raises(ScenarioError, match=r"trials.count is 5 but backends.replay.files holds 2"):
        api.run(path, "replay", trials=5, out=out, workers=1, progress=False)
    assert not out.exists()


def test_joint_count_comes_from_the_log_and_must_match_the_robot(tmp_path):
    _cmu_like_pair(tmp_path)
    path = _scenario(tmp_path, {"files": "run_states.csv"}, robot={"n_joints": 9})
    with pytest.raises(ScenarioError, match="gives 4 joints but robot.n_joints is 9"):
        _replay(path)
    picked = _scenario(
        tmp_path, {"files": "run_states.csv", "joints": [3, 1]}, robot={"n_joints": 2}
    )
    (trajectory,) = _replay(picked)
    assert trajectory.joint_angles_rad.shape[1] == 2
    assert "columns 0, 2 (not in joints)" in trajectory.attrs["dropped"]
    wrong = _scenario(tmp_path, {"files": "run_states.csv", "joints": [7]}, robot={"n_joints": 1})
    with pytest.raises(
        ScenarioError, match=r"backends.replay.joints: .* has no column '7'; it has: 0, 1"
    ):
        api.validate(wrong)


def test_motion_capture_positions_units_frame_gaps_and_exit(tmp_path):
    # Three rigid bodies moving along +x at 0.5 m/s through the 2.44 m channel, exported in
    # millimetres with Motive's y up; the head is occluded for a few frames.
    t = np.arange(0.0, 8.0, 1 / 120)
    points = np.stack(
        [
            np.column_stack([0.5 * t + 0.2 - 0.1 * k, 0.01 * k + 0 * t, 0.02 + 0 * t])
            for k in range(3)
        ],
        1,
    )
    written = points.copy()
    written[100:104, 0] = np.nan
    write_motive_csv(tmp_path / "take.csv", t, written, ["head", "mid", "tail"], unit="mm")
    path = _scenario(
        tmp_path,
        {
            "reader": "motive_csv",
            "files": "take.csv",
            "axes": ["x", "-z", "y"],
            "body_points": ["head", "mid", "tail"],
            "com": "mean",
            "rate_Hz": "log",
        },
        termination=[{"kind": "exit", "point": "com"}],
    )
    (trajectory,) = _replay(path)
    assert trajectory.joint_angles_rad is None and trajectory.commanded_angles_rad is None
    assert trajectory.attrs["body_points_source"] == "measured"
    # The mean of the three points crosses x = 2.44 m when 0.5 t + 0.1 > 2.44, t > 4.68 s.
    exit_index = int(np.flatnonzero(points.mean(axis=1)[:, 0] > 2.44)[0])
    assert trajectory.outcome is Outcome.EXITED and trajectory.n_samples == exit_index + 1
    np.testing.assert_allclose(trajectory.body_points_m, written[: exit_index + 1], atol=1e-9)
    assert np.isnan(trajectory.com_m[100:104]).all()  # a gap in a point is a gap in the mean
    assert "joint tracking error" in trajectory.attrs["undefined_metrics"]


def test_unit_declared_by_the_log_wins_and_a_conflict_is_an_error(tmp_path):
    t = np.arange(0.0, 1.0, 1 / 100)
    write_motive_csv(tmp_path / "take.csv", t, np.zeros((t.size, 1, 3)), ["p"], unit="mm")
    path = _scenario(tmp_path, {"reader": "motive_csv", "files": "take.csv", "length_unit": "m"})
    with pytest.raises(ScenarioError, match="length_unit: m given, but .*take.csv declares mm"):
        api.validate(path)


def test_streams_that_do_not_overlap(tmp_path):
    _cmu_like_pair(tmp_path, clock_offset_s=100.0)
    path = _scenario(
        tmp_path, {"files": [{"commands": "run_commands.csv", "states": "run_states.csv"}]}
    )
    with pytest.raises(LogFormatError, match="do not overlap in time"):
        _replay(path)


def test_span_all_keeps_the_uncovered_ends_as_gaps(tmp_path):
    _cmu_like_pair(tmp_path, clock_offset_s=0.5)
    files = [{"commands": "run_commands.csv", "states": "run_states.csv"}]
    path = _scenario(tmp_path, {"files": files, "span": "all"})
    (trajectory,) = _replay(path)
    # Commands cover 0..5.992 s, states 0.5..6.69 s: commands end first, states start late.
    late = trajectory.time_s > 5.992 + 1e-9
    early = trajectory.time_s < 0.5 - 1e-9
    assert np.isnan(trajectory.commanded_angles_rad[late]).all()
    assert np.isnan(trajectory.joint_angles_rad[early]).all()
    assert np.isfinite(trajectory.joint_angles_rad[~early]).all()
    assert "samples in gaps (NaN)" in trajectory.attrs["resampled"]


def test_bad_log_is_reported_before_anything_is_written(tmp_path):
    (tmp_path / "s.csv").write_text("0.1,0.2,0.3,0.4,0.0\n0.1,0.2,oops,0.4,0.01\n")
    path = _scenario(tmp_path, {"files": "s.csv"})
    out = tmp_path / "run"
    for args in (["validate", path], ["run", path, "--backend", "replay", "--out", out]):
        result = subprocess.run(
            [sys.executable, "-m", "undulate.cli", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=120,
        )
        assert result.returncode == 2, result.stderr
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert (
            len(lines) == 1 and "s.csv: line 2, column 3: expected a number, got 'oops'" in lines[0]
        )
    assert not out.exists()


def test_relative_paths_resolve_against_the_scenario_file(tmp_path, monkeypatch):
    _cmu_like_pair(tmp_path / "exp")
    path = _scenario(tmp_path / "exp", {"files": "run_states.csv"})
    monkeypatch.chdir(ROOT)
    scenario = api.validate(path)  # reads the log relative to tmp_path/exp, not the cwd
    anchored = ReplayBackend.anchor_section(scenario.backends["replay"], path.parent)
    assert Path(anchored["base_dir"]) == (tmp_path / "exp").resolve()
    missing = _scenario(tmp_path, {"files": "nowhere/run_states.csv"})
    with pytest.raises(LogFormatError, match=r"nowhere/run_states.csv: no such file"):
        api.validate(missing)
