"""Travel distance D, D per completed period and X(t) on constructed center-of-mass signals."""

import math

import numpy as np
import pytest

from metrics.helpers import PERIOD_S, WAVELENGTH_M, times, trajectory
from undulate.metrics import MetricUndefined, position_in_wavelengths, travel_distance
from undulate.trajectory import Outcome, Trajectory


def test_ballistic_travel_is_v_times_duration():
    t = times(10)
    v = 0.8  # wavelengths per period
    record = trajectory(t, v * t / PERIOD_S)
    result = travel_distance(record)
    # X = v t exactly, so D = v T (T = 10 periods) to round-off
    assert result.D_m / WAVELENGTH_M == pytest.approx(v * 10, rel=1e-12)
    assert result.D_per_period == pytest.approx(v, rel=1e-12)
    assert result.reason == ""
    periods, x = position_in_wavelengths(record)
    assert periods[-1] == pytest.approx(10.0)
    assert x[0] == 0.0 and x[-1] == pytest.approx(8.0)


def test_sway_within_the_cycle_does_not_change_D():
    t = times(10)
    sway = 0.05 * np.sin(4 * np.pi * t / PERIOD_S)  # two sways a cycle, zero at whole periods
    result = travel_distance(trajectory(t, t / PERIOD_S + sway))
    assert result.D_per_period == pytest.approx(1.0, rel=1e-9)


def test_terminated_trial_is_divided_by_the_protocol_periods():
    t = times(4)
    record = trajectory(t, t / PERIOD_S, outcome=Outcome.TERMINATED)
    # localized after 4 wavelengths, stays there for the protocol's 10 periods: 0.4 per period
    assert travel_distance(record, duration_s=10 * PERIOD_S).D_per_period == pytest.approx(0.4)
    record.attrs["duration_s"] = 10 * PERIOD_S
    assert travel_distance(record).D_per_period == pytest.approx(0.4)


def test_terminated_trial_without_protocol_duration_is_nan_with_reason():
    t = times(4)
    result = travel_distance(trajectory(t, t / PERIOD_S, outcome=Outcome.TERMINATED))
    assert math.isnan(result.D_per_period)
    assert "protocol duration" in result.reason
    assert result.D_m == pytest.approx(4 * WAVELENGTH_M)


def test_exited_trial_is_divided_by_its_own_periods():
    t = times(7.5)
    result = travel_distance(trajectory(t, t / PERIOD_S, outcome=Outcome.EXITED), duration_s=20.0)
    assert result.periods_counted == pytest.approx(7.5)
    assert result.D_per_period == pytest.approx(1.0)


def test_trial_that_ends_in_its_first_period():
    t = times(0.4)
    exited = travel_distance(trajectory(t, t / PERIOD_S, outcome=Outcome.TIME_LIMIT))
    assert math.isnan(exited.D_per_period) and "less than one" in exited.reason
    assert exited.D_m == pytest.approx(0.4 * WAVELENGTH_M)
    # a terminated one is localized for the whole protocol: defined
    stopped = travel_distance(
        trajectory(t, t / PERIOD_S, outcome=Outcome.TERMINATED), duration_s=10 * PERIOD_S
    )
    assert stopped.D_per_period == pytest.approx(0.04)


def test_failed_trial_has_no_D_per_period():
    t = times(3)
    result = travel_distance(trajectory(t, t / PERIOD_S, outcome=Outcome.FAILED))
    assert math.isnan(result.D_per_period) and result.reason == "failed trial"


def test_nan_samples_are_skipped_and_start_and_end_are_the_finite_ones():
    t = times(10)
    x = t / PERIOD_S
    x[:5] = np.nan  # occluded at the start
    x[300:400] = np.nan
    result = travel_distance(trajectory(t, x))
    first, last = x[5], x[-1]
    assert result.D_m == pytest.approx((last - first) * WAVELENGTH_M)
    assert result.x0_m == pytest.approx(0.25 + first * WAVELENGTH_M)


def test_all_nan_position_is_undefined():
    t = times(3)
    with pytest.raises(MetricUndefined, match="no finite sample"):
        travel_distance(trajectory(t, np.full(t.size, np.nan)))


def test_body_points_stand_in_for_a_missing_center_of_mass():
    t = times(5)
    head_x = 0.5 + WAVELENGTH_M * t / PERIOD_S
    points = np.stack(
        [head_x[:, None] - 0.05 * np.arange(4), np.zeros((t.size, 4)), np.zeros((t.size, 4))], -1
    )
    record = Trajectory(
        t, Outcome.TIME_LIMIT, "time_limit", WAVELENGTH_M, PERIOD_S, body_points_m=points
    )
    assert travel_distance(record).D_per_period == pytest.approx(1.0)


def test_missing_wavelength_leaves_meters_only():
    t = times(5)
    record = trajectory(t, t / PERIOD_S, wavelength_m=math.nan)
    result = travel_distance(record)
    assert math.isnan(result.D_per_period) and "wavelength" in result.reason
    with pytest.raises(MetricUndefined, match="wavelength"):
        position_in_wavelengths(record)
