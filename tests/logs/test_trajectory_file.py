"""The project's own trajectory files as a log: every channel back, the outcome as recorded."""

from __future__ import annotations

import numpy as np
import pytest

store = pytest.importorskip("undulate.store")

from undulate.logs import LogFormatError  # noqa: E402
from undulate.logs.trajectory_file import TrajectoryFileReader  # noqa: E402
from undulate.trajectory import Outcome, Trajectory  # noqa: E402


def _trajectory(seed: int, n: int = 40, n_joints: int = 3) -> Trajectory:
    rng = np.random.default_rng(seed)
    return Trajectory(
        time_s=np.arange(n) * 0.002,
        outcome=Outcome.TERMINATED,
        reason="trapped",
        wavelength_m=0.41,
        period_s=2.0,
        com_m=rng.normal(size=(n, 3)),
        body_points_m=rng.normal(size=(n, n_joints + 1, 3)),
        joint_angles_rad=rng.normal(size=(n, n_joints)),
        commanded_angles_rad=rng.normal(size=(n, n_joints)),
        joint_torques_Nm=rng.normal(size=(n, n_joints)),
        attrs={"trial_index": seed, "backend": "drake"},
    )


def test_every_trajectory_of_a_file_is_one_recording(tmp_path):
    originals = [_trajectory(0), _trajectory(1)]
    path = store.write_trajectories(tmp_path / "run.h5", originals)
    recordings = TrajectoryFileReader().read({"file": path})
    assert len(recordings) == 2
    for original, recording in zip(originals, recordings, strict=True):
        assert recording.outcome is Outcome.TERMINATED and recording.reason == "trapped"
        assert (recording.period_s, recording.wavelength_m) == (2.0, 0.41)
        assert recording.attrs["recorded_backend"] == "drake"
        streams = {s.channel: s for s in recording.streams}
        assert streams["joint_angles_rad"].labels == ("1", "2", "3")
        # The store keeps channels as float32 (relative resolution 6e-8): that is the tolerance.
        np.testing.assert_allclose(
            streams["joint_torques_Nm"].values, original.joint_torques_Nm, rtol=1e-6
        )
        np.testing.assert_allclose(streams["com_m"].values[:, 0], original.com_m, rtol=1e-6)
        np.testing.assert_array_equal(streams["com_m"].time_s, original.time_s)


def test_not_a_trajectory_file(tmp_path):
    bogus = tmp_path / "bogus.h5"
    bogus.write_bytes(b"plain text, not HDF5")
    with pytest.raises(LogFormatError, match="bogus.h5: not an undulate trajectory file"):
        TrajectoryFileReader().read({"file": bogus})
    path = store.write_trajectories(tmp_path / "ok.h5", [_trajectory(0, n=4000)])
    data = path.read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: len(data) // 3])
    with pytest.raises(LogFormatError, match="cut.h5: not an undulate trajectory file"):
        TrajectoryFileReader().read({"file": cut})
    with pytest.raises(LogFormatError, match="no such file"):
        TrajectoryFileReader().read({"file": tmp_path / "absent.h5"})
