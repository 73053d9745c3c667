"""Joint tracking: how closely the achieved joint angles follow the commanded ones.

Both simulators and hardware logs (servo state against command) have the two channels, so this
is the metric that compares a robot with its simulation most directly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from undulate.metrics.base import MetricUndefined, longest_finite_run, uniform_samples
from undulate.trajectory import FloatArray, Trajectory


@dataclasses.dataclass(frozen=True)
class JointTracking:
    """Commanded against achieved joint angles.

    Attributes:
        rms_error_rad: RMS of commanded minus achieved angle, every joint and finite sample [rad].
        lag_s: delay of the achieved angle behind the command at the gait frequency [s], in
            (-T/2, T/2]; positive when the joints lag.
    """

    rms_error_rad: float
    lag_s: float


def joint_tracking(
    time_s: FloatArray, commanded_rad: FloatArray, achieved_rad: FloatArray, frequency_Hz: float
) -> JointTracking:
    """RMS error and lag of achieved (T, N) against commanded (T, N) joint angles [rad].

    The lag is the phase of the joint-summed cross spectrum at the gait frequency f,
    arg(sum_j C_j conj(A_j)) / (2 pi f), with C_j, A_j the Hann-windowed Fourier coefficients
    at f of joint j's command and achieved angle over the longest gap-free stretch. For a
    periodic gait it is the time shift of the fundamental, exact to round-off and cheaper than a
    cross-correlation; joints weigh by their power, so near-still joints do not add noise.
    """
    commanded = np.asarray(commanded_rad, dtype=float)
    achieved = np.asarray(achieved_rad, dtype=float)
    if commanded.shape != achieved.shape:
        raise ValueError(
            f"commanded {commanded.shape} and achieved {achieved.shape} angles differ in shape"
        )
    squared = (commanded - achieved) ** 2
    finite = np.isfinite(squared)
    count = int(np.count_nonzero(finite))
    if count == 0:
        raise MetricUndefined("no sample has both a commanded and an achieved angle")
    rms = math.sqrt(float(np.sum(squared, where=finite)) / count)
    lag = math.nan
    if count == squared.size:
        run = slice(0, commanded.shape[0])
    else:
        run = longest_finite_run(np.concatenate([commanded, achieved], axis=1))
    if math.isfinite(frequency_Hz) and frequency_Hz > 0 and run.stop - run.start >= 2:
        dt_s, c = uniform_samples(time_s[run], commanded[run])
        _, a = uniform_samples(time_s[run], achieved[run])
        n = c.shape[0]
        phase = 2.0 * np.pi * frequency_Hz * dt_s * np.arange(n)
        window = np.hanning(n)
        basis = np.stack([window * np.cos(phase), -window * np.sin(phase)])  # (2, n)
        total = basis.sum(axis=1)

        def coefficients(angles: FloatArray) -> FloatArray:
            """(N,) Fourier coefficients at f of the mean-removed angles, without copying them."""
            projected = basis @ angles - np.outer(total, angles.mean(axis=0))
            return projected[0] + 1j * projected[1]

        cross = np.sum(coefficients(c) * np.conj(coefficients(a)))
        if abs(cross) > 0:
            lag = float(np.angle(cross)) / (2.0 * np.pi * frequency_Hz)
    return JointTracking(rms, lag)


def trajectory_tracking(trajectory: Trajectory, frequency_Hz: float) -> JointTracking:
    """`joint_tracking` of a trajectory's commanded and achieved channels."""
    trajectory.require("commanded_angles_rad", "joint_angles_rad")
    assert trajectory.commanded_angles_rad is not None and trajectory.joint_angles_rad is not None
    return joint_tracking(
        trajectory.time_s,
        trajectory.commanded_angles_rad,
        trajectory.joint_angles_rad,
        frequency_Hz,
    )
