"""Rows computed for many trials at once equal the rows computed one trial at a time.

`build_tables` computes the heavy parts of the per-trial rows (position grids, traps, spectra,
MSD traces) for all trials of a configuration that share a time base, along one more axis. The
one-trial path (`_trial_row`) is the reference: every column, every reason, and the ensemble row
built from them must be the same, value for value.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from execution.toy_backends import ToyBackend
from scipy import ndimage, signal

from undulate.backends.rft import RFTBackend
from undulate.metrics import tables
from undulate.metrics.base import true_runs
from undulate.metrics.spectra import band_powers, power_spectrum
from undulate.metrics.travel import (
    GRID_PER_PERIOD,
    Episode,
    trapping_on_grid,
    trapping_on_grids,
)
from undulate.scenario import configurations, load_scenario, trial_specs, validate_scenario
from undulate.trajectory import Outcome
from undulate.trajectory_format import failed_trajectory

GOLDEN = Path(__file__).resolve().parents[2] / "scenarios" / "rft_golden.yaml"


def _trapping_one_trial(grid, x, window_periods, band_lambda):
    """The one-trial detector as it was before trials were batched: the reference."""
    n = GRID_PER_PERIOD
    filled = np.where(np.isfinite(x), x, 0.0)
    csum = np.concatenate(([0.0], np.cumsum(filled)))
    cnan = np.concatenate(([0], np.cumsum(~np.isfinite(x))))
    xbar = np.full(x.shape, np.nan)
    half = n // 2
    window_sum = csum[n + 1 :] - csum[: -n - 1]
    window_nan = cnan[n + 1 :] - cnan[: -n - 1]
    xbar[half : x.size - half] = np.where(window_nan == 0, window_sum / (n + 1), np.nan)
    w = int(round(window_periods * GRID_PER_PERIOD)) | 1
    top = ndimage.maximum_filter1d(
        np.where(np.isfinite(xbar), xbar, np.inf), w, mode="constant", cval=np.inf
    )
    bottom = ndimage.minimum_filter1d(
        np.where(np.isfinite(xbar), xbar, -np.inf), w, mode="constant", cval=-np.inf
    )
    quiet = top - bottom <= band_lambda
    cover = np.zeros(x.size + 1, dtype=np.int64)
    centres = np.flatnonzero(quiet)
    np.add.at(cover, np.clip(centres - w // 2, 0, x.size), 1)
    np.add.at(cover, np.clip(centres + w // 2 + 1, 0, x.size), -1)
    starts, stops = true_runs(np.cumsum(cover[:-1]) > 0)
    step = 1.0 / GRID_PER_PERIOD
    return [
        Episode(
            float(grid[s]),
            float(grid[s] + (e - s) * step),
            float(np.nanmean(xbar[s:e])),
            float(0.5 * (np.nanmax(x[s:e]) - np.nanmin(x[s:e]))),
        )
        for s, e in zip(starts, stops, strict=True)
    ]


def _rft_groups(channels: str, n_trials: int = 24):
    scenario = load_scenario(GOLDEN, [f"trials.count={n_trials}", f"recording.channels={channels}"])
    groups = []
    for config in configurations(scenario)[::3]:
        backend = RFTBackend.for_configuration(config)
        groups.append((config, backend.run_trials(config, trial_specs(config))))
    return groups


def _toy_groups():
    scenario = validate_scenario(
        {
            "name": "toy_rows",
            "trials": {"count": 12},
            "gait": {"cycles": 12},
            "recording": {"rate_Hz": 25},
            "backends": {"toy": {"n_samples": 300}},
        },
        "test",
    )
    config = configurations(scenario)[0]
    backend = ToyBackend.for_configuration(config)
    records = [backend.run_trial(config, trial) for trial in trial_specs(config)]
    for trial, record in zip(trial_specs(config), records, strict=True):
        record.attrs.update(backend="toy", config_index=0, trial_index=trial.trial_index)
    # a terminated trial (shorter record), one with a start transient, and a failed one
    records[3] = dataclasses.replace(records[3].truncated(200), outcome=Outcome.TERMINATED)
    records[3].attrs = dict(records[3].attrs)
    records[5].attrs = {**records[5].attrs, "start_transient_s": 1.0}
    records[7] = failed_trajectory("worker died", config_index=0, trial_index=7, backend="toy")
    return [(config, records)]


def _one_at_a_time(monkeypatch):
    monkeypatch.setattr(tables, "_uniform_key", lambda trajectory, transient_s: None)


def _assert_same(together: pd.DataFrame, alone: pd.DataFrame) -> None:
    assert list(together.columns) == list(alone.columns)
    for column in together.columns:
        a, b = together[column].to_numpy(), alone[column].to_numpy()
        if a.dtype.kind == "f" or b.dtype.kind == "f":
            np.testing.assert_array_equal(a.astype(float), b.astype(float), err_msg=column)
        else:
            assert list(a) == list(b), column


@pytest.mark.parametrize(
    "groups",
    [
        pytest.param(lambda: _rft_groups("[com_m,joint_torques_Nm]"), id="rft-golden-channels"),
        pytest.param(
            lambda: _rft_groups("[com_m,body_points_m,joint_angles_rad,joint_torques_Nm]", 12),
            id="rft-every-channel",
        ),
        pytest.param(lambda: _rft_groups("[com_m]", 12), id="rft-no-torque"),
        pytest.param(_toy_groups, id="toy-mixed-records"),
    ],
)
def test_rows_computed_together_equal_rows_computed_one_at_a_time(monkeypatch, groups):
    made = groups()
    batched = []
    together = tables._trial_rows_together

    def counted(trajectories, *rest):
        batched.append(len(trajectories))
        return together(trajectories, *rest)

    monkeypatch.setattr(tables, "_trial_rows_together", counted)
    per_trial, per_config = tables.build_tables(made, plugins={})
    assert sum(batched) >= len(per_trial) - 3  # the rows really were computed together
    with monkeypatch.context() as patched:
        _one_at_a_time(patched)
        alone_trial, alone_config = tables.build_tables(made, plugins={})
    _assert_same(per_trial, alone_trial)
    _assert_same(per_config, alone_config)
    assert np.isfinite(per_trial["D_per_period_lambda"]).sum() >= len(per_trial) - 1


def test_trapping_of_many_trials_equals_each_trial_alone():
    rng = np.random.default_rng(3)
    grid = np.arange(8 * GRID_PER_PERIOD + 1) / GRID_PER_PERIOD
    sway = 0.1 * np.sin(2 * np.pi * grid)
    x = np.stack(
        [np.cumsum(rng.normal(0.0, 0.004, grid.size)) + sway, np.minimum(grid, 3.0) + sway]
    )
    x[0, 500:520] = np.nan  # a gap
    together = trapping_on_grids(grid, x, 2.0, 0.25)
    assert together == [_trapping_one_trial(grid, row, 2.0, 0.25) for row in x]
    assert together == [trapping_on_grid(grid, row, 2.0, 0.25) for row in x]
    assert together[1] and together[1][0].start_periods > 2.0  # the stop at X = 3 is a trap


def test_band_powers_of_many_series_equal_each_series_alone():
    rng = np.random.default_rng(4)
    time_s = np.arange(401) / 20.0
    torque = np.sin(np.pi * time_s) + rng.normal(0.0, 0.3, (5, time_s.size))
    torque[4] = 0.0  # no power at f0: undefined, with the same reason
    found = band_powers(time_s, torque, 0.5)
    for row, spectrum in zip(torque[:4], found[:4], strict=True):
        alone = power_spectrum(time_s, row, 0.5)
        # an independent estimator: scipy's Welch on the same 5-period segments
        _, psd = signal.welch(row[1:], fs=20.0, window="boxcar", nperseg=200, noverlap=100)
        np.testing.assert_allclose(spectrum.psd_Nm2_per_Hz, psd, rtol=1e-10, atol=1e-12)
        assert (spectrum.P_broad_Nm2, spectrum.P0_Nm2) == (alone.P_broad_Nm2, alone.P0_Nm2)
        np.testing.assert_array_equal(spectrum.psd_Nm2_per_Hz, alone.psd_Nm2_per_Hz)
    assert str(found[4]) == "no torque power at the undulation frequency"
