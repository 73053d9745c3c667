"""The per-trial and per-configuration tables, and their CSV files.

`build_tables` streams one configuration at a time: of each trajectory it keeps only its row and
its small `PositionTrace`, so 1000 trials of 10 cycles at 500 Hz never sit in memory together.
Every quantity a trajectory cannot support is NaN, and the row's `undefined` column says why
("group: reason; ..."). Column definitions: docs/metrics.md.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from undulate import registry
from undulate.metrics.base import (
    MetricUndefined,
    after_transient,
    configured_start_transient_s,
    start_transient_s,
)
from undulate.metrics.ensemble import (
    MSD_GRID_PER_PERIOD,
    PositionTrace,
    msd_curve,
    position_trace,
    trace_from_positions,
    travel_distance_fit,
)
from undulate.metrics.spectra import TorqueSpectrum, band_powers, torque_spectrum
from undulate.metrics.timebase import gait_frequency_Hz, gait_period
from undulate.metrics.tracking import trajectory_tracking
from undulate.metrics.travel import (
    BACKWARD_THRESHOLD_LAMBDA,
    GRID_PER_PERIOD,
    MAX_GAP_INTERVALS,
    TRAP_BAND_LAMBDA,
    TRAP_WINDOW_PERIODS,
    Episode,
    backward_events_on_grid,
    center_of_mass_x_m,
    position_grid,
    position_in_wavelengths,
    trapping_on_grid,
    trapping_on_grids,
    travel_distance,
)
from undulate.scenario.configuration import Configuration
from undulate.termination.rules import TimeLimitRule
from undulate.timeseries import typical_interval
from undulate.trajectory import FloatArray, MissingChannelError, Outcome, Trajectory

if TYPE_CHECKING:  # pandas is imported where tables are made: a worker's rows need none
    import pandas as pd

#: Built-in per-trial columns, in table order (after config_index, trial_index and the sweep).
TRIAL_COLUMNS = (
    "seed",
    "backend",
    "outcome",
    "reason",
    "duration_s",
    "start_transient_s",
    "period_s",
    "period_source",
    "duration_periods",
    "n_completed_periods",
    "wavelength_m",
    "position_source",
    "position_nan_fraction",
    "x0_m",
    "D_m",
    "D_lambda",
    "max_X_lambda",
    "D_per_period_lambda",
    "mean_speed_lambda_per_period",
    "n_backward_events",
    "backward_duration_periods",
    "n_trap_episodes",
    "trapped_duration_periods",
    "longest_trap_periods",
    "longest_trap_position_lambda",
    "P_broad_over_P0",
    "P_broad_Nm2",
    "P0_Nm2",
    "spectrum_periods",
    "tracking_rms_error_rad",
    "tracking_lag_s",
    "gait_frequency_Hz",
    "commanded_frequency_Hz",
    "undefined",
)

#: Built-in per-configuration columns, in table order (after config_index and the sweep).
CONFIG_COLUMNS = (
    "n_trials",
    "n_exited",
    "n_terminated",
    "n_time_limit",
    "n_failed",
    "termination_probability",
    "D_per_period_mean_lambda",
    "D_per_period_std_lambda",
    "n_D_per_period",
    "D_mean_lambda",
    "D_std_lambda",
    "msd_exponent",
    "msd_exponent_se",
    "msd_prefactor_lambda2",
    "msd_fit_start_periods",
    "msd_fit_end_periods",
    "alpha",
    "alpha_ci_low",
    "alpha_ci_high",
    "alpha_confidence",
    "D0_lambda",
    "D_scale_lambda",
    "P_broad_over_P0_mean",
    "P_broad_over_P0_std",
    "n_P_broad_over_P0",
    "P_broad_over_P0_pooled",
    "P_broad_over_P0_pooled_se",
    "backward_events_mean",
    "trap_episodes_mean",
    "trapped_fraction_mean",
    "tracking_rms_error_mean_rad",
    "tracking_lag_mean_s",
    "gait_frequency_mean_Hz",
    "undefined",
)

#: What the command line prints per configuration, after config_index and the sweep columns.
SUMMARY_COLUMNS = (
    "n_trials",
    "D_per_period_mean_lambda",
    "D_per_period_std_lambda",
    "termination_probability",
    "msd_exponent",
    "alpha",
    "P_broad_over_P0_mean",
)

Plugin = Callable[[Trajectory], Mapping[str, Any]]
#: Samples of the trials whose rows are computed together: a batch of RFT's 401-sample records
#: holds 1250 trials, of Drake's 10,000-sample records 50 (bounded memory either way).
BATCH_SAMPLES = 500_000
_UNDEFINED_ERRORS = (MetricUndefined, MissingChannelError)


def metric_plugins(plugins: Mapping[str, Plugin] | None = None) -> list[tuple[str, Plugin]]:
    """The metric plugins to run: `plugins` as given, or every registered one (default).

    A registered plugin that fails to import is skipped with a warning naming it.
    """
    if plugins is not None:
        return list(plugins.items())
    found = []
    for entry in registry.entries("metrics"):
        obj, problem = registry.try_load(entry)
        if problem is not None:
            warnings.warn(f"metric plugin {entry.name!r} is skipped: {problem}", stacklevel=2)
            continue
        found.append((entry.name, obj))
    return found


# The version of the metric definitions behind `build_tables`. Bump it whenever a change alters
# what a stored run's tables would hold: the store records it with the tables it writes, and
# tables written by another version are rebuilt from the shards, not read as if current.
# 2: a terminated record whose last samples are NaN is held at its last finite position in the
#    MSD (it used to leave the ensemble there, which ended the MSD fit window).
TABLES_VERSION = 2


def protocol_duration_s(config: Configuration) -> float:
    """How long a trial may run [s]: the shortest time-limit rule, else the gait's cycles."""
    gait_s = float(config.scenario.gait.duration_s)
    limits = [
        gait_s if rule.cycles is None else rule.cycles * config.period_s
        for rule in config.scenario.termination
        if isinstance(rule, TimeLimitRule)
    ]
    return min(limits) if limits else gait_s


def _scalar(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, int | float | str | np.integer | np.floating):
        return value.item() if isinstance(value, np.generic) else value
    raise TypeError(f"a metric value must be a number or a string, got {type(value).__name__}")


class _Row:
    """One table row being filled, with the reasons of its undefined entries."""

    def __init__(self, columns: Sequence[str]) -> None:
        self.values: dict[str, Any] = dict.fromkeys(columns, math.nan)
        self.undefined: list[str] = []

    def undefined_because(self, group: str, error: Exception | str) -> None:
        self.undefined.append(f"{group}: {error}")

    def attempt(self, group: str, compute: Callable[[], Any]) -> Any:
        """compute(), or None with the reason recorded when the data cannot support it."""
        try:
            return compute()
        except _UNDEFINED_ERRORS as error:
            self.undefined_because(group, error)
            return None

    def finish(self) -> dict[str, Any]:
        self.values["undefined"] = "; ".join(self.undefined)
        return self.values


def _trial_row(
    trajectory: Trajectory,
    duration_s: float | None,
    plugins: Sequence[tuple[str, Plugin]],
    configured_transient_s: float = 0.0,
) -> tuple[dict[str, Any], PositionTrace | None]:
    row = _Row(TRIAL_COLUMNS)
    values = row.values
    values.update(
        seed=trajectory.attrs.get("seed", math.nan),
        backend=trajectory.attrs.get("backend", ""),
        outcome=trajectory.outcome.value,
        reason=trajectory.reason,
        wavelength_m=float(trajectory.wavelength_m),
        period_source="",
        position_source="",
    )
    if trajectory.n_samples < 2:
        row.undefined_because("all", f"the record has {trajectory.n_samples} sample(s)")
        return row.finish(), None
    time_s = trajectory.time_s
    values["duration_s"] = float(time_s[-1] - time_s[0])
    transient_s = start_transient_s(trajectory, configured_transient_s)
    values["start_transient_s"] = transient_s
    measured = after_transient(trajectory, transient_s)

    period = math.nan
    found = row.attempt("period", lambda: gait_period(trajectory))
    if found is not None:
        period, values["period_source"] = found
        values["period_s"] = period
        values["duration_periods"] = values["duration_s"] / period
        values["n_completed_periods"] = math.floor(values["duration_periods"] + 1e-9)
    if values["period_source"] != "record":
        duration_s = None  # the scenario's protocol is in the scenario's periods, not the log's
    if duration_s is not None:
        duration_s = max(duration_s - transient_s, 0.0)  # the protocol after the transient

    _gait_frequency_columns(row, time_s, trajectory)

    trace = _travel_columns(measured, row, period, duration_s)
    if trace is None and measured.n_samples == 1 and math.isfinite(values["D_m"]):
        trace = PositionTrace(np.zeros(1), 0.0, trajectory.outcome)  # ended in the transient

    spectrum = row.attempt("torque_spectrum", lambda: torque_spectrum(measured, period_s=period))
    if spectrum is not None:
        values.update(
            P_broad_over_P0=spectrum.ratio,
            P_broad_Nm2=spectrum.P_broad_Nm2,
            P0_Nm2=spectrum.P0_Nm2,
            spectrum_periods=spectrum.segment_periods,
        )

    tracking = row.attempt("tracking", lambda: trajectory_tracking(measured, 1.0 / period))
    if tracking is not None:
        values.update(tracking_rms_error_rad=tracking.rms_error_rad, tracking_lag_s=tracking.lag_s)
        if not math.isfinite(tracking.lag_s):
            row.undefined_because("tracking_lag_s", "no gait frequency or no gap-free stretch")

    for name, plugin in plugins:
        _plugin_columns(name, plugin, trajectory, row)
    return {k: (math.nan if v is None else v) for k, v in row.finish().items()}, trace


def _uniform_key(trajectory: Trajectory, transient_s: float) -> tuple[Any, ...] | None:
    """What trials must share to have their rows computed together, or None if this one cannot.

    A batch holds records with a finite center of mass on one gap-free time base, with the same
    period, wavelength and start transient: then position grids, traps and spectra are the same
    arithmetic for each, done along one more axis. Anything else takes `_trial_row`.
    """
    time_s = trajectory.time_s
    if (
        trajectory.n_samples < 2
        or trajectory.outcome is Outcome.FAILED
        or trajectory.com_m is None
        or not (math.isfinite(trajectory.period_s) and trajectory.period_s > 0)
        or not (math.isfinite(trajectory.wavelength_m) and trajectory.wavelength_m > 0)
    ):
        return None
    return (
        time_s.tobytes(),
        float(trajectory.period_s),
        float(trajectory.wavelength_m),
        transient_s,
        trajectory.joint_torques_Nm is not None,
    )


def _trial_rows_together(
    trajectories: Sequence[Trajectory],
    duration_s: float | None,
    plugins: Sequence[tuple[str, Plugin]],
    transient_s: float,
) -> list[tuple[dict[str, Any], PositionTrace | None]]:
    """`_trial_row` of trials that share a `_uniform_key`, the heavy parts computed together.

    The rows equal `_trial_row`'s, value for value and reason for reason (tests check it); a
    batch whose positions have a gap or a non-finite sample is handed back to `_trial_row`.
    """
    first = trajectories[0]
    measured = [after_transient(t, transient_s) for t in trajectories]
    x_m = np.stack([np.asarray(m.com_m, dtype=float)[:, 0] for m in measured])
    time_s = measured[0].time_s
    period = float(first.period_s)
    t_periods = (time_s - time_s[0]) / period
    if not np.isfinite(x_m).all() or time_s.size < 2:
        return [_trial_row(t, duration_s, plugins, transient_s) for t in trajectories]
    # gap-free: every interval within what `position_grid` and the MSD trace interpolate across
    if np.max(np.diff(t_periods)) > MAX_GAP_INTERVALS * typical_interval(t_periods):
        return [_trial_row(t, duration_s, plugins, transient_s) for t in trajectories]
    grid_step = 1.0 / GRID_PER_PERIOD

    rows = [_Row(TRIAL_COLUMNS) for _ in trajectories]
    span_s = float(first.time_s[-1] - first.time_s[0])
    duration_periods = span_s / period
    protocol_s = None if duration_s is None else max(duration_s - transient_s, 0.0)
    for row, trajectory in zip(rows, trajectories, strict=True):
        row.values.update(
            seed=trajectory.attrs.get("seed", math.nan),
            backend=trajectory.attrs.get("backend", ""),
            outcome=trajectory.outcome.value,
            reason=trajectory.reason,
            wavelength_m=float(trajectory.wavelength_m),
            period_source="record",
            position_source="",
            duration_s=span_s,
            start_transient_s=transient_s,
            period_s=period,
            duration_periods=duration_periods,
            n_completed_periods=math.floor(duration_periods + 1e-9),
        )
        _gait_frequency_columns(row, trajectory.time_s, trajectory)

    # travel (paper Fig. 2B): D, and X(t) in wavelengths from the first sample
    x_lambda = (x_m - x_m[:, :1]) / float(first.wavelength_m)
    distances = []
    for row, record in zip(rows, measured, strict=True):
        values = row.values
        values["position_source"] = "com_m"
        values["position_nan_fraction"] = 0.0
        distance = travel_distance(record, duration_s=protocol_s, period_s=period)
        distances.append(distance)
        values.update(
            x0_m=distance.x0_m, D_m=distance.D_m, D_per_period_lambda=distance.D_per_period
        )
        values["D_lambda"] = distance.D_m / float(record.wavelength_m)
        if distance.reason:
            row.undefined_because("D_per_period_lambda", distance.reason)
    maxima = x_lambda.max(axis=1)
    grid = t_periods[0] + grid_step * np.arange(
        int(np.floor(float(t_periods[-1] - t_periods[0]) / grid_step + 1e-9)) + 1
    )
    x_grid = _interpolated(grid, t_periods, x_lambda)
    try:
        traps: list[list[Episode]] | None = trapping_on_grids(
            grid, x_grid, TRAP_WINDOW_PERIODS, TRAP_BAND_LAMBDA
        )
    except MetricUndefined as error:
        traps = None
        for row in rows:
            row.undefined_because("trapping", error)
    for k, (row, distance) in enumerate(zip(rows, distances, strict=True)):
        values = row.values
        values["max_X_lambda"] = float(maxima[k])
        if distance.duration_periods > 0:
            values["mean_speed_lambda_per_period"] = values["D_lambda"] / distance.duration_periods
        _record_motion_events(values, grid, x_grid[k], None if traps is None else traps[k])
    traces = _traces(t_periods, x_lambda, [t.outcome for t in trajectories])

    # the head-torque spectrum (paper Fig. 6B-D)
    spectra: list[TorqueSpectrum | MetricUndefined | None] = [None] * len(rows)
    if first.joint_torques_Nm is not None:
        torques = np.stack([np.asarray(m.joint_torques_Nm)[:, 0] for m in measured])
        spectra = list(band_powers(time_s, torques, 1.0 / period))
    for row, record, spectrum in zip(rows, measured, spectra, strict=True):
        if spectrum is None:  # no torque channel: the reason `torque_spectrum` gives
            row.attempt("torque_spectrum", functools.partial(torque_spectrum, record))
        elif isinstance(spectrum, MetricUndefined):
            row.undefined_because("torque_spectrum", spectrum)
        else:
            row.values.update(
                P_broad_over_P0=spectrum.ratio,
                P_broad_Nm2=spectrum.P_broad_Nm2,
                P0_Nm2=spectrum.P0_Nm2,
                spectrum_periods=spectrum.segment_periods,
            )
        _tracking_columns(record, row, period)
    for name, plugin in plugins:
        _plugin_columns_together(name, plugin, trajectories, rows)
    return [
        ({k: (math.nan if v is None else v) for k, v in row.finish().items()}, trace)
        for row, trace in zip(rows, traces, strict=True)
    ]


def _traces(
    t_periods: FloatArray, x_lambda: FloatArray, outcomes: Sequence[Outcome]
) -> list[PositionTrace]:
    """`trace_from_positions` of gap-free positions (n, T) on one time base."""
    count = int(np.floor(t_periods[-1] * MSD_GRID_PER_PERIOD + 1e-9)) + 1
    grid = np.arange(count) / MSD_GRID_PER_PERIOD
    on_grid = _interpolated(grid, t_periods, x_lambda)
    return [
        PositionTrace(x, float(row[-1]), Outcome(outcome))
        for x, row, outcome in zip(on_grid, x_lambda, outcomes, strict=True)
    ]


def _interpolated(grid: FloatArray, t: FloatArray, x: FloatArray) -> FloatArray:
    """`interp_with_gaps` of gap-free rows x (n, T) at `grid`: NaN beyond the last sample."""
    on_grid = np.stack([np.interp(grid, t, row) for row in x])
    on_grid[:, grid > t[-1]] = np.nan
    return on_grid


def _tracking_columns(trajectory: Trajectory, row: _Row, period: float) -> None:
    tracking = row.attempt("tracking", lambda: trajectory_tracking(trajectory, 1.0 / period))
    if tracking is not None:
        row.values.update(
            tracking_rms_error_rad=tracking.rms_error_rad, tracking_lag_s=tracking.lag_s
        )
        if not math.isfinite(tracking.lag_s):
            row.undefined_because("tracking_lag_s", "no gait frequency or no gap-free stretch")


def _travel_columns(
    trajectory: Trajectory, row: _Row, period: float, duration_s: float | None
) -> PositionTrace | None:
    values = row.values
    found = row.attempt("travel", lambda: center_of_mass_x_m(trajectory))
    if found is None:
        return None
    x_m, values["position_source"] = found
    values["position_nan_fraction"] = float(np.mean(~np.isfinite(x_m)))
    distance = row.attempt(
        "travel", lambda: travel_distance(trajectory, duration_s=duration_s, period_s=period)
    )
    if distance is None:
        return None
    values.update(x0_m=distance.x0_m, D_m=distance.D_m, D_per_period_lambda=distance.D_per_period)
    values["D_lambda"] = distance.D_m / float(trajectory.wavelength_m)
    if distance.reason:
        row.undefined_because("D_per_period_lambda", distance.reason)
    if not math.isfinite(period):
        row.undefined_because("X(t)", "the gait period is unknown")
        return None
    position = row.attempt("X(t)", lambda: position_in_wavelengths(trajectory, period_s=period))
    if position is None:
        return None
    t, x = position
    values["max_X_lambda"] = float(np.nanmax(x))
    if distance.duration_periods > 0:
        values["mean_speed_lambda_per_period"] = values["D_lambda"] / distance.duration_periods
    on_grid = row.attempt("X(t)", lambda: position_grid(t, x))
    if on_grid is None:
        return None
    grid, x_grid = on_grid
    traps = row.attempt(
        "trapping", lambda: trapping_on_grid(grid, x_grid, TRAP_WINDOW_PERIODS, TRAP_BAND_LAMBDA)
    )
    _record_motion_events(values, grid, x_grid, traps)
    return trace_from_positions(t, x, trajectory.outcome)


def _gait_frequency_columns(row: _Row, time_s: FloatArray, trajectory: Trajectory) -> None:
    """Measured and commanded gait frequency from the joint-angle channels, where present."""
    for column, channel in (
        ("gait_frequency_Hz", "joint_angles_rad"),
        ("commanded_frequency_Hz", "commanded_angles_rad"),
    ):
        angles = getattr(trajectory, channel)
        if angles is None:
            row.undefined_because(column, f"no {channel} channel")
            continue
        row.values[column] = row.attempt(
            column, functools.partial(gait_frequency_Hz, time_s, angles)
        )


def _record_motion_events(
    values: dict[str, Any], grid: FloatArray, x_grid: FloatArray, traps: list[Episode] | None
) -> None:
    """A trial's backward events and trap episodes (paper Fig. 2A) into its row's values.

    `traps` is None where trapping is undefined: the trap columns stay empty, and backward
    events are counted without trap episodes to leave out.
    """
    events = backward_events_on_grid(grid, x_grid, BACKWARD_THRESHOLD_LAMBDA, traps or [])
    values["n_backward_events"] = len(events)
    values["backward_duration_periods"] = float(sum(e.duration_periods for e in events))
    if traps is None:
        return
    values["n_trap_episodes"] = len(traps)
    values["trapped_duration_periods"] = float(sum(e.duration_periods for e in traps))
    if traps:
        longest = max(traps, key=lambda e: e.duration_periods)
        values["longest_trap_periods"] = longest.duration_periods
        values["longest_trap_position_lambda"] = longest.position_lambda
    else:
        values["longest_trap_periods"] = 0.0


def _plugin_columns(
    name: str, plugin: Plugin, trajectory: Trajectory, row: _Row, batched: Any = None
) -> None:
    """The plugin's columns into `row`, from `batched` (its batch's result) or from its call."""
    try:
        if isinstance(batched, _UNDEFINED_ERRORS):
            raise batched
        produced = plugin(trajectory) if batched is None else batched
        columns = {f"{name}__{key}": _scalar(value) for key, value in produced.items()}
    except _UNDEFINED_ERRORS as error:
        row.undefined_because(f"plugin {name}", error)
        return
    except Exception as error:  # a broken plugin must not lose the other metrics
        warnings.warn(f"metric plugin {name!r} failed; see the 'undefined' column", stacklevel=3)
        row.undefined_because(f"plugin {name}", f"failed: {type(error).__name__}: {error}")
        return
    row.values.update(columns)


def _plugin_columns_together(
    name: str, plugin: Plugin, trajectories: Sequence[Trajectory], rows: Sequence[_Row]
) -> None:
    """`_plugin_columns` of each trajectory, from the plugin's `batch` where it has one.

    `batch` returns, per record, its columns, the `MetricUndefined` or `MissingChannelError`
    the plugin's call would raise, or None for a record it leaves to that call. A batch that
    fails is set aside for this shard (warned), and every record is measured one at a time.
    """
    batch = getattr(plugin, "batch", None)
    found: Sequence[Any] = [None] * len(trajectories)
    if callable(batch):
        try:
            found = batch(trajectories)
            if len(found) != len(trajectories):
                raise ValueError(f"{len(found)} results for {len(trajectories)} records")
        except Exception as error:  # the per-record call still measures every record
            warnings.warn(
                f"metric plugin {name!r}: batch failed ({type(error).__name__}: {error}); "
                "measuring one record at a time",
                stacklevel=4,
            )
            found = [None] * len(trajectories)
    for row, trajectory, result in zip(rows, trajectories, found, strict=True):
        _plugin_columns(name, plugin, trajectory, row, result)


def trial_metrics(
    trajectory: Trajectory,
    *,
    duration_s: float | None = None,
    plugins: Mapping[str, Plugin] | None = None,
) -> dict[str, Any]:
    """One trial's row: every built-in per-trial column and each metric plugin's columns.

    `duration_s` is the protocol's length [s] (the scenario's time limit), needed to divide a
    terminated trial's D by the periods it stayed localized; default: the record's
    attrs["duration_s"], else that column is NaN with the reason. `plugins` defaults to every
    registered metric plugin.
    """
    return _trial_row(trajectory, duration_s, metric_plugins(plugins))[0]


def _stats(values: pd.Series) -> tuple[float, float, int]:
    """Mean, sample standard deviation (ddof 1) and count of the finite values."""
    import pandas as pd

    finite = pd.to_numeric(values, errors="coerce").to_numpy(dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return math.nan, math.nan, 0
    std = float(np.std(finite, ddof=1)) if finite.size > 1 else math.nan
    return float(np.mean(finite)), std, int(finite.size)


def _pooled_ratio(broad: pd.Series, narrow: pd.Series) -> tuple[float, float]:
    """<P_broad>/<P_0> over the trials with a spectrum, and its delta-method standard error.

    The ratio of the ensemble-mean band powers does not depend on the record length for a
    stationary torque (the mean of per-trial ratios carries a ratio bias that shrinks with the
    number of segments); its standard error needs two trials.
    """
    import pandas as pd

    powers = np.column_stack(
        [pd.to_numeric(c, errors="coerce").to_numpy(dtype=float) for c in (broad, narrow)]
    )
    powers = powers[np.isfinite(powers).all(axis=1)]
    mean = powers.mean(axis=0)
    ratio = float(mean[0] / mean[1])
    if powers.shape[0] < 2:
        return ratio, math.nan
    gradient = np.array([1.0 / mean[1], -mean[0] / mean[1] ** 2])
    variance = float(gradient @ np.cov(powers.T) @ gradient) / powers.shape[0]
    return ratio, math.sqrt(max(variance, 0.0))


def _configuration_row(
    trial_rows: pd.DataFrame,
    traces: Sequence[PositionTrace | None],
    duration_periods: float | None,
    plugins: Sequence[tuple[str, Plugin]],
) -> dict[str, Any]:
    import pandas as pd

    row = _Row(CONFIG_COLUMNS)
    values = row.values
    outcomes = trial_rows["outcome"] if "outcome" in trial_rows else pd.Series(dtype=str)
    values["n_trials"] = len(trial_rows)
    for outcome in Outcome:
        values[f"n_{outcome.value}"] = int((outcomes == outcome.value).sum())
    if len(trial_rows) == 0:
        row.undefined_because("all", "no trials")
        return row.finish()
    valid = trial_rows[outcomes != Outcome.FAILED.value]
    if len(valid) == 0:
        row.undefined_because("all", "every trial failed")
    elif not np.isfinite(valid["D_lambda"].to_numpy(dtype=float)).any():
        # Without positions the exit and trapped rules could not be judged.
        row.undefined_because("termination_probability", "no trial has body positions")
    else:
        values["termination_probability"] = values["n_terminated"] / len(valid)
    mean, std, n = _stats(valid["D_per_period_lambda"])
    values.update(D_per_period_mean_lambda=mean, D_per_period_std_lambda=std, n_D_per_period=n)
    values["D_mean_lambda"], values["D_std_lambda"], _ = _stats(valid["D_lambda"])

    usable = [t for t in traces if t is not None]
    curve = row.attempt("msd", lambda: msd_curve(usable, duration_periods=duration_periods))
    fit = row.attempt("msd", curve.fit) if curve is not None else None
    if fit is not None:
        values.update(
            msd_exponent=fit.exponent,
            msd_exponent_se=fit.exponent_se,
            msd_prefactor_lambda2=fit.prefactor_lambda2,
            msd_fit_start_periods=fit.start_periods,
            msd_fit_end_periods=fit.end_periods,
        )
    shape = row.attempt(
        "alpha", lambda: travel_distance_fit(valid["D_lambda"].to_numpy(dtype=float))
    )
    if shape is not None:
        values.update(
            alpha=shape.alpha,
            alpha_ci_low=shape.alpha_low,
            alpha_ci_high=shape.alpha_high,
            alpha_confidence=shape.confidence,
            D0_lambda=shape.D0_lambda,
            D_scale_lambda=shape.scale_lambda,
        )
    mean, std, n = _stats(valid["P_broad_over_P0"])
    values.update(P_broad_over_P0_mean=mean, P_broad_over_P0_std=std, n_P_broad_over_P0=n)
    if n == 0:
        row.undefined_because("P_broad_over_P0", "no trial has a torque spectrum")
    else:
        pooled, pooled_se = _pooled_ratio(valid["P_broad_Nm2"], valid["P0_Nm2"])
        values.update(P_broad_over_P0_pooled=pooled, P_broad_over_P0_pooled_se=pooled_se)
    trapped_fraction = valid["trapped_duration_periods"] / valid["duration_periods"]
    for column, series in (
        ("backward_events_mean", valid["n_backward_events"]),
        ("trap_episodes_mean", valid["n_trap_episodes"]),
        ("trapped_fraction_mean", trapped_fraction),
        ("tracking_rms_error_mean_rad", valid["tracking_rms_error_rad"]),
        ("tracking_lag_mean_s", valid["tracking_lag_s"]),
        ("gait_frequency_mean_Hz", valid["gait_frequency_Hz"]),
    ):
        values[column] = _stats(series)[0]
    for name, plugin in plugins:
        values.update(_plugin_configuration_columns(name, plugin, valid, row))
    return row.finish()


def _plugin_configuration_columns(
    name: str, plugin: Plugin, rows: pd.DataFrame, row: _Row
) -> dict[str, Any]:
    import pandas as pd

    per_configuration = getattr(plugin, "per_configuration", None)
    if per_configuration is not None:
        try:
            return {f"{name}__{k}": _scalar(v) for k, v in per_configuration(rows).items()}
        except _UNDEFINED_ERRORS as error:
            row.undefined_because(f"plugin {name}", error)
        except Exception as error:  # a broken plugin must not lose the other metrics
            warnings.warn(
                f"metric plugin {name!r} failed; see the 'undefined' column", stacklevel=3
            )
            row.undefined_because(f"plugin {name}", f"failed: {type(error).__name__}: {error}")
        return {}
    columns: dict[str, Any] = {}
    for column in rows.columns:
        if column.startswith(f"{name}__") and pd.api.types.is_numeric_dtype(rows[column]):
            mean, std, _ = _stats(rows[column])
            columns[f"{column}_mean"], columns[f"{column}_std"] = mean, std
    return columns


def configuration_metrics(
    trajectories: Sequence[Trajectory],
    trial_rows: pd.DataFrame,
    *,
    duration_s: float | None = None,
    plugins: Mapping[str, Plugin] | None = None,
) -> dict[str, Any]:
    """One configuration's row from its trajectories and their `trial_metrics` rows.

    An empty ensemble gives a row with n_trials = 0 and every metric NaN ("all: no trials").
    `duration_s` is the protocol's length [s], as for `trial_metrics`.
    """
    traces: list[PositionTrace | None] = []
    transient_s = 0.0
    for trajectory in trajectories:
        transient_s = start_transient_s(trajectory)
        try:
            traces.append(position_trace(after_transient(trajectory, transient_s)))
        except _UNDEFINED_ERRORS:
            traces.append(None)
    periods = [t.period_s for t in trajectories if math.isfinite(t.period_s) and t.period_s > 0]
    duration_periods = (
        (duration_s - transient_s) / periods[0] if duration_s is not None and periods else None
    )
    return _configuration_row(trial_rows, traces, duration_periods, metric_plugins(plugins))


@dataclasses.dataclass(frozen=True)
class TrialRows:
    """Per-trial rows of some trials of one configuration, with their MSD position traces.

    What a worker computes beside the shard it ran (`trial_rows`), so that the process writing
    the run builds the tables from these rows and never reads the trajectories back.
    """

    rows: tuple[dict[str, Any], ...]  # each row starts with trial_index
    traces: tuple[PositionTrace | None, ...]

    @property
    def first_trial(self) -> int:
        """The smallest trial index of these rows (-1 if none): the parts' order in a table."""
        return min((int(row["trial_index"]) for row in self.rows), default=-1)


def trial_rows(
    config: Configuration,
    trajectories: Iterable[Trajectory],
    *,
    plugins: Mapping[str, Plugin] | None = None,
) -> TrialRows:
    """The per-trial rows and traces `build_tables` computes for these trials of `config`."""
    return _trial_rows(config, trajectories, metric_plugins(plugins))


def _trial_rows(
    config: Configuration, trajectories: Iterable[Trajectory], plugins: Sequence[tuple[str, Plugin]]
) -> TrialRows:
    found = _configuration_trial_rows(config, trajectories, protocol_duration_s(config), plugins)
    return TrialRows(tuple(row for row, _ in found), tuple(trace for _, trace in found))


def build_tables(
    groups: Iterable[tuple[Configuration, Iterable[Trajectory]]],
    *,
    plugins: Mapping[str, Plugin] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The per-trial and per-configuration tables of a run, one configuration at a time.

    Columns: config_index, trial_index (per-trial only), the sweep values named by their dotted
    parameter, then `TRIAL_COLUMNS` / `CONFIG_COLUMNS`, then the plugins' columns. Rows are
    sorted by (config_index, trial_index). `plugins` defaults to every registered metric plugin.
    """
    chosen = metric_plugins(plugins)
    return _tables(
        ((config, [_trial_rows(config, trajectories, chosen)]) for config, trajectories in groups),
        chosen,
    )


def tables_from_trial_rows(
    groups: Iterable[tuple[Configuration, Sequence[TrialRows]]],
    *,
    plugins: Mapping[str, Plugin] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """`build_tables` from the `trial_rows` of each configuration's parts (its shards).

    The parts are taken in order of their first trial, as `build_tables` reads a run's
    trajectories, so the ensemble sums add the same numbers in the same order.
    """
    return _tables(groups, metric_plugins(plugins))


def _tables(
    groups: Iterable[tuple[Configuration, Sequence[TrialRows]]],
    plugins: Sequence[tuple[str, Plugin]],
) -> tuple[pd.DataFrame, pd.DataFrame]:
    import pandas as pd

    trial_table: list[dict[str, Any]] = []
    config_rows: list[dict[str, Any]] = []
    sweep: list[str] = []
    for config, parts in groups:
        duration_s = protocol_duration_s(config)
        transients_s = []
        identity = {"config_index": config.index, **config.values}
        sweep = sweep or list(config.values)
        rows, traces = [], []
        for part in sorted(parts, key=lambda part: part.first_trial):
            for row, trace in zip(part.rows, part.traces, strict=True):
                if math.isfinite(row["start_transient_s"]):
                    transients_s.append(float(row["start_transient_s"]))
                rows.append({**identity, **row})
                traces.append(trace)
        frame = pd.DataFrame(
            rows,
            columns=_union_columns(
                rows, ["config_index", "trial_index", *config.values, *TRIAL_COLUMNS]
            ),
        )
        # the MSD's time runs from the end of the start transient (one per configuration)
        transient_s = max(transients_s, default=0.0)
        duration_periods = (duration_s - transient_s) / config.period_s
        config_rows.append(
            {**identity, **_configuration_row(frame, traces, duration_periods, plugins)}
        )
        trial_table.extend(rows)
    per_trial = pd.DataFrame(
        trial_table,
        columns=_union_columns(
            trial_table, ["config_index", "trial_index", *sweep, *TRIAL_COLUMNS]
        ),
    )
    per_config = pd.DataFrame(
        config_rows, columns=_union_columns(config_rows, ["config_index", *sweep, *CONFIG_COLUMNS])
    )
    per_trial = per_trial.sort_values(
        ["config_index", "trial_index"], kind="stable", ignore_index=True
    )
    return per_trial, per_config.sort_values("config_index", kind="stable", ignore_index=True)


def _configuration_trial_rows(
    config: Configuration,
    trajectories: Iterable[Trajectory],
    duration_s: float,
    plugins: Sequence[tuple[str, Plugin]],
) -> list[tuple[dict[str, Any], PositionTrace | None]]:
    """Each trajectory's row (its trial_index first) and trace, in the order they came.

    Trials that share a `_uniform_key` are computed together, `BATCH_SAMPLES` at a time; the
    rest one by one. The order is kept, so the ensemble sums add the same numbers in the same
    order as one trial at a time would.
    """
    done: dict[int, tuple[dict[str, Any], PositionTrace | None]] = {}
    pending: dict[tuple[Any, ...], list[tuple[int, Trajectory]]] = {}
    pending_samples: dict[tuple[Any, ...], int] = {}

    def store(position: int, trajectory: Trajectory, found: Any) -> None:
        row, trace = found
        number = int(trajectory.attrs.get("trial_index", position))
        done[position] = ({"trial_index": number, **row}, trace)

    def finish(key: tuple[Any, ...]) -> None:
        batch = pending.pop(key)
        pending_samples.pop(key)
        found = _trial_rows_together([t for _, t in batch], duration_s, plugins, key[3])
        for (position, trajectory), result in zip(batch, found, strict=True):
            store(position, trajectory, result)

    for position, trajectory in enumerate(trajectories):
        stated = trajectory.attrs.get("config_index", config.index)
        if stated != config.index:
            raise ValueError(
                f"a trajectory of configuration {stated} was grouped under configuration "
                f"{config.index}"
            )
        configured_s = configured_start_transient_s(
            config, str(trajectory.attrs.get("backend", ""))
        )
        key = _uniform_key(trajectory, start_transient_s(trajectory, configured_s))
        if key is None:
            store(position, trajectory, _trial_row(trajectory, duration_s, plugins, configured_s))
            continue
        pending.setdefault(key, []).append((position, trajectory))
        pending_samples[key] = pending_samples.get(key, 0) + trajectory.n_samples
        if pending_samples[key] >= BATCH_SAMPLES:
            finish(key)
    for key in list(pending):
        finish(key)
    return [done[position] for position in sorted(done)]


def _union_columns(rows: Sequence[Mapping[str, Any]], leading: Sequence[str]) -> list[str]:
    """`leading` then every other key of the rows in first-seen order (plugin columns)."""
    columns = dict.fromkeys(leading)
    for row in rows:
        columns.update(dict.fromkeys(row))
    return list(columns)


def summary_table(per_config: pd.DataFrame) -> pd.DataFrame:
    """config_index, the sweep columns and `SUMMARY_COLUMNS`: what the command line prints."""
    first = (
        per_config.columns.get_loc("n_trials")
        if "n_trials" in per_config
        else len(per_config.columns)
    )
    leading = list(per_config.columns[:first])
    return per_config[leading + [c for c in SUMMARY_COLUMNS if c in per_config]]
