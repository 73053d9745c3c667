"""The head-torque power spectrum and the paper's ratio P_broad/P_0: the project's one estimator.

The estimator (paper Fig. 6B-D and its footnote on P_broad/P_0): Welch's method on segments of
exactly 5 gait periods with a rectangular window, 50 % overlap, each segment's mean removed,
one-sided density scaling, segments placed to end at the record's last sample. With 5 whole
periods per segment the bins are f0/5 apart and f0 is bin 5, whose cell (0.9 to 1.1 f0) is
the footnote's narrow band exactly; every harmonic of a periodic torque falls on a bin and,
under the rectangular window, stays in it. So a pure tone gives P_broad/P_0 = 1 at any record
length, and because every record is cut into the same segments, the expected band powers of a
stationary torque do not depend on the record's length: a longer record only averages more
segments. A band's power is the density integrated over the band, each bin counting with the
fraction of its cell inside the band. Records shorter than one segment after the start transient
have no spectrum. docs/metrics.md gives the reasons and the closed forms the tests check.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from undulate.metrics.base import MetricUndefined, longest_finite_run, uniform_samples
from undulate.metrics.timebase import gait_period
from undulate.trajectory import FloatArray, Trajectory

#: Broad band of the paper's footnote: 0 to 5 times the undulation frequency.
BROAD_BAND_F0 = (0.0, 5.0)
#: Narrow band of the footnote around the undulation frequency: 0.9 to 1.1 f0.
NARROW_BAND_F0 = (0.9, 1.1)
#: Welch segment [gait periods]: bins f0/5 apart, so the bin at f0 spans exactly 0.9 to 1.1 f0.
SEGMENT_PERIODS = 5


@dataclasses.dataclass(frozen=True)
class TorqueSpectrum:
    """A torque power spectrum and the paper's band powers (Fig. 6B; footnote: P_broad, P_0).

    Attributes:
        frequency_Hz: (K,) bin frequencies [Hz].
        psd_Nm2_per_Hz: (K,) one-sided power spectral density [N²·m²/Hz].
        undulation_frequency_Hz: f0 = 1/period [Hz].
        segment_periods: gait periods per Welch segment (`SEGMENT_PERIODS`).
        n_segments: Welch segments averaged.
        P_broad_Nm2: power in 0 to 5 f0 [N²·m²].
        P0_Nm2: power in 0.9 to 1.1 f0 [N²·m²].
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
    time_s: FloatArray, torque_Nm: FloatArray, undulation_frequency_Hz: float
) -> TorqueSpectrum:
    """Welch spectrum of a torque series (T,) [N·m] and its band powers (module docstring).

    Uses the longest gap-free stretch; segments end at its last sample, so a terminated trial's
    final moments are in the estimate. A stretch shorter than `SEGMENT_PERIODS` periods has no
    spectrum (`MetricUndefined`): a shorter segment would give bins too wide for the 0.9-1.1 f0
    band, and a record-dependent segment would make the ratio depend on the record's length.
    """
    f0 = float(undulation_frequency_Hz)
    if not (math.isfinite(f0) and f0 > 0):
        raise MetricUndefined("the undulation frequency is unknown")
    torque = np.asarray(torque_Nm, dtype=float)
    run = longest_finite_run(torque)
    if run.stop - run.start < 2:
        raise MetricUndefined("fewer than two consecutive finite torque samples")
    dt_s, x = uniform_samples(time_s[run], torque[run])
    if BROAD_BAND_F0[1] * f0 > 0.5 / dt_s:
        raise MetricUndefined(
            f"sampling at {1 / dt_s:.3g} Hz does not reach {BROAD_BAND_F0[1]:g} f0"
        )
    nperseg = int(round(SEGMENT_PERIODS / (f0 * dt_s)))
    if x.size < nperseg:
        raise MetricUndefined(
            f"the torque record spans {x.size * dt_s * f0:.3g} gait periods; the spectrum "
            f"needs {SEGMENT_PERIODS}"
        )
    step = nperseg - nperseg // 2
    n_segments = 1 + (x.size - nperseg) // step
    used = nperseg + (n_segments - 1) * step
    freqs, psd = welch_density(x[x.size - used :], dt_s, nperseg, step)
    df = float(freqs[1] - freqs[0])
    broad = float(np.dot(psd, band_weights(freqs, df, BROAD_BAND_F0, f0)) * df)
    narrow = float(np.dot(psd, band_weights(freqs, df, NARROW_BAND_F0, f0)) * df)
    if not narrow > 0:
        raise MetricUndefined("no torque power at the undulation frequency")
    return TorqueSpectrum(freqs, psd, f0, SEGMENT_PERIODS, n_segments, broad, narrow)


def band_weights(
    freqs_Hz: FloatArray, df_Hz: float, band_f0: tuple[float, float], f0_Hz: float
) -> FloatArray:
    """(K,) fraction of each bin's cell [f - df/2, f + df/2] inside the band [lo f0, hi f0].

    Summing density x weight x df integrates the bins' step function over the band exactly,
    so a band's expected noise power is density x its width, whatever the bin spacing.
    """
    lo, hi = band_f0[0] * f0_Hz, band_f0[1] * f0_Hz
    left = np.maximum(freqs_Hz - 0.5 * df_Hz, lo)
    right = np.minimum(freqs_Hz + 0.5 * df_Hz, hi)
    return np.clip((right - left) / df_Hz, 0.0, 1.0)


def welch_density(
    x: FloatArray, dt_s: float, nperseg: int, step: int
) -> tuple[FloatArray, FloatArray]:
    """Welch's one-sided PSD of x (T,) with a rectangular window, each segment's mean removed.

    The same numbers as `scipy.signal.welch(..., window="boxcar", detrend="constant",
    scaling="density")` (a test checks it), written out to run on many segments at once.
    Returns (frequencies [Hz], PSD [x²/Hz]).
    """
    freqs, psd = welch_densities(x[None, :], dt_s, nperseg, step)
    return freqs, psd[0]


def welch_densities(
    x: FloatArray, dt_s: float, nperseg: int, step: int
) -> tuple[FloatArray, FloatArray]:
    """`welch_density` of many series at once: x (n, T) gives PSDs (n, K), each as for one."""
    frames = np.lib.stride_tricks.sliding_window_view(x, nperseg, axis=-1)[:, ::step]
    frames = frames - frames.mean(axis=-1, keepdims=True)
    power = (np.abs(np.fft.rfft(frames, axis=-1)) ** 2).mean(axis=1)
    psd = power * (2.0 * dt_s / nperseg)
    psd[:, 0] /= 2.0
    if nperseg % 2 == 0:
        psd[:, -1] /= 2.0
    return np.fft.rfftfreq(nperseg, dt_s), psd


def band_powers(
    time_s: FloatArray, torque_Nm: FloatArray, undulation_frequency_Hz: float
) -> list[TorqueSpectrum | MetricUndefined]:
    """`power_spectrum` of many torque series (n, T) [N·m] on one gap-free uniform time base.

    Each series' spectrum, or the `MetricUndefined` it would raise; the same numbers as
    `power_spectrum` of each row (a test checks it), with one transform for all of them.
    """
    torque = np.asarray(torque_Nm, dtype=float)
    f0 = float(undulation_frequency_Hz)
    if torque.shape[0] == 0:
        return []
    finite = np.isfinite(torque).all(axis=1)
    if not finite.all() or not (math.isfinite(f0) and f0 > 0) or torque.shape[1] < 2:
        return [_spectrum_or_reason(time_s, row, f0) for row in torque]
    dt_s, _ = uniform_samples(time_s, time_s)
    nperseg = int(round(SEGMENT_PERIODS / (f0 * dt_s)))
    if BROAD_BAND_F0[1] * f0 > 0.5 / dt_s or torque.shape[1] < nperseg:
        return [_spectrum_or_reason(time_s, row, f0) for row in torque]
    if dt_s != float(time_s[-1] - time_s[0]) / (time_s.shape[0] - 1):
        return [_spectrum_or_reason(time_s, row, f0) for row in torque]  # resampled: one by one
    size = torque.shape[1]
    step = nperseg - nperseg // 2
    n_segments = 1 + (size - nperseg) // step
    used = nperseg + (n_segments - 1) * step
    freqs, psd = welch_densities(torque[:, size - used :], dt_s, nperseg, step)
    df = float(freqs[1] - freqs[0])
    broad_weights = band_weights(freqs, df, BROAD_BAND_F0, f0)
    narrow_weights = band_weights(freqs, df, NARROW_BAND_F0, f0)
    found: list[TorqueSpectrum | MetricUndefined] = []
    for row in psd:
        broad = float(np.dot(row, broad_weights) * df)
        narrow = float(np.dot(row, narrow_weights) * df)
        if not narrow > 0:
            found.append(MetricUndefined("no torque power at the undulation frequency"))
            continue
        found.append(TorqueSpectrum(freqs, row, f0, SEGMENT_PERIODS, n_segments, broad, narrow))
    return found


def _spectrum_or_reason(
    time_s: FloatArray, torque_Nm: FloatArray, f0_Hz: float
) -> TorqueSpectrum | MetricUndefined:
    try:
        return power_spectrum(time_s, torque_Nm, f0_Hz)
    except MetricUndefined as error:
        return error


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
