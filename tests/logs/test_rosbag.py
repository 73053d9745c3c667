"""The ROS 2 bag reader, on small MCAP and SQLite3 bags written with the same library (rosbags)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rosbags")

from undulate.logs import LogFormatError  # noqa: E402
from undulate.logs.export import write_rosbag  # noqa: E402
from undulate.logs.rosbag import RosbagOptions, RosbagReader  # noqa: E402


def _signals(n=30, n_joints=5):
    time_s = np.arange(n) * 0.02
    angles = np.sin(np.outer(time_s, np.arange(1, n_joints + 1)))
    torques = 0.1 * np.cos(np.outer(time_s, np.arange(1, n_joints + 1)))
    points = np.stack(
        [np.outer(time_s, [1.0, 0.0, 0.0]) + [k * 0.05, 0.0, 0.02] for k in range(3)], 1
    )
    return time_s, angles, torques, points


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_joint_states_efforts_commands_and_poses(tmp_path, storage):
    time_s, angles, torques, points = _signals()
    bag = write_rosbag(
        tmp_path / "bag",
        time_s,
        joint_angles_rad=angles,
        commanded_angles_rad=angles * 1.1,
        joint_torques_Nm=torques,
        body_points_m=points,
        storage=storage,
    )
    options = RosbagOptions(joint_commands_topic="/joint_commands", pose_topics=["/body_points"])
    (recording,) = RosbagReader(options).read({"bag": bag})
    streams = {s.channel: s for s in recording.streams}
    assert set(streams) == {
        "joint_angles_rad",
        "joint_torques_Nm",
        "commanded_angles_rad",
        "body_points_m",
    }
    achieved = streams["joint_angles_rad"]
    assert achieved.labels == tuple(f"joint{m}" for m in range(1, 6))
    # Header stamps are integer nanoseconds from 1e9 s: within 1 ns of the written times.
    np.testing.assert_allclose(achieved.time_s - 1e9, time_s, atol=1e-6)
    np.testing.assert_array_equal(achieved.values, angles)
    np.testing.assert_array_equal(streams["joint_torques_Nm"].values, torques)
    np.testing.assert_array_equal(streams["commanded_angles_rad"].values, angles * 1.1)
    np.testing.assert_array_equal(streams["body_points_m"].values, points)
    assert streams["body_points_m"].labels == (
        "/body_points[0]",
        "/body_points[1]",
        "/body_points[2]",
    )


def test_bare_storage_file_is_read_too(tmp_path):
    time_s, angles, _, _ = _signals()
    bag = write_rosbag(tmp_path / "bag", time_s, joint_angles_rad=angles)
    (mcap,) = bag.glob("*.mcap")
    (recording,) = RosbagReader().read({"bag": mcap})
    assert recording.streams[0].values.shape == angles.shape
    assert not recording.channel("joint_torques_Nm")  # no efforts written: no torque stream


def test_missing_topic_names_the_bag_and_topic(tmp_path):
    time_s, angles, _, _ = _signals()
    bag = write_rosbag(tmp_path / "bag", time_s, joint_angles_rad=angles)
    reader = RosbagReader(RosbagOptions(pose_topics=["/mocap/robot"]))
    with pytest.raises(LogFormatError) as caught:
        reader.read({"bag": bag})
    message = str(caught.value)
    assert message.startswith(str(bag)) and "\n" not in message
    assert "topic /mocap/robot: no such topic (the bag has: /joint_states)" in message


def test_wrong_message_type(tmp_path):
    time_s, angles, _, _ = _signals()
    bag = write_rosbag(tmp_path / "bag", time_s, joint_angles_rad=angles)
    reader = RosbagReader(RosbagOptions(joint_states_topic=None, pose_topics=["/joint_states"]))
    with pytest.raises(LogFormatError, match="message type sensor_msgs/msg/JointState; expected"):
        reader.read({"bag": bag})


def test_header_stamps_going_backwards(tmp_path):
    time_s, angles, _, _ = _signals()
    stamps = time_s.copy()
    stamps[7] = stamps[5]  # a stamp that repeats an earlier one
    bag = write_rosbag(tmp_path / "bag", stamps, joint_angles_rad=angles)
    # The bag orders messages by receive time (here = the stamp), so the repeat is read 7th.
    with pytest.raises(LogFormatError, match=r"record 6 on /joint_states: time .* is not after"):
        RosbagReader().read({"bag": bag})


def test_not_a_bag_and_truncated_bag(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(LogFormatError, match="junk.mcap"):
        RosbagReader().read({"bag": junk})
    time_s, angles, _, _ = _signals(n=200)
    bag = write_rosbag(tmp_path / "bag", time_s, joint_angles_rad=angles)
    (mcap,) = bag.glob("*.mcap")
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogFormatError) as caught:
        RosbagReader().read({"bag": cut})
    assert str(caught.value).startswith(str(cut)) and "\n" not in str(caught.value)
    with pytest.raises(LogFormatError, match="no such file or directory"):
        RosbagReader().read({"bag": tmp_path / "absent"})
