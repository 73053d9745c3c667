"""OptiTrack Motive CSV export (format versions 1.2x): positions of rigid bodies and markers.

The layout, as Motive writes it:

    Format Version,1.23,Take Name,run1,Capture Frame Rate,120.000000,Export Frame Rate,120.000000,
        ...,Rotation Type,Quaternion,Length Units,Millimeters,Coordinate Space,Global
    (blank line)
    ,Type,Rigid Body,Rigid Body,...,Marker,Marker,Marker
    ,Name,module01,module01,...,module01:Marker1,...
    ,ID,1,1,...
    (,Parent,... in some versions)
    ,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,...
    Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,...
    0,0.000000,...

A blank cell is an occluded sample and becomes NaN. Only positions are read (rotations, marker
errors and qualities are listed in the recording's attrs as left out). Positions stay in the
export's frame and units; the replay section maps axes (Motive's default is y up) and units.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import ClassVar

import numpy as np

from undulate.logs.base import LogFormatError, LogReader, Recording, Stream, check_increasing
from undulate.logs.joint_csv import read_text

#: Format versions whose layout this reader knows (Motive 2.x and 3.x write 1.2x).
SUPPORTED_VERSIONS = ("1.2", "1.21", "1.22", "1.23", "1.24", "1.25")
#: The export's "Length Units" values and the unit names of `undulate.logs.base.LENGTH_UNITS`.
_LENGTH_UNITS = {"meters": "m", "centimeters": "cm", "millimeters": "mm"}
#: Header rows between the metadata line and the axis row, by their label in column 2.
_HEADER_LABELS = ("Type", "Name", "ID", "Parent")


def _metadata(first: list[str], path: Path) -> dict[str, str]:
    """The key,value pairs of the first line."""
    pairs = {}
    for i in range(0, len(first) - 1, 2):
        key = first[i].strip()
        if key:
            pairs[key] = first[i + 1].strip()
    if first[:1] != ["Format Version"] or "Format Version" not in pairs:
        raise LogFormatError(
            path, "line 1", "expected a Motive CSV export starting with 'Format Version,1.2x'"
        )
    return pairs


class MotiveCSVReader(LogReader):
    """OptiTrack Motive CSV export: rigid-body and marker positions, blank cells as gaps."""

    name: ClassVar[str] = "motive_csv"
    description: ClassVar[str] = (
        "OptiTrack Motive CSV export (format 1.2x): rigid-body and marker positions"
    )
    roles: ClassVar[tuple[str, ...]] = ("take",)

    def read(self, files: Mapping[str, Path]) -> list[Recording]:
        """One recording with a body_points_m stream labelled by rigid-body and marker names."""
        path = files["take"]
        rows = list(csv.reader(read_text(path).splitlines()))
        if not rows:
            raise LogFormatError(path, None, "empty file; expected a Motive CSV export")
        meta = _metadata(rows[0], path)
        version = meta["Format Version"]
        if version not in SUPPORTED_VERSIONS:
            raise LogFormatError(
                path,
                "line 1",
                f"Motive CSV format version {version!r} is not supported; expected one of "
                f"{', '.join(SUPPORTED_VERSIONS)}",
            )
        unit_name = meta.get("Length Units", "Meters")
        unit = _LENGTH_UNITS.get(unit_name.lower())
        if unit is None:
            raise LogFormatError(
                path,
                "line 1",
                f"Length Units {unit_name!r}; expected Meters, Centimeters or Millimeters",
            )
        header: dict[str, list[str]] = {}
        axis_line = None
        for index, row in enumerate(rows[1:40], start=1):
            label = row[1].strip() if len(row) > 1 else ""
            if row and row[0].strip() == "Frame":
                axis_line = index
                break
            if label in _HEADER_LABELS:
                header[label] = row
            elif len(row) > 2 and not row[0].strip() and not label:
                header["Property"] = row
        if (
            axis_line is None
            or "Type" not in header
            or "Name" not in header
            or "Property" not in header
        ):
            raise LogFormatError(
                path,
                "header",
                "expected Type, Name and property rows, then a 'Frame,Time (Seconds),X,Y,...' row",
            )
        axes = rows[axis_line]
        if len(axes) < 2 or not axes[1].strip().startswith("Time"):
            raise LogFormatError(
                path, f"line {axis_line + 1}", "expected 'Frame,Time (Seconds),...' as the axis row"
            )
        width = len(axes)
        types, names, props = (
            (header[key] + [""] * width)[:width] for key in ("Type", "Name", "Property")
        )
        points: dict[str, dict[str, int]] = {}
        kinds: dict[str, str] = {}
        left_out: set[str] = set()
        for column in range(2, width):
            kind, name = types[column].strip(), names[column].strip()
            prop, axis = props[column].strip(), axes[column].strip().upper()
            if not kind:
                continue  # TimeCode or an unlabelled column
            if prop != "Position" or axis not in ("X", "Y", "Z"):
                left_out.add(f"{kind} {prop or 'column'}")
                continue
            label = name
            if label in kinds and kinds[label] != kind:
                label = f"{name} ({kind})"
            kinds[label] = kind
            points.setdefault(label, {})[axis] = column
        incomplete = [label for label, cols in points.items() if len(cols) != 3]
        if incomplete:
            raise LogFormatError(
                path,
                f"line {axis_line + 1}",
                f"position of {incomplete[0]!r} lacks an X, Y or Z column; expected three",
            )
        if not points:
            raise LogFormatError(
                path, "header", "no Position columns; expected rigid-body or marker positions"
            )
        data_rows = [(i, row) for i, row in enumerate(rows[axis_line + 1 :], start=axis_line + 2)]
        data_rows = [(i, row) for i, row in data_rows if any(cell.strip() for cell in row)]
        if not data_rows:
            raise LogFormatError(
                path, None, "no frames after the header; expected one row per frame"
            )
        labels = tuple(points)
        wanted = [points[label][axis] for label in labels for axis in ("X", "Y", "Z")]
        time_s = np.empty(len(data_rows))
        values = np.empty((len(data_rows), len(wanted)))
        for k, (line, row) in enumerate(data_rows):
            if len(row) != width:
                hint = " (the file looks truncated)" if k == len(data_rows) - 1 else ""
                raise LogFormatError(
                    path,
                    f"line {line}",
                    f"expected {width} cells as in the header, got {len(row)}{hint}",
                )
            time_s[k] = _number(row[1], path, line, 2, blank_ok=False)
            values[k] = [_number(row[c], path, line, c + 1, blank_ok=True) for c in wanted]
        check_increasing(time_s, path, [f"line {line}" for line, _ in data_rows])
        positions = values.reshape(len(data_rows), len(labels), 3)
        stream = Stream("body_points_m", time_s, positions, labels, unit, str(path))
        attrs = {
            "motive_format_version": version,
            "motive_rotation_type": meta.get("Rotation Type", "unknown"),
            "motive_export_frame_rate_Hz": float(meta.get("Export Frame Rate", "nan") or "nan"),
            "motive_left_out": ", ".join(sorted(left_out)) or "nothing",
        }
        return [Recording(source=str(path), streams=[stream], attrs=attrs)]


def _number(cell: str, path: Path, line: int, column: int, *, blank_ok: bool) -> float:
    """A cell as a float; blank is NaN where allowed."""
    text = cell.strip()
    if not text:
        if blank_ok:
            return float("nan")
        raise LogFormatError(path, f"line {line}, column {column}", "expected a time, got a blank")
    try:
        return float(text)
    except ValueError:
        raise LogFormatError(
            path, f"line {line}, column {column}", f"expected a number, got {text[:40]!r}"
        ) from None
