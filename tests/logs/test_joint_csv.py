"""The headerless joint CSV reader: layout, joint count from the data, and every bad-input path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undulate import registry
from undulate.logs import LogFormatError
from undulate.logs.export import write_joint_csv
from undulate.logs.joint_csv import JointCSVOptions, JointCSVReader


def _read(**files: Path):
    return JointCSVReader().read(files)[0]


def test_reads_joints_and_time_on_separate_clocks(tmp_path):
    t_states = 1.7e9 + np.arange(50) * 0.01
    t_commands = 1.7e9 + 0.003 + np.arange(40) * 0.0125
    states = np.sin(np.outer(t_states - 1.7e9, np.arange(1, 17)))
    commands = np.cos(np.outer(t_commands - 1.7e9, np.arange(1, 17)))
    recording = _read(
        states=write_joint_csv(tmp_path / "s.csv", t_states, states),
        commands=write_joint_csv(tmp_path / "c.csv", t_commands, commands),
    )
    (achieved,) = recording.channel("joint_angles_rad")
    (commanded,) = recording.channel("commanded_angles_rad")
    # 16 joints: the count comes from the 17 columns, not from any default.
    assert achieved.values.shape == (50, 16) and commanded.values.shape == (40, 16)
    assert achieved.labels == tuple(str(c) for c in range(16))
    np.testing.assert_array_equal(achieved.time_s, t_states)  # repr() round-trips exactly
    np.testing.assert_array_equal(commanded.values, commands)
    assert achieved.unit is None  # the file does not say: the replay section decides


def test_time_column_and_unit_options(tmp_path):
    path = tmp_path / "ms.csv"
    path.write_text("5,0.1,0.2\n15,0.3,0.4\n")
    reader = JointCSVReader(JointCSVOptions(time_column=0, time_unit="ms"))
    (stream,) = reader.read({"states": path})[0].streams
    np.testing.assert_allclose(stream.time_s, [0.005, 0.015])
    np.testing.assert_allclose(stream.values, [[0.1, 0.2], [0.3, 0.4]])
    assert stream.labels == ("1", "2")


def test_blank_cell_is_a_gap(tmp_path):
    path = tmp_path / "gap.csv"
    path.write_text("0.1,,0.0\n0.2,0.3,0.01\n")
    (stream,) = _read(states=path).streams
    assert np.isnan(stream.values[0, 1]) and stream.values[1, 1] == 0.3


def test_registered_by_name():
    assert registry.get("log_readers", "joint_csv") is JointCSVReader


@pytest.mark.parametrize(
    ("text", "where", "expected"),
    [
        ("0.1,0.2,0.0\n0.1,0.2,0.01\n0.1,0.2", "line 3", "expected 3 ',' values"),
        ("0.1,0.2,0.0\n0.1,0.2,0.3,0.01\n0.1,0.2,0.02\n", "line 2", "got 4"),
        ("0.1,0.2,0.0\n0.1,abc,0.01\n", "line 2, column 2", "expected a number, got 'abc'"),
        ("0.1,0.2,0.0\n0.1,0.2,0.02\n0.1,0.2,0.01\n", "line 3", "strictly increasing"),
        ("0.1,0.2,0.0\n0.1,0.2,0.0\n", "line 2", "strictly increasing"),
        ("0.1,0.2,\n", "line 1", "not a finite number"),
        ("\n\n", None, "no data rows"),
    ],
    ids=["truncated", "column-count", "non-numeric", "backwards", "repeated", "no-time", "empty"],
)
def test_bad_input_is_one_line_naming_file_and_line(tmp_path, text, where, expected):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(LogFormatError) as caught:
        _read(states=path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert (where or "") in message
    assert expected.replace("',' values", "','-separated values") in message
    assert isinstance(caught.value, ValueError)


def test_truncated_last_row_is_called_truncated(tmp_path):
    path = tmp_path / "cut.csv"
    path.write_text("0.1,0.2,0.0\n0.1,0.2,0.01\n0.1,0.")
    with pytest.raises(LogFormatError, match=r"line 3: .*got 2 \(the file looks truncated\)"):
        _read(states=path)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(LogFormatError, match="no such file"):
        _read(states=tmp_path / "absent.csv")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(LogFormatError, match="not a UTF-8 text file"):
        _read(states=binary)
