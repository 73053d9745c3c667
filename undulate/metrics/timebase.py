"""Time units: the gait period of a trial, from its record or estimated from its joint angles.

The paper reports time in gait periods. Simulators record the period they ran (`period_s`);
hardware logs do not, and a replayed trajectory may carry NaN: then the period is the inverse of
the frequency the joint angles show, and the tables say so (`period_source`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import fft

from undulate.metrics.base import (
    ANALYSIS_RATE_HZ,
    MetricUndefined,
    block_average,
    hann,
    longest_finite_run,
    uniform_samples,
)
from undulate.trajectory import FloatArray, Trajectory

#: Zero-padding factor of the gait-frequency periodogram (finer peak location).
FREQUENCY_ZERO_PADDING = 8


def gait_frequency_Hz(time_s: FloatArray, angles_rad: FloatArray) -> float:
    """The dominant frequency of joint angles (T, N) [rad] sampled at `time_s` (T,) [s].

    The peak of the joint-summed Hann periodogram of the longest gap-free stretch, mean removed,
    zero-padded 8x and refined by a parabola through the log power at the three top bins. The
    angles are first block-averaged to about 20 Hz (gaits are below a few Hz; the smaller
    transform keeps this cheap), so frequencies up to 10 Hz are found; frequencies with fewer
    than two cycles in the record are not searched. Hardware logs have no gait period: this is
    where it comes from.
    """
    angles = np.asarray(angles_rad, dtype=float).reshape(len(time_s), -1)
    run = longest_finite_run(angles)
    if run.stop - run.start < 8:
        raise MetricUndefined("fewer than 8 consecutive finite joint-angle samples")
    dt_s, x = block_average(*uniform_samples(time_s[run], angles[run]), ANALYSIS_RATE_HZ)
    x = x.T  # (N, n)
    n = x.shape[1]
    if n < 8:
        raise MetricUndefined(f"the joint angles span {n * dt_s:.3g} s: too short for a frequency")
    duration_s = n * dt_s
    x = x - x.mean(axis=1, keepdims=True)
    nfft = fft.next_fast_len(FREQUENCY_ZERO_PADDING * n, real=True)
    power = (np.abs(np.fft.rfft(x * hann(n), n=nfft, axis=1)) ** 2).sum(axis=0)
    freqs = np.fft.rfftfreq(nfft, dt_s)
    allowed = freqs >= 2.0 / duration_s
    if not np.any(power[allowed] > 0):
        raise MetricUndefined(
            "joint angles do not oscillate (no power above two cycles per record)"
        )
    first = int(np.flatnonzero(allowed)[0])
    k = first + int(np.argmax(power[first:]))
    if k == first and first > 0 and power[first - 1] > power[first]:
        raise MetricUndefined("the joint angles drift more than they oscillate: no spectral peak")
    offset = 0.0
    if 0 < k < power.size - 1 and np.all(power[k - 1 : k + 2] > 0):
        lo, mid, hi = np.log(power[k - 1 : k + 2])
        curvature = lo - 2.0 * mid + hi
        offset = 0.5 * (lo - hi) / curvature if curvature < 0 else 0.0
    return float((k + offset) * (freqs[1] - freqs[0]))


def gait_period(trajectory: Trajectory) -> tuple[float, str]:
    """The gait period [s] and its source: "record", "commanded_angles" or "joint_angles".

    The record's `period_s` when finite and positive; otherwise the inverse of the frequency
    the commanded joint angles show (the gait itself: achieved angles add tracking error and
    contact disturbances), or the achieved ones if the log has no command.
    """
    period = float(trajectory.period_s)
    if math.isfinite(period) and period > 0:
        return period, "record"
    for name in ("commanded_angles_rad", "joint_angles_rad"):
        angles = getattr(trajectory, name)
        if angles is not None:
            return 1.0 / gait_frequency_Hz(trajectory.time_s, angles), name.removesuffix("_rad")
    raise MetricUndefined("the record has no gait period and no joint angles to estimate it from")
