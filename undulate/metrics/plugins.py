"""Built-in metric plugins: small per-trial measurements beside the paper's, and the contract.

A metric plugin is a callable `(Trajectory) -> Mapping[str, float | int | str]`; each key `k` of
plugin `name` becomes the per-trial column `name__k` (double underscore: no clash with the
dotted sweep columns, and a valid MATLAB name). A plugin that cannot measure a trajectory raises
`MissingChannelError` (via `Trajectory.require`) or `MetricUndefined`; the row then records why
in its `undefined` column. Per configuration, each numeric column gets `name__k_mean` and
`name__k_std`, unless the plugin has a `per_configuration(trial_rows) -> Mapping` attribute,
whose keys become `name__key`. A plugin may also have `batch(trajectories) -> list`, the
same columns of many records at once (the records of a shard on one time base): per record its
columns, the exception its call would raise, or None to leave that record to the call. It is an
optimization only: the conformance check `metrics.batch` holds it to the call's values. Register
one with the entry-point group `undulate.metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol

import numpy as np

from undulate.metrics.base import MetricUndefined
from undulate.trajectory import Trajectory

Scalar = float | int | str


class TrialMetric(Protocol):
    """The metric plugin contract (see the module docstring)."""

    def __call__(self, trajectory: Trajectory) -> Mapping[str, Scalar]:
        """Columns for one trial."""
        ...


def body_excursion(trajectory: Trajectory) -> dict[str, Scalar]:
    """Highest body point and widest lateral excursion: the flip rule's 15 cm and the walls.

    max_height_m: the largest z of any body point [m] (paper Methods: flip above 15 cm);
    max_lateral_m: the largest |y| of any body point from the centerline [m] (wedging, Fig. 1E).
    """
    trajectory.require("body_points_m")
    assert trajectory.body_points_m is not None
    points = np.asarray(trajectory.body_points_m, dtype=float)
    height, lateral = float(points[:, :, 2].max()), float(np.abs(points[:, :, 1]).max())
    if not np.isfinite(height + lateral):  # some sample is NaN: skip the missing ones
        height = float(np.fmax.reduce(points[:, :, 2], axis=None))
        lateral = float(np.fmax.reduce(np.abs(points[:, :, 1]), axis=None))
    if not np.isfinite(height + lateral):
        raise MetricUndefined("no finite body point")
    return {"max_height_m": height, "max_lateral_m": lateral}


def torque_load(trajectory: Trajectory) -> dict[str, Scalar]:
    """How hard the servos work: RMS and peak applied torque over every joint [N·m].

    peak_joint is the 1-based joint (1 = head) where the peak occurred: the overload rule's view.
    """
    trajectory.require("joint_torques_Nm")
    assert trajectory.joint_torques_Nm is not None
    torque = np.asarray(trajectory.joint_torques_Nm, dtype=float)
    flat = torque.ravel()
    total = float(np.dot(flat, flat))
    if np.isfinite(total):
        rms, peak = math.sqrt(total / flat.size), np.abs(torque).max(axis=0)
        joint = int(np.argmax(peak))
    else:  # skip the NaN samples
        finite = np.isfinite(torque)
        if not finite.any():
            raise MetricUndefined("no finite torque sample")
        rms = math.sqrt(float(np.mean(torque[finite] ** 2)))
        peak = np.fmax.reduce(np.abs(torque), axis=0)
        joint = int(np.nanargmax(peak))
    return {"rms_Nm": rms, "peak_Nm": float(peak[joint]), "peak_joint": joint + 1}
