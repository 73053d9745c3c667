"""Ensemble measurements of one configuration: the MSD and its exponent, the distribution of D.

- <X²(t)> ~ a t^b at long times (paper Fig. 2C): b = 2 ballistic, 1 diffusive, 0 localized.
- The distribution of D fitted to A exp(-(|D - D0|/s)^alpha) (paper Fig. 3): alpha = 2
  Gaussian, 1 exponential, with a profile-likelihood confidence interval (the paper shows 60 %).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy import special

from undulate.metrics import _fit_kernel
from undulate.metrics.base import MetricUndefined
from undulate.metrics.travel import MAX_GAP_INTERVALS, position_in_wavelengths
from undulate.timeseries import interp_with_gaps, typical_interval
from undulate.trajectory import FloatArray, Outcome, Trajectory

#: Points per gait period of the MSD's time grid.
MSD_GRID_PER_PERIOD = 20
#: The MSD fit window is the last factor of this in time before its end: "long times".
MSD_FIT_SPAN_FACTOR = 2.0
#: The fit window ends where fewer than this fraction of the ensemble still has a position: at
#: the first exit, since the survivors of a censored ensemble are its slower trials.
MSD_MIN_FRACTION = 1.0
#: Shortest window end [periods after the transient] the exponent is fitted to.
MSD_MIN_END_PERIODS = 2.0
#: The paper's confidence level for alpha (Fig. 3B error bars).
ALPHA_CONFIDENCE = 0.6
#: Search range of alpha; an interval that reaches a bound is reported at the bound.
ALPHA_BOUNDS = (0.2, 20.0)
#: Fewest finite distances the fit accepts.
MIN_FIT_SAMPLES = 10


@dataclasses.dataclass(frozen=True)
class PositionTrace:
    """X of one trial on the MSD grid t_k = k / MSD_GRID_PER_PERIOD periods, up to its end.

    Attributes:
        x_lambda: (K_i,) X at the grid times within the record; NaN in gaps [wavelengths].
        final_lambda: X at the last finite sample [wavelengths].
        outcome: the trial's outcome (decides what happens after the record ends).
    """

    x_lambda: FloatArray
    final_lambda: float
    outcome: Outcome


def position_trace(trajectory: Trajectory, *, period_s: float | None = None) -> PositionTrace:
    """A trajectory's `PositionTrace` (what the MSD needs, small enough to keep for 1000 trials)."""
    t, x = position_in_wavelengths(trajectory, period_s=period_s)
    return trace_from_positions(t, x, trajectory.outcome)


def trace_from_positions(t: FloatArray, x: FloatArray, outcome: Outcome) -> PositionTrace:
    """The `PositionTrace` of X (T,) [wavelengths] at t (T,) [periods from the start]."""
    grid = np.arange(int(np.floor(t[-1] * MSD_GRID_PER_PERIOD + 1e-9)) + 1) / MSD_GRID_PER_PERIOD
    max_gap = MAX_GAP_INTERVALS * typical_interval(t)
    finite = np.flatnonzero(np.isfinite(x))
    if finite.size == 0:
        raise MetricUndefined("the position has no finite sample")
    return PositionTrace(
        interp_with_gaps(grid, t, x, max_gap), float(x[finite[-1]]), Outcome(outcome)
    )


@dataclasses.dataclass(frozen=True)
class MSDFit:
    """<X²> = a t^b by least squares in log-log over the window, equal weight per log time.

    `exponent_se` is the jackknife standard error of b over the trials (NaN below 3 trials).
    """

    exponent: float
    prefactor_lambda2: float
    start_periods: float
    end_periods: float
    exponent_se: float = math.nan


@dataclasses.dataclass(frozen=True)
class MSDCurve:
    """The ensemble mean squared displacement <X²(t)> (paper Fig. 2C inset).

    Attributes:
        t_periods: (K,) times [periods].
        msd_lambda2: (K,) mean of X² over the trials with a position at t [wavelengths²]; NaN
            where none has.
        n_trials: (K,) trials contributing at each time.
        n_ensemble: trials in the ensemble (failed trials excluded).
        x2_lambda2: (n_ensemble, K) each trial's X² (NaN where it has no position), for the
            jackknife; None if not kept.
    """

    t_periods: FloatArray
    msd_lambda2: FloatArray
    n_trials: FloatArray
    n_ensemble: int
    x2_lambda2: FloatArray | None = None

    @property
    def ballistic_reference_lambda2(self) -> FloatArray:
        """(K,) t²: the MSD of one wavelength per period (Fig. 2C's dashed ballistic line)."""
        return self.t_periods**2

    def fit(
        self,
        start_periods: float | None = None,
        end_periods: float | None = None,
        min_fraction: float = MSD_MIN_FRACTION,
    ) -> MSDFit:
        """The long-time exponent b of <X²> ~ a t^b over [start, end] periods (paper Fig. 2C).

        `end_periods` defaults to the last time before fewer than `min_fraction` of the ensemble
        have a position (by default the first exit: exited trials leave it, and the survivors
        of a censored ensemble are its slower trials), `start_periods` to end / 2: the paper fits
        "at long times", and the last factor of two is where a localized ensemble's held
        positions make <X²> flat. The window must span a factor of two.
        """
        enough = self.n_trials >= min_fraction * self.n_ensemble
        if end_periods is None:
            positive = self.t_periods > 0
            failing = np.flatnonzero(positive & ~enough)
            last = (failing[0] - 1) if failing.size else self.t_periods.size - 1
            end_periods = float(self.t_periods[last]) if last >= 0 else -math.inf
        if start_periods is None:
            start_periods = end_periods / MSD_FIT_SPAN_FACTOR
        if end_periods < MSD_MIN_END_PERIODS - 1e-9:
            raise MetricUndefined(
                f"the MSD fit window ends {end_periods:.3g} periods after the start transient "
                f"(the first exit or the record's end); it needs {MSD_MIN_END_PERIODS:g}"
            )
        if not (start_periods > 0 and end_periods >= MSD_FIT_SPAN_FACTOR * start_periods - 1e-9):
            raise MetricUndefined(
                f"the MSD fit window [{start_periods:.3g}, {end_periods:.3g}] periods spans less "
                "than a factor of 2"
            )
        t = self.t_periods
        inside = (t >= start_periods - 1e-9) & (t <= end_periods + 1e-9)
        usable = inside & (self.msd_lambda2 > 0)
        if usable.sum() < 5:
            raise MetricUndefined("the MSD is zero in the fit window: no trial moved")
        slope, intercept = _log_log_fit(t[usable], self.msd_lambda2[usable][None, :])
        return MSDFit(
            float(slope[0]),
            float(np.exp(intercept[0])),
            float(start_periods),
            float(end_periods),
            self._jackknife_se(inside),
        )

    def _jackknife_se(self, inside: NDArray[np.bool_]) -> float:
        """Jackknife standard error of b: the fit repeated leaving out each trial in turn."""
        if self.x2_lambda2 is None or self.x2_lambda2.shape[0] < 3:
            return math.nan
        x2 = self.x2_lambda2[:, inside]
        present = np.isfinite(x2)
        totals, counts = np.nansum(x2, axis=0), present.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            left_out = (totals - np.where(present, x2, 0.0)) / (counts - present)
        if not np.all(np.isfinite(left_out) & (left_out > 0)):
            return math.nan
        slopes, _ = _log_log_fit(self.t_periods[inside], left_out)
        n = slopes.size
        return float(np.sqrt((n - 1) / n * np.sum((slopes - slopes.mean()) ** 2)))


def _log_log_fit(t: FloatArray, msd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Slopes and intercepts of log msd (R, K) against log t (K,), weights 1/t per point.

    Each grid point stands for d(log t) = dt/t, so every stretch of log time counts the same,
    as log-spaced samples would, without interpolating.
    """
    w = 1.0 / t
    u, v = np.log(t), np.log(msd)
    u_mean = np.dot(w, u) / w.sum()
    v_mean = (v @ w) / w.sum()
    du = u - u_mean
    slope = ((v - v_mean[:, None]) @ (w * du)) / np.dot(w, du * du)
    return slope, v_mean - slope * u_mean


def msd_curve(
    trajectories: Iterable[Trajectory | PositionTrace], *, duration_periods: float | None = None
) -> MSDCurve:
    """<X²(t)> over an ensemble of trials (trajectories, or their `position_trace`s).

    After its record ends, a terminated trial stays where it localized (the paper localizes the
    robot at the point of termination), until `duration_periods` (the protocol's length) or the
    ensemble's longest record; an exited trial has left the channel and no longer counts (its
    later position is unknown); failed trials are left out.
    """
    traces = [t if isinstance(t, PositionTrace) else position_trace(t) for t in trajectories]
    traces = [t for t in traces if t.outcome is not Outcome.FAILED]
    if not traces:
        raise MetricUndefined("no trial with a position (an empty or all-failed ensemble)")
    k = max(t.x_lambda.size for t in traces)
    if duration_periods is not None and math.isfinite(duration_periods):
        k = max(k, int(np.floor(duration_periods * MSD_GRID_PER_PERIOD + 1e-9)) + 1)
    x = np.full((len(traces), k), np.nan)
    for i, trace in enumerate(traces):
        x[i, : trace.x_lambda.size] = trace.x_lambda
        if trace.outcome is Outcome.TERMINATED:
            # held from its last finite position: a record whose final samples are NaN (the
            # engine stopped mid-step) still localized there, and must not leave the ensemble
            finite = np.flatnonzero(np.isfinite(trace.x_lambda))
            x[i, finite[-1] + 1 if finite.size else 0 :] = trace.final_lambda
    counts = np.isfinite(x).sum(axis=0)
    x2 = x**2
    with np.errstate(invalid="ignore", divide="ignore"):
        msd = np.where(counts > 0, np.nansum(x2, axis=0) / counts, np.nan)
    return MSDCurve(np.arange(k) / MSD_GRID_PER_PERIOD, msd, counts, len(traces), x2)


@dataclasses.dataclass(frozen=True)
class StretchedExponentialFit:
    """The fit of a distribution of D to A exp(-(|D - D0|/s)^alpha) for D >= lower (Fig. 3).

    Attributes:
        alpha: shape (2 Gaussian, 1 exponential).
        alpha_low, alpha_high: the profile-likelihood interval at `confidence`.
        confidence: its level (the paper's 0.6 by default).
        D0_lambda: location [wavelengths].
        scale_lambda: scale s [wavelengths].
        lower_lambda: the lower truncation bound, the smallest distance [wavelengths].
        n: number of distances fitted.
        log_likelihood: maximized log likelihood.
    """

    alpha: float
    alpha_low: float
    alpha_high: float
    confidence: float
    D0_lambda: float
    scale_lambda: float
    lower_lambda: float
    n: int
    log_likelihood: float

    def pdf(self, d_lambda: FloatArray) -> FloatArray:
        """The fitted density [1/wavelength] at D (zero below `lower_lambda`); the dashed curves."""
        d = np.asarray(d_lambda, dtype=float)
        log_mass = _fit_kernel.log_mass(
            self.lower_lambda, self.D0_lambda, self.scale_lambda, self.alpha, _fit_kernel.SPECIAL[1]
        )
        log_density = _log_density(d, self.D0_lambda, self.scale_lambda, self.alpha) - log_mass
        return np.where(d >= self.lower_lambda, np.exp(log_density), 0.0)


def _log_density(d: FloatArray, d0: float, scale: float, alpha: float) -> FloatArray:
    """Log of the generalized normal density alpha/(2 s Gamma(1/alpha)) exp(-|(d - D0)/s|^alpha)."""
    z = np.abs((d - d0) / scale)
    return math.log(alpha / (2.0 * scale)) - special.gammaln(1.0 / alpha) - z**alpha


#: log alpha's search range (the free fit clips its third coordinate to it).
_LOG_ALPHA_RANGE = np.array([math.log(bound) for bound in ALPHA_BOUNDS])


def _search(
    y: FloatArray, start: Sequence[float] | FloatArray, log_alpha: float, maxiter: int
) -> tuple[FloatArray, float]:
    """Nelder-Mead from `start` (theta, log s[, log alpha]) on -log L of y, compiled.

    The likelihood of data y normalized to [0, 1] (truncated below 0) with D0 = (1 + sin theta)/2:
    the sine keeps D0 inside the sample's range, where the density's mode must be, and lets the
    optimizer reach the lower end smoothly (a one-sided decay); s = exp(log s). A 3-vector start
    fits alpha too; a 2-vector one holds it at exp(log_alpha). Returns (vertex, -log L).
    """
    vertex, value, _ = _fit_kernel.nelder_mead(
        y,
        np.array(start, dtype=float),
        log_alpha,
        _LOG_ALPHA_RANGE,
        1e-7,
        1e-9,
        maxiter,
        _fit_kernel.SPECIAL,
    )
    return vertex, float(value)


def _profile(y: FloatArray, log_alpha: float, start: FloatArray) -> tuple[float, FloatArray]:
    """Max over (D0, s) of log L at fixed alpha, and the maximizer (warm-started from `start`)."""
    vertex, value = _search(y, start, log_alpha, maxiter=2000)
    return -value, vertex


#: scipy.optimize.brentq's default relative tolerance: four machine epsilons.
_ROOT_RTOL = 4.0 * float(np.finfo(float).eps)


def brent_root(
    f: Callable[[float], float], a: float, b: float, *, xtol: float, maxiter: int = 100
) -> float:
    """The root of f between a and b, where f changes sign, by Brent's method (Brent 1973).

    Step for step the method as scipy.optimize.brentq takes it (its inverse quadratic
    extrapolation, its test for a short step, its bisection), so the roots are its roots;
    importing scipy.optimize for this alone costs a run a third of a second.
    tests/metrics/test_ensemble.py compares the two. Raises ValueError where f(a) and f(b)
    have one sign or f gives NaN, RuntimeError after `maxiter` steps.
    """

    def value(x: float) -> float:
        y = float(f(x))
        if math.isnan(y):
            raise ValueError(f"the function is NaN at {x!r}")
        return y

    previous, current = a, b
    f_previous, f_current = value(previous), value(current)
    if f_previous == 0:
        return previous
    if f_current == 0:
        return current
    if math.copysign(1.0, f_previous) == math.copysign(1.0, f_current):
        raise ValueError("f(a) and f(b) must have different signs")
    # `far` is the end of the bracket opposite `current`; `step` the last step, `older` the one
    # before it
    far = f_far = step = older = 0.0
    for _ in range(maxiter):
        if f_previous != 0 and f_current != 0 and (f_previous < 0) != (f_current < 0):
            far, f_far = previous, f_previous
            older = step = current - previous
        if abs(f_far) < abs(f_current):  # keep the better estimate as `current`
            previous, current, far = current, far, current
            f_previous, f_current, f_far = f_current, f_far, f_current
        tolerance = (xtol + _ROOT_RTOL * abs(current)) / 2
        half = (far - current) / 2
        if f_current == 0 or abs(half) < tolerance:
            return current
        bisect = True
        if abs(older) > tolerance and abs(f_current) < abs(f_previous):
            if previous == far:  # two points: the secant
                trial = -f_current * (current - previous) / (f_current - f_previous)
            else:  # three points: inverse quadratic extrapolation
                slope_previous = (f_previous - f_current) / (previous - current)
                slope_far = (f_far - f_current) / (far - current)
                trial = (
                    -f_current
                    * (f_far * slope_far - f_previous * slope_previous)
                    / (slope_far * slope_previous * (f_far - f_previous))
                )
            if 2 * abs(trial) < min(abs(older), 3 * abs(half) - tolerance):
                older, step, bisect = step, trial, False
        if bisect:
            older = step = half
        previous, f_previous = current, f_current
        current += step if abs(step) > tolerance else (tolerance if half > 0 else -tolerance)
        f_current = value(current)
    raise RuntimeError(f"no root to {xtol} after {maxiter} steps")


def travel_distance_fit(
    distances_lambda: Sequence[float] | FloatArray, *, confidence: float = ALPHA_CONFIDENCE
) -> StretchedExponentialFit:
    """Fit the distribution of travel distances D [wavelengths] to A exp(-(|D - D0|/s)^alpha).

    The paper's Fig. 3 form with the scale s made explicit (a fixed unit would make alpha depend
    on the unit). The density is the generalized normal truncated below at the smallest distance
    (the truncation point's maximum-likelihood value), fitted by maximum likelihood with D0, the
    mode, kept within the sample's range: so both a bell (alpha near 2, D0 inside) and a one-sided
    decay from near the start (alpha near 1, D0 at the lower end) are members. The upper side is
    not truncated: truncating both sides at the extremes biases alpha low (docs/metrics.md).
    The interval is the profile likelihood's:
    {alpha : 2 (max log L - max over D0, s of log L(alpha)) <= chi2_1 quantile at `confidence`}.
    """
    d = np.asarray(distances_lambda, dtype=float)
    d = d[np.isfinite(d)]
    if d.size < MIN_FIT_SAMPLES:
        raise MetricUndefined(f"{d.size} finite travel distances; the fit needs {MIN_FIT_SAMPLES}")
    lower = float(d.min())
    width = float(d.max()) - lower
    if not width > 0:
        raise MetricUndefined("every travel distance is the same: the distribution has no shape")
    y = (d - lower) / width
    spread = max(float(np.std(y)), 1e-3)
    starts = (
        (math.asin(2.0 * float(np.median(y)) - 1.0), math.log(spread), math.log(2.0)),
        (-0.5 * math.pi, math.log(float(y.mean()) + 1e-3), 0.0),
    )
    best_vertex, best_value = _search(y, starts[0], math.nan, maxiter=4000)
    vertex, value = _search(y, starts[1], math.nan, maxiter=4000)
    if value < best_value:
        best_vertex = vertex
    low, high = _LOG_ALPHA_RANGE
    log_alpha_hat = min(max(float(best_vertex[2]), low), high)
    peak, nuisance = _profile(y, log_alpha_hat, best_vertex[:2])
    # half the chi-squared(1) quantile at `confidence`: (sqrt(2) erfinv(c))^2 / 2
    drop = float(special.erfinv(confidence)) ** 2

    @functools.cache  # the root finder starts from the bracket's ends, already evaluated
    def excess(log_alpha: float) -> float:
        return peak - _profile(y, log_alpha, nuisance)[0] - drop

    ends = []
    for direction, bound in ((-1.0, low), (1.0, high)):
        inner, step = log_alpha_hat, 0.05
        end = bound
        while (direction * (bound - inner)) > 1e-12:
            outer = min(max(inner + direction * step, min(inner, bound)), max(inner, bound))
            if excess(outer) > 0:
                end = brent_root(excess, min(inner, outer), max(inner, outer), xtol=1e-4)
                break
            inner, step = outer, step * 2.0
        ends.append(end)
    d0 = lower + 0.5 * (1.0 + math.sin(float(nuisance[0]))) * width
    scale = math.exp(float(nuisance[1])) * width
    return StretchedExponentialFit(
        alpha=math.exp(log_alpha_hat),
        alpha_low=math.exp(ends[0]),
        alpha_high=math.exp(ends[1]),
        confidence=confidence,
        D0_lambda=d0,
        scale_lambda=scale,
        lower_lambda=lower,
        n=int(d.size),
        log_likelihood=peak - d.size * math.log(width),
    )
