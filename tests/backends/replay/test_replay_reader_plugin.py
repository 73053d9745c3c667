"""A reader registered from code, as docs/replay.md shows, replays like a built-in one."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
import yaml

from undulate import api, registry
from undulate.backends.replay import ReplayBackend
from undulate.logs import LogFormatError, LogReader, Recording, Stream, check_increasing
from undulate.scenario import ScenarioError, configurations, trial_specs


class ServoTSVReader(LogReader):
    """Tab-separated servo logs: time [ms] then one achieved angle [deg] per joint."""

    name: ClassVar[str] = "servo_tsv"
    description: ClassVar[str] = "tab-separated servo log, time in ms, angles in degrees"
    roles: ClassVar[tuple[str, ...]] = ("log",)

    def read(self, files: dict[str, Path]) -> list[Recording]:
        path = files["log"]
        try:
            data = np.loadtxt(path, delimiter="\t", ndmin=2)
        except ValueError as error:
            raise LogFormatError(path, None, f"expected tab-separated numbers ({error})") from None
        time_s = data[:, 0] * 1e-3
        check_increasing(time_s, path, [f"line {i + 1}" for i in range(len(time_s))])
        labels = tuple(str(m) for m in range(1, data.shape[1]))
        stream = Stream("joint_angles_rad", time_s, data[:, 1:], labels, "deg", str(path))
        return [Recording(source=str(path), streams=[stream])]


@pytest.fixture
def servo_tsv():
    registry.register("log_readers", "servo_tsv", ServoTSVReader)
    yield
    registry.unregister("log_readers", "servo_tsv")


def _scenario(tmp_path, replay):
    data = {
        "robot": {"n_joints": 2},
        "termination": [],
        "trials": {"count": 1},
        "recording": {"rate_Hz": 100.0},
        "backends": {"replay": replay},
    }
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_plugin_reader_declaring_degrees(tmp_path, servo_tsv):
    time_ms = np.arange(0, 1000, 10.0)
    degrees = np.column_stack([90.0 * np.ones_like(time_ms), -45.0 * np.ones_like(time_ms)])
    np.savetxt(tmp_path / "log.tsv", np.column_stack([time_ms, degrees]), delimiter="\t")
    path = _scenario(tmp_path, {"reader": "servo_tsv", "files": "log.tsv"})
    scenario = api.validate(path)
    config = configurations(scenario)[0]
    backend = ReplayBackend.for_configuration(config)
    (trajectory,) = backend.run_trials(config, trial_specs(config))
    np.testing.assert_allclose(trajectory.joint_angles_rad[0], [np.pi / 2, -np.pi / 4])
    assert trajectory.attrs["reader"] == "servo_tsv"


def test_unknown_reader_lists_the_known_ones(tmp_path):
    path = _scenario(tmp_path, {"reader": "nope", "files": "x"})
    with pytest.raises(
        ScenarioError,
        match=r"backends.replay.reader: .*unknown log reader 'nope'; known: joint_csv",
    ):
        api.validate(path)


def test_reader_options_are_checked_by_the_reader(tmp_path):
    path = _scenario(
        tmp_path, {"reader": "joint_csv", "files": "x", "reader_options": {"time_unit": "h"}}
    )
    with pytest.raises(
        ScenarioError, match=r"backends.replay.reader_options: .*joint_csv: time_unit"
    ):
        api.validate(path)
