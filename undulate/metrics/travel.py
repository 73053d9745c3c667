"""Motion down the channel: X(t), the travel distance D, backward motion and trapping episodes.

X(t) is the center of mass's displacement along the channel (+x) from its first position, in
body wavelengths, against time in gait periods (paper Fig. 2A). The definitions of D, of the
number of periods it is divided by, and of the two event detectors are in docs/metrics.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from undulate.metrics import _motion_kernel
from undulate.metrics.base import MetricUndefined
from undulate.metrics.timebase import gait_period
from undulate.timeseries import interp_with_gaps, typical_interval
from undulate.trajectory import FloatArray, Outcome, Trajectory

#: Samples per gait period of the uniform grid the event detectors work on.
GRID_PER_PERIOD = 200
#: A finite-sample spacing wider than this many median intervals is a gap (one lost sample is not).
MAX_GAP_INTERVALS = 2.5
#: Backward motion: the least ground a backward swing must lose [wavelengths].
BACKWARD_THRESHOLD_LAMBDA = 0.05
#: Trapping: window [periods] over which the one-period running mean of X must stay in a band...
TRAP_WINDOW_PERIODS = 2.0
#: ... of this total width [wavelengths] (the trapped termination rule's default progress).
TRAP_BAND_LAMBDA = 0.25


def center_of_mass_x_m(trajectory: Trajectory) -> tuple[FloatArray, str]:
    """(T,) center-of-mass x [m] and its source: "com_m", or "body_points_mean" without com_m.

    The mean of the module centers is the center of mass for the equal-mass modules of the
    paper's robot; motion-capture logs carry points, not a center of mass. Body points drawn from
    joint angles (``attrs["body_points_source"]`` ending in "kinematics", as a replayed joint log
    has) are a shape, not a position, and do not count.
    """
    if trajectory.com_m is not None:
        return np.asarray(trajectory.com_m[:, 0], dtype=float), "com_m"
    drawn = str(trajectory.attrs.get("body_points_source", "")).endswith("kinematics")
    if trajectory.body_points_m is not None and not drawn:
        return np.asarray(trajectory.body_points_m[:, :, 0], dtype=float).mean(
            axis=1
        ), "body_points_mean"
    trajectory.require("com_m")
    raise AssertionError("unreachable")


def position_in_wavelengths(
    trajectory: Trajectory, *, period_s: float | None = None
) -> tuple[FloatArray, FloatArray]:
    """(t [periods], X [wavelengths]), both (T,): the paper's Fig. 2A axes.

    X = (x_cm(t) - x_cm(t_first)) / lambda with t_first the first finite sample; NaN samples stay
    NaN. `period_s` defaults to `gait_period(trajectory)`.
    """
    wavelength = float(trajectory.wavelength_m)
    if not (math.isfinite(wavelength) and wavelength > 0):
        raise MetricUndefined("the record has no body wavelength")
    x_m, _ = center_of_mass_x_m(trajectory)
    finite = np.flatnonzero(np.isfinite(x_m))
    if finite.size == 0:
        raise MetricUndefined("the center-of-mass position has no finite sample")
    period = gait_period(trajectory)[0] if period_s is None else period_s
    t = (trajectory.time_s - trajectory.time_s[0]) / period
    return t, (x_m - x_m[finite[0]]) / wavelength


@dataclasses.dataclass(frozen=True)
class TravelDistance:
    """Travel distance D of one trial (paper Fig. 2B, 3A).

    Attributes:
        x0_m: first finite center-of-mass x [m].
        D_m: net displacement from the first to the last finite position [m].
        duration_periods: length of the record [periods].
        periods_counted: periods D is divided by (see `travel_distance`) or NaN.
        D_per_period: D / periods_counted [wavelengths per period] or NaN.
        reason: why D_per_period is NaN, else "".
    """

    x0_m: float
    D_m: float
    duration_periods: float
    periods_counted: float
    D_per_period: float
    reason: str


def travel_distance(
    trajectory: Trajectory, *, duration_s: float | None = None, period_s: float | None = None
) -> TravelDistance:
    """D (net center-of-mass displacement down the channel) and D per completed period.

    The paper's Fig. 2B quantity. D is measured until the trial exited or localized (its record
    ends there). It is divided by the periods the gait ran before the exit, for a trial that
    exited or ran its time; a terminated trial is localized where it stopped (paper, Results)
    and is divided by the protocol's periods, `duration_s` [s] (the scenario's time limit; the
    attribute "duration_s" of the record if not given). A failed trial and a record shorter than
    one period have no D per period. D_per_period of a moving robot at one wavelength a cycle is 1.
    """
    x_m, _ = center_of_mass_x_m(trajectory)
    finite = np.flatnonzero(np.isfinite(x_m))
    if finite.size == 0:
        raise MetricUndefined("the center-of-mass position has no finite sample")
    x0, d_m = float(x_m[finite[0]]), float(x_m[finite[-1]] - x_m[finite[0]])
    reason = ""
    if period_s is None:
        try:
            period_s = gait_period(trajectory)[0]
        except MetricUndefined as error:
            period_s, reason = math.nan, str(error)
    if not reason and not (math.isfinite(period_s) and period_s > 0):
        reason = "the gait period is unknown"
    span_s = float(trajectory.time_s[-1] - trajectory.time_s[0])
    elapsed = math.nan if reason else span_s / period_s
    if duration_s is None:
        duration_s = trajectory.attrs.get("duration_s")
    counted = elapsed
    wavelength = float(trajectory.wavelength_m)
    if reason:
        counted = math.nan
    elif not (math.isfinite(wavelength) and wavelength > 0):
        counted, reason = math.nan, "the record has no body wavelength"
    elif trajectory.outcome is Outcome.FAILED:
        counted, reason = math.nan, "failed trial"
    elif trajectory.outcome is Outcome.TERMINATED:
        if duration_s is None or not math.isfinite(duration_s):
            counted, reason = math.nan, "terminated trial and the protocol duration is unknown"
        else:
            counted = max(float(duration_s) / period_s, elapsed)
    if counted < 1.0 - 1e-9:
        counted, reason = math.nan, f"the record spans {elapsed:.3g} gait periods, less than one"
    per_period = d_m / wavelength / counted if math.isfinite(counted) else math.nan
    return TravelDistance(x0, d_m, elapsed, counted, per_period, reason)


@dataclasses.dataclass(frozen=True)
class Episode:
    """A time interval of one trial with where it happened.

    Attributes:
        start_periods: start [periods].
        end_periods: end [periods].
        position_lambda: where: backward motion, X at its start (the peak); trapping, the mean
            of the one-period running mean of X over the episode [wavelengths].
        extent_lambda: backward motion, the distance lost; trapping, half the peak-to-peak
            excursion of X (the oscillation amplitude) [wavelengths].
    """

    start_periods: float
    end_periods: float
    position_lambda: float
    extent_lambda: float

    @property
    def duration_periods(self) -> float:
        """Length [periods]."""
        return self.end_periods - self.start_periods


def position_grid(t_periods: FloatArray, x_lambda: FloatArray) -> tuple[FloatArray, FloatArray]:
    """X on the detectors' uniform grid, GRID_PER_PERIOD points per period; NaN in gaps."""
    if not np.isfinite(x_lambda).any():
        raise MetricUndefined("the position has no finite sample")
    span = float(t_periods[-1] - t_periods[0])
    step = 1.0 / GRID_PER_PERIOD
    grid = t_periods[0] + step * np.arange(int(np.floor(span / step + 1e-9)) + 1)
    max_gap = MAX_GAP_INTERVALS * typical_interval(t_periods)
    return grid, interp_with_gaps(grid, t_periods, x_lambda, max(max_gap, step))


def _require_span(grid: FloatArray, needed_periods: float) -> None:
    span = float(grid[-1] - grid[0]) if grid.size else 0.0
    if span < needed_periods - 1.5 / GRID_PER_PERIOD:
        raise MetricUndefined(f"the record spans {span:.3g} periods; this needs {needed_periods:g}")


def backward_motion_events(
    t_periods: FloatArray,
    x_lambda: FloatArray,
    *,
    threshold_lambda: float = BACKWARD_THRESHOLD_LAMBDA,
) -> list[Episode]:
    """Reversals (paper Results: "intermittent periods when it moves backward"; Fig. 6 text).

    An event is a backward swing: from a local maximum of X to the lowest point X reaches before
    it regains that maximum (or the record ends), when the ground lost is at least
    `threshold_lambda`. Smaller zig-zags within a swing belong to it; the sway of a robot that
    keeps advancing loses less than the threshold. Swings inside a trapping episode are the trap's
    oscillation, not reversals, and are not counted (`trapping_episodes`, when the record is long
    enough to find traps).
    """
    grid, x = position_grid(t_periods, x_lambda)
    try:
        traps = trapping_on_grid(grid, x, TRAP_WINDOW_PERIODS, TRAP_BAND_LAMBDA)
    except MetricUndefined:  # too short to find traps: nothing to leave out
        traps = []
    return backward_events_on_grid(grid, x, threshold_lambda, traps)


def backward_events_on_grid(
    grid: FloatArray, x: FloatArray, threshold_lambda: float, traps: Sequence[Episode]
) -> list[Episode]:
    """`backward_motion_events` of X already on `position_grid`, outside the given traps."""
    peaks, bases, lost = _motion_kernel.backward_swings(
        np.ascontiguousarray(x, dtype=float), float(threshold_lambda)
    )
    events = []
    for peak, base, drop in zip(peaks, bases, lost, strict=True):
        t_peak = float(grid[peak])
        if not any(trap.start_periods <= t_peak <= trap.end_periods for trap in traps):
            events.append(Episode(t_peak, float(grid[base]), float(x[peak]), float(drop)))
    return events


def trapping_episodes(
    t_periods: FloatArray,
    x_lambda: FloatArray,
    *,
    window_periods: float = TRAP_WINDOW_PERIODS,
    band_lambda: float = TRAP_BAND_LAMBDA,
) -> list[Episode]:
    """Oscillatory trapping episodes (paper Fig. 1D, 2A, 4C): the robot sways but goes nowhere.

    Let Xbar be the one-period running mean of X (the sway averages out). An episode is a maximal
    interval covered by windows of `window_periods` over each of which Xbar varies by at most
    `band_lambda`; so every episode lasts at least one window. A steady creep slower than
    band/window also counts: over the window it is indistinguishable from a trap.
    """
    grid, x = position_grid(t_periods, x_lambda)
    return trapping_on_grid(grid, x, window_periods, band_lambda)


def trapping_on_grid(
    grid: FloatArray, x: FloatArray, window_periods: float, band_lambda: float
) -> list[Episode]:
    """`trapping_episodes` of X already on `position_grid`."""
    return trapping_on_grids(grid, x[None, :], window_periods, band_lambda)[0]


def trapping_on_grids(
    grid: FloatArray, x: FloatArray, window_periods: float, band_lambda: float
) -> list[list[Episode]]:
    """`trapping_on_grid` of many trials at once: X (n, G) on one `position_grid` (G,).

    The running mean and the window's extremes are computed along the time axis of all trials
    together, in the same order as for one, so each trial's episodes are the same.
    """
    _require_span(grid, window_periods + 1.0)
    w = int(round(window_periods * GRID_PER_PERIOD)) | 1  # odd, so windows are centred
    # the one-period running mean over GRID_PER_PERIOD + 1 points, centred; a sample is in an
    # episode when a quiet window's centre lies within w // 2 of it
    where, position, extent = _motion_kernel.trap_episodes(
        np.ascontiguousarray(x, dtype=float), GRID_PER_PERIOD, w, float(band_lambda)
    )
    step = 1.0 / GRID_PER_PERIOD
    found: list[list[Episode]] = [[] for _ in range(x.shape[0])]
    episodes = zip(where.tolist(), position.tolist(), extent.tolist(), strict=True)
    for (row, s, e), middle, half in episodes:
        found[row].append(Episode(float(grid[s]), float(grid[s] + (e - s) * step), middle, half))
    return found
