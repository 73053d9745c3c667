"""The gait frequency the joint angles show, and the period when a record has none."""

import math

import numpy as np
import pytest

from metrics.helpers import WAVELENGTH_M, serpenoid, times, trajectory
from undulate.metrics import MetricUndefined, gait_frequency_Hz, gait_period, trial_metrics


@pytest.mark.parametrize("frequency_Hz", [0.0625, 0.37, 0.5, 1.46])
def test_serpenoid_frequency_is_recovered(frequency_Hz):
    t = np.arange(0, 12 / frequency_Hz, 0.002)  # 12 cycles at 500 Hz
    estimate = gait_frequency_Hz(t, serpenoid(t, frequency_Hz))
    # Hann, 8x zero padding and a log-parabola: the peak is located to a small fraction of the
    # record's 1/12-cycle resolution; 0.2 % is a tenth of a resolution bin here
    assert estimate == pytest.approx(frequency_Hz, rel=2e-3)


def test_jittered_hardware_clock_and_offsets():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.009, 0.011, size=3000))  # about 100 Hz, not uniform
    angles = serpenoid(t, 0.29) + 0.4  # joints with an offset, as on the real robot
    assert gait_frequency_Hz(t, angles) == pytest.approx(0.29, rel=3e-3)


def test_nan_period_is_estimated_from_the_joint_angles():
    t = times(10)
    record = trajectory(t, t / 2.0, angles=True, period_s=math.nan)
    period, source = gait_period(record)
    assert source == "commanded_angles" and period == pytest.approx(2.0, rel=2e-3)
    row = trial_metrics(record, plugins={})
    assert row["period_source"] == "commanded_angles"
    record.commanded_angles_rad = None  # a log of achieved angles only
    assert gait_period(record)[1] == "joint_angles"
    assert row["D_per_period_lambda"] == pytest.approx(1.0, rel=3e-3)


def test_no_period_and_no_angles_makes_time_based_metrics_undefined():
    t = times(10)
    record = trajectory(t, t / 2.0, period_s=math.nan)
    with pytest.raises(MetricUndefined, match="no gait period"):
        gait_period(record)
    row = trial_metrics(record, plugins={})
    assert math.isnan(row["D_per_period_lambda"]) and math.isnan(row["n_backward_events"])
    assert row["D_m"] == pytest.approx(10 * WAVELENGTH_M)  # meters need no period
    assert "period: " in row["undefined"]


def test_still_or_drifting_joints_have_no_frequency():
    t = times(10)
    with pytest.raises(MetricUndefined, match="do not oscillate"):
        gait_frequency_Hz(t, np.zeros((t.size, 3)))
    with pytest.raises(MetricUndefined, match="drift"):
        gait_frequency_Hz(t, np.column_stack([t, 2 * t]))
