"""Writing a trajectory in the hardware-log formats, so a simulated run can be replayed like one.

The round trip (simulate, export, replay, measure) checks that the readers and the replay
backend give back what went in; it also lets a simulated run be opened by the tools a lab
already uses for its logs. Each writer writes what its format can hold, nothing else.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np

from undulate.trajectory import FloatArray


def write_joint_csv(path: str | Path, time_s: FloatArray, values: FloatArray) -> Path:
    """A headerless CSV: per row the N values of (T, N) `values`, then the time [s].

    NaN values become blank cells. Numbers are written with 17 significant digits, so they
    read back exactly.
    """
    path = Path(path)
    rows = np.column_stack([np.asarray(values, dtype=float), np.asarray(time_s, dtype=float)])
    lines = [",".join("" if np.isnan(v) else repr(float(v)) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


_MOTIVE_UNITS = {"m": ("Meters", 1.0), "cm": ("Centimeters", 100.0), "mm": ("Millimeters", 1000.0)}


def write_motive_csv(
    path: str | Path,
    time_s: FloatArray,
    positions_m: FloatArray,
    names: list[str],
    *,
    unit: Literal["m", "cm", "mm"] = "mm",
    y_up: bool = True,
    kind: str = "Rigid Body",
    version: str = "1.23",
) -> Path:
    """An OptiTrack Motive CSV export (format 1.2x) of (T, K, 3) positions [m] named `names`.

    With `y_up` (Motive's default frame) the channel's z is written as Motive's Y and the
    channel's y as Motive's -Z; read it back with ``axes: [x, -z, y]``. NaN positions become
    blank cells, as occluded samples do. Rigid bodies get an identity rotation.
    """
    path = Path(path)
    positions = np.asarray(positions_m, dtype=float)
    if y_up:
        positions = np.stack([positions[..., 0], positions[..., 2], -positions[..., 1]], axis=-1)
    label, scale = _MOTIVE_UNITS[unit]
    positions = positions * scale
    rigid = kind == "Rigid Body"
    frame_rate = 1.0 / float(np.median(np.diff(time_s))) if len(time_s) > 1 else 0.0
    meta = [
        ("Format Version", version),
        ("Take Name", path.stem),
        ("Capture Frame Rate", f"{frame_rate:.6f}"),
        ("Export Frame Rate", f"{frame_rate:.6f}"),
        ("Total Exported Frames", str(len(time_s))),
        ("Rotation Type", "Quaternion"),
        ("Length Units", label),
        ("Coordinate Space", "Global"),
    ]
    types, row_names, ids, props = ["", "Type"], ["", "Name"], ["", "ID"], ["", ""]
    axes = ["Frame", "Time (Seconds)"]
    for k, name in enumerate(names):
        groups = ([("Rotation", "XYZW")] if rigid else []) + [("Position", "XYZ")]
        for prop, letters in groups:
            for letter in letters:
                types.append(kind)
                row_names.append(name)
                ids.append(str(k + 1))
                props.append(prop)
                axes.append(letter)
    lines = [",".join(f"{key},{value}" for key, value in meta), ""]
    lines += [",".join(row) for row in (types, row_names, ids, props, axes)]
    for frame, t in enumerate(time_s):
        cells = [str(frame), f"{t:.9f}"]
        for k in range(len(names)):
            point = positions[frame, k]
            blank = not np.all(np.isfinite(point))
            if rigid:
                cells += ["", "", "", ""] if blank else ["0", "0", "0", "1"]
            cells += ["", "", ""] if blank else [repr(float(v)) for v in point]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_rosbag(
    path: str | Path,
    time_s: FloatArray,
    *,
    joint_angles_rad: FloatArray | None = None,
    commanded_angles_rad: FloatArray | None = None,
    joint_torques_Nm: FloatArray | None = None,
    body_points_m: FloatArray | None = None,
    storage: Literal["mcap", "sqlite3"] = "mcap",
    start_time_s: float = 1.0e9,
) -> Path:
    """A ROS 2 bag of joint states, joint commands and body points, stamped at start + `time_s`.

    JointState on /joint_states (efforts = torques) and /joint_commands, a PoseArray of the
    body points on /body_points; joints are named joint1..jointN. Returns the bag directory.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    joint_state = types["sensor_msgs/msg/JointState"]
    header_type = types["std_msgs/msg/Header"]
    stamp_type = types["builtin_interfaces/msg/Time"]
    pose_array = types["geometry_msgs/msg/PoseArray"]
    pose, point, quaternion = (
        types["geometry_msgs/msg/Pose"],
        types["geometry_msgs/msg/Point"],
        types["geometry_msgs/msg/Quaternion"],
    )
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    path = Path(path)
    empty = np.zeros(0)

    def header(t_s: float) -> Any:
        ns = int(round((start_time_s + t_s) * 1e9))
        return header_type(stamp=stamp_type(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="world")

    with Writer(path, version=9, storage_plugin=plugin) as writer:
        topics = []
        if joint_angles_rad is not None:
            topics.append(("/joint_states", joint_angles_rad, joint_torques_Nm))
        if commanded_angles_rad is not None:
            topics.append(("/joint_commands", commanded_angles_rad, None))
        for topic, angles, efforts in topics:
            connection = writer.add_connection(topic, joint_state.__msgtype__, typestore=store)
            names = [f"joint{m}" for m in range(1, angles.shape[1] + 1)]
            for i, t_s in enumerate(time_s):
                message = joint_state(
                    header=header(float(t_s)),
                    name=names,
                    position=np.asarray(angles[i], dtype=float),
                    velocity=empty,
                    effort=empty if efforts is None else np.asarray(efforts[i], dtype=float),
                )
                stamp = int(round((start_time_s + float(t_s)) * 1e9))
                writer.write(
                    connection, stamp, store.serialize_cdr(message, joint_state.__msgtype__)
                )
        if body_points_m is not None:
            connection = writer.add_connection(
                "/body_points", pose_array.__msgtype__, typestore=store
            )
            identity = quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
            for i, t_s in enumerate(time_s):
                poses = [
                    pose(
                        position=point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                        orientation=identity,
                    )
                    for p in body_points_m[i]
                ]
                message = pose_array(header=header(float(t_s)), poses=poses)
                stamp = int(round((start_time_s + float(t_s)) * 1e9))
                writer.write(
                    connection, stamp, store.serialize_cdr(message, pose_array.__msgtype__)
                )
    return path
