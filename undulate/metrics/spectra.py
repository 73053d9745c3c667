"""The head-torque power spectrum and the paper's ratio P_broad/P_0.

The torque estimator (paper Fig. 6B-D and its footnote on P_broad/P_0) is Welch's method with a
periodic Hann window on segments of a whole number of gait periods, 10 by default (the paper's
trial length), with 50 % overlap, the mean removed per segment, one-sided density scaling.
A segment of m whole periods puts the gait frequency f0 exactly on bin m, so a periodic torque's
lines land on bins and the Hann main lobe of each is exactly three bins wide (f0 ± f0/m). With
m = 10 the bins are f0/10 apart and the paper's narrow band 0.9-1.1 f0 is exactly that lobe.
docs/metrics.md gives the reasons and the closed forms the tests check.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from undulate.metrics.base import MetricUndefined, hann, longest_finite_run, uniform_samples
from undulate.metrics.timebase import gait_period
from undulate.trajectory import FloatArray, Trajectory

#: Broad band of the paper's footnote: 0 to 5 times the undulation frequency.
BROAD_BAND_F0 = 5.0
#: Half-width of the narrow band around the undulation frequency (0.9 to 1.1 f0).
NARROW_HALF_WIDTH_F0 = 0.1
#: Segment length of the torque spectrum [gait periods]: the paper's 10-cycle trials.
SEGMENT_PERIODS = 10
#: Shortest record (whole periods) for which a torque spectrum is computed.
MIN_SPECTRUM_PERIODS = 2


@dataclasses.dataclass(frozen=True)
class TorqueSpectrum:
    """A torque power spectrum and the paper's band powers (Fig. 6B; footnote: P_broad, P_0).

    Attributes:
        frequency_Hz: (K,) bin frequencies [Hz].
        psd_Nm2_per_Hz: (K,) one-sided power spectral density [N²·m²/Hz].
        undulation_frequency_Hz: f0 = 1/period [Hz].
        segment_periods: whole gait periods per Welch segment (10 unless the record is shorter).
        n_segments: Welch segments averaged.
        P_broad_Nm2: power in 0 to 5 f0 [N²·m²].
        P0_Nm2: power in f0 ± max(0.1, 1/segment_periods) f0 [N²·m²].
    """

    frequency_Hz: FloatArray
    psd_Nm2_per_Hz: FloatArray
    undulation_frequency_Hz: float
    segment_periods: int
    n_segments: int
    P_broad_Nm2: float
    P0_Nm2: float

    @property
    def ratio(self) -> float:
        """P_broad/P_0 (paper Fig. 6C, 6D): 1 for a sinusoid at f0, more with broadband power."""
        return self.P_broad_Nm2 / self.P0_Nm2

    @property
    def frequency_f0(self) -> FloatArray:
        """(K,) bin frequencies in units of the undulation frequency."""
        return self.frequency_Hz / self.undulation_frequency_Hz


def power_spectrum(
    time_s: FloatArray,
    torque_Nm: FloatArray,
    undulation_frequency_Hz: float,
    *,
    segment_periods: int = SEGMENT_PERIODS,
) -> TorqueSpectrum:
    """Welch spectrum of a torque series (T,) [N·m] and its band powers (see the module docstring).

    Uses the longest gap-free stretch; segments are placed to end at its last sample, so a
    terminated trial's final moments are in the estimate. A stretch of m < `segment_periods`
    whole periods (m >= 2) gives one segment of m periods, and the narrow band widens to the
    main lobe f0 ± f0/m so that a periodic torque still gives the same ratio.
    """
    f0 = float(undulation_frequency_Hz)
    if not (math.isfinite(f0) and f0 > 0):
        raise MetricUndefined("the undulation frequency is unknown")
    torque = np.asarray(torque_Nm, dtype=float)
    run = longest_finite_run(torque)
    if run.stop - run.start < 2:
        raise MetricUndefined("fewer than two consecutive finite torque samples")
    dt_s, x = uniform_samples(time_s[run], torque[run])
    if BROAD_BAND_F0 * f0 > 0.5 / dt_s:
        raise MetricUndefined(f"sampling at {1 / dt_s:.3g} Hz does not reach {BROAD_BAND_F0:g} f0")
    whole_periods = int(math.floor(x.size * dt_s * f0 + 1e-9))
    if whole_periods < MIN_SPECTRUM_PERIODS:
        raise MetricUndefined(
            f"the torque record holds {whole_periods} whole gait period(s); a spectrum needs "
            f"{MIN_SPECTRUM_PERIODS}"
        )
    m = min(segment_periods, whole_periods)
    nperseg = min(int(round(m / (f0 * dt_s))), x.size)
    step = nperseg - nperseg // 2
    n_segments = 1 + (x.size - nperseg) // step
    used = nperseg + (n_segments - 1) * step
    freqs, psd = welch_density(x[x.size - used :], dt_s, nperseg, step)
    df = float(freqs[1] - freqs[0])
    tolerance = 1e-6 * df
    half_width = max(NARROW_HALF_WIDTH_F0, 1.0 / m) * f0
    broad = float(psd[freqs <= BROAD_BAND_F0 * f0 + tolerance].sum() * df)
    narrow = float(psd[np.abs(freqs - f0) <= half_width + tolerance].sum() * df)
    if not narrow > 0:
        raise MetricUndefined("no torque power at the undulation frequency")
    return TorqueSpectrum(freqs, psd, f0, m, n_segments, broad, narrow)


def welch_density(
    x: FloatArray, dt_s: float, nperseg: int, step: int
) -> tuple[FloatArray, FloatArray]:
    """Welch's one-sided PSD of x (T,) with a periodic Hann window, each segment's mean removed.

    The same numbers as `scipy.signal.welch(..., window="hann", detrend="constant",
    scaling="density")` (a test checks it), written out because scipy's normalisation sums the
    window in Python, which dominated the per-trial cost.
    Returns (frequencies [Hz], PSD [x²/Hz]).
    """
    window = hann(nperseg)
    frames = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::step]
    frames = (frames - frames.mean(axis=1, keepdims=True)) * window
    power = (np.abs(np.fft.rfft(frames, axis=1)) ** 2).mean(axis=0)
    psd = power * (2.0 * dt_s / float(np.dot(window, window)))
    psd[0] /= 2.0
    if nperseg % 2 == 0:
        psd[-1] /= 2.0
    return np.fft.rfftfreq(nperseg, dt_s), psd


def torque_spectrum(
    trajectory: Trajectory, *, joint: int = 0, period_s: float | None = None
) -> TorqueSpectrum:
    """The spectrum of joint `joint`'s applied torque (0 = joint 1, at the head; paper Fig. 6B).

    `period_s` defaults to the trajectory's gait period, estimated from its joint angles when
    the record has none (`undulate.metrics.timebase.gait_period`).
    """
    trajectory.require("joint_torques_Nm")
    assert trajectory.joint_torques_Nm is not None
    period = gait_period(trajectory)[0] if period_s is None else period_s
    return power_spectrum(trajectory.time_s, trajectory.joint_torques_Nm[:, joint], 1.0 / period)
