"""The compiled event detectors are scipy's filters and peak search, to the bit.

The references below are the detectors as written with scipy.ndimage and scipy.signal: the
running mean from np.cumsum, the window extremes from maximum_filter1d/minimum_filter1d with an
infinite constant beyond the ends, and the backward swings from find_peaks' peaks and right
bases. Records are random walks with sways, quantized so that plateaus and ties occur, with NaN
gaps and NaN tails.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage, signal

from undulate.metrics import _motion_kernel
from undulate.metrics.base import true_runs
from undulate.metrics.travel import GRID_PER_PERIOD


def reference_trap_cover(x, n, w, band):
    finite = np.isfinite(x)
    filled = np.where(finite, x, 0.0)
    size = x.shape[1]
    csum = np.concatenate((np.zeros((x.shape[0], 1)), np.cumsum(filled, axis=1)), axis=1)
    cnan = np.concatenate(
        (np.zeros((x.shape[0], 1), dtype=np.int64), np.cumsum(~finite, axis=1)), axis=1
    )
    xbar = np.full(x.shape, np.nan)
    half = n // 2
    window_sum = csum[:, n + 1 :] - csum[:, : -n - 1]
    window_nan = cnan[:, n + 1 :] - cnan[:, : -n - 1]
    xbar[:, half : size - half] = np.where(window_nan == 0, window_sum / (n + 1), np.nan)
    known = np.isfinite(xbar)
    top = ndimage.maximum_filter1d(
        np.where(known, xbar, np.inf), w, axis=1, mode="constant", cval=np.inf
    )
    bottom = ndimage.minimum_filter1d(
        np.where(known, xbar, -np.inf), w, axis=1, mode="constant", cval=-np.inf
    )
    quiet = top - bottom <= band
    covered = ndimage.maximum_filter1d(quiet, w, axis=1, mode="constant", cval=False)
    return xbar, covered


def reference_swings(x, threshold):
    out = []
    for start, stop in zip(*true_runs(np.isfinite(x)), strict=True):
        segment = x[start:stop]
        padded = np.concatenate(([segment.min() - 1.0], segment))
        peaks, found = signal.find_peaks(padded, prominence=(None, None))
        peaks, bases = peaks - 1, found["right_bases"] - 1
        lost = segment[peaks] - segment[bases]
        big = lost >= threshold
        peaks, bases, lost = peaks[big], bases[big], lost[big]
        reach = np.maximum.accumulate(np.concatenate(([-1], bases[:-1])))
        outer = peaks > reach
        kept = zip(peaks[outer], bases[outer], lost[outer], strict=True)
        out += [(start + p, start + b, d) for p, b, d in kept]
    return out


def records(seed, rows, size, quantum):
    """Swaying walks, some trapped, rounded to `quantum` (0: not rounded), with NaN gaps."""
    rng = np.random.default_rng(seed)
    t = np.arange(size) / GRID_PER_PERIOD
    drift = rng.choice([0.0, 0.02, 0.6], size=(rows, 1)) * t
    sway = rng.uniform(0.0, 0.2, (rows, 1)) * np.sin(2 * np.pi * t + rng.uniform(0, 6, (rows, 1)))
    x = drift + sway + np.cumsum(rng.normal(0.0, 0.01, (rows, size)), axis=1)
    if quantum:
        x = np.round(x / quantum) * quantum
    for row in range(0, rows, 3):
        a = rng.integers(0, size)
        x[row, a : a + rng.integers(1, 300)] = np.nan
    x[1::4, -rng.integers(1, size // 2) :] = np.nan  # the tail beyond a record's end
    return x


@pytest.mark.parametrize(("seed", "quantum"), [(0, 0.0), (1, 0.01), (2, 0.05)])
def test_trap_cover_is_the_ndimage_filters(seed, quantum):
    x = records(seed, 24, 2001, quantum)
    w = 401
    xbar, covered = _motion_kernel.trap_cover(x, GRID_PER_PERIOD, w, 0.25)
    want_xbar, want_covered = reference_trap_cover(x, GRID_PER_PERIOD, w, 0.25)
    np.testing.assert_array_equal(xbar, want_xbar)
    np.testing.assert_array_equal(covered, want_covered)
    assert want_covered.any() and not want_covered.all()  # the records exercise both


@pytest.mark.parametrize(("seed", "quantum"), [(0, 0.0), (1, 0.01)])
def test_trap_episodes_are_the_runs_of_the_cover(seed, quantum):
    x = records(seed, 24, 2001, quantum)
    where, position, extent = _motion_kernel.trap_episodes(x, GRID_PER_PERIOD, 401, 0.25)
    xbar, covered = reference_trap_cover(x, GRID_PER_PERIOD, 401, 0.25)
    want = [
        (row, s, e, float(np.nanmean(xbar[row, s:e])), float(0.5 * np.ptp(x[row, s:e])))
        for row in range(x.shape[0])
        for s, e in zip(*true_runs(covered[row]), strict=True)
    ]
    got = [
        (*map(int, w), float(p), float(h)) for w, p, h in zip(where, position, extent, strict=True)
    ]
    assert got == want and len(want) > 5


@pytest.mark.parametrize(("seed", "quantum"), [(0, 0.0), (3, 0.01), (4, 0.05)])
def test_backward_swings_are_find_peaks_swings(seed, quantum):
    x = records(seed, 40, 2001, quantum)
    total = 0
    for row in x:
        peaks, bases, lost = _motion_kernel.backward_swings(row, 0.05)
        want = reference_swings(row, 0.05)
        assert list(zip(peaks.tolist(), bases.tolist(), lost.tolist(), strict=True)) == [
            (int(p), int(b), float(d)) for p, b, d in want
        ]
        total += len(want)
    assert total > 20  # the records have swings to find


def test_a_plateau_peak_is_its_middle_and_a_first_sample_can_be_a_peak():
    # by hand: the first sample is a peak (the floor before it), losing 0.5 down to x[1]; the
    # plateau x[2:6] peaks at its middle (2 + 5) // 2 = 3 and falls 1.1 to x[6] before 1.4
    x = np.array([1.0, 0.5, 1.3, 1.3, 1.3, 1.3, 0.2, 0.3, 1.4])
    peaks, bases, lost = _motion_kernel.backward_swings(x, 0.05)
    assert peaks.tolist() == [0, 3] and bases.tolist() == [1, 6]
    np.testing.assert_allclose(lost, [0.5, 1.1])
    assert [(int(p), int(b)) for p, b, _ in reference_swings(x, 0.05)] == [(0, 1), (3, 6)]


def test_the_detectors_match_scipy_on_rft_records_with_swings_and_traps():
    """Records of a real backend, from t = 0 (the start's settling included), where the golden
    landscape makes the robot swing back and trap (Gamma/Delta 0.75-1)."""
    from pathlib import Path

    from undulate.backends.rft import RFTBackend
    from undulate.metrics.travel import position_grid, position_in_wavelengths
    from undulate.scenario import configurations, load_scenario, trial_specs

    golden = Path(__file__).resolve().parents[2] / "scenarios" / "rft_golden.yaml"
    scenario = load_scenario(
        golden,
        [
            "trials.count=8",
            "recording.channels=[com_m]",
            "sweep.axes.0.values=[0.75, 0.875, 1.0]",
        ],
    )
    grids = []
    for config in configurations(scenario):
        records = RFTBackend.for_configuration(config).run_trials(config, trial_specs(config))
        grids += [position_grid(*position_in_wavelengths(record))[1] for record in records]
    x = np.stack(grids)
    xbar, covered = _motion_kernel.trap_cover(x, GRID_PER_PERIOD, 401, 0.25)
    want_xbar, want_covered = reference_trap_cover(x, GRID_PER_PERIOD, 401, 0.25)
    np.testing.assert_array_equal(xbar, want_xbar)
    np.testing.assert_array_equal(covered, want_covered)
    swings = 0
    for row in x:
        peaks, bases, lost = _motion_kernel.backward_swings(row, 0.05)
        want = reference_swings(row, 0.05)
        assert list(zip(peaks.tolist(), bases.tolist(), lost.tolist(), strict=True)) == [
            (int(p), int(b), float(d)) for p, b, d in want
        ]
        swings += len(want)
    assert swings > 0 and want_covered.any() and not want_covered.all()
