"""The OptiTrack Motive CSV reader: header parsing, units, occlusions, unsupported versions."""

from __future__ import annotations

import numpy as np
import pytest

from undulate.logs import LogFormatError
from undulate.logs.export import write_motive_csv
from undulate.logs.motive import MotiveCSVReader

# A hand-written export in the layout Motive 2.x writes (format 1.23, millimetres, y up): one
# rigid body with rotation, position and marker error, one loose marker, a TimeCode column.
HAND_WRITTEN = "\n".join(
    [
        "Format Version,1.23,Take Name,snake run 3,Take Notes,,Capture Frame Rate,120.000000,"
        "Export Frame Rate,120.000000,Capture Start Time,2024-05-01 10.00.00.000 AM,"
        "Total Frames in Take,3,Total Exported Frames,3,Rotation Type,Quaternion,"
        "Length Units,Millimeters,Coordinate Space,Global",
        "",
        ",Type,," + ",".join(["Rigid Body"] * 8 + ["Marker"] * 3),
        ",Name,," + ",".join(["head"] * 8 + ["tail:Marker1"] * 3),
        ",ID,," + ",".join(["1"] * 8 + ["9F:1"] * 3),
        ",,,"
        + ",".join(["Rotation"] * 4 + ["Position"] * 3 + ["Mean Marker Error"])
        + ","
        + ",".join(["Position"] * 3),
        "Frame,Time (Seconds),TimeCode,X,Y,Z,W,X,Y,Z,,X,Y,Z",
        "0,0.000000,10:00:00:00,0,0,0,1,100.0,20.0,-5.0,0.1,400.0,20.0,0.0",
        "1,0.008333,10:00:00:01,0,0,0,1,101.0,20.0,-5.0,0.1,,,",
        "2,0.016667,10:00:00:02,0,0,0,1,102.0,20.0,-5.0,0.1,402.0,20.0,1.0",
        "",
    ]
)


def _read(path):
    return MotiveCSVReader().read({"take": path})[0]


def test_reads_hand_written_export(tmp_path):
    path = tmp_path / "take.csv"
    path.write_text(HAND_WRITTEN)
    recording = _read(path)
    (stream,) = recording.streams
    assert stream.channel == "body_points_m"
    assert stream.labels == ("head", "tail:Marker1")
    assert stream.unit == "mm"  # declared by the header; the replay converts
    np.testing.assert_allclose(stream.time_s, [0.0, 0.008333, 0.016667])
    np.testing.assert_allclose(stream.values[0], [[100.0, 20.0, -5.0], [400.0, 20.0, 0.0]])
    assert np.all(np.isnan(stream.values[1, 1]))  # occluded marker: a gap, not a zero
    assert recording.attrs["motive_format_version"] == "1.23"
    assert recording.attrs["motive_rotation_type"] == "Quaternion"
    assert "Rigid Body Rotation" in recording.attrs["motive_left_out"]


def test_writer_and_reader_agree(tmp_path):
    rng = np.random.default_rng(3)
    time_s = np.arange(20) / 120.0
    positions = rng.normal(size=(20, 4, 3))
    positions[5, 2] = np.nan
    path = write_motive_csv(tmp_path / "w.csv", time_s, positions, ["a", "b", "c", "d"], unit="cm")
    (stream,) = _read(path).streams
    assert stream.unit == "cm"
    # The writer maps z up to Motive's y up: (x, y, z) -> (x, z, -y), in centimetres.
    expected = np.stack([positions[..., 0], positions[..., 2], -positions[..., 1]], -1) * 100
    np.testing.assert_allclose(stream.values, expected, rtol=1e-12)
    assert np.isnan(stream.values[5, 2]).all()


@pytest.mark.parametrize("version", ["1.1", "1.0", "2.0"])
def test_unsupported_version(tmp_path, version):
    path = tmp_path / "old.csv"
    path.write_text(HAND_WRITTEN.replace("Format Version,1.23", f"Format Version,{version}"))
    with pytest.raises(
        LogFormatError, match=rf"line 1: Motive CSV format version '{version}' is not"
    ):
        _read(path)


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            lambda t: t.rsplit("\n", 2)[0][:-20] + "\n",
            "line 9: expected 14 cells as in the header, got 8 (the file looks truncated)",
        ),
        (lambda t: t.replace("101.0,20.0", "101.0,twenty"), "line 9, column 9: expected a number"),
        (lambda t: t.replace("2,0.016667", "2,0.004"), "line 10: time 0.004 s is not after"),
        (lambda t: t.replace("Millimeters", "Inches"), "line 1: Length Units 'Inches'"),
        (lambda t: t.replace("Frame,Time", "Frm,Time"), "header: expected Type, Name"),
        (lambda t: "Take Name,x\n" + t, "line 1: expected a Motive CSV export"),
        (lambda t: t.split("0,0.000000")[0], "no frames after the header"),
    ],
    ids=[
        "truncated",
        "non-numeric",
        "backwards",
        "units",
        "no-axis-row",
        "not-motive",
        "no-frames",
    ],
)
def test_bad_input(tmp_path, edit, expected):
    path = tmp_path / "bad.csv"
    path.write_text(edit(HAND_WRITTEN))
    with pytest.raises(LogFormatError) as caught:
        _read(path)
    assert "\n" not in str(caught.value)
    assert str(caught.value).startswith(str(path))
    assert expected in str(caught.value)
