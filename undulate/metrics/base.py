"""Shared pieces of the metrics library: the "undefined" error, resampling, the start transient.

A metric that the data cannot support raises `MetricUndefined` (or the record's own
`MissingChannelError`); the tables turn either into NaN plus a reason in their `undefined`
column, so no number is ever made up for a quantity the trajectory does not determine.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from undulate.timeseries import typical_interval
from undulate.trajectory import FloatArray, Trajectory

if TYPE_CHECKING:
    from undulate.scenario.configuration import Configuration

#: Rate [Hz] joint angles are block-averaged down to before their slow (gait) frequencies are
#: analysed: gaits are below a few Hz, and a 25x smaller array keeps the per-trial cost low.
ANALYSIS_RATE_HZ = 20.0


class MetricUndefined(ValueError):
    """The data cannot support this quantity (too short, too few trials, no finite samples)."""


def true_runs(mask: NDArray[np.bool_]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(starts, stops) of the maximal runs of True in a 1-D mask: run k is starts[k]:stops[k]."""
    padded = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return edges[::2], edges[1::2]


def longest_finite_run(values: FloatArray) -> slice:
    """The longest stretch of samples (rows) with every entry finite; the first one on a tie.

    Spectral estimators need gap-free uniform data: they use this stretch rather than bridge a
    gap with invented samples.
    """
    if np.isfinite(np.sum(values)):  # one pass; the usual case of a complete record
        return slice(0, values.shape[0])
    finite = np.asarray(np.isfinite(values))
    if finite.ndim > 1:
        finite = np.asarray(finite.reshape(finite.shape[0], -1).all(axis=1))
    starts, stops = true_runs(finite)
    if starts.size == 0:
        return slice(0, 0)
    k = int(np.argmax(stops - starts))
    return slice(int(starts[k]), int(stops[k]))


def uniform_samples(time_s: FloatArray, values: FloatArray) -> tuple[float, FloatArray]:
    """The sample interval dt [s] and the values on a uniform grid (T, ...) from time_s[0].

    A record whose intervals vary by less than `undulate.timeseries.UNIFORM_TOLERANCE` (every
    simulator here) is returned unchanged; otherwise (hardware clocks) it is linearly
    interpolated onto a grid with the median interval. The values must be finite.
    """
    if time_s.shape[0] < 2:
        raise MetricUndefined("fewer than two samples")
    dt_s = typical_interval(time_s)
    if dt_s == float(time_s[-1] - time_s[0]) / (time_s.shape[0] - 1):
        return dt_s, values
    n = int(np.floor((time_s[-1] - time_s[0]) / dt_s + 1e-9)) + 1
    grid = time_s[0] + dt_s * np.arange(n)
    flat = values.reshape(values.shape[0], -1)
    resampled = np.column_stack([np.interp(grid, time_s, column) for column in flat.T])
    return dt_s, resampled.reshape((n,) + values.shape[1:])


def hann(n: int) -> FloatArray:
    """(n,) periodic Hann window (scipy's "hann"): exact bins for a whole number of periods."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)


def block_average(dt_s: float, values: FloatArray, rate_Hz: float) -> tuple[float, FloatArray]:
    """Means of consecutive blocks of samples (T, ...) `dt_s` apart, about `rate_Hz` a second.

    Returns (block interval [s], (T // block, ...) means). The same boxcar filter applied to two
    signals leaves the phase between them unchanged, and it attenuates a frequency f by only
    sinc(f / rate): well below the rate, frequencies and lags survive it exactly.
    """
    block = max(1, int(1.0 / (rate_Hz * dt_s)))
    n = values.shape[0] // block
    if block == 1:
        return dt_s, values[:n]
    starts = np.arange(0, n * block, block)
    return dt_s * block, np.add.reduceat(values[: n * block], starts, axis=0) / block


def start_transient_s(trajectory: Trajectory, configured_s: float = 0.0) -> float:
    """When the start transient of a record ends [s from its first sample] (docs/metrics.md).

    The record's own statement, ``attrs["start_transient_s"]`` (the backend knows its start
    protocol: the amplitude ramp of a multibody start, RFT's settling), else `configured_s`, the
    configuration's (`configured_start_transient_s`).
    """
    stated = trajectory.attrs.get("start_transient_s")
    if stated is not None and math.isfinite(float(stated)):
        return max(0.0, float(stated))
    return max(0.0, float(configured_s))


def configured_start_transient_s(config: Configuration, backend: str) -> float:
    """The start transient a configuration asks for [s]: its longest amplitude ramp.

    The gait's ``ramp_in_cycles`` and the backend section's ``start_ramp_cycles`` (the
    multibody backends' straight-start ramp), in gait periods.
    """
    cycles = [float(getattr(config.scenario.gait, "ramp_in_cycles", 0.0) or 0.0)]
    section = config.scenario.backends.get(backend) or {}
    cycles.append(float(section.get("start_ramp_cycles", 0.0) or 0.0))
    return max(cycles) * float(config.period_s)


def after_transient(trajectory: Trajectory, transient_s: float) -> Trajectory:
    """The record from its first sample at or after the transient's end (the measured part).

    A record that ended during the transient keeps its last sample: it travelled nothing after
    the start, and a terminated one stays there (D = 0).
    """
    if transient_s <= 0 or trajectory.n_samples == 0:
        return trajectory
    time_s = trajectory.time_s
    first = int(np.searchsorted(time_s, time_s[0] + transient_s - 1e-9, side="left"))
    first = min(first, trajectory.n_samples - 1)
    if first == 0:
        return trajectory
    return trajectory.sliced(slice(first, None))
